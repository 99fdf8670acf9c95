"""geardyn: nonlinear dynamics of gear transmissions with backlash.

The front door::

    import geardyn
    model = geardyn.GearModel.seed_study(Omega=0.61)     # Table 1, phi = pi preset
    orbit = geardyn.shoot(model, [0.8, 0.0])             # period-1 orbit, Floquet multipliers
    res = geardyn.strobe(model, y0_batch, periods=100)   # exact stroboscopic map, in parallel

Every public name is imported on first use (PEP 562): ``import geardyn`` costs milliseconds,
so the command line answers ``--help`` and argument errors at once, and only the numerics a
call needs are loaded.  The namespace holds the front doors (the models, the analyses, their
subpackages); result types and kernel-level functions live in their modules
(``geardyn.floquet.fold_test``, ``geardyn.stroboscopic.propagators``, ...), each reachable
as ``geardyn.<module>`` on first use.
"""

from __future__ import annotations

import importlib
import sys
import types

from ._version import __version__

#: public name -> (module, attribute); attribute None: the (sub)module itself.  ``basins`` and
#: ``continuation`` are callable modules; ``identify`` and ``lyapunov`` are the functions,
#: which shadow their submodules' names.
_LAZY = {
    "basins": ("geardyn.basins", None),
    "continuation": ("geardyn.continuation", None),
    "diagram": ("geardyn.diagram", None),
    "gears": ("geardyn.gears", None),
    "hb": ("geardyn.hb", None),
    "models": ("geardyn.models", None),
    "nvh": ("geardyn.nvh", None),
    "bifurcation_diagram": ("geardyn.diagram", "bifurcation_diagram"),
    "parameter_plane": ("geardyn.diagram", "parameter_plane"),
    "identify": ("geardyn.identify", "identify"),
    "lyapunov": ("geardyn.lyapunov", "lyapunov"),
    "GearModel": ("geardyn.models.gear", "GearModel"),
    "reference_flow": ("geardyn.reference", "reference_flow"),
    "SpeedRamp": ("geardyn.runup", "SpeedRamp"),
    "run_up": ("geardyn.runup", "run_up"),
    "shoot": ("geardyn.shooting", "shoot"),
    "strobe": ("geardyn.stroboscopic", "strobe"),
    "simulate": ("geardyn.trajectory", "simulate"),
}

#: public names whose function shadows the submodule of the same name
_SHADOWED = frozenset(name for name, (mod, attr) in _LAZY.items()
                      if attr is not None and mod == f"{__name__}.{name}")


def __getattr__(name: str):
    """A front door of ``_LAZY``, or any submodule (``geardyn.floquet``), imported on first
    use."""
    if name not in _LAZY:
        if name.startswith("_"):
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
        try:
            value = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
        globals()[name] = value
        return value
    mod, attr = _LAZY[name]
    value = importlib.import_module(mod)
    if attr is not None:
        value = getattr(value, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


class _Package(types.ModuleType):
    """Keeps ``geardyn.identify`` / ``geardyn.lyapunov`` the functions when their submodules
    are imported (the import system binds a submodule to its package's attribute)."""

    def __setattr__(self, name, value):
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

__all__ = ["__version__", *_LAZY]

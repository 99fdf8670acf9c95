"""geardyn: nonlinear dynamics of gear transmissions with backlash.

The front door::

    import geardyn
    model = geardyn.GearModel.seed_study(Omega=0.61)     # Table 1, phi = pi preset
    orbit = geardyn.shoot(model, [0.8, 0.0])             # period-1 orbit, Floquet multipliers
    res = geardyn.strobe(model, y0_batch, periods=100)   # exact stroboscopic map, in parallel

Every public name is imported on first use (PEP 562): ``import geardyn`` costs milliseconds,
so the command line answers ``--help`` and argument errors at once, and only the numerics a
call needs are loaded.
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
    "models": ("geardyn.models", None),
    "Branch": ("geardyn.continuation", "Branch"),
    "ContinuationOptions": ("geardyn.continuation", "ContinuationOptions"),
    "SpecialPoint": ("geardyn.continuation", "SpecialPoint"),
    "follow_cascade": ("geardyn.continuation", "follow_cascade"),
    "bifurcation_diagram": ("geardyn.diagram", "bifurcation_diagram"),
    "parameter_plane": ("geardyn.diagram", "parameter_plane"),
    "escape_type": ("geardyn.floquet", "escape_type"),
    "flip_test": ("geardyn.floquet", "flip_test"),
    "fold_test": ("geardyn.floquet", "fold_test"),
    "is_stable": ("geardyn.floquet", "is_stable"),
    "multipliers": ("geardyn.floquet", "multipliers"),
    "ns_test": ("geardyn.floquet", "ns_test"),
    "FlowResult": ("geardyn.flow", "FlowResult"),
    "FlowStats": ("geardyn.flow", "FlowStats"),
    "lyapunov_spectrum": ("geardyn.flow", "lyapunov_flow"),
    "Identification": ("geardyn.identify", "Identification"),
    "identify": ("geardyn.identify", "identify"),
    "LyapunovResult": ("geardyn.lyapunov", "LyapunovResult"),
    "lyapunov": ("geardyn.lyapunov", "lyapunov"),
    "PARAMETERS": ("geardyn.model", "PARAMETERS"),
    "GearModel": ("geardyn.model", "GearModel"),
    "reference_flow": ("geardyn.reference", "reference_flow"),
    "reference_map": ("geardyn.reference", "reference_map"),
    "RunUp": ("geardyn.runup", "RunUp"),
    "SpeedRamp": ("geardyn.runup", "SpeedRamp"),
    "run_up": ("geardyn.runup", "run_up"),
    "ModelOrbit": ("geardyn.shooting", "ModelOrbit"),
    "PeriodicOrbit": ("geardyn.shooting", "PeriodicOrbit"),
    "characterise": ("geardyn.shooting", "characterise"),
    "orbit_label": ("geardyn.shooting", "orbit_label"),
    "shoot": ("geardyn.shooting", "shoot"),
    "Propagators": ("geardyn.stroboscopic", "Propagators"),
    "StrobeResult": ("geardyn.stroboscopic", "StrobeResult"),
    "propagators": ("geardyn.stroboscopic", "propagators"),
    "strobe": ("geardyn.stroboscopic", "strobe"),
    "Trajectory": ("geardyn.trajectory", "Trajectory"),
    "simulate": ("geardyn.trajectory", "simulate"),
}

#: public names whose function shadows the submodule of the same name
_SHADOWED = frozenset(name for name, (mod, attr) in _LAZY.items()
                      if attr is not None and mod == f"{__name__}.{name}")


def __getattr__(name: str):
    try:
        mod, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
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

__all__ = [
    "__version__",
    "models",
    "FlowResult",
    "FlowStats",
    "ModelOrbit",
    "lyapunov_spectrum",
    "reference_flow",
    "basins",
    "Branch",
    "ContinuationOptions",
    "SpecialPoint",
    "continuation",
    "diagram",
    "bifurcation_diagram",
    "parameter_plane",
    "Identification",
    "identify",
    "LyapunovResult",
    "lyapunov",
    "follow_cascade",
    "PARAMETERS",
    "GearModel",
    "PeriodicOrbit",
    "Propagators",
    "StrobeResult",
    "characterise",
    "escape_type",
    "flip_test",
    "fold_test",
    "is_stable",
    "multipliers",
    "ns_test",
    "orbit_label",
    "propagators",
    "reference_map",
    "shoot",
    "strobe",
    "simulate",
    "Trajectory",
    "RunUp",
    "SpeedRamp",
    "run_up",
]

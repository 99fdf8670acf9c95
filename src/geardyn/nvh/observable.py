"""The signal an NVH view analyses: the dynamic transmission error, the dynamic mesh force, or
any state coordinate of any model.

* ``"dte"``: the relative displacement along the transverse line of action, the seed's dynamic
  transmission error ``x = bc y1`` [um] (from the middle of the backlash; the spectra remove
  its mean).  Needs a gear model: switching surfaces ``y1 = +-b`` on the first coordinate.
* ``"force"``: the dynamic mesh force ``Fd = Km bc (kappa(tau) f(y1) + 2 zeta y2)`` [N]
  (``geardyn.gears`` convention, the seed's bracket before the projection by ``cos beta``;
  ``kappa = 1 + chi cos(Omega tau)``, ``f`` the dead zone).  Needs the ``GearModel``
  (``mesh_stiffness``, ``force``, ``zeta``).
* a state name (``model.state_names``) or index: that coordinate, dimensionless.

With a ``Scaling`` the DTE is in um and the force in N; without one they are ``y1`` and
``Fd / (Km bc)``.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from ..flow import require_pwl_model

__all__ = ["Observable", "flank_levels", "observable"]


def flank_levels(model, index: int = 0) -> tuple[float, float]:
    """``(lower, upper)``: the offsets of the two switching surfaces on coordinate ``index``
    (the back and drive flanks ``-b, b`` of a gear mesh).  ``ValueError`` unless the model has
    exactly two such surfaces (normal +-e_index) and no reset on them."""
    desc = model.description
    e = np.zeros(model.dimension)
    e[index] = 1.0
    levels = []
    for i in range(desc.n_surfaces):
        n = desc.normals[i]
        if np.array_equal(n, e) or np.array_equal(n, -e):
            if np.any(desc.resets[i] >= 0):
                raise ValueError(f"{type(model).__name__}: the surface on "
                                 f"{model.state_names[index]} is an impact stop (a reset), not "
                                 "a flank with contact stiffness: no contact-loss view")
            levels.append(float(desc.offsets[i] * n[index]))
    if len(levels) != 2:
        raise ValueError(f"{type(model).__name__} has {len(levels)} switching surface(s) on "
                         f"{model.state_names[index]}, not the two flanks (lower, upper) a "
                         "mesh coordinate has: no contact view of this coordinate")
    lo, hi = sorted(levels)
    return lo, hi


def _is_gear(model) -> bool:
    try:
        lo, hi = flank_levels(model, 0)
    except ValueError:
        return False
    b = getattr(model, "b", None)
    return b is not None and np.isclose(hi, b) and np.isclose(lo, -b)


@dataclass(frozen=True)
class Observable:
    """A resolved observable: ``kind`` (``"dte"``, ``"force"``, ``"state"``), the state
    ``index`` it reads, its ``name``, ``long_name``, ``units`` and the physical ``scale``."""

    kind: str
    index: int
    name: str
    long_name: str
    units: str
    scale: float

    def values(self, model, tau, states) -> np.ndarray:
        """The observable at local times ``tau`` (from the start of the model's period, phase
        ``Omega tau``) and ``states`` (n, d)."""
        states = np.asarray(states, dtype=float)
        if self.kind == "force":
            y1, y2 = states[:, 0], states[:, 1]
            f = model.mesh_stiffness(tau) * model.force(y1) + 2.0 * model.zeta * y2
            return self.scale * f
        return self.scale * states[:, self.index]

    @property
    def attrs(self) -> dict:
        return {"units": self.units, "long_name": self.long_name}


def observable(model, which="dte", scaling=None) -> Observable:
    """Resolve ``which`` (``"dte"``, ``"force"``, a state name or an index) for ``model``.

    Raises
    ------
    ValueError
        the model lacks the observable (no mesh coordinate, no mesh force, unknown name), or a
        ``scaling`` is given for a model that is not a gear pair.
    TypeError
        ``which`` is neither a string nor an integer.
    """
    require_pwl_model(model)
    gear = _is_gear(model)
    name = type(model).__name__
    if scaling is not None and not gear:
        raise ValueError(f"a Scaling gives physical units to a gear pair's model; {name} has no "
                         "mesh coordinate with flanks y1 = +-b: pass scaling=None")
    if isinstance(which, numbers.Integral) and not isinstance(which, bool):
        idx = int(which)
        if not 0 <= idx < model.dimension:
            raise ValueError(f"observable index {idx} violates the rule 0 <= index < "
                             f"{model.dimension} (the states of {name})")
        return Observable("state", idx, model.state_names[idx],
                          f"state coordinate {model.state_names[idx]}", "1", 1.0)
    if not isinstance(which, str):
        raise TypeError(f"observable must be 'dte', 'force', a state name or an index, got "
                        f"{type(which).__name__}")
    if which == "dte":
        if not gear:
            raise ValueError(f"observable 'dte' needs a gear model (a mesh coordinate with "
                             f"flanks y1 = +-b); {name} has none: name a state coordinate "
                             f"({', '.join(model.state_names)})")
        phys = scaling is not None
        return Observable("dte", 0, "dte", "dynamic transmission error (relative displacement "
                          "along the line of action)", "um" if phys else "1",
                          float(scaling.bc_um) if phys else 1.0)
    if which == "force":
        if not (gear and all(hasattr(model, a) for a in ("mesh_stiffness", "force", "zeta"))
                and model.dimension == 2):
            raise ValueError(f"observable 'force' (the dynamic mesh force kappa f(y1) + 2 zeta "
                             f"y2) needs the GearModel; {name} has no mesh force here: use "
                             f"'dte' or a state coordinate ({', '.join(model.state_names)})")
        phys = scaling is not None
        return Observable("force", 0, "force", "dynamic mesh force", "N" if phys else "1",
                          float(scaling.Km * scaling.bc) if phys else 1.0)
    if which in model.state_names:
        idx = model.state_names.index(which)
        return Observable("state", idx, which, f"state coordinate {which}", "1", 1.0)
    raise ValueError(f"observable {which!r} is not 'dte', 'force' or a state of {name} "
                     f"({', '.join(model.state_names)})")

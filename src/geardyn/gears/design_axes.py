"""The two axes of a design map, pinion speed and backlash, in both unit systems.

``design_axes`` takes the speeds in rpm (or dimensionless ``Omega``) and the backlash in um (or
dimensionless ``b``) and returns ``MapAxes`` with both, through the pair's ``Scaling``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..diagram.settings import check_values
from .geometry import HelicalPair
from .operating import Conventions, OperatingPoint, Scaling


@dataclass(frozen=True)
class MapAxes:
    """The two axes of a design map in both unit systems (all arrays increasing)."""

    scaling: Scaling
    rpm: np.ndarray
    Omega: np.ndarray
    backlash_um: np.ndarray
    b: np.ndarray
    backlash_kind: str
    te_amplitude_um: float
    zeta: float
    base: object = field(repr=False)  # GearModel at (rpm[0], backlash[0])


def _one_of(name_a, a, name_b, b, what):
    if (a is None) == (b is None):
        raise ValueError(f"give exactly one of {name_a}= and {name_b}= (the {what} axis), got "
                         f"{'both' if a is not None else 'neither'}")
    return (name_a, a) if a is not None else (name_b, b)


def design_axes(pair: HelicalPair, op: OperatingPoint, *, rpm=None, omega=None,
                backlash_um=None, b=None, conventions: Conventions | None = None,
                chi: float | None = None, scaling: Scaling | None = None) -> MapAxes:
    """Validate and convert the axes of a map: speeds in rpm or Omega, backlash in um (of
    ``op.backlash_kind``) or b.  Both ends of both axes go through ``Scaling.model``, so the
    unit checks of ``geardyn.gears`` (with their hints) apply.  ``chi`` overrides the pair's
    stiffness fluctuation (e.g. 0 for a study without parametric excitation).  ``scaling``
    (default ``op.scaling(pair, conventions)``) is the map's unit maps, e.g. the loaded
    contact's of a geometric model (``geardyn.gears.te.model_scaling``)."""
    if not isinstance(pair, HelicalPair):
        raise TypeError(f"pair must be a HelicalPair, got {type(pair).__name__}")
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"op must be an OperatingPoint, got {type(op).__name__}")
    sc = op.scaling(pair, conventions) if scaling is None else scaling
    kind, speeds = _one_of("rpm", rpm, "omega", omega, "speed")
    speeds = check_values(np.atleast_1d(np.asarray(speeds, dtype=float))
                          if np.ndim(speeds) == 0 else speeds, kind)
    if kind == "rpm":
        rpm_v = speeds
        om = np.asarray(sc.omega_of_rpm(rpm_v), dtype=float)
    else:
        if speeds[0] <= 0:
            raise ValueError(f"omega must be > 0, got {speeds[0]!r}")
        om = speeds
        rpm_v = np.asarray(sc.rpm_of_omega(om), dtype=float)
    bkind, bl = _one_of("backlash_um", backlash_um, "b", b, "backlash")
    bl = check_values(np.atleast_1d(np.asarray(bl, dtype=float)) if np.ndim(bl) == 0 else bl,
                      bkind)
    if bkind == "backlash_um":
        bl_um = bl
        bv = np.asarray(sc.b_of_backlash(bl_um, op.backlash_kind), dtype=float)
    else:
        bv = bl
        if bv[0] < 0:
            raise ValueError(f"b must be >= 0, got {bv[0]!r}")
        bl_um = np.asarray(sc.backlash_of_b(bv, op.backlash_kind), dtype=float)
    for r in {float(rpm_v[0]), float(rpm_v[-1])}:
        for v in {float(bl_um[0]), float(bl_um[-1])}:
            op.replace(speed_rpm=r, backlash_um=v)  # the field checks, with their hints
            sc.model(r, v, op.te_amplitude_um, op.zeta, backlash_kind=op.backlash_kind,
                     chi=chi)
    base = sc.model(float(rpm_v[0]), float(bl_um[0]), op.te_amplitude_um, op.zeta,
                    backlash_kind=op.backlash_kind, chi=chi)
    return MapAxes(sc, rpm_v, om, bl_um, bv, op.backlash_kind, op.te_amplitude_um, op.zeta,
                   base)

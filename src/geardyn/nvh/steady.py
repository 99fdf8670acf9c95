"""Steady-state trajectories at given speeds, the input of the fixed-speed NVH views.

The speed is given either as ``rpm`` (with a ``geardyn.gears.Scaling``:
``Omega = Scaling.omega_of_rpm(rpm)``) or as ``Omega``; the trajectory is ``geardyn.simulate``'s
exact dense output after ``transient`` whole periods, from ``y0`` (default the model's static
equilibrium, else the origin).
"""

from __future__ import annotations

import numpy as np

from .. import _checks
from ..trajectory import simulate
from .units import Units, as_speeds

__all__ = ["period_of", "speeds_to_omega", "start_state", "steady_trajectory"]

#: largest period detected on the stroboscopic samples, and its relative tolerance
MAX_PERIOD = 16
PERIOD_TOL = 1e-6


def speeds_to_omega(rpm, Omega, units: Units) -> tuple[np.ndarray, np.ndarray]:
    """``(speed axis values, Omega)`` from exactly one of ``rpm`` (needs physical units) and
    ``Omega``; each > 0."""
    if (rpm is None) == (Omega is None):
        raise ValueError("give exactly one of rpm= (with a scaling) and Omega=")
    if rpm is not None:
        if not units.physical:
            raise ValueError("rpm needs a scaling (geardyn.gears.Scaling, e.g. "
                             "OperatingPoint.scaling(pair)); without one give Omega=")
        r = as_speeds(rpm, units, "rpm")
        return r, units.omega(r)
    om = as_speeds(Omega, units, "Omega")
    return units.speed(om), om


def start_state(model, y0=None) -> np.ndarray:
    """``y0``, or the model's static equilibrium, or the origin for a model without one."""
    if y0 is not None:
        return np.asarray(y0, dtype=float)
    try:
        return np.asarray(model.static_equilibrium, dtype=float)
    except ValueError:
        return np.zeros(model.dimension)


def steady_trajectory(model, Omega: float, y0=None, *, periods: int, transient: int,
                      samples_per_period: int):
    """The exact trajectory of ``model`` at ``Omega`` over ``periods`` periods after
    ``transient`` periods (``geardyn.simulate``), as ``(model at Omega, Trajectory)``."""
    periods = _checks.as_count(periods, "periods", 1)
    transient = _checks.as_count(transient, "transient", 0)
    mk = model.replace(Omega=float(Omega))
    tr = simulate(mk, start_state(mk, y0), periods, samples_per_period=samples_per_period,
                  transient=transient)
    return mk, tr


def period_of(traj) -> int:
    """The period (in excitation periods) of the trajectory's stroboscopic samples, 0 if none
    up to ``MAX_PERIOD`` (``geardyn.diagram.model_diagram.run_period``: any dimension)."""
    from ..diagram.model_diagram import run_period

    pts = np.ascontiguousarray(traj.poincare, dtype=float)
    if traj.status != 0 or not np.all(np.isfinite(pts)):
        return 0
    return int(run_period(pts, MAX_PERIOD, PERIOD_TOL))

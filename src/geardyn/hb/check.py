"""Harmonic balance checked against exact shooting.

``check`` starts ``geardyn.shoot`` (exact event-driven flow, saltation included) from the HB
state at ``tau = 0`` and reports the exact periodic orbit, its multipliers and the HB truncation
error: the largest state difference over the period (the exact trajectory from
``geardyn.simulate`` against the series at the same times) and the multiplier difference (the
two spectra matched by the permutation of least total distance).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .solution import HBSolution


@dataclass(frozen=True)
class HBCheck:
    """solution: the HB solution; orbit: the exact orbit (``PeriodicOrbit`` / ``ModelOrbit``);
    converged: shooting converged; state_error: ``max_tau |x_HB(tau) - x(tau)|_inf``;
    y0_error: the same at ``tau = 0``; multiplier_error: ``max_i |mu_HB,i - mu_i|`` (matched);
    stable_agrees: HB and exact stability agree."""

    solution: HBSolution
    orbit: object
    converged: bool
    state_error: float
    y0_error: float
    multiplier_error: float
    stable_agrees: bool

    def summary(self) -> str:
        return (f"HB H = {self.solution.H} vs shooting: state error {self.state_error:.3g}, "
                f"multiplier error {self.multiplier_error:.3g}, stability "
                f"{'agrees' if self.stable_agrees else 'DIFFERS'}"
                + ("" if self.converged else " (shooting did not converge)"))


def match_multipliers(a, b) -> float:
    """``min over permutations p of max_i |a_i - b_p(i)|`` (greedy beyond 7 multipliers)."""
    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    if len(a) != len(b):
        raise ValueError(f"multiplier counts differ: {len(a)} and {len(b)}")
    if len(a) <= 7:
        return float(min(np.max(np.abs(a - b[list(p)]))
                         for p in itertools.permutations(range(len(b)))))
    left, worst = list(range(len(b))), 0.0
    for z in a:
        j = min(left, key=lambda i: abs(z - b[i]))
        worst = max(worst, abs(z - b[j]))
        left.remove(j)
    return float(worst)


def check(solution: HBSolution, *, samples: int = 512) -> HBCheck:
    """The exact periodic orbit started from ``solution`` and the HB truncation error.

    Parameters
    ----------
    solution : a converged ``HBSolution`` (``geardyn.hb.solve`` or ``Branch.orbit(i)`` of an
        HB branch).
    samples : trajectory samples per forcing period for the state error.

    Returns
    -------
    HBCheck (``converged`` False when shooting does not converge; the errors are then inf).

    Examples
    --------
    >>> from geardyn.models import OneSidedStop
    >>> from geardyn.hb import solve
    >>> m = OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1.0,
    ...                  amplitude=0.1, Omega=1.0)
    >>> c = check(solve(m, H=20))
    >>> c.converged, c.state_error < 2e-3, c.multiplier_error < 1e-5
    (True, True, True)
    """
    from ..shooting import shoot
    from ..trajectory import simulate

    if not isinstance(solution, HBSolution):
        raise TypeError(f"check takes an HBSolution, got {type(solution).__name__}")
    model, n = solution.model, solution.period
    orbit = shoot(model, solution.y0, period=n)
    if not orbit.converged:
        return HBCheck(solution, orbit, False, math.inf, math.inf, math.inf, False)
    traj = simulate(model, orbit.y0, periods=n, samples_per_period=samples)
    err = float(np.max(np.abs(solution.state(traj.tau) - traj.y)))
    y0_err = float(np.max(np.abs(solution.y0 - orbit.y0)))
    merr = match_multipliers(solution.multipliers, orbit.multipliers)
    return HBCheck(solution, orbit, True, err, y0_err, merr,
                   bool(solution.stable) == bool(orbit.stable))

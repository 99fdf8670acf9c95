"""Lyapunov exponents of a trajectory of the gear model.

``lyapunov(model, y0, periods, transient)`` returns both exponents (per unit of dimensionless
time tau, largest first) from the exact tangent dynamics of the stroboscopic map: the product of
the per-period state-transition matrices with QR renormalisation every period.

Why the tangent dynamics are exact here: the backlash force ``f(y1)`` is continuous across the
switching surfaces ``y1 = +-b``; only its slope jumps.  At a transversal crossing the saltation
matrix ``S = I + (f+ - f-) n^T / (n^T f-)`` is therefore the identity, and the Jacobian of the
period map is the plain product of the regions' (exact, Taylor-tabulated) flow Jacobians between
the exactly located crossings.  No finite differences, no smoothing.  Grazing orbits (tangential
contact) are the only non-generic case: there the map is C^1 with a 3/2-power correction and the
exponents remain well defined.

Two checks hold for every trajectory and are part of the result: the exponents sum to the
trace ``-2 zeta cos(beta)`` (Liouville; ``sum_rule_error``), and, independently of the tangent
dynamics, ``lle_two_trajectories`` estimates the largest exponent from two nearby nonlinear
trajectories.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np

from . import _checks, limits
from .kernels import layout as L
from .kernels.lyapunov import lyapunov_batch, lyapunov_run, two_trajectory_lle
from .model import GearModel
from .stroboscopic import DEFAULT_BOUND, propagators

#: default cap on transient and averaging periods; lift it with ``max_periods=``
MAX_PERIODS = 1_000_000


@dataclass(frozen=True)
class LyapunovResult:
    """Result of ``lyapunov``.

    Attributes
    ----------
    exponents : (2,) both exponents per unit tau, largest first.
    history_periods : (k,) numbers of averaging periods at which the history was sampled.
    history : (k, 2) running estimates (per unit tau, largest first) after those periods.
    periods, transient : averaging periods actually completed and the transient discarded.
    period : the excitation period T (the exponents of the map per period are ``exponents T``).
    trace : ``-2 zeta cos(beta)``, the value the exponents must sum to.
    y_end : the final state; p, q : impacts over the averaging window.
    status : 0 ok, 1 divergent, 2 chattering (then ``exponents`` cover ``periods`` only, or NaN).
    """

    model: GearModel
    exponents: np.ndarray
    history_periods: np.ndarray = field(repr=False)
    history: np.ndarray = field(repr=False)
    periods: int
    transient: int
    period: float
    trace: float
    y_end: np.ndarray
    p: int
    q: int
    status: int

    @property
    def lle(self) -> float:
        """The largest exponent."""
        return float(self.exponents[0])

    @property
    def sum_rule_error(self) -> float:
        """``|lambda_1 + lambda_2 - (-2 zeta cos beta)|``."""
        return float(abs(self.exponents.sum() - self.trace))

    @property
    def ok(self) -> bool:
        return self.status == L.STATUS_OK


def _check_periods(periods, transient, max_periods, model=None, states=1, n_steps=None,
                   what="lyapunov"):
    periods = _checks.as_count(periods, "periods", 1)
    transient = _checks.as_count(transient, "transient", 0)
    max_periods = _checks.as_count(max_periods, "max_periods", 1)
    for name, v in (("periods", periods), ("transient", transient)):
        if v > max_periods:
            raise ValueError(f"{name} = {v} exceeds the limit max_periods = {max_periods}; "
                             f"pass max_periods= to lift it")
    if model is not None:
        limits.check_run(model, states, transient + periods, n_steps=n_steps, what=what)
    return periods, transient


def lyapunov(model: GearModel, y0, periods: int = 2000, transient: int = 500, *,
             history: int = 100, bound: float = DEFAULT_BOUND,
             max_periods: int = MAX_PERIODS, n_steps: int | None = None) -> LyapunovResult:
    """Both Lyapunov exponents of the trajectory from ``y0`` (one state of shape (2,)).

    ``transient`` periods are discarded, the exponents are averaged over ``periods`` periods
    (QR renormalisation every period) and the running estimate is kept at ``history`` evenly
    spaced points of the averaging window (the convergence history).
    """
    _checks.require_model(model)
    y, single = _checks.as_states(y0)
    if not single:
        raise ValueError(f"y0 must be one state of shape (2,), got shape {np.shape(y0)}; "
                         f"use lyapunov_batch for many")
    periods, transient = _check_periods(periods, transient, max_periods, model,
                                        n_steps=n_steps)
    history = _checks.as_count(history, "history", 1)
    bound = _checks.as_positive(bound, "bound")
    stride = max(1, periods // history)
    prop = propagators(model, n_steps)
    sums, n_done, hist, x_end, status, p, q = lyapunov_run(*prop.args, y[0], transient,
                                                           periods, stride, bound)
    T = model.period
    if n_done > 0:
        ex = np.sort(sums / (n_done * T))[::-1].copy()
    else:
        ex = np.full(2, np.nan)
    hp = stride * np.arange(1, hist.shape[0] + 1)
    keep = hp <= n_done
    hist = np.sort(hist[keep], axis=1)[:, ::-1].copy()
    return LyapunovResult(model=model, exponents=ex, history_periods=hp[keep], history=hist,
                          periods=int(n_done), transient=transient, period=T,
                          trace=model.trace, y_end=x_end, p=p, q=q, status=int(status))


def lyapunov_many(model: GearModel, y0, periods: int = 2000, transient: int = 500, *,
                  bound: float = DEFAULT_BOUND, max_periods: int = MAX_PERIODS,
                  n_steps: int | None = None):
    """Exponents of many trajectories (rows of ``y0``) in parallel.

    Returns ``(exponents (m, 2) largest first, status (m,))``; NaN rows did not complete any
    averaging period."""
    _checks.require_model(model)
    y, _ = _checks.as_states(y0)
    periods, transient = _check_periods(periods, transient, max_periods, model, len(y),
                                        n_steps, "lyapunov_many")
    bound = _checks.as_positive(bound, "bound")
    prop = propagators(model, n_steps)
    ex, _n_done, status = lyapunov_batch(*prop.args, y, transient, periods, bound)
    return np.sort(ex, axis=1)[:, ::-1].copy(), status


def lle_two_trajectories(model: GearModel, y0, periods: int = 2000, transient: int = 500, *,
                         d0: float = 1e-8, bound: float = DEFAULT_BOUND,
                         max_periods: int = MAX_PERIODS,
                         n_steps: int | None = None) -> float:
    """Largest exponent (per unit tau) from two nearby trajectories renormalised to distance
    ``d0`` every period (independent of the tangent dynamics; used to cross-check them)."""
    _checks.require_model(model)
    y, single = _checks.as_states(y0)
    if not single:
        raise ValueError(f"y0 must be one state of shape (2,), got shape {np.shape(y0)}")
    periods, transient = _check_periods(periods, transient, max_periods, model, 2, n_steps,
                                        "lle_two_trajectories")
    if isinstance(d0, bool) or not isinstance(d0, numbers.Real) or not 0 < d0 < 1:
        raise ValueError(f"d0 must be a real number in (0, 1), got {d0!r}")
    bound = _checks.as_positive(bound, "bound")
    prop = propagators(model, n_steps)
    lle, _n, _status = two_trajectory_lle(*prop.args, y[0], float(d0), transient, periods,
                                          bound)
    return float(lle)

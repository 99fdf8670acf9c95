r"""Lyapunov exponents of a trajectory of any model.

``lyapunov(model, y0, periods, transient)`` returns all d exponents (per unit of dimensionless
time tau, largest first) from the exact tangent dynamics of the stroboscopic map: the product of
the per-period state-transition matrices (saltation matrices included at every crossing, impact
and sliding transition) with QR renormalisation every period,

.. math::

    \lambda_i = \lim_{N\to\infty} \frac{1}{N T} \sum_{k=1}^{N} \ln |R^{(k)}_{ii}|,
    \qquad M_k Q_{k-1} = Q_k R^{(k)} .

The gear pair runs on its hand-unrolled kernels, which also keep the convergence history, the
end state and the impact counts; every other model on the generic kernels
(``geardyn.flow.lyapunov_flow``).

Why the tangent dynamics are exact for the gear pair: the backlash force ``f(y1)`` is
continuous across the switching surfaces ``y1 = +-b``; only its slope jumps.  At a transversal
crossing the saltation matrix ``S = I + (f+ - f-) n^T / (n^T f-)`` is therefore the identity,
and the Jacobian of the period map is the plain product of the regions' (exact,
Taylor-tabulated) flow Jacobians between the exactly located crossings.  No finite differences,
no smoothing.  Grazing orbits (tangential contact) are the only non-generic case: there the map
is C^1 with a 3/2-power correction and the exponents remain well defined.

Two checks hold and are part of the result: where every region shares one mean trace (no
resets), the exponents sum to it (Liouville; ``sum_rule_error``), and, independently of the
tangent dynamics, ``lle_two_trajectories`` estimates the gear pair's largest exponent from two
nearby nonlinear trajectories.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from . import _checks, limits
from .flow import lyapunov_flow
from .kernels import layout as L
from .kernels.lyapunov import lyapunov_batch, lyapunov_run, two_trajectory_lle
from .models.base import PiecewiseLinearModel
from .models.gear import GearModel
from .stroboscopic import DEFAULT_BOUND, propagators

#: default cap on transient and averaging periods; lift it with ``max_periods=``
MAX_PERIODS = 1_000_000


@dataclass(frozen=True)
class LyapunovResult:
    """Result of ``lyapunov``, for any model.

    Attributes
    ----------
    model : PiecewiseLinearModel
        The model.
    exponents : ndarray, shape (d,)
        All exponents per unit tau, largest first (NaN where no averaging period completed).
    history_periods : ndarray, shape (k,)
        Numbers of averaging periods at which the running estimate was sampled (the gear pair:
        ``history`` evenly spaced points; other models: the end of the window only).
    history : ndarray, shape (k, d)
        The running estimates at those periods (per unit tau, largest first).
    periods, transient : int
        Averaging periods actually completed, and the transient discarded.
    period : float
        The excitation period T (the exponents of the map per period are ``exponents * T``).
    trace : float
        The mean trace every region shares, the value the exponents must sum to (NaN where the
        regions' traces differ or the model has resets: no sum rule).
    y_end : ndarray, shape (d,) or None
        The final state (the gear pair's kernels; None for other models).
    p, q : int or None
        The gear pair's impacts over the averaging window (None for other models).
    status : int
        0 ok, 1 divergent, 2 chattering / too many events (then ``exponents`` cover
        ``periods`` only, or are NaN); the kernels' status codes.
    """

    model: PiecewiseLinearModel
    exponents: np.ndarray
    history_periods: np.ndarray = field(repr=False)
    history: np.ndarray = field(repr=False)
    periods: int
    transient: int
    period: float
    trace: float
    y_end: np.ndarray | None
    p: int | None
    q: int | None
    status: int

    @property
    def lle(self) -> float:
        """The largest exponent."""
        return float(self.exponents[0])

    @property
    def sum_rule_error(self) -> float:
        """``|sum_i lambda_i - trace|`` (NaN where the model has no common trace)."""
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


def lyapunov(model: PiecewiseLinearModel, y0, periods: int = 2000, transient: int = 500, *,
             history: int = 100, bound: float = DEFAULT_BOUND,
             max_periods: int = MAX_PERIODS, n_steps: int | None = None) -> LyapunovResult:
    """All Lyapunov exponents of the trajectory from one state of any model.

    ``transient`` periods are discarded, then the exponents are averaged over ``periods``
    periods of the exact tangent dynamics with QR renormalisation every period.

    Parameters
    ----------
    model : PiecewiseLinearModel
        Any model (``GearModel`` or one written with the contract of ``geardyn.models.base``).
    y0 : array_like, shape (d,)
        The initial state.
    periods : int
        Averaging periods (>= 1).
    transient : int
        Periods discarded first (>= 0).
    history : int
        Points of the convergence history kept (the gear pair's kernels; >= 1).
    bound : float
        A trajectory leaving ``|y| <= bound`` is divergent (status 1).
    max_periods : int
        The cap on ``periods`` and ``transient`` (pass a larger one to lift it).
    n_steps : int, optional
        Grid steps per period (default: ``geardyn.limits.default_steps``).

    Returns
    -------
    LyapunovResult
        The d exponents (largest first), the convergence history, the sum-rule trace and the
        status.

    Raises
    ------
    ValueError
        ``y0`` is not one finite state of the model's dimension; a count is out of range; the
        run exceeds ``max_memory`` / ``max_work`` (``geardyn.limits``).
    TypeError
        ``model`` is not a model, or a count is not an integer.

    Examples
    --------
    >>> import geardyn
    >>> res = geardyn.lyapunov(geardyn.GearModel.seed_study(Omega=0.8), [0.8, 0.0],
    ...                        periods=200, transient=100)
    >>> res.exponents.shape, res.ok, res.sum_rule_error < 1e-12
    ((2,), True, True)
    >>> from geardyn.models import TwoClearance
    >>> res = geardyn.lyapunov(TwoClearance(), [0.1, 0.0, 0.0, 0.0], periods=50, transient=10)
    >>> res.exponents.shape, res.ok
    ((4,), True)
    """
    if not _checks.has_fast_path(model):
        return _lyapunov_generic(model, y0, periods, transient, bound, max_periods, n_steps)
    y, single = _checks.as_states(y0)
    if not single:
        raise ValueError(f"y0 must be one state of shape (2,), got shape {np.shape(y0)}; "
                         f"use lyapunov_many for many")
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


def _lyapunov_generic(model, y0, periods, transient, bound, max_periods, n_steps):
    """``lyapunov`` of a model without the fast path: the generic kernels' spectrum."""
    if not isinstance(model, PiecewiseLinearModel):
        raise TypeError(f"model must be a geardyn model (a PiecewiseLinearModel), got "
                        f"{type(model).__name__}")
    periods, transient = _check_periods(periods, transient, max_periods)
    bound = _checks.as_positive(bound, "bound")
    ex, status = lyapunov_flow(model, y0, periods, transient, bound=bound, n_steps=n_steps)
    ok = status == L.STATUS_OK
    trace = model.description.common_trace()
    return LyapunovResult(model=model, exponents=ex.copy(),
                          history_periods=np.array([periods] if ok else [], dtype=int),
                          history=ex[None, :].copy() if ok else np.empty((0, ex.size)),
                          periods=periods if ok else 0, transient=transient,
                          period=model.period, trace=math.nan if trace is None else trace,
                          y_end=None, p=None, q=None, status=int(status))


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

"""The exact stroboscopic (Poincaré, period-T) map of a ``GearModel``.

``strobe(model, y0, periods)`` is the front end; ``Propagators`` (cached per model and grid)
holds the exact region propagators that every compiled consumer uses.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import _checks, limits

# the grid rules (largest step, Taylor degrees, tail tolerance) are the generic flow's
from .flow import (
    DEFAULT_BOUND,
    TAIL_TOLERANCE,
    TAYLOR_DEGREES,
    default_steps,
    strobe_flow,
)
from .kernels import layout as L
from .kernels.periodmap import orbit_map, strobe_batch
from .kernels.tables import build_tables
from .models.gear import GearModel


@dataclass(frozen=True, eq=False)
class Propagators:
    """Exact affine step propagators of the three regions on a uniform grid of one period.

    ``coef[k, r, n]`` are the Taylor coefficients (in theta = (tau - tau_k) / h) of the 2x3
    matrix ``[Phi | c]`` of step ``k`` in region ``r``; ``endmap[k, r]`` is its value at the
    step end.  See ``geardyn.kernels.tables``.
    """

    model: GearModel
    coef: np.ndarray
    endmap: np.ndarray
    h: float
    n_steps: int
    tail: float

    @property
    def args(self):
        """The positional kernel arguments ``(coef, endmap, h, b)``."""
        return self.coef, self.endmap, self.h, self.model.b


@lru_cache(maxsize=128)
def propagators(model: GearModel, n_steps: int | None = None) -> Propagators:
    """Build (and cache) the propagators of ``model`` on ``n_steps`` steps per period.

    The lowest Taylor degree of ``TAYLOR_DEGREES`` whose last two coefficients are below
    ``TAIL_TOLERANCE`` (relative to the step map) is used; if none is, the step count is
    doubled (large damping or stiffness need shorter steps).  The size of every table is
    checked against ``geardyn.limits`` before it is built.
    """
    _checks.require_model(model)
    n = default_steps(model) if n_steps is None else _checks.as_count(n_steps, "n_steps", 2)
    limits.check_model(model, n)
    params = model.params
    while True:
        for degree in TAYLOR_DEGREES:
            limits.check_memory(limits.propagator_bytes(n, degree),
                                f"the exact propagators at Omega = {model.Omega:g} ({n} steps "
                                f"per period, Taylor degree {degree})")
            coef, endmap, h, tail = build_tables(params, n, degree)
            if not (np.isfinite(tail) and np.isfinite(endmap).all()):
                raise ValueError(f"cannot build finite propagators for {model}: the Taylor "
                                 f"coefficients overflow (Omega = {model.Omega:g})")
            if tail <= TAIL_TOLERANCE:
                return Propagators(model, coef, endmap, float(h), n, float(tail))
        if n > 1_000_000:
            raise ValueError(f"cannot build accurate propagators for {model}: Taylor tail "
                             f"{tail:.2e} on {n} steps per period")
        n *= 2


@dataclass(frozen=True)
class StrobeResult:
    """Result of ``strobe``.  Arrays have a leading batch axis unless a single state was given.

    Attributes
    ----------
    y : end states, shape (2,) or (m, 2).
    poincare : states after each of the last ``record`` periods, (record, 2) or (m, record, 2).
    monodromy : product of the state-transition matrices over all periods, or None.
    p, q : impacts (entries into y1 > b and into y1 < -b) over all periods.
    y1_min, y1_max : extrema of y1 over all periods (exact turning points included); NaN in
        the lean map mode.
    status : 0 ok, 1 divergent (left ``|y| <= bound``), 2 chattering (too many events per step).
    """

    y: np.ndarray
    poincare: np.ndarray
    monodromy: np.ndarray | None
    p: np.ndarray
    q: np.ndarray
    y1_min: np.ndarray
    y1_max: np.ndarray
    status: np.ndarray

    @property
    def divergent(self):
        return self.status == L.STATUS_DIVERGENT


def check_lean(lean) -> bool:
    """``lean`` as a bool (the lean map mode switch), or a TypeError naming it."""
    if not isinstance(lean, (bool, np.bool_)):
        raise TypeError(f"lean must be True or False, got {lean!r}")
    return bool(lean)


def strobe(model: GearModel, y0, periods: int = 1, *, monodromy: bool = False,
           record: int = 0, bound: float = DEFAULT_BOUND,
           n_steps: int | None = None, lean: bool = False) -> StrobeResult:
    """Apply the stroboscopic map ``P: y(0) -> y(T)`` ``periods`` times, exactly.

    The map of ``x' = A_r(tau) x + g_r(tau)`` in each region ``r`` of the model, every crossing,
    turning point, impact, sticking and sliding transition located exactly (no step-size
    control), with the Jacobian of ``P^periods`` (saltation matrices included) on request.
    Batches run in parallel over states.

    Parameters
    ----------
    model : PiecewiseLinearModel
        ``GearModel`` (hand-unrolled kernels) or any model of ``geardyn.models`` (the generic
        flow, ``geardyn.flow.strobe_flow``).
    y0 : array_like, shape (d,) or (m, d)
        One state or a batch of states on the section ``tau = 0``.
    periods : int
        Number of map iterations (>= 1).
    monodromy : bool
        Also return the Jacobian of ``P^periods`` (the product of the state-transition
        matrices).
    record : int
        Keep the states after each of the last ``record`` periods (``0 <= record <= periods``).
    bound : float
        Trajectories leaving ``|y_i| <= bound`` stop and are flagged divergent.
    n_steps : int, optional
        Grid steps per period (default: ``geardyn.limits.default_steps``).
    lean : bool
        The gear pair's lean map mode for brute-force work: crossings located exactly as
        always, turning points only where a bound says the extremum may reach ``y1 = +-b``;
        states, monodromy, impacts and status as the full map, ``y1_min`` / ``y1_max`` NaN.
        Other models ignore it.

    Returns
    -------
    StrobeResult or geardyn.flow.FlowResult
        End states, recorded Poincare points, monodromy (or None), event counts and status per
        state (the gear pair: ``StrobeResult``; other models: ``FlowResult`` with per-surface
        statistics).

    Raises
    ------
    ValueError
        A state of the wrong shape or not finite; ``record > periods``; the run exceeds
        ``max_memory`` / ``max_work`` (``geardyn.limits``).
    TypeError
        A count that is not an integer, ``lean`` not a bool.

    Examples
    --------
    >>> import numpy as np, geardyn
    >>> m = geardyn.GearModel.seed_study(Omega=0.8)
    >>> res = geardyn.strobe(m, [0.8, 0.0], periods=50, monodromy=True)
    >>> res.y.shape, res.monodromy.shape, int(res.status)
    ((2,), (2, 2), 0)
    >>> # Liouville: det M = exp(trace * periods * T)
    >>> bool(np.isclose(np.linalg.det(res.monodromy), np.exp(m.trace * 50 * m.period)))
    True
    """
    lean = check_lean(lean)
    if not _checks.has_fast_path(model):
        return strobe_flow(model, y0, periods, monodromy=monodromy, record=record, bound=bound,
                           n_steps=n_steps)
    states, single = _checks.as_states(y0)
    periods = _checks.as_count(periods, "periods", 1)
    record = _checks.as_count(record, "record", 0)
    if record > periods:
        raise ValueError(f"record must be <= periods ({periods}), got {record}")
    bound = _checks.as_positive(bound, "bound")
    prop = propagators(model, n_steps)  # checks the size of its tables
    m = len(states)
    limits.check_run(model, m, periods, what="strobe", steps=prop.n_steps,
                     record_bytes=m * (16.0 * record + 16.0 + 32.0 + 8.0 * L.N_STATS))
    y_end, poin, mono, st = strobe_batch(*prop.args, states, periods, record, bool(monodromy),
                                         bound, lean)
    p = st[:, L.ST_P].astype(np.int64)
    q = st[:, L.ST_Q].astype(np.int64)
    status = st[:, L.ST_STATUS].astype(np.int64)
    fields = [y_end, poin, mono if monodromy else None, p, q, st[:, L.ST_YMIN],
              st[:, L.ST_YMAX], status]
    if single:
        fields = [f if f is None else f[0] for f in fields]
    return StrobeResult(*fields)


def map_orbit(model: GearModel, y0: np.ndarray, periods: int, *, monodromy: bool = True,
              bound: float = DEFAULT_BOUND, log_capacity: int = 4096,
              n_steps: int | None = None):
    """Single-trajectory map with the full event log (turning points and crossings).

    Returns the raw kernel tuple ``(y_end, jac, stats, log, poincare)``; used by shooting and
    continuation (which need the turning points for grazing distances).
    """
    prop = propagators(model, n_steps)  # checks the size of its tables
    limits.check_run(model, 1, periods, what="the orbit map", steps=prop.n_steps,
                     record_bytes=16.0 * periods + 32.0 * log_capacity)
    return orbit_map(*prop.args, np.ascontiguousarray(y0, dtype=float), periods,
                     monodromy, bound, log_capacity)

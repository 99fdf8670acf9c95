"""The exact flow of any ``PiecewiseLinearModel``: propagator tables, the stroboscopic map,
dense trajectories and the Lyapunov spectrum, on the generic kernels ``geardyn.kernels.pwl``.

``flow_tables(model)`` builds (and caches) the kernel tuple from the model's description;
``strobe_flow``, ``orbit_flow``, ``sample_flow`` and ``lyapunov_flow`` are the front ends the
public analyses (``geardyn.strobe``, ``shoot``, ``simulate``, ``lyapunov``) call for every model
that has no hand-written fast path.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import _checks, limits
from .kernels.pwl import flow as K
from .kernels.pwl.tables import (
    build_rates,
    build_surface_tables,
    build_tables,
    surface_normal_classes,
)
from .limits import default_steps
from .models.base import Description, PiecewiseLinearModel

#: Taylor degrees tried (lowest first; the first whose tail is below TAIL_TOLERANCE is used) --
#: the rules of every model's grid (with limits.MAX_STEP / MIN_STEPS), the fast path included
TAYLOR_DEGREES = (12, 14, 16, 18, 20, 24, 28)
TAIL_TOLERANCE = 1e-16
DEFAULT_BOUND = 1e6

#: names of the event kinds in the generic event log (column 1)
EVENT_NAMES = {
    K.EV_TURNING: "turning point of a surface function",
    K.EV_CROSSING: "crossing",
    K.EV_IMPACT: "impact (reset)",
    K.EV_STICK: "sticking starts (at the accumulation point after a chatter sequence)",
    K.EV_RELEASE: "release from the stop",
    K.EV_CHATTER: "chatter sequence accumulated (its last resolved impact)",
    K.EV_SLIDE: "sliding starts (Filippov motion on the surface)",
    K.EV_SLIDE_EXIT: "sliding ends (one side's field turns tangent)",
}

STATUS_TEXT = {
    K.STATUS_OK: "ok",
    K.STATUS_DIVERGENT: "trajectory diverged",
    K.STATUS_EVENT_OVERFLOW: "too many events in one step",
    K.STATUS_FORBIDDEN: "reached a region the model does not declare",
    K.STATUS_SLIDING_UNSUPPORTED: "needs sliding on a surface whose field jump is not along one "
                                  "direction (unsupported)",
}


def require_pwl_model(model) -> PiecewiseLinearModel:
    if not isinstance(model, PiecewiseLinearModel):
        raise TypeError("model must be a geardyn.models.PiecewiseLinearModel (or GearModel), got "
                        f"{type(model).__name__}")
    return model


@dataclass(frozen=True, eq=False)
class FlowTables:
    """The kernel tuple ``P`` of a model on ``n_steps`` steps per period (see
    ``geardyn.kernels.pwl.flow``) and the description it was built from."""

    model: PiecewiseLinearModel
    description: Description
    P: tuple
    n_steps: int
    degree: int
    tail: float


#: the degree the last table of each model class needed: the search starts there
_LAST_DEGREE: dict = {}


def lowest_degree(harm, omega, n, hint=None):
    """``(degree, tables)`` for the lowest of ``TAYLOR_DEGREES`` whose tail is below
    ``TAIL_TOLERANCE`` on ``n`` steps per period, or None.  The search starts at ``hint`` (the
    degree a similar model needed) and moves down while the next lower degree still passes, or
    up while it fails, so it returns the same degree as scanning upwards from the lowest (the
    passing degrees are the ones from some degree on) with about two builds instead of up to
    seven for stiff models."""
    degrees = TAYLOR_DEGREES
    start = degrees.index(hint) if hint in degrees else 0
    built = {}

    def passes(j):
        if j not in built:
            built[j] = build_tables(harm, omega, n, degrees[j])
        return built[j][3] <= TAIL_TOLERANCE

    j = start
    if passes(j):
        while j > 0 and passes(j - 1):
            j -= 1
        return degrees[j], built[j]
    while j + 1 < len(degrees):
        j += 1
        if passes(j):
            return degrees[j], built[j]
    return None


@lru_cache(maxsize=64)
def flow_tables(model: PiecewiseLinearModel, n_steps: int | None = None) -> FlowTables:
    """Build (and cache) the exact step propagators of every region of ``model``; the lowest
    Taylor degree whose tail is below ``TAIL_TOLERANCE`` is used, else the step count doubles."""
    require_pwl_model(model)
    desc = model.description
    n = default_steps(model) if n_steps is None else _checks.as_count(n_steps, "n_steps", 2)
    limits.check_model(model, n)
    harm = np.ascontiguousarray(desc.harmonics)
    while True:
        found = lowest_degree(harm, desc.Omega, n, _LAST_DEGREE.get(type(model)))
        if found is not None:
            degree, (coef, endmap, h, tail) = found
            _LAST_DEGREE[type(model)] = degree
            break
        if n > 1_000_000:
            raise ValueError(f"cannot build accurate propagators for {model}: no Taylor degree "
                             f"of {TAYLOR_DEGREES} reaches the tail tolerance on {n} steps per "
                             "period")
        n *= 2
    if not np.all(np.isfinite(endmap)):
        raise ValueError(f"the step maps of {type(model).__name__} at Omega = {model.Omega:g} "
                         "are not finite (coefficients or Omega too large)")
    rates = build_rates(harm, desc.normals, desc.Omega, n)
    signs_all = np.ascontiguousarray(desc.signs[desc.stick_of[:, 2]])
    normals = np.ascontiguousarray(desc.normals)
    first, unique = surface_normal_classes(normals)
    stab = build_surface_tables(coef, normals, first, unique)
    P = (coef, endmap, rates, desc.normals, desc.offsets, desc.lookup, signs_all, harm,
         desc.resets, desc.reset_velocity, desc.sticking, desc.stick_of,
         np.array([h, desc.Omega]), stab, first, unique, desc.sliding,
         np.ascontiguousarray(desc.slide_projection))
    return FlowTables(model, desc, P, n, degree, float(tail))


# -- statistics -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class FlowStats:
    """Per-trajectory statistics over the mapped periods (leading batch axis for batches).

    crossings (..., m, 2): crossings of surface i in direction -1 (column 0) and +1 (column 1),
        every resolved impact included; s_min, s_max (..., m): the range of ``n_i . x - c_i``
        over the periods (step ends, exact turning points and event states: a crossing,
        impact, sticking or release lies on its surface, distance 0, and the other surfaces
        take their values there and after a reset); grazing (..., m): ``n_i . x - c_i`` at the
        turning point of that surface function nearest to the surface (1e300 if none);
        chatter_impacts (..., m, 2): the resolved impacts (in ``crossings``) that belong to a
        chatter sequence, the uninterrupted run of impacts on one stop that ends in sticking
        (how many are resolved before the accumulation point depends on the resolution, so
        labels count the sequence instead); chatter (..., m): chatter sequences per surface;
        sticking (...): sticking phases entered; chatter_cut (...): chatter sequences whose
        accumulation point was computed (the name of the counter of the earlier chatter cut);
        sliding (...): sliding phases entered; status (...): 0 ok, 1 divergent, 2 event
        overflow, 3 undeclared region.
    """

    crossings: np.ndarray
    s_min: np.ndarray
    s_max: np.ndarray
    grazing: np.ndarray
    chatter_impacts: np.ndarray
    chatter: np.ndarray
    sticking: np.ndarray
    chatter_cut: np.ndarray
    sliding: np.ndarray
    status: np.ndarray

    @classmethod
    def from_kernel(cls, st: np.ndarray, m: int) -> FlowStats:
        """Split the kernel's statistics vector (layout: ``n_stats`` and the ``st_*`` helpers
        of ``geardyn.kernels.pwl.flow``)."""
        st = np.asarray(st)
        lead = st.shape[:-1]

        def block(start, n):
            return st[..., start: start + n]

        return cls(crossings=block(K.st_cross(0, -1), 2 * m).reshape(*lead, m, 2)
                   .astype(np.int64),
                   s_min=block(K.st_smin(m, 0), m), s_max=block(K.st_smax(m, 0), m),
                   grazing=block(K.st_graze(m, 0), m),
                   chatter_impacts=block(K.st_chrun(m, 0, -1), 2 * m).reshape(*lead, m, 2)
                   .astype(np.int64),
                   chatter=block(K.st_chseq(m, 0), m).astype(np.int64),
                   sticking=st[..., K.st_stick(m)].astype(np.int64),
                   chatter_cut=st[..., K.st_chatter(m)].astype(np.int64),
                   sliding=st[..., K.st_slide(m)].astype(np.int64),
                   status=st[..., K.st_status(m)].astype(np.int64))

    @property
    def isolated_crossings(self) -> np.ndarray:
        """``crossings`` without the impacts of chatter sequences (independent of how many of
        a sequence's impacts were resolved before its accumulation point)."""
        return self.crossings - self.chatter_impacts

    def label_counts(self, events) -> tuple:
        """The counts of the ``(surface, direction)`` label events (batch: arrays); impacts of
        chatter sequences are not counted (``named_counts`` counts the sequences)."""
        iso = self.isolated_crossings
        return tuple(iso[..., i, 1 if direction > 0 else 0] for i, direction in events)

    def named_counts(self) -> tuple:
        """``(("ch", chatter sequences), ("sl", sliding phases))``: the event kinds an orbit
        label names after its counts (batch: arrays)."""
        return (("ch", self.chatter.sum(axis=-1)), ("sl", self.sliding))


@dataclass(frozen=True)
class FlowResult:
    """Result of ``strobe_flow``: end states ``y``, Poincaré points ``poincare`` (last
    ``record`` periods), ``monodromy`` (or None) and ``stats`` (:class:`FlowStats`)."""

    y: np.ndarray
    poincare: np.ndarray
    monodromy: np.ndarray | None
    stats: FlowStats

    @property
    def status(self):
        return self.stats.status


def as_model_states(model, y0, name="y0"):
    """States of shape (d,) or (n, d) for ``model`` (float64, finite, C-contiguous)."""
    d = model.dimension
    if np.iscomplexobj(np.asarray(y0)):
        raise TypeError(f"{name} must be real, got complex values")
    try:
        arr = np.asarray(y0, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of floats of shape ({d},) or (n, {d}), got "
                        f"{y0!r}") from exc
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != d or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape ({d},) or (n, {d}) for the {d}-state "
                         f"{type(model).__name__}, got shape {np.shape(y0)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return np.ascontiguousarray(arr), single


def strobe_flow(model, y0, periods: int = 1, *, monodromy: bool = False, record: int = 0,
                bound: float = DEFAULT_BOUND, n_steps: int | None = None) -> FlowResult:
    """The stroboscopic map ``P^periods`` of any model, exactly, for one state or a batch."""
    require_pwl_model(model)
    states, single = as_model_states(model, y0)
    periods = _checks.as_count(periods, "periods", 1)
    record = _checks.as_count(record, "record", 0)
    if record > periods:
        raise ValueError(f"record must be <= periods ({periods}), got {record}")
    bound = _checks.as_positive(bound, "bound")
    tab = flow_tables(model, n_steps)
    limits.check_run(model, len(states), periods, steps=tab.n_steps, what="strobe",
                     record_bytes=8.0 * len(states) * (record + model.dimension + 1)
                     * model.dimension)
    y, poin, mono, st = K.strobe_batch(tab.P, states, periods, record, bool(monodromy), bound)
    stats = FlowStats.from_kernel(st[0] if single else st, tab.description.n_surfaces)
    if single:
        return FlowResult(y[0], poin[0], mono[0] if monodromy else None, stats)
    return FlowResult(y, poin, mono if monodromy else None, stats)


def orbit_flow(model, y0, periods: int, *, monodromy: bool = True, bound: float = DEFAULT_BOUND,
               log_capacity: int = 4096, n_steps: int | None = None):
    """One trajectory over ``periods`` periods with its event log:
    ``(y_end, jac, FlowStats, log, poincare)``; log rows ``(tau, kind, surface, rate, x...)``
    with the ``EV_*`` kinds of ``geardyn.kernels.pwl.flow``."""
    tab = flow_tables(model, n_steps)
    x, jac, st, log, poin, _ = K.orbit_map(tab.P, np.ascontiguousarray(y0, dtype=float),
                                           int(periods), bool(monodromy), float(bound),
                                           int(log_capacity))
    return x, jac, FlowStats.from_kernel(st, tab.description.n_surfaces), log, poin


def sample_flow(model, y0, periods: int, *, bound: float = DEFAULT_BOUND,
                log_capacity: int = 4096, n_steps: int | None = None,
                tables: FlowTables | None = None):
    """Exact states at every grid point: ``(tau, states, n_done, FlowStats, log)`` (on
    ``tables`` when given, e.g. a dense grid built outside the cache)."""
    tab = flow_tables(model, n_steps) if tables is None else tables
    states, n_done, st, log = K.sample_trajectory(tab.P, np.ascontiguousarray(y0, dtype=float),
                                                  int(periods), float(bound), int(log_capacity))
    tau = np.arange(states.shape[0]) * tab.P[12][0]
    return tau, states, int(n_done), FlowStats.from_kernel(st, tab.description.n_surfaces), log


def lyapunov_flow(model, y0, periods: int = 2000, transient: int = 500, *,
                  bound: float = DEFAULT_BOUND, n_steps: int | None = None):
    """All d Lyapunov exponents (per unit tau) of the trajectory from ``y0``:
    ``(exponents sorted decreasing, status)``."""
    require_pwl_model(model)
    states, single = as_model_states(model, y0)
    if not single:
        raise ValueError(f"y0 must be one state of shape ({model.dimension},)")
    periods = _checks.as_count(periods, "periods", 1)
    transient = _checks.as_count(transient, "transient", 0)
    tab = flow_tables(model, n_steps)
    limits.check_run(model, 1, transient + periods, steps=tab.n_steps, what="lyapunov_spectrum")
    ex, status = K.lyapunov_spectrum(tab.P, states[0], transient, periods, float(bound))
    return np.sort(ex)[::-1], int(status)

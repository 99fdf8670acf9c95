"""The settings of a gear-pair bifurcation diagram: validated once, hashed for resumable stores.

``make_settings`` turns the arguments of ``bifurcation_diagram`` into a frozen
``DiagramSettings`` (values, initial conditions, sweeps and their starts, run lengths, the
period rule and the chunking), refusing before anything is allocated a diagram whose results
or work exceed ``geardyn.limits`` (``check_resources``).  ``initial_conditions`` builds the
grid (or random set) of initial conditions in a box of ``(y1, y2)``; ``rest_starts`` the
sweeps' default first states (the static equilibrium).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from .. import _checks, limits
from .._checks import as_choice, as_real
from ..models.gear import PARAMETERS, GearModel
from ..stroboscopic import DEFAULT_BOUND, check_lean
from .classify import PERIOD_TOL

#: default limit on transient periods (lift with ``max_transient=``)
MAX_TRANSIENT = 100_000
KINDS = ("grid", "up", "down")


@dataclass(frozen=True)
class DiagramSettings:
    """Everything that determines the computed runs (hashed for resumable stores)."""

    model: GearModel
    param: str
    values: tuple
    ics: tuple
    sweeps: tuple
    sweep_start: tuple
    transient: int
    record: int
    lle_periods: int
    grid_lle_periods: int
    max_period: int
    period_tol: float
    settle_tol: float
    bound: float
    chunk: int
    lean: bool = False

    @property
    def n_values(self) -> int:
        return len(self.values)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_values // self.chunk)

    def chunk_slice(self, c: int) -> slice:
        return slice(c * self.chunk, min((c + 1) * self.chunk, self.n_values))

    def model_at(self, value: float) -> GearModel:
        return self.model.replace(**{self.param: value})

    def nominal_work(self) -> int:
        """Trajectory-periods a brute-force run (no early settling) integrates."""
        g = len(self.ics) * (self.transient + max(self.record, self.grid_lle_periods))
        s = len(self.sweeps) * (self.transient + max(self.record, self.lle_periods))
        return self.n_values * (g + s)


def default_box(model: GearModel):
    """Default box of initial conditions: ``y1`` in ``[-b - 0.5, b + 1.5]``, ``y2`` in
    ``[-1.5, 1.5]`` (covers the free-flight gap and both contact sides)."""
    return ((-model.b - 0.5, model.b + 1.5), (-1.5, 1.5))


def initial_conditions(model: GearModel, grid=(5, 5), box=None, random: int | None = None,
                       seed: int = 0) -> np.ndarray:
    """A ``grid[0] x grid[1]`` grid (or ``random`` uniform points) in ``box`` (rows (y1, y2))."""
    box = default_box(model) if box is None else box
    try:
        (a0, a1), (b0, b1) = box
        a0, a1, b0, b1 = (float(v) for v in (a0, a1, b0, b1))
    except (TypeError, ValueError) as exc:
        raise TypeError(f"box must be ((y1_lo, y1_hi), (y2_lo, y2_hi)), got {box!r}") from exc
    if not all(math.isfinite(v) for v in (a0, a1, b0, b1)) or not (a0 < a1 and b0 < b1):
        raise ValueError(f"box must be finite with lo < hi on both axes, got {box!r}")
    if random is not None:
        n = _checks.as_count(random, "random", 1)
        rng = np.random.default_rng(_checks.as_count(seed, "seed", 0))
        return np.column_stack((rng.uniform(a0, a1, n), rng.uniform(b0, b1, n)))
    try:
        n1, n2 = grid
    except (TypeError, ValueError) as exc:
        raise TypeError(f"grid must be a pair of counts (n_y1, n_y2), got {grid!r}") from exc
    n1 = _checks.as_count(n1, "grid[0]", 1)
    n2 = _checks.as_count(n2, "grid[1]", 1)
    g1 = np.linspace(a0, a1, n1) if n1 > 1 else np.array([0.5 * (a0 + a1)])
    g2 = np.linspace(b0, b1, n2) if n2 > 1 else np.array([0.5 * (b0 + b1)])
    Y1, Y2 = np.meshgrid(g1, g2, indexing="ij")
    return np.column_stack((Y1.ravel(), Y2.ravel()))


def rest_starts(model, param, vals, sweeps) -> list:
    """The default first state of each sweep (``"up"`` / ``"down"``): the model's static
    equilibrium at the sweep's first value of ``param`` (``vals[0]`` / ``vals[-1]``), the
    origin where the model has none."""
    d = model.dimension
    return [np.asarray(getattr(model.replace(**{param: float(vals[0] if s == "up" else vals[-1])}),
                               "static_equilibrium", np.zeros(d)), dtype=float)
            for s in sweeps]


def check_values(values, name: str = "values") -> np.ndarray:
    """A non-empty, finite, strictly increasing 1-D array of floats."""
    arr = _checks.as_float_array(values, name, "a 1-D sequence of real numbers")
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(arr)):
        bad = float(arr[~np.isfinite(arr)][0])
        raise ValueError(f"{name} must be finite, got {bad!r} at index "
                         f"{int(np.flatnonzero(~np.isfinite(arr))[0])}")
    if arr.size > 1 and not np.all(np.diff(arr) > 0):
        i = int(np.flatnonzero(np.diff(arr) <= 0)[0])
        raise ValueError(f"{name} must be strictly increasing (sweeps run in this order, the "
                         f"down sweep in reverse), got {arr[i]!r} then {arr[i + 1]!r} at index "
                         f"{i}")
    return arr


def check_param(param) -> str:
    return as_choice(param, "param", PARAMETERS, "a GearModel field name (str)", "parameter")


#: bytes held per run, value and recorded period (y1, y2 in the results and the assembled
#: dataset) and per run and value (labels, exponents, counts, diagnostics)
RECORD_BYTES = 32
RUN_BYTES = 256


#: ``scheduler="auto"`` (the default of ``bifurcation_diagram`` and ``parameter_plane``) runs the
#: dask scale-out on a LocalCluster when a diagram or plane needs at least this many grid steps
#: (about a minute of one core at the gear pair's ~60 M steps/s; a LocalCluster takes ~6 s to
#: start), and in this process below it.  Both give bit-identical results.
AUTO_CLUSTER_STEPS = 5e9


def work_steps(s: DiagramSettings) -> float:
    """Grid steps of all runs of the diagram ``s`` (the count ``check_resources`` limits)."""
    window = max(s.record, s.lle_periods, s.grid_lle_periods)
    return (limits.total_steps(s.model, s.param, s.values) * (len(s.ics) + len(s.sweeps))
            * (s.transient + window))


def auto_scheduler(scheduler, steps: float):
    """``scheduler`` itself, or for ``"auto"``: ``"local"`` from ``AUTO_CLUSTER_STEPS`` grid steps
    of work on, else None (this process)."""
    if isinstance(scheduler, str) and scheduler == "auto":
        return "local" if steps >= AUTO_CLUSTER_STEPS else None
    return scheduler


def check_resources(model, param, vals, n_runs, transient, record, window, rows=1,
                    what="the bifurcation diagram") -> None:
    """Refuse, before anything is allocated or written, a diagram (``rows`` of them) whose
    propagators, results or work exceed ``geardyn.limits``."""
    limits.check_range(model, param, vals, what)
    nv = len(vals) * rows
    limits.check_memory(nv * n_runs * (RECORD_BYTES * float(record) + RUN_BYTES),
                        f"{what} ({nv} values x {n_runs} runs x record = {record})")
    steps = limits.total_steps(model, param, vals) * rows
    limits.check_work(steps * n_runs * (transient + window),
                      f"{what} ({nv} values x {n_runs} runs x {transient + window} periods x "
                      f"{steps / nv:.0f} steps per period on average)")


def make_settings(model, param, values, *, ics=None, grid=(5, 5), box=None, random=None,
                  seed=0, sweeps=("up", "down"), sweep_start=None, transient=500, record=128,
                  lle_periods=1000, grid_lle_periods=None, max_period=64, period_tol=PERIOD_TOL,
                  settle_tol=1e-10, bound=DEFAULT_BOUND, chunk=64,
                  max_transient=MAX_TRANSIENT, lean=False,
                  what: str = "the bifurcation diagram") -> DiagramSettings:
    """Validate the arguments of ``bifurcation_diagram`` (see there) into settings; ``what``
    names the diagram in a refusal by ``geardyn.limits``."""
    _checks.require_model(model)
    param = check_param(param)
    vals = check_values(values)
    for v in (vals[0], vals[-1]):  # the model validates the range of the parameter
        model.replace(**{param: float(v)})
    transient = _checks.as_count(transient, "transient", 0)
    max_transient = _checks.as_count(max_transient, "max_transient", 1)
    if transient > max_transient:
        raise ValueError(f"transient = {transient} exceeds the limit max_transient = "
                         f"{max_transient}; pass max_transient= to lift it")
    record = _checks.as_count(record, "record", 1)
    lle_periods = _checks.as_count(lle_periods, "lle_periods", 1)
    grid_lle_periods = record if grid_lle_periods is None else grid_lle_periods
    grid_lle_periods = _checks.as_count(grid_lle_periods, "grid_lle_periods", 1)
    for name, v in (("lle_periods", lle_periods), ("grid_lle_periods", grid_lle_periods)):
        if v > max_transient * 10:
            raise ValueError(f"{name} = {v} exceeds the limit 10 * max_transient = "
                             f"{10 * max_transient}; pass max_transient= to lift it")
    max_period = _checks.as_count(max_period, "max_period", 1)
    if 2 * max_period > record:
        raise ValueError(f"max_period = {max_period} needs record >= 2 * max_period = "
                         f"{2 * max_period} recorded periods, got record = {record}")
    period_tol = _checks.as_positive(period_tol, "period_tol")
    settle_tol = as_real(settle_tol, "settle_tol")
    if settle_tol < 0:
        raise ValueError(f"settle_tol must be >= 0 (0 disables early settling), got "
                         f"{settle_tol!r}")
    if settle_tol >= period_tol:
        raise ValueError(f"settle_tol = {settle_tol!r} must be smaller than period_tol = "
                         f"{period_tol!r}")
    bound = _checks.as_positive(bound, "bound")
    chunk = _checks.as_count(chunk, "chunk", 1)
    lean = check_lean(lean)
    if isinstance(sweeps, str):
        sweeps = (sweeps,)
    sweeps = tuple(sweeps)
    for s in sweeps:
        if s not in ("up", "down"):
            raise ValueError(f"sweeps must be a subset of ('up', 'down'), got {s!r}")
    if len(set(sweeps)) != len(sweeps):
        raise ValueError(f"sweeps must not repeat, got {sweeps!r}")
    sweeps = tuple(s for s in ("up", "down") if s in sweeps)
    if ics is None:
        ic = initial_conditions(model, grid=grid, box=box, random=random, seed=seed)
    elif isinstance(ics, numbers.Integral) and not isinstance(ics, bool):
        ic = initial_conditions(model, box=box, random=int(ics), seed=seed)
    elif np.ndim(ics) == 2 and np.shape(ics)[0] == 0 and np.shape(ics)[1] == 2:
        ic = np.empty((0, 2))  # sweeps only
    else:
        ic, _ = _checks.as_states(ics, "ics")
    if len(ic) == 0 and not sweeps:
        raise ValueError("nothing to run: no initial conditions and no sweeps")
    if sweep_start is None:
        starts = rest_starts(model, param, vals, sweeps)
    else:
        st, single = _checks.as_states(sweep_start, "sweep_start")
        if single:
            starts = [tuple(st[0]) for _ in sweeps]
        elif len(st) == len(sweeps):
            starts = [tuple(r) for r in st]
        else:
            raise ValueError(f"sweep_start must be one state or one per sweep ({len(sweeps)}), "
                             f"got shape {np.shape(sweep_start)}")
    check_resources(model, param, vals, len(ic) + len(sweeps), transient, record,
                    max(record, lle_periods, grid_lle_periods), what=what)
    return DiagramSettings(
        model=model, param=param, values=tuple(float(v) for v in vals),
        ics=tuple((float(a), float(b)) for a, b in ic), sweeps=sweeps,
        sweep_start=tuple((float(a), float(b)) for a, b in starts), transient=transient,
        record=record, lle_periods=lle_periods, grid_lle_periods=grid_lle_periods,
        max_period=max_period, period_tol=period_tol, settle_tol=float(settle_tol),
        bound=bound, chunk=chunk, lean=lean)

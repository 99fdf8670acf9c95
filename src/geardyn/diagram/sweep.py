"""Multi-initial-condition bifurcation diagrams: ``bifurcation_diagram(model, param, values)``.

For every parameter value the diagram runs

(a) a fixed set of initial conditions (a grid or a random set in a box), and
(b) a forward (``up``) and a backward (``down``) sweep: each value starts from the final state of
    the previous value of the same sweep (the first from ``sweep_start``, by default the static
    equilibrium ``(b + Wm / cos(beta), 0)``),

discards a transient, records the Poincare points (section tau = 0 mod T), computes the largest
exponent over ``lle_periods`` periods for the sweeps and over ``grid_lle_periods`` periods for the
grid runs, and classifies every run (``geardyn.diagram.classify``).  Runs are deduplicated into
attractors per value (``geardyn.diagram.census``).

Work is split into *steps* of ``chunk`` consecutive values.  Step ``s`` computes the grid runs of
chunk ``s``, the up sweep over chunk ``s`` and the down sweep over chunk ``n_chunks - 1 - s``, all
in one parallel kernel call (``geardyn.kernels.sweep.run_tasks``).  With ``store=`` each of these
three *pieces* is written into a ``geardyn.storage.ChunkStore`` (zarr) as soon as it is finished
and marked complete in the store's manifest together with the state its sweep continues from; a
run that is killed and restarted skips the completed pieces and ends bit-identical to an
uninterrupted one (every row's result depends only on the settings and its start state).
"""

from __future__ import annotations

import json
import math
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import _checks, limits
from .._checks import as_choice, as_real
from .._version import __version__
from ..kernels import sweep as K
from ..model import PARAMETERS, GearModel
from ..storage import ChunkStore, canonical
from ..stroboscopic import DEFAULT_BOUND, check_lean, propagators
from . import census as C
from .classify import CHAOS_MARGIN, PERIOD_TOL, motion_codes, motion_names, run_labels

#: default limit on transient periods (lift with ``max_transient=``)
MAX_TRANSIENT = 100_000
KINDS = ("grid", "up", "down")


# -- settings -----------------------------------------------------------------------------------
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


# -- the compute engine -------------------------------------------------------------------------
def engine_fingerprint() -> str:
    """Digest of everything that determines the numbers besides the settings: the kernel and
    propagator sources and the numba / numpy versions.  Part of a store's settings, so that a
    store written by other numerics is never silently resumed."""
    import hashlib
    from pathlib import Path

    import numba

    pkg = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for f in sorted((pkg / "kernels").glob("*.py")) + [pkg / "stroboscopic.py"]:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    h.update(f"numba {numba.__version__} numpy {np.__version__}".encode())
    return h.hexdigest()


def _build_tables(models):
    """Concatenated propagator tables of ``models`` (not kept in the propagators cache: a
    sweep over thousands of values would only evict everybody else's entries)."""
    build = getattr(propagators, "__wrapped__", propagators)
    props = [build(m) for m in models]
    nst = np.array([p.n_steps for p in props], dtype=np.int64)
    offs = np.zeros(len(props), dtype=np.int64)
    offs[1:] = np.cumsum(nst)[:-1]
    # the Taylor degree may differ between values: pad with zero high-order coefficients
    # (Horner evaluation of leading zeros is exact, so padding does not change any result)
    nc = max(p.coef.shape[2] for p in props)
    coef = np.zeros((int(nst.sum()), 3, nc, 2, 3))
    for p, o in zip(props, offs, strict=True):
        coef[o:o + p.n_steps, :, :p.coef.shape[2]] = p.coef
    endmap = np.ascontiguousarray(np.concatenate([p.endmap for p in props], axis=0))
    hs = np.array([p.h for p in props])
    bs = np.array([m.b for m in models])
    return coef, endmap, offs, nst, hs, bs


@dataclass
class Task:
    """A chain of rows (value indices) from a start state; results go to ``sink[slot]``."""

    key: str
    kind: str
    values: list  # global value indices in chain order
    y0: np.ndarray  # (n_chains, 2) start state(s); grid pieces have one chain per (value, ic)
    n_lle: int


def run_pieces(settings: DiagramSettings, pieces: list[tuple[str, list, np.ndarray, int]]):
    """Run pieces ``(kind, value indices, start states, n_lle)`` in one kernel call.

    After a divergent row a sweep continues from its first start state (``sweep_start``).

    A ``grid`` piece has one chain of length one per (value, IC) (start states: the ICs); a
    sweep piece is one chain over its values.  Returns per piece ``(pts, iout, fout)`` with
    leading axes (values, ICs) for grid pieces and (values,) for sweeps.
    """
    uniq = sorted({v for _, vals, _, _ in pieces for v in vals})
    where = {v: i for i, v in enumerate(uniq)}
    models = [settings.model_at(settings.values[v]) for v in uniq]
    coef, endmap, offs, nst, hs, bs = _build_tables(models)
    rows, first, length, y0s, resets, nlle, layout = [], [], [], [], [], [], []
    # order tasks so that the long sweep chains sit at both ends of the task list (the prange
    # splits it into contiguous blocks per thread)
    order = sorted(range(len(pieces)), key=lambda i: pieces[i][0] != "up")
    order = order[:1] + [i for i in order[1:] if pieces[i][0] != "down"] + \
        [i for i in order[1:] if pieces[i][0] == "down"]
    for ip in order:
        kind, vals, starts, n_lle = pieces[ip]
        start_row = len(rows)
        if kind == "grid":
            for v in vals:
                for ic in starts:
                    first.append(len(rows))
                    length.append(1)
                    rows.append(where[v])
                    y0s.append(ic)
                    resets.append(ic)
                    nlle.append(n_lle)
        else:
            first.append(len(rows))
            length.append(len(vals))
            rows.extend(where[v] for v in vals)
            y0s.append(starts)
            resets.append(settings.sweep_start[settings.sweeps.index(kind)])
            nlle.append(n_lle)
        layout.append((ip, start_row, len(rows)))
    pts, iout, fout = K.run_tasks(
        coef, endmap, offs, nst, hs, bs, np.array(rows, dtype=np.int64),
        np.array(first, dtype=np.int64), np.array(length, dtype=np.int64),
        np.ascontiguousarray(np.array(y0s, dtype=float).reshape(-1, 2)),
        np.ascontiguousarray(np.array(resets, dtype=float).reshape(-1, 2)),
        np.array(nlle, dtype=np.int64), settings.transient, settings.record,
        settings.settle_tol, settings.period_tol, settings.max_period, settings.bound,
        settings.lean)
    out = [None] * len(pieces)
    for ip, a, b in layout:
        kind, vals, starts, _ = pieces[ip]
        sl = slice(a, b)
        if kind == "grid":
            shp = (len(vals), len(starts))
            out[ip] = (pts[sl].reshape(*shp, settings.record, 2),
                       iout[sl].reshape(*shp, K.N_IOUT), fout[sl].reshape(*shp, K.N_FOUT))
        else:
            out[ip] = (pts[sl], iout[sl], fout[sl])
    return out


def report_corrupt(sink) -> str:
    """Warn about the pieces of a reopened ``ChunkStore`` that failed verification (they are
    recomputed); returns the sentences joined by "; " ("" when none)."""
    bad = list(getattr(sink, "corrupt", ()))
    if bad:
        import warnings

        warnings.warn("stored chunks failed verification and are recomputed: " + "; ".join(bad),
                      UserWarning, stacklevel=3)
    return "; ".join(bad)


class MemorySink:
    """In-memory stand-in for ``ChunkStore`` (same methods used by the engine)."""

    corrupt: tuple = ()

    def __init__(self):
        self.arrays: dict[str, np.ndarray] = {}
        self.pieces: dict[str, dict] = {}

    def require_array(self, name, shape, chunks, dtype, fill_value=None, dims=None):
        if name not in self.arrays:
            fill = (np.nan if np.dtype(dtype).kind == "f" else 0) if fill_value is None \
                else fill_value
            self.arrays[name] = np.full(shape, fill, dtype=dtype)
        return self.arrays[name]

    def write(self, name, region, data):
        self.arrays[name][region] = data

    def read(self, name, region=Ellipsis):
        return self.arrays[name][region]

    def is_done(self, key):
        return key in self.pieces

    def meta(self, key):
        return self.pieces[key]

    def mark_done(self, key, meta=None):
        self.pieces[key] = canonical(meta or {})


@dataclass(frozen=True)
class ChunkEvent:
    """Progress report after each step (passed to a ``progress`` callable); on the scale-out,
    after each completed piece (``step``: pieces done - 1, ``n_steps``: all pieces)."""

    step: int
    n_steps: int
    computed: tuple  # piece keys computed in this step
    skipped: tuple  # piece keys found complete in the store
    seconds: float
    work: int  # trajectory-periods integrated in this step


def _allocate(sink, s: DiagramSettings):
    N, G, P, c = s.n_values, len(s.ics), s.record, s.chunk
    dims = {"pts": ("value", "ic", "point", "xy"), "iout": ("value", "ic", "io"),
            "fout": ("value", "ic", "fo")}
    if G:
        sink.require_array("grid_pts", (N, G, P, 2), (c, G, P, 2), "f8", dims=dims["pts"])
        sink.require_array("grid_iout", (N, G, K.N_IOUT), (c, G, K.N_IOUT), "i8",
                           dims=dims["iout"])
        sink.require_array("grid_fout", (N, G, K.N_FOUT), (c, G, K.N_FOUT), "f8",
                           dims=dims["fout"])
    for k in s.sweeps:
        sink.require_array(f"{k}_pts", (N, P, 2), (c, P, 2), "f8",
                           dims=("value", "point", "xy"))
        sink.require_array(f"{k}_iout", (N, K.N_IOUT), (c, K.N_IOUT), "i8", dims=("value", "io"))
        sink.require_array(f"{k}_fout", (N, K.N_FOUT), (c, K.N_FOUT), "f8", dims=("value", "fo"))


def compute(s: DiagramSettings, sink, progress=None) -> int:
    """Compute every missing piece of ``s`` into ``sink``; returns the work done (periods)."""
    _allocate(sink, s)
    nc = s.n_chunks
    ics = np.array(s.ics, dtype=float).reshape(-1, 2)
    carry = {k: np.array(st, dtype=float) for k, st in zip(s.sweeps, s.sweep_start, strict=True)}
    bar = _ProgressBar(progress, nc, s)
    total_work = 0
    try:
        for step in range(nc):
            t0 = time.perf_counter()
            plan = []  # (key, kind, chunk index, value indices)
            if len(ics):
                plan.append((f"grid/{step}", "grid", step))
            if "up" in s.sweeps:
                plan.append((f"up/{step}", "up", step))
            if "down" in s.sweeps:
                plan.append((f"down/{nc - 1 - step}", "down", nc - 1 - step))
            todo, skipped = [], []
            for key, kind, c in plan:
                if sink.is_done(key):
                    skipped.append(key)
                    if kind != "grid":
                        carry[kind] = np.array(sink.meta(key)["carry"], dtype=float)
                    continue
                vals = list(range(*s.chunk_slice(c).indices(s.n_values)))
                if kind == "down":
                    vals = vals[::-1]
                if kind == "grid":
                    todo.append((key, kind, c, (kind, vals, ics, s.grid_lle_periods)))
                else:
                    todo.append((key, kind, c, (kind, vals, carry[kind].copy(), s.lle_periods)))
            work = 0
            if todo:
                results = run_pieces(s, [t[3] for t in todo])
                for (key, kind, c, _), (pts, iout, fout) in zip(todo, results, strict=True):
                    if kind == "down":  # chain order is descending; store ascending
                        pts, iout, fout = pts[::-1], iout[::-1], fout[::-1]
                    meta = store_piece(s, sink, kind, c, (pts, iout, fout))
                    work += meta["work"]
                    if kind != "grid":
                        carry[kind] = np.array(meta["carry"], dtype=float)
                    sink.mark_done(key, meta)
            total_work += work
            bar.update(ChunkEvent(step, nc, tuple(t[0] for t in todo), tuple(skipped),
                                  time.perf_counter() - t0, work))
    finally:
        bar.close()
    return total_work


def store_piece(s: DiagramSettings, sink, kind: str, c: int, result) -> dict:
    """Write the result ``(pts, iout, fout)`` (values ascending) of piece ``kind`` / chunk ``c``
    into ``sink``; returns its metadata: the work and, for a sweep, the state its next chunk
    starts from (the sweep start after a diverged last row)."""
    pts, iout, fout = result
    sl = s.chunk_slice(c)
    sink.write(f"{kind}_pts", (sl,), pts)
    sink.write(f"{kind}_iout", (sl,), iout)
    sink.write(f"{kind}_fout", (sl,), fout)
    meta = {"work": int(iout[..., K.IO_WORK].sum())}
    if kind != "grid":
        last = fout[-1] if kind == "up" else fout[0]
        nxt = np.array([last[K.FO_X1], last[K.FO_X2]])
        if iout[-1 if kind == "up" else 0, K.IO_STATUS] != 0:
            nxt = np.array(s.sweep_start[s.sweeps.index(kind)], dtype=float)
        meta["carry"] = [float(nxt[0]), float(nxt[1])]
    return meta


def piece_keys(s: DiagramSettings) -> list[str]:
    """The keys of every piece of a diagram (grid chunks, then each sweep's chunks)."""
    keys = [f"grid/{c}" for c in range(s.n_chunks)] if s.ics else []
    return keys + [f"{k}/{c}" for k in s.sweeps for c in range(s.n_chunks)]


def compute_piece(s: DiagramSettings, kind: str, c: int, start) -> tuple:
    """One piece on its own (a dask task): the grid runs of chunk ``c``, or a sweep over chunk
    ``c`` from the state ``start``; returns ``(pts, iout, fout)`` with values ascending.  The
    same numbers as inside ``compute`` (every kernel task is independent of the others)."""
    vals = list(range(*s.chunk_slice(c).indices(s.n_values)))
    if kind == "grid":
        piece = (kind, vals, np.array(s.ics, dtype=float).reshape(-1, 2), s.grid_lle_periods)
    else:
        piece = (kind, vals if kind == "up" else vals[::-1], np.array(start, dtype=float),
                 s.lle_periods)
    pts, iout, fout = run_pieces(s, [piece])[0]
    if kind == "down":
        pts, iout, fout = pts[::-1], iout[::-1], fout[::-1]
    return pts, iout, fout


class _JobSink:
    """The sinks of several diagrams as one: key ``"j|piece"`` is ``piece`` of diagram ``j``."""

    def __init__(self, sinks):
        self.sinks = sinks

    def _split(self, key):
        j, _, k = key.partition("|")
        return self.sinks[int(j)], k

    def is_done(self, key):
        sink, k = self._split(key)
        return sink.is_done(k)

    def meta(self, key):
        sink, k = self._split(key)
        return sink.meta(k)

    def mark_done(self, key, meta=None):
        sink, k = self._split(key)
        sink.mark_done(k, meta)


def compute_distributed(jobs, *, scheduler="local", workers: int = 2,
                        threads_per_worker: int = 1, host: str | None = None,
                        progress=None):
    """Compute every missing piece of the diagrams ``jobs`` (a list of ``(settings, sink)``)
    through ``geardyn.scaleout.run_pieces``: every grid chunk is an independent task; each sweep
    is a chain of tasks, the next chunk submitted when the previous one is complete (it starts
    from that chunk's end state, read from its metadata); completed pieces (a resumed store) are
    skipped.  Results are written in this process as pieces complete and are those of
    ``compute`` bit for bit.  ``progress(j, ChunkEvent)`` after each piece (``step``: pieces
    done, ``n_steps``: all pieces).  Returns the ``scaleout.SweepStats``."""
    from .. import scaleout

    sink = _JobSink([sk for _, sk in jobs])
    for s, sk in jobs:
        _allocate(sk, s)

    def chain_from(j, kind, c, start):
        """The first incomplete piece of sweep ``kind`` of diagram ``j`` from chunk ``c`` on
        (``start``: the state chunk ``c`` starts from), or None."""
        s, sk = jobs[j]
        step = 1 if kind == "up" else -1
        while 0 <= c < s.n_chunks:
            key = f"{kind}/{c}"
            if not sk.is_done(key):
                # a sweep's chunks are the critical path: they run before waiting grid chunks
                return scaleout.Piece(f"{j}|{key}", (s, kind, c, tuple(start)), priority=1)
            start = sk.meta(key)["carry"]
            c += step
        return None

    pieces = []
    total = skipped = 0
    for j, (s, sk) in enumerate(jobs):
        keys = piece_keys(s)
        total += len(keys)
        skipped += sum(sk.is_done(k) for k in keys)
        if s.ics:
            pieces += [scaleout.Piece(f"{j}|grid/{c}", (s, "grid", c, ()))
                       for c in range(s.n_chunks) if not sk.is_done(f"grid/{c}")]
        for kind, st in zip(s.sweeps, s.sweep_start, strict=True):
            first = chain_from(j, kind, 0 if kind == "up" else s.n_chunks - 1, st)
            if first is not None:
                pieces.append(first)
    last = [time.perf_counter()]
    work = [0]

    def write(key, result):
        j, _, k = key.partition("|")
        s, sk = jobs[int(j)]
        kind, c = k.split("/")
        meta = store_piece(s, sk, kind, int(c), result)
        work[0] += meta["work"]
        return meta

    def follow(key, result):
        j, _, k = key.partition("|")
        kind, c = k.split("/")
        if kind == "grid":
            return []
        s, sk = jobs[int(j)]
        nxt = chain_from(int(j), kind, int(c) + (1 if kind == "up" else -1),
                         sk.meta(k)["carry"])
        return [] if nxt is None else [nxt]

    def report(done, n, key):
        if progress is None:
            return
        j, _, k = key.partition("|")
        now = time.perf_counter()
        work = int(jobs[int(j)][1].meta(k).get("work", 0))
        progress(int(j), ChunkEvent(done - 1, n, (k,), (), now - last[0], work))
        last[0] = now

    stats = scaleout.run_pieces(compute_piece, pieces, sink, write, scheduler=scheduler,
                                workers=workers, threads_per_worker=threads_per_worker,
                                host=host or scaleout.DEFAULT_HOST, progress=report,
                                follow=follow, total=total, skipped=skipped)
    return stats, work[0]


def run_engine(jobs, scheduler, workers, threads_per_worker, host, progress) -> dict:
    """Compute the diagrams ``jobs`` (``(settings, sink)``) in this process (``scheduler``
    None: ``compute``, one kernel call per step of each diagram) or through the scale-out
    (``compute_distributed``); ``progress(j, ChunkEvent)``, or (in this process) True / False /
    None as ``compute`` takes it.  Returns the scale-out
    attributes of the result: ``scheduler``, ``workers``, ``pieces_computed``,
    ``pieces_skipped``, ``pieces_resubmitted`` and ``periods_this_call``."""
    from .. import scaleout

    if scheduler is None:
        total = skipped = work = 0
        for j, (s, sk) in enumerate(jobs):
            keys = piece_keys(s)
            total += len(keys)
            skipped += sum(sk.is_done(k) for k in keys)
            cb = (lambda ev, j=j: progress(j, ev)) if callable(progress) else progress
            work += compute(s, sk, cb)
        return {"scheduler": "none (this process)", "workers": 1,
                "pieces_computed": total - skipped, "pieces_skipped": skipped,
                "pieces_resubmitted": 0, "periods_this_call": int(work)}
    scheduler = scaleout.check_scheduler(scheduler)
    stats, work = compute_distributed(jobs, scheduler=scheduler, workers=workers,
                                      threads_per_worker=threads_per_worker, host=host,
                                      progress=progress)
    return {"scheduler": stats.scheduler, "workers": int(stats.workers),
            "pieces_computed": stats.computed, "pieces_skipped": stats.skipped,
            "pieces_resubmitted": stats.resubmitted, "periods_this_call": int(work)}


class _ProgressBar:
    """A rich progress bar (``progress=True``), a user callback, or nothing."""

    def __init__(self, progress, n_steps: int, s: DiagramSettings):
        self.callback: Callable | None = None
        self.bar = None
        if callable(progress):
            self.callback = progress
        elif progress:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                                MofNCompleteColumn(), TimeElapsedColumn(), TimeRemainingColumn(),
                                TextColumn("{task.fields[rate]}"), transient=False)
            self.bar.start()
            lo, hi = s.values[0], s.values[-1]
            self.task = self.bar.add_task(f"{s.param} {lo:g}..{hi:g}", total=n_steps, rate="")

    def update(self, ev: ChunkEvent):
        if self.bar is not None:
            rate = f"{ev.work / ev.seconds / 1e3:,.0f}k periods/s" if ev.work else "resumed"
            self.bar.update(self.task, advance=1, rate=rate)
        if self.callback is not None:
            self.callback(ev)

    def close(self):
        if self.bar is not None:
            self.bar.stop()


# -- assembly -----------------------------------------------------------------------------------
def assemble(s: DiagramSettings, sink, *, chaos_margin: float = CHAOS_MARGIN,
             match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL,
             extra_attrs: dict | None = None):
    """The xarray Dataset of a computed diagram (see ``bifurcation_diagram``)."""
    import xarray as xr

    G = len(s.ics)
    kinds = ["grid"] * G + list(s.sweeps)
    parts_p, parts_i, parts_f = [], [], []
    if G:
        parts_p.append(sink.read("grid_pts"))
        parts_i.append(sink.read("grid_iout"))
        parts_f.append(sink.read("grid_fout"))
    for k in s.sweeps:
        parts_p.append(sink.read(f"{k}_pts")[:, None])
        parts_i.append(sink.read(f"{k}_iout")[:, None])
        parts_f.append(sink.read(f"{k}_fout")[:, None])
    pts = np.concatenate(parts_p, axis=1)
    iout = np.concatenate(parts_i, axis=1)
    fout = np.concatenate(parts_f, axis=1)
    period = iout[..., K.IO_PERIOD]
    p = iout[..., K.IO_P]
    q = iout[..., K.IO_Q]
    status = iout[..., K.IO_STATUS]
    lle = fout[..., K.FO_LLE]
    codes = motion_codes(period, lle, status, chaos_margin)
    labels = run_labels(period, p, q, codes)
    att = np.stack([C.assign_attractors(pts[i], period[i], p[i], q[i], codes[i],
                                        match_tol=match_tol, cloud_tol=cloud_tol)
                    for i in range(s.n_values)])
    y_start = np.full((len(kinds), 2), np.nan)
    if G:
        y_start[:G] = np.array(s.ics)
    dims2 = (s.param, "run")
    work = int(iout[..., K.IO_WORK].sum())
    ds = xr.Dataset(
        data_vars={
            "y1": ((s.param, "run", "point"), pts[..., 0]),
            "y2": ((s.param, "run", "point"), pts[..., 1]),
            "period": (dims2, period.astype(np.int64)),
            "label": (dims2, labels.astype(str)),
            "motion": (dims2, motion_names(codes).astype(str)),
            "lle": (dims2, lle),
            "le2": (dims2, fout[..., K.FO_LE2]),
            "p": (dims2, p.astype(np.int64)),
            "q": (dims2, q.astype(np.int64)),
            "status": (dims2, status.astype(np.int64)),
            "attractor": (dims2, att),
            "lle_periods": (dims2, iout[..., K.IO_NLLE].astype(np.int64)),
            "settled": (dims2, iout[..., K.IO_SETTLED].astype(np.int64)),
            "work": (dims2, iout[..., K.IO_WORK].astype(np.int64)),
            "y1_min": (dims2, fout[..., K.FO_YMIN]),
            "y1_max": (dims2, fout[..., K.FO_YMAX]),
            "y1_end": (dims2, fout[..., K.FO_X1]),
            "y2_end": (dims2, fout[..., K.FO_X2]),
        },
        coords={s.param: np.array(s.values), "run": np.arange(len(kinds)),
                "point": np.arange(s.record), "kind": ("run", np.array(kinds)),
                "y1_start": ("run", y_start[:, 0]), "y2_start": ("run", y_start[:, 1])},
    )
    _describe(ds, s)
    attrs = {"param": s.param, "transient": s.transient, "record": s.record,
             "lle_periods": s.lle_periods, "grid_lle_periods": s.grid_lle_periods,
             "max_period": s.max_period, "period_tol": s.period_tol,
             "settle_tol": s.settle_tol, "bound": s.bound, "chunk": s.chunk,
             "lean": int(s.lean),
             "sweeps": list(s.sweeps), "n_ics": G, "chaos_margin": float(chaos_margin),
             "match_tol": float(match_tol), "cloud_tol": float(cloud_tol),
             "periods_integrated": work, "periods_nominal": s.nominal_work(),
             "geardyn_version": __version__,
             "settings_json": json.dumps(canonical(s), sort_keys=True)}
    for f in PARAMETERS:
        attrs[f"model_{f}"] = float(getattr(s.model, f))
    attrs.update(extra_attrs or {})
    ds.attrs.update(attrs)
    return ds


def _describe(ds, s: DiagramSettings):
    desc = {
        "y1": "Poincare points y1 (section tau = 0 mod T) of the recorded periods",
        "y2": "Poincare points y2 of the recorded periods",
        "period": "detected period n (0 when not periodic up to max_period)",
        "label": "n-p-q for periodic runs, else the motion type",
        "motion": "periodic / unresolved / chaotic / divergent (unresolved: no period <= "
                  "max_period and largest exponent <= the chaos margin)",
        "lle": "largest Lyapunov exponent per unit tau (QR of the exact tangent dynamics)",
        "le2": "second Lyapunov exponent per unit tau (lle + le2 = -2 zeta cos beta)",
        "p": "impacts with y1 = b over the n periods of the cycle (aperiodic: recorded window)",
        "q": "impacts with y1 = -b, same convention as p",
        "status": "0 ok, 1 divergent, 2 chattering",
        "attractor": "index of the run's attractor at this parameter value (-1: divergent)",
        "lle_periods": "periods the exponents were averaged over",
        "settled": "transient periods integrated before the run settled on a cycle",
        "work": "periods integrated for this run",
        "y1_min": "min of y1 over the window (exact turning points; NaN in the lean mode)",
        "y1_max": "max of y1 over the window",
        "y1_end": "final state y1 (where the next value of a sweep starts)",
        "y2_end": "final state y2",
    }
    for k, v in desc.items():
        ds[k].attrs["description"] = v


# -- the public front end -----------------------------------------------------------------------
def bifurcation_diagram(model: GearModel, param: str = "Omega", values=None, *, ics=None,
                        grid=(5, 5), box=None, random=None, seed=0, sweeps=("up", "down"),
                        sweep_start=None, transient: int = 500, record: int = 128,
                        lle_periods: int = 1000, grid_lle_periods: int | None = None,
                        max_period: int = 64, period_tol: float = PERIOD_TOL,
                        settle_tol: float = 1e-10, chaos_margin: float = CHAOS_MARGIN,
                        match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL,
                        bound: float = DEFAULT_BOUND, chunk: int = 64, store=None,
                        overwrite: bool = False, progress=None,
                        max_transient: int = MAX_TRANSIENT, observable: str | None = None,
                        lean: bool = False, scheduler="auto", workers: int = 2,
                        threads_per_worker: int = 1, host: str | None = None):
    """Multi-initial-condition bifurcation diagram of ``model`` over ``param`` = ``values``.

    Parameters
    ----------
    model : the base model; ``param`` (any field: Omega, b, Wm, We, zeta, chi, ...) is set to
        each of ``values`` (non-empty, finite, strictly increasing).
    ics : initial conditions (m, 2), or an int for that many random ones in ``box``; by default a
        ``grid`` (5 x 5) in ``box`` (see ``default_box``).
    sweeps : which sweeps to run (``"up"`` in the order of ``values``, ``"down"`` reversed);
        ``sweep_start`` is their first state (default: the static equilibrium).
    transient, record : periods discarded, and Poincare points recorded, per run and value.
    lle_periods, grid_lle_periods : periods of the exponent average for sweeps and grid runs
        (grid default: ``record``).
    max_period, period_tol : period detection (n <= max_period, relative tolerance).
    settle_tol : early end of the transient, and of the exponent window after recording, once a
        run repeats a cycle to this relative tolerance (0: always integrate every period).
    chaos_margin : a run is chaotic when aperiodic and ``lle > chaos_margin`` (per unit tau).
    match_tol, cloud_tol : census tolerances (``geardyn.diagram.census``).
    chunk : values per resumable piece; ``store`` : path of a ``ChunkStore`` (zarr) that makes
        the run resumable; ``overwrite`` : replace a store made with other settings.
    progress : True for a rich progress bar, a callable receiving a ``ChunkEvent`` per step (with
        ``scheduler``: per completed piece, ``step`` counting the pieces done), or None
        (default): a bar when stderr is a terminal and there is more than one step.
    max_transient : limit on ``transient`` (a guard against typos); lift it explicitly.
    observable : for a model other than the gear pair, the state coordinate shown (default
        the first); such models run on ``geardyn.diagram.model_diagram`` (generic flow), which
        takes ``ics``, ``sweeps``, ``sweep_start``, ``transient``, ``record``, ``lle_periods``,
        ``max_period``, ``period_tol``, ``chaos_margin`` and ``bound``; the other options belong
        to the gear pair's engine.
    lean : the gear pair's lean map mode (``geardyn.strobe``): the same Poincare points,
        labels, impacts and exponents, computed faster; ``y1_min`` / ``y1_max`` are then NaN.
        Other models ignore it.
    scheduler : ``"auto"`` (default): a LocalCluster (as ``"local"``) when the diagram needs at
        least ``AUTO_CLUSTER_STEPS`` grid steps, else None.  None: this process, one parallel
        kernel call per step.  Or the dask scale-out of the design maps (``geardyn.scaleout``):
        ``"local"`` (a LocalCluster of ``workers`` processes x ``threads_per_worker`` threads
        on ``host``, default loopback), ``"serial"`` (its pieces one by one in this process),
        a scheduler address (``"tcp://host:8786"``; workers need geardyn) or a
        ``distributed.Client``.  Every grid chunk is then a task of its own and each sweep a
        chain of tasks (chunk after chunk); finished chunks go into ``store`` as they
        complete, and the result is bit-identical to the in-process run.  The gear pair's
        engine only (other models run in this process; ``"auto"`` is None for them).

    Returns
    -------
    xarray.Dataset with dimensions (``param``, ``run``, ``point``); variables ``y1``, ``y2``,
    ``period``, ``label``, ``lle``, ``p``, ``q``, ``kind`` (coordinate: grid / up / down),
    ``motion``, ``attractor`` and diagnostics; every setting in ``attrs``.  Use
    ``geardyn.diagram.census_table`` and ``hysteresis_intervals`` on it.
    """
    lean = check_lean(lean)
    auto = isinstance(scheduler, str) and scheduler == "auto"
    if scheduler is not None and not auto:
        from .. import scaleout

        scaleout.check_scheduler(scheduler)
        scaleout._check_workers(workers, threads_per_worker)
    if not isinstance(model, GearModel):
        if scheduler is not None and not auto:
            raise ValueError(f"scheduler = {scheduler!r}: the scale-out runs the gear pair's "
                             f"diagram engine; the diagram of {type(model).__name__} runs in "
                             f"this process (scheduler=None)")
        from .model_diagram import model_diagram  # model_diagram imports check_values from here

        return model_diagram(model, param, values, ics=ics, sweeps=sweeps,
                             sweep_start=sweep_start, transient=transient, record=record,
                             lle_periods=lle_periods, max_period=max_period,
                             period_tol=period_tol, chaos_margin=chaos_margin,
                             observable=observable, bound=bound)
    if values is None:
        raise ValueError("values must be given (the parameter values of the diagram)")
    s = make_settings(model, param, values, ics=ics, grid=grid, box=box, random=random,
                      seed=seed, sweeps=sweeps, sweep_start=sweep_start, transient=transient,
                      record=record, lle_periods=lle_periods, grid_lle_periods=grid_lle_periods,
                      max_period=max_period, period_tol=period_tol, settle_tol=settle_tol,
                      bound=bound, chunk=chunk, max_transient=max_transient, lean=lean)
    if auto:
        scheduler = auto_scheduler(scheduler, work_steps(s))
        if scheduler is not None:
            from .. import scaleout

            scaleout._check_workers(workers, threads_per_worker)
    as_real(chaos_margin, "chaos_margin")
    for name, v in (("match_tol", match_tol), ("cloud_tol", cloud_tol)):
        _checks.as_positive(v, name)
    sink = MemorySink() if store is None else \
        ChunkStore(store, {"diagram": s, "engine": engine_fingerprint()}, overwrite=overwrite)
    recomputed = report_corrupt(sink)
    if progress is None:
        import sys

        progress = s.n_chunks > 1 and sys.stderr.isatty()
    t0 = time.perf_counter()
    if scheduler is None:
        run = run_engine([(s, sink)], None, workers, threads_per_worker, host,
                         (lambda j, ev: progress(ev)) if callable(progress) else progress)
    else:
        n_todo = sum(not sink.is_done(k) for k in piece_keys(s))
        bar = _ProgressBar(progress, n_todo, s)
        try:
            run = run_engine([(s, sink)], scheduler, workers, threads_per_worker, host,
                             lambda j, ev: bar.update(ev))
        finally:
            bar.close()
    seconds = time.perf_counter() - t0
    return assemble(s, sink, chaos_margin=chaos_margin, match_tol=match_tol,
                    cloud_tol=cloud_tol,
                    extra_attrs={"compute_seconds": seconds, **run,
                                 "store": "" if store is None else str(store),
                                 "store_recomputed": recomputed})

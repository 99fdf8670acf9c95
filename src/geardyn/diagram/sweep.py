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

The parts, one job each: ``settings`` (validated ``DiagramSettings``, initial conditions,
resource limits), ``engine`` (pieces of chunks in one kernel call, resumable sinks),
``distributed`` (the same pieces on the dask scale-out), ``assembly`` (the Dataset: labels,
census, attrs) and ``runlog`` (what one call did, kept apart from the results).  Other models
run on ``geardyn.diagram.model_diagram``.

Work is split into *steps* of ``chunk`` consecutive values.  Step ``s`` computes the grid runs of
chunk ``s``, the up sweep over chunk ``s`` and the down sweep over chunk ``n_chunks - 1 - s``, all
in one parallel kernel call (``geardyn.kernels.sweep.run_tasks``).  With ``store=`` each of these
three *pieces* is written into a ``geardyn.storage.ChunkStore`` (zarr) as soon as it is finished
and marked complete in the store's manifest together with the state its sweep continues from; a
run that is killed and restarted skips the completed pieces and ends bit-identical to an
uninterrupted one (every row's result depends only on the settings and its start state).
"""

from __future__ import annotations

import sys
import time

from .. import _checks, scaleout
from .._checks import as_real
from ..models.gear import GearModel
from ..storage import ChunkStore
from ..stroboscopic import DEFAULT_BOUND, check_lean
from . import census as C
from .assembly import assemble
from .classify import CHAOS_MARGIN, PERIOD_TOL
from .distributed import run_engine
from .engine import MemorySink, ProgressBar, engine_fingerprint, piece_keys, report_corrupt
from .model_diagram import model_diagram
from .runlog import attach_run
from .settings import MAX_TRANSIENT, auto_scheduler, make_settings, work_steps

__all__ = ["bifurcation_diagram"]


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
    model : PiecewiseLinearModel
        The base model (the gear pair runs on its own engine; any other model on
        ``geardyn.diagram.model_diagram``, the generic flow, which takes ``ics``, ``sweeps``,
        ``sweep_start``, ``transient``, ``record``, ``lle_periods``, ``max_period``,
        ``period_tol``, ``chaos_margin``, ``observable`` and ``bound``).
    param : str
        The parameter varied (any field: Omega, b, Wm, We, zeta, chi, ...).
    values : array_like
        Its values (non-empty, finite, strictly increasing).
    ics : array_like or int, optional
        Initial conditions (m, 2), or an int for that many random ones in ``box``.
    grid : tuple of int
        By default the initial conditions are a ``grid`` (5 x 5) in ``box``.
    box : tuple of tuple, optional
        The box of the grid or random starts (default ``default_box``).
    random : int, optional
        That many random starts in ``box`` beside the grid; ``seed`` seeds them.
    seed : int
        The seed of the random starts.
    sweeps : tuple of str
        Which sweeps to run (``"up"`` in the order of ``values``, ``"down"`` reversed).
    sweep_start : array_like, optional
        The sweeps' first state (default: the static equilibrium).
    transient, record : int
        Periods discarded, and Poincare points recorded, per run and value.
    lle_periods, grid_lle_periods : int
        Periods of the exponent average for sweeps and grid runs (grid default: ``record``).
    max_period : int
        Period detection up to n <= max_period (``record >= 2 max_period``).
    period_tol : float
        Relative tolerance of the period detection.
    settle_tol : float
        Early end of the transient, and of the exponent window after recording, once a run
        repeats a cycle to this relative tolerance (0: always integrate every period).
    chaos_margin : float
        A run is chaotic when aperiodic and ``lle > chaos_margin`` (per unit tau).
    match_tol, cloud_tol : float
        Census tolerances (``geardyn.diagram.census``).
    bound : float
        A trajectory leaving ``|y_i| <= bound`` is divergent.
    chunk : int
        Values per resumable piece.
    store : str or path, optional
        Path of a ``ChunkStore`` (zarr) that makes the run resumable.
    overwrite : bool
        Replace a store made with other settings.
    progress : bool, callable or None
        True for a rich progress bar, a callable receiving a ``ChunkEvent`` per step (with
        ``scheduler``: per completed piece), or None (default): a bar when stderr is a
        terminal and there is more than one step.
    max_transient : int
        Limit on ``transient`` (a guard against typos); lift it explicitly.
    observable : str, optional
        For a model other than the gear pair, the state coordinate shown (default the first).
    lean : bool
        The gear pair's lean map mode (``geardyn.strobe``): the same Poincare points, labels,
        impacts and exponents, computed faster; ``y1_min`` / ``y1_max`` are then NaN.
    scheduler : str, distributed.Client or None
        ``"auto"`` (default): a LocalCluster when the diagram needs at least
        ``AUTO_CLUSTER_STEPS`` grid steps, else None.  None: this process.  ``"local"`` (a
        LocalCluster of ``workers`` processes x ``threads_per_worker`` threads on ``host``),
        ``"serial"``, a scheduler address (``"tcp://host:8786"``) or a ``distributed.Client``:
        every grid chunk a task, each sweep a chain of tasks; bit-identical to the in-process
        run.  The gear pair's engine only.
    workers, threads_per_worker : int
        The LocalCluster's size.
    host : str, optional
        The LocalCluster's interface (default loopback).

    Returns
    -------
    xarray.Dataset with dimensions (``param``, ``run``, ``point``); variables ``y1``, ``y2``,
    ``period``, ``label``, ``lle``, ``p``, ``q``, ``kind`` (coordinate: grid / up / down),
    ``motion``, ``attractor`` and diagnostics; every setting in ``attrs``; what the call
    did (wall time, scheduler, pieces computed) in ``geardyn.diagram.run_record(ds)``.  Use
    ``geardyn.diagram.census_table`` and ``hysteresis_intervals`` on it.

    Raises
    ------
    ValueError, TypeError
        A bad setting (the message names the value and the rule), or a run above
        ``max_memory`` / ``max_work`` (``geardyn.limits``).

    Examples
    --------
    >>> import numpy as np, geardyn
    >>> m = geardyn.GearModel.seed_study(b=0.6)
    >>> ds = geardyn.bifurcation_diagram(m, "Omega", np.linspace(0.6, 0.65, 3), grid=(2, 2),
    ...                                  transient=50, record=8, max_period=4,
    ...                                  lle_periods=50, progress=False)
    >>> ds.sizes["Omega"], ds.sizes["run"], str(ds["kind"].values[-1])
    (3, 6, 'down')
    """
    lean = check_lean(lean)
    auto = isinstance(scheduler, str) and scheduler == "auto"
    _check_scheduler(model, scheduler, auto, workers, threads_per_worker)
    if not isinstance(model, GearModel):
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
            scaleout._check_workers(workers, threads_per_worker)
    as_real(chaos_margin, "chaos_margin")
    for name, v in (("match_tol", match_tol), ("cloud_tol", cloud_tol)):
        _checks.as_positive(v, name)
    sink = MemorySink() if store is None else \
        ChunkStore(store, {"diagram": s, "engine": engine_fingerprint()}, overwrite=overwrite)
    recomputed = report_corrupt(sink)
    if progress is None:
        progress = s.n_chunks > 1 and sys.stderr.isatty()
    t0 = time.perf_counter()
    if scheduler is None:
        run = run_engine([(s, sink)], None, workers, threads_per_worker, host,
                         (lambda j, ev: progress(ev)) if callable(progress) else progress)
    else:
        n_todo = sum(not sink.is_done(k) for k in piece_keys(s))
        bar = ProgressBar(progress, n_todo, s)
        try:
            run = run_engine([(s, sink)], scheduler, workers, threads_per_worker, host,
                             lambda j, ev: bar.update(ev))
        finally:
            bar.close()
    seconds = time.perf_counter() - t0
    ds = assemble(s, sink, chaos_margin=chaos_margin, match_tol=match_tol, cloud_tol=cloud_tol)
    return attach_run(ds, {"compute_seconds": seconds, **run,
                           "store": "" if store is None else str(store),
                           "store_recomputed": recomputed})


def _check_scheduler(model, scheduler, auto: bool, workers, threads_per_worker) -> None:
    """An explicit ``scheduler`` (not None, not ``"auto"``) is valid, with valid worker counts,
    and asked of the gear pair only (the scale-out runs its engine)."""
    if scheduler is None or auto:
        return
    scaleout.check_scheduler(scheduler)
    scaleout._check_workers(workers, threads_per_worker)
    if not isinstance(model, GearModel):
        raise ValueError(f"scheduler = {scheduler!r}: the scale-out runs the gear pair's "
                         f"diagram engine; the diagram of {type(model).__name__} runs in "
                         f"this process (scheduler=None)")

"""Parameter planes: attractor type and largest exponent over a 2-D parameter grid.

``parameter_plane(model, "Omega", x_values, "b", y_values)`` runs, for every ``y`` value, a
multi-initial-condition diagram over ``x`` (grid initial conditions plus up and down sweeps in
``x``; see ``bifurcation_diagram``) and reduces each point to what a design map needs:

* ``n_attractors``: distinct attractors found (coexistence when > 1), ``hysteresis``: the sweeps
  end on different attractors;
* ``dominant_label`` / ``dominant_motion`` / ``dominant_period``: the attractor reached by most
  grid initial conditions (the sweeps decide when there is no grid), its basin share
  ``dominant_fraction``;
* ``max_lle``: the largest exponent over all runs (per unit tau; > 0 somewhere means chaos is
  reachable), ``lle_up`` / ``lle_down``: the sweeps' exponents, ``chaotic_fraction``: share of
  grid initial conditions on chaotic attractors, ``max_period``: the largest period among the
  periodic attractors, ``label_up`` / ``label_down``.

The chunks of every row are resumable pieces of one ``ChunkStore`` when ``store=`` is given;
``scheduler=`` runs them through the dask scale-out (``geardyn.scaleout``).
"""

from __future__ import annotations

import json
import time

import numpy as np
import xarray as xr

from .. import _checks, limits, scaleout
from ..flow import as_model_states, require_pwl_model
from ..models.gear import GearModel
from ..storage import ChunkStore, canonical
from ..stroboscopic import DEFAULT_BOUND
from . import census as C
from .assembly import assemble
from .classify import CHAOS_MARGIN, PERIOD_TOL
from .distributed import run_engine
from .engine import MemorySink, engine_fingerprint, piece_keys, report_corrupt
from .model_diagram import engine as model_engine
from .model_diagram import model_diagram
from .runlog import attach_run
from .settings import (
    MAX_TRANSIENT,
    RECORD_BYTES,
    RUN_BYTES,
    auto_scheduler,
    check_param,
    check_values,
    make_settings,
    work_steps,
)


def check_plane(model, x_param, n_x, x_values, y_param, y_values, n_runs, transient, record,
                window, in_memory: bool) -> None:
    """Refuse, before any row is set up, a plane whose results or work exceed
    ``geardyn.limits``: the work is every row's runs (``n_runs`` of ``transient + window``
    periods each, at the grid of every point's Omega), the memory the recorded results of every
    row when they are held in memory (``in_memory``: no store; a store keeps them on disk).
    The per-row checks of ``bifurcation_diagram`` cannot see a plane of many cheap rows."""
    n_y = len(y_values)
    points = n_x * n_y
    what = f"the parameter plane ({n_y} x {n_x} = {points} points x {n_runs} runs"
    if in_memory:
        limits.check_memory(points * n_runs * (RECORD_BYTES * float(record) + RUN_BYTES),
                            f"{what} x record = {record}, held in memory; a store= keeps the "
                            f"results on disk)")
    if y_param == "Omega":
        steps = limits.total_steps(model, "Omega", y_values) * n_x
    else:
        steps = limits.total_steps(model, x_param, x_values) * n_y
    limits.check_work(steps * n_runs * (transient + window),
                      f"{what} x {transient + window} periods)")


class _PrefixedSink:
    """A view of a sink whose arrays and piece keys live under ``prefix/``."""

    def __init__(self, sink, prefix: str):
        self.sink = sink
        self.prefix = prefix

    def require_array(self, name, *a, **kw):
        return self.sink.require_array(f"{self.prefix}/{name}", *a, **kw)

    def write(self, name, region, data):
        self.sink.write(f"{self.prefix}/{name}", region, data)

    def read(self, name, region=Ellipsis):
        return self.sink.read(f"{self.prefix}/{name}", region)

    def is_done(self, key):
        return self.sink.is_done(f"{self.prefix}/{key}")

    def meta(self, key):
        return self.sink.meta(f"{self.prefix}/{key}")

    def mark_done(self, key, meta=None):
        self.sink.mark_done(f"{self.prefix}/{key}", meta)


def dominant_runs(attractor, kind) -> tuple[np.ndarray, np.ndarray]:
    """The dominant attractor of every value of a 1-D diagram: the one reached by most runs of
    the pool (the grid runs, or the sweeps when there are none; ties go to the lowest
    attractor index).  ``attractor`` (values, runs) holds attractor indices (< 0: none),
    ``kind`` (runs) ``"grid"`` / ``"up"`` / ``"down"``.  Returns ``(run, fraction)``: the first
    run on the dominant attractor (-1 when no pool run reached one) and the share of the pool
    that reached it (NaN when none)."""
    att = np.asarray(attractor)
    kind = np.asarray(kind)
    grid = np.flatnonzero(kind == "grid")
    pool = grid if grid.size else np.flatnonzero(kind != "grid")
    run = np.full(att.shape[0], -1, dtype=np.int64)
    frac = np.full(att.shape[0], np.nan)
    for i in range(att.shape[0]):
        pa = att[i, pool]
        pa = pa[pa >= 0]
        if pa.size:
            vals, counts = np.unique(pa, return_counts=True)
            run[i] = int(np.flatnonzero(att[i] == vals[int(np.argmax(counts))])[0])
            frac[i] = counts.max() / pool.size
    return run, frac


def summarize_row(ds):
    """Per-value design-map quantities of one 1-D diagram (dict of arrays over the values)."""
    kind, att, lab, mot, per, lle = (ds[k].values for k in ("kind", "attractor", "label",
                                                            "motion", "period", "lle"))
    grid = np.flatnonzero(kind == "grid")
    up = np.flatnonzero(kind == "up")
    down = np.flatnonzero(kind == "down")
    n = att.shape[0]
    out = {k: np.zeros(n, dtype=np.int64) for k in ("n_attractors", "dominant_period",
                                                     "max_period")}
    out.update({k: np.full(n, np.nan) for k in ("max_lle", "lle_up", "lle_down",
                                                "dominant_fraction", "chaotic_fraction")})
    out.update({k: np.full(n, "", dtype=object) for k in ("dominant_label", "dominant_motion",
                                                           "label_up", "label_down")})
    out["hysteresis"] = np.zeros(n, dtype=bool)
    dom, out["dominant_fraction"] = dominant_runs(att, kind)
    for i in range(n):
        a = att[i]
        ok = a >= 0
        out["n_attractors"][i] = np.unique(a[ok]).size
        if ok.any():
            out["max_lle"][i] = np.nanmax(np.where(ok, lle[i], np.nan))
        periodic = ok & (per[i] > 0)
        out["max_period"][i] = int(per[i][periodic].max()) if periodic.any() else 0
        r = dom[i]
        if r >= 0:
            out["dominant_label"][i] = lab[i, r]
            out["dominant_motion"][i] = mot[i, r]
            out["dominant_period"][i] = per[i, r]
        else:
            out["dominant_label"][i] = out["dominant_motion"][i] = "divergent"
        if grid.size:
            out["chaotic_fraction"][i] = float(np.mean(mot[i, grid] == "chaotic"))
        if up.size:
            out["lle_up"][i] = lle[i, up[0]]
            out["label_up"][i] = lab[i, up[0]]
        if down.size:
            out["lle_down"][i] = lle[i, down[0]]
            out["label_down"][i] = lab[i, down[0]]
        if up.size and down.size:
            au, ad = a[up[0]], a[down[0]]
            out["hysteresis"][i] = bool(au >= 0 and ad >= 0 and au != ad)
    return out


def parameter_plane(model, x_param: str = "Omega", x_values=None, y_param: str = "b",
                    y_values=None, *, ics=None, grid=(3, 3), box=None, sweeps=("up", "down"),
                    transient: int = 300, record: int = 64, lle_periods: int = 500,
                    grid_lle_periods: int | None = None, max_period: int = 32,
                    period_tol: float = PERIOD_TOL, settle_tol: float = 1e-10,
                    chaos_margin: float = CHAOS_MARGIN, bound: float = DEFAULT_BOUND,
                    chunk: int = 64, store=None, overwrite: bool = False, progress=False,
                    max_transient: int = MAX_TRANSIENT, scheduler="auto", workers: int = 2,
                    threads_per_worker: int = 1, host: str | None = None,
                    sweep_start=None, observable: str | None = None):
    """Map the plane ``x_param x y_param`` to attractor type and largest exponent.

    Every row (one ``y`` value) is a ``bifurcation_diagram`` over ``x_values`` with the given
    settings (sweeps run along ``x``).  Returns an xarray Dataset with dimensions
    ``(y_param, x_param)`` and the variables described in the module docstring; settings in
    ``attrs``.  ``progress``: True for a rich bar, or a callable receiving
    ``(row, n_rows, ChunkEvent)``.

    ``scheduler``: ``"auto"`` (default) is ``"local"`` when the plane needs at least
    ``geardyn.diagram.settings.AUTO_CLUSTER_STEPS`` grid steps, else None; None computes the rows
    one after the other in this process;
    ``"local"`` (a LocalCluster of ``workers`` x ``threads_per_worker`` on ``host``, default
    loopback), ``"serial"``, a scheduler address (``"tcp://host:8786"``) or a
    ``distributed.Client`` run every chunk of every row as a task of the dask scale-out
    (``geardyn.scaleout``; grid chunks independent, each sweep a chain of chunks), checkpointed
    into ``store`` as chunks complete.  The result is bit-identical whichever runs it, and a
    store is resumed by either (completed chunks verified by size and SHA-256 and skipped).

    Any other ``geardyn.models.PiecewiseLinearModel`` runs on ``model_plane``: every row is a
    ``geardyn.diagram.model_diagram`` (generic exact flow) with ``ics`` (default none: the
    sweeps only), ``sweeps``, ``sweep_start`` (default the origin), ``transient``, ``record``,
    ``lle_periods``, ``max_period``, ``period_tol``, ``chaos_margin``, ``bound`` and the
    ``observable`` (a state coordinate by name; default the first), through the same
    ``scheduler`` / ``store`` options (one piece per row); the other options belong to the
    gear pair's engine.  The gear pair keeps its engine (``sweep_start`` and ``observable``
    are not used there: its sweeps start from the static equilibrium).

    Parameters
    ----------
    model : PiecewiseLinearModel
        The base model.
    x_param, y_param : str
        The parameters along the rows and the columns.
    x_values, y_values : array_like
        Their values (finite, strictly increasing).
    ics, grid, box, sweeps, sweep_start : optional
        The starts of every row, as for ``bifurcation_diagram``.
    transient, record, lle_periods, grid_lle_periods, max_period : int
        Per run and value, as for ``bifurcation_diagram``.
    period_tol, settle_tol, chaos_margin, bound : float
        As for ``bifurcation_diagram``.
    chunk : int
        Values per resumable piece.
    store : str or path, optional
        A zarr store that makes the plane resumable; ``overwrite`` replaces one made with
        other settings.
    overwrite : bool
        See ``store``.
    progress : bool or callable
        See above.
    max_transient : int
        Limit on ``transient``.
    scheduler, workers, threads_per_worker, host : optional
        See above.
    observable : str, optional
        A model's state coordinate shown (not the gear pair).

    Returns
    -------
    xarray.Dataset
        Dimensions ``(y_param, x_param)``: the attractor type (period, chaos) and the largest
        exponent of every cell, settings in ``attrs``.

    Raises
    ------
    ValueError, TypeError
        A bad setting; the whole plane above ``max_memory`` / ``max_work``, checked before any
        row runs.

    Examples
    --------
    >>> import numpy as np, geardyn
    >>> m = geardyn.GearModel.seed_study()
    >>> pl = geardyn.parameter_plane(m, "Omega", np.linspace(0.6, 0.7, 3), "b",
    ...                              np.linspace(0.5, 0.6, 2), grid=(2, 2), transient=50,
    ...                              record=8, max_period=4, lle_periods=50)
    >>> pl.sizes["b"], pl.sizes["Omega"]
    (2, 3)
    """
    if not isinstance(model, GearModel):
        return model_plane(model, x_param, x_values, y_param, y_values, ics=ics,
                           sweeps=sweeps, sweep_start=sweep_start, transient=transient,
                           record=record, lle_periods=lle_periods, max_period=max_period,
                           period_tol=period_tol, chaos_margin=chaos_margin, bound=bound,
                           observable=observable, store=store, overwrite=overwrite,
                           progress=progress, scheduler=scheduler, workers=workers,
                           threads_per_worker=threads_per_worker, host=host)
    _checks.require_model(model)
    x_param = check_param(x_param)
    y_param = check_param(y_param)
    if x_param == y_param:
        raise ValueError(f"x_param and y_param must differ, both are {x_param!r}")
    if x_values is None or y_values is None:
        raise ValueError("x_values and y_values must be given")
    yv = check_values(y_values, "y_values")
    opts = {"ics": ics, "grid": grid, "box": box, "sweeps": sweeps, "transient": transient,
            "record": record, "lle_periods": lle_periods, "grid_lle_periods": grid_lle_periods,
            "max_period": max_period, "period_tol": period_tol, "settle_tol": settle_tol,
            "bound": bound, "chunk": chunk, "max_transient": max_transient}
    s0 = make_settings(_row_model(model, y_param, yv[0]), x_param, x_values, **opts)
    check_plane(model, x_param, s0.n_values, s0.values, y_param, yv,
                len(s0.ics) + len(s0.sweeps), s0.transient,
                s0.record, max(s0.record, s0.lle_periods, s0.grid_lle_periods), store is None)
    rows_settings = [make_settings(_row_model(model, y_param, y), x_param, x_values, **opts)
                     for y in yv]
    plane_settings = {"kind": "parameter_plane", "x_param": x_param, "y_param": y_param,
                      "rows": rows_settings, "engine": engine_fingerprint()}
    scheduler = auto_scheduler(scheduler, sum(work_steps(s) for s in rows_settings))
    if scheduler is not None:
        scaleout.check_scheduler(scheduler)
        scaleout._check_workers(workers, threads_per_worker)
    sink = MemorySink() if store is None else ChunkStore(store, plane_settings,
                                                         overwrite=overwrite)
    recomputed = report_corrupt(sink)
    jobs = [(s, _PrefixedSink(sink, f"row{j}")) for j, s in enumerate(rows_settings)]
    bar = None
    if progress is True:
        from rich.progress import Progress

        n_bar = len(yv) if scheduler is None else sum(
            not sk.is_done(k) for s, sk in jobs for k in piece_keys(s))
        bar = Progress()
        bar.start()
        task = bar.add_task(f"{y_param} x {x_param} plane", total=n_bar)

    def report(j, ev):
        if callable(progress):
            progress(j, len(yv), ev)
        if bar is not None and (scheduler is not None or ev.step == ev.n_steps - 1):
            bar.update(task, advance=1)

    t0 = time.perf_counter()
    try:
        run = run_engine(jobs, scheduler, workers, threads_per_worker, host, report)
    finally:
        if bar is not None:
            bar.stop()
    summaries = [summarize_row(assemble(s, sk, chaos_margin=chaos_margin)) for s, sk in jobs]
    ds = _stack_rows(summaries, y_param, yv, x_param, np.array(rows_settings[0].values))
    s0 = rows_settings[0]
    ds.attrs.update({
        "x_param": x_param, "y_param": y_param, "transient": s0.transient,
        "record": s0.record, "lle_periods": s0.lle_periods,
        "grid_lle_periods": s0.grid_lle_periods, "max_period": s0.max_period,
        "period_tol": s0.period_tol, "settle_tol": s0.settle_tol, "n_ics": len(s0.ics),
        "sweeps": list(s0.sweeps), "chaos_margin": float(chaos_margin),
        "match_tol": C.MATCH_TOL, "cloud_tol": C.CLOUD_TOL,
        "settings_json": json.dumps(canonical({k: v for k, v in plane_settings.items()
                                               if k != "engine"}), sort_keys=True),
        **{f"model_{f}": float(getattr(model, f)) for f in
           ("zeta", "Wm", "We", "chi", "beta_deg", "b", "Omega", "phi")},
    })
    return attach_run(ds, {**run, "compute_seconds": time.perf_counter() - t0,
                           "store": "" if store is None else str(store),
                           "store_recomputed": recomputed})


# -- any model ------------------------------------------------------------------------------------
#: the per-point variables of a plane, in the order they are stored
_NUMERIC = ("n_attractors", "dominant_period", "max_period", "max_lle", "lle_up", "lle_down",
            "dominant_fraction", "chaotic_fraction", "hysteresis")
_TEXT = ("dominant_label", "dominant_motion", "label_up", "label_down")


def _model_row(model, x_param, x_values, kw, observable):
    """One row of ``model_plane`` (a dask task): the per-point summaries of the diagram of
    ``model`` over ``x_param``, plus the observable's range over the dominant run's recorded
    Poincare points (``obs_min`` / ``obs_max``).  Plain lists (JSON-able)."""
    ds = model_diagram(model, x_param, x_values, observable=observable, **kw)
    sm = summarize_row(ds)
    dom, _ = dominant_runs(ds["attractor"].values, ds["kind"].values)
    pts = ds[ds.attrs["observable"]].values  # (values, runs, points)
    lo = np.full(len(dom), np.nan)
    hi = np.full(len(dom), np.nan)
    for i, r in enumerate(dom):
        if r >= 0:
            lo[i], hi[i] = np.nanmin(pts[i, r]), np.nanmax(pts[i, r])
    out = {k: [bool(v) if k == "hysteresis" else float(v) for v in sm[k]] for k in _NUMERIC}
    out.update({k: [str(v) for v in sm[k]] for k in _TEXT})
    out["obs_min"] = lo.tolist()
    out["obs_max"] = hi.tolist()
    return out


def model_plane(model, x_param: str = "Omega", x_values=None, y_param: str | None = None,
                y_values=None, *, ics=None, sweeps=("up", "down"), sweep_start=None,
                transient: int = 300, record: int = 64, lle_periods: int = 500,
                max_period: int = 32, period_tol: float = PERIOD_TOL,
                chaos_margin: float = CHAOS_MARGIN, bound: float = DEFAULT_BOUND,
                observable: str | None = None, store=None, overwrite: bool = False,
                progress=False, scheduler="auto", workers: int = 2, threads_per_worker: int = 1,
                host: str | None = None):
    """The parameter plane of any ``PiecewiseLinearModel`` (see ``parameter_plane``).

    Every row is a ``model_diagram`` over ``x_values`` at one ``y`` value, reduced per point
    as the gear pair's plane is (``summarize_row``: attractors by ``census.
    run_attractors``, dominant attractor of the grid runs or the sweeps, exponents, labels
    ``n-c1-c2-...`` by the model's label rule), plus ``<observable>_min`` / ``_max``: the range
    of the observable over the dominant run's recorded Poincare points.  Rows are the pieces of
    ``geardyn.scaleout.run_pieces`` when ``scheduler`` is given (else computed here, in order);
    with ``store`` every finished row is kept in the store's manifest (written atomically), so
    an interrupted plane resumes at its first unfinished row.  ``progress``: a callable
    receiving ``(row, n_rows, None)`` after each row.
    """
    require_pwl_model(model)
    names = list(model.parameters)
    for label, p in (("x_param", x_param), ("y_param", y_param)):
        if p not in names:
            raise ValueError(f"{label}: unknown parameter name {p!r}; the parameters of "
                             f"{type(model).__name__} are {names}")
    if x_param == y_param:
        raise ValueError(f"x_param and y_param must differ, both are {x_param!r}")
    if x_values is None or y_values is None:
        raise ValueError("x_values and y_values must be given")
    xv = check_values(x_values, "x_values")
    yv = check_values(y_values, "y_values")
    state_names = list(model.state_names)
    obs = state_names[0] if observable is None else observable
    if obs not in state_names:
        raise ValueError(f"unknown observable {obs!r}; the state coordinates of "
                         f"{type(model).__name__} are {state_names}")
    kw = {"ics": None if ics is None else as_model_states(model, ics, "ics")[0].tolist(),
          "sweeps": (sweeps,) if isinstance(sweeps, str) else tuple(sweeps),
          "sweep_start": None if sweep_start is None else
          as_model_states(model, sweep_start, "sweep_start")[0].tolist(), "transient": transient,
          "record": record, "lle_periods": lle_periods, "max_period": max_period,
          "period_tol": period_tol, "chaos_margin": chaos_margin, "bound": bound}
    # the whole plane's resources first (cheap), then every setting on the first row's first
    # value, before anything runs or is stored
    n_runs = (0 if kw["ics"] is None else len(kw["ics"])) + len(kw["sweeps"])
    counts = [_checks.as_count(v, name, 0) for v, name in
              ((transient, "transient"), (record, "record"), (lle_periods, "lle_periods"))]
    check_plane(model, x_param, len(xv), xv, y_param, yv, n_runs, counts[0], counts[1],
                max(counts[1], counts[2]), store is None)
    model_diagram(_row_model(model, y_param, yv[0]), x_param, xv[:1], observable=obs,
                  **{**kw, "transient": 0, "lle_periods": 0})
    rows = [_row_model(model, y_param, y) for y in yv]
    scheduler = auto_scheduler(scheduler, limits.total_steps(model, x_param, xv) * len(rows)
                               * n_runs * (transient + max(record, lle_periods)))
    if scheduler is not None:
        scaleout.check_scheduler(scheduler)
        scaleout._check_workers(workers, threads_per_worker)
    settings = {"kind": "model_plane", "model": type(model).__name__, "rows": rows,
                "x_param": x_param, "x_values": xv, "y_param": y_param, "observable": obs,
                "options": kw, "engine": model_engine()}
    sink = MemorySink() if store is None else ChunkStore(store, settings, overwrite=overwrite)
    recomputed = report_corrupt(sink)
    t0 = time.perf_counter()
    pieces = [(f"row/{j}", (m, x_param, xv, kw, obs)) for j, m in enumerate(rows)]
    if scheduler is None:
        computed = 0
        for j, (key, args) in enumerate(pieces):
            if not sink.is_done(key):
                sink.mark_done(key, _model_row(*args))
                computed += 1
            if callable(progress):
                progress(j, len(rows), None)
        run = {"scheduler": "none (this process)", "workers": 1, "pieces_computed": computed,
               "pieces_skipped": len(rows) - computed, "pieces_resubmitted": 0}
    else:
        def report(done, total, key):
            if callable(progress):
                progress(int(key.split("/")[1]), len(rows), None)

        stats = scaleout.run_pieces(
            _model_row, [scaleout.Piece(k, a) for k, a in pieces], sink, lambda k, r: r,
            scheduler=scheduler, workers=workers, threads_per_worker=threads_per_worker,
            host=host or scaleout.DEFAULT_HOST, progress=report)
        run = {"scheduler": stats.scheduler, "workers": int(stats.workers),
               "pieces_computed": stats.computed, "pieces_skipped": stats.skipped,
               "pieces_resubmitted": stats.resubmitted}
    ds = _model_rows(obs, [sink.meta(k) for k, _ in pieces], y_param, yv, x_param, xv)
    ds.attrs.update({
        "model": type(model).__name__, "x_param": x_param, "y_param": y_param,
        "observable": obs, "transient": int(transient), "record": int(record),
        "lle_periods": int(lle_periods), "max_period": int(max_period),
        "period_tol": float(period_tol), "chaos_margin": float(chaos_margin),
        "n_ics": 0 if ics is None else len(kw["ics"]), "sweeps": list(kw["sweeps"]),
        "match_tol": C.MATCH_TOL, "cloud_tol": C.CLOUD_TOL,
        "settings_json": json.dumps(canonical({k: v for k, v in settings.items()
                                               if k != "engine"}), sort_keys=True),
        "model_json": json.dumps(canonical(model), sort_keys=True),
    })
    return attach_run(ds, {**run, "compute_seconds": time.perf_counter() - t0,
                           "store": "" if store is None else str(store),
                           "store_recomputed": recomputed})


def _stack_rows(summaries, y_param, yv, x_param, xv):
    """The plane's Dataset from the per-row summaries (``summarize_row`` dicts of arrays over
    ``x``): every key stacked along ``y`` (text as str)."""
    data = {}
    for key in summaries[0]:
        arr = np.stack([sm[key] for sm in summaries])
        if arr.dtype == object:
            arr = arr.astype(str)
        data[key] = ((y_param, x_param), arr)
    return xr.Dataset(data, coords={y_param: yv, x_param: xv})


def _model_rows(obs, res, y_param, yv, x_param, xv):
    """The Dataset of ``model_plane`` from its rows' JSON-able results (``_model_row``): the
    ``_NUMERIC`` variables with their integer / boolean types, the ``_TEXT`` labels and the
    observable's range ``<obs>_min`` / ``<obs>_max``."""
    dims = (y_param, x_param)
    data = {}
    for k in _NUMERIC:
        arr = np.array([r[k] for r in res], dtype=float)
        if k in ("n_attractors", "dominant_period", "max_period"):
            arr = arr.astype(np.int64)
        elif k == "hysteresis":
            arr = arr.astype(bool)
        data[k] = (dims, arr)
    for k in _TEXT:
        data[k] = (dims, np.array([r[k] for r in res], dtype=str))
    data[f"{obs}_min"] = (dims, np.array([r["obs_min"] for r in res], dtype=float))
    data[f"{obs}_max"] = (dims, np.array([r["obs_max"] for r in res], dtype=float))
    return xr.Dataset(data, coords={y_param: yv, x_param: xv})


def _row_model(model, y_param: str, y):
    """The model of the plane's row at ``y_param = y`` (its rule violations named as
    ``y_values``)."""
    try:
        return model.replace(**{y_param: float(y)})
    except ValueError as exc:
        raise ValueError(f"y_values: {exc}") from exc

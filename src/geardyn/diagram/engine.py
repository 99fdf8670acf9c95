"""The compute engine of a gear-pair bifurcation diagram: pieces of chunks in one kernel call.

Work is split into *steps* of ``chunk`` consecutive values.  Step ``s`` computes the grid runs of
chunk ``s``, the up sweep over chunk ``s`` and the down sweep over chunk ``n_chunks - 1 - s``, all
in one parallel kernel call (``geardyn.kernels.sweep.run_tasks``, ``run_pieces``).  Each of
these three *pieces* is written into a sink (``MemorySink``, or a ``geardyn.storage.ChunkStore``
that makes the run resumable) as soon as it is finished and marked complete together with the
state its sweep continues from (``store_piece``); ``compute`` skips the completed pieces of a
reopened store.  Every row's result depends only on the settings and its start state, so a
resumed run ends bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import hashlib
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from ..kernels import sweep as K
from ..storage import canonical
from ..stroboscopic import propagators
from .settings import DiagramSettings


def engine_fingerprint() -> str:
    """Digest of everything that determines the numbers besides the settings: the kernel and
    propagator sources and the numba / numpy versions.  Part of a store's settings, so that a
    store written by other numerics is never silently resumed."""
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


def allocate(sink, s: DiagramSettings):
    """Create the arrays of every piece of ``s`` in ``sink`` (kept when they exist)."""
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
    allocate(sink, s)
    nc = s.n_chunks
    ics = np.array(s.ics, dtype=float).reshape(-1, 2)
    carry = {k: np.array(st, dtype=float) for k, st in zip(s.sweeps, s.sweep_start, strict=True)}
    bar = ProgressBar(progress, nc, s)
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


class ProgressBar:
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

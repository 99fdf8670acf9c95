"""The diagrams' pieces on the dask scale-out (``geardyn.scaleout``), and the choice of engine.

``compute_distributed`` submits every grid chunk as an independent task and each sweep as a
chain of tasks (the next chunk when the previous one is complete, from its end state); the
results are written in the calling process as pieces complete and are those of
``engine.compute`` bit for bit.  ``run_engine`` runs a list of diagrams either way and returns
their run record (``geardyn.diagram.runlog``).
"""

from __future__ import annotations

import time

from .. import scaleout
from .engine import ChunkEvent, allocate, compute, compute_piece, piece_keys, store_piece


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
    sink = _JobSink([sk for _, sk in jobs])
    for s, sk in jobs:
        allocate(sk, s)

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

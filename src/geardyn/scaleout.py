"""Scale-out of large parameter sweeps with dask.distributed, resumable through zarr.

A sweep is a list of independent *pieces* (``key``, ``args``): ``fn(*args)`` computes one piece
on a worker and returns plain numpy data; the client writes each result into a
``geardyn.storage.ChunkStore`` (zarr arrays chunked at piece boundaries) and marks the piece
complete in the store's manifest.  So

* a worker that dies loses only the pieces it was computing: the scheduler (or, after repeated
  losses, this module) resubmits them, and the sweep completes with every piece;
* an interrupted client (Ctrl-C, SIGKILL, a lost scheduler) loses only the pieces in flight; a
  rerun with the same store skips the completed pieces;
* because a piece depends only on its arguments, the result is bit-identical whichever worker
  computed it, with or without losses and restarts.

A piece may release follow-up pieces once it is complete (``follow``): a parameter sweep's next
chunk starts from the state its previous chunk ended in, so the chunks of one sweep run one
after the other while independent pieces (other sweeps, grid chunks, other rows) run beside
them.  Users: ``geardyn.gears.design.design_map`` (rows of a design map),
``geardyn.bifurcation_diagram`` and ``geardyn.diagram.parameter_plane`` (``scheduler=``; the
chunks of the diagram engine, ``geardyn.diagram.distributed.compute_distributed``).

Where pieces run (``scheduler``):

``"local"`` (default)
    a ``distributed.LocalCluster`` of ``workers`` processes with ``threads_per_worker`` threads
    each (numba's thread count in each task is set to the same number, so 2 workers x 1 thread
    use 2 cores), listening on loopback (``host="127.0.0.1"``) unless told otherwise, dashboard
    disabled (``dashboard=True`` puts it on ``host`` at a free port).
``"serial"``
    in this process, no dask (the reference and the benchmark's one-process baseline).
an address (``"tcp://10.0.0.5:8786"``)
    an existing scheduler; its workers must have geardyn (same version) installed.  The client
    still writes the store, so it needs no file system shared with the workers.
a ``distributed.Client``
    used as is (not closed).
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

__all__ = ["DEFAULT_HOST", "Piece", "SweepStats", "cluster_client", "run_pieces",
           "check_scheduler"]

#: the interface a LocalCluster listens on unless told otherwise
DEFAULT_HOST = "127.0.0.1"
#: resubmissions of one piece after its worker was lost (beyond the scheduler's own retries)
MAX_RESUBMITS = 3
#: seconds to wait for a scheduler given by its address
CONNECT_TIMEOUT = 30.0


@dataclass(frozen=True)
class Piece:
    """One unit of work: ``fn(*args)`` gives the data written under ``key``; pieces of higher
    ``priority`` run first when workers are busy (dask's task priority; e.g. the next chunk
    of a sweep, which others wait for)."""

    key: str
    args: tuple
    priority: int = 0


@dataclass
class SweepStats:
    """What a ``run_pieces`` call did."""

    total: int
    computed: int
    skipped: int
    resubmitted: int
    seconds: float
    scheduler: str
    workers: int


def check_scheduler(scheduler) -> str | object:
    """``"local"``, ``"serial"``, a scheduler address or a ``distributed.Client``."""
    if scheduler is None:
        return "local"
    if isinstance(scheduler, str):
        s = scheduler.strip()
        if not s:
            raise ValueError("scheduler must be 'local', 'serial' or an address such as "
                             "tcp://host:8786, got an empty string")
        if s in ("local", "serial"):
            return s
        if "://" not in s and ":" not in s:
            raise ValueError(f"scheduler = {scheduler!r} is neither 'local', 'serial' nor an "
                             f"address (tcp://host:port)")
        host, _, port = s.split("://", 1)[-1].rpartition(":")
        if not host or not port.isdigit() or not 0 < int(port) < 65536:
            raise ValueError(f"scheduler = {scheduler!r} is not an address of the form "
                             f"tcp://host:port (port an integer in 1..65535)")
        return s
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - distributed is a dependency
        Client = ()
    if isinstance(scheduler, Client):
        return scheduler
    raise TypeError(f"scheduler must be a string or a distributed.Client, got {scheduler!r}")


def _check_workers(workers, threads_per_worker):
    from . import _checks

    return (_checks.as_count(workers, "workers", 1),
            _checks.as_count(threads_per_worker, "threads_per_worker", 1))


def set_worker_threads(n: int) -> int:
    """Limit numba's threads in this process (called on every worker)."""
    import numba

    n = max(1, min(int(n), numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(n)
    return n


@contextlib.contextmanager
def cluster_client(scheduler="local", workers: int = 2, threads_per_worker: int = 1, *,
                   host: str = DEFAULT_HOST, dashboard: bool = False,
                   silence_logs: int = 40) -> Iterator[object]:
    """A ``distributed.Client`` for ``scheduler`` (see the module docstring), closed on exit
    together with any cluster it started.  Yields None for ``"serial"``."""
    scheduler = check_scheduler(scheduler)
    workers, threads_per_worker = _check_workers(workers, threads_per_worker)
    if scheduler == "serial":
        yield None
        return
    from distributed import Client, LocalCluster

    if not isinstance(scheduler, str):
        yield scheduler
        return
    if scheduler != "local":
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ValueError(f"scheduler = {scheduler!r}: no dask scheduler answered there "
                             f"within {CONNECT_TIMEOUT:g} s ({exc}); start one (`dask "
                             f"scheduler`, workers with geardyn installed) or use "
                             f"scheduler='local'") from None
        try:
            yield client
        finally:
            client.close()
        return
    env = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=threads_per_worker, processes=True, host=host,
        protocol="tcp", worker_dashboard_address=None, silence_logs=silence_logs, env=env,
        # the scheduler always runs an HTTP server (health, metrics; the dashboard when
        # enabled): keep it on ``host`` at a free port instead of 0.0.0.0:8787
        scheduler_kwargs={"dashboard": bool(dashboard), "dashboard_address": f"{host}:0"})
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def _n_workers(client) -> int:
    try:
        return len(client.scheduler_info().get("workers", {}))
    except Exception:  # pragma: no cover - informational only
        return 0


def run_pieces(fn: Callable, pieces: Sequence[Piece], sink, write: Callable, *,
               scheduler="local", workers: int = 2, threads_per_worker: int = 1,
               host: str = DEFAULT_HOST, dashboard: bool = False,
               progress: Callable | None = None, max_resubmits: int = MAX_RESUBMITS,
               serial_threads: int | None = None, follow: Callable | None = None,
               total: int | None = None, skipped: int | None = None) -> SweepStats:
    """Compute every piece not yet complete in ``sink`` and write it there.

    ``sink`` has ``is_done(key)`` and ``mark_done(key, meta)`` (a ``ChunkStore`` or the
    in-memory ``MemorySink``); ``write(key, result)`` stores one piece's result (called in this
    process, in completion order) before the piece is marked complete, and may return the
    piece's metadata for ``mark_done`` (e.g. the state a sweep continues from).  ``follow(key,
    result)``, called after the piece is marked, returns the pieces it releases (submitted at
    once; skipping completed ones is the caller's business); ``total`` and ``skipped`` then
    count every piece of the sweep and those found complete (defaults: from ``pieces``).
    ``progress(done, total, key)`` is called after each piece (an exception raised there
    interrupts the sweep: what is marked stays marked).  ``serial_threads``: numba threads for
    ``"serial"`` (default: all).
    """
    t0 = time.perf_counter()
    todo = [p for p in pieces if not sink.is_done(p.key)]
    total = len(pieces) if total is None else int(total)
    done = total - len(todo) if skipped is None else int(skipped)
    stats = SweepStats(total, 0, done, 0, 0.0, "serial", 1)

    def finish(piece, result):
        nonlocal done
        meta = write(piece.key, result)
        sink.mark_done(piece.key, meta if meta is not None else {})
        stats.computed += 1
        done += 1
        if progress is not None:
            progress(done, total, piece.key)
        return list(follow(piece.key, result)) if follow is not None else []

    with cluster_client(scheduler, workers, threads_per_worker, host=host,
                        dashboard=dashboard) as client:
        if client is None:
            if serial_threads is not None:
                import numba

                before = numba.get_num_threads()
                set_worker_threads(serial_threads)
            try:
                queue = list(todo)
                while queue:
                    piece = queue.pop(0)
                    queue.extend(finish(piece, fn(*piece.args)))
            finally:
                if serial_threads is not None:
                    numba.set_num_threads(before)
        else:
            stats.scheduler = str(scheduler) if isinstance(scheduler, str) else \
                f"client of {getattr(client.scheduler, 'address', '?')}"
            stats.workers = _n_workers(client)
            _run_distributed(client, fn, todo, finish, stats, max_resubmits,
                             threads_per_worker if scheduler == "local" else None)
    stats.seconds = time.perf_counter() - t0
    return stats


def _threaded_call(fn, threads, *args):
    """Run ``fn(*args)`` with numba limited to ``threads`` threads (numba's setting is per
    calling thread, so it is made in the worker thread that runs the task)."""
    if threads:
        set_worker_threads(threads)
    return fn(*args)


def _run_distributed(client, fn, todo, finish, stats, max_resubmits, threads):
    from distributed import as_completed

    by_key = {}
    attempts = {}

    def submit(piece):
        attempts[piece.key] = attempts.get(piece.key, 0) + 1
        key = f"geardyn-{piece.key}-{os.getpid()}-{attempts[piece.key]}-{time.time_ns()}"
        fut = client.submit(_threaded_call, fn, threads, *piece.args, key=key, pure=False,
                            retries=1, priority=piece.priority)
        by_key[fut.key] = piece
        return fut

    ac = as_completed([submit(p) for p in todo])
    try:
        for fut in ac:
            piece = by_key.pop(fut.key)
            try:
                result = fut.result()
            except Exception as exc:
                # a worker lost several times (KilledWorker) or a transient error: resubmit a
                # bounded number of times; a genuine bug in fn raises every time and ends here
                if attempts[piece.key] > max_resubmits or not _is_loss(exc):
                    raise
                stats.resubmitted += 1
                ac.add(submit(piece))
                continue
            finally:
                fut.release()
            for nxt in finish(piece, result):
                ac.add(submit(nxt))
    finally:
        for fut in list(ac.futures):
            fut.cancel()


def _is_loss(exc) -> bool:
    """Whether ``exc`` means a lost worker or connection (not an error raised by the task)."""
    names = {type(e).__name__ for e in (exc, exc.__cause__, exc.__context__) if e is not None}
    return bool(names & {"KilledWorker", "CommClosedError", "CancelledError", "TimeoutError",
                         "FutureCancelledError", "OSError", "ConnectionError"})

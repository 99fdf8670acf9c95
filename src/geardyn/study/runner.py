"""Running a study into a run directory: content hashes, resume, atomic parts, timings.

Layout of a run directory::

    RUN/
      run.json             settings, planned parts and their hashes, environment, history
      study.toml           the study file exactly as given
      log.jsonl            one JSON line per event (run/part start, done, reused), appended
      timings.json         the timing summary of the last run
      parts/<part>/        the finished parts: their files, results.json and part.json
      .work/<part>-<hash>/ a part in progress (resumable stores live here)
      claims.{csv,md,json}, report.md, report.html   (written by geardyn.report)

Each part (``geardyn.study.spec.PartSpec``) has a content hash: SHA-256 of its settings, the
package version and the engine fingerprint of the numerics (``numerics_fingerprint``: the
sources of every module that computes a part's numbers or files, numba / numpy / scipy
versions).  ``part.json`` records the size and SHA-256 of every file of the part, and of every
file inside its zarr stores.  A part whose ``parts/<part>/part.json`` carries the same hash is
reused only when all its files match those records (``verify_part``); a changed, truncated,
missing, extra or swapped file is reported by name (progress line and a ``part_corrupt`` log
event) and the part is recomputed.  A part runs in ``.work/<part>-<hash>`` and is moved into
``parts/`` with a rename once its ``part.json`` is written, so a process killed at any point
leaves every part either finished (and kept) or unfinished (and redone); the Figure-1 and phase
comparison parts keep their resumable chunk stores in the work directory, so even an unfinished
diagram restarts from its last completed chunk.  Every file is written atomically (temporary
file, fsync, rename).

A run directory that holds another study (different part hashes) is refused unless
``update=True``, which recomputes only the parts whose hash changed and drops parts no longer
in the study.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import shutil
import sys
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from .._version import __version__
from ..storage import (
    LOCK_NAME,
    atomic_write_json,
    atomic_write_text,
    canonical,
    check_record,
    directory_lock,
    file_record,
    settings_hash,
    sha256_file,  # noqa: F401 - re-exported: the tests check recorded hashes with it
)
from .spec import PartSpec, Study

RUN_FORMAT = "geardyn-study-run-1"
LOCK = LOCK_NAME
PART_FORMAT = "geardyn-study-part-1"


class RunDirError(ValueError):
    """The run directory cannot be used (other study, not a run directory, not writable)."""


# -- environment ----------------------------------------------------------------------------------
#: package paths (relative to ``geardyn/``) that cannot change a part's numbers or files: the
#: command line, the report and claims (built from the stored results at report time), the
#: study file schema (its settings are hashed themselves) and the demo.  Every other module of
#: the package is numerics (the gear-geometry front end too: the seed_vs_geometry part uses it).
PRESENTATION = ("cli/", "report/", "plots/design.py", "demo.py", "study/runner.py",
                "study/claims.py", "study/claims_figures.py", "study/claims_basins.py",
                "study/verdicts.py", "study/spec.py", "study/convert.py", "study/schema.py",
                "study/resolve.py", "study/profiles.py", "study/__init__.py")


def numerics_fingerprint(package=None) -> str:
    """SHA-256 of the sources of every ``.py`` module of the package ``package`` (default: the
    installed geardyn) except ``PRESENTATION`` -- the kernels, the map, shooting, Floquet,
    Lyapunov, the diagram, continuation and basins code, the plots and the part runners --
    together with the numba, numpy and scipy versions.  Part of every part's hash, so a change
    to any of them recomputes the parts instead of reusing stale ones."""
    import numba
    import numpy as np
    import scipy

    pkg = Path(package) if package is not None else Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for f in sorted(pkg.rglob("*.py")):
        rel = f.relative_to(pkg).as_posix()
        if "__pycache__" in rel or any(rel == x or (x.endswith("/") and rel.startswith(x))
                                       for x in PRESENTATION):
            continue
        h.update(rel.encode() + b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    h.update(f"numba {numba.__version__} numpy {np.__version__} scipy {scipy.__version__}"
             .encode())
    return h.hexdigest()


def engine() -> str:
    """The engine fingerprint of a study's parts (``numerics_fingerprint``)."""
    return numerics_fingerprint()


def environment() -> dict:
    """Package versions and the machine, stored with every run."""
    from importlib import metadata

    vers = {}
    for pkg in ("numpy", "scipy", "numba", "xarray", "zarr", "pandas", "matplotlib", "click",
                "rich", "h5py", "h5netcdf"):
        try:
            vers[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            vers[pkg] = None
    return {"geardyn": __version__, "python": platform.python_version(),
            "platform": platform.platform(), "machine": platform.machine(),
            "cpu_count": os.cpu_count(), "packages": vers}


def part_hash(part: PartSpec, engine_fp: str) -> str:
    return settings_hash({"format": PART_FORMAT, "kind": part.kind, "name": part.name,
                          "settings": part.settings, "geardyn": __version__,
                          "engine": engine_fp})


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def verify_part(d: Path, meta: dict, shown: str | None = None) -> str | None:
    """``None`` when every file recorded in the part's ``meta["files"]`` (its ``part.json``)
    matches its recorded size and SHA-256 (zarr stores file by file, with no file missing or
    extra); otherwise a sentence naming the first file that does not, as ``parts/<part>/<file>``
    (or ``shown/<file>``)."""
    d = Path(d)
    shown = f"parts/{d.name}" if shown is None else shown
    files = meta.get("files")
    if not isinstance(files, dict) or "results.json" not in files:
        return f"{shown}/part.json lists no results.json"
    for rel in sorted(files):
        bad = check_record(d / rel, files[rel], f"{shown}/{rel}")
        if bad is not None:
            return bad
    return None


# -- progress -------------------------------------------------------------------------------------
class _Task:
    def __init__(self, owner, tid):
        self.owner, self.tid = owner, tid

    def update(self, completed=None, total=None, description=None):
        if self.owner.bar is not None:
            kw = {k: v for k, v in (("completed", completed), ("total", total),
                                    ("description", description)) if v is not None}
            self.owner.bar.update(self.tid, **kw)

    def done(self):
        if self.owner.bar is not None:
            t = self.owner.bar.tasks[[x.id for x in self.owner.bar.tasks].index(self.tid)]
            self.owner.bar.update(self.tid, total=t.total or 1, completed=t.total or 1)


class Progress:
    """Progress display of a study: rich bars on a terminal, plain lines otherwise, nothing
    when ``quiet``.  Parts call ``task(description, total)`` and update the handle."""

    def __init__(self, mode: str = "auto", stream=None):
        self.stream = stream or sys.stderr
        if mode == "auto":
            mode = "bar" if getattr(self.stream, "isatty", lambda: False)() else "plain"
        self.mode = mode
        self.bar = None

    def __enter__(self):
        if self.mode == "bar":
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                SpinnerColumn,
                TextColumn,
                TimeElapsedColumn,
            )
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress(SpinnerColumn(), TextColumn("{task.description}"),
                                    BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                                    console=Console(file=self.stream), transient=False)
            self.bar.start()
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()
            self.bar = None

    def task(self, description: str, total=None) -> _Task:
        if self.bar is None:
            return _Task(self, None)
        return _Task(self, self.bar.add_task(description, total=total))

    def line(self, text: str) -> None:
        if self.mode == "quiet":
            return
        if self.bar is not None:
            self.bar.console.print(text, markup=False, highlight=False)
        else:
            print(text, file=self.stream, flush=True)


# -- the run directory ----------------------------------------------------------------------------
@dataclass
class PartOutcome:
    name: str
    kind: str
    status: str  # computed / resumed / reused / finalized
    seconds: float
    hash: str
    note: str = ""  # e.g. why a finished part was recomputed


@dataclass
class RunResult:
    path: Path
    outcomes: list[PartOutcome] = field(default_factory=list)
    seconds: float = 0.0
    report: dict = field(default_factory=dict)

    def timings(self) -> dict:
        return {"total_seconds": self.seconds,
                "parts": [o.__dict__ for o in self.outcomes],
                "report_seconds": self.report.get("seconds")}


def _check_writable(path: Path) -> None:
    try:
        if path.exists() and not path.is_dir():
            raise RunDirError(f"output directory {path} exists and is not a directory")
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".geardyn-write-test-{uuid.uuid4().hex}"
        probe.write_bytes(b"")
        probe.unlink()
    except RunDirError:
        raise
    except OSError as exc:
        raise RunDirError(f"cannot write to output directory {path}: "
                          f"{exc.strerror or exc}") from None


class RunDir:
    """A run directory (see the module docstring)."""

    def __init__(self, path):
        self.path = Path(path)

    @property
    def manifest_path(self) -> Path:
        return self.path / "run.json"

    def manifest(self) -> dict | None:
        try:
            with open(self.manifest_path, encoding="utf-8") as fh:
                m = json.load(fh)
        except FileNotFoundError:
            return None
        except (OSError, json.JSONDecodeError) as exc:
            raise RunDirError(f"{self.manifest_path} is unreadable ({exc}); not a usable run "
                              f"directory") from None
        if not isinstance(m, dict) or m.get("format") != RUN_FORMAT:
            raise RunDirError(f"{self.manifest_path} is not a geardyn study run manifest")
        return m

    def part_dir(self, name: str) -> Path:
        return self.path / "parts" / name

    def work_dir(self, name: str, h: str) -> Path:
        return self.path / ".work" / f"{name}-{h[:16]}"

    def log(self, event: str, **data) -> None:
        rec = {"time": _now(), "event": event, **canonical(data)}
        with open(self.path / "log.jsonl", "a", encoding="utf-8") as fh:
            fh.write(json.dumps(rec, sort_keys=True) + "\n")
            fh.flush()

    def finished_part(self, name: str, h: str) -> dict | None:
        """The ``part.json`` of a finished part with hash ``h`` (its files are checked by
        ``verify_part``: a missing one is reported, not silently recomputed)."""
        return _complete_part(self.part_dir(name), h)


def _complete_part(d: Path, h: str) -> dict | None:
    f = d / "part.json"
    try:
        with open(f, encoding="utf-8") as fh:
            meta = json.load(fh)
    except (OSError, json.JSONDecodeError):
        return None
    if meta.get("format") != PART_FORMAT or meta.get("hash") != h:
        return None
    return meta


def _lost_part_json(d: Path) -> str | None:
    """A sentence when the finished part directory ``d`` holds files but its ``part.json`` is
    missing or unreadable (so nothing of it can be verified or reused), else None."""
    if not d.is_dir() or not any(d.iterdir()):
        return None
    f = d / "part.json"
    if not f.is_file():
        return f"parts/{d.name}/part.json is missing"
    try:
        with open(f, encoding="utf-8") as fh:
            json.load(fh)
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        return f"parts/{d.name}/part.json cannot be read ({type(exc).__name__})"
    return None


def prepare(study: Study, out, *, update: bool = False) -> tuple[RunDir, dict, dict]:
    """Check ``out`` for ``study`` and write its manifest; returns the run directory, the
    planned parts ``{name: hash}`` and the old manifest (or ``{}``)."""
    out = Path(out)
    _check_writable(out)
    rd = RunDir(out)
    eng = engine()
    planned = {p.name: part_hash(p, eng) for p in study.parts()}
    old = rd.manifest()
    if old is None:
        others = [p.name for p in out.iterdir()
                  if not p.name.startswith(".geardyn-write") and p.name != LOCK]
        if others:
            raise RunDirError(f"{out} is not empty and is not a geardyn run directory (no "
                              f"run.json); choose an empty or new directory")
        old = {}
    else:
        before = {k: v["hash"] for k, v in old.get("parts", {}).items()}
        if before != planned and not update:
            changed = sorted(k for k in planned if k in before and before[k] != planned[k])
            added = sorted(set(planned) - set(before))
            removed = sorted(set(before) - set(planned))
            what = "; ".join(s for s in (
                f"changed: {', '.join(changed)}" if changed else "",
                f"new: {', '.join(added)}" if added else "",
                f"not in this study: {', '.join(removed)}" if removed else "") if s)
            why = " (the numerics changed: engine fingerprint differs)" if \
                old.get("engine") != eng and set(before) == set(planned) else ""
            raise RunDirError(f"{out} holds a run of other settings ({what}){why}; use --update "
                              f"to recompute only those parts, or another --out directory")
    manifest = {
        "format": RUN_FORMAT,
        "study": {"name": study.name, "source": study.source,
                  "text_sha256": hashlib.sha256(study.text.encode()).hexdigest()},
        "settings": study.settings,
        "parts": {p.name: {"kind": p.kind, "hash": planned[p.name], "settings": p.settings}
                  for p in study.parts()},
        "engine": eng,
        "environment": environment(),
        "created": old.get("created", _now()),
        "updated": _now(),
        "history": old.get("history", []),
    }
    atomic_write_json(out / "run.json", manifest)  # first: it marks a run directory
    atomic_write_text(out / "study.toml", study.text)
    # parts that are no longer in the study (update) and stale work directories
    for d in (out / "parts").glob("*") if (out / "parts").exists() else []:
        if d.name not in planned:
            shutil.rmtree(d, ignore_errors=True)
    for d in (out / ".work").glob("*") if (out / ".work").exists() else []:
        name, _, h = d.name.rpartition("-")
        if name not in planned or planned[name][:16] != h:
            shutil.rmtree(d, ignore_errors=True)
    for d in out.glob(".trash-*"):
        shutil.rmtree(d, ignore_errors=True)
    return rd, planned, old


def _finalize(rd: RunDir, name: str, work: Path) -> None:
    """Move a completed work directory into ``parts/<name>`` (rename; crash-safe)."""
    final = rd.part_dir(name)
    final.parent.mkdir(parents=True, exist_ok=True)
    with contextlib.suppress(FileNotFoundError):
        shutil.rmtree(work / "store")  # resumable stores are not needed once complete
    trash = None
    if final.exists():
        trash = rd.path / f".trash-{name}-{uuid.uuid4().hex[:8]}"
        os.replace(final, trash)
    os.replace(work, final)
    if trash is not None:
        shutil.rmtree(trash, ignore_errors=True)


def run_part(rd: RunDir, part: PartSpec, h: str, progress: Progress) -> PartOutcome:
    from .registry import RESUMABLE, RUNNERS  # the numerics (numba): loaded when a part runs

    note = ""
    done = rd.finished_part(part.name, h)
    if done is not None:
        bad = verify_part(rd.part_dir(part.name), done)
        if bad is None:
            rd.log("part_reused", part=part.name, hash=h)
            return PartOutcome(part.name, part.kind, "reused", 0.0, h)
        note = f"stored results failed verification: {bad}; recomputing the part"
        rd.log("part_corrupt", part=part.name, hash=h, file=bad.split(" ", 1)[0], reason=bad)
        progress.line(f"{part.name}: {note}")
    else:
        bad = _lost_part_json(rd.part_dir(part.name))
        if bad is not None:
            note = f"stored results cannot be verified: {bad}; recomputing the part"
            rd.log("part_corrupt", part=part.name, hash=h, file=bad.split(" ", 1)[0],
                   reason=bad)
            progress.line(f"{part.name}: {note}")
    work = rd.work_dir(part.name, h).resolve()
    fin = _complete_part(work, h)
    if fin is not None:  # killed between part.json and the rename
        bad = verify_part(work, fin, f".work/{work.name}")
        if bad is None:
            _finalize(rd, part.name, work)
            rd.log("part_finalized", part=part.name, hash=h)
            return PartOutcome(part.name, part.kind, "finalized", 0.0, h, note)
        rd.log("part_corrupt", part=part.name, hash=h, file=bad.split(" ", 1)[0], reason=bad)
        progress.line(f"{part.name}: finished work directory failed verification: {bad}; "
                      f"recomputing the part")
        shutil.rmtree(work)
    resumable = part.kind in RESUMABLE
    resumed = work.exists() and any(work.iterdir())
    if resumed and not resumable:
        shutil.rmtree(work)
        resumed = False
    work.mkdir(parents=True, exist_ok=True)
    rd.log("part_start", part=part.name, hash=h, resumed=resumed)
    t0 = time.perf_counter()
    results, files = RUNNERS[part.kind](part, work, progress)
    seconds = time.perf_counter() - t0
    atomic_write_json(work / "results.json", results)
    listing = {}
    for rel in sorted(set(files) | {"results.json"}):
        p = work / rel
        if not p.exists():
            raise RuntimeError(f"part {part.name} did not write its file {rel}")
        listing[rel] = file_record(p)
    meta = {"format": PART_FORMAT, "name": part.name, "kind": part.kind, "hash": h,
            "settings": part.settings, "files": listing, "seconds": seconds,
            "resumed": resumed, "finished": _now(), "environment": environment()}
    atomic_write_json(work / "part.json", meta)
    _finalize(rd, part.name, work)
    rd.log("part_done", part=part.name, hash=h, seconds=seconds)
    return PartOutcome(part.name, part.kind, "resumed" if resumed else "computed", seconds, h,
                       note)


def run_study(study: Study, out, *, update: bool = False, progress: str = "auto",
              report: Callable[[Path], dict] | None = None, stream=None) -> RunResult:
    """Run every part of ``study`` into the run directory ``out`` (see the module docstring).

    ``report`` is the report builder the runner is given (``geardyn.report.build_report``: the
    run directory -> its answer, stored in ``RunResult.report``), called once every part is
    done; None writes no report.  ``progress``: "auto", "bar", "plain", "quiet".  Raises
    ``TypeError`` for a ``report`` that is not callable (``report=True`` included: the runner
    does not know the report package)."""
    if report is not None and not callable(report):
        raise TypeError(f"report must be a report builder such as "
                        f"geardyn.report.build_report (called with the run directory) or None, "
                        f"got {report!r}")
    t_start = time.perf_counter()
    out = Path(out)
    _check_writable(out)
    if not (out / "run.json").exists() and any(
            p.name != LOCK and not p.name.startswith(".geardyn-write") for p in out.iterdir()):
        raise RunDirError(f"{out} is not empty and is not a geardyn run directory (no "
                          f"run.json); choose an empty or new directory")
    with _lock(out):
        return _run_locked(study, out, update, progress, report, stream, t_start)


@contextlib.contextmanager
def _lock(out: Path):
    """An exclusive lock on the run directory (released by the OS when the process dies)."""
    with directory_lock(out, f"another geardyn process is running a study in {out} (it holds "
                             f"the lock {out / LOCK})", RunDirError):
        yield


def _run_locked(study, out, update, progress, report, stream, t_start) -> RunResult:
    rd, planned, _ = prepare(study, out, update=update)
    res = RunResult(rd.path)
    started = _now()
    rd.log("run_start", study=study.name, parts=list(planned))
    with Progress(progress, stream) as pg:
        overall = pg.task(f"study {study.name}", total=len(planned))
        for k, part in enumerate(study.parts()):
            pg.line(f"[{k + 1}/{len(planned)}] {part.name} ...")
            oc = run_part(rd, part, planned[part.name], pg)
            res.outcomes.append(oc)
            pg.line(f"[{k + 1}/{len(planned)}] {part.name}: {oc.status}"
                    + (f" in {oc.seconds:.1f} s" if oc.status in ("computed", "resumed")
                       else ""))
            overall.update(completed=k + 1)
    res.seconds = time.perf_counter() - t_start
    m = rd.manifest()
    m["history"] = m.get("history", []) + [{"started": started, "finished": _now(),
                                            "seconds": res.seconds,
                                            "parts": {o.name: o.status for o in res.outcomes}}]
    atomic_write_json(rd.manifest_path, m)
    if report is not None:
        t0 = time.perf_counter()
        res.report = report(rd.path)
        res.report["seconds"] = time.perf_counter() - t0
        rd.log("report_done", seconds=res.report["seconds"])
    res.seconds = time.perf_counter() - t_start
    atomic_write_json(rd.path / "timings.json", res.timings())
    rd.log("run_done", seconds=res.seconds)
    return res


def timing_table(res: RunResult) -> str:
    """The timing summary as plain text."""
    rows = [(o.name, o.status, f"{o.seconds:8.1f} s") for o in res.outcomes]
    if res.report:
        rows.append(("report", "written", f"{res.report.get('seconds', 0.0):8.1f} s"))
    rows.append(("total", "", f"{res.seconds:8.1f} s"))
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    lines = ["timings:"] + [f"  {a:<{w0}}  {b:<{w1}}  {c}" for a, b, c in rows]
    return "\n".join(lines)

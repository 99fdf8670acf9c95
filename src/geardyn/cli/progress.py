"""Terminal progress of the long subcommands (``continue``, ``diagram``, ``basins``,
``simulate``), shown like ``geardyn study`` shows it.

The display is the study runner's (``geardyn.study.runner.Progress``: rich bars on stderr).  A
command runs in stages; a stage with a known amount of work (the chunks of a diagram) has a bar
that advances, the others a spinner with the elapsed time.  ``--progress`` picks the mode:

* ``auto`` (default): bars when stderr is a terminal and ``--json`` is not given; nothing
  otherwise (a pipe, a log file, a script reading JSON);
* ``bar`` / ``plain``: forced bars / one line per stage start, update and end;
* ``quiet``: nothing.

The environment variable ``GEARDYN_PROGRESS`` sets the default mode.  Progress only ever goes to
stderr, so stdout holds the text or the JSON document alone, whatever the mode.
"""

from __future__ import annotations

import contextlib
import sys
import time

import click

MODES = ("auto", "bar", "plain", "quiet")


def progress_option(f):
    """Add ``--progress`` (the command receives ``progress``, one of ``MODES``)."""
    return click.option(
        "--progress", "progress", type=click.Choice(MODES), default="auto", show_default=True,
        envvar="GEARDYN_PROGRESS",
        help="progress on stderr: auto = bars on a terminal unless --json, nothing otherwise; "
             "bar / plain force bars / lines (stdout stays clean); quiet = none "
             "[env GEARDYN_PROGRESS]")(f)


def resolve_mode(mode: str, as_json: bool, stream=None) -> str:
    """The mode actually used: ``auto`` becomes ``bar`` on a terminal without ``--json``, else
    ``quiet``; the other modes are kept."""
    if mode not in MODES:
        raise ValueError(f"progress mode {mode!r} is not one of {', '.join(MODES)}")
    if mode != "auto":
        return mode
    stream = sys.stderr if stream is None else stream
    tty = getattr(stream, "isatty", lambda: False)()
    return "bar" if tty and not as_json else "quiet"


class Stage:
    """One stage of a command: ``update(completed, total)`` while it runs, ``done()`` at the end
    (``CommandProgress.stage`` calls it)."""

    def __init__(self, owner: CommandProgress, description: str, total=None):
        self.owner, self.description, self.total = owner, description, total
        self.t0 = time.perf_counter()
        self.task = owner.runner.task(description, total=total)
        owner.plain(f"{description} ...")

    def update(self, completed, total=None):
        if total is not None:
            self.total = total
        self.task.update(completed=completed, total=total)
        if self.total:
            self.owner.plain(f"{self.description}: {completed}/{self.total}")

    def chunk_callback(self, ev):
        """A ``bifurcation_diagram`` progress callback (one ``ChunkEvent`` per step)."""
        self.update(ev.step + 1, ev.n_steps)

    def done(self, note: str = ""):
        self.task.done()
        self.owner.plain(f"{self.description}: done in {time.perf_counter() - self.t0:.1f} s"
                         + (f" ({note})" if note else ""))


class CommandProgress:
    """Progress display of one command run (a context manager)."""

    def __init__(self, command: str, mode: str, as_json: bool, stream=None):
        from ..study.runner import Progress

        self.command = command
        self.mode = resolve_mode(mode, as_json, stream)
        self.stream = sys.stderr if stream is None else stream
        # the runner's display: bars in "bar" mode; its own line printing is not used
        self.runner = Progress("bar" if self.mode == "bar" else "quiet", self.stream)

    @property
    def active(self) -> bool:
        return self.mode != "quiet"

    def __enter__(self):
        self.runner.__enter__()
        return self

    def __exit__(self, *exc):
        self.runner.__exit__(*exc)

    def plain(self, text: str) -> None:
        if self.mode == "plain":
            print(f"geardyn {self.command}: {text}", file=self.stream, flush=True)

    @contextlib.contextmanager
    def stage(self, description: str, total=None):
        st = Stage(self, description, total)
        yield st
        st.done()

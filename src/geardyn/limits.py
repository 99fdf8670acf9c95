"""Resource estimates and limits, in one place: memory and work are estimated before anything is
allocated or run, and a request above a limit is refused with a ``ValueError`` that names the
value, the estimate and the limit.

Two limits, both user-raisable:

* ``max_memory`` (bytes; default ``DEFAULT_MAX_MEMORY`` = 2 GiB): the largest array allocation
  one call makes (propagator tables, recorded Poincare points, dense trajectories, diagram and
  design-map results).
* ``max_work`` (grid steps; default ``DEFAULT_MAX_WORK`` = 1e11): the number of exact grid steps
  a call integrates (trajectories x periods x steps per period).  One grid step of one
  trajectory is one 2x2 affine map; this machine does a few 10^7 per second per core, so the
  default is some tens of minutes.

Where they come from, first match wins: ``override(...)`` (a context manager) or
``settings.max_memory = ...`` in this process; the environment variables ``GEARDYN_MAX_MEMORY``
and ``GEARDYN_MAX_WORK``; the defaults.  The command line sets them with ``--max-memory`` and
``--max-work`` (and exports them to the environment so that worker processes see them).
Sizes accept ``2G``, ``512M``, ``1.5GiB``, a plain number of bytes, or ``inf``.

The estimates are closed-form and cheap (no allocation): ``propagator_bytes`` for the tables of
``n_steps`` steps per period, ``steps_per_period`` for the grid a model is integrated on.
"""

from __future__ import annotations

import contextlib
import functools
import math
import numbers
import os
import re

import numpy as np

DEFAULT_MAX_MEMORY = 2 * 2**30
DEFAULT_MAX_WORK = 1e11
ENV_MEMORY = "GEARDYN_MAX_MEMORY"
ENV_WORK = "GEARDYN_MAX_WORK"
#: the largest count (periods, states, samples) the compiled kernels take (int64 with margin)
MAX_COUNT = 2**62

#: the default integration grid: steps of at most MAX_STEP (dimensionless time), and at least
#: MIN_STEPS per period
MAX_STEP = 0.25
MIN_STEPS = 16

#: bytes per float64
_F8 = 8
#: the Taylor degree the propagator tables start with (``flow.TAYLOR_DEGREES[0]``)
_FIRST_DEGREE = 12

_UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 2**10, "kib": 2**10, "m": 2**20, "mb": 2**20,
          "mib": 2**20, "g": 2**30, "gb": 2**30, "gib": 2**30, "t": 2**40, "tb": 2**40,
          "tib": 2**40}
_SIZE_RE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:e[+-]?[0-9]+)?)\s*([a-z]*)\s*$")


def parse_size(value, name: str = "max_memory"):
    """Bytes from ``value``: a number, or a string like ``2G``, ``512 MiB``, ``100k``, ``inf``."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be a size in bytes (e.g. 2G, 512M), got {value!r}")
    if isinstance(value, numbers.Real):
        v = float(value)
    elif isinstance(value, str):
        s = value.strip().lower()
        if s in ("inf", "infinity", "none", "unlimited"):
            return math.inf
        m = _SIZE_RE.match(s)
        if not m or m.group(2) not in _UNITS:
            raise ValueError(f"{name} must be a size in bytes such as 2G, 512M, 1.5GiB or "
                             f"inf, got {value!r}")
        v = float(m.group(1)) * _UNITS[m.group(2)]
    else:
        raise TypeError(f"{name} must be a size in bytes (e.g. 2G, 512M), got {value!r}")
    if math.isinf(v) and v > 0:
        return math.inf
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a size > 0 bytes, got {value!r}")
    return int(v)


def parse_work(value, name: str = "max_work"):
    """Grid steps from ``value`` (a number > 0, ``1e11``, or ``inf``)."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be a number of grid steps (e.g. 1e11), got {value!r}")
    if isinstance(value, str):
        s = value.strip().lower()
        try:
            value = math.inf if s in ("inf", "infinity", "none", "unlimited") else float(s)
        except ValueError:
            raise ValueError(f"{name} must be a number of grid steps such as 1e11 or inf, "
                             f"got {value!r}") from None
    if not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a number of grid steps (e.g. 1e11), got {value!r}")
    v = float(value)
    if not v > 0:  # also refuses NaN
        raise ValueError(f"{name} must be a number of grid steps > 0, got {value!r}")
    return v


class Limits:
    """The limits in force; a limit set to ``None`` comes from the environment, else the
    default.  Assigning validates (``ValueError`` / ``TypeError`` naming the limit)."""

    def __init__(self, max_memory=None, max_work=None):
        self._memory = None
        self._work = None
        self.max_memory = max_memory
        self.max_work = max_work

    @property
    def max_memory(self) -> float:
        """Bytes one call may allocate (``math.inf``: no limit)."""
        return _from_env("max_memory") if self._memory is None else self._memory

    @max_memory.setter
    def max_memory(self, value) -> None:
        self._memory = None if value is None else parse_size(value)

    @property
    def max_work(self) -> float:
        """Grid steps one call may integrate (``math.inf``: no limit)."""
        return _from_env("max_work") if self._work is None else self._work

    @max_work.setter
    def max_work(self, value) -> None:
        self._work = None if value is None else parse_work(value)

    def __repr__(self) -> str:
        return (f"Limits(max_memory={format_bytes(self.max_memory)}, "
                f"max_work={format_count(self.max_work)})")


def _from_env(key: str):
    env, default = (ENV_MEMORY, DEFAULT_MAX_MEMORY) if key == "max_memory" else \
        (ENV_WORK, DEFAULT_MAX_WORK)
    raw = os.environ.get(env, "").strip()
    return _parse_env(key, env, raw) if raw else default


@functools.lru_cache(maxsize=16)
def _parse_env(key: str, env: str, raw: str):
    return parse_size(raw, env) if key == "max_memory" else parse_work(raw, env)


#: the process-wide settings (assign to raise or lower a limit; ``None`` restores the default)
settings = Limits()


def current() -> Limits:
    """The limits in force now, resolved (a snapshot)."""
    return Limits(settings.max_memory, settings.max_work)


@contextlib.contextmanager
def override(max_memory=None, max_work=None):
    """Set limits for the duration of a ``with`` block (``None`` leaves one as it is)."""
    new = Limits(max_memory, max_work)  # validates both before anything changes
    old = (settings._memory, settings._work)
    try:
        if max_memory is not None:
            settings._memory = new._memory
        if max_work is not None:
            settings._work = new._work
        yield settings
    finally:
        settings._memory, settings._work = old


# -- formatting -------------------------------------------------------------------------------
def format_bytes(n: float) -> str:
    if math.isinf(n):
        return "unlimited"
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} bytes"


def format_count(n: float) -> str:
    """``12345`` as is, ``1.23e+11`` for large counts, ``unlimited`` for infinity."""
    if math.isinf(n):
        return "unlimited"
    return f"{int(n)}" if n == int(n) and abs(n) < 1e9 else f"{n:.3g}"


_HOW_MEMORY = ("raise it with geardyn.limits.settings.max_memory, the option --max-memory or "
               f"the environment variable {ENV_MEMORY}")
_HOW_WORK = ("raise it with geardyn.limits.settings.max_work, the option --max-work or the "
             f"environment variable {ENV_WORK}")


# -- checks -----------------------------------------------------------------------------------
def check_memory(nbytes: float, what: str) -> None:
    """Refuse ``what`` if it needs more than ``max_memory`` bytes."""
    limit = settings.max_memory
    if nbytes > limit:
        raise ValueError(f"{what} needs about {format_bytes(nbytes)} of memory, above the limit "
                         f"max_memory = {format_bytes(limit)}; {_HOW_MEMORY}")


def check_work(steps: float, what: str) -> None:
    """Refuse ``what`` if it integrates more than ``max_work`` grid steps."""
    limit = settings.max_work
    if steps > limit:
        raise ValueError(f"{what} is about {format_count(steps)} grid steps of work, above the "
                         f"limit max_work = {format_count(limit)}; {_HOW_WORK}")


def check_count(value: int, name: str) -> int:
    """Refuse counts the compiled kernels cannot represent (int64)."""
    if value > MAX_COUNT:
        raise ValueError(f"{name} = {value} exceeds the largest count the kernels take, "
                         f"2**62 = {MAX_COUNT}")
    return value


def propagator_bytes(n_steps: int, degree: int = _FIRST_DEGREE) -> int:
    """Bytes of the propagator tables of ``n_steps`` steps per period at a Taylor ``degree``:
    ``coef`` (n, 3, degree + 1, 2, 3) and ``endmap`` (n, 3, 2, 3), float64."""
    return int(n_steps) * 3 * 6 * (degree + 2) * _F8


def table_bytes(model, n_steps: int) -> int:
    """Bytes of ``model``'s propagator tables on ``n_steps`` steps per period: the gear pair's
    (``propagator_bytes``), or for any model R regions x (degree + 2) x d x (d + 1) floats per
    step plus the surface rates and the surface tables, at most m x (degree + 1) x (d + 1)
    (``geardyn.kernels.pwl.tables``)."""
    if bool(getattr(type(model), "FAST_PATH", False)):
        return propagator_bytes(n_steps)
    desc = model.description
    regions, d, m = desc.harmonics.shape[0], desc.d, desc.n_surfaces
    return int(n_steps) * regions * (d + 1) * (d + m) * (_FIRST_DEGREE + 2) * _F8


def default_steps(model) -> int:
    """Steps per period of the default grid: ``max(MIN_STEPS, ceil(T / MAX_STEP))``."""
    return max(MIN_STEPS, math.ceil(model.period / MAX_STEP))


def steps_per_period(model, n_steps: int | None = None) -> int:
    """The grid steps per period ``model`` is integrated on (``n_steps`` if given)."""
    return int(n_steps) if n_steps is not None else default_steps(model)


def total_steps(model, param: str, values) -> float:
    """Sum over ``values`` of the steps per period of ``model`` with ``param`` set to each
    (closed form, vectorised: only Omega changes the grid)."""
    if param != "Omega":
        return float(default_steps(model)) * len(values)
    v = np.asarray(values, dtype=float)
    return float(np.maximum(MIN_STEPS, np.ceil(2.0 * math.pi / v / MAX_STEP)).sum())


def check_omega(omega: float, what: str = "") -> int:
    """Check the propagator tables at frequency ``omega`` (default grid) against
    ``max_memory``, from Omega alone (no model needed).  Returns the steps per period."""
    n = max(MIN_STEPS, math.ceil(2.0 * math.pi / float(omega) / MAX_STEP))
    check_memory(propagator_bytes(n), f"{what}the exact propagators at Omega = {omega:g} "
                                      f"({format_count(n)} steps per period)")
    return n


def check_model(model, n_steps: int | None = None, what: str = "") -> int:
    """Check that ``model``'s propagators can be built: a finite forcing amplitude and tables
    within ``max_memory``.  Returns the steps per period."""
    if bool(getattr(type(model), "FAST_PATH", False)):
        forcing = abs(model.We) * model.Omega * model.Omega  # float product: inf, no exception
        if not math.isfinite(forcing):
            raise ValueError(f"{what}Omega = {model.Omega:g} is too large: the forcing "
                             f"amplitude We Omega^2 overflows (We = {model.We:g})")
    n = steps_per_period(model, n_steps)
    check_memory(table_bytes(model, n), f"{what}the exact propagators at Omega = "
                                        f"{model.Omega:g} ({format_count(n)} steps per period)")
    return n


def check_run(model, states: int, periods: int, *, n_steps: int | None = None,
              what: str = "the run", record_bytes: float = 0.0, steps: int | None = None) -> int:
    """Check a run of ``states`` trajectories over ``periods`` periods: the propagators (unless
    their ``steps`` per period are given, i.e. they exist already), the work
    ``states x periods x steps per period`` and ``record_bytes`` of results.  Cheap (a few
    comparisons) when within the limits.  Returns the steps per period."""
    check_count(periods, "periods")
    n = check_model(model, n_steps) if steps is None else steps
    work = float(states) * float(periods) * n
    if work > settings.max_work:
        check_work(work, f"{what} ({states} state{'' if states == 1 else 's'} x {periods} "
                         f"periods x {n} steps per period)")
    if record_bytes > settings.max_memory:
        check_memory(record_bytes, f"{what} (recorded results)")
    return n


def check_range(model, param: str, values, what: str) -> int:
    """Check the propagators of ``model`` with ``param`` over ``values`` (the lowest Omega has
    the largest tables, the highest the largest forcing).  Returns the largest steps per
    period."""
    if param != "Omega":
        return check_model(model, what=f"{what}: ")
    check_model(model.replace(Omega=float(max(values))), what=f"{what}: ")
    return check_model(model.replace(Omega=float(min(values))), what=f"{what}: ")

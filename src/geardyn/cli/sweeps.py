"""Argument checks shared by the commands that sweep parameters (``diagram``, ``plane``,
``curves``): a parameter named by a flag, an interval of it the model admits, the sweep
choice.  Pure argument work: nothing here imports the numerics."""

from __future__ import annotations

import math

import click

from ..limits import MAX_STEP, MIN_STEPS

SWEEPS = {"both": ("up", "down"), "up": ("up",), "down": ("down",), "none": ()}

#: the engine's sizes the whole-plane check reads, here without importing the engine (the
#: numerics): bytes per recorded Poincare point and per run (``geardyn.diagram.settings``);
#: tests/test_cli_plane_budget.py pins them to that module and this check to its; the grid
#: rule (MAX_STEP, MIN_STEPS) comes from ``geardyn.limits``, which loads no numerics
RECORD_BYTES, RUN_BYTES = 32, 256


def check_param(model, flag: str, name: str) -> str:
    """``name`` if it is a scalar parameter of ``model``, else a usage error naming ``flag``."""
    if name not in model.parameters:
        raise click.UsageError(f"Invalid value for '{flag}': {name!r} is not a parameter of "
                               f"{type(model).__name__}; choose from "
                               f"{', '.join(model.parameters)}")
    return name


def check_span(model, param: str, lo: float, hi: float, lo_flag: str, hi_flag: str) -> None:
    """``lo < hi`` and both ends admissible values of ``param`` (the model's rules)."""
    if not hi > lo:
        raise click.UsageError(f"{hi_flag} ({hi:g}) must be greater than {lo_flag} ({lo:g})")
    try:
        model.replace(**{param: float(lo)}), model.replace(**{param: float(hi)})
    except (ValueError, TypeError) as exc:
        raise click.UsageError(f"{lo_flag} {lo:g} / {hi_flag} {hi:g} leave the admissible "
                               f"{param}: {exc}") from None


def interval_text(lo: float, hi: float, digits: int = 4) -> str:
    """An interval as the docs write it: ``[lo, hi]``, a one-value interval as ``[v]``, the
    ends rounded to ``digits`` significant digits."""
    a, b = round_sig(lo, digits), round_sig(hi, digits)
    return f"[{a:g}]" if a == b else f"[{a:g}, {b:g}]"


def round_sig(v: float, digits: int = 10) -> float:
    """``v`` rounded to ``digits`` significant digits (a grid value computed as
    ``lo + k * step``, 1.2999999999999998, reads 1.3); non-finite values unchanged."""
    v = float(v)
    if not math.isfinite(v) or v == 0.0:
        return v
    return float(f"{v:.{digits}g}")


def _apply(f, options):
    for opt in reversed(options):
        f = opt(f)
    return f


def run_options(*, transient: int, record: int, lle_periods: int, each: str, chunk_of: str,
                big: str):
    """The options of the runs behind a diagram or a plane: ``--transient --record
    --lle-periods --max-period --chunk --scheduler --workers`` (``each``: what one run is
    recorded at, "value" or "point"; ``chunk_of``: what a chunk holds; ``big``: what a
    LocalCluster is chosen for)."""
    return lambda f: _apply(f, [
        click.option("--transient", type=click.IntRange(0, 100_000), default=transient,
                     show_default=True, help=f"periods discarded per run and {each}"),
        click.option("--record", type=click.IntRange(2, 10_000), default=record,
                     show_default=True, help=f"Poincare points recorded per run and {each}"),
        click.option("--lle-periods", type=click.IntRange(1, 1_000_000), default=lle_periods,
                     show_default=True, help="periods of the exponent average along the sweeps"),
        click.option("--max-period", type=click.IntRange(1, 5000), default=None,
                     help="longest period detected [default: record / 2]"),
        click.option("--chunk", type=click.IntRange(1, 100_000), default=64, show_default=True,
                     help=f"{chunk_of} per resumable chunk (the gear pair's engine)"),
        click.option("--scheduler", default="auto", show_default=True,
                     help="run the chunks on the dask scale-out: 'local' (LocalCluster on "
                          "loopback), 'serial' (chunk by chunk here) or a scheduler address "
                          f"tcp://HOST:PORT; 'auto': a LocalCluster for big {big}, else this "
                          "process (no dask)"),
        click.option("--workers", type=click.IntRange(1, 1024), default=2, show_default=True,
                     help="worker processes of --scheduler local"),
    ])


def max_period_of(record: int, max_period: int | None) -> int:
    """``--max-period`` (default ``record // 2``), refused when ``--record`` cannot show two
    of its periods."""
    mp = record // 2 if max_period is None else max_period
    if 2 * mp > record:
        raise click.UsageError(f"--max-period {mp} needs --record >= {2 * mp}")
    return mp


def axes_options(*, x_help: str, counts: bool, x_lo: str, x_hi: str, y_lo: str, y_hi: str):
    """``--x --x-from --x-to --y --y-from --y-to`` (and ``--nx --ny`` with ``counts``): the
    parameter pair of a plane or a bifurcation set."""
    from .common import NUMBER

    opts = [click.option("--x", "x_param", default="Omega", show_default=True, help=x_help),
            click.option("--x-from", "x_lo", type=NUMBER, required=True, help=x_lo),
            click.option("--x-to", "x_hi", type=NUMBER, required=True, help=x_hi)]
    if counts:
        opts.append(click.option("--nx", type=click.IntRange(2, 100_000), default=41,
                                 show_default=True, help="number of x values"))
    opts += [click.option("--y", "y_param", default=None,
                          help="the second parameter [default: b for the gear pair; required "
                               "for other models]"),
             click.option("--y-from", "y_lo", type=NUMBER, required=True, help=y_lo),
             click.option("--y-to", "y_hi", type=NUMBER, required=True, help=y_hi)]
    if counts:
        opts.append(click.option("--ny", type=click.IntRange(1, 100_000), default=11,
                                 show_default=True, help="number of y values (rows)"))
    return lambda f: _apply(f, opts)


def check_axes(model, x_param, y_param, x_lo, x_hi, y_lo, y_hi) -> str:
    """The checks of ``axes_options``' values; returns ``y_param`` (default ``b`` for the gear
    pair, else required)."""
    from .common import gear_engine

    if y_param is None:
        if not gear_engine(model):
            raise click.UsageError(f"--y is required for {type(model).__name__}: choose from "
                                   f"{', '.join(model.parameters)}")
        y_param = "b"
    check_param(model, "--x", x_param)
    check_param(model, "--y", y_param)
    if x_param == y_param:
        raise click.UsageError(f"--x and --y must differ, both are {x_param!r}")
    check_span(model, x_param, x_lo, x_hi, "--x-from", "--x-to")
    check_span(model, y_param, y_lo, y_hi, "--y-from", "--y-to")
    return y_param


def steps_per_row(model, param: str, values) -> float:
    """Grid steps of one period at every value of ``param``: ``max(MIN_STEPS, ceil(T /
    MAX_STEP))`` per value, with ``T = 2 pi / Omega`` (only Omega changes the grid;
    ``geardyn.limits.total_steps`` without the numerics)."""
    if param != "Omega":
        return float(max(MIN_STEPS, math.ceil(model.period / MAX_STEP))) * len(values)
    return float(sum(max(MIN_STEPS, math.ceil(2.0 * math.pi / float(v) / MAX_STEP))
                     for v in values))


def check_plane_budget(model, x_param: str, x_values, y_param: str, y_values, n_runs: int,
                       transient: int, record: int, window: int, in_memory: bool) -> None:
    """Refuse a plane above ``geardyn.limits`` from the arguments alone, before the numerics
    are imported (``geardyn.diagram.plane.check_plane``'s estimates): memory
    ``points x n_runs x (RECORD_BYTES x record + RUN_BYTES)`` when the results are held in
    memory (``in_memory``), work ``steps x n_runs x (transient + window)`` with ``steps`` the
    grid steps of one period summed over the plane (``steps_per_row``)."""
    from .. import limits

    n_x, n_y = len(x_values), len(y_values)
    one_period = (steps_per_row(model, "Omega", y_values) * n_x if y_param == "Omega" else
                  steps_per_row(model, x_param, x_values) * n_y)
    what = f"the parameter plane ({n_y} x {n_x} = {n_x * n_y} points x {n_runs} runs"
    if in_memory:
        held = n_x * n_y * n_runs * (RECORD_BYTES * float(record) + RUN_BYTES)
        limits.check_memory(held, f"{what} x record = {record}, held in memory; --out DIR "
                                  f"keeps the results on disk)")
    limits.check_work(one_period * n_runs * (transient + window),
                      f"{what} x {transient + window} periods)")

"""Argument checks shared by the commands that sweep parameters (``diagram``, ``plane``,
``curves``): a parameter named by a flag, an interval of it the model admits, the sweep
choice.  Pure argument work: nothing here imports the numerics."""

from __future__ import annotations

import math

import click

SWEEPS = {"both": ("up", "down"), "up": ("up",), "down": ("down",), "none": ()}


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

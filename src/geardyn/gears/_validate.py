"""Field checks with unit hints, shared by the gears front end."""

from __future__ import annotations

import math
import numbers

import numpy as np

from .._checks import as_real


def real(owner: str, name: str, value) -> float:
    """A finite real number (bools refused)."""
    return as_real(value, f"{owner}.{name}")


def whole(owner: str, name: str, value, minimum: int) -> int:
    """A whole number >= minimum; integral floats are accepted, fractional ones refused."""
    if isinstance(value, bool):
        raise TypeError(f"{owner}.{name} must be an integer, got {value!r}")
    if isinstance(value, numbers.Integral | np.integer):
        v = int(value)
    elif isinstance(value, numbers.Real | np.floating) and math.isfinite(float(value)):
        if not float(value).is_integer():
            raise ValueError(f"{owner}.{name} = {value!r} violates the rule: a number of teeth "
                             f"is a whole number")
        v = int(value)
    else:
        raise TypeError(f"{owner}.{name} must be an integer, got {value!r}")
    if v < minimum:
        raise ValueError(f"{owner}.{name} = {v} violates the rule {name} >= {minimum}")
    return v


def in_range(owner: str, name: str, value, lo: float, hi: float, unit: str = "",
             hint_low: str = "", hint_high: str = "", lo_open: bool = False,
             hi_open: bool = False) -> float:
    """A real number in [lo, hi] (open ends on request), with unit hints on either side."""
    v = real(owner, name, value)
    below = v <= lo if lo_open else v < lo
    above = v >= hi if hi_open else v > hi
    if below or above:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        msg = (f"{owner}.{name} = {v!r}{(' ' + unit) if unit else ''} is outside the admissible "
               f"range {lb}{lo:g}, {hi:g}{rb}")
        hint = hint_low if below else hint_high
        if hint:
            msg += f"; {hint}"
        raise ValueError(msg)
    return v

"""The converters of study-file values: numbers with pi, the ``Key`` of a table and the rules
each kind of key checks (``geardyn.study.schema`` lists the tables and their keys).

A converter raises ``_Bad`` with the rule's text; ``geardyn.study.resolve`` adds the file, the
table and the key and raises ``SpecError`` (a ``ValueError``).
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field

from .. import limits


class SpecError(ValueError):
    """An invalid study file (the message names the file, the key and the rule)."""


# -- numbers with pi ------------------------------------------------------------------------------
_NUM = r"(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_PI_RE = re.compile(rf"^\s*([+-]?)\s*({_NUM})?\s*(\*)?\s*(pi|π)?\s*(?:/\s*({_NUM}))?\s*$")


def parse_number(text, what: str = "value") -> float:
    """A finite number from ``text``: ``0.6``, ``-1e-3``, ``pi``, ``-pi/2``, ``3pi/4``,
    ``2*pi``, ``0.5 pi``.  Raises ``ValueError`` naming ``what`` otherwise."""
    if isinstance(text, bool):
        raise ValueError(f"{what} must be a number, got {text!r}")
    if isinstance(text, int | float):
        v = float(text)
    else:
        s = str(text)
        m = _PI_RE.match(s)
        if not m or (m.group(2) is None and m.group(4) is None) or \
                (m.group(3) and (m.group(2) is None or m.group(4) is None)):
            raise ValueError(f"{what} must be a number or a multiple of pi (e.g. 0.6, pi, "
                             f"-pi/2, 3pi/4), got {s!r}")
        sign = -1.0 if m.group(1) == "-" else 1.0
        coef = float(m.group(2)) if m.group(2) is not None else 1.0
        v = sign * coef * (math.pi if m.group(4) else 1.0)
        if m.group(5) is not None:
            den = float(m.group(5))
            if den == 0.0:
                raise ValueError(f"{what}: division by zero in {s!r}")
            v /= den
    if not math.isfinite(v):
        raise ValueError(f"{what} must be finite, got {text!r}")
    return v


# -- the schema -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Key:
    """One key of a table: ``kind`` selects the converter, ``rule`` is the text of the rule
    and ``args`` its bounds."""

    kind: str
    default: object
    rule: str
    args: dict = field(default_factory=dict)


def _f(default, rule, **args):
    return Key("float", default, rule, args)


def _i(default, rule, lo, hi):
    return Key("int", default, rule, {"lo": lo, "hi": hi})



# -- converters -----------------------------------------------------------------------------------
class _Bad(Exception):
    """Raised by a converter; the caller adds file and key."""


def _tname(v) -> str:
    return {bool: "boolean", int: "integer", float: "float", str: "string", list: "array",
            dict: "table"}.get(type(v), type(v).__name__)


def _as_float(v, k: Key) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise _Bad(f"must be {k.rule}, got {_tname(v)} {v!r}")
    x = float(v)
    if not math.isfinite(x):
        raise _Bad(f"must be {k.rule}, got {v!r}")
    return x


def _two_floats(v, k: Key) -> tuple[float, float]:
    """``v`` as two finite numbers (a ``range`` or ``span`` key; the order is checked there)."""
    if not isinstance(v, list) or len(v) != 2:
        raise _Bad(f"must be {k.rule}, got {v!r}")
    lo, hi = (_as_float(x, k) for x in v)
    return lo, hi


def _check_len(out: list, k: Key) -> None:
    """Raise unless the list ``out`` has between ``min_len`` and ``max_len`` entries."""
    if not k.args["min_len"] <= len(out) <= k.args["max_len"]:
        raise _Bad(f"must be {k.rule}, got {len(out)} values")


def _in_range(x, k: Key, lo=None, hi=None, lo_open=False, hi_open=False, shown=None):
    lo = k.args.get("lo", lo)
    hi = k.args.get("hi", hi)
    lo_open = k.args.get("lo_open", lo_open)
    hi_open = k.args.get("hi_open", hi_open)
    bad = (lo is not None and (x < lo or (lo_open and x == lo))) or \
          (hi is not None and (x > hi or (hi_open and x == hi)))
    if bad:
        raise _Bad(f"must be {k.rule}, got {shown if shown is not None else x!r}")


def _convert(v, k: Key):
    """``v`` converted by the rule of ``k`` (raises ``_Bad`` with the rule's text)."""
    if k.kind in _SCALAR_KINDS:
        return _convert_scalar(v, k)
    return _convert_compound(v, k)


_SCALAR_KINDS = ("bool", "str", "str0", "float", "int", "angle", "choice")


def _convert_scalar(v, k: Key):
    """A boolean, string, number, angle or one choice."""
    kind = k.kind
    if kind == "bool":
        if not isinstance(v, bool):
            raise _Bad(f"must be {k.rule}, got {_tname(v)} {v!r}")
        return v
    if kind in ("str", "str0"):
        if not isinstance(v, str):
            raise _Bad(f"must be {k.rule}, got {_tname(v)} {v!r}")
        if kind == "str" and not re.fullmatch(r"[A-Za-z0-9_-][A-Za-z0-9 ._-]{0,79}", v):
            raise _Bad(f"must be {k.rule}, got {v!r}")
        return v
    if kind == "float":
        x = _as_float(v, k)
        _in_range(x, k)
        return x
    if kind == "int":
        if isinstance(v, bool) or not isinstance(v, int):
            raise _Bad(f"must be {k.rule}, got {_tname(v)} {v!r}")
        _in_range(v, k)
        return int(v)
    if kind == "angle":
        if isinstance(v, bool) or not isinstance(v, int | float | str):
            raise _Bad(f"must be {k.rule}, got {_tname(v)} {v!r}")
        try:
            return parse_number(v, "the angle")
        except ValueError as exc:
            raise _Bad(f"must be {k.rule}: {exc}") from None
    if kind == "choice":
        if not isinstance(v, str) or v not in k.args["choices"]:
            raise _Bad(f"must be {k.rule}, got {v!r}")
        return v
    raise AssertionError(kind)  # pragma: no cover


def _convert_compound(v, k: Key):
    """A list, pair, range, window or table of intervals."""
    kind = k.kind
    if kind == "choices":
        if not isinstance(v, list) or not all(isinstance(s, str) for s in v) or \
                (not v and not k.args.get("allow_empty")):
            raise _Bad(f"must be {k.rule}, got {v!r}")
        for s in v:
            if s not in k.args["choices"]:
                near = difflib.get_close_matches(s, k.args["choices"], 1)
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                raise _Bad(f"must be {k.rule}, got {s!r}{hint}")
        if len(set(v)) != len(v):
            raise _Bad(f"must not repeat an entry, got {v!r}")
        req = k.args.get("require")
        if req and req not in v:
            raise _Bad(f"must be {k.rule}, got {v!r}")
        return list(v)
    if kind == "floats":
        if not isinstance(v, list):
            raise _Bad(f"must be {k.rule}, got {_tname(v)} {v!r}")
        out = [_as_float(x, k) for x in v]
        _check_len(out, k)
        for x in out:
            _in_range(x, k)
        if k.args.get("distinct") and len(set(out)) != len(out):
            raise _Bad(f"must be {k.rule}, got repeated values {v!r}")
        return out
    if kind == "range":
        lo, hi = _two_floats(v, k)
        if not (k.args["lo"] < lo < hi <= k.args["hi"]):
            raise _Bad(f"must be {k.rule}, got {v!r}")
        if k.args.get("omega"):  # the lowest Omega has the largest propagator tables
            try:
                limits.check_omega(lo)
            except ValueError as exc:
                raise _Bad(f"= {v!r}: {exc}") from None
        return [lo, hi]
    if kind == "numbers":  # a state or a list of parameter values: finite numbers, pi allowed
        if not isinstance(v, list):
            raise _Bad(f"must be {k.rule}, got {_tname(v)} {v!r}")
        out = []
        for x in v:
            if isinstance(x, bool) or not isinstance(x, int | float | str):
                raise _Bad(f"must be {k.rule}, got {_tname(x)} {x!r}")
            try:
                out.append(parse_number(x, "each entry"))
            except ValueError as exc:
                raise _Bad(f"must be {k.rule}: {exc}") from None
        _check_len(out, k)
        return out
    if kind == "span":
        lo, hi = _two_floats(v, k)
        if not lo < hi:
            raise _Bad(f"must be {k.rule}, got {v!r}")
        return [lo, hi]
    if kind == "names":
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v) or \
                len(v) not in k.args.get("lengths", (0, 2)):
            raise _Bad(f"must be {k.rule}, got {v!r}")
        return list(v)
    if kind == "ipair":
        if not isinstance(v, list) or len(v) != 2 or \
                not all(isinstance(x, int) and not isinstance(x, bool) for x in v):
            raise _Bad(f"must be {k.rule}, got {v!r}")
        for x in v:
            _in_range(x, k, shown=v)
        return [int(x) for x in v]
    if kind == "window":
        if not isinstance(v, list) or len(v) != 2 or \
                not all(isinstance(r, list) and len(r) == 2 for r in v):
            raise _Bad(f"must be {k.rule}, got {v!r}")
        out = [[_as_float(x, k) for x in r] for r in v]
        if not all(a < b for a, b in out):
            raise _Bad(f"must be {k.rule}, got {v!r}")
        return out
    if kind == "intervals":
        if not isinstance(v, dict) or not v:
            raise _Bad(f"must be {k.rule}, got {_tname(v)} {v!r}")
        out = {}
        for name, vals in v.items():
            if not re.fullmatch(r"[A-Za-z0-9_-]{1,16}", name):
                raise _Bad(f"interval names must be 1..16 letters, digits, '_' or '-', got "
                           f"{name!r}")
            if not isinstance(vals, list) or not 1 <= len(vals) <= 20:
                raise _Bad(f"interval {name!r} must be {k.rule}, got {vals!r}")
            xs = [_as_float(x, k) for x in vals]
            if not all(0.0 < x <= 20.0 for x in xs) or any(b <= a for a, b in
                                                            zip(xs, xs[1:], strict=False)):
                raise _Bad(f"interval {name!r} must be {k.rule}, got {vals!r}")
            out[name] = xs
        return out
    raise AssertionError(kind)  # pragma: no cover


"""Study files: the TOML schema, its validation and the resolved study.

A study file is TOML (read with ``tomllib``) with these tables, every key optional (the defaults
are the seed's full resolution, see ``geardyn/study/profiles/full.toml``)::

    [study]           name, description, profile
    [model]           zeta, Wm, We, chi, beta_deg, phi      (the base model; b and Omega are
                                                             set by the parts)
    [figure1]         multi-IC bifurcation diagrams with Lyapunov exponents (seed Figure 1)
    [continuation]    periodic-orbit continuation with PD cascades (seed Figure 2)
    [basins]          basins of attraction along the seed's intervals A and B (section 3.3)
    [phi_comparison]  the phase convention: phi as written (0) against the model's phi
    [bifurcation_set] the two-parameter (Omega, b) curves of the period-1 and period-2 orbits
                      with their codimension-2 points over a brute-force parameter plane (also
                      in rpm x um for the Table 2 pair), and the fault-fingerprint
                      sensitivities of the located events of one branch (issue 13)
    [seed_vs_geometry] the seed's Table 2 pair: its one-harmonic model next to the model with
                      the stiffness and TE from the geometry, events in rpm (issue 12)
    [output]          figure formats

A study on any other model names it in ``[model] kind`` (a shipped model,
``geardyn.models.shipped_models()``, or a user's ``"package.module:ClassName"``) with the
model's parameters as the other keys of ``[model]`` (validated by the model); its parts are the
generic ones (``MODEL_PART_TABLES``)::

    [model]           kind = "impact_pair", restitution = 0.8, harmonics = [[1, 1.0, 0.0]], ...
    [diagram]         bifurcation diagram in a named parameter, observable by name, the census
    [continuation]    periodic orbits in a named parameter, grazing per switching surface
    [lyapunov]        all d Lyapunov exponents at given parameter values
    [basins]          basins on a 2-D slice of initial conditions, their census

The seed-only parts (``SEED_ONLY``: they compare with the seed's gear-pair numbers or use the
gear geometry) are refused there; a study without ``kind`` is the seed study as before.

Every table but ``study``, ``model`` and ``output`` is a *part* of the study; a part runs
unless the table says ``enabled = false`` (a file that leaves a part's table out entirely runs
it with its defaults only when ``[study] parts`` does not list the parts explicitly).

Validation is strict: an unknown table or key is an error with a "did you mean" suggestion,
and every error names the file, the key and the rule (``SpecError``, a ``ValueError``).
Angles (``phi``) accept numbers and the strings ``"pi"``, ``"-pi/2"``, ``"3pi/4"``,
``"2*pi"``; ``parse_number`` is the same parser the command line uses.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

#: the study's parts (table names), in the order they run
PART_TABLES = ("continuation", "figure1", "basins", "phi_comparison", "bifurcation_set",
               "seed_vs_geometry")
META_TABLES = ("study", "model", "output")
TABLES = META_TABLES + PART_TABLES

#: the parts of a study on any model (``[model] kind``), in the order they run
MODEL_PART_TABLES = ("diagram", "continuation", "lyapunov", "basins")

#: the seed study's parts that only the seed gear pair has, with the reason
SEED_ONLY = {
    "claims": "the claims table compares this run with the seed paper's numbers for its gear "
              "pair",
    "figure1": "the Figure-1 counterpart sweeps the seed gear pair's Omega at given backlashes b "
               "and feeds the seed's claims",
    "phi_comparison": "the phase comparison is about the seed's unstated forcing phase phi",
    "bifurcation_set": "the (Omega, b) bifurcation set and fault fingerprints are defined on the "
                       "gear pair's backlash b and its named parameters",
    "seed_vs_geometry": "the Table 2 comparison uses the seed's gear geometry",
}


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


_RANGE = Key("range", [0.2, 2.0], "two numbers lo < hi with 0 < lo and hi <= 20",
             {"lo": 0.0, "hi": 20.0})
_GRID = Key("ipair", [5, 5], "two integers, each 1..50", {"lo": 1, "hi": 50})
_B_LIST = Key("floats", [0.2, 0.6], "a list of 1..8 distinct numbers, each 0 <= b <= 10",
              {"lo": 0.0, "hi": 10.0, "min_len": 1, "max_len": 8, "distinct": True})


def _diagram_keys(resolution, grid, transient, record, lle):
    return {
        "omega_range": _RANGE,
        "resolution": _i(resolution, "an integer, 2 <= resolution <= 20001", 2, 20001),
        "grid": Key("ipair", grid, "two integers, each 1..50", {"lo": 1, "hi": 50}),
        "transient": _i(transient, "an integer, 0 <= transient <= 100000", 0, 100000),
        "record": _i(record, "an integer, 2 <= record <= 10000", 2, 10000),
        "lle_periods": _i(lle, "an integer, 1 <= lle_periods <= 1000000", 1, 1000000),
        "max_period": _i(64, "an integer, 1 <= max_period <= record / 2", 1, 5000),
        "chunk": _i(64, "an integer, 1 <= chunk <= 100000", 1, 100000),
    }


SCHEMA: dict[str, dict[str, Key]] = {
    "study": {
        "name": Key("str", "study", "1..80 letters, digits, spaces, '.', '_' or '-', not "
                    "starting with '.' (it names the default run directory)", {}),
        "description": Key("str0", "", "a string", {}),
        "profile": Key("str0", "", "a string", {}),
        "parts": Key("choices", list(PART_TABLES),
                     "a list of part names, each one of " + ", ".join(PART_TABLES),
                     {"choices": PART_TABLES, "allow_empty": True}),
    },
    "model": {
        "zeta": _f(0.04, "a number >= 0", lo=0.0),
        "Wm": _f(0.15, "a finite number"),
        "We": _f(0.15, "a finite number"),
        "chi": _f(0.1, "a number, 0 <= chi < 1", lo=0.0, hi=1.0, hi_open=True),
        "beta_deg": _f(21.0, "a number of degrees, 0 <= beta_deg < 90", lo=0.0, hi=90.0,
                       hi_open=True),
        "phi": Key("angle", math.pi, "a number or a multiple of pi such as \"pi\"", {}),
    },
    "figure1": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": _B_LIST,
        **_diagram_keys(1801, [5, 5], 500, 128, 1000),
    },
    "continuation": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": Key("floats", [0.6, 0.2], _B_LIST.rule, _B_LIST.args),
        "omega_range": _RANGE,
        "max_period": _i(8, "an integer, 1 <= max_period <= 64", 1, 64),
        "max_points": _i(20000, "an integer, 10 <= max_points <= 1000000", 10, 1000000),
        "step": _f(0.01, "a number, 0 < step <= 0.5", lo=0.0, lo_open=True, hi=0.5),
        "max_step": _f(0.05, "a number, 0 < max_step <= 0.5", lo=0.0, lo_open=True, hi=0.5),
    },
    "basins": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": _f(0.6, "a number, 0 <= b <= 10", lo=0.0, hi=10.0),
        "intervals": Key("intervals", {"A": [0.56, 0.61, 0.65], "B": [1.2, 1.22, 1.24]},
                         "a table of interval name -> list of 1..20 increasing Omega values, "
                         "each 0 < Omega <= 20", {}),
        "resolution": Key("ipair", [400, 400], "two integers, each 4..4000",
                          {"lo": 4, "hi": 4000}),
        "window": Key("window", [[-1.5, 2.5], [-2.0, 2.0]],
                      "[[y1_min, y1_max], [y2_min, y2_max]] with min < max, finite", {}),
        "method": Key("choice", "scm", "one of scm, recurrence",
                      {"choices": ("scm", "recurrence")}),
        "cross_check_resolution": Key("ipair", [200, 200], "two integers, each 4..2000",
                                      {"lo": 4, "hi": 2000}),
        "uncertainty_samples": _i(1500, "an integer, 10 <= uncertainty_samples <= 1000000",
                                  10, 1000000),
        "manifolds": Key("bool", True, "true or false", {}),
    },
    "phi_comparison": {
        "enabled": Key("bool", True, "true or false", {}),
        "b": _f(0.6, "a number, 0 <= b <= 10", lo=0.0, hi=10.0),
        "phi": Key("angle", 0.0, "a number or a multiple of pi such as \"pi/2\"", {}),
        **_diagram_keys(901, [5, 5], 500, 128, 1000),
    },
    "bifurcation_set": {
        "enabled": Key("bool", True, "true or false", {}),
        "omega_range": _RANGE,
        "b_range": Key("range", [0.05, 1.0], "two numbers lo < hi with 0 < lo and hi <= 10",
                       {"lo": 0.0, "hi": 10.0}),
        "seeds": Key("floats", [0.2, 0.6, 0.95], "a list of 1..8 distinct numbers, each "
                     "0 <= b <= 10, inside b_range",
                     {"lo": 0.0, "hi": 10.0, "min_len": 1, "max_len": 8, "distinct": True}),
        "sensitivity_b": _f(0.6, "a number, 0 <= b <= 10", lo=0.0, hi=10.0),
        "curve_periods": _i(2, "an integer, 1 <= curve_periods <= 2 (1: curves of the "
                            "period-1 orbits; 2: of the period-1 and period-2 orbits)", 1, 2),
        "plane_points": Key("ipair", [73, 20], "two integers, each 2..400 (Omega x b values of "
                            "the brute-force parameter plane under the curves)",
                            {"lo": 2, "hi": 400}),
        "bc_um": _f(10.0, "a number of um, 0 < bc_um <= 1000 (length scale of the Table 2 "
                    "pair's physical-units figure)", lo=0.0, lo_open=True, hi=1000.0),
    },
    "seed_vs_geometry": {
        "enabled": Key("bool", True, "true or false", {}),
        "torque_Nm": _f(17.0, "a number of N m, 0 < torque_Nm <= 10000", lo=0.0, lo_open=True,
                        hi=10000.0),
        "backlash_um": _f(8.0, "a number of um, 0 < backlash_um <= 1000", lo=0.0, lo_open=True,
                          hi=1000.0),
        "te_amplitude_um": _f(1.5, "a number of um, 0 <= te_amplitude_um <= 1000", lo=0.0,
                              hi=1000.0),
        "bc_um": _f(10.0, "a number of um, 0 < bc_um <= 1000", lo=0.0, lo_open=True, hi=1000.0),
        "zeta": _f(0.04, "a number, 0 < zeta <= 1", lo=0.0, lo_open=True, hi=1.0),
        "rpm_range": Key("range", [4000.0, 14000.0], "two numbers lo < hi with 0 < lo and "
                         "hi <= 100000 (pinion speeds in rpm)", {"lo": 0.0, "hi": 100000.0}),
        "rpm_points": _i(101, "an integer, 2 <= rpm_points <= 2001", 2, 2001),
        "grade": _i(5, "an integer ISO 1328-1 accuracy grade, 0 <= grade <= 12", 0, 12),
        "order": _i(5, "an integer, 1 <= order <= 20 (harmonics of stiffness and TE)", 1, 20),
        "grid": Key("ipair", [3, 3], "two integers, each 1..50", {"lo": 1, "hi": 50}),
        "transient": _i(200, "an integer, 0 <= transient <= 100000", 0, 100000),
        "record": _i(32, "an integer, 2 <= record <= 10000", 2, 10000),
        "lle_periods": _i(100, "an integer, 1 <= lle_periods <= 1000000", 1, 1000000),
        "max_period": _i(16, "an integer, 1 <= max_period <= record / 2", 1, 5000),
        "max_shift_rpm": _f(1000.0, "a number of rpm, 0 < max_shift_rpm <= 100000 (farthest "
                            "seed and geometric events paired as one event that moved)",
                            lo=0.0, lo_open=True, hi=100000.0),
    },
    "output": {
        "formats": Key("choices", ["png", "svg", "pdf"],
                       "a list of figure formats from png, svg, pdf that contains png (the "
                       "report embeds PNG)", {"choices": ("png", "svg", "pdf"),
                                              "require": "png"}),
    },
}

#: keys people put in the wrong table, with where they belong
_HINTS = {
    ("model", "b"): "b is set by each part: [figure1] b, [continuation] b, [basins] b, "
                    "[phi_comparison] b",
    ("model", "Omega"): "Omega is swept by the parts: use omega_range (figure1, continuation, "
                        "phi_comparison) or [basins] intervals",
    ("model", "omega"): "Omega is swept by the parts: use omega_range (figure1, continuation, "
                        "phi_comparison) or [basins] intervals",
}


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
        if k is _RANGE:  # the lowest Omega has the largest propagator tables
            from .. import limits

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
                len(v) not in (0, 2):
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


# -- resolving a study ----------------------------------------------------------------------------
def defaults() -> dict:
    """Every table with its default values."""
    return {t: {k: copy.deepcopy(key.default) for k, key in SCHEMA[t].items()} for t in TABLES}


def _unknown(where: str, name: str, choices) -> str:
    near = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    if not near:
        low = {c.lower(): c for c in choices}
        if name.lower() in low:
            near = [low[name.lower()]]
    hint = f" (did you mean {near[0]!r}?)" if near else \
        f"; known: {', '.join(choices)}"
    return f"unknown {where} {name!r}{hint}"


def _check_table(source: str, table: str, content, schema: dict, tables) -> None:
    """Raise ``SpecError`` unless ``table`` is a table of ``schema`` given as a TOML table."""
    if table not in schema:
        raise SpecError(f"{source}: {_unknown('table', table, tables)}")
    if not isinstance(content, dict):
        raise SpecError(f"{source}: {table} must be a table ([{table}]), got "
                        f"{_tname(content)} {content!r}")


def _set_key(out: dict, source: str, table: str, key: str, value, schema: dict) -> None:
    """Store ``value`` converted by the rule of ``schema[table][key]`` (raises ``SpecError``)."""
    try:
        out[table][key] = _convert(value, schema[table][key])
    except _Bad as exc:
        raise SpecError(f"{source}: [{table}] {key} {exc}") from None


def _check_record(source: str, t: str, s: dict) -> None:
    """Raise ``SpecError`` unless the part ``[t]`` records at least two periods of its longest."""
    if 2 * s["max_period"] > s["record"]:
        raise SpecError(f"{source}: [{t}] max_period = {s['max_period']} needs record >= "
                        f"2 * max_period = {2 * s['max_period']}, got record = "
                        f"{s['record']}")


def _disable_unlisted(source: str, data: dict, out: dict, t: str) -> None:
    """Disable the part ``[t]`` when ``[study] parts`` does not list it; raise ``SpecError`` if
    the study gives ``[t]`` (enabled) all the same."""
    if t not in out["study"]["parts"]:
        if t in data and data[t].get("enabled", True):
            raise SpecError(f"{source}: [{t}] is given but [study] parts does not list it "
                            f"(add it there, or set [{t}] enabled = false)")
        out[t]["enabled"] = False


def resolve(data: dict, source: str = "<study>") -> dict:
    """Validate the parsed TOML ``data`` and fill in the defaults (raises ``SpecError``)."""
    if not isinstance(data, dict):
        raise SpecError(f"{source}: a study must be a TOML table")
    if isinstance(data.get("model"), dict) and "kind" in data["model"]:
        return resolve_model_study(data, source)
    out = defaults()
    for table, content in data.items():
        if table in MODEL_PART_TABLES and table not in SCHEMA:
            raise SpecError(f"{source}: [{table}] is a part of a study on a model named by "
                            f"[model] kind (e.g. kind = \"one_sided_stop\"); the seed gear "
                            f"pair's study has the parts {', '.join(PART_TABLES)}")
        _check_table(source, table, content, SCHEMA, TABLES)
        for key, value in content.items():
            if key not in SCHEMA[table]:
                hint = _HINTS.get((table, key))
                if hint:
                    raise SpecError(f"{source}: [{table}] {key}: not a key of [{table}]: {hint}")
                raise SpecError(f"{source}: [{table}] {_unknown('key', key, SCHEMA[table])}")
            _set_key(out, source, table, key, value, SCHEMA)
    # rules that involve several keys
    for t in ("figure1", "phi_comparison", "seed_vs_geometry"):
        _check_record(source, t, out[t])
    if out["phi_comparison"]["enabled"] and \
            abs(out["phi_comparison"]["phi"] - out["model"]["phi"]) < 1e-12:
        raise SpecError(f"{source}: [phi_comparison] phi = {out['phi_comparison']['phi']!r} must "
                        f"differ from [model] phi (the comparison needs two conventions)")
    bs = out["bifurcation_set"]
    lo_b, hi_b = bs["b_range"]
    for v in bs["seeds"]:
        if not lo_b <= v <= hi_b:
            raise SpecError(f"{source}: [bifurcation_set] seeds value {v!r} must lie inside "
                            f"b_range = {bs['b_range']!r}")
    c = out["continuation"]
    if c["step"] > c["max_step"]:
        raise SpecError(f"{source}: [continuation] step = {c['step']!r} must be <= max_step = "
                        f"{c['max_step']!r}")
    for t in PART_TABLES:
        _disable_unlisted(source, data, out, t)
    return out


# -- studies on any model ([model] kind) ----------------------------------------------------------
def _state_key(what: str) -> Key:
    return Key("numbers", [], f"a list of d numbers, one per state coordinate ({what}; empty: "
               f"the origin)", {"min_len": 0, "max_len": 64})


_PARAM = Key("str0", "Omega", "the name of a parameter of the model", {})
_SPAN = Key("span", [0.2, 2.0], "two finite numbers lo < hi", {})
_VALUES = Key("numbers", [], "a list of 0..20 values of param (empty: the model's own value)",
              {"min_len": 0, "max_len": 20})
_AXES = Key("names", [], "two different state coordinate names (empty: the first two)", {})
_ON = Key("bool", True, "true or false", {})

MODEL_SCHEMA: dict[str, dict[str, Key]] = {
    "study": {**{k: SCHEMA["study"][k] for k in ("name", "description", "profile")},
              "parts": Key("choices", list(MODEL_PART_TABLES),
                           "a list of part names, each one of " + ", ".join(MODEL_PART_TABLES),
                           {"choices": MODEL_PART_TABLES, "allow_empty": True})},
    "diagram": {
        "enabled": _ON, "param": _PARAM, "range": _SPAN,
        "resolution": _i(101, "an integer, 2 <= resolution <= 20001", 2, 20001),
        "observable": Key("str0", "", "a state coordinate name of the model (empty: the "
                          "first)", {}),
        "grid": Key("ipair", [3, 3], "two integers, each 1..50 (initial conditions per value "
                    "on the slice axes x window)", {"lo": 1, "hi": 50}),
        "window": Key("window", [[-1.0, 1.0], [-1.0, 1.0]],
                      "[[a_min, a_max], [b_min, b_max]] with min < max, finite", {}),
        "axes": _AXES, "fixed": _state_key("the coordinates off the slice axes"),
        "sweeps": Key("choices", ["up", "down"], "a list from up, down",
                      {"choices": ("up", "down"), "allow_empty": True}),
        "sweep_start": _state_key("the sweeps' first state"),
        "transient": _i(300, "an integer, 0 <= transient <= 100000", 0, 100000),
        "record": _i(64, "an integer, 2 <= record <= 10000", 2, 10000),
        "lle_periods": _i(200, "an integer, 0 <= lle_periods <= 1000000", 0, 1000000),
        "max_period": _i(32, "an integer, 1 <= max_period <= record / 2", 1, 5000),
    },
    "continuation": {
        "enabled": _ON, "param": _PARAM, "range": _SPAN,
        "start": _state_key("the guess of the orbit at the first value of range"),
        "period": _i(1, "an integer, 1 <= period <= 64", 1, 64),
        "max_points": _i(5000, "an integer, 10 <= max_points <= 1000000", 10, 1000000),
        "step": _f(0.01, "a number, 0 < step <= 0.5", lo=0.0, lo_open=True, hi=0.5),
        "max_step": _f(0.05, "a number, 0 < max_step <= 0.5", lo=0.0, lo_open=True, hi=0.5),
    },
    "lyapunov": {
        "enabled": _ON, "param": _PARAM, "values": _VALUES, "y0": _state_key("the start"),
        "periods": _i(2000, "an integer, 1 <= periods <= 10000000", 1, 10000000),
        "transient": _i(500, "an integer, 0 <= transient <= 10000000", 0, 10000000),
    },
    "basins": {
        "enabled": _ON, "param": _PARAM, "values": _VALUES, "axes": _AXES,
        "window": Key("window", [[-2.0, 2.0], [-2.0, 2.0]],
                      "[[a_min, a_max], [b_min, b_max]] with min < max, finite", {}),
        "fixed": _state_key("the coordinates off the slice axes"),
        "resolution": Key("ipair", [40, 40], "two integers, each 4..2000", {"lo": 4, "hi": 2000}),
        "transient": _i(200, "an integer, 0 <= transient <= 100000", 0, 100000),
        "record": _i(32, "an integer, 4 <= record <= 10000", 4, 10000),
        "max_periods": _i(2000, "an integer, 1 <= max_periods <= 1000000", 1, 1000000),
        "max_period": _i(16, "an integer, 1 <= max_period <= record / 2", 1, 5000),
        "tol": _f(1e-7, "a number, 0 < tol <= 0.1", lo=0.0, lo_open=True, hi=0.1),
    },
    "output": SCHEMA["output"],
}
MODEL_TABLES = ("study", "model", "output") + MODEL_PART_TABLES


def model_settings(kind: str, params: dict | None = None, source: str = "<study>") -> dict:
    """The resolved ``[model]`` of a study on ``kind`` (a shipped name or
    ``"package.module:ClassName"``) with the parameters ``params``: ``{"kind", "class",
    "parameters"`` (every field of the model, JSON values)``}`` and, for a model outside
    geardyn, ``"source_sha256"`` of its module file (so an edited model recomputes the parts).
    Raises ``SpecError`` naming the field and the rule."""
    import dataclasses
    import hashlib
    import inspect

    from ..model import GearModel
    from ..models import model_class

    if not isinstance(kind, str):
        raise SpecError(f"{source}: [model] kind must be a string (a shipped model name or "
                        f"'package.module:ClassName'), got {_tname(kind)} {kind!r}")
    try:
        cls = GearModel if kind == "gear_pair" else model_class(kind)
    except (ValueError, TypeError) as exc:
        raise SpecError(f"{source}: [model] kind: {exc}") from None
    fields = [f.name for f in dataclasses.fields(cls)]
    given = {}
    for key, value in (params or {}).items():
        if key not in fields:
            raise SpecError(f"{source}: [model] {_unknown('parameter', key, fields)} (the "
                            f"fields of {cls.__name__})")
        try:
            given[key] = _param_value(value)
        except _Bad as exc:
            raise SpecError(f"{source}: [model] {key} {exc}") from None
    try:
        model = cls.seed_study(**given) if cls is GearModel else cls(**given)
    except (ValueError, TypeError) as exc:
        raise SpecError(f"{source}: [model] {exc}") from None
    out = {"kind": kind, "class": cls.__name__,
           "parameters": {f: _jsonable(getattr(model, f)) for f in fields}}
    if not cls.__module__.startswith("geardyn."):
        try:
            src = inspect.getsourcefile(cls)
            out["source_sha256"] = hashlib.sha256(Path(src).read_bytes()).hexdigest()
        except (TypeError, OSError):  # pragma: no cover - a class without a source file
            out["source_sha256"] = ""
    return out


def _param_value(v):
    """A TOML value of a model parameter: a number (pi expressions allowed) or nested lists
    of them (as tuples, e.g. harmonics)."""
    if isinstance(v, bool) or isinstance(v, dict):
        raise _Bad(f"must be a number, a multiple of pi or a list of numbers, got {_tname(v)} "
                   f"{v!r}")
    if isinstance(v, list):
        return tuple(_param_value(x) for x in v)
    if isinstance(v, int):
        return v
    try:
        return parse_number(v, "the value")
    except ValueError as exc:
        raise _Bad(f"must be a number: {exc}") from None


def _jsonable(v):
    if isinstance(v, tuple | list):
        return [_jsonable(x) for x in v]
    return v


def build_model(settings: dict):
    """The model of a resolved ``[model]`` table with ``kind`` (``model_settings``)."""
    from ..model import GearModel
    from ..models import model_class

    kind = settings["kind"]
    cls = GearModel if kind == "gear_pair" else model_class(kind)

    def tup(v):
        return tuple(tup(x) for x in v) if isinstance(v, list) else v

    return cls(**{k: tup(v) for k, v in settings["parameters"].items()})


def resolve_model_study(data: dict, source: str = "<study>") -> dict:
    """Validate a study on ``[model] kind`` (see the module docstring); the resolved settings
    hold ``model_settings`` as ``[model]`` and every part table with its defaults."""
    mt = dict(data["model"])
    kind = mt.pop("kind")
    model_tab = model_settings(kind, mt, source)
    model = build_model(model_tab)
    cname = type(model).__name__
    parts_text = ", ".join(MODEL_PART_TABLES)
    out = {t: {k: copy.deepcopy(key.default) for k, key in MODEL_SCHEMA[t].items()}
           for t in MODEL_SCHEMA}
    out["model"] = model_tab
    for table, content in data.items():
        if table == "model":
            continue
        if table in SEED_ONLY:
            raise SpecError(f"{source}: [{table}] is a part of the seed gear pair's study "
                            f"({SEED_ONLY[table]}); a study on [model] kind = {kind!r} has the "
                            f"parts {parts_text}")
        _check_table(source, table, content, MODEL_SCHEMA, MODEL_TABLES)
        for key, value in content.items():
            if key not in MODEL_SCHEMA[table]:
                if key in SCHEMA.get(table, {}):
                    raise SpecError(f"{source}: [{table}] {key}: a key of the seed gear pair's "
                                    f"[{table}]; with [model] kind the keys of [{table}] are "
                                    f"{', '.join(MODEL_SCHEMA[table])}")
                raise SpecError(f"{source}: [{table}] {_unknown('key', key, MODEL_SCHEMA[table])}")
            if table == "study" and key == "parts" and isinstance(value, list):
                seed = [v for v in value if v in SEED_ONLY]
                if seed:
                    raise SpecError(f"{source}: [study] parts: {seed[0]!r} is a part of the seed "
                                    f"gear pair's study ({SEED_ONLY[seed[0]]}); a study on "
                                    f"[model] kind = {kind!r} has the parts {parts_text}")
            _set_key(out, source, table, key, value, MODEL_SCHEMA)
    names = tuple(model.state_names)
    d = model.dimension
    for t in MODEL_PART_TABLES:
        s = out[t]
        _disable_unlisted(source, data, out, t)
        if not s["enabled"]:
            continue
        p = s["param"]
        if p not in model.parameters:
            raise SpecError(f"{source}: [{t}] param = {p!r} is not a parameter of {cname}; its "
                            f"parameters are {', '.join(model.parameters)}")
        for key in ("range", "values"):
            for v in s.get(key, []):
                try:
                    model.replace(**{p: v})
                    if p == "Omega":
                        from .. import limits

                        limits.check_omega(v)
                except (ValueError, TypeError) as exc:
                    raise SpecError(f"{source}: [{t}] {key} = {s[key]!r}: {exc}") from None
        for key in ("fixed", "sweep_start", "start", "y0"):
            if key in s:
                if not s[key]:
                    s[key] = [0.0] * d
                elif len(s[key]) != d:
                    raise SpecError(f"{source}: [{t}] {key} must be {d} numbers (a state of "
                                    f"{cname}: {', '.join(names)}), got {len(s[key])}: "
                                    f"{s[key]!r}")
        if "axes" in s:
            if d < 2:
                raise SpecError(f"{source}: [{t}] needs a model with at least 2 state "
                                f"coordinates (a 2-D slice); {cname} has {d}")
            ax = s["axes"] or list(names[:2])
            if len(set(ax)) != 2 or not all(a in names for a in ax):
                raise SpecError(f"{source}: [{t}] axes must be {_AXES.rule.split(' (')[0]} of "
                                f"{cname} ({', '.join(repr(n) for n in names)}), got {ax!r}")
            s["axes"] = ax
        if "max_period" in s:
            _check_record(source, t, s)
    dg = out["diagram"]
    if dg["enabled"]:
        obs = dg["observable"] or names[0]
        if obs not in names:
            raise SpecError(f"{source}: [diagram] observable = {obs!r} is not a state "
                            f"coordinate of {cname}; they are "
                            f"{', '.join(repr(n) for n in names)}")
        dg["observable"] = obs
    c = out["continuation"]
    if c["step"] > c["max_step"]:
        raise SpecError(f"{source}: [continuation] step = {c['step']!r} must be <= max_step = "
                        f"{c['max_step']!r}")
    return out


# -- the study ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PartSpec:
    """One unit of work: ``name`` (unique in the study, e.g. ``figure1_b0.2``), the table
    ``kind`` it comes from and the settings it depends on (hashed for resuming)."""

    name: str
    kind: str
    settings: dict


@dataclass(frozen=True)
class Study:
    """A validated study: the resolved settings and the text it was read from."""

    settings: dict
    source: str
    text: str

    @property
    def name(self) -> str:
        return self.settings["study"]["name"]

    @property
    def model_fields(self) -> dict:
        return dict(self.settings["model"])

    @property
    def model_kind(self) -> str | None:
        """The ``[model] kind`` of a study on any model; ``None`` for the seed study."""
        return self.settings["model"].get("kind")

    def model(self, **changes):
        """The study's base model (``GearModel`` of the seed study, or the ``[model] kind``
        model with its parameters), with ``changes``."""
        from ..model import GearModel

        if self.model_kind is not None:
            m = build_model(self.settings["model"])
            return m.replace(**changes) if changes else m
        m = self.settings["model"]
        return GearModel(zeta=m["zeta"], Wm=m["Wm"], We=m["We"], chi=m["chi"],
                         beta_deg=m["beta_deg"], phi=m["phi"], **changes)

    def parts(self) -> list[PartSpec]:
        """The parts to run, in order: one per b for figure1 and continuation, one per basin
        interval, one phase comparison, ...; for a study on ``[model] kind`` one part per
        enabled generic table (kind ``model_<table>``, ``geardyn.study.model_parts``), its
        settings holding the resolved ``[model]``."""
        s = self.settings
        fmts = s["output"]["formats"]
        if self.model_kind is not None:  # a study on any model: one part per generic table
            return [PartSpec(t, f"model_{t}", {"model": s["model"], **{
                k: v for k, v in s[t].items() if k != "enabled"}, "formats": fmts})
                for t in MODEL_PART_TABLES if s[t]["enabled"]]
        model = {k: s["model"][k] for k in ("zeta", "Wm", "We", "chi", "beta_deg", "phi")}
        out = []
        for kind in PART_TABLES:
            t = s[kind]
            if not t["enabled"]:
                continue
            base = {k: v for k, v in t.items() if k not in ("enabled", "b", "intervals")}
            if kind == "bifurcation_set":
                out.append(PartSpec(kind, kind, {"model": model, **base, "formats": fmts}))
                continue
            if kind == "seed_vs_geometry":  # the pair's own model: [model] does not apply
                out.append(PartSpec(kind, kind, {**base, "formats": fmts}))
                continue
            if kind in ("figure1", "continuation"):
                for b in t["b"]:
                    out.append(PartSpec(f"{kind}_b{b:g}", kind,
                                        {"model": model, "b": b, **base, "formats": fmts}))
            elif kind == "basins":
                for name, oms in t["intervals"].items():
                    out.append(PartSpec(f"basins_{name}", kind,
                                        {"model": model, "b": t["b"], "interval": name,
                                         "omegas": oms, **base, "formats": fmts}))
            else:
                out.append(PartSpec(kind, kind, {"model": model, "b": t["b"], **base,
                                                 "formats": fmts}))
        names = [p.name for p in out]
        dup = {n for n in names if names.count(n) > 1}
        if dup:  # b values like 0.6 and 0.60000001 print alike
            raise SpecError(f"{self.source}: parts {sorted(dup)} would share a name; use b "
                            f"values that differ in their first 6 significant digits")
        return out


def load_text(text: str, source: str = "<study>") -> Study:
    """Parse and validate study ``text`` (TOML)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{source}: invalid TOML: {exc}") from None
    st = Study(resolve(data, source), source, text)
    st.parts()  # name clashes
    return st


def load(path) -> Study:
    """Read and validate the study file at ``path``."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise SpecError(f"{p}: no such study file") from None
    except IsADirectoryError:
        raise SpecError(f"{p}: is a directory, not a study file") from None
    except OSError as exc:
        raise SpecError(f"{p}: cannot read the study file: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(f"{p}: not UTF-8 text (byte {exc.start}); study files are TOML") from None
    try:
        empty = not tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        empty = False  # load_text names the syntax error
    if empty:  # load_text("") is the default seed study; a file that says nothing is a mistake
        raise SpecError(f"{p}: the study file is empty (no table, no key): a study names what "
                        "it runs, e.g. [study] parts = [\"figure1\"] with its tables; "
                        "'geardyn reproduce' runs the seed study")
    return load_text(text, str(p))

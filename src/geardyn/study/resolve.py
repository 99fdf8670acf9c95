"""Validation of a parsed study file: every key converted by its rule, the defaults filled
in, the rules that involve several keys checked (``resolve``; ``resolve_model_study`` for a
study on ``[model] kind``, whose model is built and validated by its own class)."""

from __future__ import annotations

import copy
import dataclasses
import difflib
import hashlib
import inspect
from pathlib import Path

from .. import limits
from ..models import model_class
from ..models.gear import GearModel
from .convert import SpecError, _Bad, _convert, _tname, parse_number
from .schema import (
    _AXES,
    _HINTS,
    DEFAULT_PARTS,
    GEAR_FIELDS,
    MODEL_DEFAULT_PARTS,
    MODEL_PART_TABLES,
    MODEL_SCHEMA,
    MODEL_TABLES,
    PART_TABLES,
    SCHEMA,
    SEED_ONLY,
    TABLES,
)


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
    _default_parts(data, out, PART_TABLES, DEFAULT_PARTS)
    for t in PART_TABLES:
        _disable_unlisted(source, data, out, t)
    if out["frf"]["enabled"]:
        f = out["frf"]
        gear = GearModel(**{k: out["model"][k] for k in GEAR_FIELDS}, b=f["b"],
                         Omega=f["omega_range"][0])
        f.update(param="Omega", range=list(f["omega_range"]))
        check_frf(source, f, gear)
    if out["nvh"]["enabled"]:
        check_nvh(source, out["nvh"])
    return out


def _default_parts(data: dict, out: dict, tables, default) -> None:
    """Without ``[study] parts``: the ``default`` parts and every other part of ``tables``
    whose table the file gives."""
    if "parts" not in (data.get("study") or {}):
        out["study"]["parts"] = [t for t in tables if t in default or t in data]


def check_frf(source: str, s: dict, model) -> None:
    """The rules of an ``[frf]`` table that need its model: no impact laws (harmonic balance
    has no resets), observables that are state coordinates (default the first), check values
    the model accepts.  Fills in ``observables``; raises ``SpecError``."""
    cname = type(model).__name__
    names = list(model.state_names)
    if model.resets():
        raise SpecError(f"{source}: [frf] needs a model without impact laws: harmonic balance "
                        f"represents a continuous periodic state as a Fourier series, and "
                        f"{cname} has {len(model.resets())} reset(s) (impacts)")
    obs = s["observables"] or names[:1]
    bad = [o for o in obs if o not in names]
    if bad or len(set(obs)) != len(obs):
        raise SpecError(f"{source}: [frf] observables = {obs!r} must be distinct state "
                        f"coordinates of {cname}: {', '.join(repr(n) for n in names)}")
    s["observables"] = list(obs)
    for v in s["check_at"]:
        try:
            model.replace(**{s["param"]: v})
        except (ValueError, TypeError) as exc:
            raise SpecError(f"{source}: [frf] check_at = {s['check_at']!r}: {exc}") from None


def check_nvh(source: str, s: dict) -> None:
    """The rules of ``[nvh]`` that involve several keys: a window no longer than the run-up,
    and every speed valid for the Table 2 pair at the operating point (pitch-line velocity,
    quasi-static Omega; ``geardyn.gears.Scaling.model``).  Raises ``SpecError``."""
    lo, hi = s["runup_rpm"]
    duration = (hi - lo) / s["rpm_per_s"]
    if s["window"] > duration:
        raise SpecError(f"{source}: [nvh] window = {s['window']!r} s is longer than the run-up "
                        f"({duration:.4g} s from {lo:g} to {hi:g} rpm at {s['rpm_per_s']:g} "
                        f"rpm/s)")
    from ..gears import HelicalPair, OperatingPoint  # loads numba: only for a study with [nvh]

    try:
        op = OperatingPoint(torque_Nm=s["torque_Nm"], speed_rpm=lo,
                            backlash_um=s["backlash_um"], te_amplitude_um=s["te_amplitude_um"],
                            zeta=s["zeta"], bc_um=s["bc_um"])
        scaling = op.scaling(HelicalPair.seed_table2())
        for rpm in (lo, hi, *s["contact_rpm"], *s["spectrum_rpm"]):
            scaling.model(rpm, op.backlash_um)
    except (ValueError, TypeError) as exc:
        raise SpecError(f"{source}: [nvh] {exc}") from None



def model_settings(kind: str, params: dict | None = None, source: str = "<study>") -> dict:
    """The resolved ``[model]`` of a study on ``kind`` (a shipped name or
    ``"package.module:ClassName"``) with the parameters ``params``: ``{"kind", "class",
    "parameters"`` (every field of the model, JSON values)``}`` and, for a model outside
    geardyn, ``"source_sha256"`` of its module file (so an edited model recomputes the parts).
    Raises ``SpecError`` naming the field and the rule."""
    if not isinstance(kind, str):
        raise SpecError(f"{source}: [model] kind must be a string (a shipped model name or "
                        f"'package.module:ClassName'), got {_tname(kind)} {kind!r}")
    try:
        cls = model_class(kind)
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
        model = cls.preset(None, **given)   # the class's default named preset, if any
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
    kind = settings["kind"]
    cls = model_class(kind)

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
    _default_parts(data, out, MODEL_PART_TABLES, MODEL_DEFAULT_PARTS)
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
    if out["frf"]["enabled"]:
        check_frf(source, out["frf"], model.replace(**{out["frf"]["param"]:
                                                       out["frf"]["range"][0]}))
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


"""``geardyn models``: the shipped models with their parameters, defaults, rules and equation.

The list is read from the registry (``geardyn.models.shipped_models``) each time, so a model
added there appears here; the parameters and defaults are those of the model the command line
builds without ``--set`` (the gear pair: the seed-study preset with ``b = 0.6``,
``Omega = 1.2``), the rules the model's ``rules`` (``Omega > 0`` for every model), the equation
its module docstring.  Importing the models loads numpy only (no numba, scipy or xarray).
"""

from __future__ import annotations

import dataclasses
import inspect
import sys

import click

from .common import emit, json_option


def _rules(cls, model) -> dict:
    """``{parameter: rule text}``: the model's ``rules`` (read from the instance: a built
    mechanical model derives them), or its module's ``_RULES`` table (the gear pair validates
    its fields from that table); ``Omega > 0`` always."""
    table = dict(getattr(model, "rules", {}) or {})
    if not table:
        table = dict(getattr(sys.modules[cls.__module__], "_RULES", {}) or {})
    out = {name: text for name, (_ok, text) in table.items() if text != "finite"}
    out.setdefault("Omega", "Omega > 0")
    return out


def _value(v):
    """A default as JSON-able data (tuples become lists)."""
    if isinstance(v, tuple | list):
        return [_value(x) for x in v]
    return v


def describe_model(name: str, cls) -> dict:
    """One model's entry: class, summary, parameters (name, default, scalar or structure),
    state names, rules and equation."""
    from .common import build_any_model

    model = build_any_model(name, {}, {})
    scalars = set(model.parameters)
    params = [{"name": f.name, "default": _value(getattr(model, f.name)),
               "kind": "number" if f.name in scalars else "structure"}
              for f in dataclasses.fields(cls)]
    doc = inspect.getdoc(cls) or ""
    module_doc = inspect.getdoc(sys.modules[cls.__module__]) or ""
    return {"name": name, "class": f"{cls.__module__}.{cls.__qualname__}",
            "summary": doc.split("\n\n")[0].replace("\n", " ").strip(),
            "dimension": int(model.dimension), "state": list(model.state_names),
            "parameters": params, "rules": _rules(type(model), model),
            "description": doc, "equation": module_doc}


def _text(entry: dict, full: bool) -> str:
    lines = [f"{entry['name']}: {entry['summary']}",
             f"  class {entry['class']}; state ({', '.join(entry['state'])})"]
    width = max(len(p["name"]) for p in entry["parameters"])
    for p in entry["parameters"]:
        rule = entry["rules"].get(p["name"])
        lines.append(f"  {p['name']:<{width}} = {p['default']!r}"
                     + (f"   [{rule}]" if rule else "")
                     + ("   (structure)" if p["kind"] == "structure" else ""))
    if full:
        lines += ["", "  " + entry["description"].replace("\n", "\n  "), "",
                  "  " + entry["equation"].replace("\n", "\n  ")]
    return "\n".join(lines)


@click.command("models", epilog="\b\nExamples:\n"
               "  geardyn models\n"
               "  geardyn models one_sided_stop\n"
               "  geardyn models impact_pair --json")
@click.argument("name", required=False)
@json_option
def models_cmd(name, as_json):
    """List the shipped models (--model NAME of every command, [model] kind of a study file)
    with their parameters, defaults and rules; with NAME, one model with its equation."""
    from ..models import shipped_models

    shipped = shipped_models()
    if name is not None and name not in shipped:
        raise click.UsageError(f"Invalid value for 'NAME': unknown model {name!r}; shipped "
                               f"models are {', '.join(shipped)}")
    names = [name] if name is not None else list(shipped)
    entries = [describe_model(n, shipped[n]) for n in names]
    if name is not None:
        emit(as_json, entries[0], _text(entries[0], full=True))
    else:
        emit(as_json, {"models": entries},
             "\n\n".join(_text(e, full=False) for e in entries)
             + "\n\n(geardyn models NAME shows one model with its equation; set parameters with "
               "--model NAME --set name=value)")
    return 0

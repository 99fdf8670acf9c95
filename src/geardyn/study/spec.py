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

import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..models.gear import GearModel
from .convert import Key, SpecError, parse_number
from .resolve import build_model, defaults, model_settings, resolve
from .schema import (
    GEAR_FIELDS,
    MODEL_PART_TABLES,
    MODEL_SCHEMA,
    PART_TABLES,
    SCHEMA,
    SEED_ONLY,
    TABLES,
)

__all__ = ["MODEL_PART_TABLES", "MODEL_SCHEMA", "PART_TABLES", "SCHEMA", "SEED_ONLY", "TABLES",
           "Key", "PartSpec", "SpecError", "Study", "build_model", "defaults", "load",
           "load_text", "model_settings", "parse_number", "resolve"]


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
        model = {k: s["model"][k] for k in GEAR_FIELDS}
        out = []
        for kind in PART_TABLES:
            t = s[kind]
            if not t["enabled"]:
                continue
            base = {k: v for k, v in t.items() if k not in ("enabled", "b", "intervals")}
            if kind == "bifurcation_set":
                out.append(PartSpec(kind, kind, {"model": model, **base, "formats": fmts}))
                continue
            if kind == "frf":  # the gear pair at b, as a study on [model] kind names it
                base = {k: v for k, v in base.items() if k != "omega_range"}
                gear = {"kind": "gear_pair", "class": "GearModel",
                        "parameters": {**model, "b": t["b"], "Omega": t["range"][0]}}
                out.append(PartSpec(kind, kind, {**base, "model": gear, "formats": fmts}))
                continue
            if kind in ("seed_vs_geometry", "nvh"):  # the pair's own model: [model] not used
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

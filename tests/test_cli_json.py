"""Every subcommand's ``--json`` is strict JSON on stdout and follows one set of conventions.

Conventions (docs/study.md, "Conventions of every subcommand"):

* stdout holds exactly one JSON object; progress and notes go to stderr;
* strict JSON: no ``NaN`` / ``Infinity`` (a missing or non-finite number is ``null``);
* numbers are JSON numbers, never strings: a field named ``multipliers`` is a list of complex
  numbers, each ``{"re": <number>, "im": <number>}`` (also when the imaginary part is 0); a
  single real multiplier (``mu_u``, ``mu_s``, ``max_abs_multiplier``) is a number;
* every quantity has a name (``basins``: ``basin_entropy``, ``boundary_basin_entropy``).
"""

from __future__ import annotations

import json
import re

import pytest

from geardyn.cli.main import COMMANDS, run
from support.studies import EMPTY, write

COMPLEX_IN_TEXT = re.compile(r"\d[+-]\d*\.?\d+(e[+-]?\d+)?j")
NUMBER_LIST_IN_TEXT = re.compile(r"^\s*[+-]?\d+\.?\d*(e[+-]?\d+)?(\s+[+-]?\d+\.?\d*(e[+-]?\d+)?)+"
                                 r"\s*$")


def strict_loads(text: str):
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _is_complex(v) -> bool:
    return isinstance(v, dict) and set(v) == {"re", "im"} and all(map(_is_number, v.values()))


def convention_errors(obj, where="$") -> list[str]:
    """Every place in ``obj`` that breaks the conventions of the module docstring."""
    errs = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            at = f"{where}.{k}"
            if k == "multipliers":
                if v is not None and not (isinstance(v, list) and all(map(_is_complex, v))):
                    errs.append(f"{at}: multipliers must be a list of {{re, im}}, got {v!r}")
            elif k in ("mu_u", "mu_s", "max_abs_multiplier"):
                if v is not None and not _is_number(v):
                    errs.append(f"{at}: a real multiplier must be a number, got {v!r}")
            elif "multiplier" in k:
                errs.append(f"{at}: unknown multiplier field (use 'multipliers' or a mu_ name)")
            errs += convention_errors(v, at)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            errs += convention_errors(v, f"{where}[{i}]")
    elif isinstance(obj, str) and (COMPLEX_IN_TEXT.search(obj) or NUMBER_LIST_IN_TEXT.match(obj)):
        errs.append(f"{where}: numbers inside a string: {obj!r}")
    return errs


def test_the_convention_checker_catches_what_it_should():
    assert convention_errors({"multipliers": [{"re": 0.5, "im": 0.0}], "mu_u": 2.0}) == []
    assert convention_errors({"multipliers": "+0.5 -0.2"})
    assert convention_errors({"rows": [{"multipliers": [0.5, 0.2]}]})
    assert convention_errors({"multiplier_re": [0.5]})
    assert convention_errors({"note": "mu = +0.59-0.33j"})
    assert convention_errors({"mu_u": "1.77"})
    with pytest.raises(ValueError, match="NaN"):
        strict_loads('{"x": NaN}')


def _json(capsys, argv, codes=(0,)):
    code = run(argv)
    cap = capsys.readouterr()
    assert code in codes, (argv, code, cap.err)
    data = strict_loads(cap.out)  # the whole of stdout is one JSON document
    assert isinstance(data, dict)
    errs = convention_errors(data)
    assert not errs, errs
    return data


TINY_MODEL = ["--omega", "0.61"]

#: the one status vocabulary (``cli.common.STATUS_NAMES`` plus ``not_converged``)
STATUSES = {"ok", "diverged", "event_overflow", "forbidden_region", "not_converged"}


def _status_ok(d, expected="ok"):
    """``status`` is a name of the vocabulary, ``status_code`` the kernel's integer."""
    assert d["status"] in STATUSES and d["status"] == expected, d["status"]
    assert isinstance(d["status_code"], int) and not isinstance(d["status_code"], bool)


def test_orbit(capsys):
    d = _json(capsys, ["orbit", *TINY_MODEL, "--guess", "0.8,0", "--json"])
    assert len(d["multipliers"]) == 2 and d["max_abs_multiplier"] < 1
    _status_ok(d)


def test_orbit_keys_are_one_set_for_every_model(capsys):
    """The gear pair's orbit JSON and another model's have the same keys; its p, q and y1
    range are the per-surface values of its flanks (issue 23 item 7)."""
    gear = _json(capsys, ["orbit", *TINY_MODEL, "--guess", "0.8,0", "--json"])
    other = _json(capsys, ["orbit", "--model", "one_sided_stop", "--omega", "0.8", "--guess",
                           "0.2,0.5", "--json"], codes=(0, 1))
    assert set(gear) == set(other)
    assert gear["label_counts"] == [int(c) for c in gear["label"].lstrip("U").split("-")[1:]]
    assert gear["crossings"][0][1] == gear["label_counts"][0]
    assert abs(gear["liouville_det"] - abs(gear["multipliers"][0]["re"]
                                           * gear["multipliers"][1]["re"]
                                           - gear["multipliers"][0]["im"]
                                           * gear["multipliers"][1]["im"])) < 1e-9


def test_not_converged_orbit_is_not_ok(capsys):
    d = _json(capsys, ["orbit", *TINY_MODEL, "--guess", "0.8,0", "--max-iter", "1", "--tol",
                       "1e-15", "--json"], codes=(1,))
    _status_ok(d, "not_converged")
    assert d["converged"] is False


def test_continue_special_points_carry_numeric_multipliers(capsys):
    d = _json(capsys, ["continue", "--omega", "0.2", "--to", "0.8", "--json"])
    assert d["special_points"], "the range holds special points"
    for row in d["special_points"]:
        assert len(row["multipliers"]) == 2 * 1  # period-1 branch: two multipliers


def test_diagram(capsys):
    d = _json(capsys, ["diagram", "--from", "1.0", "--to", "1.1", "--n", "3", "--grid", "1",
                       "--transient", "20", "--record", "8", "--lle-periods", "10", "--json"])
    assert sum(d["labels"].values()) == d["attractor_rows"]


def test_lyapunov(capsys):
    d = _json(capsys, ["lyapunov", *TINY_MODEL, "--periods", "5", "--transient", "0",
                       "--json"])
    assert len(d["exponents"]) == 2
    _status_ok(d)


def test_basins_named_entropy_and_multipliers(capsys):
    d = _json(capsys, ["basins", *TINY_MODEL, "--resolution", "8", "--no-manifolds", "--json"])
    assert _is_number(d["basin_entropy"]) and _is_number(d["boundary_basin_entropy"])
    assert "entropy" not in d  # no unnamed pair
    periodic = [row for row in d["census"] if row["kind"] == "periodic"]
    assert periodic and all(len(row["multipliers"]) == 2 for row in periodic)
    assert d["saddles"]  # interval A has saddles between the three basins
    for s in d["saddles"]:
        assert len(s["multipliers"]) == 2 and _is_number(s["mu_u"])


def test_simulate(capsys):
    d = _json(capsys, ["simulate", *TINY_MODEL, "--transient", "2", "--periods", "1",
                       "--samples", "16", "--section", "4", "--json"], codes=(0, 1))
    assert d["section_points"] == 4
    _status_ok(d)


def test_study_and_report(capsys, tmp_path):
    f = write(tmp_path / "empty.toml", EMPTY)
    d = _json(capsys, ["study", str(f), "--out", str(tmp_path / "run"), "--json"])
    assert d["parts"] == []
    d = _json(capsys, ["report", str(tmp_path / "run"), "--json"])
    assert "claims" in d


def test_reproduce_print_study(capsys):
    d = _json(capsys, ["reproduce", "--profile", "quick", "--print-study", "--json"])
    assert d["profile"] == "quick" and "[study]" in d["study_toml"]


def test_design(capsys, tmp_path):
    d = _json(capsys, ["design", "--scheduler", "serial", "--no-store", "--no-curves",
                       "--no-basins", "--speed-points", "2", "--backlash-points", "2", "--ics",
                       "1", "--line-ics", "1", "--transient", "10", "--record", "8", "--formats",
                       "png", "--out", str(tmp_path / "design"), "--json"])
    assert isinstance(d["danger_zones"], list)
    assert d["map"]["speed_points"] == 2 and d["map"]["backlash_points"] == 2
    assert d["files"] and all(isinstance(p, str) for p in d["files"])


def test_nvh_views(capsys):
    d = _json(capsys, ["nvh", "spectrum", "--rpm", "9000", "--periods", "2", "--json"])
    assert d["units"] == "um" and d["lines"]
    d = _json(capsys, ["nvh", "contact-loss", "--points", "2", "--periods", "2", "--json"])
    assert len(d["separation_fraction"]) == 2


def test_frf_harmonic_balance(capsys):
    d = _json(capsys, ["frf", "--from", "1.0", "--to", "1.05", "--harmonics", "3", "--check",
                       "1", "--json"])
    assert d["points"] >= 2 and len(d["checks"]) == 1 and _is_number(d["checks"][0]["mu_error"])


def test_models(capsys):
    d = _json(capsys, ["models", "--json"])
    assert d["models"] and all(m["parameters"] for m in d["models"])
    d = _json(capsys, ["models", "one_sided_stop", "--json"])
    assert d["name"] == "one_sided_stop" and d["equation"]


def test_plane(capsys):
    d = _json(capsys, ["plane", "--x-from", "1.0", "--x-to", "1.1", "--nx", "2", "--y-from",
                       "0.5", "--y-to", "0.6", "--ny", "2", "--grid", "1", "--transient", "20",
                       "--record", "8", "--lle-periods", "10", "--json"])
    assert d["points"] == 4 and sum(d["dominant_motion_counts"].values()) == 4


def test_curves(capsys):
    d = _json(capsys, ["curves", "--x-from", "1.0", "--x-to", "1.4", "--y-from", "0.58",
                       "--y-to", "0.62", "--kinds", "PD", "--json"])
    assert d["curves"] and all(c["kind"] == "PD" for c in d["curves"])


def test_runup(capsys):
    d = _json(capsys, ["runup", "--from", "0.6", "--to", "0.7", "--rate", "1e-3", "--json"])
    assert d["status"] == "ok" and d["status_code"] == 0
    assert len(d["Omega"]) == d["periods"] == len(d["deflection_factor"])


def test_identify(capsys):
    d = _json(capsys, ["identify", "--b", "0.57", "--chi", "0.115", "--up", "0.6892,0.7190",
                       "--down", "0.5660", "--omega-range", "0.45,0.8", "--intervals", "linear",
                       "--no-rematch", "--json"])
    assert set(d["result"]["estimate"]) == {"b", "chi"}


def test_plot(capsys, tmp_path):
    _json(capsys, ["diagram", "--from", "1.0", "--to", "1.1", "--n", "3", "--grid", "1",
                   "--transient", "20", "--record", "8", "--lle-periods", "10", "--out",
                   str(tmp_path / "d"), "--json"])
    d = _json(capsys, ["plot", str(tmp_path / "d"), "--xlim", "1.0,1.05", "--formats", "png",
                       "--out", str(tmp_path / "f"), "--json"])
    assert [p["kind"] for p in d["plotted"]] == ["diagram"] and len(d["files"]) == 1


def test_every_command_is_covered():
    tested = {name.split("_")[1] for name in globals() if name.startswith("test_")}
    tested |= {"report"}  # with study
    assert set(COMMANDS) <= tested, set(COMMANDS) - tested

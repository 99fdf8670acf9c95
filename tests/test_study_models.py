"""Studies on any model: ``[model] kind = "<shipped name>"`` or ``"package.module:Class"`` with
the model's parameters; the generic parts (diagram, continuation, lyapunov, basins with the
census), their report sections, the seed-only parts skipped or refused, resume, and the seed
study without ``kind`` exactly as before (issue 10)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from geardyn.report import build_report
from geardyn.storage import settings_hash
from geardyn.study import SpecError, load_profile, load_text, run_study
from support.cli import check_usage_error

STOP = """\
[study]
name = "stop"

[model]
kind = "one_sided_stop"
gap = 0.63
stop_stiffness = 20
Omega = 0.8

[diagram]
range = [0.6, 1.4]
resolution = 10
grid = [2, 2]
window = [[-0.5, 0.5], [-0.5, 0.5]]
transient = 80
record = 32
lle_periods = 40
max_period = 8

[continuation]
range = [0.6, 0.8]
start = [0.2, 0.5]
step = 0.05
max_step = 0.2

[lyapunov]
values = [0.8, 1.2]
periods = 300
transient = 100

[basins]
values = [0.8]
resolution = [10, 10]
window = [[-1.0, 1.0], [-1.0, 1.0]]

[output]
formats = ["png"]
"""


# -- the seed study is unchanged ------------------------------------------------------------------
#: hashes of the seed studies' [model] table, study name and the settings of their long-standing
#: parts, as parsed before [model] kind existed (a deliberate change of the seed schema updates
#: them; the bifurcation_set and seed_vs_geometry parts are left out: their tables still grow)
SEED_PARSE = {"quick": "67a1d8fe0556a0be09bd62609ce4e04d1e6c5b739700f88fab18bcccb79d7027",
              "full": "9ac5ead4e6e46e87e517dfac78ae9b7ef9b400669708299718d836f593c407d1",
              "tiny": "14aa6a521063c656eb5bf4d82e7051fb886fa07f116b7bf3c13405c138adeb4f"}


def _seed_parse_hash(st) -> str:
    stable = ("continuation", "figure1", "basins", "phi_comparison")
    return settings_hash({"model": st.settings["model"], "study": st.settings["study"]["name"],
                          "parts": [p.__dict__ for p in st.parts() if p.kind in stable]})


def test_seed_study_without_kind_parses_exactly_as_before():
    from support.studies import TINY

    for name, st in (("quick", load_profile("quick")), ("full", load_profile("full")),
                     ("tiny", load_text(TINY))):
        assert "kind" not in st.settings["model"]
        assert st.model_kind is None and type(st.model()).__name__ == "GearModel"
        assert _seed_parse_hash(st) == SEED_PARSE[name], name


# -- the [model] table ----------------------------------------------------------------------------
def test_model_kind_and_parameters_build_the_model():
    st = load_text(STOP, "stop.toml")
    m = st.model()
    assert type(m).__name__ == "OneSidedStop" and st.model_kind == "one_sided_stop"
    assert (m.gap, m.stop_stiffness, m.Omega, m.damping) == (0.63, 20.0, 0.8, 0.1)
    assert [p.name for p in st.parts()] == ["diagram", "continuation", "lyapunov", "basins"]
    assert all(p.settings["model"]["kind"] == "one_sided_stop" for p in st.parts())
    # impact_pair: harmonics as a list of [k, a_k, b_k], pi expressions for numbers
    st = load_text('[model]\nkind = "impact_pair"\nharmonics = [[1, 1.0, 0.0], [2, 0.0, 0.2]]\n'
                   'Omega = "pi/3"\n[study]\nparts = ["lyapunov"]\n')
    m = st.model()
    assert m.harmonics == ((1, 1.0, 0.0), (2, 0.0, 0.2)) and m.Omega == pytest.approx(math.pi / 3)


def test_gear_pair_by_kind_is_the_generic_study_on_the_seed_preset():
    st = load_text('[model]\nkind = "gear_pair"\nb = 0.4\n[study]\nparts = ["basins"]\n'
                   '[basins]\nvalues = [1.22]\n')
    m = st.model()
    assert type(m).__name__ == "GearModel" and m.b == 0.4 and m.phi == pytest.approx(math.pi)
    assert [(p.name, p.kind) for p in st.parts()] == [("basins", "model_basins")]
    assert st.parts()[0].settings["axes"] == ["y1", "y2"]


@pytest.mark.parametrize("text, needles", [
    ('[model]\nkind = "nope"\n', ["[model] kind", "unknown model 'nope'", "impact_pair"]),
    ('[model]\nkind = 3\n', ["[model] kind", "string"]),
    ('[model]\nkind = "impact_pair"\ngap = 1.0\n', ["[model] unknown parameter 'gap'",
                                                     "restitution"]),
    ('[model]\nkind = "one_sided_stop"\ngapp = 1.0\n', ["did you mean 'gap'"]),
    ('[model]\nkind = "impact_pair"\nrestitution = 2.0\n', ["[model]", "restitution", "2.0"]),
    ('[model]\nkind = "impact_pair"\ndamping = true\n', ["[model] damping", "number"]),
    ('[model]\nkind = "no_such_module_x:Thing"\n', ["[model] kind", "cannot import"]),
    ('[model]\nkind = "os:path"\n', ["[model] kind", "PiecewiseLinearModel"]),
    ('[model]\nkind = "one_sided_stop"\n[figure1]\nb = [0.2]\n',
     ["[figure1]", "seed gear pair", "diagram, continuation, lyapunov, basins"]),
    ('[model]\nkind = "one_sided_stop"\n[study]\nparts = ["figure1"]\n',
     ["[study] parts", "'figure1'", "seed gear pair"]),
    ('[model]\nkind = "one_sided_stop"\n[diagram]\nparam = "b"\n',
     ["[diagram] param", "'b'", "stiffness"]),
    ('[model]\nkind = "one_sided_stop"\n[diagram]\nobservable = "y1"\n',
     ["[diagram] observable", "'y1'", "'y', 'v'"]),
    ('[model]\nkind = "one_sided_stop"\n[diagram]\nrange = [-1.0, 1.0]\n',
     ["[diagram] range", "Omega", "-1.0"]),
    ('[model]\nkind = "one_sided_stop"\n[basins]\nfixed = [0.0]\n',
     ["[basins] fixed", "2"]),
    ('[model]\nkind = "one_sided_stop"\n[basins]\naxes = ["y", "y"]\n',
     ["[basins] axes", "two different"]),
    ('[model]\nkind = "one_sided_stop"\n[lyapunov]\ny0 = [0.0, 0.0, 1.0]\n',
     ["[lyapunov] y0", "2 numbers"]),
    ('[model]\nkind = "one_sided_stop"\n[diagram]\nrecord = 8\nmax_period = 8\n',
     ["[diagram] max_period", "record"]),
    ('[diagram]\nresolution = 5\n', ["[diagram]", "[model] kind"]),
])
def test_bad_model_studies_are_clear_errors(text, needles):
    with pytest.raises(SpecError) as exc:
        load_text(text, "bad.toml")
    msg = str(exc.value)
    assert msg.startswith("bad.toml: ") and "\n" not in msg, msg
    for n in needles:
        assert n in msg, (n, msg)


# -- the census on any model ----------------------------------------------------------------------
def test_model_census_dedups_runs_by_label_and_cycle():
    from geardyn.diagram.census import model_census_table
    from geardyn.diagram.model_diagram import model_diagram
    from geardyn.models import ImpactPair

    m = ImpactPair(Omega=1.0)
    ics = [[a, b] for a in (-0.5, 0.5) for b in (-0.5, 0.5)]
    ds = model_diagram(m, "Omega", [0.95, 1.0], ics=ics, transient=150, record=32,
                       max_period=8)
    tab = model_census_table(ds)
    for v, grp in tab.groupby("Omega"):
        grid = (ds["kind"].values == "grid")
        assert grp["n_grid"].sum() == grid.sum() - int(np.sum(
            ds["status"].sel(Omega=v).values[grid] != 0))
        assert abs(grp["basin_fraction"].sum() - grp["n_grid"].sum() / grid.sum()) < 1e-12
        # one row per distinct attractor: periodic rows of one label are distinct cycles
        labels = ds["label"].sel(Omega=v).values
        for lab in set(labels):
            if lab and lab != "diverged":
                assert lab in set(grp["label"])
    # every run of a row has the row's label
    assert set(tab["label"]) <= set(ds["label"].values.ravel())
    assert {"y_min", "y_max", "lle", "in_up", "in_down"} <= set(tab.columns)


def test_census_compares_every_state_coordinate():
    """Two cycles equal in (y1, v1) but not in the other coordinates of a 4-state model are
    different attractors; equal ones in another phase are the same."""
    from geardyn.diagram.census import assign_attractors
    from geardyn.diagram.classify import PERIODIC

    cyc = np.array([[0.1, 0.2, 0.3, 0.4], [0.5, 0.6, 0.7, 0.8]])
    other = cyc.copy()
    other[:, 2] += 0.5
    pts = np.stack([np.tile(cyc, (4, 1)), np.tile(other, (4, 1)), np.tile(cyc[::-1], (4, 1))])
    att = assign_attractors(pts, np.array([2, 2, 2]), np.zeros(3, int), np.zeros(3, int),
                            np.full(3, PERIODIC))
    assert att.tolist() == [0, 1, 0]
    clouds = np.random.default_rng(1).normal(size=(2, 40, 4))
    clouds[1, :, 3] += 10.0  # far apart in the last coordinate only
    from geardyn.diagram.classify import CHAOTIC

    att = assign_attractors(clouds, np.zeros(2, int), np.zeros(2, int), np.zeros(2, int),
                            np.full(2, CHAOTIC))
    assert att.tolist() == [0, 1]


# -- the tiny study end to end --------------------------------------------------------------------
@pytest.fixture(scope="module")
def stop_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("stop") / "run"
    res = run_study(load_text(STOP, "stop.toml"), out, progress="quiet", report=build_report)
    return out, res


def test_tiny_study_on_one_sided_stop_runs_every_generic_part(stop_run):
    out, res = stop_run
    assert [(o.name, o.status) for o in res.outcomes] == [
        ("diagram", "computed"), ("continuation", "computed"), ("lyapunov", "computed"),
        ("basins", "computed")]
    d = json.loads((out / "parts" / "diagram" / "results.json").read_text())
    assert d["observable"] == "y" and d["values"] == 10 and d["census"]
    assert (out / "parts" / "diagram" / "census.csv").exists()
    c = json.loads((out / "parts" / "continuation" / "results.json").read_text())
    assert c["param"] == "Omega" and c["surfaces"] == ["stop y = gap"]
    assert any(sp["kind"] in ("GR", "GR-SN") and sp["surface"] == "stop y = gap"
               for sp in c["special_points"])
    ly = json.loads((out / "parts" / "lyapunov" / "results.json").read_text())
    for row in ly["spectra"]:
        # the sum of the exponents is the mean trace -damping (no resets in this model)
        assert abs(sum(row["exponents"]) + 0.1) < 1e-9 and row["status"] == "ok"
    b = json.loads((out / "parts" / "basins" / "results.json").read_text())
    fr = b["slices"]["0.8"]["fractions"]
    assert abs(sum(fr.values()) - 1.0) < 1e-12


def test_tiny_study_report_has_the_generic_sections(stop_run):
    out, res = stop_run
    md = (out / "report.md").read_text()
    for head in ("## Model and parameters", "## Bifurcation diagram in Omega",
                 "## Census of attractors", "## Continuation in Omega",
                 "## Lyapunov spectrum", "## Basins on a slice", "## Timings",
                 "## Seed-only parts"):
        assert head in md, head
    assert "OneSidedStop" in md and "stop y = gap" in md and "gap" in md
    assert "claims table" in md and "not run" in md
    assert "Seed claims vs this run" not in md
    assert (out / "report.html").exists() and not (out / "claims.csv").exists()
    assert res.report["claims"] == 0 and res.report["model"] == "OneSidedStop"


def test_tiny_study_reuses_its_parts_and_recomputes_a_corrupt_one(stop_run):
    out, _ = stop_run
    st = load_text(STOP, "stop.toml")
    again = run_study(st, out, progress="quiet")
    assert {o.status for o in again.outcomes} == {"reused"}
    f = out / "parts" / "lyapunov" / "results.json"
    f.write_text(f.read_text().replace("exponents", "exponentz"))
    third = run_study(st, out, progress="quiet")
    status = {o.name: o.status for o in third.outcomes}
    assert status == {"diagram": "reused", "continuation": "reused", "lyapunov": "computed",
                      "basins": "reused"}
    assert "failed verification" in next(o.note for o in third.outcomes if o.name == "lyapunov")
    # another parameter value recomputes the parts (their settings hold the model)
    changed = load_text(STOP.replace("gap = 0.63", "gap = 0.6"), "stop.toml")
    with pytest.raises(ValueError, match="other settings"):
        run_study(changed, out, progress="quiet")


def test_impact_pair_study_runs(tmp_path):
    text = """\
[study]
name = "rattle"
parts = ["diagram", "basins"]

[model]
kind = "impact_pair"
harmonics = [[1, 1.0, 0.0]]
restitution = 0.8

[diagram]
range = [0.9, 1.1]
resolution = 4
grid = [1, 2]
transient = 60
record = 16
lle_periods = 0
max_period = 8

[basins]
values = [1.0]
resolution = [8, 8]
window = [[-0.9, 0.9], [-1.0, 1.0]]

[output]
formats = ["png"]
"""
    res = run_study(load_text(text), tmp_path / "r", progress="quiet", report=build_report)
    assert [o.name for o in res.outcomes] == ["diagram", "basins"]
    md = (tmp_path / "r" / "report.md").read_text()
    assert "ImpactPair" in md and "restitution" in md and "lower stop" in md
    assert "## Continuation in" not in md and "## Basins on a slice" in md


def test_user_model_module_study_runs(tmp_path):
    text = """\
[study]
name = "user"
parts = ["diagram", "lyapunov"]

[model]
kind = "support.user_model:StiffeningSpring"
extra = 2.0

[diagram]
range = [1.2, 1.6]
resolution = 3
grid = [1, 1]
transient = 60
record = 16
lle_periods = 20
max_period = 8

[lyapunov]
periods = 200
transient = 50
"""
    st = load_text(text)
    assert type(st.model()).__name__ == "StiffeningSpring" and st.model().extra == 2.0
    src = st.parts()[0].settings["model"]
    assert len(src["source_sha256"]) == 64  # the user's module is part of the part hashes
    res = run_study(st, tmp_path / "u", progress="quiet", report=build_report)
    assert [o.status for o in res.outcomes] == ["computed", "computed"]
    md = (tmp_path / "u" / "report.md").read_text()
    assert "StiffeningSpring" in md and "support.user_model:StiffeningSpring" in md


# -- the command line -----------------------------------------------------------------------------
@pytest.mark.parametrize("text, needle", [
    ('[model]\nkind = "nope"\n', "unknown model 'nope'"),
    ('[model]\nkind = "impact_pair"\ngap = 1\n', "unknown parameter 'gap'"),
])
def test_cli_bad_model_is_one_line_exit_2(tmp_path, capsys, text, needle):

    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert needle in check_usage_error(capsys, ["study", str(f), "--out", str(tmp_path / "o")])


def test_cli_study_on_a_model(tmp_path, capsys):
    from geardyn.cli.main import run

    f = tmp_path / "s.toml"
    f.write_text('[study]\nname = "cli"\nparts = ["lyapunov"]\n[model]\nkind = "one_sided_stop"\n'
                 '[lyapunov]\nperiods = 100\ntransient = 10\n')
    assert run(["study", str(f), "--out", str(tmp_path / "o"), "--progress", "quiet"]) == 0
    out = capsys.readouterr().out
    assert "claims: none" in out and "OneSidedStop" in out and "report.html" in out
    assert run(["report", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("claims: none") and "OneSidedStop" in out


# -- the docs -------------------------------------------------------------------------------------
@pytest.mark.parametrize("page", ["docs/study.md", "docs/models.md"])
def test_the_docs_model_study_files_are_valid(page):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / page).read_text()
    blocks = [b.split("```")[0] for b in text.split("```toml\n")[1:]]
    assert blocks, page
    for b in blocks:
        st = load_text(b, page)
        assert st.model_kind is not None and st.parts()


def test_interrupted_model_study_resumes_with_the_finished_parts(tmp_path, monkeypatch):
    """A run that dies inside a part keeps the parts finished before it (stored atomically,
    verified) and leaves no half part; the next run reuses them and computes the rest."""
    from geardyn.study import model_parts

    text = ('[study]\nname = "cut"\nparts = ["lyapunov", "basins"]\n[model]\n'
            'kind = "one_sided_stop"\n[lyapunov]\nperiods = 50\ntransient = 10\n[basins]\n'
            'resolution = [4, 4]\ntransient = 20\n[output]\nformats = ["png"]\n')
    st = load_text(text)

    def killed(part, work, progress):
        (work / "half.bin").write_bytes(b"x")
        raise KeyboardInterrupt

    monkeypatch.setitem(model_parts.RUNNERS, "model_basins", killed)
    with pytest.raises(KeyboardInterrupt):
        run_study(st, tmp_path / "r", progress="quiet", report=build_report)
    assert (tmp_path / "r" / "parts" / "lyapunov" / "part.json").exists()
    assert not (tmp_path / "r" / "parts" / "basins").exists()
    monkeypatch.undo()
    res = run_study(st, tmp_path / "r", progress="quiet", report=build_report)
    # the basins part is resumable: its work directory (the killed runner's file in it) was
    # kept and resumed; what it finished with is only what it wrote and recorded
    assert [(o.name, o.status) for o in res.outcomes] == [("lyapunov", "reused"),
                                                          ("basins", "resumed")]
    meta = json.loads((tmp_path / "r" / "parts" / "basins" / "part.json").read_text())
    assert "half.bin" not in meta["files"] and "results.json" in meta["files"]


def _one_part_of_stop(name: str, **replace) -> str:
    """``STOP`` with only its ``[name]`` part (``replace``: text substitutions in it)."""
    head, *tables = STOP.split("\n[")
    keep = [t for t in tables if t.startswith((f"{name}]", "model]", "output]"))]
    text = "\n[".join([head.replace('name = "stop"', f'name = "stop"\nparts = ["{name}"]'),
                       *keep])
    for a, b in replace.items():
        text = text.replace(a, b)
    return text


def test_model_parts_resume_per_piece_with_identical_results(tmp_path, monkeypatch, stop_run):
    """A diagram, Lyapunov or basin part killed in the middle resumes at its first unfinished
    piece (per value and sweep) and gives the results of an uninterrupted run (issue 23: the
    parts of model studies restarted from zero)."""
    import importlib

    MP = importlib.import_module("geardyn.study.model_parts")  # the parts' own names
    MD = importlib.import_module("geardyn.diagram.model_diagram")  # the module, not the function

    whole, _ = stop_run
    two = {"values = [0.8]": "values = [0.8, 1.0]"}  # two basin slices: one before the kill
    run_study(load_text(_one_part_of_stop("basins", **two)), tmp_path / "whole",
              progress="quiet")

    def dying(fn, n_calls):
        calls = {"n": 0}

        def wrapped(*a, **k):
            calls["n"] += 1
            if calls["n"] > n_calls:
                raise KeyboardInterrupt
            return fn(*a, **k)
        return wrapped, calls

    # (part, module, function, calls before the kill, calls of a whole run): the diagram maps
    # the 4 grid runs together and each sweep alone at each of its 10 values
    for name, target, attr, n, total, ref in (
            ("diagram", MD, "strobe_flow", 15, 30, whole),
            ("lyapunov", MP, "lyapunov_flow", 1, 2, whole),
            ("basins", MP, "slice_basins", 1, 2, tmp_path / "whole")):
        st = load_text(_one_part_of_stop(name, **(two if name == "basins" else {})))
        out = tmp_path / name
        with monkeypatch.context() as mp:
            fn, calls = dying(getattr(target, attr), n)
            mp.setattr(target, attr, fn)
            with pytest.raises(KeyboardInterrupt):
                run_study(st, out, progress="quiet")
        with monkeypatch.context() as mp:  # only the unfinished pieces are computed now
            fn, calls = dying(getattr(target, attr), 10**6)
            mp.setattr(target, attr, fn)
            res = run_study(st, out, progress="quiet")
        assert [(o.name, o.status) for o in res.outcomes] == [(name, "resumed")]
        assert calls["n"] == total - n, (name, calls["n"])
        a = json.loads((out / "parts" / name / "results.json").read_text())
        b = json.loads((ref / "parts" / name / "results.json").read_text())
        assert a == b, name

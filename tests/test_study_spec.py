"""Study files: numbers with pi, defaults, the built-in profiles, parts and their hashes."""

from __future__ import annotations

import math

import pytest

from geardyn.study import load_profile, load_text, parse_number
from geardyn.study.runner import part_hash
from geardyn.study.spec import SCHEMA, SpecError, defaults


@pytest.mark.parametrize("text,value", [
    ("pi", math.pi), ("-pi", -math.pi), ("pi/2", math.pi / 2), ("3pi/4", 0.75 * math.pi),
    ("2*pi", 2 * math.pi), ("0.5 pi", 0.5 * math.pi), ("1e-3", 1e-3), ("-0.25", -0.25),
    ("π", math.pi), (0, 0.0), (1.5, 1.5), ("  pi / 4 ", math.pi / 4)])
def test_parse_number(text, value):
    assert parse_number(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text", ["", "p", "pipi", "2**pi", "nan", "inf", "1/0", "pi/0",
                                  "*pi", "1e999", True])
def test_parse_number_rejects(text):
    with pytest.raises(ValueError):
        parse_number(text)


def test_full_profile_is_the_default_study():
    full = load_profile("full").settings
    d = defaults()
    for t in SCHEMA:
        if t != "study":  # (frf also holds the param and range it resolves to)
            assert {k: v for k, v in full[t].items() if k in d[t]} == d[t], t


def test_profiles_cover_the_seed_study():
    for name in ("quick", "full"):
        st = load_profile(name)
        parts = [p.name for p in st.parts()]
        assert parts == ["continuation_b0.6", "continuation_b0.2", "figure1_b0.2",
                         "figure1_b0.6", "basins_A", "basins_B", "phi_comparison",
                         "bifurcation_set", "seed_vs_geometry"] + (
                             ["frf", "nvh"] if name == "full" else [])
        s = st.settings
        assert s["model"]["phi"] == math.pi
        assert s["basins"]["intervals"] == {"A": [0.56, 0.61, 0.65], "B": [1.2, 1.22, 1.24]}
        assert s["phi_comparison"]["phi"] == 0.0
        assert s["bifurcation_set"]["seeds"] == [0.2, 0.6, 0.95]
        assert s["bifurcation_set"]["sensitivity_b"] == 0.6
        assert s["seed_vs_geometry"]["torque_Nm"] == 17.0
    q, f = load_profile("quick").settings, load_profile("full").settings
    assert q["figure1"]["resolution"] < f["figure1"]["resolution"] == 1801
    assert q["basins"]["resolution"][0] < f["basins"]["resolution"][0] == 400
    assert q["seed_vs_geometry"]["rpm_points"] < f["seed_vs_geometry"]["rpm_points"] == 101


def test_part_hashes_follow_their_settings_only():
    base = load_text("[figure1]\nresolution = 20\n[continuation]\nmax_period = 2\n")
    other = load_text("[figure1]\nresolution = 21\n[continuation]\nmax_period = 2\n"
                      "[study]\nname = \"renamed\"\n")
    h1 = {p.name: part_hash(p, "E") for p in base.parts()}
    h2 = {p.name: part_hash(p, "E") for p in other.parts()}
    changed = {k for k in h1 if h1[k] != h2[k]}
    assert changed == {"figure1_b0.2", "figure1_b0.6"}
    h3 = {p.name: part_hash(p, "other engine") for p in base.parts()}
    assert all(h1[k] != h3[k] for k in h1)


def test_parts_switch_off():
    st = load_text("[study]\nparts = [\"continuation\"]\n[continuation]\nb = [0.3]\n")
    assert [p.name for p in st.parts()] == ["continuation_b0.3"]
    st = load_text("[basins]\nenabled = false\n[phi_comparison]\nenabled = false\n")
    assert not any(p.kind in ("basins", "phi_comparison") for p in st.parts())


def test_errors_name_file_key_and_rule():
    with pytest.raises(SpecError) as e:
        load_text("[basins]\nuncertainty_samples = 5\n", "my.toml")
    msg = str(e.value)
    assert msg.startswith("my.toml: [basins] uncertainty_samples") and "10 <=" in msg


def test_bifurcation_set_table_rules():
    with pytest.raises(SpecError) as e:
        load_text("[bifurcation_set]\nb_range = [0.5, 0.7]\nseeds = [0.6, 0.9]\n", "s.toml")
    assert "[bifurcation_set] seeds value 0.9" in str(e.value) and "b_range" in str(e.value)
    with pytest.raises(SpecError) as e:
        load_text("[bifurcation_set]\nseed = [0.6]\n", "s.toml")
    assert "did you mean 'seeds'" in str(e.value)
    with pytest.raises(SpecError) as e:
        load_text("[bifurcation_set]\nb_range = [0.7, 0.5]\n", "s.toml")
    assert "[bifurcation_set] b_range must be two numbers lo < hi" in str(e.value)
    st = load_text("[study]\nparts = [\"bifurcation_set\"]\n[bifurcation_set]\nseeds = [0.3]\n")
    [p] = st.parts()
    assert (p.name, p.kind, p.settings["seeds"]) == ("bifurcation_set", "bifurcation_set", [0.3])


def test_seed_vs_geometry_table_rules():
    with pytest.raises(SpecError) as e:
        load_text("[seed_vs_geometry]\nrecord = 16\nmax_period = 9\n", "s.toml")
    assert "[seed_vs_geometry] max_period = 9 needs record >= 2 * max_period = 18" in str(e.value)
    with pytest.raises(SpecError) as e:
        load_text("[seed_vs_geometry]\ngrade = 13\n", "s.toml")
    assert "[seed_vs_geometry] grade must be an integer ISO 1328-1 accuracy grade" in str(e.value)
    with pytest.raises(SpecError) as e:
        load_text("[seed_vs_geometry]\nrpm_point = 20\n", "s.toml")
    assert "did you mean 'rpm_points'" in str(e.value)
    # the part does not depend on [model] (the pair's own model)
    a = load_text("[study]\nparts = [\"seed_vs_geometry\"]\n").parts()
    b = load_text("[study]\nparts = [\"seed_vs_geometry\"]\n[model]\nchi = 0.2\n").parts()
    assert [p.settings for p in a] == [p.settings for p in b] and "model" not in a[0].settings

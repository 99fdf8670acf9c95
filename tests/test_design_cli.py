"""``geardyn design`` through click's CliRunner: outputs, danger zones, bad input."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from geardyn.cli.design import design

SMALL = ["--speed-points", "24", "--backlash-points", "2", "--transient", "150", "--record",
         "32", "--ics", "2", "--line-ics", "2", "--basin-resolution", "30", "--speed", "6000",
         "--scheduler", "serial", "--backlash", "8", "--backlash-range", "4", "12"]


def test_design_writes_maps_report_and_prints_zones(tmp_path):
    out = tmp_path / "d"
    res = CliRunner().invoke(design, SMALL + ["--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "danger zones at backlash 8 um (normal), torque 17 N m" in res.output
    assert " rpm  (band " in res.output
    for name in ("design_map", "danger_zones", "basin_robustness"):
        assert (out / f"{name}.png").stat().st_size > 1000
        assert (out / f"{name}.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
    for name in ("design_map.nc", "design_line.nc", "bifurcation_curves.nc",
                 "basin_robustness.nc", "design_report.md"):
        assert (out / name).exists()
    report = (out / "design_report.md").read_text()
    assert "## Design map and danger zones" in report and "| from [rpm] |" in report
    # a rerun resumes from the stores (nothing recomputed) and prints the same zones
    res2 = CliRunner().invoke(design, SMALL + ["--out", str(out), "--no-curves",
                                               "--no-basins"])
    assert res2.exit_code == 0
    zones = [ln for ln in res.output.splitlines() if " rpm  (band " in ln]
    assert zones == [ln for ln in res2.output.splitlines() if " rpm  (band " in ln]


@pytest.mark.parametrize("args, hint", [
    (["--helix-angle", "95"], "beta_deg = 95.0 violates the rule 0 <= beta_deg < 90"),
    (["--z1", "-3"], "z1 = -3 violates the rule"),
    (["--module", "0.003"], "did you pass metres?"),
    (["--backlash", "8e-6"], "metres or millimetres given?"),
    (["--backlash-range", "4e-6", "1.2e-5"], "metres or millimetres given?"),
    (["--torque", "17000"], "N mm given?"),
    (["--speed-range", "20", "200"], "rad/s or rev/s given?"),
    (["--zeta", "4"], "a fraction (0.04 for 4 %)"),
    (["--speed-range", "9000", "5000"], "lower end must be below"),
    (["--scheduler", "bogus"], "neither 'local', 'serial' nor an address"),
    (["--formats", "png,gif"], "unknown format 'gif'"),
    (["--speed-points", "1"], "Invalid value for '--speed-points'"),
    (["--grade", "5"], "enters the geometric model only"),
    (["--model", "geometric", "--grade", "13"], "grade"),
])
def test_bad_input_one_line_exit_2(tmp_path, args, hint):
    res = CliRunner().invoke(design, args + ["--out", str(tmp_path / "x")])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert "Traceback" not in res.output
    err = [ln for ln in lines if "error" in ln.lower()]
    assert err and hint in res.output
    if not args[0] == "--speed-points":  # click's own usage errors print a usage block
        assert len(lines) == 1 and lines[0].startswith("geardyn: error: ")


def test_contact_ratio_below_one_is_refused(tmp_path):
    res = CliRunner().invoke(design, ["--z1", "20", "--z2", "40", "--helix-angle", "55",
                                      "--out", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert res.output.startswith("geardyn: error: HelicalPair: transverse contact ratio")
    assert "violates the rule eps_alpha >= 1" in res.output


def test_design_with_the_geometric_model_equals_the_api(tmp_path):
    """``--model geometric --harmonics 3 --grade 5``: the map and the danger zones of the
    stiffness and TE from the geometry, the same as ``design_map(model="geometric", ...)``."""
    import json

    import numpy as np
    import xarray as xr

    from geardyn.gears import HelicalPair, OperatingPoint
    from geardyn.gears import design as D
    from geardyn.gears.te import Deviations

    args = ["--speed-points", "6", "--speed-range", "5000", "8000", "--backlash-points", "2",
            "--transient", "100", "--record", "16", "--ics", "1", "--line-ics", "1",
            "--scheduler", "serial", "--backlash", "8", "--backlash-range", "6", "10",
            "--no-curves", "--no-basins", "--model", "geometric", "--harmonics", "3",
            "--grade", "5", "--json", "--out", str(tmp_path / "g")]
    res = CliRunner().invoke(design, args)
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["model"] == "geometric" and data["harmonics"] == 3 and data["grade"] == 5
    line = xr.load_dataset(tmp_path / "g" / "design_line.nc")
    assert line.attrs["model"] == "geometric"
    pair = HelicalPair.seed_table2()
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=8.0, te_amplitude_um=1.5,
                        zeta=0.04, bc_um=10.0)
    ref = D.design_map(pair, op, rpm=np.linspace(5000, 8000, 6), backlash_um=[8.0], ics=1,
                       scheduler="serial", transient=100, record=16, max_period=8,
                       lle_periods=300, model="geometric",
                       geometry={"order": 3,
                                 "deviations": Deviations.from_grade(pair, 5, lead=False)})
    np.testing.assert_array_equal(line["label"].values, ref["label"].values)
    assert [z["rpm_lo"] for z in data["danger_zones"]] == \
        [z.rpm_lo for z in D.danger_zones(ref)]
    # the report says what was run (issue 22): the geometric model, its grade and harmonics,
    # the loaded stiffness; not the unused TE amplitude, not "We, chi" for the harmonics
    report = (tmp_path / "g" / "design_report.md").read_text()
    assert "stiffness and transmission error from the geometry" in report
    assert "grade-5 pitch and profile deviations" in report and "3 harmonics" in report
    assert "transmission-error amplitude 1.5 um" not in report
    assert "We = " not in report and "chi = " not in report
    assert "chi_j = " in report and "We_j = " in report
    ratio = ref.attrs["stiffness_ratio"]
    assert 0.2 < ratio < 0.5 and f"({ratio:.3f} of the ISO 6336-1 value" in report

"""``geardyn frf``: harmonic-balance frequency response from the command line, and its figure."""

from __future__ import annotations

import json

import pytest

from geardyn.cli.main import run
from support.cli import check_usage_error

NLVIB = ["--model", "one_sided_stop", "--set", "damping=0.03,stop_stiffness=10,gap=1,amplitude=0.1"]


def test_frf_json_reports_folds_and_shooting_checks(capsys):
    code = run(["frf", *NLVIB, "--from", "1.0", "--to", "1.4", "--harmonics", "8", "--check",
                "3", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0, data
    assert data["end_reason"].startswith("reached stop")
    folds = sorted(sp["value"] for sp in data["special_points"] if sp["kind"] in ("SN", "GR-SN"))
    assert len(folds) == 2 and abs(folds[0] - 1.0464) < 1e-3 and abs(folds[1] - 1.3399) < 2e-3
    assert len(data["checks"]) == 3 and all(c["converged"] for c in data["checks"])
    assert max(c["state_error"] for c in data["checks"]) < 0.05


def test_frf_writes_branch_table_and_figure(tmp_path, capsys):
    out = tmp_path / "frf"
    code = run(["frf", *NLVIB, "--from", "0.9", "--to", "1.1", "--harmonics", "5", "--check",
                "0", "--sweep", "3", "--out", str(out)])
    assert code == 0, capsys.readouterr()
    for name in ("frf.png", "frf.svg", "frf.csv", "frf_branch.zarr"):
        assert (out / name).exists(), name
    header = (out / "frf.csv").read_text().splitlines()[0]
    assert "x0_max" in header and "estimate" in header


@pytest.mark.parametrize("argv, needle", [
    (["--harmonics", "0"], "harmonics"),
    (["--model", "impact_pair", "--set", "restitution=0.8"], "resets"),
    (["--to", "-1"], "Omega"),
    (["--from", "0"], "Omega"),
])
def test_frf_bad_input_is_one_line(capsys, argv, needle):
    base = {"--from": "0.8", "--to": "1.0", "--harmonics": "5"}
    args = list(NLVIB) if "--model" not in argv else []
    for k, v in base.items():
        if k not in argv:
            args += [k, v]
    check_usage_error(capsys, ["frf", *args, *argv], needle)


def test_plot_frc_draws_stability_and_overlays():
    import matplotlib.pyplot as plt

    from geardyn.hb.frc import frc, sweep
    from geardyn.models import OneSidedStop
    from geardyn.plots.frc import plot_frc

    m = OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1.0, amplitude=0.1,
                     Omega=1.0)
    br = frc(m, 1.4, H=5)
    sw = sweep(m, [1.0, 1.2], transient=50)
    ax = plot_frc(br, sweep=sw, measure="max")
    styles = {ln.get_linestyle() for ln in ax.lines}
    assert "-" in styles and "--" in styles          # stable and unstable parts
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "sweep up" in labels and "sweep down" in labels
    ax2 = plot_frc(br, measure="harmonic", harmonic=3)
    assert "harmonic 3" in ax2.get_ylabel()
    plt.close("all")

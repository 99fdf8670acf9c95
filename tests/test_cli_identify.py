"""``geardyn identify``: parameters from measured jump speeds, on the command line or in a
CSV file."""

from __future__ import annotations

import json

import pytest

from geardyn.cli.main import run
from support.cli import check_usage_error

RANGE = ["--omega-range", "0.45,0.8"]
GUESS = ["--b", "0.57", "--chi", "0.115"]
FAST = ["--intervals", "linear", "--no-rematch", "--rel-sigma", "0.01", *RANGE]

#: bad arguments: (argv, words the error line must hold); also checked by test_cli_startup
BAD_ARGS = [
    (["identify", *GUESS], ["--up, --down or --csv"]),
    (["identify", "--up", "0.6,abc"], ["--up"]),
    (["identify", "--up", "0.6", "--params", "b,speed"], ["--params", "speed", "chi"]),
    (["identify", "--up", "0.6", "--params", "Omega"], ["--params", "Omega"]),
    (["identify", "--up", "0.9", *RANGE], ["0.9", "outside --omega-range"]),
    (["identify", "--up", "0.6", "--sigma", "-1"], ["--sigma", "> 0"]),
    (["identify", "--up", "0.6", "--sigma", "0.01", "--rel-sigma", "0.01"],
     ["--sigma or --rel-sigma"]),
    (["identify", "--up", "0.6", "--omega-range", "0.8,0.4"], ["--omega-range", "lo < hi"]),
    (["identify", "--csv", "/nonexistent/jumps.csv"], ["--csv", "jumps.csv"]),
]


@pytest.fixture(scope="module")
def true_jumps():
    """The jumps of the seed model (b = 0.6, chi = 0.1) from an independent continuation: up
    sweeps jump at SN1 and SN3, down sweeps at SN4 (tests/test_identify.py)."""
    import geardyn

    m = geardyn.GearModel.seed_study(Omega=0.45)
    br = geardyn.continuation(m, "Omega", [m.b + m.Wm / m.cos_beta, 0.0], 0.8)
    sn = {sp.name: sp.value for sp in br.special_points}
    return {"up": [sn["SN1"], sn["SN3"]], "down": [sn["SN4"]]}


def test_jumps_from_a_csv_recover_the_parameters(capsys, tmp_path, true_jumps):
    f = tmp_path / "jumps.csv"
    f.write_text("direction,speed,sweep\n" + "".join(
        f"{d},{v!r},{k}\n" for d, vs in true_jumps.items() for k, v in enumerate(vs)))
    code = run(["identify", *GUESS, "--csv", str(f), *FAST, "--out", str(tmp_path / "o"),
                "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    d = json.loads(cap.out)
    r = d["result"]
    assert r["status"] == "ok" and r["identifiable"]
    assert r["estimate"]["b"] == pytest.approx(0.6, abs=1e-5)
    assert r["estimate"]["chi"] == pytest.approx(0.1, abs=1e-5)
    assert [m["event"] for m in r["matches"]] == ["SN1", "SN3", "SN4"]
    assert r["initial"] == {"b": 0.57, "chi": 0.115}
    saved = json.loads((tmp_path / "o" / "identification.json").read_text())
    assert saved["result"]["estimate"] == r["estimate"]


def test_jumps_on_the_command_line_text(capsys, true_jumps):
    up = ",".join(repr(v) for v in true_jumps["up"])
    code = run(["identify", *GUESS, "--up", up, "--down", repr(true_jumps["down"][0]), *FAST])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert cap.out.startswith("identification of b, chi from 3 jumps")
    assert "identification: ok" in cap.out and "SN4" in cap.out


@pytest.mark.parametrize("argv,needles", BAD_ARGS, ids=[" ".join(a) for a, _ in BAD_ARGS])
def test_bad_arguments(capsys, argv, needles):
    check_usage_error(capsys, argv, *needles)


def test_bad_csv_rows(capsys, tmp_path):
    f = tmp_path / "j.csv"
    f.write_text("direction,speed\nup,0.6\nsideways,0.7\n")
    check_usage_error(capsys, ["identify", "--csv", str(f)], "line 3", "'sideways'")
    f.write_text("dir,omega\nup,0.6\n")
    check_usage_error(capsys, ["identify", "--csv", str(f)], "'direction' and 'speed'")

"""Bad input: every case is one line ``geardyn: error: ...`` on stderr, exit code 2, no
traceback (in process through ``geardyn.cli.main.run``, and through the real entry point)."""

from __future__ import annotations

import subprocess

import pytest

from geardyn.cli.main import run
from support.cli import check_usage_error
from support.studies import EMPTY, TINY, env, geardyn_cmd, write

_check = check_usage_error


FLAG_CASES = [
    (["orbit", "--bb", "1"], ["--bb", "did you mean", "--b"]),
    (["orbit", "--phi", "pie"], ["--phi", "multiple of pi"]),
    (["orbit", "--phi", "pi/0"], ["division by zero"]),
    (["orbit", "--b", "-1"], ["b >= 0"]),
    (["orbit", "--omega", "0"], ["Omega > 0"]),
    (["orbit", "--chi", "1.5"], ["0 <= chi < 1"]),
    (["orbit", "--beta", "95"], ["beta_deg < 90"]),
    (["orbit", "--zeta", "nan"], ["--zeta"]),
    (["orbit", "--guess", "1,2,3"], ["--guess", "2 comma-separated"]),
    (["orbit", "--guess", "abc,1"], ["--guess"]),
    (["orbit", "--period", "0"], ["--period"]),
    (["orbit", "--period", "two"], ["--period", "not a valid integer"]),
    (["continue", "--b", "0.6"], ["--to"]),
    (["continue", "--omega", "0.2", "--to", "0.2"], ["equals the start value"]),
    (["continue", "--omega", "0.2", "--to", "2", "--step", "0.1", "--max-step", "0.01"],
     ["--step", "--max-step"]),
    (["continue", "--param", "speed", "--to", "1"], ["--param", "speed"]),
    (["diagram", "--from", "1", "--to", "0.5"], ["greater than --from"]),
    (["diagram", "--from", "0.5", "--to", "1", "--grid", "0x3"], ["--grid"]),
    (["diagram", "--from", "0.5", "--to", "1", "--record", "8", "--max-period", "8"],
     ["--record >= 16"]),
    (["basins", "--window=1,0,0,1"], ["y1min < y1max"]),
    (["basins", "--resolution", "2"], ["--resolution"]),
    (["basins", "--method", "monte-carlo"], ["--method"]),
    (["simulate", "--samples", "4"], ["--samples"]),
    (["lyapunov", "--periods", "-5"], ["--periods"]),
    (["orbitt"], ["no such command", "orbit"]),
    # the flag is named, not the API argument (``stop = -1.0``)
    (["continue", "--to", "-1"], ["--to", "Omega > 0"]),
    (["diagram", "--from", "-1", "--to", "1"], ["--from", "Omega > 0"]),
    # stiffnesses are not negative
    (["orbit", "--model", "two_clearance", "--set", "k2=-1"], ["k2 >= 0"]),
    (["orbit", "--model", "two_clearance", "--set", "k12=-0.5"], ["k12 >= 0"]),
    (["orbit", "--model", "one_sided_stop", "--set", "stiffness=-1"], ["stiffness >= 0"]),
    (["reproduce", "--profile", "medium"], ["--profile", "medium"]),
]


@pytest.mark.parametrize("argv,needles", FLAG_CASES, ids=[" ".join(c[0]) for c in FLAG_CASES])
def test_bad_flags(capsys, argv, needles):
    _check(capsys, argv, *needles)


STUDY_CASES = [
    ("[figure1\nb = [0.2]\n", ["invalid TOML", "line 1"]),
    ("x = \n", ["invalid TOML"]),
    ("[figur1]\nb = [0.2]\n", ["unknown table 'figur1'", "did you mean 'figure1'"]),
    ("[figure1]\nresoluton = 100\n", ["[figure1]", "resoluton", "did you mean 'resolution'"]),
    ("[basins]\nmanifold = true\n", ["did you mean 'manifolds'"]),
    ("[model]\nomega = 1.2\n", ["[model] omega", "omega_range"]),
    ("[model]\nb = 0.6\n", ["[model] b", "set by each part"]),
    ("[figure1]\nresolution = \"100\"\n", ["[figure1] resolution", "integer", "string"]),
    ("[figure1]\nresolution = 1\n", ["[figure1] resolution", "2 <= resolution"]),
    ("[figure1]\nresolution = 12.5\n", ["[figure1] resolution", "float"]),
    ("[figure1]\nb = [0.2, 0.2]\n", ["[figure1] b", "repeated"]),
    ("[figure1]\nb = 0.2\n", ["[figure1] b", "a list"]),
    ("[figure1]\nomega_range = [2.0, 0.2]\n", ["omega_range", "lo < hi"]),
    ("[figure1]\nrecord = 10\n", ["max_period = 64", "record >= 2 * max_period"]),
    ("[figure1]\nenabled = \"yes\"\n", ["[figure1] enabled", "true or false"]),
    ("[model]\nchi = 1.0\n", ["[model] chi", "0 <= chi < 1"]),
    ("[model]\nzeta = -0.1\n", ["[model] zeta", ">= 0"]),
    ("[model]\nphi = \"tau\"\n", ["[model] phi", "multiple of pi"]),
    ("[model]\nphi = true\n", ["[model] phi", "boolean"]),
    ("[basins]\nwindow = [[1.0, -1.0], [-2.0, 2.0]]\n", ["[basins] window", "min < max"]),
    ("[basins]\nmethod = \"cell\"\n", ["[basins] method", "scm, recurrence"]),
    ("[basins.intervals]\nA = [0.65, 0.61]\n", ["interval 'A'", "increasing"]),
    ("[basins]\nresolution = [4000000, 10]\n", ["[basins] resolution", "4..4000"]),
    ("[output]\nformats = [\"svg\"]\n", ["[output] formats", "contains png"]),
    ("[output]\nformats = [\"png\", \"jpg\"]\n", ["[output] formats", "jpg"]),
    ("[study]\nparts = [\"figure\"]\n", ["[study] parts", "did you mean 'figure1'"]),
    ("[study]\nparts = [\"basins\"]\n[figure1]\nb = [0.2]\n",
     ["[figure1] is given but [study] parts does not list it"]),
    ("[phi_comparison]\nphi = \"pi\"\n", ["[phi_comparison] phi", "must differ"]),
    ("[continuation]\nstep = 0.2\nmax_step = 0.1\n", ["[continuation] step", "max_step"]),
    ("figure1 = 3\n", ["figure1 must be a table"]),
    # an empty file does not silently run the whole seed study
    ("", ["the study file is empty", "geardyn reproduce"]),
    ("# nothing but a comment\n\n", ["the study file is empty"]),
    ("[study]\nname = \"../../etc\"\n", ["[study] name", "not starting with '.'"]),
]


@pytest.mark.parametrize("text,needles", STUDY_CASES, ids=[c[0][:40] for c in STUDY_CASES])
def test_bad_study_files(capsys, tmp_path, text, needles):
    f = write(tmp_path / "bad.toml", text)
    line = _check(capsys, ["study", str(f), "--out", str(tmp_path / "run")], *needles)
    assert str(f) in line  # the file is named
    assert not (tmp_path / "run").exists()  # nothing was written


def test_study_file_missing_directory_and_binary(capsys, tmp_path):
    _check(capsys, ["study", str(tmp_path / "none.toml")], "no such study file")
    _check(capsys, ["study", str(tmp_path)], "is a directory")
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00[study]")
    _check(capsys, ["study", str(f)], "not UTF-8")


def test_unwritable_and_misused_output_dirs(capsys, tmp_path):
    afile = write(tmp_path / "afile", "x")
    study = write(tmp_path / "empty.toml", EMPTY)
    _check(capsys, ["orbit", "--omega", "0.61", "--out", str(afile)], "is a file")
    _check(capsys, ["orbit", "--omega", "0.61", "--out", str(afile / "sub")], "cannot write")
    _check(capsys, ["study", str(study), "--out", str(afile)], "is a file")
    _check(capsys, ["study", str(study), "--out", "/proc/geardyn-test/run"], "cannot write")
    busy = tmp_path / "busy"
    busy.mkdir()
    write(busy / "notes.txt", "mine")
    _check(capsys, ["study", str(study), "--out", str(busy)], "not a geardyn run directory")
    assert sorted(p.name for p in busy.iterdir()) == ["notes.txt"]  # left as it was
    _check(capsys, ["report", str(tmp_path / "nothing")], "no such run directory")
    _check(capsys, ["report", str(busy)], "no run.json")


def test_existing_run_dir_with_other_settings(capsys, tmp_path):
    out = tmp_path / "run"
    empty = write(tmp_path / "empty.toml", EMPTY)
    assert run(["study", str(empty), "--out", str(out), "--progress", "quiet"]) == 0
    capsys.readouterr()
    other = write(tmp_path / "other.toml", TINY)
    _check(capsys, ["study", str(other), "--out", str(out)], "holds a run of other settings",
           "new: basins_A, bifurcation_set, continuation_b0.6", "--update")
    # the refused run left the directory as it was
    assert not (out / "parts").exists()


def test_run_dir_in_use_by_another_process(capsys, tmp_path):
    import fcntl

    out = tmp_path / "run"
    out.mkdir()
    empty = write(tmp_path / "empty.toml", EMPTY)
    with open(out / ".geardyn.lock", "a+b") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        _check(capsys, ["study", str(empty), "--out", str(out)], "another geardyn process")
    assert run(["study", str(empty), "--out", str(out), "--progress", "quiet"]) == 0


def test_report_refuses_a_run_dir_being_written(capsys, tmp_path):
    import fcntl

    out = tmp_path / "run"
    empty = write(tmp_path / "empty.toml", EMPTY)
    assert run(["study", str(empty), "--out", str(out), "--progress", "quiet"]) == 0
    capsys.readouterr()
    with open(out / ".geardyn.lock", "a+b") as fh:  # a study writing the directory
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        _check(capsys, ["report", str(out)], "is writing", "when it has finished")
    assert run(["report", str(out)]) == 0


def test_real_entry_point_one_line(tmp_path):
    """Through ``python -m geardyn.cli.main``: the same one-line contract, exit code 2."""
    bad = write(tmp_path / "bad.toml", "[figure1]\nresoluton = 100\n")
    for argv in (["orbit", "--phi", "pie"], ["study", str(bad)], ["frobnicate"]):
        p = subprocess.run([*geardyn_cmd(), *argv], capture_output=True, text=True, env=env(),
                           timeout=120)
        assert p.returncode == 2, (argv, p.stderr)
        assert p.stderr.count("\n") == 1 and p.stderr.startswith("geardyn: error: "), p.stderr
        assert "Traceback" not in p.stderr


# -- issue 11: resources, cryptic messages, output directories --------------------------------
RESOURCE_CASES = [
    (["orbit", "--omega", "3e-6"], ["Omega = 3e-06", "steps per period", "max_memory",
                                    "--max-memory"]),
    (["orbit", "--omega", "1e-5"], ["Omega = 1e-05", "max_memory"]),
    (["diagram", "--from", "1e-6", "--to", "2", "--n", "3"], ["Omega = 1e-06", "max_memory"]),
    (["diagram", "--from", "0.2", "--to", "2", "--n", "100000", "--record", "10000"],
     ["the bifurcation diagram", "record = 10000", "max_memory"]),
    (["continue", "--omega", "0.2", "--to", "1e-300"], ["Omega = 1e-300", "max_memory"]),
    (["simulate", "--periods", "10000", "--samples", "8192", "--transient", "0"],
     ["10000 periods x 8192 samples", "max_memory"]),
    (["lyapunov", "--periods", "1000000", "--max-work", "1e6"], ["max_work = 1000000"]),
    (["orbit", "--omega", "0.05", "--max-memory", "100k"], ["max_memory = 100 KiB"]),
    (["orbit", "--max-memory", "lots"], ["--max-memory", "lots"]),
    (["orbit", "--max-work", "-3"], ["--max-work"]),
    (["orbit", "--omega", "1e308"], ["Omega = 1e+308", "too large"]),
    (["orbit", "--tol", "nan"], ["--tol", "nan"]),
    (["continue", "--omega", "0.2", "--to", "1", "--step", "nan"], ["--step", "nan"]),
    (["orbit", "--out", ""], ["--out", "empty"]),
    (["diagram", "--from", "0.5", "--to", "1", "--out", ""], ["--out", "empty"]),
]


@pytest.mark.parametrize("argv,needles", RESOURCE_CASES,
                         ids=[" ".join(c[0]) for c in RESOURCE_CASES])
def test_resources_and_clear_messages(capsys, tmp_path, monkeypatch, argv, needles):
    monkeypatch.chdir(tmp_path)  # an --out "" must not write into the working directory
    _check(capsys, argv, *needles)
    assert list(tmp_path.iterdir()) == []


def test_design_map_size_is_refused(capsys, tmp_path):
    _check(capsys, ["design", "--speed-points", "100000", "--backlash-points", "100000",
                    "--scheduler", "serial", "--out", str(tmp_path / "d")],
           "design map", "above the limit max_")


def test_raised_limit_lets_the_run_through(capsys):
    assert run(["orbit", "--omega", "0.05", "--max-memory", "64M", "--json"]) in (0, 1)


def test_diagram_into_a_locked_directory(capsys, tmp_path):
    """A second ``diagram --out`` into a directory in use fails cleanly, naming the lock."""
    import fcntl

    out = tmp_path / "d"
    out.mkdir()
    with open(out / ".geardyn.lock", "a+b") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        _check(capsys, ["diagram", "--from", "0.5", "--to", "1", "--n", "2", "--grid", "1",
                        "--out", str(out)], "another geardyn process", ".geardyn.lock")
    assert sorted(p.name for p in out.iterdir()) == [".geardyn.lock"]


COMPLEX_CASES = [
    (["orbit", "--guess", "1+2j,0"], ["--guess"]),
    (["orbit", "--omega", "1j"], ["--omega"]),
    (["diagram", "--from", "0.5j", "--to", "1"], ["--from"]),
]


@pytest.mark.parametrize("argv,needles", COMPLEX_CASES, ids=[" ".join(c[0]) for c in COMPLEX_CASES])
def test_complex_input_is_an_error_cli(capsys, argv, needles):
    _check(capsys, argv, *needles)


def test_complex_input_is_an_error_api():
    """A complex array is a TypeError naming the argument, not a ComplexWarning and a silently
    dropped imaginary part."""
    import warnings

    import numpy as np

    import geardyn
    from geardyn.continuation import continuation

    model = geardyn.GearModel.seed_study(Omega=0.61)
    z = np.array([0.8 + 0.0j, 0.0])
    calls = [
        ("y0", lambda: geardyn.strobe(model, z)),
        ("guess", lambda: geardyn.shoot(model, z)),
        ("y0", lambda: geardyn.simulate(model, z)),
        ("y0", lambda: geardyn.lyapunov(model, z, periods=10, transient=0)),
        ("values", lambda: geardyn.bifurcation_diagram(model, "Omega", np.array([0.6 + 0j, 0.7]),
                                                       transient=1, record=16, max_period=8)),
        ("start", lambda: continuation(model, "Omega", z, 0.7)),
    ]
    for name, call in calls:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(TypeError, match=f"{name} must be real, got complex"):
                call()

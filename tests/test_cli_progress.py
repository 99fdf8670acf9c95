"""Progress of ``continue``, ``diagram``, ``basins`` and ``simulate`` on stderr: shown when
forced (``--progress`` or ``GEARDYN_PROGRESS``), off by default when stderr is not a terminal or
with ``--json``, and never on stdout (the JSON document stays valid)."""

from __future__ import annotations

import io
import json

import pytest

from geardyn.cli.main import run
from geardyn.cli.progress import CommandProgress, resolve_mode

TINY = {
    "continue": ["continue", "--omega", "0.2", "--to", "0.4", "--max-period", "2"],
    "diagram": ["diagram", "--from", "1.0", "--to", "1.1", "--n", "3", "--grid", "1",
                "--transient", "20", "--record", "8", "--lle-periods", "10"],
    "basins": ["basins", "--omega", "0.61", "--resolution", "8", "--no-manifolds"],
    "simulate": ["simulate", "--omega", "0.61", "--transient", "2", "--periods", "1",
                 "--samples", "16", "--section", "4"],
}


def _run(capsys, argv):
    code = run(argv)
    cap = capsys.readouterr()
    assert code in (0, 1), cap.err
    return cap.out, cap.err


@pytest.mark.parametrize("cmd", list(TINY))
def test_forced_progress_goes_to_stderr_and_json_stays_valid(capsys, cmd):
    out, err = _run(capsys, [*TINY[cmd], "--progress", "plain", "--json"])
    json.loads(out)
    lines = [ln for ln in err.splitlines() if ln.startswith(f"geardyn {cmd}: ")]
    assert any(ln.endswith("...") for ln in lines), err  # a stage started
    assert any(": done in " in ln for ln in lines), err  # and ended
    assert f"geardyn {cmd}:" not in out


@pytest.mark.parametrize("cmd", list(TINY))
def test_progress_is_off_when_not_a_terminal_or_with_json(capsys, cmd):
    for extra in ([], ["--json"]):
        out, err = _run(capsys, [*TINY[cmd], *extra])
        assert f"geardyn {cmd}: " not in err, err
    json.loads(out)


def test_environment_variable_forces_progress(capsys, monkeypatch):
    monkeypatch.setenv("GEARDYN_PROGRESS", "plain")
    out, err = _run(capsys, [*TINY["simulate"], "--json"])
    json.loads(out)
    assert "geardyn simulate: " in err
    monkeypatch.setenv("GEARDYN_PROGRESS", "quiet")
    _, err = _run(capsys, [*TINY["simulate"], "--json"])
    assert "geardyn simulate: " not in err


def test_forced_bars_keep_stdout_clean(capsys):
    out, err = _run(capsys, [*TINY["diagram"], "--progress", "bar", "--json"])
    json.loads(out)
    assert "1/1" in err  # the rich bar's final state: one chunk of one


def test_the_diagram_bar_advances_per_chunk(capsys):
    out, err = _run(capsys, ["diagram", "--from", "1.0", "--to", "1.1", "--n", "130", "--grid",
                             "1", "--sweeps", "none", "--transient", "5", "--record", "8",
                             "--lle-periods", "5", "--progress", "plain"])
    assert [ln for ln in err.splitlines() if ln.endswith((": 1/3", ": 2/3", ": 3/3"))], err


class _TTY(io.StringIO):
    def isatty(self):
        return True


def test_auto_mode_means_bars_on_a_terminal_without_json():
    assert resolve_mode("auto", False, _TTY()) == "bar"
    assert resolve_mode("auto", True, _TTY()) == "quiet"
    assert resolve_mode("auto", False, io.StringIO()) == "quiet"
    assert resolve_mode("plain", True, io.StringIO()) == "plain"
    with pytest.raises(ValueError, match="'loud' is not one of"):
        resolve_mode("loud", False)


def test_bar_mode_draws_on_a_terminal_stream():
    tty = _TTY()
    with CommandProgress("x", "auto", False, tty) as pg, pg.stage("work", total=4) as st:
        for k in range(4):
            st.update(k + 1)
    assert "work" in tty.getvalue() and "4/4" in tty.getvalue()

"""``geardyn plane`` refuses a plane above the limits from its arguments, before the numerics
load (issue 23: a 9 x 10^6-point plane refused in under a second through the CLI).

The CLI's check (``cli.sweeps.check_plane_budget``) reads the engine's sizes without importing
the engine; these tests pin those sizes to the engine's modules and its estimates to the API's
own whole-plane check (``geardyn.diagram.plane.check_plane``), whose refusal names the same
memory and work."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from geardyn.cli import sweeps as S
from support.studies import env
from test_cli_startup import HEAVY

HUGE = ["plane", "--x-from", "0.2", "--x-to", "2", "--nx", "3000", "--y-from", "0.1", "--y-to",
        "1", "--ny", "3000"]

_PROBE = """
import contextlib, io, json, sys
from geardyn.cli.main import run
err = io.StringIO()
with contextlib.redirect_stderr(err):
    code = run(json.loads(sys.argv[1]))
loaded = sorted({{m.split(".")[0] for m in sys.modules}} & set({heavy!r}))
print(json.dumps([code, loaded, err.getvalue()]))
"""


def _probe(argv):
    res = subprocess.run([sys.executable, "-c", _PROBE.format(heavy=HEAVY), json.dumps(argv)],
                         capture_output=True, text=True, env=env(), timeout=120)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def test_the_sizes_are_the_engines():
    from geardyn import limits
    from geardyn.diagram import settings

    assert (S.RECORD_BYTES, S.RUN_BYTES) == (settings.RECORD_BYTES, settings.RUN_BYTES)
    assert (S.MAX_STEP, S.MIN_STEPS) == (limits.MAX_STEP, limits.MIN_STEPS)


def test_a_huge_plane_is_refused_before_the_numerics_load():
    code, loaded, err = _probe(HUGE)
    assert code == 2 and not loaded, (loaded, err)
    assert err.count("\n") == 1 and "9000000 points" in err
    assert "212 GiB" in err and "max_memory = 2 GiB" in err and "--max-memory" in err


def test_a_long_plane_is_refused_for_its_work_before_the_numerics_load():
    code, loaded, err = _probe([*HUGE[:6], "300", *HUGE[7:12], "300", "--out", "/nonexistent/x",
                                "--max-work", "1e9"])
    assert code == 2 and not loaded, (loaded, err)
    assert "grid steps of work" in err and "max_work" in err


def _numbers(text):
    """The memory and work figures a refusal names."""
    return re.findall(r"about ([0-9.e+]+ ?[A-Za-z]*)", text)


@pytest.mark.parametrize("gear, x_param, y_param, nx, ny, runs", [
    (True, "Omega", "b", 400, 300, 11), (True, "b", "Omega", 50, 700, 3),
    (False, "Omega", "gap", 300, 200, 2), (False, "gap", "Omega", 100, 90, 1)])
@pytest.mark.parametrize("limit", ["memory", "work"])
def test_the_estimates_are_the_apis(gear, x_param, y_param, nx, ny, runs, limit):
    """The same plane refused by the CLI's check and by the API's names the same figures."""
    from geardyn import limits
    from geardyn.diagram.plane import check_plane
    from geardyn.models import model_class
    from geardyn.models.gear import GearModel

    model = GearModel.seed_study(b=0.6, Omega=1.2) if gear else \
        model_class("one_sided_stop")()
    span = {"Omega": (0.3, 2.0), "b": (0.1, 1.0), "gap": (0.2, 0.9)}
    xv, yv = np.linspace(*span[x_param], nx), np.linspace(*span[y_param], ny)
    args = (model, x_param, xv, y_param, yv, runs, 300, 64, 500)
    tight = {"max_memory": 2**20, "max_work": None} if limit == "memory" else \
        {"max_memory": np.inf, "max_work": 1e6}
    with limits.override(**tight):
        with pytest.raises(ValueError) as cli_err:
            S.check_plane_budget(*args, in_memory=True)
        with pytest.raises(ValueError) as api_err:
            check_plane(model, x_param, nx, xv, y_param, yv, runs, 300, 64, 500, True)
    assert _numbers(str(cli_err.value)) == _numbers(str(api_err.value))
    assert limit in str(cli_err.value)
    with limits.override(max_memory=np.inf, max_work=np.inf):
        S.check_plane_budget(*args, in_memory=True)  # within the limits: no refusal

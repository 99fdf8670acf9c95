"""The command line answers ``--help`` and argument errors without loading the numerics
(numba, scipy, xarray, matplotlib, dask): ``import geardyn`` is lazy (PEP 562) and every
command checks its arguments before it imports what computes.  Checked by the modules a fresh
interpreter has loaded, which does not depend on the machine's speed."""

from __future__ import annotations

import json
import subprocess
import sys

from support.studies import env
from test_cli_csv import BAD_ARGS as CSV_BAD
from test_cli_curves import BAD_ARGS as CURVES_BAD
from test_cli_diagram_grid import BAD_ARGS as DIAGRAM_BAD
from test_cli_errors import FLAG_CASES
from test_cli_identify import BAD_ARGS as IDENTIFY_BAD
from test_cli_models_list import BAD_ARGS as MODELS_BAD
from test_cli_plane import BAD_ARGS as PLANE_BAD
from test_cli_plot import BAD_ARGS as PLOT_BAD
from test_cli_runup import BAD_ARGS as RUNUP_BAD

HEAVY = ("numba", "scipy", "xarray", "matplotlib", "dask", "distributed", "zarr", "h5py",
         "pandas")

EXTRA_CASES = [
    ["--help"],
    ["orbit", "--help"],
    ["diagram", "--help"],
    ["orbit", "--guess", "1"],
    ["continue", "--to", "-1"],
    ["diagram", "--from", "2", "--to", "1"],
    ["diagram", "--model", "impact_pair", "--from", "2", "--to", "1"],
    ["diagram", "--from", "-1", "--to", "1"],
    ["report", "/nonexistent/run"],
    ["orbit", "--model", "nope"],
    ["basins", "--model", "impact_pair", "--set", "nope=1"],
    ["models", "--help"],
]

_PROBE = """
import contextlib, io, json, sys
from geardyn.cli.main import run
heavy = {heavy!r}
out = []
for argv in json.loads(sys.argv[1]):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = run(argv)
    loaded = sorted({{m.split(".")[0] for m in sys.modules}} & set(heavy))
    out.append([argv, code, loaded, err.getvalue()])
    if loaded:
        break
print(json.dumps(out))
"""


def test_help_and_argument_errors_load_no_numerics():
    cases = EXTRA_CASES + [argv for argv, _ in FLAG_CASES]
    cases += [argv for argv, _ in MODELS_BAD + PLANE_BAD + CURVES_BAD + RUNUP_BAD
                                    + IDENTIFY_BAD + DIAGRAM_BAD
                                    + CSV_BAD + PLOT_BAD]
    res = subprocess.run([sys.executable, "-c", _PROBE.format(heavy=HEAVY), json.dumps(cases)],
                         capture_output=True, text=True, env=env(), timeout=120)
    assert res.returncode == 0, res.stderr
    for argv, code, loaded, err in json.loads(res.stdout):
        assert code in (0, 2), (argv, code, err)
        assert not loaded, f"geardyn {' '.join(argv)} imported {loaded} before answering: {err}"


def test_import_geardyn_loads_no_numerics():
    code = (f"import sys, geardyn; heavy = {HEAVY!r}; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & set(heavy)))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env(), timeout=60)
    assert res.stdout.strip() == "[]", res.stdout + res.stderr


def test_lazy_names_resolve_and_shadowed_functions_stay_functions():
    code = ("import geardyn, geardyn.identify, geardyn.lyapunov, geardyn.basins; "
            "assert callable(geardyn.identify) and not hasattr(geardyn.identify, '__path__'); "
            "assert geardyn.identify.__name__ == 'identify'; "
            "assert geardyn.lyapunov.__name__ == 'lyapunov'; "
            "assert callable(geardyn.basins) and callable(geardyn.continuation); "
            "missing = [n for n in geardyn.__all__ if getattr(geardyn, n, None) is None]; "
            "assert not missing, missing; "
            "assert set(geardyn.__all__) <= set(dir(geardyn)); print('ok')")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env(), timeout=300)
    assert res.stdout.strip() == "ok", res.stdout + res.stderr

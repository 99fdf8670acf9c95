"""Continuation API: bad input, end reasons, storage, restart, tables, plots, the study."""

import csv
import importlib.util
import time

import numpy as np
import pytest

import geardyn
from geardyn.continuation import (
    Branch,
    ContinuationOptions,
    LinearForcedProblem,
    continuation,
    format_table,
    load_branch,
    save_table,
)


@pytest.fixture(scope="module")
def model():
    return geardyn.GearModel.seed_study(Omega=0.61)


@pytest.fixture(scope="module")
def orbit(model):
    return geardyn.shoot(model, [0.8, 0.0])


@pytest.fixture(scope="module")
def short_branch(model, orbit):
    return continuation(model, "Omega", orbit, 0.70)


# -- bad input ---------------------------------------------------------------------------------
def test_unknown_parameter(model, orbit):
    with pytest.raises(ValueError, match="unknown parameter name 'omega'"):
        continuation(model, "omega", orbit, 0.7)
    with pytest.raises(TypeError, match="param must be"):
        continuation(model, 3, [0.8, 0.0], 0.7)


def test_non_converged_start(model):
    bad = geardyn.shoot(model, [0.8, 0.0], max_iter=1)
    assert not bad.converged
    with pytest.raises(ValueError, match="not converged"):
        continuation(model, "Omega", bad, 0.7)
    from geardyn.continuation import GearProblem
    from geardyn.continuation.algorithm import continue_problem

    with pytest.raises(ValueError, match="not a converged 1-periodic orbit"):
        continue_problem(GearProblem(model, "Omega"), np.array([40.0, 40.0]), 0.7,
                         max_corrector_iter=1)


def test_stop_in_wrong_direction(model, orbit):
    with pytest.raises(ValueError, match="wrong direction"):
        continuation(model, "Omega", orbit, 0.5, direction=1)
    with pytest.raises(ValueError, match="equals the start value"):
        continuation(model, "Omega", orbit, 0.61)
    with pytest.raises(ValueError, match="not an admissible Omega"):
        continuation(model, "Omega", orbit, -1.0)
    with pytest.raises(ValueError, match="direction must be"):
        continuation(model, "Omega", orbit, 0.7, direction=2)


@pytest.mark.parametrize("field,value", [("step", 0.0), ("step", -0.01), ("min_step", 0.0),
                                         ("max_step", -1.0), ("tol", 0.0)])
def test_non_positive_steps(model, orbit, field, value):
    with pytest.raises(ValueError, match=f"{field} must be finite and > 0"):
        continuation(model, "Omega", orbit, 0.7, **{field: value})


def test_other_bad_options(model, orbit):
    with pytest.raises(ValueError, match="min_step"):
        ContinuationOptions(min_step=0.1, max_step=0.01, step=0.05)
    with pytest.raises(TypeError, match="unknown ContinuationOptions field"):
        continuation(model, "Omega", orbit, 0.7, stepsize=0.1)
    with pytest.raises(ValueError, match="unknown kind"):
        ContinuationOptions(detect=("XX",))
    with pytest.raises(TypeError, match="max_points must be an integer"):
        ContinuationOptions(max_points=2.5)


def test_bad_model_and_start(model, orbit):
    with pytest.raises(TypeError, match=r"PiecewiseLinearModel \(GearModel or any other "
                                        r"model\) or a MapProblem"):
        continuation("model", "Omega", orbit, 0.7)
    with pytest.raises(TypeError, match="start must be"):
        continuation(model, "Omega", "orbit", 0.7)
    with pytest.raises(ValueError, match="start state must be 2 finite"):
        continuation(model, "Omega", [1.0, 2.0, 3.0], 0.7)
    with pytest.raises(ValueError, match="differs from model"):
        continuation(model.replace(Wm=0.2), "Omega", orbit, 0.7)
    with pytest.raises(ValueError, match="contradicts"):
        continuation(model, "Omega", orbit, 0.7, period=2)


def test_switching_needs_pd(short_branch):
    sn = short_branch.special("SN")[0]
    from geardyn.continuation import switch_at_pd

    with pytest.raises(ValueError, match="needs a PD special point"):
        switch_at_pd(short_branch.problem, sn, 0.8)


# -- ends with a reason, keeps the points ----------------------------------------------------
def test_max_points_end(model, orbit):
    br = continuation(model, "Omega", orbit, 0.70, max_points=5)
    assert len(br) == 5 and br.end_reason.startswith("max_points")


def test_step_below_minimum_end(model, orbit):
    # steps that are far too large for the tangent-angle limit, and no room to shrink
    br = continuation(model, "Omega", orbit, 2.0, step=0.5, min_step=0.5, max_step=0.5,
                      max_angle=1e-4)
    assert br.end_reason.startswith("step below min_step")
    assert len(br) >= 1 and br.param[0] == pytest.approx(0.61)


def test_reaches_bound_on_fold_back(short_branch):
    # from the 1-0-0 orbit at 0.61 up: grazing (GR1), fold (SN1 at 0.689) and back down to
    # the start value, where the branch ends exactly on the lower bound
    assert [s.kind for s in short_branch.special_points] == ["GR", "SN"]
    assert short_branch.end_reason.startswith("reached the bound")
    assert short_branch.param[-1] == pytest.approx(0.61, abs=1e-14)
    assert short_branch.label[0] == "1-0-0" and short_branch.label[-1] == "U1-1-0"


# -- storage, restart ---------------------------------------------------------------------------
def test_save_load_roundtrip(short_branch, tmp_path):
    path = short_branch.save(tmp_path / "b.zarr")
    br = load_branch(path)
    for k in Branch._ARRAYS:
        a, b = getattr(short_branch, k), getattr(br, k)
        if a.dtype == object:
            assert list(a) == list(b)
        else:
            assert np.array_equal(a, b, equal_nan=True), k
    assert br.end_reason == short_branch.end_reason
    assert [s.name for s in br.special_points] == [s.name for s in short_branch.special_points]
    for s0, s1 in zip(short_branch.special_points, br.special_points, strict=True):
        assert s0.value == s1.value and s0.kind == s1.kind
        assert np.allclose(s1.orbit.multipliers, s0.multipliers, atol=1e-9)
    with pytest.raises(ValueError, match="must end with"):
        short_branch.save(tmp_path / "b.txt")


def test_netcdf_roundtrip_or_clear_error(short_branch, tmp_path):
    if importlib.util.find_spec("h5py") is None:
        with pytest.raises(ImportError, match="zarr"):
            short_branch.save(tmp_path / "b.nc")
    else:
        br = load_branch(short_branch.save(tmp_path / "b.nc"))
        assert np.array_equal(br.param, short_branch.param)


def test_restart_from_point(short_branch):
    k = len(short_branch) // 2
    br = geardyn.continuation.restart(short_branch, k, 0.70)
    assert br.param[0] == pytest.approx(short_branch.param[k], abs=1e-14)
    assert br.end_reason == short_branch.end_reason
    # the same special points as the original beyond point k
    later = [s for s in short_branch.special_points if s.index >= k]
    assert [s.kind for s in br.special_points] == [s.kind for s in later]
    for a, b in zip(later, br.special_points, strict=True):
        assert abs(a.value - b.value) < 1e-8
    # the point API works through the public front end as well
    br2 = continuation(short_branch.problem.model, "Omega", short_branch.point(k), 0.70)
    assert len(br2) > 1


# -- tables and plots -----------------------------------------------------------------------
def test_table_formats(short_branch, tmp_path):
    rows = short_branch.table()
    assert len(rows) == len(short_branch.special_points)
    text = format_table(rows, "markdown")
    assert text.startswith("| branch | name | kind")
    p = save_table([short_branch], tmp_path / "t.csv")
    with open(p) as fh:
        read = list(csv.DictReader(fh))
    assert [r["name"] for r in read] == [s.name for s in short_branch.special_points]
    assert float(read[0]["value"]) == short_branch.special_points[0].value
    save_table(short_branch, tmp_path / "t.md")
    with pytest.raises(ValueError, match="table format"):
        format_table(rows, "xml")


def test_plot_writes_png(short_branch, tmp_path):
    from geardyn.plots.branch import plot_branches

    path = tmp_path / "fig.png"
    plot_branches([short_branch], path, title="test")
    assert path.stat().st_size > 10_000
    ax = short_branch.plot(measure="amplitude")
    texts = {t.get_text() for t in ax.texts}
    assert {s.name for s in short_branch.special_points} <= texts
    assert any(t.startswith("1-") or t.startswith("U1-") for t in texts)
    styles = {ln.get_linestyle() for ln in ax.lines}
    assert {"-", "--"} <= styles


def test_linear_problem_validation():
    with pytest.raises(ValueError, match="unknown parameter name"):
        LinearForcedProblem(param="b")
    with pytest.raises(ValueError, match="differs from the problem"):
        continuation(LinearForcedProblem(), "omega", [0.0, 0.0], 1.0)


def test_study_writes_files(tmp_path):
    from geardyn.continuation.study import run_continuation_study

    t0 = time.perf_counter()
    res = run_continuation_study(geardyn.GearModel.seed_study(), tmp_path, b_values=(0.6,),
                                 omega_range=(1.0, 1.3), max_period=2, verbose=False)
    wall = time.perf_counter() - t0
    files = res.files[0.6]
    assert any(f.endswith(".png") for f in files) and any(f.endswith(".csv") for f in files)
    branches = res.branches[0.6]
    assert branches[0].n == 1 and any(b.n == 2 for b in branches[1:])
    # the recorded time is the b = 0.6 computation's: positive and within the call's wall time
    assert set(res.seconds) == {0.6}
    assert 0.0 < res.seconds[0.6] <= wall
    reloaded = load_branch([f for f in files if f.endswith(".zarr")][0])
    assert len(reloaded) == len(branches[0])

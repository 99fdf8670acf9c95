"""Resources are estimated before they are spent: every entry point refuses work or memory above
``geardyn.limits`` with a ValueError naming the value and the limit, and the limits can be raised.

Memory refusals are checked with tracemalloc: the refusal must come before the allocation (the
peak stays tiny although the request is for gigabytes)."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest

import geardyn
from geardyn import limits
from geardyn.stroboscopic import propagators

SMALL_PEAK = 50 * 2**20  # bytes: far below any refused request


def _refused(fn, *needles, peak=SMALL_PEAK):
    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as info:
            fn()
        _, top = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    msg = str(info.value)
    for n in needles:
        assert n in msg, (n, msg)
    assert top < peak, f"allocated {top / 2**20:.0f} MiB before refusing: {msg}"
    return msg


# -- the settings object ----------------------------------------------------------------------
def test_defaults_env_and_override(monkeypatch):
    assert limits.settings.max_memory == limits.DEFAULT_MAX_MEMORY
    assert limits.settings.max_work == limits.DEFAULT_MAX_WORK
    with limits.override(max_memory="3G", max_work=1e6):
        assert limits.settings.max_memory == 3 * 2**30
        assert limits.settings.max_work == 1e6
    assert limits.settings.max_memory == limits.DEFAULT_MAX_MEMORY
    monkeypatch.setenv("GEARDYN_MAX_MEMORY", "512M")
    monkeypatch.setenv("GEARDYN_MAX_WORK", "2e9")
    assert limits.current().max_memory == 512 * 2**20
    assert limits.current().max_work == 2e9


@pytest.mark.parametrize("kw, needle", [
    ({"max_memory": "lots"}, "max_memory"),
    ({"max_memory": -1}, "max_memory"),
    ({"max_work": float("nan")}, "max_work"),
    ({"max_work": 0}, "max_work"),
    ({"max_work": True}, "max_work"),
])
def test_bad_limits(kw, needle):
    with pytest.raises((ValueError, TypeError), match=needle):
        with limits.override(**kw):
            pass


def test_bad_environment_value_is_named(monkeypatch):
    monkeypatch.setenv("GEARDYN_MAX_MEMORY", "huge")
    with pytest.raises(ValueError, match="GEARDYN_MAX_MEMORY"):
        limits.current()


def test_parse_size():
    assert limits.parse_size("8G") == 8 * 2**30
    assert limits.parse_size("1.5 GiB") == int(1.5 * 2**30)
    assert limits.parse_size("100k") == 100 * 2**10
    assert limits.parse_size(12345) == 12345
    assert limits.parse_size("inf") == float("inf")


# -- steps per period: the propagator tables ---------------------------------------------------
@pytest.mark.parametrize("omega", [3e-6, 1e-5])
def test_low_frequency_propagators_are_refused_before_allocation(omega):
    model = geardyn.GearModel.seed_study(Omega=omega)
    msg = _refused(lambda: propagators.__wrapped__(model), "Omega", "steps per period",
                   "max_memory")
    assert f"{omega:g}" in msg


def test_raising_the_memory_limit_is_honoured():
    model = geardyn.GearModel.seed_study(Omega=0.05)  # 503 steps per period, ~1 MB of tables
    with limits.override(max_memory="200k"):
        _refused(lambda: propagators.__wrapped__(model), "max_memory = 200 KiB")
    assert propagators.__wrapped__(model).n_steps >= 500


def test_orbit_at_very_low_frequency_is_refused():
    model = geardyn.GearModel.seed_study(Omega=3e-6)
    _refused(lambda: geardyn.shoot(model, [1.0, 0.0]), "max_memory")


def test_huge_omega_is_a_clear_error():
    model = geardyn.GearModel.seed_study(Omega=1e308)
    with pytest.raises(ValueError, match=r"Omega = 1e\+308.*overflows"):
        geardyn.shoot(model, [1.0, 0.0])


# -- work -------------------------------------------------------------------------------------
def test_strobe_forever_is_refused():
    model = geardyn.GearModel.seed_study(Omega=1.2)
    msg = _refused(lambda: geardyn.strobe(model, [1.0, 0.0], periods=10**12), "periods",
                   "max_work")
    assert "1000000000000" in msg


def test_periods_beyond_int64_is_a_value_error():
    model = geardyn.GearModel.seed_study(Omega=1.2)
    with limits.override(max_work=float("inf")):
        with pytest.raises(ValueError, match="periods"):
            geardyn.strobe(model, [1.0, 0.0], periods=2**63)


def test_strobe_batch_work_counts_states():
    model = geardyn.GearModel.seed_study(Omega=1.2)
    y0 = np.zeros((1000, 2))
    with limits.override(max_work=1e6):
        geardyn.strobe(model, y0[:10], periods=100)  # 10 x 100 x 21 steps: fine
        _refused(lambda: geardyn.strobe(model, y0, periods=100), "1000 states", "max_work")


def test_strobe_record_memory_is_checked():
    model = geardyn.GearModel.seed_study(Omega=1.2)
    y0 = np.zeros((100_000, 2))
    with limits.override(max_work=float("inf")):
        _refused(lambda: geardyn.strobe(model, y0, periods=10**6, record=10**6), "record",
                 "max_memory")


def test_lyapunov_work_is_checked():
    model = geardyn.GearModel.seed_study(Omega=1.2)
    with limits.override(max_work=1e5):
        _refused(lambda: geardyn.lyapunov(model, [1.0, 0.0], periods=10_000), "max_work")


def test_simulate_dense_output_is_checked():
    model = geardyn.GearModel.seed_study(Omega=1.2)
    _refused(lambda: geardyn.simulate(model, [1.0, 0.0], periods=10_000,
                                      samples_per_period=8192), "samples", "max_memory")


# -- sweeps ------------------------------------------------------------------------------------
def test_diagram_memory_is_refused_before_anything_is_written(tmp_path):
    model = geardyn.GearModel.seed_study()
    store = tmp_path / "store.zarr"
    _refused(lambda: geardyn.bifurcation_diagram(
        model, "Omega", np.linspace(0.2, 2.0, 100_000), record=10_000, max_period=8,
        store=store), "record", "max_memory")
    assert not store.exists()


def test_diagram_low_frequency_is_refused():
    model = geardyn.GearModel.seed_study()
    _refused(lambda: geardyn.bifurcation_diagram(model, "Omega", np.linspace(1e-6, 2.0, 5),
                                                 transient=10, record=16, max_period=8),
             "Omega", "max_memory")


def test_continuation_towards_zero_frequency_is_refused():
    from geardyn.continuation import continuation

    start = geardyn.GearModel.seed_study(Omega=0.2)
    y = [start.b + start.Wm / start.cos_beta, 0.0]
    _refused(lambda: continuation(start, "Omega", y, 1e-300), "Omega", "max_memory")


def test_design_map_size_is_refused():
    from geardyn.gears import HelicalPair, OperatingPoint
    from geardyn.gears.design import design_map

    pair = HelicalPair.seed_table2()
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=8.0,
                        te_amplitude_um=1.5, zeta=0.04, bc_um=10.0)
    _refused(lambda: design_map(pair, op, rpm=np.linspace(2000, 19000, 100_000),
                                backlash_um=np.linspace(4, 12, 100_000), scheduler="serial"),
             "design map", "above the limit max_")


def test_study_omega_range_is_checked_when_the_file_is_read():
    from geardyn.study import load_text
    from geardyn.study.spec import SpecError

    with pytest.raises(SpecError) as info:
        load_text("[figure1]\nb = [0.6]\nomega_range = [1e-6, 2.0]\n")
    msg = str(info.value)
    assert "[figure1] omega_range" in msg and "Omega = 1e-06" in msg and "max_memory" in msg
    load_text("[figure1]\nb = [0.6]\nomega_range = [0.2, 2.0]\n")


def test_basin_grid_memory_is_checked_against_the_user_limit():
    """A basin grid above max_memory is refused before anything is allocated; raising the limit
    lets the same grid through the check."""
    from geardyn.basins import check_resolution

    with limits.override(max_memory="64 MiB"), pytest.raises(ValueError, match="max_memory"):
        check_resolution((1000, 1000))
    with limits.override(max_memory="1 GiB"):
        assert check_resolution((1000, 1000)) == (1000, 1000)


def test_whole_parameter_plane_is_checked_before_any_row():
    """A plane of many cheap rows: each row passes the per-row checks, the whole does not (a
    3000 x 3000 plane grew to 24 GB before it was refused per row)."""
    model = geardyn.GearModel.seed_study()
    x, y = np.linspace(0.2, 2.0, 3000), np.linspace(0.1, 1.0, 3000)
    _refused(lambda: geardyn.parameter_plane(model, "Omega", x, "b", y),
             "parameter plane", "3000 x 3000", "max_memory")
    with limits.override(max_memory=100 * 2**20):
        _refused(lambda: geardyn.parameter_plane(model, "Omega", x[:400], "b", y[:300]),
                 "parameter plane", "300 x 400", "max_memory = 100 MiB")
    with limits.override(max_memory=math.inf, max_work=1e9):
        # the work of every row counts, at each row's Omega when Omega runs along y
        _refused(lambda: geardyn.parameter_plane(model, "b", y[:100], "Omega", x[:100]),
                 "parameter plane", "100 x 100", "max_work")


def test_whole_model_plane_is_checked_before_any_row():
    from geardyn.models import TwoClearance

    x, y = np.linspace(0.2, 2.0, 3000), np.linspace(0.1, 1.0, 3000)
    _refused(lambda: geardyn.parameter_plane(TwoClearance(), "Omega", x, "b1", y),
             "parameter plane", "3000 x 3000", "max_memory")
    with pytest.raises(TypeError, match="record must be an integer"):
        geardyn.parameter_plane(TwoClearance(), "Omega", x, "b1", y, record="64")

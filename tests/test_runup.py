"""Run-up / run-down transients (geardyn.runup): a slow ramp converges to the steady-state up and
down sweeps in the seed's hysteresis interval A (Omega 0.567-0.689, b = 0.6) and jumps at the
saddle-nodes, a fast ramp passes the jump region without jumping, the excitation phase is the
integral of the instantaneous frequency, and bad ramps are refused."""

import math

import numpy as np
import pytest

import geardyn
from geardyn.continuation import GearProblem
from geardyn.diagram.model_diagram import model_diagram
from geardyn.runup import SpeedRamp, run_up

SEED = geardyn.GearModel.seed_study(Omega=0.6)


@pytest.fixture(scope="module")
def folds():
    """SN1 (end of the upper branch, up-sweep jump) and SN4 (down-sweep jump) of interval A."""
    m = SEED.replace(Omega=0.2)
    br = geardyn.continuation(GearProblem(m, "Omega"), None, list(m.static_equilibrium), 0.75)
    sp = {s.name: s.value for s in br.special_points}
    assert 0.68 < sp["SN1"] < 0.70 and 0.56 < sp["SN4"] < 0.57
    return sp["SN1"], sp["SN4"]


@pytest.fixture(scope="module")
def sweeps():
    vals = np.round(np.arange(0.58, 0.6801, 0.02), 4)
    ds = model_diagram(SEED, "Omega", vals, sweep_start=SEED.static_equilibrium, transient=300,
                       record=8)
    return vals, ds.poincare.values[:, 0, -1, :], ds.poincare.values[:, 1, -1, :]


def _error(ramp_result, vals, steady):
    k = [int(np.argmin(np.abs(ramp_result.Omega - v))) for v in vals]
    return np.abs(ramp_result.states[k] - steady).max()


def test_slow_ramp_converges_to_the_steady_sweeps_in_interval_A(sweeps, folds):
    vals, up, down = sweeps
    sn1, sn4 = folds
    errs, jumps_up, jumps_down = [], [], []
    for rate in (1e-4, 2.5e-5):
        ru = run_up(SEED, SpeedRamp(0.55, 0.72, rate))
        rd = run_up(SEED, SpeedRamp(0.70, 0.54, -rate))
        assert ru.status == rd.status == 0
        errs.append(max(_error(ru, vals, up), _error(rd, vals, down)))
        # the jumps: up-ramp leaves the upper branch (section y1 ~ 0.58) for y1 ~ 1.09 past SN1,
        # the down-ramp leaves y1 ~ 0.72 for the back-flank branch (y1 < 0) past SN4
        jumps_up.append(ru.Omega[np.argmax((ru.states[1:, 0] > 0.83) & (ru.Omega > 0.6))])
        jumps_down.append(rd.Omega[np.argmax((rd.states[1:, 0] < 0.0) & (rd.Omega < 0.66))])
    # the lag behind the steady state is O(rate): four times slower, four times closer
    assert errs[1] < 0.5 * errs[0] and errs[1] < 2e-3, errs
    for ju, jd in zip(jumps_up, jumps_down, strict=True):
        assert sn1 < ju < sn1 + 0.015 and sn4 - 0.015 < jd < sn4, (ju, jd)
    assert abs(jumps_up[1] - sn1) < abs(jumps_up[0] - sn1)
    assert abs(jumps_down[1] - sn4) < abs(jumps_down[0] - sn4)


def test_fast_ramp_passes_the_jump_region_without_jumping(folds):
    sn1, sn4 = folds
    slow = run_up(SEED, SpeedRamp(0.66, 0.52, -1e-4))
    fast = run_up(SEED, SpeedRamp(0.66, 0.52, -1e-3))
    past = lambda r: r.Omega < sn4 - 0.02  # noqa: E731
    assert np.all(slow.states[1:, 0][past(slow)] < 0.0)  # the slow run-down has jumped
    assert np.all(fast.states[1:, 0] > 0.3)  # the fast one stays on the upper branch
    slow_up = run_up(SEED, SpeedRamp(0.62, 0.74, 1e-4))
    fast_up = run_up(SEED, SpeedRamp(0.62, 0.74, 1e-3))
    window = lambda r: (r.Omega > sn1 + 0.01) & (r.Omega < sn1 + 0.025)  # noqa: E731
    assert np.all(slow_up.states[1:, 0][window(slow_up)] > 0.83)
    assert np.all(fast_up.states[1:, 0][window(fast_up)] < 0.83)


def test_phase_is_the_integral_of_the_instantaneous_frequency():
    ramp = SpeedRamp(0.5, 0.9, 2e-3)
    tau, omega = ramp.schedule()
    T = 2 * math.pi / omega
    np.testing.assert_allclose(np.diff(tau), T[:-1], rtol=1e-13)
    # each period advances int Omega(tau) dtau by exactly 2 pi
    w0 = ramp.Omega_start + ramp.rate * tau
    np.testing.assert_allclose(w0 * T + ramp.rate * T ** 2 / 2, 2 * math.pi, rtol=1e-13)
    assert tau[-1] < ramp.duration <= tau[-1] + T[-1]


def test_outputs_of_a_run_up():
    r = run_up(SEED, SpeedRamp(0.6, 0.7, 5e-4))
    assert r.status == 0 and len(r) == len(r.x_max) == len(r.states) - 1
    assert np.all(r.x_max >= r.x_min)
    np.testing.assert_allclose(r.deflection_factor,
                               (r.x_max - SEED.b) * SEED.cos_beta / SEED.Wm)
    # an entry into drive-flank contact follows every separation of a periodic contact loss
    assert np.all(np.abs(r.impacts - r.separations) <= 1)
    ds = r.to_dataset()
    assert ds.sizes["period"] == len(r) and "deflection_factor" in ds
    assert not hasattr(r, "dynamic_factor")  # Response.Kv is the dynamic factor (issue 22)


def test_ramp_from_rpm():
    pair = geardyn.gears.HelicalPair.seed_table2()
    sc = geardyn.gears.Scaling(pair, 200.0, 10.0)
    ramp = SpeedRamp.from_rpm(sc, 8000.0, 9000.0, 500.0)
    assert ramp.Omega_start == pytest.approx(float(sc.omega_of_rpm(8000.0)))
    # 1000 rpm at 500 rpm/s take 2 s, i.e. 2 omega_n in tau
    assert ramp.duration == pytest.approx(2.0 * sc.omega_n)


def test_ramp_rate_in_rpm_per_s():
    """Issue 22: the docs' "slow" rate 1e-4 in rpm/s, against the hand conversion rate omega_n^2
    60 / (2 pi z1) with the docs' omega_n of Table 2 (31704.9 rad/s at full load)."""
    pair = geardyn.gears.HelicalPair.seed_table2()
    full = geardyn.gears.Scaling(pair, 150.0, 10.0)
    ramp = SpeedRamp(0.55, 0.75, 1e-4)
    assert ramp.rpm_per_s(full) == pytest.approx(1e-4 * 31704.9 ** 2 * 60 / (2 * math.pi * 25),
                                                 rel=1e-5)
    assert ramp.rpm_per_s(full) == pytest.approx(38396.0, abs=5.0)
    light = geardyn.gears.Scaling(pair, 17.0, 10.0)
    assert ramp.rpm_per_s(light) == pytest.approx(23540.0, abs=20.0)
    back = SpeedRamp.from_rpm(light, 5000.0, 6000.0, ramp.rpm_per_s(light))
    assert back.rate == pytest.approx(ramp.rate, rel=1e-13)
    assert SpeedRamp.from_rpm(light, 6000.0, 5000.0, -1000.0).rpm_per_s(light) == \
        pytest.approx(-1000.0, rel=1e-13)


@pytest.mark.parametrize("args, match", [
    ((0.5, 0.7, -1e-3), "reverses the ramp's direction"),
    ((0.7, 0.5, 1e-3), "reverses the ramp's direction"),
    ((0.5, 0.7, 0.0), "rate != 0"),
    ((0.5, 0.5, 1e-3), "must change the speed"),
    ((-0.5, 0.7, 1e-3), "Omega_start > 0"),
    ((0.5, 0.7, 1e-12), "excitation periods"),
])
def test_bad_ramps_are_refused(args, match):
    with pytest.raises(ValueError, match=match):
        SpeedRamp(*args).schedule()
    with pytest.raises(TypeError, match="ramp must be a geardyn.SpeedRamp"):
        run_up(SEED, (0.5, 0.7, 1e-3))


def test_run_up_of_the_lateral_torsional_pair_counts_bearing_impacts():
    from geardyn.models import LateralTorsionalGear

    m = LateralTorsionalGear(Omega=0.5, c1=0.05, c2=0.05)
    orbit = geardyn.shoot(m, geardyn.flow.strobe_flow(m, m.static_equilibrium, 200).y)
    assert orbit.label == "1-1-0-1-1-1-1"
    r = run_up(m, SpeedRamp(0.5, 0.52, 1e-3), orbit.y0)
    assert r.status == 0 and len(r) == 2 and r.states.shape == (3, 6)
    # the label events of the six surfaces: drive-flank contact and both bearings' two walls,
    # as on the steady orbit the ramp starts from
    assert r.crossings.shape == (2, 6, 2) and list(r.impacts) == [5, 5]
    assert list(r.separations) == [5, 5]
    assert r.deflection_factor is not None and np.all(r.deflection_factor > 1.0)


def test_a_model_without_a_surface_on_its_first_coordinate_is_refused():
    from dataclasses import dataclass

    from geardyn.models import LinearField, PiecewiseLinearModel, Surface

    @dataclass(frozen=True)
    class VelocityStop(PiecewiseLinearModel):
        Omega: float = 1.0
        dimension = 2
        state_names = ("y", "v")

        def surfaces(self):
            return [Surface((0.0, 1.0), 0.5, "v = 0.5")]

        def field(self, signs):
            return LinearField(A=[np.array([[0.0, 1.0], [-1.0, -0.1]])],
                               g=[None, np.array([0.0, 0.3])])

    with pytest.raises(ValueError, match="switching surface on the first coordinate"):
        run_up(VelocityStop(), SpeedRamp(0.5, 0.7, 1e-2))


def test_a_ramp_shorter_than_one_period_is_refused():
    """SpeedRamp(0.5, 1.5, 50) lasts 0.003 periods: run_up returned one period at Omega = 12.79
    with status ok (issue 23 defect 3)."""
    from geardyn import SpeedRamp, run_up
    from geardyn.models import ImpactPair

    with pytest.raises(ValueError, match=r"lasts 0.00318 excitation periods, less than one"):
        run_up(ImpactPair(force=0.0), SpeedRamp(0.5, 1.5, 50.0))

"""Engineering outputs against closed forms (permanent contact) and the map's own statistics."""

import math

import numpy as np
import pytest

from geardyn import GearModel, strobe
from geardyn.gears import (
    HelicalPair,
    OperatingPoint,
    response,
    run_up_down,
    simulate,
    speed_sweep,
    static_state,
    sweep_models,
)

PAIR = HelicalPair.seed_table2()


def linear_amplitude(m: GearModel) -> float:
    """Steady amplitude of ``u'' + 2 zeta c u' + c u = We Omega^2 cos(Omega tau + phi)``."""
    c = m.cos_beta
    return m.We * m.Omega**2 / math.hypot(c - m.Omega**2, 2 * m.zeta * c * m.Omega)


@pytest.mark.parametrize("omega", [0.6, 0.95, 1.6])
def test_permanent_contact_against_closed_form(omega):
    m = GearModel.seed_study(zeta=0.05, Wm=0.6, We=0.05, chi=0.0, b=0.3, Omega=omega)
    c = m.cos_beta
    amp = linear_amplitude(m)
    assert amp < m.Wm / c  # never separates
    r = response(simulate(m, transient=300, periods=8, n_steps=512))
    assert r.status == 0 and r.period == 1
    assert r.y_mean == pytest.approx(m.b + m.Wm / c, rel=1e-9)
    assert 0.5 * (r.y_max - r.y_min) == pytest.approx(amp, rel=1e-9)  # exact turning points
    assert r.y_rms == pytest.approx(amp / math.sqrt(2), rel=1e-6)
    assert r.separation_fraction == 0.0 and r.back_contact_fraction == 0.0
    assert r.contact_fraction == 1.0
    assert r.impacts_per_cycle == 0.0 and r.back_impacts_per_cycle == 0.0
    assert r.force_static == pytest.approx(m.Wm / c)
    kv_el = 1 + amp * c / m.Wm
    kv = 1 + amp * c * math.sqrt(1 + (2 * m.zeta * m.Omega) ** 2) / m.Wm
    assert r.Kv_elastic == pytest.approx(kv_el, rel=1e-4)
    assert r.Kv == pytest.approx(kv, rel=1e-4)
    assert r.Kv_elastic <= kv_el + 1e-12 and r.Kv <= kv + 1e-12  # grid maxima from below


def test_physical_outputs_permanent_contact():
    """x = bc y, Fd = Km kappa f + Cm x', x_mean = B / 2 + F_model / Km in micrometres; the DTE
    without the backlash offset; forces in newtons are the normal mesh force."""
    op = OperatingPoint(torque_Nm=150.0, speed_rpm=6000.0, backlash_um=40.0,
                        te_amplitude_um=1.0, zeta=0.05, bc_um=1.0)
    sc = op.scaling(PAIR)
    m = op.to_model(PAIR, chi=0.0)
    r = response(simulate(m, transient=300, periods=8, n_steps=512), sc)
    cb = math.cos(math.radians(21.0))
    f_static = 150.0 / (PAIR.db1 / 2000) / cb**2  # seed load, mesh force Km f at rest
    jbt = 40.0 / math.cos(PAIR.beta_b_rad)
    assert sc.F_model == pytest.approx(f_static, rel=1e-13)
    assert r.model_force_static_N == pytest.approx(f_static, rel=1e-12)
    assert r.displacement_mean_um == pytest.approx(jbt / 2 + f_static / sc.Km * 1e6, rel=1e-9)
    assert r.dte_mean_um == pytest.approx(f_static / sc.Km * 1e6, rel=1e-9)
    amp = linear_amplitude(m)
    assert r.dte_pp_um == pytest.approx(2 * amp * 1.0, rel=1e-9)
    assert r.model_force_max_N == pytest.approx(r.Kv * f_static, rel=1e-12)
    # hand calculation, ISO 6336-1: F_t = 2000 T1 / d1, F_bn = F_t / (cos alpha_n cos beta)
    d1 = 25 * 3.0 / math.cos(math.radians(21.0))  # 80.33587 mm
    f_bn = 2000.0 * 150.0 / d1 / (math.cos(math.radians(20.0)) * math.cos(math.radians(21.0)))
    assert f_bn == pytest.approx(4256.71, abs=0.01)
    assert r.model_force_static_N / f_bn == pytest.approx(1.080, abs=5e-4)  # seed: 8.0 % high
    assert r.force_static_N == pytest.approx(f_bn, rel=1e-12)
    assert r.force_max_N == pytest.approx(r.Kv * f_bn, rel=1e-12)
    assert r.impact_velocity_max_m_s == 0.0
    with pytest.raises(ValueError, match="need a Scaling"):
        _ = response(simulate(m, transient=1, periods=1)).dte_mean_um


def test_impacts_and_separation_match_the_map():
    m = GearModel.seed_study(Omega=0.61)
    y0 = np.array([0.3, -0.9])  # on the 1-1-1 attractor of interval A
    traj = simulate(m, y0, transient=300, periods=10, n_steps=256)
    r = response(traj)
    ref = strobe(m, traj.y[0], 10)
    assert r.impacts_per_cycle == pytest.approx(ref.p / 10)
    assert r.back_impacts_per_cycle == pytest.approx(ref.q / 10)
    assert r.impacts_per_cycle == 1.0 and r.back_impacts_per_cycle == 1.0
    assert r.period == 1
    assert r.y_max == pytest.approx(ref.y1_max, rel=1e-12)
    assert r.y_min == pytest.approx(ref.y1_min, rel=1e-12)
    # exact region times against the sampled fraction
    y1 = traj.y[:-1, 0]
    assert r.separation_fraction == pytest.approx(np.mean(np.abs(y1) <= m.b), abs=2 / 256)
    assert r.back_contact_fraction == pytest.approx(np.mean(y1 < -m.b), abs=2 / 256)
    assert r.separation_fraction + r.back_contact_fraction + r.contact_fraction == (
        pytest.approx(1.0, abs=1e-14))
    # impact velocities are the crossing velocities in the log, positive into contact
    assert r.impact_velocities.size == 10 and np.all(r.impact_velocities > 0)
    assert r.impact_velocity_max == pytest.approx(np.max(r.impact_velocities))
    assert r.Kv > r.Kv_elastic * 0.5 and r.Kv > 1.0


def test_static_state_and_failure_is_reported():
    m = GearModel.seed_study(Wm=0.3, b=0.2)
    assert static_state(m) == pytest.approx([0.2 + 0.3 / m.cos_beta, 0.0])
    assert static_state(m.replace(Wm=-0.3))[0] == pytest.approx(-0.2 - 0.3 / m.cos_beta)
    bad = simulate(GearModel.seed_study(zeta=0.0, chi=0.0, b=0.0, Omega=math.sqrt(
        math.cos(math.radians(21.0)))), transient=0, periods=40, bound=5.0)
    r = response(bad)
    assert r.status != 0 and math.isnan(r.Kv)


def test_hysteresis_run_up_run_down_in_interval_a():
    omegas = np.linspace(0.5, 0.75, 11)
    models = [GearModel.seed_study(Omega=o) for o in omegas]
    up = sweep_models(models, periods=12)
    down = sweep_models(models[::-1], y0=up.end_state, periods=12)
    pp_up = up.y_max - up.y_min
    pp_down = (down.y_max - down.y_min)[::-1]
    # run-up stays on the non-impacting 1-0-0 orbit, run-down on the impacting branch
    assert up.impacts_per_cycle[2] == 0.0 and down.impacts_per_cycle[::-1][2] == 1.0
    assert pp_down[2] > 3 * pp_up[2]
    assert pp_up[-1] == pytest.approx(pp_down[-1], rel=1e-9)  # the turning speed is shared
    assert np.array_equal(up.Omega, omegas)


def test_speed_sweep_in_engineering_units():
    op = OperatingPoint(torque_Nm=28.0, speed_rpm=tuple(np.linspace(6000, 12000, 5)),
                        backlash_um=12.0, te_amplitude_um=1.5, zeta=0.04, bc_um=10.0)
    up, down = run_up_down(PAIR, op, periods=8, transient=150)
    assert np.array_equal(up.rpm, op.speeds) and np.array_equal(down.rpm, op.speeds[::-1])
    sc = op.scaling(PAIR)
    assert np.allclose(up.Omega, sc.omega_of_rpm(op.speeds))
    phys = up.physical()
    assert np.all(np.isfinite(phys["dte_pp_um"])) and np.all(phys["force_max_N"] > 0)
    assert np.allclose(phys["force_max_N"], up.Kv * sc.F_normal)
    assert np.all((up.separation_fraction >= 0) & (up.separation_fraction <= 1))
    single = speed_sweep(PAIR, op, rpm=[9000.0], periods=8, transient=150)
    assert single.values["Kv"].shape == (1,)
    with pytest.raises(ValueError, match="at least one"):
        sweep_models([])

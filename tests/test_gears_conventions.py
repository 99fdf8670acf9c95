"""Conventions named for what they are (issue 12): linear resonance, deflection excluding the
backlash, measured TE, forces, ISO/TR 10064-2 backlash, ISO c_gamma_alpha reduction."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from geardyn.gears import HelicalPair, OperatingPoint, response, simulate
from geardyn.gears.outputs import measured_te
from geardyn.models.gear import GearModel

PAIR = HelicalPair.seed_table2()


def test_linear_resonance_is_at_sqrt_cos_beta():
    sc = OperatingPoint(torque_Nm=150.0, speed_rpm=9000.0, backlash_um=100.0).scaling(PAIR)
    assert sc.omega_linear_resonance == pytest.approx(math.sqrt(math.cos(math.radians(21.0))))
    assert sc.rpm_linear_resonance == pytest.approx(
        sc.rpm_resonance * math.sqrt(math.cos(math.radians(21.0))), rel=1e-14)
    assert 1 - sc.rpm_linear_resonance / sc.rpm_resonance == pytest.approx(0.0338, abs=5e-4)
    # check it against the model: the contact region's eigenvalues (undamped) are +-i sqrt(cos)
    m = GearModel(zeta=0.0, Wm=0.1, We=0.0, chi=0.0, beta_deg=21.0, b=0.5, Omega=1.0)
    A = np.asarray(m.field((1, 1)).A[0])
    lam = np.linalg.eigvals(A)
    assert np.max(np.abs(lam.imag)) == pytest.approx(sc.omega_linear_resonance, rel=1e-14)


def test_dte_excludes_half_the_backlash_and_forces_are_named():
    op = OperatingPoint(torque_Nm=150.0, speed_rpm=3000.0, backlash_um=100.0, bc_um=10.0)
    sc = op.scaling(PAIR)
    model = op.to_model(PAIR)
    out = response(simulate(model, transient=50, periods=4), sc)
    half = sc.transverse_backlash_um(100.0) / 2
    assert out.dte_mean_um == pytest.approx(out.displacement_mean_um - half, rel=1e-12)
    assert out.mesh_deflection_mean_um == out.dte_mean_um
    # quasi-static, in contact: the deflection is Fm / (Km cos) (seed convention)
    assert out.mesh_deflection_mean_um == pytest.approx(
        sc.Fm / (sc.Km * sc.cos) * 1e6, rel=0.02)
    rb1 = PAIR.db1 / 2000.0
    assert out.transverse_force_static_N == pytest.approx(150.0 / rb1, rel=1e-14)
    assert out.normal_force_static_N == pytest.approx(
        150.0 / rb1 / math.cos(PAIR.beta_b_rad), rel=1e-14)
    assert out.force_static_N == out.normal_force_static_N
    assert out.model_force_static_N == pytest.approx(
        150.0 / rb1 / math.cos(math.radians(21)) ** 2, rel=1e-12)


def test_measured_te_is_deflection_plus_error():
    op = OperatingPoint(torque_Nm=150.0, speed_rpm=3000.0, backlash_um=100.0, bc_um=10.0,
                        te_amplitude_um=2.0)
    sc = op.scaling(PAIR)
    traj = simulate(op.to_model(PAIR), transient=50, periods=2)
    te = measured_te(traj, sc)
    m = traj.model
    e = m.We * np.cos(m.Omega * traj.tau + m.phi)
    x = traj.y[:, 0] - m.b
    assert np.allclose(te, sc.bc_um * (x + e), rtol=0, atol=1e-12)
    # quasi-static: the measured TE follows the error, the deflection does not
    assert np.ptp(te) > 0.8 * 2 * 2.0


def test_iso_tr_10064_minimum_backlash():
    a, mn = PAIR.a, PAIR.mn
    ref = 2 / 3 * (0.06 + 0.0005 * a + 0.03 * mn) * 1000
    assert PAIR.min_backlash_um == pytest.approx(ref, rel=1e-14)
    assert 130 < PAIR.min_backlash_um < 145


def test_design_cli_defaults_to_the_iso_minimum_backlash(tmp_path):
    from geardyn.cli.design import design

    res = CliRunner().invoke(design, [
        "--speed-points", "6", "--backlash-points", "2", "--transient", "40", "--record", "16",
        "--ics", "1", "--line-ics", "1", "--no-curves", "--no-basins", "--scheduler", "serial",
        "--no-store", "--formats", "png", "--json", "--out", str(tmp_path / "d")])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["design_backlash_um"] == pytest.approx(PAIR.min_backlash_um, rel=1e-12)
    lo, hi = data["map"]["backlash_range_um"]
    assert lo < PAIR.min_backlash_um < hi
    assert "ISO/TR 10064-2" in res.stderr


def test_c_gamma_alpha_reduced_below_eps_alpha_1_2():
    low = HelicalPair.seed_table2(ha_star=0.65, hf_star=0.9, beta_deg=0.0)
    assert low.eps_alpha < 1.2
    assert low.c_gamma_alpha == pytest.approx(0.9 * low.c_prime * (0.75 * low.eps_alpha + 0.25),
                                              rel=1e-15)
    assert PAIR.c_gamma_alpha == pytest.approx(PAIR.c_prime * (0.75 * PAIR.eps_alpha + 0.25),
                                               rel=1e-15)


def test_iso_convention_combination_gives_the_normal_approach():
    from geardyn.gears import Conventions

    c = Conventions(projection="base", stiffness="projected", load="seed")
    sc = OperatingPoint(torque_Nm=150.0, speed_rpm=9000.0, backlash_um=100.0).scaling(PAIR, c)
    f_bn = 150.0 / (PAIR.db1 / 2000.0) / math.cos(PAIR.beta_b_rad)
    assert sc.Fm / (sc.Km * sc.cos) == pytest.approx(f_bn / PAIR.mesh_stiffness, rel=1e-14)
    seed = OperatingPoint(torque_Nm=150.0, speed_rpm=9000.0, backlash_um=100.0).scaling(PAIR)
    ratio = (seed.Fm / (seed.Km * seed.cos)) / (150.0 / (PAIR.db1 / 2000.0) / PAIR.mesh_stiffness)
    assert ratio == pytest.approx(1 / math.cos(math.radians(21.0)) ** 2, rel=1e-14)

"""Loaded static transmission error from a thin-slice model (issue 12)."""

import math

import numpy as np
import pytest

from geardyn.gears import HelicalPair, OperatingPoint
from geardyn.gears.te import (
    Deviations,
    Modifications,
    TipRelief,
    geometric_model,
    loaded_te,
)
from geardyn.models import MultiHarmonicGear

TABLE2 = HelicalPair.seed_table2()
SPUR = HelicalPair(z1=25, z2=46, mn=3.0, alpha_n_deg=20.0, beta_deg=0.0, width=30.0)


@pytest.mark.parametrize("pair", [TABLE2, SPUR], ids=["table2", "spur"])
def test_no_modifications_gives_the_pure_elastic_deflection(pair):
    r = loaded_te(pair, 150.0, n_roll=64, n_slices=60)
    # no gap anywhere: the kinematic part is zero and TE = F / k(s), k from L(s)
    assert np.max(np.abs(r.gap_um)) == 0.0
    k_line = pair.mesh_stiffness * 1e-6 / pair.mean_contact_line_length  # N/um per mm
    L = np.asarray(r.contact_length_mm)
    assert np.allclose(r.stiffness_N_per_um, k_line * L, rtol=1e-12)
    assert np.allclose(r.te_um, r.force_N / (k_line * L) / math.cos(pair.beta_b_rad),
                       rtol=1e-12)
    assert r.eps_alpha_eff == pytest.approx(pair.eps_alpha, rel=2e-2)


def test_integer_contact_ratio_rigid_mesh_gives_the_mean_deflection():
    """All modifications off and a constant (rigid-slice) mesh: TE = the mean deflection."""
    pair = HelicalPair.seed_table2(width=math.pi * 3.0 / math.sin(math.radians(21.0)))
    r = loaded_te(pair, 150.0, n_roll=32, n_slices=64)
    mean_defl = r.force_N / (pair.mesh_stiffness * 1e-6) / math.cos(pair.beta_b_rad)
    assert np.allclose(r.te_um, mean_defl, rtol=1e-12)
    assert all(a < 1e-12 for a, _ in r.te_harmonics(3))


def test_long_tip_relief_at_design_load_reduces_first_te_harmonic():
    torque = 300.0
    r0 = loaded_te(SPUR, torque, n_roll=128, n_slices=8)
    mods = Modifications.long_relief(SPUR, torque)
    r1 = loaded_te(SPUR, torque, mods, n_roll=128, n_slices=8)
    a0 = r0.te_harmonics(1)[0][0]
    a1 = r1.te_harmonics(1)[0][0]
    print(f"spur TE first harmonic: {a0:.4f} um unmodified, {a1:.4f} um with long relief "
          f"(ratio {a1 / a0:.3f})")
    # uniform slice stiffness + linear long relief at design load: the load passes linearly from
    # one pair to the next and the TE is constant (6.43 um first harmonic -> below 1e-12 um)
    assert a1 < 1e-10 * a0
    rp = loaded_te(SPUR, torque, Modifications.long_relief(SPUR, torque, "parabolic"),
                   n_roll=128, n_slices=8)
    ratio_p = rp.te_harmonics(1)[0][0] / a0
    print(f"parabolic long relief: ratio {ratio_p:.3f}")
    assert 0.4 < ratio_p < 0.6  # 0.51: the parabolic relief halves the first harmonic
    # below or above design load the relief helps less (Harris map)
    r_low = loaded_te(SPUR, 0.3 * torque, mods, n_roll=128, n_slices=8)
    r_low0 = loaded_te(SPUR, 0.3 * torque, n_roll=128, n_slices=8)
    assert r_low.te_harmonics(1)[0][0] / r_low0.te_harmonics(1)[0][0] > a1 / a0
    # relief lowers the effective contact ratio and the effective stiffness
    assert r1.eps_alpha_eff < r0.eps_alpha_eff
    assert r1.k_eff_N_per_m < r0.k_eff_N_per_m


def test_crowning_and_deviations_enter_the_gap():
    r = loaded_te(TABLE2, 150.0, Modifications(crowning_um=5.0), Deviations(f_pb_um=3.0),
                  n_roll=32, n_slices=20)
    assert np.max(r.gap_um) > 0.0
    d = Deviations.from_grade(TABLE2, 6)
    assert d.f_pb_um > 0 and d.f_falpha_um > 0


def test_geometric_model_is_a_multiharmonic_gear_with_phases():
    op = OperatingPoint(torque_Nm=150.0, speed_rpm=9000.0, backlash_um=100.0, bc_um=10.0)
    m = geometric_model(TABLE2, op, order=4,
                        modifications=Modifications(
                            pinion=TipRelief(10.0, 3.0), gear=TipRelief(10.0, 3.0)),
                        n_roll=64, n_slices=20)
    assert isinstance(m, MultiHarmonicGear)
    assert len(m.stiffness) == 4 and len(m.error) == 4
    sc = op.scaling(TABLE2)
    assert m.Wm == pytest.approx(sc.Wm) and m.Omega == pytest.approx(sc.omega_of_rpm(9000.0))
    # without modifications: the contact-line harmonics and no error
    m0 = geometric_model(TABLE2, op, order=3, n_roll=64, n_slices=200)
    assert np.allclose([a for a, _ in m0.stiffness],
                       [a for a, _ in TABLE2.stiffness_harmonics(3)], atol=2e-3)
    assert all(a == 0.0 for a, _ in m0.error)
    m1 = geometric_model(TABLE2, op, order=2, error=((0.3, 1.0),))
    assert m1.error == ((0.3, 1.0),)


def test_bad_modifications():
    with pytest.raises(ValueError, match="length_mm .* active profile"):
        loaded_te(TABLE2, 150.0, Modifications(pinion=TipRelief(5.0, 20.0)))
    with pytest.raises(ValueError, match="amount_um = -1.* >= 0"):
        TipRelief(-1.0, 2.0)
    with pytest.raises(ValueError, match="crowning_um"):
        Modifications(crowning_um=-2.0)
    with pytest.raises(ValueError, match="shape"):
        TipRelief(1.0, 2.0, shape="cubic")
    with pytest.raises(ValueError, match="grade"):
        Deviations.from_grade(TABLE2, 13)

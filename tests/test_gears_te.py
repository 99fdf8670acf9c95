"""Loaded static transmission error from a thin-slice model (issue 12)."""

import math

import numpy as np
import pytest

from geardyn.gears import Conventions, HelicalPair, OperatingPoint
from geardyn.gears.te import (
    Deviations,
    GeometricGear,
    Modifications,
    TipRelief,
    geometric_model,
    geometric_scaling,
    loaded_te,
    model_scaling,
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
    assert isinstance(m, MultiHarmonicGear) and isinstance(m, GeometricGear)
    assert len(m.stiffness) == 4 and len(m.error) == 4
    sc = model_scaling(TABLE2, op, m)
    assert m.Wm == pytest.approx(sc.Wm) and m.Omega == pytest.approx(sc.omega_of_rpm(9000.0))
    assert sc.Km == pytest.approx(m.stiffness_ratio * op.scaling(TABLE2).Km, rel=1e-14)
    # without modifications: the contact-line harmonics and no error
    m0 = geometric_model(TABLE2, op, order=3, n_roll=64, n_slices=200)
    assert np.allclose([a for a, _ in m0.stiffness],
                       [a for a, _ in TABLE2.stiffness_harmonics(3)], atol=2e-3)
    assert all(a == 0.0 for a, _ in m0.error)
    m1 = geometric_model(TABLE2, op, order=2, error=((0.3, 1.0),))
    assert m1.error == ((0.3, 1.0),)


def _quasi_static_te(model, bc_um, n):
    """The model's static response over one mesh period with the dynamics removed, from its
    compiled description alone: at each mesh angle theta the drive-contact field frozen at tau =
    theta / Omega with Omega -> 0 (no inertia, no forcing We (j Omega)^2), its rest point
    A y + g = 0 solved for y1; the TE ``bc (y1 - b + e)``, ``e`` the model's kinematic error."""
    slow = model.replace(Omega=1e-9)
    d = slow.description
    region = d.region_of(np.array([slow.b + 1.0, 0.0]))
    theta = np.arange(n) * 2.0 * math.pi / n
    y1 = np.empty(n)
    for i, t in enumerate(theta):
        m = d.field_at(region, t / slow.Omega)
        y1[i] = np.linalg.solve(m[:2, :2], -m[:2, 2])[0]
    e = model.error_mean + sum(a * np.cos(j * theta + ph)
                               for j, (a, ph) in enumerate(model.error, start=1))
    return bc_um * (y1 - model.b + e)


QS_CASES = {
    "grade-5 pitch and profile, 17 N m": (17.0, None, Deviations.from_grade(TABLE2, 5,
                                                                             lead=False)),
    "grade-5 with lead, 17 N m": (17.0, None, Deviations.from_grade(TABLE2, 5)),
    "15 um / 4 mm tip relief, 150 N m": (150.0, Modifications(
        pinion=TipRelief(15.0, 4.0), gear=TipRelief(15.0, 4.0)), None),
}


@pytest.mark.parametrize("conventions", [None, Conventions(projection="base"),
                                         Conventions(projection="base", load="transverse",
                                                     stiffness="projected")],
                         ids=["seed", "base", "base-transverse"])
@pytest.mark.parametrize("case", list(QS_CASES))
def test_geometric_model_quasi_static_te_is_the_thin_slice_te(case, conventions):
    """The geometric model carries the loaded contact (issue 22): its quasi-static TE (the
    model's own rest point at every mesh angle, dynamics removed) is the thin-slice TE in its
    mean and first harmonics (complex, i.e. with phases).  Before, the model had ISO's
    full-contact stiffness level and no mean gap: TE means 1.60 / 1.68 / 8.63 um against
    8.11 / 16.0 / 12.74 um."""
    torque, mods, dev = QS_CASES[case]
    op = OperatingPoint(torque_Nm=torque, speed_rpm=9000.0, backlash_um=8.0, bc_um=10.0)
    r = loaded_te(TABLE2, torque, mods, dev, n_roll=128, n_slices=40)
    m = geometric_model(TABLE2, op, order=5, modifications=mods, deviations=dev,
                        conventions=conventions, n_roll=128, n_slices=40)
    te = _quasi_static_te(m, op.bc_um, r.te_um.size)
    c_thin = np.fft.rfft(r.te_um) / r.te_um.size
    c_model = np.fft.rfft(te) / te.size
    print(f"{case}: TE mean {te.mean():.4f} (thin slice {r.mean_te_um:.4f}) um, first "
          f"harmonics {2 * abs(c_model[1]):.4f} / {2 * abs(c_thin[1]):.4f}, "
          f"{2 * abs(c_model[2]):.4f} / {2 * abs(c_thin[2]):.4f} um")
    assert te.mean() == pytest.approx(r.mean_te_um, rel=0.005)
    for j in (1, 2):
        assert abs(c_model[j] - c_thin[j]) <= 0.03 * abs(c_thin[j])


def test_geometric_model_stiffness_level_is_the_loaded_contact():
    """Table 2 at 17 N m, grade-5 pitch and profile deviations: one pair carries, the loaded
    mean stiffness is 0.314 of ISO's, and the model's linear resonance moves from 3817 Hz
    (ISO's full-contact stiffness) to about 2150 Hz of mesh frequency."""
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=9000.0, backlash_um=8.0, bc_um=10.0)
    dev = Deviations.from_grade(TABLE2, 5, lead=False)
    r = loaded_te(TABLE2, 17.0, None, dev)
    iso = op.scaling(TABLE2)
    assert r.k_eff_N_per_m / iso.k == pytest.approx(0.3136, abs=5e-4)
    sc = geometric_scaling(TABLE2, op, r)
    m = geometric_model(TABLE2, op, deviations=dev)
    assert model_scaling(TABLE2, op, m).Km == pytest.approx(sc.Km, rel=1e-14)
    # static deflection along the transverse line of action: the contact's F_bn / (k cos bb)
    cb = math.cos(TABLE2.beta_b_rad)
    assert sc.Fm / (sc.Km * sc.cos) == pytest.approx(
        r.force_N / (r.k_eff_N_per_m * cb), rel=1e-12)
    f_res = float(sc.mesh_frequency_hz(sc.rpm_linear_resonance))
    f_iso = float(iso.mesh_frequency_hz(iso.rpm_linear_resonance))
    print(f"linear resonance {f_res:.1f} Hz (ISO stiffness: {f_iso:.1f} Hz)")
    assert f_iso == pytest.approx(3817.0, abs=2.0)
    assert f_res == pytest.approx(f_iso * math.sqrt(0.3136 * cb ** 2 / iso.cos ** 2), rel=1e-3)
    with pytest.raises(ValueError, match="normal force .* is not that of op.torque_Nm"):
        geometric_scaling(TABLE2, op.replace(torque_Nm=20.0), r)
    with pytest.raises(TypeError, match="geometric_scaling needs a LoadedTE"):
        geometric_scaling(TABLE2, op, 0.3)
    with pytest.raises(ValueError, match="stiffness_ratio = 0.0 violates the rule "
                                         "stiffness_ratio > 0"):
        m.replace(stiffness_ratio=0.0)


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


# -- lead deviations: helix slope f_Hbeta and helix form f_fbeta ---------------------------------
def test_zero_lead_deviation_reproduces_the_te_exactly():
    """With f_Hbeta = f_fbeta = 0 the slice model gives, bit for bit, the TE, kinematic part,
    stiffness and loaded length it gave before lead deviations existed (stored by the previous
    code in tests/data/loaded_te_before_lead.npz)."""
    from pathlib import Path

    ref = np.load(Path(__file__).parent / "data" / "loaded_te_before_lead.npz")
    mods = Modifications(pinion=TipRelief(4.0, 1.0, "parabolic"), gear=TipRelief(3.0, 0.8),
                         crowning_um=2.0)
    g6 = Deviations.from_grade(TABLE2, 6)
    cases = {"plain": (17.0, None, Deviations(f_Hbeta_um=0.0, f_fbeta_um=0.0)),
             "mods_devs": (60.0, mods, Deviations(f_pb_um=g6.f_pb_um, f_Halpha_um=g6.f_Halpha_um,
                                                  f_falpha_um=g6.f_falpha_um)),
             "signed": (30.0, mods, Deviations(f_pb_um=-3.0, f_Halpha_um=2.5, f_falpha_um=-1.5,
                                               f_Hbeta_um=0.0, f_fbeta_um=0.0))}
    for name, (torque, m, d) in cases.items():
        r = loaded_te(TABLE2, torque, m, d, n_roll=64, n_slices=16)
        for k in ("te_um", "gap_um", "stiffness_N_per_um", "loaded_length_mm"):
            np.testing.assert_array_equal(getattr(r, k), ref[f"{name}/{k}"], err_msg=name + k)


#: Table 2 at 17 N m with the class-7 helix slope deviation (13.05 um, 128 x 40 slices): TE mean
#: 1.5689 -> 6.6479 um, first TE harmonic 0.0783 -> 0.9758 um (12.5 x), effective contact ratio
#: 1.52 -> 0.75, 99.6 % of the load on the half face at z < b / 2
MEAN_WITH_SLOPE = 6.6478722948555955
H1_WITH_SLOPE = 0.9758489331452451


def test_helix_slope_on_a_spur_pair_matches_the_closed_form():
    """Spur pair, gap f z / b along the face, n(s) pairs in contact each of stiffness c_l per
    mm: the loaded face is z < z_c with c_l n f z_c^2 / (2 b) = F, so the approach is
    delta = f z_c / b = sqrt(2 F f / (c_l n b)) wherever z_c < b (independent of the slice
    model's construction; 400 slices, error of the face discretisation only)."""
    f = 20.0
    r = loaded_te(SPUR, 100.0, deviations=Deviations(f_Hbeta_um=f), n_roll=64, n_slices=400)
    c_l = SPUR.mesh_stiffness_at(SPUR.line_load(100.0)) * 1e-6 / SPUR.mean_contact_line_length
    n_pairs = np.rint(r.contact_length_mm / SPUR.width)
    delta = np.sqrt(2.0 * r.force_N * f / (c_l * n_pairs * SPUR.width))
    assert np.all(delta < f)  # z_c < b at every roll position
    np.testing.assert_allclose(r.te_um, delta, rtol=2e-3)
    zc = delta / f * SPUR.width
    assert r.loaded_length_mm == pytest.approx(n_pairs * zc, rel=5e-3)


def test_helix_slope_deviation_shifts_load_to_one_end_and_raises_the_te():
    """A helix slope deviation f_Hbeta (gap f_Hbeta z / b across the face) of the
    ISO 1328-1:2013 class-7 size at 17 N m (Table 2): the load moves to the z = 0 end and the
    loaded contact shortens; the TE mean and first harmonic grow (numbers below); the opposite
    sign mirrors the load distribution and gives the same TE."""
    torque = 17.0
    r0 = loaded_te(TABLE2, torque, n_roll=128, n_slices=40)
    fh = Deviations.from_grade(TABLE2, 7).f_Hbeta_um
    r1 = loaded_te(TABLE2, torque, deviations=Deviations(f_Hbeta_um=fh), n_roll=128,
                   n_slices=40)
    rm = loaded_te(TABLE2, torque, deviations=Deviations(f_Hbeta_um=-fh), n_roll=128,
                   n_slices=40)
    # the face load: uniform without deviation, moved to z = 0 with it, mirrored by the sign
    q0, q1, qm = r0.face_load_N, r1.face_load_N, rm.face_load_N
    assert q0.sum() == pytest.approx(r0.force_N, rel=1e-12)
    assert q1.sum() == pytest.approx(r1.force_N, rel=1e-12)
    n = q1.size
    assert q1[: n // 2].sum() > 0.75 * r1.force_N > 0.25 * r1.force_N > q1[n // 2:].sum()
    # mirrored (up to the sampling of the cycle: the mirrored contact pattern is shifted in s)
    np.testing.assert_allclose(qm, q1[::-1], rtol=5e-3, atol=1e-9 * r1.force_N)
    assert np.ptp(q0) < 0.05 * q0.mean()  # 2.3 %: the contact-line pattern, no deviation
    assert r1.eps_alpha_eff < r0.eps_alpha_eff
    mean0, mean1 = r0.mean_te_um, r1.mean_te_um
    a0, a1 = r0.te_harmonics(1)[0][0], r1.te_harmonics(1)[0][0]
    print(f"f_Hbeta = {fh:.3f} um: TE mean {mean0:.4f} -> {mean1:.4f} um, first harmonic "
          f"{a0:.5f} -> {a1:.5f} um")
    assert mean1 == pytest.approx(MEAN_WITH_SLOPE, rel=1e-3)
    assert a1 == pytest.approx(H1_WITH_SLOPE, rel=1e-3)
    assert mean1 > 1.2 * mean0 and a1 > 2.0 * a0
    assert rm.mean_te_um == pytest.approx(mean1, rel=5e-3)


def test_helix_form_deviation_enters_the_face_load():
    """A hollow lead of depth f_fbeta (gap f_fbeta (1 - (2 z / b - 1)^2), the opposite of
    crowning) loads both face ends more than the middle, symmetrically."""
    ff = Deviations.from_grade(TABLE2, 7).f_fbeta_um
    r = loaded_te(TABLE2, 17.0, deviations=Deviations(f_fbeta_um=ff), n_roll=64, n_slices=40)
    q = r.face_load_N
    assert q[0] > 2.0 * q[q.size // 2] and q[-1] > 2.0 * q[q.size // 2]
    np.testing.assert_allclose(q, q[::-1], rtol=5e-3, atol=1e-9 * r.force_N)
    assert r.mean_te_um > loaded_te(TABLE2, 17.0, n_roll=64, n_slices=40).mean_te_um


def test_lead_deviations_of_a_grade_are_iso_1328_2013():
    """ISO 1328-1:2013 eq. (10), (11): f_HbetaT = (0.05 sqrt d + 0.35 sqrt b + 4) sqrt2^(A-5),
    f_fbetaT = (0.07 sqrt d + 0.45 sqrt b + 4) sqrt2^(A-5) (larger gear's d, face width b)."""
    d, b = max(TABLE2.d1, TABLE2.d2), TABLE2.width
    for a in (1, 5, 7, 11):
        dev = Deviations.from_grade(TABLE2, a)
        s = math.sqrt(2.0) ** (a - 5)
        assert dev.f_Hbeta_um == pytest.approx((0.05 * math.sqrt(d) + 0.35 * math.sqrt(b) + 4)
                                               * s, rel=1e-14)
        assert dev.f_fbeta_um == pytest.approx((0.07 * math.sqrt(d) + 0.45 * math.sqrt(b) + 4)
                                               * s, rel=1e-14)


@pytest.mark.parametrize(("call", "match"), [
    (lambda: Deviations(f_fbeta_um=-1.0),
     r"Deviations.f_fbeta_um = -1.0 violates the rule f_fbeta_um >= 0"),
    (lambda: Deviations(f_Hbeta_um=float("nan")), r"f_Hbeta_um"),
    (lambda: Deviations.from_grade(TABLE2, 12),
     r"ISO 1328-1:2013 flank tolerance classes .* 1..11"),
    (lambda: Deviations.from_grade(TABLE2, 0),
     r"ISO 1328-1:2013 flank tolerance classes .* 1..11"),
    (lambda: Deviations.from_grade(TABLE2, 5.5), r"grade"),
])
def test_bad_lead_deviations(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_slow_run_of_the_geometric_model_measures_the_thin_slice_te():
    """The measured TE ``bc (y1 - b + e)`` (``outputs.measured_te``, with the geometric model's
    mean gap) of an exact trajectory at 300 rpm (Omega = 0.056: quasi-static) on the model's
    own scaling is the thin-slice TE: mean and first harmonic within 0.5 % (Table 2, 17 N m,
    grade-5 pitch and profile deviations).  Without the mean gap the mean would be 3.08 um
    lower."""
    from geardyn.gears.outputs import measured_te
    from geardyn.trajectory import simulate as dense_trajectory

    dev = Deviations.from_grade(TABLE2, 5, lead=False)
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=300.0, backlash_um=8.0, bc_um=10.0,
                        zeta=0.1)
    m = geometric_model(TABLE2, op, order=5, deviations=dev, n_roll=128, n_slices=40)
    traj = dense_trajectory(m, np.array(m.static_equilibrium), 1, samples_per_period=128,
                            transient=3)
    assert traj.ok
    te = measured_te(traj, model_scaling(TABLE2, op, m))[:-1]
    r = loaded_te(TABLE2, 17.0, None, dev, n_roll=128, n_slices=40)
    assert te.mean() == pytest.approx(r.mean_te_um, rel=0.005)
    assert m.error_mean * op.bc_um == pytest.approx(3.08, abs=0.01)
    c = 2 * np.fft.rfft(te)[1] / te.size
    c_thin = 2 * np.fft.rfft(r.te_um)[1] / r.te_um.size
    assert abs(c - c_thin) <= 0.005 * abs(c_thin)

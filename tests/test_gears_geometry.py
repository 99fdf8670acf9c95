"""HelicalPair: Table 2 against an independent hand calculation, fluctuation, bad geometry."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from geardyn.gears import HelicalPair, contact_line_length
from geardyn.gears.fluctuation import harmonic_amplitude

PAIR = HelicalPair.seed_table2()


def hand_table2():
    """Table 2 worked by hand with plain math (ISO 21771 / ISO 6336-1 method B)."""
    z1, z2, mn, an, be, b = 25, 46, 3.0, math.radians(20), math.radians(21), 30.0
    mt = mn / math.cos(be)
    at = math.atan(math.tan(an) / math.cos(be))
    bb = math.asin(math.sin(be) * math.cos(an))
    d1, d2 = z1 * mt, z2 * mt
    r1, r2 = d1 / 2, d2 / 2
    rb1, rb2 = r1 * math.cos(at), r2 * math.cos(at)
    ra1, ra2 = r1 + mn, r2 + mn
    a = r1 + r2
    ga = math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - a * math.sin(at)
    pbt = math.pi * mt * math.cos(at)
    ea = ga / pbt
    eb = b * math.sin(be) / (math.pi * mn)
    zn1 = z1 / (math.cos(bb) ** 2 * math.cos(be))
    zn2 = z2 / (math.cos(bb) ** 2 * math.cos(be))
    q = 0.04723 + 0.15551 / zn1 + 0.25791 / zn2
    cp = (1 / q) * 0.8 * 1.0 * (1 + 0.5 * (1.2 - 1.25)) * 1.0 * math.cos(be)
    cga = cp * (0.75 * ea + 0.25)
    k = cga * b * 1e6  # N/m
    i1 = 0.5 * 7850 * math.pi * (r1 / 1000) ** 4 * (b / 1000)
    i2 = 0.5 * 7850 * math.pi * (r2 / 1000) ** 4 * (b / 1000)
    me = i1 * i2 / (i1 * (rb2 / 1000) ** 2 + i2 * (rb1 / 1000) ** 2)
    chi = 2 * abs(math.sin(math.pi * ea) * math.sin(math.pi * eb)) / (math.pi**2 * ea * eb)
    return dict(mt=mt, alpha_t_deg=math.degrees(at), beta_b_deg=math.degrees(bb), d1=d1, d2=d2,
                db1=2 * rb1, db2=2 * rb2, da1=2 * ra1, da2=2 * ra2, df1=d1 - 2.5 * mn,
                df2=d2 - 2.5 * mn, a=a, p_bt=pbt, g_alpha=ga, eps_alpha=ea, eps_beta=eb,
                eps_gamma=ea + eb, zn1=zn1, zn2=zn2, q_prime=q, c_prime=cp, c_gamma_alpha=cga,
                c_gamma_beta=0.85 * cga, mesh_stiffness=k, inertia1=i1, inertia2=i2,
                equivalent_mass=me, omega_n=math.sqrt(k / me), chi=chi)


def test_table2_matches_the_issue_values():
    assert PAIR.mt == pytest.approx(3.2134, abs=5e-5)
    assert PAIR.alpha_t_deg == pytest.approx(21.299, abs=5e-4)
    assert PAIR.beta_b_deg == pytest.approx(19.679, abs=5e-4)
    assert PAIR.eps_alpha == pytest.approx(1.52, abs=5e-3)
    assert PAIR.eps_beta == pytest.approx(1.14, abs=5e-3)


def test_table2_matches_hand_calculation():
    hand = hand_table2()
    for name, value in hand.items():
        assert getattr(PAIR, name) == pytest.approx(value, rel=1e-12), name
    # more digits, worked out once (regression guard against formula changes)
    assert PAIR.mt == pytest.approx(3.2134350, abs=1e-7)
    assert PAIR.alpha_t_deg == pytest.approx(21.2990643, abs=1e-7)
    assert PAIR.beta_b_deg == pytest.approx(19.6793376, abs=1e-7)
    assert PAIR.eps_alpha == pytest.approx(1.5235085, abs=1e-7)
    assert PAIR.eps_beta == pytest.approx(1.1407206, abs=1e-7)
    assert PAIR.a == pytest.approx(114.0769418, abs=1e-7)
    assert PAIR.c_prime == pytest.approx(12.77096, abs=1e-5)
    assert PAIR.mesh_stiffness == pytest.approx(5.335572e8, rel=1e-6)


def test_identities():
    p = PAIR
    # cos(beta) cos(alpha_n) = cos(beta_b) cos(alpha_t); base pitch = normal base pitch / cos bb
    assert math.cos(p.beta_rad) * math.cos(p.alpha_n_rad) == pytest.approx(
        math.cos(p.beta_b_rad) * math.cos(p.alpha_t_rad), rel=1e-14)
    assert p.p_bt == pytest.approx(math.pi * p.mn * math.cos(p.alpha_n_rad)
                                   / math.cos(p.beta_b_rad), rel=1e-14)
    assert p.db1 / p.db2 == pytest.approx(25 / 46, rel=1e-14)
    assert p.alpha_wt_deg == p.alpha_t_deg  # no profile shift
    assert p.tip_clearance == pytest.approx(0.25 * p.mn, rel=1e-12)
    assert p.c_gamma_beta == pytest.approx(0.85 * p.c_gamma_alpha)
    assert p.scale_frequency_hz == pytest.approx(p.omega_n / (2 * math.pi))
    s = p.summary()
    assert s["eps_gamma"] == pytest.approx(p.eps_alpha + p.eps_beta)
    assert all(math.isfinite(v) for v in s.values())


def test_speed_scale_resonance_and_iso_resonance_are_three_named_quantities():
    """Issue 22: 5046 Hz is the Omega = 1 scale, not the model's resonance (4875.5 Hz, from the
    contact region's eigenvalues) nor ISO 6336-1's n_E1 (12340 rpm at 150 N m)."""
    from geardyn import GearModel
    from geardyn.gears import OperatingPoint
    from geardyn.gears.iso import resonance_speed_rpm

    p = HelicalPair.seed_table2()
    assert p.scale_frequency_hz == pytest.approx(5046.0, abs=0.1)
    assert p.linear_resonance_hz == pytest.approx(4875.5, abs=0.1)
    m = GearModel(zeta=0.0, Wm=0.1, We=0.0, chi=0.0, beta_deg=p.beta_deg, b=0.5, Omega=1.0)
    lam = np.linalg.eigvals(np.asarray(m.field((1, 1)).A[0]))  # in units of omega_n
    assert p.linear_resonance_hz == pytest.approx(
        np.max(np.abs(lam.imag)) * p.scale_frequency_hz, rel=1e-14)
    sc = OperatingPoint(torque_Nm=150.0, speed_rpm=9000.0, backlash_um=100.0).scaling(p)
    assert float(sc.mesh_frequency_hz(sc.rpm_linear_resonance)) == pytest.approx(
        p.linear_resonance_hz, rel=1e-12)
    assert sc.rpm_resonance == pytest.approx(12110.0, abs=1.0)
    assert resonance_speed_rpm(p, 150.0) == pytest.approx(12340.0, abs=5.0)


def test_profile_shift_centre_distance():
    p = HelicalPair.seed_table2(x1=0.3, x2=0.1)
    inv = lambda a: math.tan(a) - a  # noqa: E731
    lhs = inv(p.alpha_wt_rad)
    rhs = inv(p.alpha_t_rad) + 2 * math.tan(p.alpha_n_rad) * 0.4 / 71
    assert lhs == pytest.approx(rhs, rel=1e-13)
    assert p.a == pytest.approx(p.a0 * math.cos(p.alpha_t_rad) / math.cos(p.alpha_wt_rad))
    assert p.a > p.a0
    assert p.da1 == pytest.approx(p.d1 + 2 * 3 * 1.3)
    # method B flexibility with the shift terms
    q = (0.04723 + 0.15551 / p.zn1 + 0.25791 / p.zn2 - 0.00635 * 0.3 - 0.11654 * 0.3 / p.zn1
         - 0.00193 * 0.1 - 0.24188 * 0.1 / p.zn2 + 0.00529 * 0.09 + 0.00182 * 0.01)
    assert p.q_prime == pytest.approx(q, rel=1e-13)


def test_web_blank_and_material_factors():
    web = HelicalPair.seed_table2(blank="web", web_width=9.0, rim_thickness=9.0)
    cr = 1 + math.log(0.3) / (5 * math.exp(3.0 / 5))
    assert web.C_R == pytest.approx(cr)
    assert web.c_prime == pytest.approx(PAIR.c_prime * cr)
    alu = HelicalPair.seed_table2(E=103000.0)
    assert alu.c_prime == pytest.approx(0.5 * PAIR.c_prime)
    assert PAIR.load_factor(25.0) == pytest.approx(0.25**0.25)
    assert PAIR.load_factor(150.0) == 1.0
    assert PAIR.load_factor(0.0) == pytest.approx(0.01**0.25)  # floor at 1 N/mm
    assert PAIR.line_load(100.0) == pytest.approx(2000 * 100 / PAIR.d1 / 30)


# -- fluctuation ----------------------------------------------------------------------------

def _sampled(pair, n=8192):
    s = (np.arange(n) + 0.5) * pair.p_bt / n
    return pair.contact_line_length(s)


def test_mean_contact_line_length_and_first_harmonic():
    for pair in (PAIR, HelicalPair.seed_table2(beta_deg=12.0, width=41.0),
                 HelicalPair.seed_table2(z1=31, z2=77, beta_deg=30.0)):
        L = _sampled(pair)
        assert L.mean() == pytest.approx(pair.width * pair.eps_alpha
                                         / math.cos(pair.beta_b_rad), rel=1e-6)
        c = np.fft.rfft(L) / L.size
        assert 2 * abs(c[1]) / abs(c[0]) == pytest.approx(pair.chi, rel=1e-5)
        assert 2 * abs(c[2]) / abs(c[0]) == pytest.approx(
            harmonic_amplitude(pair.eps_alpha, pair.eps_beta, 2), rel=1e-4, abs=1e-9)
        half_pp = (L.max() - L.min()) / (2 * pair.mean_contact_line_length)
        assert pair.fluctuation("peak") == pytest.approx(half_pp, rel=1e-3)
        assert pair.fluctuation("peak") >= half_pp - 1e-12


def test_spur_limit():
    spur = HelicalPair.seed_table2(beta_deg=0.0)
    assert spur.eps_beta == 0.0
    L = _sampled(spur, 20000)
    c = np.fft.rfft(L) / L.size
    chi = 2 * abs(math.sin(math.pi * spur.eps_alpha)) / (math.pi * spur.eps_alpha)
    assert spur.chi == pytest.approx(chi, rel=1e-14)
    assert 2 * abs(c[1]) / abs(c[0]) == pytest.approx(chi, rel=1e-3)
    # L jumps between b and 2 b (eps_alpha between 1 and 2)
    assert set(np.round(L, 9)) == {30.0, 60.0}
    assert spur.fluctuation("peak") == pytest.approx(15.0 / spur.mean_contact_line_length,
                                                   rel=1e-12)


def test_integer_overlap_ratio_gives_no_fluctuation():
    for n in (1, 2):
        width = n * math.pi * 3.0 / math.sin(math.radians(21.0))
        pair = HelicalPair.seed_table2(width=width)
        assert pair.eps_beta == pytest.approx(n, abs=1e-14)
        assert pair.chi == pytest.approx(0.0, abs=1e-14)
        assert pair.fluctuation("peak") == pytest.approx(0.0, abs=1e-12)
        L = _sampled(pair, 4096)
        assert np.ptp(L) <= 1e-11 * L.mean()
        assert L.mean() == pytest.approx(pair.mean_contact_line_length, rel=1e-12)


def test_integer_transverse_ratio_gives_no_fluctuation():
    def eps_minus_2(h):
        return HelicalPair.seed_table2(ha_star=h, hf_star=h + 0.25).eps_alpha - 2.0

    h = brentq(eps_minus_2, 1.3, 1.4, xtol=1e-15, rtol=1e-15)
    pair = HelicalPair.seed_table2(ha_star=h, hf_star=h + 0.25)
    assert pair.eps_alpha == pytest.approx(2.0, abs=1e-12)
    assert pair.chi == pytest.approx(0.0, abs=1e-11)
    assert pair.fluctuation("peak") == pytest.approx(0.0, abs=1e-11)
    L = _sampled(pair, 4096)
    assert np.ptp(L) <= 1e-10 * L.mean()


def test_contact_line_length_is_periodic_and_raw_function_agrees():
    s = np.linspace(-20.0, 20.0, 101)
    L = PAIR.contact_line_length(s)
    assert np.allclose(L, PAIR.contact_line_length(s + PAIR.p_bt), rtol=0, atol=1e-11)
    raw = contact_line_length(s, PAIR.g_alpha, PAIR.p_bt, PAIR.width, PAIR.beta_b_rad)
    assert np.array_equal(L, raw)
    with pytest.raises(ValueError, match="harmonic"):
        PAIR.fluctuation("rms")


# -- bad input -------------------------------------------------------------------------------

@pytest.mark.parametrize("changes, match", [
    (dict(z1=-25), r"z1 = -25 violates the rule z1 >= 5"),
    (dict(z2=46.5), r"z2 = 46.5 violates the rule: a number of teeth is a whole number"),
    (dict(beta_deg=90.0), r"beta_deg = 90.0 violates the rule 0 <= beta_deg < 90"),
    (dict(beta_deg=-3.0), r"0 <= beta_deg < 90"),
    (dict(mn=0.003), r"millimetres \(did you pass metres\?\)"),
    (dict(mn=3000.0), r"did you pass micrometres"),
    (dict(width=0.03), r"face width is in millimetres"),
    (dict(E=206.0), r"E is in MPa .*GPa"),
    (dict(density=7.85), r"g/cm\^3"),
    (dict(alpha_n_deg=0.349), r"angles are in degrees"),
    (dict(nu=0.5), r"nu"),
    (dict(blank="hollow"), r"blank in \('solid', 'web'\)"),
    (dict(blank="web"), r"needs web_width"),
    (dict(web_width=5.0), r"only meaningful with blank = 'web'"),
    (dict(ha_star=0.6, hf_star=0.85), r"eps_alpha = 0\.\d+ violates the rule eps_alpha >= 1"),
    (dict(z1=8, beta_deg=0.0), r"x1 >= 0\.\d+ \(no undercut"),
    (dict(z1=12, x1=1.2, beta_deg=0.0), r"pointed"),
    (dict(z1=60, z2=90, beta_deg=10.0, x1=1.4, x2=1.4), r"tip clearance -0\.\d+ mm < 0"),
])
def test_impossible_geometry_raises(changes, match):
    with pytest.raises(ValueError, match=match):
        HelicalPair.seed_table2(**changes)


def test_type_errors_and_method_b_range():
    with pytest.raises(TypeError):
        HelicalPair.seed_table2(z1=True)
    with pytest.raises(TypeError):
        HelicalPair.seed_table2(mn="3")
    with pytest.raises(TypeError, match="unknown"):
        PAIR.replace(teeth=3)
    steep = HelicalPair.seed_table2(beta_deg=46.0)
    with pytest.raises(ValueError, match="beta <= 45"):
        _ = steep.c_prime
    assert HelicalPair.seed_table2(z1=25.0).z1 == 25  # integral floats are accepted
    assert PAIR.replace(width=40.0).width == 40.0

"""ISO 6336-1 method B dynamic factor Kv for the Table 2 pair, from the standard's formulas."""

import math

import numpy as np
import pytest

from geardyn.gears import HelicalPair
from geardyn.gears.iso import iso1328_deviations, iso_kv, resonance_speed_rpm

PAIR = HelicalPair.seed_table2()


def hand_kv(n1, torque, grade):
    """ISO 6336-1:2006 6.3 (method B) worked by hand; ISO 1328-1:1995 deviations."""
    p = PAIR
    z1, z2 = 25, 46
    u = z2 / z1
    ft = 2000 * torque / p.d1
    w = ft / p.width  # KA = 1
    cp = p.c_prime * min(1.0, (w / 100) ** 0.25)
    ea = p.eps_alpha
    cga = cp * (0.75 * ea + 0.25)
    rho = 7850e-9  # kg/mm^3
    dm1 = (p.da1 + p.df1) / 2
    # reduced mass per face width of solid gears, ISO 6336-1 eq. (30)
    mred = math.pi / 8 * (dm1 / p.db1) ** 2 * dm1**2 / (1 / rho + 1 / (rho * u**2))
    ne1 = 30000 / (math.pi * z1) * math.sqrt(cga / mred)
    N = n1 / ne1
    ns = 0.85 if w >= 100 else 0.5 + 0.35 * math.sqrt(w / 100)
    d = p.d2
    mn = 3.0
    q = 2 ** (0.5 * (grade - 5))
    fpt = (0.3 * (mn + 0.4 * math.sqrt(d)) + 4) * q
    ff = (2.5 * math.sqrt(mn) + 0.17 * math.sqrt(d) + 0.5) * q
    fpb = fpt * math.cos(p.alpha_t_rad)
    ca = (1500 / 97 - 18.45) ** 2 / 18 + 1.5  # running-in tip relief C_ay, sigma_Hlim 1500
    Bp = cp * fpb / w
    Bf = cp * ff / w
    Bk = abs(1 - cp * ca / w)
    eg = p.eps_gamma
    assert eg > 2.5
    cv1, cv2, cv3 = 0.32, 0.57 / (eg - 0.3), 0.096 / (eg - 1.56)
    cv4 = (0.57 - 0.05 * eg) / (eg - 1.44)
    cv5, cv6, cv7 = 0.47, 0.12 / (eg - 1.74), 1.0

    def sub(N):
        return N * (cv1 * Bp + cv2 * Bf + cv3 * Bk) + 1

    def main():
        return cv1 * Bp + cv2 * Bf + cv4 * Bk + 1

    def sup():
        return cv5 * Bp + cv6 * Bf + cv7

    if N <= ns:
        return sub(N), N
    if N <= 1.15:
        return main(), N
    if N < 1.5:
        return sup() + (main() - sup()) * (1.5 - N) / 0.35, N
    return sup(), N


@pytest.mark.parametrize("rpm, region", [(4000.0, "sub"), (12000.0, "main"), (20000.0, "sup")])
def test_iso_kv_method_b_table2(rpm, region):
    kv_ref, N = hand_kv(rpm, 150.0, 6)
    r = iso_kv(PAIR, torque_Nm=150.0, rpm=rpm, grade=6)
    assert r.regime == region
    assert r.N == pytest.approx(N, rel=1e-12)
    assert r.Kv == pytest.approx(kv_ref, rel=1e-12)
    assert 1.0 <= r.Kv < 3.0


def test_iso_kv_intermediate_and_low_load():
    for rpm, torque in [(16000.0, 150.0), (5000.0, 17.0), (14000.0, 17.0)]:
        kv_ref, N = hand_kv(rpm, torque, 7)
        assert iso_kv(PAIR, torque_Nm=torque, rpm=rpm, grade=7).Kv == pytest.approx(kv_ref,
                                                                                      rel=1e-12)


def test_kv_vectorised_and_resonance_speed():
    rpm = np.array([4000.0, 12000.0, 20000.0])
    r = iso_kv(PAIR, torque_Nm=150.0, rpm=rpm, grade=6)
    assert r.Kv.shape == (3,)
    assert float(r.Kv[1]) == pytest.approx(hand_kv(12000.0, 150.0, 6)[0], rel=1e-12)
    assert resonance_speed_rpm(PAIR, 150.0) == pytest.approx(12000.0 / hand_kv(12000, 150, 6)[1],
                                                             rel=1e-12)


def test_iso1328_deviations_and_bad_grade():
    d = iso1328_deviations(PAIR, 5)
    assert d.f_pt_um == pytest.approx(0.3 * (3 + 0.4 * math.sqrt(PAIR.d2)) + 4, rel=1e-14)
    assert iso1328_deviations(PAIR, 7).f_pt_um == pytest.approx(2 * d.f_pt_um, rel=1e-14)
    for bad in (-1, 13, 5.5):
        with pytest.raises(ValueError, match="grade"):
            iso1328_deviations(PAIR, bad)
    with pytest.raises(ValueError, match="grade"):
        iso_kv(PAIR, torque_Nm=150.0, rpm=4000.0, grade=14)


def test_plot_kv_next_to_model(tmp_path):
    from geardyn.gears.iso import plot_kv

    rpm = np.linspace(3000.0, 20000.0, 12)
    r = iso_kv(PAIR, torque_Nm=150.0, rpm=rpm, grade=6)
    fig = plot_kv(rpm, r, 1.0 + 0.1 * np.ones_like(rpm), 1.0 + 0.2 * np.ones_like(rpm),
                  path=tmp_path / "kv.png")
    assert len(fig.axes[0].lines) == 4
    assert (tmp_path / "kv.png").stat().st_size > 1000

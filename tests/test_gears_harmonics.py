"""Contact-line harmonics with phases (issue 12): closed form against a numerical FFT of L(s)."""

import math

import numpy as np
import pytest

from geardyn.gears import HelicalPair
from geardyn.gears.fluctuation import contact_line_harmonics, sampled_harmonics

PAIRS = {
    "table2": HelicalPair.seed_table2(),
    "spur": HelicalPair(z1=25, z2=46, mn=3.0, alpha_n_deg=20.0, beta_deg=0.0, width=30.0),
    "helical15": HelicalPair(z1=31, z2=57, mn=2.0, alpha_n_deg=20.0, beta_deg=15.0,
                             width=25.0, x1=0.2, x2=-0.1),
}


def _fft(pair, n):
    s = np.arange(n) * pair.p_bt / n
    L = pair.contact_line_length(s)
    c = np.fft.rfft(L) / n
    return L.mean(), 2 * np.abs(c[1:]) / L.mean(), np.angle(c[1:])


@pytest.mark.parametrize("name", sorted(PAIRS))
def test_closed_form_harmonics_match_fft_of_L(name):
    pair = PAIRS[name]
    order = 6
    n = 2**16 if name == "spur" else 2**12
    mean, amp, ph = _fft(pair, n)
    h = contact_line_harmonics(pair.eps_alpha, pair.eps_beta if pair.beta_deg > 0 else 0.0,
                               order)
    tol = 2e-4 if name == "spur" else 1e-7  # the spur L jumps: FFT of samples converges as 1/n
    assert mean == pytest.approx(pair.mean_contact_line_length, rel=tol)
    for k in range(order):
        a, p = h[k]
        assert a == pytest.approx(amp[k], abs=tol), k
        if a > 1e-3:
            d = (p - ph[k] + math.pi) % (2 * math.pi) - math.pi
            assert abs(d) < 50 * tol / a, (k, p, ph[k])
    # the pair's own harmonics are these, and chi is the first amplitude with its phase kept
    hp = pair.stiffness_harmonics(order)
    assert np.allclose(np.array(hp), h, atol=1e-15)
    assert pair.chi == pytest.approx(h[0][0], rel=1e-14)
    assert pair.chi_phase == pytest.approx(h[0][1], abs=1e-14)


def test_sampled_harmonics_recovers_a_cosine_series():
    x = np.arange(64) / 64 * 2 * math.pi
    f = 3.0 + 0.5 * np.cos(x + 0.3) + 0.2 * np.cos(3 * x - 1.1)
    h = sampled_harmonics(f, 3)
    assert h[0] == pytest.approx((0.5, 0.3))
    assert h[1][0] == pytest.approx(0.0, abs=1e-14)
    assert h[2] == pytest.approx((0.2, -1.1))


def test_table2_third_and_spur_second_harmonic_sizes():
    """The issue's 3rd/1st = 25 % for Table 2; a spur pair's 2nd/1st is |cos(pi eps_alpha)|
    (52 % for this one, eps_alpha = 1.676)."""
    t = PAIRS["table2"].stiffness_harmonics(3)
    s = PAIRS["spur"].stiffness_harmonics(3)
    assert t[2][0] / t[0][0] == pytest.approx(0.25, abs=0.01)
    ea = PAIRS["spur"].eps_alpha
    assert s[1][0] / s[0][0] == pytest.approx(abs(math.cos(math.pi * ea)), rel=1e-12)


def test_chi_exactly_zero_for_integer_contact_ratios():
    pair = HelicalPair.seed_table2(width=math.pi * 3.0 / math.sin(math.radians(21.0)))
    assert pair.eps_beta == pytest.approx(1.0, abs=1e-14)
    assert pair.chi == 0.0
    assert all(a == 0.0 for a, _ in pair.stiffness_harmonics(5))
    h = contact_line_harmonics(2.0, 0.37, 4)
    assert all(a == 0.0 for a, _ in h)
    assert contact_line_harmonics(1.0, 0.0, 3)[1][0] == 0.0
    # non-integer ratios keep a fluctuation
    assert contact_line_harmonics(1.5, 0.37, 1)[0][0] > 0.0


def test_back_flank_harmonics_have_the_drive_amplitudes_and_their_own_phase():
    pair = PAIRS["table2"]
    drive = pair.stiffness_harmonics(4)
    back = pair.stiffness_harmonics(4, flank="back")
    c = pair.back_flank_offset
    n = 4096
    s = np.arange(n) * pair.p_bt / n
    Lb = pair.contact_line_length(c - s)
    hb = sampled_harmonics(Lb / Lb.mean(), 4)
    for k in range(4):
        assert back[k][0] == pytest.approx(drive[k][0], rel=1e-12)
        assert back[k][0] == pytest.approx(hb[k][0], abs=1e-6)
        d = (back[k][1] - hb[k][1] + math.pi) % (2 * math.pi) - math.pi
        assert abs(d) < 1e-4
    with pytest.raises(ValueError, match="flank"):
        pair.stiffness_harmonics(2, flank="left")
    with pytest.raises(ValueError, match="order"):
        pair.stiffness_harmonics(0)

"""Harmonic-balance frequency-response curves (geardyn.hb.frc) against exact shooting and
exact continuation (geardyn.continuation on the same models)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import geardyn
from geardyn import hb
from geardyn.hb.check import check
from geardyn.hb.frc import frc, frc_dataset
from geardyn.models import OneSidedStop
from test_hb import fitted_guess, nlvib


@pytest.fixture(scope="module")
def nlvib_frc():
    return frc(nlvib(0.8), 1.6, H=20)


def exact_fold(model, y0, lo, hi, start):
    """The fold of the exact branch through ``y0`` at Omega = ``start`` within [lo, hi]."""
    m = model.replace(Omega=start)
    stop = hi if start == lo else lo
    br = geardyn.continuation(m, "Omega", list(y0), stop, bounds=(lo, hi))
    folds = [sp.value for sp in br.special_points if sp.kind in ("SN", "GR-SN")]
    assert len(folds) == 1, (br.end_reason, br.special_points)
    return folds[0]


def test_linear_response_touches_the_stop_where_nlvib_says():
    """The touching frequencies 0.950871 and 1.046396 from harmonic balance (the stop out of
    reach: one harmonic is exact) against the closed form, and bracketed by the contact onset
    of the H = 20 branch."""
    free = OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1e3,
                        amplitude=0.1, Omega=1.0)

    def excess(w):
        return hb.solve(free.replace(Omega=w), H=1).observable(0, "max") - 1.0

    touch = [brentq(excess, 0.9, 1.0, xtol=1e-14), brentq(excess, 1.0, 1.1, xtol=1e-14)]
    closed = np.sort(np.sqrt(np.roots([1.0, 0.03 ** 2 - 2.0, 1.0 - 0.1 ** 2]).real))
    assert np.allclose(touch, closed, atol=1e-12)
    assert np.allclose(touch, [0.950871, 1.046396], atol=5e-7)


def test_contact_onset_of_the_branch_brackets_the_touching_points(nlvib_frc):
    br = nlvib_frc
    lab = list(br.label)
    first = next(i for i in range(len(lab) - 1) if lab[i] == "1-0" and lab[i + 1] != "1-0")
    assert br.param[first] < 0.950871 < br.param[first + 1]
    # the unstable branch comes back to the free response at a fold on the grazing
    folds = sorted(sp.value for sp in br.special_points if sp.kind in ("SN", "GR-SN"))
    assert abs(folds[0] - 1.046396) < 1e-5


def test_grazing_points_of_the_branch_are_the_touching_points(nlvib_frc):
    """The grazing events of the H = 20 branch: the linear response touches the stop where the
    closed form says (the grazing orbit is linear, so HB is exact there at any H): GR1 on the
    way up, and the grazing of the GR-SN (the non-smooth fold, at its separation from the
    located fold) on the way down; the test function (the distance of the extremum of
    ``x - 1``) vanishes there."""
    closed = np.sort(np.sqrt(np.roots([1.0, 0.03 ** 2 - 2.0, 1.0 - 0.1 ** 2]).real))
    sps = {sp.kind: sp for sp in nlvib_frc.special_points}
    assert set(sps) == {"GR", "SN", "GR-SN"}, nlvib_frc.special_points
    gr, grsn = sps["GR"], sps["GR-SN"]
    assert gr.located and abs(gr.test_value) <= 1e-8
    assert abs(gr.value - closed[0]) <= 1e-8, (gr.value, closed[0])
    assert gr.label_before == "1-0" and gr.label_after == "1-1"
    touch = grsn.value + np.array([-1.0, 1.0]) * grsn.separation
    assert np.min(np.abs(touch - closed[1])) <= 1e-8, (grsn.value, grsn.separation, closed[1])
    assert abs(grsn.value - closed[1]) <= 1e-5


def test_frc_at_H20_agrees_with_shooting_everywhere(nlvib_frc):
    """Every 6th point of the H = 20 branch, shot exactly from its HB state: the maximum of x
    within 1e-3 of the peak amplitude, the Hill multipliers within 1e-3 of the exact ones and
    the same stability (except within 1e-3 of a fold)."""
    br = nlvib_frc
    assert br.end_reason.startswith("reached stop")
    H, d = 20, 2
    amp = np.array([hb.observable(z, H, d, 0, "max") for z in br.y0])
    peak = float(amp.max())
    folds = [sp.value for sp in br.special_points]
    worst = 0.0
    for i in range(0, len(br), 6):
        c = check(br.orbit(i))
        assert c.converged
        exact_max = float(c.orbit.s_max[0] + 1.0)
        worst = max(worst, abs(amp[i] - exact_max))
        near = min(abs(br.param[i] - f) for f in folds) < 1e-3
        if not near:
            assert c.stable_agrees, br.param[i]
            assert c.multiplier_error < 1e-3, (br.param[i], c.multiplier_error)
    assert worst <= 1e-3 * peak, (worst, peak)


def test_fold_positions_match_exact_continuation(nlvib_frc):
    br = nlvib_frc
    folds = [sp for sp in br.special_points if sp.kind in ("SN", "GR-SN")]
    assert len(folds) == 2
    for sp in folds:
        # exact continuation from the HB state 0.01 before the fold along the branch
        i = sp.index
        j = max(k for k in range(i + 1) if abs(br.param[k] - sp.value) >= 0.01)
        y0 = br.orbit(j).y0
        lo, hi = sorted((br.param[j], 2 * sp.value - br.param[j]))
        ex = exact_fold(nlvib(), y0, lo, hi, br.param[j])
        assert abs(ex - sp.value) < 1e-3, (ex, sp.value)


def test_leaving_validity_ends_the_branch_with_a_status():
    br = frc(nlvib(0.8), 1.6, H=3, max_error=2e-3)
    assert br.end_reason.startswith("left harmonic-balance validity"), br.end_reason
    assert "truncation estimate" in br.end_reason
    assert 0.9 < br.param.max() < 1.0     # at the first contact (0.950871)
    ds = frc_dataset(br, observables=(0, 1), measures=("max", "min"))
    size = 1.0 + np.max([np.abs(ds[f"x{i}_{m}"]) for i in (0, 1) for m in ("max", "min")],
                        axis=0)
    assert np.all(ds.estimate.values <= 2e-3 * size)     # every accepted point is valid


def test_bad_continuation_input():
    with pytest.raises(ValueError, match="Omega"):
        frc(nlvib(0.8), -1.0, H=5)
    with pytest.raises(ValueError, match="resets"):
        frc(geardyn.models.ImpactPair(), 2.0, H=5)
    with pytest.raises(ValueError, match="unknown parameter"):
        frc(nlvib(0.8), 1.0, param="nope", H=5)


def test_hb_branch_saves_and_loads(tmp_path):
    br = frc(nlvib(0.8), 0.9, H=4)
    path = br.save(tmp_path / "hb.zarr")
    back = geardyn.continuation.load_branch(path)
    assert back.problem.H == 4 and back.problem.param == "Omega"
    assert np.array_equal(back.y0, br.y0) and np.allclose(back.multipliers, br.multipliers)


# -- the seed gear pair, interval A ------------------------------------------------------------
@pytest.mark.parametrize("start, orbit_guess, window", [
    (0.66, None, (0.66, 0.70)),            # the main 1-1-0 branch: the fold near 0.689
    (0.70, (2.0, -1.0), (0.70, 0.74)),     # U1-1-1 up to the fold near 0.719
])
def test_seed_interval_a_folds_match_exact(start, orbit_guess, window):
    """Folds of the seed's interval A (phi = pi, b = 0.6) at H = 20 against exact
    continuation of the same branch (started from the exact orbit), to 1e-3 in Omega."""
    g = geardyn.GearModel.seed_study(Omega=start)
    H = 20
    if orbit_guess is None:
        sol = hb.solve(g, H)
        exact = geardyn.shoot(g, sol.y0, period=1)
    else:
        exact = geardyn.shoot(g, orbit_guess, period=1)
        sol = hb.solve(g, H, fitted_guess(g, exact.y0, H))
    assert exact.converged and sol.converged
    br = frc(g, window[1], H=H, start=sol, bounds=window)
    folds = [sp for sp in br.special_points if sp.kind in ("SN", "GR-SN")]
    assert len(folds) == 1, br.special_points
    ex = exact_fold(g, exact.y0, window[0], window[1], start)
    assert abs(folds[0].value - ex) <= 1e-3, (folds[0].value, ex)


@pytest.mark.slow
def test_seed_interval_a_branch_matches_exact_branch():
    """The whole branch through interval A (0.5 to 0.8, the seed's multi-stability): the four
    folds of HB at H = 20 against those of exact continuation, to 1e-3 in Omega, and the two
    grazings (measured 3.8e-7 for GR3)."""
    g = geardyn.GearModel.seed_study(Omega=0.5)
    ex = geardyn.continuation(g, "Omega", list(g.static_equilibrium), 0.8)
    br = frc(g, 0.8, H=20)
    ef = sorted(sp.value for sp in ex.special_points if sp.kind in ("SN", "GR-SN"))
    hf = sorted(sp.value for sp in br.special_points if sp.kind in ("SN", "GR-SN"))
    assert len(ef) == len(hf) == 4
    assert np.max(np.abs(np.array(ef) - hf)) <= 1e-3
    # the grazings GR1 (contact-free side: HB exact) and GR3 (loss of contact) at H = 20
    eg = sorted(sp.value for sp in ex.special_points if sp.kind == "GR")
    hg = sorted(sp.value for sp in br.special_points if sp.kind == "GR")
    assert len(eg) == len(hg) == 2
    assert abs(eg[1] - hg[1]) <= 1e-8 and abs(eg[0] - hg[0]) <= 1e-5, (eg, hg)
    assert [sp.kind for sp in br.special_points] == [sp.kind for sp in ex.special_points]


@pytest.mark.slow
def test_frc_error_falls_with_H_against_the_exact_frc():
    """H = 3, 5, 10, 20, 40: the error of max x against exact shooting from the HB state (every
    5th point, away from the folds by 5e-3) falls with H; at H = 20 it is below 1e-3 of the
    peak, and so is the distance of every HB point (Omega, max x) to the exact FRC of
    geardyn.continuation (a polyline of its points)."""
    m = nlvib(0.8)
    ex = geardyn.continuation(m, "Omega", [0.0, 0.0], 1.6, max_step=0.01)
    P = np.column_stack((ex.param, ex.y1_max))
    peak = float(ex.y1_max.max())
    errs = []
    for H in (3, 5, 10, 20, 40):
        br = frc(m, 1.6, H=H, max_error=None)
        amp = np.array([hb.observable(z, H, 2, 0, "max") for z in br.y0])
        folds = [sp.value for sp in br.special_points]
        worst = 0.0
        for i in range(0, len(br), 5):
            if min(abs(br.param[i] - f) for f in folds) < 5e-3:
                continue
            c = check(br.orbit(i))
            assert c.converged
            worst = max(worst, abs(amp[i] - float(c.orbit.s_max[0] + 1.0)))
        errs.append(worst / peak)
        if H == 20:
            dist = max(_polyline_distance(q, P) for q in np.column_stack((br.param, amp)))
            assert dist <= 1e-3 * peak
    assert all(a > b for a, b in zip(errs, errs[1:], strict=False)), errs
    assert errs[3] <= 1e-3, errs


def _polyline_distance(q, P):
    a, b = P[:-1], P[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", q - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab),
                                                              1e-300), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - q, axis=1)))


def test_seed_period_doubling_and_real_multipliers_match_exact():
    """The seed's period doubling near Omega = 1.12 (b = 0.6, phi = pi): past the collision of
    the complex pair on the negative axis Hill keeps one exponent of each conjugate pair
    sigma +- i w / 2 (the truncation moves them off w / 2 by about 1e-7), so the two distinct
    real multipliers and the PD point agree with exact continuation."""
    g = geardyn.GearModel.seed_study(Omega=1.0)
    br = frc(g, 1.3, H=20)
    pd = [sp for sp in br.special_points if sp.kind == "PD"]
    assert len(pd) == 1
    ex = geardyn.continuation(g, "Omega", list(br.orbit(0).y0), 1.3)
    epd = [sp.value for sp in ex.special_points if sp.kind == "PD"]
    assert len(epd) == 1 and abs(pd[0].value - epd[0]) < 1e-3, (pd[0].value, epd)
    c = check(br.orbit(len(br) - 1))
    assert np.all(np.abs(c.orbit.multipliers.imag) < 1e-9)          # two real multipliers
    assert c.multiplier_error < 1e-4 and c.stable_agrees

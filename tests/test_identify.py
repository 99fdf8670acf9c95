"""geardyn.identify: backlash and stiffness fluctuation from measured jump speeds."""

import math

import numpy as np
import pytest
import scipy.stats

import geardyn
from geardyn.identify import MISFIT_ALPHA, Identification

TRUE = {"b": 0.6, "chi": 0.1}
GUESS = {"b": 0.57, "chi": 0.115}
RANGE = (0.45, 0.8)   # short continuations: the jumps of the seed lie in [0.5, 0.75]


@pytest.fixture(scope="module")
def true_jumps():
    """Jump speeds of the model at the true parameters, from an independent continuation:
    up sweeps jump at SN1 (low branch) and SN3 (middle branch), down sweeps at SN4."""
    m = geardyn.GearModel.seed_study(Omega=RANGE[0]).replace(**TRUE)
    br = geardyn.continuation(m, "Omega", [m.b + m.Wm / m.cos_beta, 0.0], RANGE[1])
    sn = {sp.name: sp.value for sp in br.special_points}
    return {"up": [sn["SN1"], sn["SN3"]], "down": [sn["SN4"]], "GR2-SN2": sn["GR2-SN2"]}


def _jumps(true_jumps):
    return {"up": true_jumps["up"], "down": true_jumps["down"]}


def _guess_model():
    return geardyn.GearModel.seed_study().replace(**GUESS)


def _noisy(jumps, rng, rel=0.01, sweeps=3):
    """Each jump measured in ``sweeps`` sweeps with ``rel`` relative Gaussian noise (with one
    sweep per jump chi is known to about 20 %)."""
    return {k: [v * (1 + rel * rng.standard_normal()) for v in vals * sweeps]
            for k, vals in jumps.items()}


def test_exact_data_recovers_the_parameters(true_jumps):
    res = geardyn.identify(_guess_model(), _jumps(true_jumps), rel_sigma=0.01,
                           omega_range=RANGE)
    assert isinstance(res, Identification)
    assert res.status == "ok" and res.identifiable, res.message
    assert res.estimate["b"] == pytest.approx(TRUE["b"], abs=1e-6)
    assert res.estimate["chi"] == pytest.approx(TRUE["chi"], abs=1e-6)
    assert [m.event for m in res.matches] == ["SN1", "SN3", "SN4"]
    lo, hi = res.ci95["b"]
    assert lo < TRUE["b"] < hi and hi - lo > 0


def _coverage(true_jumps, trials, seed, sweeps=3):
    """Per trial: b inside its 95 % interval, chi inside its, both inside their simultaneous
    (joint) 95 % intervals; counted over ``trials``."""
    rng = np.random.default_rng(seed)
    inside = np.zeros(3, dtype=int)
    for _ in range(trials):
        res = geardyn.identify(_guess_model(), _noisy(_jumps(true_jumps), rng, sweeps=sweeps),
                               rel_sigma=0.01, omega_range=RANGE)
        assert res.status == "ok", res.message
        assert res.interval_method == "profile"
        inside += [res.ci95["b"][0] <= TRUE["b"] <= res.ci95["b"][1],
                   res.ci95["chi"][0] <= TRUE["chi"] <= res.ci95["chi"][1],
                   all(res.ci95_joint[p][0] <= TRUE[p] <= res.ci95_joint[p][1]
                       for p in ("b", "chi"))]
    return inside


def test_noisy_data_inside_the_95_percent_intervals_3_trials(true_jumps):
    assert np.all(_coverage(true_jumps, 3, seed=7) >= 2)


def _fold_speeds(params):
    """The jump speeds (SN1, SN3 up; SN4 down) of the model at ``params``, each from its own
    continuation (the fixture's independent solver)."""
    m = geardyn.GearModel.seed_study(Omega=RANGE[0]).replace(**params)
    br = geardyn.continuation(m, "Omega", [m.b + m.Wm / m.cos_beta, 0.0], RANGE[1])
    sn = {sp.name: sp.value for sp in br.special_points}
    return np.array([sn["SN1"], sn["SN3"], sn["SN4"]])


def _truth_speeds(true_jumps):
    return np.array([*true_jumps["up"], *true_jumps["down"]])


@pytest.fixture(scope="module")
def fold_jacobian(true_jumps):
    """d(SN1, SN3, SN4) / d(b, chi) at the truth by forward differences of independent
    continuations (h = 1e-4: the fold speeds are smooth in the parameters, the difference
    error is about 1e-4 relative, far below the 10 % the test allows)."""
    h = 1e-4
    at = _truth_speeds(true_jumps)
    return np.column_stack([(_fold_speeds({**TRUE, p: TRUE[p] + h}) - at) / h
                            for p in ("b", "chi")])


@pytest.mark.parametrize("sweeps", [3, 1])
def test_noisy_data_intervals_cover_at_95_percent(true_jumps, fold_jacobian, sweeps):
    """The 95 % intervals of a noisy fit have the coverage of the data's sampling distribution.

    One exact fit of seeded noisy data (1 % relative noise, ``sweeps`` sweeps per jump): its
    covariance equals ``(J^T W J)^-1`` of the independent finite-difference Jacobian ``J`` of
    the fold speeds (within 10 %; a sigma or sweep-count error of the fit is a factor 3 or
    more), its intervals contain the truth, and, shifted with the linearised estimate
    ``theta* + (J^T W J)^-1 J^T W e`` over 400 draws of the noise ``e``, the marginal
    intervals cover the truth in 90-99 % of the draws (95 % expected; binomial standard
    deviation 1.1 %: intervals 30 % too narrow give about 86 %, twice too wide 100 %) and the
    simultaneous ones together in at least 93 % (97-99 % expected for their box).
    The full 20- and 200-trial studies of exact fits are ``benchmarks/identify_coverage.py``."""
    rng = np.random.default_rng(2026)
    res = geardyn.identify(_guess_model(), _noisy(_jumps(true_jumps), rng, sweeps=sweeps),
                           rel_sigma=0.01, omega_range=RANGE)
    assert res.status == "ok" and res.interval_method == "profile", res.message
    truth = np.array([TRUE["b"], TRUE["chi"]])
    jac = np.vstack([fold_jacobian] * sweeps)       # rows in the order of _noisy: per sweep
    sigma = 0.01 * np.tile(_truth_speeds(true_jumps), sweeps)
    w = 1.0 / sigma**2
    cov = np.linalg.inv(jac.T @ (w[:, None] * jac))
    assert list(res.params) == ["b", "chi"]
    np.testing.assert_allclose(np.sqrt(np.diag(res.covariance)), np.sqrt(np.diag(cov)),
                               rtol=0.1)
    draws = np.random.default_rng(7).standard_normal((400, len(sigma))) * sigma
    est = truth + draws @ (w[:, None] * jac) @ cov     # (400, 2) linearised estimates
    theta = np.array([res.estimate["b"], res.estimate["chi"]])
    for ci in (res.ci95, res.ci95_joint):
        lo = np.array([ci["b"][0], ci["chi"][0]])
        hi = np.array([ci["b"][1], ci["chi"][1]])
        assert np.all((lo <= truth) & (truth <= hi)), ci
        inside = (est - (theta - lo) <= truth) & (truth <= est + (hi - theta))
        if ci is res.ci95:
            share = inside.mean(axis=0)
            assert np.all((0.9 <= share) & (share <= 0.99)), (ci, share)
        else:  # the box around the joint 95 % region: 97-99 % for a linear model
            share = inside.all(axis=1).mean()
            assert 0.93 <= share, (ci, share)


def test_profile_intervals_are_where_the_refitted_misfit_rises_by_the_quantile(true_jumps):
    """Independent check of the profile-likelihood ends (of the nearest matching): fixing b at an
    end of its interval and refitting chi alone raises the weighted SSR above the minimum by
    chi2_1(0.95) = 3.84 (the marginal interval) or chi2_2(0.95) = 5.99 (the simultaneous one)."""
    rng = np.random.default_rng(11)
    data = _noisy(_jumps(true_jumps), rng, sweeps=1)
    res = geardyn.identify(_guess_model(), data, rel_sigma=0.01, omega_range=RANGE,
                           rematch=False)       # the profile of one matching
    assert res.status == "ok" and res.interval_method == "profile" and not res.alternatives
    s_min = float(res.residuals @ res.residuals)
    for ci, q in ((res.ci95, 3.841458820694124), (res.ci95_joint, 5.991464547107979)):
        for end in ci["b"]:
            sub = geardyn.identify(_guess_model().replace(b=end), data, params=("chi",),
                                   rel_sigma=0.01, omega_range=RANGE, intervals="linear")
            rise = float(sub.residuals @ sub.residuals) - s_min
            assert rise == pytest.approx(q, rel=1e-2), (end, rise)
    for p in ("b", "chi"):
        lo, hi = res.ci95[p]
        jl, jh = res.ci95_joint[p]
        assert jl < lo < res.estimate[p] < hi < jh
    lin = geardyn.identify(_guess_model(), data, rel_sigma=0.01, omega_range=RANGE,
                           intervals="linear", rematch=False)
    assert lin.interval_method == "linear"
    assert lin.estimate["b"] == pytest.approx(res.estimate["b"], abs=1e-9)
    lo, hi = lin.ci95["b"]
    assert (hi - lin.estimate["b"]) == pytest.approx(lin.estimate["b"] - lo, rel=1e-9)
    assert (hi - lo) / 2 == pytest.approx(1.959963984540054 * lin.stderr["b"], rel=1e-9)
    with pytest.raises(ValueError, match="intervals 'bootstrap' unknown"):
        geardyn.identify(_guess_model(), data, rel_sigma=0.01, omega_range=RANGE,
                         intervals="bootstrap")


def test_one_jump_cannot_separate(true_jumps):
    res = geardyn.identify(_guess_model(), {"up": true_jumps["up"][:1]}, rel_sigma=0.01,
                           omega_range=RANGE)
    assert not res.identifiable and res.status == "not_separable"
    assert "cannot separate" in res.message and "1 measurement of 1 distinct" in res.message
    assert any(math.isinf(res.ci95[p][1] - res.ci95[p][0]) for p in ("b", "chi"))
    # no estimate of what the data do not determine: NaN, its interval the admissible range
    assert "b" in res.message and math.isnan(res.estimate["b"])
    assert res.ci95["b"] == (1e-3, math.inf) and math.isfinite(res.best_fit["b"])


def test_low_branch_jumps_do_not_see_backlash(true_jumps):
    """The low branch never reaches the back flank (y1 > -b): its jump SN1 is independent of b,
    so repeated up sweeps on it cannot give b however many there are."""
    up = true_jumps["up"][0]
    res = geardyn.identify(_guess_model(), {"up": [up, up * 1.001, up * 0.999]},
                           rel_sigma=0.01, omega_range=RANGE)
    assert res.status == "not_separable" and "b" in res.message
    # b (undetermined) has no estimate; chi (determined by SN1) keeps its estimate
    assert math.isnan(res.estimate["b"]) and res.ci95["b"] == (1e-3, math.inf)
    assert res.estimate["chi"] == pytest.approx(TRUE["chi"], abs=1e-3)
    lo, hi = res.ci95["chi"]
    assert lo < res.estimate["chi"] < hi


def _four(true_jumps):
    """SN1, SN3 up, SN4 and GR2-SN2 down: four jumps, two degrees of freedom."""
    return {"up": list(true_jumps["up"]), "down": list(true_jumps["down"]) +
            [true_jumps["GR2-SN2"]]}


def test_a_jump_ten_percent_off_is_a_misfit(true_jumps):
    """With known errors the weighted SSR is tested against chi^2_dof: SN3 measured 10 % high
    (m = 4, dof = 2) gives SSR 35 (p 2e-8): status "misfit", no estimate or interval, the SN3
    jump named (by its standardized residual, and as reached by no up fold over the parameters
    the fit explored).  Independent check that it is the culprit: without it the other three
    jumps fit (and give the truth)."""
    data = _four(true_jumps)
    data["up"][1] *= 1.1
    res = geardyn.identify(_guess_model(), data, rel_sigma=0.01, omega_range=RANGE)
    assert res.status == "misfit" and not res.identifiable, res.message
    assert res.dof == 2 and res.ssr > 20
    assert res.p_value == pytest.approx(scipy.stats.chi2.sf(res.ssr, 2), rel=1e-9)
    assert res.p_value < MISFIT_ALPHA
    assert res.misfits[0] == 1 and res.matches[1].event == "SN3"
    assert f"up jump at Omega = {data['up'][1]:.6g}" in res.message
    assert f"no up fold reached Omega = {data['up'][1]:.6g}" in res.message
    assert res.misfits == [1]       # the rest fit without it: nothing else is named
    assert all(math.isnan(res.estimate[p]) and all(map(math.isnan, res.ci95[p]))
               for p in ("b", "chi"))
    assert all(math.isfinite(res.best_fit[p]) for p in ("b", "chi"))
    rest = {"up": data["up"][:1], "down": data["down"]}
    ok = geardyn.identify(_guess_model(), rest, rel_sigma=0.01, omega_range=RANGE,
                          intervals="linear")
    assert ok.status == "ok" and ok.p_value > 0.5
    assert ok.estimate["b"] == pytest.approx(TRUE["b"], abs=1e-6)


def test_standardized_residuals_are_the_leave_one_out_drop():
    """t_i^2 = SSR - SSR without measurement i (closed form of the linear fit's hat matrix,
    checked against refits that leave each measurement out), and the greedy naming finds one
    gross error among nine."""
    from geardyn.identify.fit import misfit_indices, standardized_residuals
    rng = np.random.default_rng(4)
    jac = rng.standard_normal((9, 2))
    data = rng.standard_normal(9)
    data[5] += 25.0
    r = data - jac @ np.linalg.lstsq(jac, data, rcond=None)[0]
    t = standardized_residuals(r, jac)
    for i in range(9):
        keep = np.arange(9) != i
        e = data[keep] - jac[keep] @ np.linalg.lstsq(jac[keep], data[keep], rcond=None)[0]
        assert t[i] ** 2 == pytest.approx(r @ r - e @ e, rel=1e-9)
    assert misfit_indices(r, jac, [True, True]) == ([5], False)
    three = r[:3] - jac[:3] @ np.linalg.lstsq(jac[:3], r[:3], rcond=None)[0]
    named, ambiguous = misfit_indices(40 * three, jac[:3], [True, True])
    assert ambiguous and sorted(named) == [0, 1, 2]     # one degree of freedom: all alike


def test_up_and_down_swapped_is_a_misfit(true_jumps):
    data = _four(true_jumps)
    res = geardyn.identify(_guess_model(), {"up": data["down"], "down": data["up"]},
                           rel_sigma=0.01, omega_range=RANGE)
    assert res.status == "misfit" and res.p_value < 1e-6 and res.misfits, res.message
    assert all(math.isnan(res.estimate[p]) for p in ("b", "chi"))


def test_a_fit_stopped_short_has_no_estimate(true_jumps, monkeypatch):
    """A fit that does not converge (max_nfev) or uses up its work cap is "not_converged" with
    the reason, and carries neither an estimate nor intervals."""
    res = geardyn.identify(_guess_model(), _jumps(true_jumps), rel_sigma=0.01,
                           omega_range=RANGE, max_nfev=1)
    assert res.status == "not_converged" and "did not converge" in res.message
    assert all(math.isnan(res.estimate[p]) and all(map(math.isnan, res.ci95[p]))
               and all(map(math.isnan, res.ci95_joint[p])) for p in ("b", "chi"))
    assert all(math.isfinite(res.best_fit[p]) for p in ("b", "chi"))
    from geardyn.identify import core
    monkeypatch.setattr(core, "WORK_PER_FOLD", 2)
    capped = geardyn.identify(_guess_model(), _jumps(true_jumps), rel_sigma=0.01,
                              omega_range=RANGE)
    assert capped.status == "not_converged" and "work cap" in capped.message
    assert all(math.isnan(capped.estimate[p]) for p in ("b", "chi"))


def test_estimated_variance_without_sigma(true_jumps):
    rng = np.random.default_rng(3)
    data = _noisy(_jumps(true_jumps), rng, sweeps=2)
    res = geardyn.identify(_guess_model(), data, omega_range=RANGE)
    assert res.status == "ok" and res.dof == 4 and res.sigma_source == "residuals"
    assert math.isnan(res.p_value)      # no goodness-of-fit test without known errors
    two = {"up": true_jumps["up"][1:], "down": true_jumps["down"]}     # SN3 and SN4: m = n
    exact = geardyn.identify(_guess_model(), two, omega_range=RANGE)
    assert exact.status == "no_variance" and "sigma" in exact.message
    assert exact.estimate["b"] == pytest.approx(TRUE["b"], abs=1e-6)


def test_sequence_of_pairs_and_rpm_with_a_scaling(true_jumps):
    class Scale:                     # any object with omega_of_rpm (geardyn.gears.Scaling)
        def omega_of_rpm(self, rpm):
            return np.asarray(rpm) / 1000.0
    pairs = [("up", 1000 * true_jumps["up"][0]), ("down", 1000 * true_jumps["down"][0]),
             ("up", 1000 * true_jumps["up"][1])]
    res = geardyn.identify(_guess_model(), pairs, units="rpm", scaling=Scale(), rel_sigma=0.01,
                           omega_range=RANGE)
    assert res.estimate["b"] == pytest.approx(TRUE["b"], abs=1e-6)


def test_rpm_through_a_physical_operating_point(true_jumps):
    from geardyn.gears import HelicalPair, OperatingPoint
    sc = OperatingPoint(torque_Nm=28.0, speed_rpm=9000.0, backlash_um=12.0).scaling(
        HelicalPair.seed_table2())
    rpm = {k: [float(sc.rpm_of_omega(w)) for w in v] for k, v in _jumps(true_jumps).items()}
    res = geardyn.identify(_guess_model(), rpm, units="rpm", scaling=sc, rel_sigma=0.01,
                           omega_range=RANGE)
    assert res.status == "ok"
    assert res.estimate["chi"] == pytest.approx(TRUE["chi"], abs=1e-6)
    assert res.matches[0].measured == pytest.approx(true_jumps["up"][0], rel=1e-12)
    with pytest.raises(ValueError, match="outside.*omega_range"):
        geardyn.identify(_guess_model(), {"up": [w / 1000 for w in rpm["up"]]}, units="rpm",
                         scaling=sc, omega_range=RANGE)


def test_bad_input(true_jumps):
    m = _guess_model()
    with pytest.raises(ValueError, match="empty"):
        geardyn.identify(m, {"up": [], "down": []})
    with pytest.raises(ValueError, match="empty"):
        geardyn.identify(m, [])
    with pytest.raises(ValueError, match="direction 'sideways'.*'up' or 'down'"):
        geardyn.identify(m, [("sideways", 0.6)])
    with pytest.raises(ValueError, match="Omega = 4100.*outside.*rpm"):
        geardyn.identify(m, {"up": [4100.0]})
    with pytest.raises(ValueError, match="units='rpm' needs scaling"):
        geardyn.identify(m, {"up": [4100.0]}, units="rpm")
    with pytest.raises(ValueError, match="units"):
        geardyn.identify(m, {"up": [0.6]}, units="Hz")
    with pytest.raises(ValueError, match="not finite"):
        geardyn.identify(m, {"up": [math.nan]})
    with pytest.raises(ValueError, match="'Omega'"):
        geardyn.identify(m, {"up": [0.6]}, params=("Omega",))
    with pytest.raises(ValueError, match="sigma"):
        geardyn.identify(m, {"up": [0.6]}, sigma=-1.0)
    with pytest.raises(ValueError, match="no 'down' jump"):
        geardyn.identify(m, {"down": [0.6]}, omega_range=(0.45, 0.6))
    with pytest.raises(ValueError, match="give the measurements: jumps"):
        geardyn.identify(m)
    with pytest.raises(TypeError, match="GearModel"):
        geardyn.identify("seed", {"up": [0.6]})


# -- run-up amplitude curves -----------------------------------------------------------------
RUNUP = np.linspace(0.50, 0.68, 10)   # below the first up jump (SN1 0.689): low branch


def _brute_runup(model, omegas, periods=400):
    """Half peak-to-peak of y1 of a quasi-static run-up, by long simulation (independent of
    identify's shooting): the last of ``periods`` periods at each speed."""
    y = np.array(model.replace(Omega=omegas[0]).static_equilibrium)
    out = []
    for w in omegas:
        mw = model.replace(Omega=w)
        y = geardyn.strobe(mw, y, periods=periods).y
        last = geardyn.strobe(mw, y, periods=1)
        out.append(0.5 * (last.y1_max - last.y1_min))
    return out


@pytest.fixture(scope="module")
def true_runup():
    m = geardyn.GearModel.seed_study().replace(b=0.6, chi=0.1)
    return list(zip(RUNUP.tolist(), _brute_runup(m, RUNUP), strict=True))


def test_runup_amplitude_recovers_chi(true_runup):
    rng = np.random.default_rng(5)
    data = [(w, a * (1 + 0.01 * rng.standard_normal())) for w, a in true_runup]
    res = geardyn.identify(_guess_model(), amplitude=data, params=("chi",), rel_sigma=0.01)
    assert res.status == "ok", res.message
    lo, hi = res.ci95["chi"]
    assert lo <= TRUE["chi"] <= hi and hi - lo < 0.05
    exact = geardyn.identify(_guess_model(), amplitude=true_runup, params=("chi",),
                             rel_sigma=0.01)
    assert exact.estimate["chi"] == pytest.approx(TRUE["chi"], abs=1e-5)


def test_runup_of_the_low_branch_cannot_give_backlash(true_runup):
    res = geardyn.identify(_guess_model(), amplitude=true_runup, rel_sigma=0.01)
    assert res.status == "not_separable" and "b" in res.message


def test_runup_bad_input(true_runup):
    m = _guess_model()
    with pytest.raises(ValueError, match="empty"):
        geardyn.identify(m, amplitude=[])
    with pytest.raises(ValueError, match="increasing"):
        geardyn.identify(m, amplitude=[(0.6, 0.1), (0.55, 0.1)])
    with pytest.raises(ValueError, match="amplitude .* > 0"):
        geardyn.identify(m, amplitude=[(0.6, -0.1)])
    with pytest.raises(ValueError, match="pair"):
        geardyn.identify(m, amplitude=[0.6, 0.7])
    with pytest.raises(ValueError, match="amplitude_sigma must be one number or one per"):
        geardyn.identify(m, amplitude=true_runup, amplitude_sigma=[0.1, 0.2])
    with pytest.raises(ValueError, match="errors of both jumps and amplitudes"):
        geardyn.identify(m, {"up": [0.69]}, amplitude=true_runup, sigma=0.01)


def test_jumps_and_runup_together(true_jumps, true_runup):
    res = geardyn.identify(_guess_model(), _jumps(true_jumps), amplitude=true_runup,
                           rel_sigma=0.01,
                           omega_range=RANGE)
    assert res.status == "ok", res.message
    assert res.estimate["b"] == pytest.approx(TRUE["b"], abs=1e-5)
    assert res.estimate["chi"] == pytest.approx(TRUE["chi"], abs=1e-5)
    assert res.amplitude_predicted.shape == (len(true_runup),)


def test_ambiguous_matching_is_covered_by_the_intervals(true_jumps):
    """Two up jumps 4 % apart, SN1 measured 1.8 % high and SN3 0.6 % low, one sweep each: at the
    guess both lie nearest SN1, and explaining both by SN1 (chi run off to fit their mean) fits
    the three numbers better than the true matching.  The data cannot tell the two matchings
    apart (their misfits differ by less than the chi2 quantile), so the intervals are the union
    over both; they contain the truth, and the other matching is reported."""
    up1, up3 = true_jumps["up"]
    data = {"up": [up1 * 1.0183, up3 * (1 - 0.0057)], "down": [true_jumps["down"][0] * 0.9993]}
    res = geardyn.identify(_guess_model(), data, rel_sigma=0.01, omega_range=RANGE)
    assert res.status == "ok"
    for p in ("b", "chi"):
        assert res.ci95[p][0] <= TRUE[p] <= res.ci95[p][1], (p, res.ci95[p])
    events = [[m.event for m in res.matches]] + [a["events"] for a in res.alternatives]
    assert ["SN1", "SN3", "SN4"] in events and ["SN1", "SN1", "SN4"] in events
    best = float(res.residuals @ res.residuals)
    assert all(best <= a["ssr"] < best + 5.991464547107979 for a in res.alternatives)
    swapped = geardyn.identify(_guess_model(), [("down", data["down"][0]), ("up", data["up"][1]),
                                                ("up", data["up"][0])], rel_sigma=0.01,
                               omega_range=RANGE)
    for p in ("b", "chi"):
        assert swapped.ci95[p] == pytest.approx(res.ci95[p], abs=1e-6)

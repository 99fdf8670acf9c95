"""Continuation: closed forms, located special points, branch switching, forward integration."""

import math

import numpy as np
import pytest
import scipy.linalg

import geardyn
from geardyn.continuation import LinearForcedProblem, continuation, follow_cascade

CB = math.cos(math.radians(21.0))


@pytest.fixture(scope="module")
def branch06():
    """b = 0.6 period-1 branch over a reduced range holding GR, SN, GR-SN and PD points."""
    m = geardyn.GearModel.seed_study(Omega=0.45, b=0.6)
    return continuation(m, "Omega", [m.b + m.Wm / m.cos_beta, 0.0], 1.2)


@pytest.fixture(scope="module")
def branch_p2(branch06):
    pd = branch06.special("PD")[0]
    return continuation(branch06.problem.model, "Omega", pd, 1.25, bounds=(1.0, 1.25))


# -- closed form: chi = 0, permanent contact ---------------------------------------------------
def _amplitude(m, om):
    return m.We * om**2 / math.sqrt((CB - om**2) ** 2 + (2 * m.zeta * CB * om) ** 2)


def _grazing_closed_form(m):
    """Root of A(Omega) = Wm / cos(beta) (min y1 = b): a quadratic in x = Omega^2."""
    r = m.Wm / CB
    a2 = m.We**2 - r**2
    a1 = r**2 * (2 * CB - 4 * m.zeta**2 * CB**2)
    a0 = -(r**2) * CB**2
    roots = np.roots([a2, a1, a0])
    x = min(float(z.real) for z in roots if abs(z.imag) < 1e-14 and z.real > 0)
    return math.sqrt(x)


def test_permanent_contact_closed_form():
    m = geardyn.GearModel(chi=0.0, b=0.6, Omega=0.3)
    br = continuation(m, "Omega", [m.b + m.Wm / CB, 0.0], 0.8)
    gr = br.special("GR")
    assert gr, br.summary()
    om_g = _grazing_closed_form(m)
    assert abs(gr[0].value - om_g) < 1e-8
    assert gr[0].label_before == "1-0-0" and gr[0].label_after == "1-1-0"
    contact = np.arange(len(br)) <= gr[0].index     # the branch up to its first grazing
    assert contact.sum() > 10 and np.all(br.y1_min[contact] >= m.b)
    for om, ymax, ymin, mults in zip(br.param[contact], br.y1_max[contact], br.y1_min[contact],
                                     br.multipliers[contact], strict=True):
        amp = _amplitude(m, om)
        assert abs(0.5 * (ymax - ymin) - amp) < 1e-9
        assert abs(0.5 * (ymax + ymin) - (m.b + m.Wm / CB)) < 1e-9
        a = np.array([[0.0, 1.0], [-CB, -2 * m.zeta * CB]])
        exact = np.linalg.eigvals(scipy.linalg.expm(a * 2 * math.pi / om))
        assert np.allclose(np.sort_complex(mults), np.sort_complex(exact), atol=1e-9)
    # every point really is a fixed point of the map
    for i in range(0, len(br), 7):
        y = geardyn.strobe(br.problem.model_at(br.param[i]), br.y0[i], 1).y
        assert np.max(np.abs(y - br.y0[i])) < 1e-9


# -- located special points --------------------------------------------------------------------
def test_branch_has_all_event_kinds(branch06):
    kinds = {sp.kind for sp in branch06.special_points}
    assert {"GR", "SN", "GR-SN", "PD"} <= kinds, branch06.summary()
    assert branch06.end_reason.startswith("reached stop")
    assert branch06.param[-1] == pytest.approx(1.2, abs=1e-14)


def test_sn_multiplier_at_plus_one(branch06):
    sns = branch06.special("SN")
    assert len(sns) >= 2
    for sp in sns:
        lam = sp.orbit.multipliers
        assert np.min(np.abs(lam - 1.0)) < 1e-6, sp.summary()
        assert sp.orbit.converged and sp.orbit.residual < 1e-9


def test_grsn_is_fold_at_grazing(branch06):
    for sp in branch06.special("GR-SN"):
        lam = sp.orbit.multipliers
        near_one = np.min(np.abs(lam - 1.0)) < 1e-6
        assert near_one or "non-smooth" in sp.note
        assert sp.separation <= branch06.options["coincidence_tol"] or abs(sp.grazing) < 1e-6
        assert sp.name.startswith("GR") and "-SN" in sp.name


def test_pd_multiplier_at_minus_one(branch06):
    pds = branch06.special("PD")
    assert pds
    for sp in pds:
        assert np.min(np.abs(sp.orbit.multipliers + 1.0)) < 1e-6
        assert sp.eigenvector is not None
        mono = sp.orbit.monodromy
        assert np.allclose(mono @ sp.eigenvector, -sp.eigenvector, atol=1e-6)


def test_gr_grazing_distance_zero(branch06):
    grs = branch06.special("GR")
    assert len(grs) >= 2
    for sp in grs:
        orb = sp.orbit
        d = orb.grazing_plus if sp.boundary > 0 else orb.grazing_minus
        assert abs(d) < 1e-8, sp.summary()
        assert sp.label_before != sp.label_after


def test_labels_change_only_at_special_points(branch06):
    """Between consecutive points the label changes only where a special point lies."""
    idx = {sp.index for sp in branch06.special_points}
    # a GR-SN merges a grazing and a fold that may lie on adjacent segments
    idx |= {sp.index + 1 for sp in branch06.special("GR-SN")}
    for i in range(len(branch06) - 1):
        if branch06.label[i] != branch06.label[i + 1]:
            assert i in idx, (i, branch06.label[i], branch06.label[i + 1])


def test_special_point_values_inside_segments(branch06):
    for sp in branch06.special_points:
        a, b = branch06.param[sp.index], branch06.param[sp.index + 1]
        lo, hi = min(a, b), max(a, b)
        if sp.kind != "GR-SN":
            assert lo - 1e-12 <= sp.value <= hi + 1e-12 or sp.kind == "SN"


# -- branch switching ---------------------------------------------------------------------------
def test_period_two_branch_from_pd(branch06, branch_p2):
    pd = branch06.special("PD")[0]
    assert branch_p2.n == 2 and set(branch_p2.period) == {2}
    assert branch_p2.param[0] == pytest.approx(pd.value, abs=1e-12)
    assert np.allclose(branch_p2.y0[0], pd.y0, atol=1e-12)
    assert all(lab.lstrip("U").startswith("2-") for lab in branch_p2.label)
    # it leaves the period-1 orbit: later points are genuinely 2-periodic, not 1-periodic
    prob1 = branch06.problem
    for i in range(2, len(branch_p2), 10):
        ev1 = prob1.evaluate(branch_p2.y0[i], branch_p2.param[i], details=False)
        assert np.max(np.abs(ev1.y_end - branch_p2.y0[i])) > 1e-4
        ev2 = branch_p2.problem.evaluate(branch_p2.y0[i], branch_p2.param[i], details=False)
        assert np.max(np.abs(ev2.y_end - branch_p2.y0[i])) < 1e-9
    # near the PD the period-2 orbit approaches the period-1 orbit (it meets it there)
    d1 = np.linalg.norm(branch_p2.y0[1] - pd.y0)
    assert d1 < 0.05


def test_period_two_branch_events(branch_p2):
    for sp in branch_p2.special_points:
        lam = sp.orbit.multipliers
        if sp.kind == "SN":
            assert np.min(np.abs(lam - 1.0)) < 1e-6
        if sp.kind == "PD":
            assert np.min(np.abs(lam + 1.0)) < 1e-6
        if sp.kind == "GR":
            assert abs(sp.grazing) < 1e-8
    assert branch_p2.end_reason.startswith(("reached", "merged"))


def test_follow_cascade_period_two(branch06):
    cas = follow_cascade(branch06, max_period=2, max_branches=1)
    assert len(cas) == 1 and cas[0].n == 2


# -- forward integration ------------------------------------------------------------------------
def test_stable_segments_attract_unstable_repel(branch06):
    rng = np.random.default_rng(3)
    model = branch06.problem.model
    stable = np.flatnonzero(branch06.stable)
    unstable = np.flatnonzero(np.abs(branch06.multipliers[:, 0]) > 1.1)
    for i in rng.choice(stable, 6, replace=False):
        m = model.replace(Omega=float(branch06.param[i]))
        y = geardyn.strobe(m, branch06.y0[i] + np.array([2e-3, -2e-3]), 400).y
        assert np.max(np.abs(y - branch06.y0[i])) < 1e-7
    for i in rng.choice(unstable, 4, replace=False):
        m = model.replace(Omega=float(branch06.param[i]))
        res = geardyn.strobe(m, branch06.y0[i] + np.array([1e-6, 0.0]), 200)
        assert np.max(np.abs(res.y - branch06.y0[i])) > 1e-3


def test_attractors_at_sample_point_are_on_branch(branch06):
    """Period-1 attractors found by plain forward integration from a grid at Omega = 0.61 are
    exactly the stable solutions of the branch there (three of them, as in the seed)."""
    om = 0.61
    m = branch06.problem.model.replace(Omega=om)
    g = np.linspace(-1.5, 1.5, 9)
    grid = np.array([[a, c] for a in g for c in g])
    res = geardyn.strobe(m, grid, 600, record=2)
    p1 = np.max(np.abs(res.poincare[:, 1] - res.poincare[:, 0]), axis=1) < 1e-9
    found = np.unique(np.round(res.y[p1], 6), axis=0)
    sols = branch06.solutions_at(om)
    stable = np.array([s.y0 for s in sols if s.stable])
    assert len(stable) == 3
    assert len(found) == len(stable)
    for y in found:
        assert np.min(np.max(np.abs(stable - y), axis=1)) < 1e-5
    labels = sorted(s.label for s in sols)
    assert labels == sorted(["1-0-0", "1-1-0", "1-1-1", "U1-1-0", "U1-1-1"])


# -- shift invariance in b ---------------------------------------------------------------------
def test_continuation_in_b_shifts_y1(branch06):
    sol = [s for s in branch06.solutions_at(0.8) if s.label == "1-1-0"][0]
    br = continuation(sol.model, "b", sol, 0.45)
    assert br.end_reason.startswith("reached stop")
    assert np.all(br.y1_min > -br.param)          # never reaches y < -b
    assert np.allclose(br.y0[:, 0] - br.param, sol.y0[0] - 0.6, atol=1e-9, rtol=0)
    assert np.allclose(br.y0[:, 1], sol.y0[1], atol=1e-9, rtol=0)
    assert np.allclose(br.multipliers, sol.multipliers, atol=1e-8)
    assert not br.special_points


# -- Neimark-Sacker on the forced linear system ---------------------------------------------------
def test_ns_on_linear_forced_system():
    prob = LinearForcedProblem(a=-0.1, omega=0.7)
    br = continuation(prob, "a", [0.0, 0.0], 0.1)
    ns = br.special("NS")
    assert len(ns) == 1
    assert abs(ns[0].value) < 1e-8
    assert np.allclose(np.abs(ns[0].multipliers), 1.0, atol=1e-7)
    assert ns[0].label_before == "1" and ns[0].label_after == "U1"
    for a, y in zip(br.param, br.y0, strict=True):
        assert np.allclose(y, prob.exact_fixed_point(a), atol=1e-10)
    assert not br.special("SN") and not br.special("PD")

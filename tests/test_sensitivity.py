"""dOmega_event/dp of located events by the implicit function theorem on the defining systems,
checked against the difference of two independent one-parameter continuations at p +- delta."""

import math

import numpy as np
import pytest

import geardyn
from geardyn.continuation import sensitivities

DELTA = 1e-4
#: the independent continuations cover only the region of the checked events
STOP = 1.2


def _branch(**changes):
    m = geardyn.GearModel.seed_study(Omega=0.45).replace(**changes)
    return geardyn.continuation(m, "Omega", [m.b + m.Wm / m.cos_beta, 0.0], STOP)


def _event(branch, kind, near):
    cands = [sp for sp in branch.special_points if sp.kind == kind]
    return min(cands, key=lambda sp: abs(sp.value - near))


@pytest.fixture(scope="module")
def seed_branch():
    return _branch()


@pytest.fixture(scope="module")
def perturbed():
    out = {}
    for p in ("b", "chi"):
        base = getattr(geardyn.GearModel.seed_study(), p)
        out[p] = (_branch(**{p: base + DELTA}), _branch(**{p: base - DELTA}))
    return out


@pytest.mark.parametrize("name", ["GR1", "SN1", "SN3", "SN4", "GR3", "PD1"])
def test_matches_difference_of_independent_continuations(seed_branch, perturbed, name):
    sp = next(s for s in seed_branch.special_points if s.name == name)
    sens = sensitivities(sp, params=("b", "chi"))
    assert sens.kind == sp.kind and sens.param == "Omega"
    assert abs(sens.value - sp.value) < 1e-8
    for p in ("b", "chi"):
        up, dn = perturbed[p]
        fd = (_event(up, sp.kind, sp.value).value - _event(dn, sp.kind, sp.value).value) / (
            2 * DELTA)
        assert sens[p] == pytest.approx(fd, rel=1e-4, abs=1e-6), (name, p, sens[p], fd)


def test_all_four_default_parameters_and_state_derivatives(seed_branch):
    sp = next(s for s in seed_branch.special_points if s.name == "SN1")
    sens = sensitivities(sp)
    assert set(sens.derivatives) == {"b", "chi", "zeta", "Wm"}
    assert all(math.isfinite(v) for v in sens.derivatives.values())
    for p in sens.derivatives:
        assert sens.state_derivatives[p].shape == (2,)
    assert sens.residual < 1e-10


def test_gr_sn_point_is_treated_as_its_fold(seed_branch):
    sp = next(s for s in seed_branch.special_points if s.kind == "GR-SN")
    sens = sensitivities(sp, params=("b",))
    assert sens.kind == "GR-SN" and abs(sens.value - sp.value) < 1e-8
    assert math.isfinite(sens["b"])
    assert "fold" in sens.note


def test_bad_input(seed_branch):
    sp = seed_branch.special_points[1]
    with pytest.raises(ValueError, match="'Omega'.*event's own parameter"):
        sensitivities(sp, params=("Omega",))
    with pytest.raises(ValueError, match="unknown parameter 'bb'"):
        sensitivities(sp, params=("bb",))
    with pytest.raises(ValueError, match="twice"):
        sensitivities(sp, params=("b", "b"))
    with pytest.raises(ValueError, match="empty"):
        sensitivities(sp, params=())
    with pytest.raises(TypeError, match="SpecialPoint"):
        sensitivities(np.zeros(2))
    broken = geardyn.continuation.SpecialPoint("SN", sp.value + 0.05, sp.y0, 1, sp.multipliers,
                                               "", "", 0, "Omega", problem=sp.problem)
    with pytest.raises(ValueError, match="not a located SN"):
        sensitivities(broken)


def test_derivative_at_the_edge_of_a_parameter_rule():
    """At chi = 0 (the edge of 0 <= chi < 1) the chi derivative is one-sided (a central
    difference would probe chi < 0, which the model refuses) and matches the difference of two
    continuations at chi = DELTA and 2 DELTA extrapolated to 0 (second order)."""
    b0 = _branch(chi=0.0)
    sp = _event(b0, "SN", 0.69)
    e = sensitivities(sp, params=("chi",))
    v1 = _event(_branch(chi=DELTA), "SN", 0.69).value
    v2 = _event(_branch(chi=2 * DELTA), "SN", 0.69).value
    fd = (-3.0 * sp.value + 4.0 * v1 - v2) / (2 * DELTA)
    assert math.isfinite(e.derivatives["chi"])
    assert abs(e.derivatives["chi"] - fd) < 1e-3 * max(1.0, abs(fd))

"""Filippov sliding on the generic kernels (issue 18): dry friction written as a surface
``v = 0`` sticks and slips, checked against an independent stick-slip integration
(tests/support/stickslip_reference.py), Den Hartog's closed-form non-stop motion, central finite
differences of the monodromy, and an oblique surface whose two fields point into it."""

import math

import numpy as np
import pytest

from geardyn.flow import orbit_flow, strobe_flow
from geardyn.kernels.pwl import flow as K
from geardyn.models import LinearField, PiecewiseLinearModel, Surface
from geardyn.shooting import shoot_model
from support.contact_models import Coulomb, ObliqueSwitch
from support.stickslip_reference import stickslip_map


def _periodic(model, y0, settle=60, period=1):
    y = strobe_flow(model, y0, settle).y
    orbit = shoot_model(model, y, period)
    assert orbit.converged, orbit.message
    return orbit


def test_dry_friction_is_a_sliding_region():
    desc = Coulomb().description
    assert desc.n_regions == 2 and desc.harmonics.shape[0] == 3
    assert tuple(desc.stick_of[2]) == (0, 2, 0, 1)
    # the sliding field is the constrained one: the velocity row is zero
    np.testing.assert_array_equal(desc.harmonics[2, :, :, 1, :], 0.0)


@pytest.mark.parametrize("P, omega", [(1.0, 0.5), (0.9, 0.3), (1.0, 0.4)])
def test_stick_slip_orbit_agrees_with_independent_integration(P, omega):
    model = Coulomb(mu=0.5, P=P, Omega=omega)
    orbit = _periodic(model, [0.0, 0.0])
    assert orbit.status == 0 and orbit.sliding >= 1
    ref, phases = stickslip_map(orbit.y0, model.period, mu=0.5, P=P, Omega=omega)
    assert any(kind == "stick" for kind, *_ in phases)
    assert np.abs(ref - orbit.y0).max() <= 1e-9
    # an orbit with a sliding phase loses a dimension: an exact zero multiplier
    assert np.min(np.abs(orbit.multipliers)) <= 1e-12
    assert "sl" in orbit.label


@pytest.mark.parametrize("y0", [[0.3, 0.4], [0.8, -0.2], [1.5, -1.0]])
def test_stick_slip_trajectory_agrees_with_independent_integration(y0):
    model = Coulomb(mu=0.4, P=1.0, c=0.1, Omega=0.6)
    res = strobe_flow(model, y0, 3)
    ref, phases = stickslip_map(y0, 3 * model.period, mu=0.4, P=1.0, c=0.1, Omega=0.6)
    assert res.status == 0 and res.stats.sliding > 0
    assert sum(kind == "stick" for kind, *_ in phases) == res.stats.sliding
    assert np.abs(res.y - ref).max() <= 1e-9


def test_den_hartog_non_stop_motion():
    """x'' + x + mu sign(x') = P cos(Omega tau): the non-stop amplitude
    X = P sqrt(V^2 - (mu U / P)^2), V = 1 / (1 - Omega^2), U = sin(pi/Omega) /
    (Omega (1 + cos(pi/Omega)))."""
    mu, P, omega = 0.2, 1.0, 0.7
    model = Coulomb(mu=mu, P=P, Omega=omega)
    orbit = _periodic(model, [2.0, 0.0], settle=200)
    assert orbit.sliding == 0 and orbit.status == 0
    _, _, _, log, _ = orbit_flow(model, orbit.y0, 1, log_capacity=100)
    stops = log[log[:, 1] == K.EV_CROSSING][:, 4]
    V = 1.0 / (1.0 - omega ** 2)
    U = math.sin(math.pi / omega) / (omega * (1.0 + math.cos(math.pi / omega)))
    X = P * math.sqrt(V ** 2 - (mu * U / P) ** 2)
    assert len(stops) == 2
    np.testing.assert_allclose(np.sort(stops), [-X, X], atol=1e-9)


def test_monodromy_through_sliding_matches_finite_differences():
    model = Coulomb(mu=0.4, P=1.0, c=0.1, Omega=0.6)
    y0 = np.array([0.3, 0.4])
    res = strobe_flow(model, y0, 1, monodromy=True)
    assert res.stats.sliding > 0
    eps = 1e-6
    fd = np.column_stack([(strobe_flow(model, y0 + eps * e, 1).y
                           - strobe_flow(model, y0 - eps * e, 1).y) / (2 * eps)
                          for e in np.eye(2)])
    np.testing.assert_allclose(res.monodromy, fd, atol=1e-6)
    assert abs(np.linalg.det(res.monodromy)) <= 1e-12


def test_oblique_surface_slides():
    """Both fields of the oblique switch point into x + 2 y = 0.5 near it: the trajectory
    slides along it (staying on it) and leaves where one side turns tangent; the monodromy
    matches finite differences."""
    model = ObliqueSwitch()
    y0 = np.array([1.5, 0.8])
    _, _, st, log, _ = orbit_flow(model, y0, 2, log_capacity=1000)
    assert st.status == 0 and st.sliding > 0
    n = np.array([1.0, 2.0])
    for kind in (K.EV_SLIDE, K.EV_SLIDE_EXIT):
        rows = log[log[:, 1] == kind]
        assert len(rows)
        assert np.abs(rows[:, 4:] @ n - 0.5).max() <= 1e-12
    res = strobe_flow(model, y0, 2, monodromy=True)
    eps = 1e-6
    fd = np.column_stack([(strobe_flow(model, y0 + eps * e, 2).y
                           - strobe_flow(model, y0 - eps * e, 2).y) / (2 * eps)
                          for e in np.eye(2)])
    np.testing.assert_allclose(res.monodromy, fd, atol=1e-6)


def test_unsupported_sliding_is_a_status():
    """A surface whose field jump is not along one direction (here rank two) cannot slide with
    a constant projection: a trajectory that needs it stops with its own status."""
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class Twisted(PiecewiseLinearModel):
        Omega: float = 1.0
        dimension = 2
        state_names = ("x", "y")

        def surfaces(self):
            return [Surface((1.0, 0.0), 0.0, "x = 0")]

        def field(self, signs):
            s = -1.0 if signs[0] > 0 else 1.0
            return LinearField(A=[np.array([[0.0, 0.0], [0.0, 0.0]])],
                               g=[np.array([s, 0.5 * s]), (np.zeros(2), np.array([0.0, s]))])

    model = Twisted()
    assert model.description.sliding[0].tolist() == [-2, -2]
    res = strobe_flow(model, [-0.5, 0.0], 1)
    assert res.status == K.STATUS_SLIDING_UNSUPPORTED


def test_friction_example_of_the_docs_runs():
    """The worked example of docs/models.md, "Sticking, sliding and accumulating impacts"."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "models.md").read_text()
    section = text.split("## Sticking, sliding and accumulating impacts")[1]
    code = section.split("```python\n")[1].split("```")[0]
    namespace = {}
    exec(compile(code, "docs/models.md", "exec"), namespace)
    orbit = namespace["orbit"]
    assert orbit.converged and orbit.stable and orbit.sliding == 2
    assert orbit.label.endswith("-sl2")
    assert np.min(np.abs(orbit.multipliers)) <= 1e-12


def test_liouville_through_discontinuous_crossings():
    """Non-stop motion with viscous damping crosses v = 0 where the friction force jumps: each
    crossing's saltation has det S = n.f+ / n.f-, so det M = exp(-c T) prod (n.f+ / n.f-)."""
    mu, P, c, omega = 0.2, 1.0, 0.05, 0.7
    model = Coulomb(mu=mu, P=P, c=c, Omega=omega)
    orbit = _periodic(model, [2.0, 0.0], settle=200)
    assert orbit.sliding == 0
    _, _, _, log, _ = orbit_flow(model, orbit.y0, 1, log_capacity=100)
    ratio = 1.0
    for tau, _, _, rate, x, _ in log[log[:, 1] == K.EV_CROSSING]:
        force = P * math.cos(omega * tau) - x
        # upwards (rate > 0) from v < 0, where the friction is +mu, into v > 0 (-mu)
        before, after = (force + mu, force - mu) if rate > 0 else (force - mu, force + mu)
        assert abs(before - rate) <= 1e-9
        ratio *= after / before
    expected = math.exp(-c * model.period) * ratio
    assert abs(np.linalg.det(orbit.monodromy) - expected) <= 1e-10 * abs(expected)


@pytest.mark.parametrize("model, y0", [(Coulomb(mu=0.4, P=1.0, c=0.1, Omega=0.6), [0.3, 0.4]),
                                       (ObliqueSwitch(), [1.5, 0.8])])
def test_sliding_agrees_with_the_solve_ivp_reference(model, y0):
    """geardyn.reference_flow slides with its own logic (the convex combination and its
    Jacobian): states and monodromies agree with the kernels'."""
    from geardyn.reference import reference_flow

    x, phi, _, _ = reference_flow(model, y0, 2)
    res = strobe_flow(model, y0, 2, monodromy=True)
    assert res.status == 0 and res.stats.sliding > 0
    assert np.abs(res.y - x).max() <= 1e-9
    assert np.abs(res.monodromy - phi).max() <= 1e-6 * max(1.0, np.abs(phi).max())

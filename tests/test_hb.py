"""Harmonic balance (geardyn.hb): closed forms, finite differences, dense sampling, shooting."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
import scipy.linalg

import geardyn
from geardyn import hb
from geardyn.hb import basis
from geardyn.hb.check import check, match_multipliers
from geardyn.hb.kernels import ROOTS_OK, surface_roots
from geardyn.hb.residual import evaluate
from geardyn.models import ImpactPair, LinearField, OneSidedStop, PiecewiseLinearModel, Surface


def nlvib(Omega=1.0):
    """NLvib's exercise x'' + 0.03 x' + x + 10 max(x - 1, 0) = 0.1 cos(Omega tau)."""
    return OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1.0,
                        amplitude=0.1, Omega=Omega)


@dataclass(frozen=True)
class Relay(PiecewiseLinearModel):
    """x'' + 0.2 x' + x + F sign(x) = cos(Omega tau): a field that jumps across x = 0."""

    Omega: float = 1.3
    force: float = 0.2

    dimension = 2
    state_names = ("x", "v")

    def surfaces(self):
        return [Surface((1.0, 0.0), 0.0, "x = 0")]

    def field(self, signs):
        f = -self.force if signs[0] > 0 else self.force
        return LinearField(A=[np.array([[0.0, 1.0], [-1.0, -0.2]])],
                           g=[np.array([0.0, f]), np.array([0.0, 1.0])])


def fitted_guess(model, y0, H):
    """The least-squares H-harmonic fit of the exact orbit through ``y0`` (a start near it)."""
    traj = geardyn.simulate(model, y0, periods=1, samples_per_period=256)
    th = model.Omega * traj.tau[:-1]
    return np.linalg.lstsq(np.kron(basis.basis_values(th, H), np.eye(model.dimension)),
                           traj.y[:-1].ravel(), rcond=None)[0]


def fd_jacobian(system, z, eps=1e-7):
    J = np.empty((z.size, z.size))
    for k in range(z.size):
        e = np.zeros(z.size)
        e[k] = eps
        J[:, k] = (evaluate(system, z + e, jacobian=False).residual
                   - evaluate(system, z - e, jacobian=False).residual) / (2 * eps)
    return J


# -- closed forms -----------------------------------------------------------------------------
def test_linear_model_is_exact_at_one_harmonic():
    """Stop never reached: x = Re[a e^{i W t} / (k - W^2 + i c W)] and the multipliers
    exp(eig(A) T), in closed form."""
    m = OneSidedStop(damping=0.1, stiffness=1.0, stop_stiffness=5.0, gap=50.0, amplitude=0.7,
                     Omega=1.3, phase=0.4)
    sol = hb.solve(m, H=1)
    W = m.Omega
    X = 0.7 * np.exp(0.4j) / (1.0 - W * W + 0.1j * W)
    # layout (a0, a1, b1) x (y, v): a1 = Re X, b1 = -Im X; v = i W X
    want = np.array([0.0, 0.0, X.real, (1j * W * X).real, -X.imag, -(1j * W * X).imag])
    assert sol.converged and sol.crossings.shape[0] == 0
    assert np.max(np.abs(sol.z - want)) < 1e-13
    A = np.array([[0.0, 1.0], [-1.0, -0.1]])
    exact = np.linalg.eigvals(scipy.linalg.expm(A * m.period))
    assert match_multipliers(sol.multipliers, exact) < 1e-12
    # more harmonics add nothing: the higher coefficients are zero
    sol5 = hb.solve(m, H=5)
    assert np.max(np.abs(sol5.z[6:])) < 1e-13
    assert np.max(np.abs(sol5.z[:6] - want)) < 1e-13


def test_hill_of_a_linear_time_invariant_field_gives_its_eigenvalues():
    A = np.array([[0.0, 1.0], [-2.0, -0.3]])
    H, w = 4, 1.7
    J = w * basis.derivative(H, 2) - np.kron(np.eye(2 * H + 1), A)
    r = hb.hill(J, H, 2, w)
    lam = np.linalg.eigvals(A)
    assert match_multipliers(r.exponents, lam) < 1e-12
    assert np.allclose(np.sort(np.linalg.eigvals(r.monodromy)),
                       np.sort(np.exp(lam * 2 * math.pi / w)), atol=1e-12)


# -- Jacobian against finite differences --------------------------------------------------------
@pytest.mark.parametrize("case", ["stop", "gear", "relay"])
def test_jacobian_matches_central_differences(case):
    """The analytic Jacobian (moving switching phases included for the relay's jump) against
    central differences of the residual, at a non-solution with switching."""
    model, H = {"stop": (nlvib(1.0), 8), "gear": (geardyn.GearModel.seed_study(Omega=0.61), 6),
                "relay": (Relay(), 7)}[case]
    system = hb.build_system(model, H)
    rng = np.random.default_rng(3)
    start = fitted_guess(model, (1.0, -0.5), H) if case == "gear" else None
    z = hb.solve(model, H, start).z + 0.02 * rng.standard_normal(system.size)
    ev = evaluate(system, z)
    assert ev.ok and ev.crossings.shape[0] >= 2
    Jfd = fd_jacobian(system, z)
    assert np.max(np.abs(ev.jac - Jfd)) < 1e-6 * (1 + np.max(np.abs(ev.jac)))
    if case == "relay":
        assert system.jumps
        # without the moving-switch term the Jacobian is wrong by the jump's share
        from geardyn.hb.residual import _moving_switches

        B = _moving_switches(system, z, ev.crossings, ev.intervals)
        assert np.max(np.abs(B)) > 1e-2


def test_discontinuous_field_agrees_with_shooting_and_its_saltation():
    """The relay's multipliers include the saltation of the jump: Hill (with the moving-switch
    term) against the exact monodromy of shooting."""
    sol = hb.solve(Relay(), H=40)
    c = check(sol)
    assert c.converged and c.stable_agrees
    assert c.multiplier_error < 5e-3
    assert c.state_error < 5e-3


# -- the switching phases ------------------------------------------------------------------------
def test_surface_roots_match_dense_sampling():
    rng = np.random.default_rng(7)
    H = 9
    th = np.linspace(0.0, 2 * np.pi, 200001)
    phi = basis.basis_values(th, H)
    for trial in range(30):
        c = rng.standard_normal(2 * H + 1) / (1.0 + np.arange(2 * H + 1)) ** 1.5
        c[0] = rng.uniform(-0.5, 0.5)
        out_t, out_d = np.empty((1, 2 * H + 2)), np.empty((1, 2 * H + 2), np.int64)
        cnt = np.zeros(1, np.int64)
        assert surface_roots(c[None, :].copy(), np.zeros(1), out_t, out_d, cnt) == ROOTS_OK
        v = phi @ c
        changes = np.flatnonzero((v[1:] > 0) != (v[:-1] > 0))
        assert cnt[0] == len(changes), trial
        roots = out_t[0, :cnt[0]]
        assert np.allclose(roots, th[changes], atol=2 * (th[1] - th[0]))
        vals = basis.basis_values(roots, H) @ c
        assert np.max(np.abs(vals), initial=0.0) < 1e-13
        assert np.all(out_d[0, :cnt[0]] == np.where(v[changes + 1] > 0, 1, -1))


def test_near_tangency_is_resolved_and_exact_tangency_is_no_switch():
    """cos(theta) - (1 - e): two roots 2 sqrt(2 e) apart, found down to e = 1e-10; at e = 0
    (a tangency, within the stated tolerance) no switch."""
    H = 3
    for e, want in ((1e-4, 2), (1e-10, 2), (0.0, 0), (-1e-6, 0)):
        c = np.zeros((1, 2 * H + 1))
        c[0, 0], c[0, 1] = -(1.0 - e), 1.0
        t, dd, cnt = np.empty((1, 8)), np.empty((1, 8), np.int64), np.zeros(1, np.int64)
        surface_roots(c, np.zeros(1), t, dd, cnt)
        assert cnt[0] == want, e
        if want:
            half = math.acos(1.0 - e)
            assert np.allclose(np.sort(np.minimum(t[0, :2], 2 * np.pi - t[0, :2])), half,
                               rtol=1e-6)


# -- shooting check --------------------------------------------------------------------------
def test_error_against_shooting_falls_with_H():
    errs = [check(hb.solve(nlvib(1.0), H=H)) for H in (3, 10, 20, 40)]
    state = [c.state_error for c in errs]
    assert all(c.converged and c.stable_agrees for c in errs)
    assert all(a > 1.5 * b for a, b in zip(state, state[1:], strict=False))
    assert state[-1] < 1e-3
    assert errs[-1].multiplier_error < 1e-5
    # the truncation estimate tracks the true error within a factor 3 at H >= 10
    for c in errs[1:]:
        assert c.state_error / 3 < c.solution.estimate < 3 * c.state_error


def test_gear_pair_impacting_orbit_agrees_with_shooting():
    """Interval A of the seed (phi = pi, b = 0.6): the impacting 1-1-0 orbit from a guess near
    it; HB at H = 20 against the exact orbit."""
    g = geardyn.GearModel.seed_study(Omega=0.61)
    exact = geardyn.shoot(g, (1.0, -0.5), period=1)
    assert exact.label == "1-1-0"
    # a crude start: the 5-harmonic fit of the exact orbit, embedded into 20 harmonics
    guess = basis.embed(fitted_guess(g, exact.y0, 5), 5, 20, 2)
    sol = hb.solve(g, H=20, guess=guess)
    c = check(sol)
    assert sol.converged and c.converged and c.orbit.label == "1-1-0"
    assert c.state_error < 5e-3 and c.multiplier_error < 1e-3 and c.stable_agrees


# -- observables -------------------------------------------------------------------------------
def test_observables_against_dense_samples():
    sol = hb.solve(nlvib(1.2), H=12)
    th = np.linspace(0, 2 * np.pi, 100001)
    x = basis.evaluate(sol.z, 12, 2, th)[:, 0]
    assert abs(sol.observable(0, "max") - x.max()) < 1e-9
    assert abs(sol.observable(0, "min") - x.min()) < 1e-9
    assert abs(sol.observable(0, "rms") - np.sqrt(np.mean(x[:-1] ** 2))) < 1e-9
    c1 = 2 * np.mean(x[:-1] * np.exp(-1j * th[:-1]))
    assert abs(sol.observable(0, "harmonic", 1) - abs(c1)) < 1e-9


# -- bad input --------------------------------------------------------------------------------
def test_bad_input_is_refused_with_the_rule():
    m = nlvib()
    with pytest.raises(ValueError, match="H >= 1"):
        hb.solve(m, H=0)
    with pytest.raises(TypeError, match="integer"):
        hb.solve(m, H=2.5)
    with pytest.raises(ValueError, match="max_memory"):
        hb.solve(m, H=200_000)
    with pytest.raises(ValueError, match="resets"):
        hb.solve(ImpactPair(), H=5)
    with pytest.raises(ValueError, match="Omega > 0"):
        hb.solve(m.replace(Omega=-1.0), H=5)
    with pytest.raises(ValueError, match="coefficients"):
        hb.solve(m, H=5, guess=np.zeros(3))
    with pytest.raises(ValueError, match="measure"):
        hb.solve(m, H=3).observable(0, "peak")


def test_newton_failure_is_a_status_not_an_exception():
    sol = hb.solve(nlvib(1.0), H=10, max_iter=1)
    assert not sol.converged and "no convergence" in sol.message


def test_period_two_series_of_a_period_one_orbit():
    """Harmonics of Omega / 2: the period-1 orbit embedded is a period-2 solution (Newton
    accepts it at once), its Hill multipliers are the squares of the period-1 ones (to the
    Hill truncation error of 10 harmonics of Omega, about 2e-3 here), and shooting with
    period = 2 agrees."""
    one = hb.solve(nlvib(1.0), H=10)
    two = hb.solve(nlvib(1.0), H=20, period=2, guess=one)
    assert two.converged and two.iterations == 0 and two.period == 2
    assert match_multipliers(two.multipliers, one.multipliers ** 2) < 5e-3
    c = check(two)
    assert c.converged and c.multiplier_error < 5e-3 and c.state_error < 1e-2

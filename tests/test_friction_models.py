"""The shipped friction models: ``coulomb_oscillator`` (Den Hartog's closed form, hand-written
fields with and without stops) and ``clutch_drivetrain`` (hand-written fields, an independent
event-driven ``solve_ivp`` integration of its non-stop motion), their rest states, their
parameters' rules, and their use from the command line and study files."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import geardyn
from geardyn.cli.main import run
from geardyn.flow import orbit_flow, strobe_flow
from geardyn.kernels.pwl import flow as K
from geardyn.models import (
    ClutchDrivetrain,
    CoulombOscillator,
    LinearField,
    PiecewiseLinearModel,
    Reset,
    Surface,
    coulomb_oscillator,
    shipped_models,
)
from geardyn.study.spec import model_settings
from support.cli import check_usage_error


# -- hand-written fields ---------------------------------------------------------------------------
@dataclass(frozen=True)
class HandCoulomb(PiecewiseLinearModel):
    """x'' + 2 zeta x' + x + mu sign(x') = offset + P cos(Omega tau), stops at +-gap."""

    zeta: float = 0.0
    mu: float = 0.2
    P: float = 1.0
    Omega: float = 0.7
    offset: float = 0.0
    gap: float = 1.0
    restitution: float = 0.8
    stop_stiffness: float = 0.0
    stops: int = 0

    dimension = 2
    state_names = ("x", "v")

    def _sides(self):
        return {0: (), 1: (1,), -1: (-1,), 2: (1, -1)}[self.stops]

    def surfaces(self):
        return [Surface((0.0, 1.0), 0.0)] + [Surface((1.0, 0.0), s * self.gap)
                                             for s in self._sides()]

    def field(self, signs):
        if self.stops == 2 and signs[1] > 0 and signs[2] < 0:
            return None                      # x > gap and x <= -gap
        k, g0 = 1.0, self.offset - self.mu * signs[0]
        for s, sg in zip(self._sides(), signs[1:], strict=True):
            if sg == s:                      # beyond the stop
                if self.stop_stiffness == 0.0:
                    return None
                k += self.stop_stiffness
                g0 += self.stop_stiffness * s * self.gap
        return LinearField(A=[np.array([[0.0, 1.0], [-k, -2 * self.zeta]])],
                           g=[np.array([0.0, g0]), np.array([0.0, self.P])])

    def resets(self):
        if self.stop_stiffness > 0.0:
            return []
        return [Reset(i, -s, self.restitution) for i, s in enumerate(self._sides(), start=1)]


@dataclass(frozen=True)
class HandDrivetrain(PiecewiseLinearModel):
    """The clutch drivetrain's equations written out (state (y, x, vy, vx))."""

    J: float = 4.0
    spring: float = 0.5
    capacity: float = 0.05
    b: float = 0.5
    zeta: float = 0.05
    load: float = 0.1
    amplitude: float = 1.0
    Omega: float = 2.0

    dimension = 4
    state_names = ("y", "x", "vy", "vx")

    def surfaces(self):
        return [Surface((1, 0, 0, 0), self.b), Surface((1, 0, 0, 0), -self.b),
                Surface((0, 0, -1, 1), 0.0)]

    def field(self, signs):
        up, down, slip = signs
        if up > 0 and down < 0:
            return None
        contact = 1.0 if (up > 0 or down < 0) else 0.0
        e = self.b if up > 0 else -self.b
        k, J, T = self.spring, self.J, self.capacity * slip
        A0 = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                       [-contact - k, k, -2 * self.zeta, 0], [k / J, -k / J, 0, 0]])
        g0 = np.array([0, 0, contact * e + T, (self.load - T) / J])
        g1 = np.array([0, 0, 0, self.amplitude / J])
        return LinearField(A=[A0], g=[g0, g1])


def _same_description(a, b):
    da, db = a.description, b.description
    np.testing.assert_array_equal(da.normals, db.normals)
    np.testing.assert_array_equal(da.offsets, db.offsets)
    np.testing.assert_array_equal(da.signs, db.signs)
    np.testing.assert_array_equal(da.resets, db.resets)
    k = min(da.harmonics.shape[1], db.harmonics.shape[1])
    assert da.harmonics.shape[0] == db.harmonics.shape[0]
    assert np.abs(da.harmonics[:, :k] - db.harmonics[:, :k]).max() <= 1e-15
    assert not np.any(da.harmonics[:, k:]) and not np.any(db.harmonics[:, k:])


COULOMB_CASES = [
    dict(),
    dict(zeta=0.05, mu=0.3, offset=0.2, Omega=1.3),
    dict(stops=2, gap=1.2, restitution=0.7),
    dict(stops=1, gap=0.8, stop_stiffness=15.0, offset=0.1),
    dict(stops=-1, gap=0.9, restitution=0.5, zeta=0.02),
    dict(stops=2, gap=0.7, stop_stiffness=8.0),
]


@pytest.mark.parametrize("params", COULOMB_CASES, ids=[str(c) for c in COULOMB_CASES])
def test_coulomb_oscillator_against_hand_written_fields(params):
    built, hand = CoulombOscillator(**params), HandCoulomb(**params)
    _same_description(built, hand)
    assert built.resets() == hand.resets()
    rng = np.random.default_rng(7)
    lo = -built.gap if built.stops in (-1, 2) and built.stop_stiffness == 0.0 else -2.0
    hi = built.gap if built.stops in (1, 2) and built.stop_stiffness == 0.0 else 2.0
    states = np.column_stack([rng.uniform(lo, hi, 24), rng.uniform(-1.5, 1.5, 24)])
    ra, rb = strobe_flow(built, states, 1), strobe_flow(hand, states, 1)
    np.testing.assert_array_equal(ra.status, rb.status)
    ok = ra.status == 0
    assert ok.sum() >= 6
    assert np.abs(ra.y[ok] - rb.y[ok]).max() <= 1e-12


def test_clutch_drivetrain_against_hand_written_fields():
    params = dict(J=3.0, spring=0.7, capacity=0.05, b=0.4, zeta=0.04, load=0.15,
                  amplitude=0.9, Omega=1.8)
    built, hand = ClutchDrivetrain(**params), HandDrivetrain(**params)
    assert built.description.n_regions == 6
    d_b, d_h = built.description, hand.description
    np.testing.assert_array_equal(d_b.signs, d_h.signs)
    assert np.abs(d_b.harmonics[:, :2] - d_h.harmonics).max() <= 1e-15
    rng = np.random.default_rng(11)
    states = rng.uniform(-0.8, 0.8, (16, 4))
    ra, rb = strobe_flow(built, states, 1), strobe_flow(hand, states, 1)
    ok = (ra.status == 0) & (rb.status == 0)
    assert ok.sum() >= 8
    assert np.abs(ra.y[ok] - rb.y[ok]).max() <= 1e-12


# -- Den Hartog (1931) -----------------------------------------------------------------------------
def _turning_amplitude(model, y0):
    """|x| where the orbit crosses v = 0 (its turning points), from geardyn's event log."""
    _, _, st, log, _ = orbit_flow(model, np.asarray(y0, dtype=float), 1, log_capacity=64)
    assert int(st.status) == 0
    cross = log[log[:, 1] == K.EV_CROSSING]
    assert len(cross) == 2 and np.all(cross[:, 2] == 0)
    return np.abs(cross[:, 4])


@pytest.mark.parametrize("Omega, mu", [(0.6, 0.3), (0.7, 0.2), (0.8, 0.15), (2.0, 0.05),
                                       (3.0, 0.02)])
def test_non_stop_motion_has_den_hartogs_amplitude(Omega, mu):
    P = 1.0
    V = 1.0 / (1.0 - Omega ** 2)
    U = math.sin(math.pi / Omega) / (Omega * (1.0 + math.cos(math.pi / Omega)))
    X = P * math.sqrt(V ** 2 - (mu * U / P) ** 2)
    model = coulomb_oscillator(mu=mu, P=P, Omega=Omega)
    orbit = geardyn.shoot(model, [abs(V), 0.0])
    assert orbit.converged and orbit.label == "1-1" and orbit.sticking == 0
    amp = _turning_amplitude(model, orbit.y0)
    assert np.abs(amp - X).max() <= 1e-9       # both turning points, x = +X and x = -X


def test_monodromy_carries_the_friction_saltation():
    """Liouville with the field's jump across v = 0: det M = exp(-2 zeta T) * prod over the
    crossings of (n.f+) / (n.f-), the normal rates on either side written out here; the
    Lyapunov exponents sum to ln|det M| / T."""
    model = coulomb_oscillator(mu=0.15, P=1.0, Omega=0.75, zeta=0.03, offset=0.1)
    orbit = geardyn.shoot(model, [1.8, 0.0])
    assert orbit.converged and orbit.sticking == 0
    _, _, st, log, _ = orbit_flow(model, orbit.y0, 1, log_capacity=64)
    det = math.exp(-2 * 0.03 * model.period)
    cross = log[log[:, 1] == K.EV_CROSSING]
    assert len(cross) == 2
    for tau, x in zip(cross[:, 0], cross[:, 4], strict=True):
        a = -x + 0.1 + math.cos(0.75 * tau)          # v' at v = 0 without friction
        direction = 1.0 if a > 0 else -1.0           # v rises through 0 where a > 0
        det *= (a - direction * 0.15) / (a + direction * 0.15)
    assert abs(np.linalg.det(orbit.monodromy) - det) <= 1e-10
    exps = geardyn.flow.lyapunov_flow(model, orbit.y0, periods=40, transient=0)
    exps = exps[0] if isinstance(exps, tuple) else exps
    assert abs(np.sum(exps) * model.period - math.log(abs(det))) <= 1e-9


def test_a_diagram_over_the_friction_level():
    model = coulomb_oscillator(mu=0.1, Omega=0.7, zeta=0.1)
    ds = geardyn.bifurcation_diagram(model, "mu", np.array([0.05, 0.15]), transient=150,
                                     record=4, sweeps=("up",))
    assert list(ds.label.values[:, 0]) == ["1-1", "1-1"] and np.all(ds.status.values == 0)


# -- the drivetrain's non-stop motion against solve_ivp --------------------------------------------
def _drivetrain_reference(p, x0):
    """One period of the drivetrain, integrated by solve_ivp from its own right-hand side, with
    its own event logic: the mode (contact side, slip sign) switches at each crossing of
    y = +-b or of zero slip, each event armed in the direction that leaves the current mode."""
    b, k, J = p["b"], p["spring"], p["J"]

    def rhs(t, s, contact, slip):
        y, x, vy, vx = s
        f = y - contact * b if contact else 0.0
        torque = p["capacity"] * slip
        return [vy, vx, -2 * p["zeta"] * vy - f + k * (x - y) + torque,
                (p["load"] + p["amplitude"] * math.cos(p["Omega"] * t) - k * (x - y)
                 - torque) / J]

    def ev_up(t, s, *_):
        return s[0] - b

    def ev_down(t, s, *_):
        return s[0] + b

    def ev_slip(t, s, *_):
        return s[3] - s[2]

    for ev in (ev_up, ev_down, ev_slip):
        ev.terminal = True
    y, _, vy, vx = x0
    contact = 1 if y > b else (-1 if y <= -b else 0)
    slip = 1.0 if vx - vy > 0 else -1.0
    t, s, T = 0.0, np.asarray(x0, dtype=float), 2 * math.pi / p["Omega"]
    for _ in range(100):
        ev_up.direction = -1 if contact == 1 else 1
        ev_down.direction = 1 if contact == -1 else -1
        ev_slip.direction = -1 if slip > 0 else 1
        sol = solve_ivp(rhs, (t, T), s, args=(contact, slip), method="DOP853", rtol=1e-13,
                        atol=1e-14, events=(ev_up, ev_down, ev_slip))
        if sol.status == 0:
            return sol.y[:, -1]
        which = next(i for i, te in enumerate(sol.t_events) if len(te))
        t, s = sol.t_events[which][0], sol.y_events[which][0]
        if which == 2:
            slip = -slip
        elif which == 0:
            contact = 1 if contact == 0 else 0
        else:
            contact = -1 if contact == 0 else 0
    raise AssertionError("too many events")


def test_clutch_drivetrain_non_stop_orbit_against_solve_ivp():
    model = ClutchDrivetrain()    # the defaults slip both ways every period
    p = {f: getattr(model, f) for f in model.parameters}
    orbit = geardyn.shoot(model, model.static_equilibrium)
    assert orbit.converged and orbit.stable and orbit.sticking == 0
    ref = _drivetrain_reference(p, orbit.y0)
    assert np.abs(ref - orbit.y0).max() <= 1e-9


# -- rest states -----------------------------------------------------------------------------------
def test_rest_states_are_the_friction_free_balance():
    # x + mu sign(x') = offset: rest on |x - offset| <= mu, reported at its centre x = offset
    assert CoulombOscillator(offset=0.3).static_equilibrium == pytest.approx((0.3, 0.0))
    # an offset beyond the rigid upper stop: resting on the stop
    assert CoulombOscillator(offset=1.5, stops=1, gap=1.0).static_equilibrium == \
        pytest.approx((1.0, 0.0))
    # a soft stop: x + k (x - gap) = offset
    assert CoulombOscillator(offset=1.5, stops=2, gap=1.0, stop_stiffness=4.0) \
        .static_equilibrium == pytest.approx((1.1, 0.0))
    # the drivetrain under its mean load: f_b(y) = load, spring (x - y) = load
    d = ClutchDrivetrain(load=0.2, spring=0.5, b=0.4)
    assert d.static_equilibrium == pytest.approx((0.6, 1.0, 0.0, 0.0))


# -- parameters and bad input ----------------------------------------------------------------------
@pytest.mark.parametrize("cls, change, match", [
    (CoulombOscillator, dict(mu=-0.1), r"CoulombOscillator.mu = -0.1 violates the rule mu >= 0"),
    (CoulombOscillator, dict(stops=3), r"CoulombOscillator.stops = 3 must be 0"),
    (CoulombOscillator, dict(gap=0.0), r"CoulombOscillator.gap = 0.0 violates the rule gap > 0"),
    (CoulombOscillator, dict(restitution=1.2), r"restitution = 1.2 violates"),
    (ClutchDrivetrain, dict(capacity=-0.5), r"ClutchDrivetrain.capacity = -0.5 violates the "
     r"rule capacity >= 0"),
    (ClutchDrivetrain, dict(J=0.0), r"ClutchDrivetrain.J = 0.0 violates the rule J > 0"),
])
def test_bad_parameters_name_the_field(cls, change, match):
    with pytest.raises(ValueError, match=match):
        cls(**change)


def test_shipped_and_on_the_command_line(capsys):
    assert shipped_models()["coulomb_oscillator"] is CoulombOscillator
    assert shipped_models()["clutch_drivetrain"] is ClutchDrivetrain
    code = run(["orbit", "--model", "coulomb_oscillator", "--set", "mu=0.2", "--omega", "0.7",
                "--guess", "1.9,0", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["converged"] and data["label"] == "1-1"
    orbit = geardyn.shoot(CoulombOscillator(mu=0.2, Omega=0.7), [1.9, 0.0])
    assert np.abs(np.array(data["y0"]) - orbit.y0).max() <= 1e-12
    code = run(["orbit", "--model", "clutch_drivetrain", "--set", "capacity=0.05,amplitude=1",
                "--omega", "2", "--guess", "0.6,0.74,-0.05,0.01", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["converged"] and data["label"] == "1-0-0-1"
    line = check_usage_error(capsys, ["orbit", "--model", "clutch_drivetrain", "--set",
                                      "capacity=-1"])
    assert "capacity" in line and "capacity >= 0" in line


def test_study_model_table():
    tab = model_settings("coulomb_oscillator", {"mu": 0.1, "stops": 2, "gap": 1.5})
    assert tab["class"] == "CoulombOscillator" and tab["parameters"]["stops"] == 2
    with pytest.raises(ValueError, match=r"mu = -1.0 violates"):
        model_settings("coulomb_oscillator", {"mu": -1.0})


def test_the_worked_example_of_the_docs():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "models.md").read_text()
    section = text.split("## Building a model from mechanical parts")[1]
    code = section.split("```python\n")[1].split("```")[0]
    namespace = {}
    exec(compile(code, "docs/models.md", "exec"), namespace)
    orbit, branch = namespace["orbit"], namespace["branch"]
    assert orbit.converged and orbit.label == "1-1" and orbit.stable
    assert abs(namespace["X"] - namespace["X_den_hartog"]) <= 1e-9
    assert branch.end_reason.startswith("reached stop") and len(branch) >= 5

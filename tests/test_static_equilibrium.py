"""``PiecewiseLinearModel.static_equilibrium``: the generic default (the equilibrium of the mean,
zeroth-harmonic field in the region that contains it, or the state sticking on a stop that the
mean force presses into) against GearModel's own formula, closed forms and the models that have
none; the entry points (flow, CLI simulate, run_up) that start from it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from geardyn import GearModel
from geardyn.models import (
    ImpactPair,
    LateralTorsionalGear,
    LinearField,
    MultiHarmonicGear,
    OneSidedStop,
    PiecewiseLinearModel,
    Reset,
    Surface,
    TwoClearance,
)

GENERIC = PiecewiseLinearModel.static_equilibrium.fget


@pytest.mark.parametrize("changes", [{}, {"Wm": 0.4, "beta_deg": 0.0}, {"Wm": -0.2},
                                     {"Wm": 0.05, "b": 0.0}, {"chi": 0.3, "We": 0.5, "b": 1.1},
                                     {"Wm": -0.3, "beta_deg": 35.0, "b": 0.2}])
def test_generic_rule_gives_the_gear_pairs_own_value(changes):
    m = GearModel.seed_study(**changes)
    own = m.static_equilibrium
    generic = GENERIC(m)
    assert isinstance(generic, tuple) and len(generic) == 2
    assert max(abs(a - b) for a, b in zip(generic, own, strict=True)) < 1e-14
    # the multi-harmonic gear has no formula of its own: the generic rule gives the same state
    mh = MultiHarmonicGear(zeta=m.zeta, Wm=m.Wm, beta_deg=m.beta_deg, b=m.b, Omega=m.Omega,
                           stiffness=((m.chi, 0.0), (0.05, 1.0)), error=((m.We, m.phi),))
    assert max(abs(a - b) for a, b in zip(mh.static_equilibrium, own, strict=True)) < 1e-14


def test_generic_rule_gives_the_lateral_torsional_pairs_own_value():
    m = LateralTorsionalGear(Omega=0.5, c1=0.05, c2=0.05)
    assert np.allclose(GENERIC(m), m.static_equilibrium, rtol=0, atol=1e-13)


@pytest.mark.parametrize("gap, expected", [(0.63, 0.0), (0.0, 0.0),
                                           (-0.4, 20.0 * -0.4 / (1.5 + 20.0))])
def test_one_sided_stop_closed_form(gap, expected):
    # y'' + c y' + k y + ks H(y - gap)(y - gap) = a cos: at rest k y + ks (y - gap)^+ = 0
    m = OneSidedStop(stiffness=1.5, stop_stiffness=20.0, gap=gap, amplitude=0.7)
    y, v = m.static_equilibrium
    assert abs(y - expected) < 1e-15 and v == 0.0


def test_two_clearance_closed_form():
    # both clearances closed (y1 > b1, y2 > b2): the 2x2 static balance
    m = TwoClearance()
    k12, k2 = m.k12, m.k2
    a = np.array([[1.0 + k12, -k12], [-k12, k2 + k12]])
    y1, y2 = np.linalg.solve(a, [m.F1 + m.b1, m.F2 + k2 * m.b2])
    assert y1 > m.b1 and y2 > m.b2
    assert np.allclose(m.static_equilibrium, (y1, 0.0, y2, 0.0), rtol=0, atol=1e-14)


@dataclass(frozen=True)
class BouncingPair(ImpactPair):
    """The impact pair with restitution but no sticking declared: impacts never end in sticking."""

    def resets(self):
        return [Reset(0, +1, self.restitution, sticking=False),
                Reset(1, -1, self.restitution, sticking=False)]


def test_models_without_an_isolated_equilibrium_are_a_clear_error():
    # rattle between rigid stops without sticking: the free flight has no rest point under a
    # force ...
    with pytest.raises(ValueError, match="no static equilibrium"):
        _ = BouncingPair(force=0.1).static_equilibrium
    # ... and a whole segment of rest points without one (with or without sticking)
    for cls in (ImpactPair, BouncingPair):
        with pytest.raises(ValueError, match="not isolated"):
            _ = cls(force=0.0).static_equilibrium
    # 'has none' is also an AttributeError, so getattr(model, name, default) falls back
    assert not hasattr(BouncingPair(force=0.1), "static_equilibrium")
    assert getattr(ImpactPair(), "static_equilibrium", "origin") == "origin"
    # the gear pair without load rests anywhere inside the backlash
    mh = MultiHarmonicGear(Wm=0.0)
    with pytest.raises(ValueError, match="not isolated"):
        _ = mh.static_equilibrium


def test_several_equilibria_are_a_clear_error():
    @dataclass(frozen=True)
    class Bistable(PiecewiseLinearModel):
        """y'' + y' + y = 2 sign(y) (rest points y = -2 and y = +2)."""

        Omega: float = 1.0
        dimension = 2
        state_names = ("y", "v")

        def surfaces(self):
            return [Surface((1.0, 0.0), 0.0, "y = 0")]

        def field(self, signs):
            return LinearField(A=[np.array([[0.0, 1.0], [-1.0, -1.0]])],
                               g=[np.array([0.0, 2.0 * signs[0]]), np.array([0.0, 0.1])])

    with pytest.raises(ValueError, match="several") as exc:
        _ = Bistable().static_equilibrium
    assert "y = -2" in str(exc.value) and "y = 2" in str(exc.value)


# -- sticking rest points ---------------------------------------------------------------------
@pytest.mark.parametrize("changes", [{}, {"damping": 0.0}, {"lower": -0.3, "upper": 2.5},
                                     {"harmonics": ((1, 2.0, 0.5), (3, 0.1, -0.2))},
                                     {"harmonics": ()}])
@pytest.mark.parametrize("force", [0.2, -0.2, 1e-3])
def test_impact_pair_rests_on_the_stop_that_the_mean_force_presses_into(changes, force):
    # y'' + c y' = F + harmonics between the stops: the free flight has no rest point, the
    # mean force F presses the mass onto one stop, where it sticks (y on the stop, v = 0)
    m = ImpactPair(force=force, **changes)
    y, v = m.static_equilibrium
    assert v == 0.0
    assert y == (m.upper if force > 0 else m.lower)
    # on the lower stop the -1 side (undeclared) gives way to the free region beside it
    assert m.description.region_of((y, v)) == 0
    assert m.static_equilibrium == GENERIC(m)


def _stop_oscillator(force, stiffness=1.0, split=None):
    """y'' + y' + stiffness y = force with a sticking rigid stop at y = 1 reached from below;
    with ``split`` the field below y = split is y'' + y' + y + 1 = 0 (a rest point at -1)."""

    @dataclass(frozen=True)
    class StopOscillator(PiecewiseLinearModel):
        Omega: float = 1.0
        dimension = 2
        state_names = ("y", "v")

        def surfaces(self):
            return [Surface((1.0, 0.0), 1.0, "stop")] + (
                [] if split is None else [Surface((1.0, 0.0), split, "split")])

        def field(self, signs):
            if signs[0] > 0:
                return None
            if split is not None and signs[1] < 0:
                return LinearField(A=[np.array([[0.0, 1.0], [-1.0, -1.0]])],
                                   g=[np.array([0.0, -1.0])])
            return LinearField(A=[np.array([[0.0, 1.0], [-stiffness, -1.0]])],
                               g=[np.array([0.0, force]), (np.array([0.0, 0.3]), None)])

        def resets(self):
            return [Reset(0, -1, 0.5)]

    return StopOscillator()


def test_a_free_rest_point_and_a_sticking_one_are_several():
    # above y = 0 a force 1 without spring presses onto the stop y = 1; below y = 0 a spring
    # holds the mass at y = -1: two rest states
    with pytest.raises(ValueError, match="several") as exc:
        _ = _stop_oscillator(1.0, stiffness=0.0, split=0.0).static_equilibrium
    text = str(exc.value)
    assert "y = -1" in text and "y = 1, v = 0) sticking on surface 0 (stop)" in text


def test_zero_normal_acceleration_on_the_stop_is_the_free_rest_point():
    # y'' + y' + y = F below a stop at y = 1: F < 1 rests freely at y = F, F > 1 sticks on
    # the stop; F = 1 (the degenerate case: the mean acceleration on the stop is zero) is the
    # free field's rest point on the surface, counted once
    assert _stop_oscillator(0.5).static_equilibrium == (0.5, 0.0)
    assert _stop_oscillator(1.5).static_equilibrium == (1.0, 0.0)
    assert _stop_oscillator(1.0).static_equilibrium == (1.0, 0.0)


@pytest.mark.parametrize("F1, sticks", [(0.5, True), (-0.5, False)])
def test_sticking_rest_point_of_a_four_state_model(F1, sticks):
    # two masses, the first between a spring coupling (k = 2) and a rigid stop y1 = 1; the
    # second on a spring to ground: y1'' = -c v1 + k (y2 - y1) + F1,
    # y2'' = -c v2 - k (y2 - y1) - y2 + F2
    k, F2 = 2.0, 0.5

    @dataclass(frozen=True)
    class StoppedPair(PiecewiseLinearModel):
        Omega: float = 1.0
        dimension = 4
        state_names = ("y1", "v1", "y2", "v2")

        def surfaces(self):
            return [Surface((1.0, 0.0, 0.0, 0.0), 1.0, "stop")]

        def field(self, signs):
            if signs[0] > 0:
                return None
            a = np.array([[0.0, 1.0, 0.0, 0.0], [-k, -0.1, k, 0.0],
                          [0.0, 0.0, 0.0, 1.0], [k, 0.0, -k - 1.0, -0.1]])
            return LinearField(A=[a], g=[np.array([0.0, F1, 0.0, F2])])

        def resets(self):
            return [Reset(0, -1, 0.7)]

    x = StoppedPair().static_equilibrium
    if sticks:
        # on the stop, both velocities 0, the second mass balanced: y2 = (F2 + k) / (1 + k);
        # the first presses up: k (y2 - 1) + F1 > 0
        y2 = (F2 + k) / (1.0 + k)
        assert k * (y2 - 1.0) + F1 > 0
        assert np.allclose(x, (1.0, 0.0, y2, 0.0), rtol=0, atol=1e-15) and x[0] == 1.0
    else:
        # the free rest point y2 = F1 + F2, y1 = y2 + F1 / k lies below the stop
        assert np.allclose(x, (F1 + F2 + F1 / k, 0.0, F1 + F2, 0.0), rtol=0, atol=1e-15)


@pytest.mark.parametrize("force", [0.3, -0.3])
def test_the_flow_starts_sticking_from_the_rest_state_on_the_stop(force):
    from geardyn.flow import strobe_flow

    # the harmonic (0.1) never outweighs the mean force: the mass stays on the stop
    m = ImpactPair(force=force, harmonics=((1, 0.1, 0.0),))
    x0 = m.static_equilibrium
    r = strobe_flow(m, x0, periods=3)
    assert int(r.status) == 0 and int(r.stats.sticking) == 1
    stop = m.upper if force > 0 else m.lower
    assert r.y[0] == stop and r.y[1] == 0.0


@pytest.mark.parametrize("force", [1.5, -1.5, 0.2])
def test_cli_simulate_starts_the_impact_pair_on_its_stop(capsys, force):
    import json

    from geardyn.cli.main import run

    code = run(["simulate", "--model", "impact_pair", "--set", f"force={force}", "--transient",
                "0", "--periods", "2", "--samples", "16", "--section", "4", "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    data = json.loads(cap.out)
    m = ImpactPair(force=force)
    stop = m.upper if force > 0 else m.lower
    assert data["y0"] == list(m.static_equilibrium) and "origin" not in cap.err
    assert data["y0"][1] == 0.0 and abs(data["y0"][0] - stop) < 1e-15
    assert data["status"] == "ok" and data["sticking"] >= 1
    if abs(force) > 1.0:
        # the mean force outweighs the harmonic (amplitude 1): the mass never leaves the stop
        assert all(abs(y - stop) < 1e-15 for y in data["ranges"]["y"])
        # (it impacts at tau = 0 with zero speed and sticks at once)
        assert max(abs(v) for v in data["ranges"]["v"]) < 1e-290


def test_run_up_starts_the_impact_pair_on_its_stop():
    from geardyn.runup import SpeedRamp, run_up

    # run_up's default start (getattr(model, "static_equilibrium", origin)) is now the stop
    m = ImpactPair(force=1.5)
    r = run_up(m, SpeedRamp(1.0, 1.05, 0.002))
    assert r.status == 0 and r.states[0].tolist() == [1.0, 0.0]
    # the mean force outweighs the harmonic: the mass stays on the upper stop throughout
    assert np.all(r.x_max == 1.0) and np.all(r.x_min == 1.0)
    assert np.all(r.states == [1.0, 0.0])


@pytest.mark.parametrize("force", [1.5, -1.5])
def test_a_state_resting_on_either_stop_restarts(force):
    """A state exactly on a stop belongs to the surface's -1 side, which for the lower stop
    (reached from its +1 side) is undeclared: the flow takes the declared +1 side there, so
    a period's end state sticking on the lower stop is mapped on (it was 'an undeclared
    region'), and run_up chains its periods from it."""
    from geardyn.flow import strobe_flow
    from geardyn.runup import SpeedRamp, run_up

    m = ImpactPair(force=force)
    stop = m.upper if force > 0 else m.lower
    first = strobe_flow(m, (0.5 * stop, 0.0), 5)
    assert int(first.status) == 0 and first.y.tolist() == [stop, 0.0]
    again = strobe_flow(m, first.y, 2)
    assert int(again.status) == 0 and again.y.tolist() == [stop, 0.0]
    assert m.description.region_of(first.y) >= 0
    r = run_up(m, SpeedRamp(1.0, 1.05, 0.002), y0=first.y)
    assert r.status == 0 and np.all(r.states == [stop, 0.0])

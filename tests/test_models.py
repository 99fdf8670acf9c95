"""The model interface: every shipped model on the generic flow against the solve_ivp reference,
the seed gear pair's generic path against its hand-unrolled fast path, Liouville with resets,
finite differences of the monodromy, the Lyapunov sum rule, impact laws with sticking, and bad
model descriptions."""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import geardyn
from geardyn.flow import orbit_flow, strobe_flow
from geardyn.kernels.pwl import flow as K
from geardyn.models import (
    ImpactPair,
    LinearField,
    MultiHarmonicGear,
    OneSidedStop,
    PiecewiseLinearModel,
    Reset,
    Surface,
    TwoClearance,
    impact_pair,
    one_sided_stop,
)
from geardyn.reference import reference_flow

MODELS = {
    "gear_seed": (geardyn.GearModel.seed_study(Omega=0.61), [0.3, -0.9]),
    "multi_harmonic_gear": (MultiHarmonicGear(stiffness=((0.1, 0.3), (0.05, 1.0)),
                                              error=((0.15, math.pi), (0.05, 0.2)),
                                              contact_damping=True), [0.8, 0.1]),
    "one_sided_stop": (one_sided_stop(0.1, 1.0, 20.0, 0.63, 1.0, 1.0), [0.2, 0.5]),
    "impact_pair": (impact_pair(0.05, 0.0, [(1, 1.0, 0.0), (2, 0.0, 0.3)], -0.3, 0.3, 0.6, 0.8),
                    [0.1, 0.2]),
    "two_clearance": (TwoClearance(), [0.3, 0.1, -0.2, 0.4]),
}


@pytest.mark.parametrize("name", list(MODELS))
def test_generic_flow_matches_reference(name):
    model, y0 = MODELS[name]
    x, phi, crossings, sticking = reference_flow(model, y0, 2)
    res = strobe_flow(model, y0, 2, monodromy=True)
    assert res.status == 0
    np.testing.assert_array_equal(res.stats.crossings, crossings)
    assert res.stats.crossings.sum() > 0  # every case switches
    assert np.abs(res.y - x).max() <= 1e-9
    assert np.abs(res.monodromy - phi).max() <= 1e-6 * max(1.0, np.abs(phi).max())


@pytest.mark.parametrize("omega", [0.61, 1.2, 1.5])
def test_seed_generic_path_equals_fast_path(omega):
    model = geardyn.GearModel.seed_study(Omega=omega)
    y0 = np.random.default_rng(1).uniform([-1.5, -1.5], [2.5, 1.5], size=(4000, 2))
    fast = geardyn.strobe(model, y0, periods=1, monodromy=True)
    gen = strobe_flow(model, y0, 1, monodromy=True)
    assert np.abs(fast.y - gen.y).max() <= 1e-13
    assert np.abs(fast.monodromy - gen.monodromy).max() <= 1e-11
    np.testing.assert_array_equal(fast.p, gen.stats.crossings[:, 0, 1])
    np.testing.assert_array_equal(fast.q, gen.stats.crossings[:, 1, 0])
    np.testing.assert_allclose(fast.y1_max, gen.stats.s_max[:, 0] + model.b, atol=1e-12)


def test_seed_orbit_labels_through_the_interface():
    model = geardyn.GearModel.seed_study(Omega=0.61)
    for guess, label in [((0.8, 0.0), "1-0-0"), ((1.0, -0.5), "1-1-0"), ((0.3, -0.9), "1-1-1")]:
        fast = geardyn.shoot(model, guess)
        gen = geardyn.shooting.shoot_model(model, guess)
        assert fast.label == gen.label == label
        assert np.abs(fast.y0 - gen.y0).max() <= 1e-10
        np.testing.assert_allclose(np.sort_complex(fast.multipliers),
                                   np.sort_complex(gen.multipliers), atol=1e-9)


def _impacts(model, stats):
    return sum(int(stats.crossings[i, 1 if s < 0 else 0])
               for i in range(model.description.n_surfaces)
               for s in (-1, 1) if model.description.resets[i, 0 if s < 0 else 1] >= 0)


RATTLE = ImpactPair(force=0.0, harmonics=((1, 1.0, 0.0),), restitution=0.8, lower=-1.0,
                    upper=1.0, Omega=1.0)


@pytest.mark.parametrize("name", ["rattle", "one_sided_stop", "two_clearance", "gear_seed"])
def test_liouville_on_shot_orbits(name):
    """det M = exp(int tr A dtau) * prod det S; tr A is constant in these models and an impact
    with restitution r contributes det S = r^2."""
    model, guess = (RATTLE, [0.5, 0.5]) if name == "rattle" else MODELS[name]
    orbit = geardyn.shooting.shoot_model(model, guess, 1)
    assert orbit.converged, orbit.message
    tr = model.description.mean_trace(0)
    n_imp = _impacts(model, orbit)
    r = model.restitution if isinstance(model, ImpactPair) else 1.0
    expected = math.exp(tr * model.period) * r ** (2 * n_imp)
    assert abs(np.linalg.det(orbit.monodromy) - expected) <= 1e-10 * max(1.0, expected)
    assert abs(np.prod(orbit.multipliers).real - expected) <= 1e-9


@pytest.mark.parametrize("name", list(MODELS))
def test_monodromy_against_central_differences(name):
    model, y0 = MODELS[name]
    y0 = np.asarray(y0, dtype=float)
    res = strobe_flow(model, y0, 1, monodromy=True)
    eps = 1e-6
    fd = np.empty_like(res.monodromy)
    for j in range(len(y0)):
        e = np.zeros(len(y0))
        e[j] = eps
        fd[:, j] = (strobe_flow(model, y0 + e, 1).y - strobe_flow(model, y0 - e, 1).y) / (2 * eps)
    assert np.abs(fd - res.monodromy).max() <= 1e-5 * max(1.0, np.abs(fd).max())


def test_impact_pair_orbit_multipliers_with_saltation():
    model = RATTLE
    orbit = geardyn.shoot(model, [0.5, 0.5], 1)
    assert orbit.converged and orbit.stable
    assert orbit.label == "1-1-2"
    eps = 1e-6
    fd = np.empty((2, 2))
    for j in range(2):
        e = np.zeros(2)
        e[j] = eps
        fd[:, j] = (strobe_flow(model, orbit.y0 + e, 1).y
                    - strobe_flow(model, orbit.y0 - e, 1).y) / (2 * eps)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(fd)),
                               np.sort_complex(orbit.multipliers), atol=1e-5)
    # without the saltation matrix the monodromy would be the free flight's: det exp(-c T)
    assert abs(np.linalg.det(orbit.monodromy) - math.exp(-0.05 * 2 * math.pi) * 0.8 ** 6) < 1e-10


def test_chatter_ends_in_sticking_and_release_is_exact():
    """Pressed by force -0.5 + 0.7 cos(tau) onto the lower stop, the mass chatters, sticks, and
    is released exactly where the applied force turns away: cos(tau) = 5/7."""
    model = ImpactPair(force=-0.5, harmonics=((1, 0.7, 0.0),), restitution=0.5, lower=-0.5,
                       upper=0.5, Omega=1.0)
    x, _, stats, log, _ = orbit_flow(model, [0.1, 0.2], 3, log_capacity=100_000)
    assert stats.status == 0
    assert stats.sticking == 2 and stats.chatter_cut == 2
    releases = log[log[:, 1] == K.EV_RELEASE][:, 0]
    expected = [4 * math.pi - math.acos(5 / 7), 6 * math.pi - math.acos(5 / 7)]
    np.testing.assert_allclose(releases, expected, atol=1e-12)
    xr, _, crossings, sticking, ev = reference_flow(model, [0.1, 0.2], 3, events=True)
    assert sticking == 2
    # how many impacts of a chatter sequence are resolved before its accumulation point depends
    # on the resolution (the reference's 1e-6 against the kernels' window); the rest agrees
    np.testing.assert_array_equal(ev["isolated"], stats.isolated_crossings)
    assert stats.chatter.tolist() == [2, 0]
    np.testing.assert_allclose(log[log[:, 1] == K.EV_STICK][:, 0], ev["stick"], atol=1e-8)
    assert np.abs(xr - x).max() <= 1e-9


def test_sticking_orbit_is_found_and_labelled():
    model = ImpactPair(force=-0.5, harmonics=((1, 0.7, 0.0),), restitution=0.5, lower=-0.5,
                       upper=0.5, Omega=1.0)
    x = geardyn.strobe(model, [0.1, 0.2], 20).y
    orbit = geardyn.shoot(model, x, 1)
    assert orbit.converged, orbit.message
    assert orbit.sticking == 1 and orbit.stable
    assert orbit.label.startswith("1-") and orbit.crossings[0, 0] > 3
    # the stuck phase forgets the state: M has rank < 2 (a multiplier 0)
    assert abs(np.linalg.det(orbit.monodromy)) < 1e-12


def test_lyapunov_sum_rule_for_four_states():
    model = TwoClearance(Omega=1.3)
    ex, status = geardyn.flow.lyapunov_flow(model, [0.3, 0.1, -0.2, 0.4], periods=300,
                                           transient=50)
    assert status == 0 and ex.shape == (4,)
    assert abs(ex.sum() - (-2 * model.zeta1 - 2 * model.zeta2)) <= 1e-10
    assert np.all(np.diff(ex) <= 0)


def test_lyapunov_sum_rule_with_impacts():
    """Resets add 2 ln r per impact to ln|det M|, so sum(lambda) = -c + 2 ln(r) impacts/time."""
    model = RATTLE
    orbit = geardyn.shoot(model, [0.5, 0.5], 1)
    ex, status = geardyn.flow.lyapunov_flow(model, orbit.y0, periods=200, transient=0)
    assert status == 0
    expected = -model.damping + 2 * math.log(model.restitution) * 3 / model.period
    assert abs(ex.sum() - expected) <= 1e-10


def test_b_zero_gear_is_linear_on_the_generic_path():
    model = geardyn.GearModel.seed_study(b=0.0, Omega=0.61)
    res = strobe_flow(model, [0.0, 0.0], 1)
    assert res.status == 0 and np.abs(res.y).max() > 1e-3
    np.testing.assert_allclose(res.y, geardyn.strobe(model, [0.0, 0.0], 1).y, atol=1e-12)


def test_four_state_many_states_against_reference():
    model = TwoClearance()
    rng = np.random.default_rng(3)
    for y0 in rng.uniform(-1, 1, size=(4, 4)):
        x, phi, crossings, _ = reference_flow(model, y0, 1)
        res = strobe_flow(model, y0, 1, monodromy=True)
        np.testing.assert_array_equal(res.stats.crossings, crossings)
        assert np.abs(res.y - x).max() <= 1e-9


# -- a user-defined model, as in docs/models.md --------------------------------------------------
def test_user_model_from_the_docs_runs():
    text = open(__file__.replace("tests/test_models.py", "docs/models.md")).read()
    code = text.split("```python\n")[1].split("```")[0]
    namespace = {}
    exec(compile(code, "docs/models.md", "exec"), namespace)
    orbit = namespace["orbit"]
    assert orbit.converged and orbit.label == "1-1-1"  # n, then one count per surface
    model = namespace["model"]
    assert abs(np.prod(orbit.multipliers).real - math.exp(-model.damping * model.period)) < 1e-10


# -- bad descriptions -----------------------------------------------------------------------------
def _model(surfaces, field, resets=(), d=2):
    @dataclass(frozen=True)
    class Bad(PiecewiseLinearModel):
        Omega: float = 1.0
        dimension = d
        state_names = tuple(f"x{i}" for i in range(d))

        def surfaces(self):
            return surfaces

        def field(self, signs):
            return field(signs)

        def resets(self):
            return list(resets)

    return Bad


def _free(signs):
    return LinearField(A=[np.array([[0.0, 1.0], [-1.0, -0.1]])], g=[np.zeros(2)])


@pytest.mark.parametrize("surfaces, field, resets, match", [
    ([Surface((1.0, 0.0, 0.0), 0.0)], _free, (), "normal must have 2 entries"),
    ([Surface((0.0, 0.0), 0.0)], _free, (), "finite and nonzero"),
    ([Surface((1.0, 0.0), 0.0)],
     lambda s: LinearField(A=[np.ones((3, 3))]), (), r"A\[0\] must have shape \(2, 2\)"),
    ([Surface((1.0, 0.0), 0.0)],
     lambda s: LinearField(A=[np.array([[0.0, np.nan], [0.0, 0.0]])]), (), "must be finite"),
    ([Surface((1.0, 0.0), 0.0)], _free, (Reset(0, 1, 1.5),), "does not map the surface"),
    ([Surface((1.0, 0.0), 0.0)], _free, (Reset(0, 1, -0.2),), "does not map the surface"),
    ([Surface((1.0, 0.0), 0.0)], _free, (Reset(3, 1, 0.5),), "names surface 3"),
    ([Surface((1.0, 1.0), 0.0)], _free, (Reset(0, 1, 0.5),), "unit normal"),
    ([Surface((1.0, 0.0), 0.0)], lambda s: None, (), "at least one region"),
])
def test_bad_model_description_is_refused_at_construction(surfaces, field, resets, match):
    with pytest.raises(ValueError, match=match):
        _model(surfaces, field, resets)()


def test_bad_parameters_are_refused():
    with pytest.raises(TypeError, match="unknown ImpactPair parameter"):
        ImpactPair().replace(gap=1.0)
    with pytest.raises(ValueError, match="restitution"):
        ImpactPair(restitution=1.2)
    with pytest.raises(ValueError, match="Omega"):
        OneSidedStop(Omega=0.0)
    with pytest.raises(ValueError, match="must be finite"):
        OneSidedStop(gap=float("nan"))
    with pytest.raises(ValueError, match="sum of"):
        MultiHarmonicGear(stiffness=((0.7, 0.0), (0.5, 0.0)))
    with pytest.raises(ValueError, match=r"shape \(4,\) or \(n, 4\)"):
        geardyn.strobe(TwoClearance(), [0.0, 0.0])
    with pytest.raises(TypeError, match="complex"):
        geardyn.strobe(OneSidedStop(), np.array([0.1 + 1j, 0.0]))
    assert ImpactPair().replace(restitution=0.5).restitution == 0.5


def test_simulate_any_model_dense_and_exact():
    """Dense output of the generic flow: the samples at tau = kT equal the map on its own grid,
    the stops are never passed, and the event log carries impacts and sticking."""
    model = ImpactPair(force=-0.5, harmonics=((1, 0.7, 0.0),), restitution=0.5, lower=-0.5,
                       upper=0.5, Omega=1.0)
    tr = geardyn.simulate(model, [0.1, 0.2], 3, samples_per_period=64)
    assert tr.status == 0 and tr.y.shape == (3 * 64 + 1, 2)
    np.testing.assert_allclose(tr.poincare[1:], geardyn.strobe(model, [0.1, 0.2], 3,
                                                              record=3).poincare, atol=1e-12)
    assert tr.y[:, 0].min() >= model.lower - 1e-12 and tr.y[:, 0].max() <= model.upper + 1e-12
    kinds = set(tr.events[:, 1].astype(int))
    assert {K.EV_IMPACT, K.EV_STICK, K.EV_RELEASE} <= kinds


def test_resources_are_checked_for_any_model():
    with pytest.raises(ValueError, match="max_memory"):
        geardyn.strobe(TwoClearance(Omega=1e-6), [0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="max_work"):
        geardyn.strobe(TwoClearance(), [0.0, 0.0, 0.0, 0.0], periods=10**12)
    with pytest.raises(ValueError, match="max_work"):
        geardyn.flow.lyapunov_flow(TwoClearance(), [0.0, 0.0, 0.0, 0.0], periods=10**12)
    with pytest.raises(ValueError, match="max_memory"):
        geardyn.simulate(OneSidedStop(), [0.0, 0.0], 10**6, samples_per_period=8192)


# -- the optimised generic kernels against stored outputs of the plain ones ----------------------
#: outputs of the generic flow as committed in 39a8a45..501d8ce (before the workspace / surface
#: table rewrite of kernels/pwl/flow.py), written by ``python tests/test_models.py``; the
#: impact_pair statistics were updated deliberately when s_min / s_max came to include the event
#: states (an impacted stop's extremum is 0; tests/test_flow_extrema.py), nothing else changed;
#: impact_pair outputs were updated again with the exact contact bookkeeping of issue 18: 9 of
#: its 200 states stick on the lower stop and are released, and the stored outputs had kept
#: them on the stop by a storm of ~4000 zero-speed impacts after the release (the solve_ivp
#: reference and the kernels now agree that the mass leaves the stop; chatter sequences are
#: accumulated instead of cut); the other four models are unchanged
STORED_FLOW = Path(__file__).parent / "data" / "pwl_flow_outputs.npz"
STORED_MODELS = ("gear_seed", "multi_harmonic_gear", "one_sided_stop", "impact_pair",
                 "two_clearance")


def _flow_outputs(model, y0):
    """Batch map over 2 periods with monodromies and statistics, and the event logs (kind,
    surface, tau, state) of 8 single trajectories over 2 periods."""
    res = strobe_flow(model, y0, 2, monodromy=True, record=2)
    st = np.concatenate([res.stats.crossings.reshape(len(y0), -1), res.stats.s_min,
                         res.stats.s_max, res.stats.grazing, res.stats.status[:, None]], axis=1)
    logs = np.concatenate([orbit_flow(model, y, 2)[3] for y in y0[:8]])
    return {"y": res.y, "poincare": res.poincare, "monodromy": res.monodromy, "stats": st,
            "logs": logs}


def _stored_states(name):
    model, y0 = MODELS[name]
    rng = np.random.default_rng(sum(map(ord, name)))
    return model, np.asarray(y0) + rng.uniform(-0.6, 0.6, size=(200, model.dimension))


@pytest.mark.parametrize("name", STORED_MODELS)
def test_generic_flow_equals_stored_outputs(name):
    """200 random states of every shipped model (single-, multi-surface, impacts, sticking,
    undeclared regions): states, monodromies, statistics and event logs as the generic kernels
    gave them before their optimisation, to 1e-13 (they are in fact bitwise equal)."""
    model, y0 = _stored_states(name)
    got = _flow_outputs(model, y0)
    with np.load(STORED_FLOW) as stored:
        for key, value in got.items():
            want = stored[f"{name}/{key}"]
            assert value.shape == want.shape, key
            scale = np.maximum(1.0, np.abs(np.nan_to_num(want, posinf=0.0, neginf=0.0)))
            diff = np.abs(value - want) / scale
            assert np.array_equal(np.isnan(value), np.isnan(want)), key
            assert np.nanmax(diff, initial=0.0) <= 1e-13, key


@pytest.mark.parametrize("name", STORED_MODELS)
def test_batch_turning_steps_equal_resolved_steps(name):
    """Without an event log (the batch) a step where only the surfaces of one normal turn goes
    through ``turning_step``; with a log (``orbit_flow``) every such step is resolved by
    ``resolve_step_ws``: the same end states and statistics, bitwise, over one period."""
    model, y0 = _stored_states(name)
    y0 = y0[:100]
    res = strobe_flow(model, y0, 1)
    for j, y in enumerate(y0):
        x, _, st, log, _ = orbit_flow(model, y, 1, monodromy=False)
        assert np.array_equal(x, res.y[j])
        for key in ("crossings", "s_min", "s_max", "grazing", "sticking", "status"):
            assert np.array_equal(getattr(st, key), getattr(res.stats, key)[j]), key


if __name__ == "__main__":  # rewrite the stored outputs (only for a deliberate change of results)
    STORED_FLOW.parent.mkdir(exist_ok=True)
    outputs = {name: _flow_outputs(*_stored_states(name)) for name in STORED_MODELS}
    np.savez_compressed(STORED_FLOW, **{f"{name}/{key}": value for name, out in outputs.items()
                                        for key, value in out.items()})

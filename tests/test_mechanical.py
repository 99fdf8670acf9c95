"""The mechanical model builder (``geardyn.models.mechanical``): it reproduces the shipped
hand-written models map for map, its fields satisfy the equation of motion evaluated directly,
phased harmonics are expanded correctly (a phase shift is a time shift), unreachable regions
are dropped, parameters are named fields, and bad input is refused naming the field."""

from __future__ import annotations

import json
import math
import pickle
from dataclasses import dataclass

import numpy as np
import pytest

import geardyn
from geardyn.continuation.problem import ModelProblem, problem_from_attrs
from geardyn.flow import orbit_flow, sample_flow, strobe_flow
from geardyn.kernels.pwl import flow as K
from geardyn.models import (
    Clearance,
    Clutch,
    Force,
    Friction,
    ImpactPair,
    LinearField,
    Modulation,
    MultiHarmonicGear,
    OneSidedStop,
    PiecewiseLinearModel,
    Spring,
    Stop,
    Surface,
    TwoClearance,
    mechanical,
    model_class,
)

RNG_SEED = 20261224


def _maps_agree(a, b, states, perm=None, periods=1, tol=1e-11):
    """``a``'s map on ``states`` equals ``b``'s on the same states (``perm``: the state order of
    ``a`` in terms of ``b``'s coordinates), monodromies included, to rounding."""
    pa = states if perm is None else states[:, perm]
    ra = strobe_flow(a, pa, periods, monodromy=True)
    rb = strobe_flow(b, states, periods, monodromy=True)
    assert np.all(ra.status == 0) and np.all(rb.status == 0)
    yb, mb = rb.y, rb.monodromy
    if perm is not None:
        yb = yb[:, perm]
        mb = mb[:, perm][:, :, perm]
    scale = 1.0 + np.abs(yb).max()
    assert np.abs(ra.y - yb).max() <= tol * scale
    assert np.abs(ra.monodromy - mb).max() <= 1e3 * tol * (1.0 + np.abs(mb).max())
    np.testing.assert_array_equal(ra.stats.crossings, rb.stats.crossings)


# -- the builder reproduces hand-written models -------------------------------------------------
@pytest.mark.parametrize("draw", range(3))
def test_one_sided_stop_is_a_spring_element(draw):
    rng = np.random.default_rng(RNG_SEED + draw)
    p = dict(damping=rng.uniform(0.02, 0.3), stiffness=rng.uniform(0.5, 1.5),
             stop_stiffness=rng.uniform(5, 30), gap=rng.uniform(0.2, 1.0),
             amplitude=rng.uniform(0.3, 1.5), Omega=rng.uniform(0.5, 1.6),
             phase=rng.uniform(-3, 3))
    hand = OneSidedStop(**p)
    built = mechanical([[1.0]], [[p["damping"]]], [[p["stiffness"]]],
                       forcing=[Force("q1", p["amplitude"], phase=p["phase"])],
                       elements=[Spring("q1", p["gap"], p["stop_stiffness"])],
                       Omega=p["Omega"])
    assert built.description.n_regions == 2
    _maps_agree(built, hand, rng.uniform(-1.5, 1.5, (24, 2)))


@pytest.mark.parametrize("draw", range(2))
def test_two_clearance_is_two_clearance_elements(draw):
    rng = np.random.default_rng(RNG_SEED + 10 + draw)
    p = dict(zeta1=rng.uniform(0.02, 0.1), zeta2=rng.uniform(0.02, 0.1),
             chi=rng.uniform(0.0, 0.3), b1=rng.uniform(0.2, 0.8), b2=rng.uniform(0.1, 0.5),
             k2=rng.uniform(1, 3), k12=rng.uniform(0.2, 1), F1=rng.uniform(-0.2, 0.2),
             F2=rng.uniform(-0.1, 0.1), amplitude=rng.uniform(0.2, 0.8),
             Omega=rng.uniform(0.6, 1.5))
    hand = TwoClearance(**p)
    k12 = p["k12"]
    built = mechanical(
        np.eye(2), np.diag([2 * p["zeta1"], 2 * p["zeta2"]]), [[k12, -k12], [-k12, k12]],
        forcing=[Force("y1", p["F1"], order=0), Force("y2", p["F2"], order=0),
                 Force("y1", p["amplitude"])],
        elements=[Clearance("y1", p["b1"], 1.0, modulation=((p["chi"], 0.0),)),
                  Clearance("y2", p["b2"], p["k2"])],
        names=("y1", "y2", "v1", "v2"), Omega=p["Omega"])
    assert built.description.n_regions == 9 == hand.description.n_regions
    # built state (y1, y2, v1, v2) = hand state (y1, v1, y2, v2)[perm]
    _maps_agree(built, hand, rng.uniform(-1.0, 1.0, (16, 4)), perm=[0, 2, 1, 3])


@pytest.mark.parametrize("contact_damping", [False, True])
def test_gear_dead_zone_with_phased_harmonics(contact_damping):
    rng = np.random.default_rng(RNG_SEED + 20 + contact_damping)
    stiff = ((0.15, 0.7), (0.05, -1.2))
    error = ((0.1, 2.0), (0.04, 0.3))
    hand = MultiHarmonicGear(zeta=0.05, Wm=0.12, beta_deg=15.0, b=0.4, Omega=1.1,
                             stiffness=stiff, error=error, contact_damping=contact_damping)
    cb, c = hand.cos_beta, 2 * 0.05 * hand.cos_beta
    built = mechanical(
        [[1.0]], [[0.0 if contact_damping else c]], [[0.0]],
        forcing=[Force("y1", 0.12, order=0)] + [
            Force("y1", we * (j * 1.1) ** 2, order=j, phase=phi)
            for j, (we, phi) in enumerate(error, start=1)],
        elements=[Clearance("y1", 0.4, cb, damping=c if contact_damping else 0.0,
                            modulation=stiff)],
        names=("y1", "y2"), Omega=1.1)
    _maps_agree(built, hand, rng.uniform(-1.0, 1.0, (24, 2)))


def test_impact_pair_is_two_rigid_stops():
    rng = np.random.default_rng(RNG_SEED + 30)
    hand = ImpactPair(damping=0.05, force=0.1, harmonics=((1, 0.8, 0.3),), lower=-1.0,
                      upper=1.0, restitution=0.7, Omega=1.3)
    built = mechanical([[1.0]], [[0.05]], [[0.0]],
                       forcing=[Force("y", 0.1, order=0),
                                Force("y", math.hypot(0.8, 0.3), phase=math.atan2(-0.3, 0.8))],
                       elements=[Stop("y", -1.0, 0.7, side=-1), Stop("y", 1.0, 0.7)],
                       names=("y", "v"), Omega=1.3)
    assert built.resets() == hand.resets()
    assert built.description.n_regions == 1
    states = np.column_stack([rng.uniform(-0.9, 0.9, 16), rng.uniform(-0.5, 0.5, 16)])
    ra = strobe_flow(built, states, 2, monodromy=True)
    rb = strobe_flow(hand, states, 2, monodromy=True)
    ok = (ra.status == 0) & (rb.status == 0)
    assert ok.sum() >= 12
    assert np.abs(ra.y[ok] - rb.y[ok]).max() <= 1e-11
    assert np.abs(ra.monodromy[ok] - rb.monodromy[ok]).max() <= 1e-8


# -- the equation of motion, evaluated directly ----------------------------------------------------
M3 = np.array([[2.0, 0.3, 0.0], [0.3, 1.5, 0.0], [0.0, 0.0, 0.8]])
C3 = np.array([[0.1, -0.05, 0.0], [-0.05, 0.2, 0.0], [0.0, 0.0, 0.05]])
K3 = np.array([[2.0, -1.0, 0.0], [-1.0, 3.0, -0.5], [0.0, -0.5, 1.0]])
KMOD = np.array([[0.3, -0.3, 0.0], [-0.3, 0.3, 0.0], [0.0, 0.0, 0.0]])
C_CLEAR = np.array([1.0, -0.7, 0.0])
C_SPRING = np.array([0.4, 1.0, 0.0])
C_FRIC = np.array([0.0, 1.0, -1.0])


def _three_mass(Omega=0.9):
    return mechanical(
        M3, C3, K3,
        forcing=[Force("q1", 0.2, order=0), Force([1.0, 0.5, 0.0], 0.7, phase=0.4),
                 Force("q3", 0.3, order=2, phase=-1.1)],
        stiffness=[Modulation(KMOD, 0.5, order=1, phase=0.9)],
        elements=[Clearance(C_CLEAR, 0.3, 1.5, damping=0.05, modulation=((0.2, 0.5), (0.1, 2.0))),
                  Spring(C_SPRING, -0.4, 4.0, side=-1, damping=0.02),
                  Friction(C_FRIC, 0.25, normal=0.8), Clutch("q1", 0.1),
                  Stop("q3", 1.0, 0.6)],
        Omega=Omega)


def _direct_residual(q, v, a, tau, Omega):
    """``M a + C v + K(tau) q + element forces - F(tau)``, written out independently."""
    w = Omega * tau
    force = (np.array([0.2, 0, 0]) + 0.7 * np.array([1.0, 0.5, 0.0]) * math.cos(w + 0.4)
             + np.array([0, 0, 0.3]) * math.cos(2 * w - 1.1))
    K = K3 + 0.5 * KMOD * math.cos(w + 0.9)
    res = M3 @ a + C3 @ v + K @ q - force
    s = C_CLEAR @ q
    k = 1.5 * (1 + 0.2 * math.cos(w + 0.5) + 0.1 * math.cos(2 * w + 2.0))
    if abs(s) > 0.3:
        res += C_CLEAR * (k * (s - math.copysign(0.3, s)) + 0.05 * (C_CLEAR @ v))
    s = C_SPRING @ q
    if s < -0.4:
        res += C_SPRING * (4.0 * (s + 0.4) + 0.02 * (C_SPRING @ v))
    res += C_FRIC * 0.25 * 0.8 * np.sign(C_FRIC @ v)
    res += np.array([1.0, 0, 0]) * 0.1 * np.sign(v[0])
    return res


def test_fields_satisfy_the_equation_of_motion():
    model = _three_mass()
    desc = model.description
    rng = np.random.default_rng(RNG_SEED + 40)
    checked = set()
    for _ in range(400):
        x = np.concatenate([rng.uniform(-1.2, 0.99, 3), rng.uniform(-1, 1, 3)])
        tau = rng.uniform(0, 20)
        r = desc.region_of(x)
        assert r >= 0
        checked.add(r)
        dx = desc.field_at(r, tau) @ np.append(x, 1.0)
        assert np.array_equal(dx[:3], x[3:])
        res = _direct_residual(x[:3], x[3:], dx[3:6], tau, model.Omega)
        assert np.abs(res).max() <= 1e-12 * (1 + np.abs(dx).max())
    # clearance (3 of 4 sign pairs), spring, friction, clutch on both sides; the stop's far side
    # and the clearance's (+, -) are unreachable
    assert desc.n_regions == 3 * 2 * 2 * 2 * 1 == len(checked)


def test_a_phase_shift_is_a_time_shift():
    """With every harmonic of order j shifted by j * phi (forcing, parametric stiffness and the
    clearance's modulation), the flow is the unshifted one delayed by phi / Omega."""
    Omega, n_steps, j = 0.9, 36, 7
    phi = 2 * math.pi * j / n_steps

    def build(shift):
        return mechanical(
            M3, C3, K3,
            forcing=[Force("q1", 0.2, order=0), Force([1.0, 0.5, 0.0], 0.7, phase=0.4 + shift),
                     Force("q3", 0.3, order=2, phase=-1.1 + 2 * shift)],
            stiffness=[Modulation(KMOD, 0.5, order=1, phase=0.9 + shift)],
            elements=[Clearance(C_CLEAR, 0.3, 1.5, modulation=((0.2, 0.5 + shift),
                                                              (0.1, 2.0 + 2 * shift))),
                      Spring(C_SPRING, -0.4, 4.0, side=-1)],
            Omega=Omega)

    base, shifted = build(0.0), build(phi)
    assert not np.allclose(base.description.harmonics, shifted.description.harmonics)
    x0 = np.array([0.4, -0.3, 0.2, 0.1, 0.5, -0.2])
    _, states, done, st, _ = sample_flow(base, x0, 2, n_steps=n_steps)
    assert done == 2 * n_steps and int(st.status) == 0
    y = strobe_flow(shifted, states[j], 1, n_steps=n_steps).y
    assert np.abs(y - states[j + n_steps]).max() <= 1e-11


def test_a_two_stage_gear_train_in_a_few_lines():
    """Three inertias (the output on a shaft of stiffness 1), two meshes with backlash on the
    relative coordinates, phased mesh stiffness and transmission-error harmonics: 16 sign
    vectors of which 7 are unreachable; the orbit's monodromy obeys Liouville,
    det = exp(-tr(M^-1 C) T) (a continuous field, no contact damping)."""
    J = np.diag([1.0, 1.5, 2.0])
    C = np.diag([0.05, 0.08, 0.1])
    mesh1, mesh2 = [1.0, -1.0, 0.0], [0.0, 1.0, -1.0]
    model = mechanical(
        J, C, np.diag([0.0, 0.0, 1.0]),
        forcing=[Force("q1", 0.1, order=0), Force(mesh1, 0.05, order=1, phase=0.3),
                 Force(mesh2, 0.03, order=2, phase=1.1)],
        elements=[Clearance(mesh1, 0.5, 1.0, modulation=((0.1, 0.0), (0.05, 0.4))),
                  Clearance(mesh2, 0.4, 1.6, modulation=((0.08, 2.0),))],
        Omega=1.3)
    assert model.description.n_regions == 9
    orbit = geardyn.shoot(model, model.static_equilibrium)
    assert orbit.converged
    det = np.linalg.det(orbit.monodromy)
    assert abs(det - math.exp(-np.trace(np.linalg.solve(J, C)) * model.period)) <= 1e-10


# -- regions ---------------------------------------------------------------------------------------
def test_unreachable_regions_are_dropped():
    gap0 = mechanical([[1.0]], [[0.1]], [[1.0]], elements=[Clearance("q1", 0.0)])
    assert sorted(map(tuple, gap0.description.signs)) == [(-1, -1), (1, 1)]
    # q1 > 1, q2 > 1 and q1 + q2 <= 1 is empty (decided by a linear program)
    tri = mechanical(np.eye(2), 0.1 * np.eye(2), np.eye(2),
                     elements=[Spring("q1", 1.0, 2.0), Spring("q2", 1.0, 2.0),
                               Spring([1.0, 1.0], 1.0, 3.0, side=-1)])
    signs = {tuple(s) for s in tri.description.signs}
    assert (1, 1, -1) not in signs and len(signs) == 7
    # a spring beyond a rigid stop is never engaged
    stop = mechanical([[1.0]], [[0.1]], [[1.0]],
                      elements=[Stop("q1", 1.0, 0.5), Spring("q1", 2.0, 5.0)])
    assert [tuple(s) for s in stop.description.signs] == [(-1, -1)]


def test_a_stop_on_a_scaled_direction_is_the_same_stop():
    # -2 q <= 1 is q >= -0.5: the lower stop at -0.5
    a = mechanical([[1.0]], [[0.1]], [[1.0]], elements=[Stop([-2.0], 1.0, 0.5)])
    b = mechanical([[1.0]], [[0.1]], [[1.0]], elements=[Stop("q1", -0.5, 0.5, side=-1)])
    assert a.surfaces()[0].normal == (1.0, 0.0) and a.surfaces()[0].offset == -0.5
    assert a.resets() == b.resets() == [geardyn.models.Reset(0, 1, 0.5)]
    np.testing.assert_array_equal(a.description.signs, b.description.signs)


# -- parameters ------------------------------------------------------------------------------------
def test_parameters_are_named_fields():
    model = mechanical([[1.0]], [[0.1]], [[1.0]],
                       forcing=[Force("x", "P"), Force("x", 0.2, order=2)],
                       elements=[Friction("x", "mu"), Stop("x", "b", 0.8),
                                 Stop("x", -1.0, 0.8, side=-1)],
                       parameters={"P": 1.0, "mu": 0.2, "b": 1.0}, Omega=0.7,
                       names=("x", "v"))
    assert model.parameters == ("Omega", "P", "force_phase1", "amplitude", "force_phase2",
                                "mu", "normal", "b", "restitution2", "position",
                                "restitution3")
    two = mechanical(np.eye(2), 0.1 * np.eye(2), np.eye(2),
                     stiffness=[Modulation([[1.0, 0.0], [0.0, 0.0]], 0.1)],
                     elements=[Clearance("q1", 0.3, modulation=((0.1, 0.0),)),
                               Clearance("q2", 0.2, 2.0, modulation=((0.2, 1.0),))])
    assert two.parameters == ("Omega", "amplitude", "phase", "gap1", "stiffness1", "damping1",
                              "chi1_1", "psi1_1", "gap2", "stiffness2", "damping2", "chi1_2",
                              "psi1_2")
    changed = model.replace(mu=0.35, b=1.2)
    assert changed.mu == 0.35 and changed.surfaces()[1].offset == 1.2
    desc = changed.description
    for r, signs in enumerate(desc.signs):   # the friction force -mu sign(v) in g0
        assert desc.harmonics[r, 0, 0, 1, 2] == -0.35 * signs[0]
    with pytest.raises(ValueError, match=r"Mechanical.mu \(elements\[0\] Friction.mu\) = -0.1 "
                                         r"violates the rule friction coefficient mu >= 0"):
        model.replace(mu=-0.1)
    # the class is importable by name: pickles, saved continuation problems and model_class
    name = f"{type(model).__module__}:{type(model).__qualname__}"
    assert model_class(name) is type(model)
    assert pickle.loads(pickle.dumps(model)) == model
    attrs = json.loads(json.dumps(ModelProblem(model, "mu").attrs()))
    assert problem_from_attrs(attrs).model == model
    from geardyn.basins.result import _model_attrs, _model_from_attrs

    assert _model_from_attrs(json.loads(json.dumps(_model_attrs(changed)))) == changed


def test_continuation_in_a_friction_level():
    """Den Hartog's non-stop motion of x'' + x + mu sign(x') = cos(0.7 tau), followed in mu:
    the amplitude along the branch is the closed form (the amplitude is |x| where the orbit
    crosses the friction surface v = 0, its turning points)."""
    model = mechanical([[1.0]], [[0.0]], [[1.0]], forcing=[Force("x", 1.0)],
                       elements=[Friction("x", "mu")], parameters={"mu": 0.1}, Omega=0.7,
                       names=("x", "v"))
    branch = geardyn.continuation(model, "mu", [1.9, 0.0], 0.3, step=0.02)
    mus = np.asarray(branch.values)
    assert len(mus) >= 5 and mus.max() >= 0.3 - 1e-9 and mus.min() <= 0.1 + 1e-9
    W = 0.7
    V, U = 1 / (1 - W * W), math.sin(math.pi / W) / (W * (1 + math.cos(math.pi / W)))
    for i, mu in enumerate(mus):
        X = math.sqrt(V * V - (mu * U) ** 2)
        assert abs(_turning_amplitude(model.replace(mu=float(mu)), branch.y0[i]) - X) <= 1e-9


def _turning_amplitude(model, y0):
    _, _, st, log, _ = orbit_flow(model, np.asarray(y0, dtype=float), 1, log_capacity=64)
    assert int(st.status) == 0
    cross = log[log[:, 1] == K.EV_CROSSING]
    assert len(cross) == 2
    return float(np.abs(cross[:, 4]).max())


# -- bad input -------------------------------------------------------------------------------------
def _mk(**kw):
    args = dict(M=[[1.0]], C=[[0.1]], K=[[1.0]])
    args.update(kw)
    return mechanical(args.pop("M"), args.pop("C"), args.pop("K"), **args)


BAD = [
    (dict(elements=[Friction("q1", -0.2)]), ValueError, r"Friction.mu\)? = -0.2 violates the rule "
     r"friction coefficient mu >= 0"),
    (dict(elements=[Clutch("q1", -1.0)]), ValueError, r"Clutch.capacity\)? = -1.0 violates the "
     r"rule capacity >= 0"),
    (dict(elements=[Friction("v1", 0.2)]), ValueError, r"'v1' is a velocity, not a "
     r"coordinate"),
    (dict(elements=[Friction([0.0, 1.0], 0.2)]), ValueError, r"Friction.direction has 2 "
     r"entries \(the state\); it must have 1"),
    (dict(elements=[Clearance([1.0, 0.0, 0.0], 0.2)]), ValueError, r"must have 1 entries"),
    (dict(elements=[Friction("z", 0.2)]), ValueError, r"'z' names no coordinate"),
    (dict(elements=[{"kind": "friction"}]), TypeError, r"elements\[0\] has an unknown element "
     r"kind dict"),
    (dict(elements=[Force("q1", 1.0)]), TypeError, r"unknown element kind Force"),
    (dict(M=[[1.0, 0.0]]), ValueError, r"M must be a square"),
    (dict(M=[[0.0]]), ValueError, r"M must be symmetric positive definite"),
    (dict(M=[[1.0, 0.5], [0.0, 1.0]], C=np.eye(2), K=np.eye(2)), ValueError,
     r"M must be symmetric positive definite; it is not symmetric"),
    (dict(M=[[1.0, 1.0], [1.0, 1.0]], C=np.eye(2), K=np.eye(2)), ValueError,
     r"M must be symmetric positive definite"),
    (dict(C=[[0.1, 0.0]]), ValueError, r"C must have shape \(1, 1\)"),
    (dict(K=[[np.inf]]), ValueError, r"K must be finite"),
    (dict(elements=[Spring("q1", math.nan, 1.0)]), ValueError, r"Spring.position\)? must be "
     r"finite"),
    (dict(elements=[Stop("q1", 1.0, 1.5)]), ValueError, r"0 <= restitution <= 1"),
    (dict(M=[[1.0, 0.2], [0.2, 1.0]], C=np.eye(2), K=np.eye(2),
          elements=[Stop("q1", 1.0, 0.5)]), ValueError, r"inertia is coupled"),
    (dict(elements=[Stop([1.0], 1.0, 0.5), Stop([1.0], 1.0, 0.5, side=0)]), ValueError,
     r"Stop.side = 0 must be one of \[-1, 1\]"),
    (dict(elements=[Clearance("q1", 0.2, modulation=((0.7, 0.0), (0.4, 1.0)))]), ValueError,
     r"sum \|chi_j\| < 1"),
    (dict(elements=[Friction("q1", "mu")]), ValueError, r"'mu' names no parameter"),
    (dict(elements=[Friction("q1", 0.1)], parameters={"nu": 1.0}), ValueError,
     r"parameters \['nu'\] are used by no element"),
    (dict(forcing=[Force("q1", 1.0, order=0, phase=0.3)]), ValueError, r"constant force "
     r"\(order 0\) and has no phase"),
    (dict(forcing=[Force("q1", 1.0, order=-1)]), ValueError, r"Force.order = -1 must be >= 0"),
    (dict(stiffness=[Modulation(np.eye(2))]), ValueError, r"stiffness\[0\] matrix must have "
     r"shape \(1, 1\)"),
    (dict(Omega=0.0), ValueError, r"Omega > 0"),
    (dict(elements=[Friction(["a"], 0.1)]), TypeError, r"elements\[0\] Friction.direction "
     r"must be a coordinate name or 1 real numbers"),
    (dict(forcing=[Force("q1", 1.0, order=1.5)]), TypeError, r"forcing\[0\] Force.order must "
     r"be an integer"),
]


@pytest.mark.parametrize("kw, exc, match", BAD, ids=[b[2][:40] for b in BAD])
def test_bad_input_is_refused_naming_the_field(kw, exc, match):
    with pytest.raises(exc, match=match):
        _mk(**kw)


def test_a_plain_dataclass_model_is_refused_at_construction():
    @dataclass
    class Mutable(PiecewiseLinearModel):
        Omega: float = 1.0

        dimension = 2
        state_names = ("y", "v")

        def surfaces(self):
            return [Surface((1.0, 0.0), 0.0)]

        def field(self, signs):
            return LinearField(A=[np.array([[0.0, 1.0], [-1.0, -0.1]])])

    with pytest.raises(TypeError, match=r"Mutable must be a frozen dataclass "
                                        r"\(@dataclass\(frozen=True\)\)"):
        Mutable()

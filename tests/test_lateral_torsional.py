"""The lateral-torsional gear pair on bearings (geardyn.models.LateralTorsionalGear): rigid
bearings reproduce the torsional gear pair (orbits, labels, multipliers and continuation events,
converging as 1/k), the generic flow against the solve_ivp reference, Liouville's formula on a
shot orbit with bearing clearances, continuation with bearing grazings, the axial option, and
bad parameters."""

import math

import numpy as np
import pytest

import geardyn
from geardyn.continuation import GearProblem
from geardyn.flow import strobe_flow
from geardyn.models import AxialLateralTorsionalGear, LateralTorsionalGear
from geardyn.reference import reference_flow

SEED = geardyn.GearModel.seed_study(Omega=0.61)


def _torsional(model):
    """The torsional orbit's state completed with bearings at rest (a shooting guess)."""
    return list(model) + [0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("guess, label", [((0.8, 0.0), "1-0-0"), ((1.0, -0.5), "1-1-0"),
                                          ((0.3, -0.9), "1-1-1")])
def test_rigid_bearings_reproduce_the_torsional_orbit(guess, label):
    """The bearings add their compliance 1/k1 + 1/k2 in series with the mesh's (u_i ~ -F / k_i),
    so the mesh coordinate's orbit differs from the torsional one by O(1/k): the error times k
    stays bounded (measured 0.06, 2.0 and 1.1 for the three orbits; <= 5 asserted) and falls
    tenfold per decade of k (first order)."""
    tors = geardyn.shoot(SEED, guess)
    assert tors.label == label
    errs = []
    for k in (1e3, 1e4, 1e5):
        m = LateralTorsionalGear(Omega=SEED.Omega, k1=k, k2=k)
        orbit = geardyn.shoot(m, _torsional(tors.y0))
        assert orbit.converged and orbit.label == label
        err = np.abs(orbit.y0[:2] - tors.y0).max()
        assert err * k <= 5.0
        # the bearings sit at their quasi-static deflection -+F/k
        assert np.abs(orbit.y0[2:]).max() <= 2.0 / k
        # the torsional multipliers are the two largest of the six (the bearing modes decay)
        mults = sorted(orbit.multipliers, key=abs)[-2:]
        np.testing.assert_allclose(np.sort_complex(np.asarray(mults)),
                                   np.sort_complex(tors.multipliers), atol=10.0 / k)
        errs.append(err)
    assert 8.0 < errs[0] / errs[1] < 12.0 and 8.0 < errs[1] / errs[2] < 12.0, errs


def test_continuation_events_approach_the_torsional_events():
    """GR1 and SN1 of the seed's b = 0.6 branch with stiff bearings (k = 30): the same events with
    the same labels, shifted towards lower Omega by less than the series-compliance estimate
    Omega (1/k1 + 1/k2) / 2 (measured: k dOmega = -0.224 and -0.37, converged in k to 1 %)."""
    tors_m = SEED.replace(Omega=0.64)
    guess = geardyn.shoot(tors_m, [0.8, 0.0])
    tors = geardyn.continuation(GearProblem(tors_m, "Omega"), None, guess.y0, 0.70)
    k = 30.0
    m = LateralTorsionalGear(Omega=0.64, k1=k, k2=k)
    br = geardyn.continuation(m, "Omega", geardyn.shoot(m, _torsional(guess.y0)), 0.70)
    assert [s.name for s in br.special_points] == [s.name for s in tors.special_points] == \
        ["GR1", "SN1"]
    for a, b in zip(tors.special_points, br.special_points, strict=True):
        assert (a.label_before, a.label_after) == (b.label_before, b.label_after)
        assert 0.0 < a.value - b.value <= a.value / k
        if b.kind == "SN":
            assert min(abs(z - 1.0) for z in b.multipliers) <= 1e-8


CLEAR = LateralTorsionalGear(Omega=0.61, c1=0.2, c2=0.1)
AXIAL = AxialLateralTorsionalGear(Omega=0.61, c1=0.05)


@pytest.mark.parametrize("model, kick", [(CLEAR, 0.5), (AXIAL, 0.2)])
def test_generic_flow_matches_reference(model, kick):
    y0 = np.array(model.static_equilibrium)
    y0[0] -= 0.6  # out of mesh contact
    y0[2] += kick  # across the pinion bearing's clearance
    x, phi, crossings, _ = reference_flow(model, y0, 2)
    res = strobe_flow(model, y0, 2, monodromy=True)
    assert res.status == 0
    np.testing.assert_array_equal(res.stats.crossings, crossings)
    assert crossings[2:].sum() > 0 and crossings[:2].sum() > 0  # bearing and mesh surfaces
    assert np.abs(res.y - x).max() <= 1e-9
    assert np.abs(res.monodromy - phi).max() <= 1e-6 * max(1.0, np.abs(phi).max())


@pytest.fixture(scope="module")
def clearance_orbit():
    m = LateralTorsionalGear(Omega=0.5, c1=0.05, c2=0.05)
    settled = strobe_flow(m, m.static_equilibrium, 200).y
    orbit = geardyn.shoot(m, settled)
    assert orbit.converged and orbit.label == "1-1-0-1-1-1-1"
    return m, orbit


def test_liouville_on_a_shot_orbit_with_bearing_clearances(clearance_orbit):
    """det M = exp(int tr A dtau); tr A = -(1 + mu1 + mu2) 2 zeta cos(beta) - 2 zeta_i
    sqrt(k_i mu_i) in contact, and the bearings' dead zones do not change it."""
    m, orbit = clearance_orbit
    tr = -(1 + m.mu1 + m.mu2) * 2 * m.zeta * m.cos_beta \
        - 2 * m.zeta1 * math.sqrt(m.k1 * m.mu1) - 2 * m.zeta2 * math.sqrt(m.k2 * m.mu2)
    assert abs(m.trace - tr) <= 1e-14
    for r in range(m.description.n_regions):
        assert abs(m.description.mean_trace(r) - tr) <= 1e-14
    expected = math.exp(tr * m.period)
    assert abs(np.linalg.det(orbit.monodromy) - expected) <= 1e-10 * expected
    assert abs(np.prod(orbit.multipliers).real - expected) <= 1e-9 * expected


def test_continuation_finds_a_bearing_grazing(clearance_orbit):
    """Past Omega = 0.545 the orbit stops crossing into the drive-side bearing clearance's far
    wall: a grazing of a bearing surface, located exactly."""
    m, orbit = clearance_orbit
    near = geardyn.shoot(m.replace(Omega=0.543), orbit.y0)
    start = geardyn.shoot(m.replace(Omega=0.5445), near.y0)
    assert near.converged and start.converged
    br = geardyn.continuation(m.replace(Omega=0.5445), "Omega", start, 0.5458)
    gr = [s for s in br.special_points if s.kind in ("GR", "GR-SN")]
    assert gr, [s.name for s in br.special_points]
    assert all(abs(s.grazing) <= 1e-9 for s in gr)
    assert any(s.label_before.lstrip("U").split("-")[3:] != s.label_after.lstrip("U").split("-")[3:]
               for s in gr)


def test_static_equilibrium_is_a_rest_point():
    for m in (CLEAR.replace(stiffness=((0.0, 0.0),), error=((0.0, 0.0),)),
              AXIAL.replace(stiffness=((0.0, 0.0),), error=((0.0, 0.0),))):
        y = np.array(m.static_equilibrium)
        np.testing.assert_allclose(strobe_flow(m, y, 3).y, y, atol=1e-12)


def test_axial_option_decouples_for_spur_gears():
    spur = LateralTorsionalGear(Omega=0.61, beta_deg=0.0, c2=0.1)
    axial = AxialLateralTorsionalGear(Omega=0.61, beta_deg=0.0, c2=0.1)
    y0 = np.array(spur.static_equilibrium) + 0.2
    a = strobe_flow(spur, y0, 3).y
    b = strobe_flow(axial, np.r_[y0, 0.0, 0.0, 0.0, 0.0], 3).y
    assert np.abs(a - b[:6]).max() <= 1e-12 and np.abs(b[6:]).max() == 0.0


def test_axial_force_uses_the_base_helix_angle_of_the_geometry():
    """Issue 22: the axial component of the normal mesh force is tan(beta_b) times the
    transverse one (tan(beta) is 7.3 % above it for Table 2).  The rest point of the model's mean
    field (solved here from its description, not from static_equilibrium): the radial bearing
    carries the transverse force Wm (u1 = -Wm / k1), the thrust bearing the axial force
    (z1 = -tan(beta_b) Wm / ka1), beta_b from the pair's ISO 21771 geometry."""
    from geardyn.gears import HelicalPair

    pair = HelicalPair.seed_table2()
    m = AxialLateralTorsionalGear(beta_deg=pair.beta_deg, alpha_n_deg=pair.alpha_n_deg,
                                  Wm=0.15, k1=2.0, ka1=3.0, stiffness=((0.0, 0.0),),
                                  error=((0.0, 0.0),))
    d = m.description
    x_guess = np.array(m.static_equilibrium)
    h = d.harmonics[d.region_of(x_guess), 0, 0]  # constant harmonic, augmented [[A, g], [0, 0]]
    x = np.linalg.solve(h[:10, :10], -h[:10, 10])
    ratio = (x[6] / m.ka1 ** -1) / (x[2] / m.k1 ** -1)
    assert ratio == pytest.approx(math.tan(pair.beta_b_rad), rel=1e-12)
    assert m.beta_b_deg == pytest.approx(pair.beta_b_deg, rel=1e-12)
    # tan(beta_b) = tan(beta) cos(alpha_t): tan(beta) is 1 / cos(alpha_t) - 1 = 7.3 % too high
    assert math.tan(pair.beta_rad) / ratio - 1 == pytest.approx(0.0733, abs=5e-4)
    assert ratio == pytest.approx(math.tan(pair.beta_rad) * math.cos(pair.alpha_t_rad),
                                  rel=1e-12)


@pytest.mark.parametrize("cls, changes, match", [
    (LateralTorsionalGear, {"k1": 0.0}, r"LateralTorsionalGear.k1 = 0.0 violates the rule k1 > 0"),
    (LateralTorsionalGear, {"k2": -1.0}, r"k2 = -1.0 violates the rule k2 > 0"),
    (AxialLateralTorsionalGear, {"ka1": 0.0}, r"ka1 = 0.0 violates the rule ka1 > 0"),
    (LateralTorsionalGear, {"mu1": 0.0}, r"mu1 = 0.0 violates the rule mu1 > 0"),
    (LateralTorsionalGear, {"c1": -0.1}, r"c1 = -0.1 violates the rule c1 >= 0"),
    (LateralTorsionalGear, {"stiffness": ((0.7, 0.0), (0.4, 1.0))},
     r"LateralTorsionalGear.stiffness: sum of \|chi_j\|"),
    (LateralTorsionalGear, {"error": ((math.nan, 0.0),)}, r"LateralTorsionalGear.error\[0\]"),
])
def test_bad_parameters_are_refused(cls, changes, match):
    with pytest.raises(ValueError, match=match):
        cls(**changes)


def test_lyapunov_sum_rule(clearance_orbit):
    """The six exponents sum to the constant tr A (Liouville per unit time)."""
    m, orbit = clearance_orbit
    ex, status = geardyn.flow.lyapunov_flow(m, orbit.y0, periods=200, transient=20)
    assert status == 0 and ex.shape == (6,)
    assert abs(ex.sum() - m.trace) <= 1e-10

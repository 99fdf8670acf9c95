"""Sliding bifurcations located by continuation (issue 18; ``continuation.sliding``), checked
against closed forms and an independent ``solve_ivp`` location.

Crossing-sliding of the forced Coulomb oscillator ``x'' + x + mu sign(x') = P cos(Omega t)``:
Den Hartog's (1931) non-stop motion has, over the half period ``T = pi / Omega`` in which
``x' < 0``, ``x = A cos t + B sin t + mu + P V cos(Omega t + phi)`` from the reversal
``x(0) = X``, ``x'(0) = 0`` to ``x(T) = -X``, ``x'(T) = 0``; the four conditions give
``P V sin(phi) = -mu U`` and ``X = P V cos(phi)``, so ``X = P sqrt(V^2 - (mu U / P)^2)``.  The
reversal continues into ``x' < 0`` while the acceleration there, ``mu + P cos(phi) - X =
mu - X Omega^2`` (``1 - 1/V = Omega^2``), is negative; it reaches the boundary of the sticking
(sliding) region at ``mu = X Omega^2``, i.e. at

    mu* / P = Omega^2 V / sqrt(1 + Omega^4 U^2),

the boundary between non-stop and stick-slip motion.
"""

import math

import pytest

from geardyn.continuation import ContinuationOptions, continuation, load_branch
from geardyn.continuation.problem import GearProblem, ModelProblem
from geardyn.continuation.sliding import sliding_surfaces
from geardyn.flow import strobe_flow
from geardyn.models import TwoClearance, clutch_drivetrain, coulomb_oscillator
from geardyn.models.gear import GearModel
from support.belt_friction import BeltFriction, grazing_sliding_amplitude
from support.sliding_reference import crossing_sliding_mu


def den_hartog_boundary(P: float, Omega: float) -> float:
    """``mu*`` where Den Hartog's non-stop motion starts to stick (module docstring)."""
    V = 1.0 / (1.0 - Omega ** 2)
    U = math.sin(math.pi / Omega) / (Omega * (1.0 + math.cos(math.pi / Omega)))
    return P * Omega ** 2 * V / math.sqrt(1.0 + Omega ** 4 * U ** 2)


@pytest.fixture(scope="module")
def coulomb_branch():
    model = coulomb_oscillator(mu=0.6, P=1.0, Omega=0.7)
    y = strobe_flow(model, [2.0, 0.0], 200).y
    return continuation(model, "mu", y, 0.8)


def test_crossing_sliding_is_den_hartogs_boundary(coulomb_branch):
    sps = coulomb_branch.special_points
    # one crossing-sliding point (both reversals of the symmetric orbit at once), nothing else:
    # the sliding exits' turning points lie on the surface and are no grazings
    assert [sp.kind for sp in sps] == ["SLC"], [(sp.kind, sp.value) for sp in sps]
    sp = sps[0]
    assert sp.located and sp.name == "SLC1"
    assert abs(sp.value - den_hartog_boundary(1.0, 0.7)) <= 1e-8
    assert "2 events" in sp.note and sp.boundary == 0.0
    # the label changes: the reversals become sticking phases
    assert "sl" not in sp.label_before and sp.label_after.endswith("-sl2")
    assert abs(sp.test_value) <= 1e-8


def test_crossing_sliding_round_trips_and_prints(coulomb_branch, tmp_path):
    path = coulomb_branch.save(tmp_path / "coulomb.zarr")
    back = load_branch(path)
    a, b = coulomb_branch.special_points[0], back.special_points[0]
    assert (b.kind, b.name, b.label_before, b.label_after, b.note, b.located) == (
        a.kind, a.name, a.label_before, a.label_after, a.note, a.located)
    assert b.value == a.value and b.boundary == a.boundary
    assert back.special("SLC") and not back.special("SLG")
    text = coulomb_branch.print_table()
    row = next(line for line in text.splitlines() if "SLC1" in line)
    assert "SLC" in row and f"{a.value:.10f}" in row


def test_crossing_sliding_with_soft_stops_against_solve_ivp():
    """A spring beyond a clearance besides the friction (soft stops at |x| = 1.2, damping): the
    located point against an independent solve_ivp location (support.sliding_reference)."""
    p = dict(P=1.0, Omega=0.7, zeta=0.05, k=1.0, gap=1.2)
    model = coulomb_oscillator(mu=0.62, P=1.0, Omega=0.7, zeta=0.05, stops=2, gap=1.2,
                               stop_stiffness=1.0)
    y = strobe_flow(model, [1.0, 0.0], 300).y
    br = continuation(model, "mu", y, 0.655)
    sps = br.special_points
    assert [sp.kind for sp in sps] == ["SLC"], [(sp.kind, sp.value) for sp in sps]
    assert sps[0].located and sps[0].label_after.endswith("-sl2")
    assert sps[0].label_before.split("-")[:2] != sps[0].label_after.split("-")[:2]
    reference = crossing_sliding_mu(0.62, 0.66, br.point(0).y0, **p)
    assert abs(sps[0].value - reference) <= 1e-8


def test_grazing_sliding_of_a_mass_on_a_belt():
    """The slip orbit's peak velocity reaches the belt speed at ``P*`` (support.belt_friction);
    past it the mass sticks to the belt.  The fixed point's branch has a corner there (the map
    loses a dimension), so the tangent may turn by more than the default ``max_angle``."""
    model = BeltFriction(P=0.40)
    y = strobe_flow(model, [0.3, 0.0], 200).y
    br = continuation(model, "P", y, 0.47, max_angle=1.2)
    assert br.end_reason.startswith("reached stop"), br.end_reason
    sps = br.special_points
    assert [sp.kind for sp in sps] == ["SLG"], [(sp.kind, sp.value) for sp in sps]
    assert sps[0].located
    assert abs(sps[0].value - grazing_sliding_amplitude(0.1, 1.0, 0.8)) <= 1e-8
    assert sps[0].label_before == "1-0" and sps[0].label_after == "1-0-sl1"


def test_clutch_sticks_and_an_unlocated_change_is_reported():
    """The clutch drivetrain (backlash y = +-b, clutch slip surface vx - vy = 0): the non-stop
    orbit's slip reversals reach the sticking region (SLC, the label gains two sliding
    phases); further on its two sticking phases become one, which no test function here
    locates: it is reported as SL with located False, never passed silently."""
    model = clutch_drivetrain(capacity=0.08)
    y = strobe_flow(model, model.static_equilibrium, 100).y
    br = continuation(model, "capacity", y, 0.159)
    slc, sl = br.special("SLC"), br.special("SL")
    assert len(slc) == 1 and slc[0].located and slc[0].boundary == 0.0
    assert slc[0].label_before == "1-0-0-1" and slc[0].label_after == "1-0-0-0-sl2"
    assert 0.0966 < slc[0].value < 0.0968
    assert len(sl) == 1 and not sl[0].located and "from 2 to 1" in sl[0].note


def test_no_sliding_test_functions_without_sliding_regions():
    assert sliding_surfaces(GearProblem(GearModel(), "Omega"), 1.0) == ()
    assert sliding_surfaces(ModelProblem(TwoClearance(), "Omega"), 1.0) == ()
    assert sliding_surfaces(ModelProblem(coulomb_oscillator(), "mu"), 0.2) == (0,)


def test_failed_location_is_reported():
    model = coulomb_oscillator(mu=0.70, P=1.0, Omega=0.7)
    y = strobe_flow(model, [2.0, 0.0], 200).y
    opts = ContinuationOptions(locate_max_iter=2)
    br = continuation(model, "mu", y, 0.74, options=opts)
    sps = br.special("SLC")
    assert len(sps) == 1 and not sps[0].located
    assert "location stopped" in sps[0].note

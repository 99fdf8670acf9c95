"""Grazing events and period-doubling branch switching on harmonic-balance branches, against
exact shooting continuation of the same model (geardyn.continuation, its own grazing events
and its own branch switching)."""

from __future__ import annotations

import numpy as np
import pytest

import geardyn
from geardyn import hb
from geardyn.continuation.switching import switch_at_pd as exact_switch
from geardyn.hb import basis
from geardyn.hb.grazing import surface_extrema
from geardyn.hb.system import build_system


def test_surface_extrema_match_dense_samples():
    """Every extremum of every surface function of a gear-pair series against a dense grid:
    phases where the sampled ``s_i`` turns, values ``s_i`` there."""
    g = geardyn.GearModel.seed_study(Omega=0.6)
    sol = hb.solve(g, 12)
    system = build_system(g, 12)
    turning, graze = surface_extrema(system, sol.z)
    th = np.linspace(0.0, 2.0 * np.pi, 200001)
    x = basis.evaluate(sol.z, 12, 2, th)
    for i in range(system.normals.shape[0]):
        s = x @ system.normals[i] - system.offsets[i]
        ds = np.diff(s)
        turns = np.flatnonzero(np.sign(ds[1:]) * np.sign(ds[:-1]) < 0) + 1
        mine = np.isfinite(graze[:, i])
        assert mine.sum() == len(turns)
        assert np.allclose(np.sort(turning[mine, 0]), th[turns] / (2 * np.pi), atol=2e-5)
        assert np.allclose(np.sort(graze[mine, i]), np.sort(s[turns]), atol=1e-9)


def test_seed_grazing_points_match_exact_continuation():
    """The grazing GR1 of the seed's interval A (phi = pi, b = 0.6: the free orbit first touches
    the mesh, 1-0-0 -> 1-1-0) on the HB branch at H = 10 against exact continuation's GR on the
    same window; the grazing orbit is contact-free, so HB is exact there."""
    g = geardyn.GearModel.seed_study(Omega=0.64)
    br = hb.frc(g, 0.67, H=10, bounds=(0.64, 0.67))
    ex = geardyn.continuation(g, "Omega", list(br.orbit(0).y0), 0.67, bounds=(0.64, 0.67))
    hg = [sp for sp in br.special_points if sp.kind == "GR"]
    eg = [sp for sp in ex.special_points if sp.kind == "GR"]
    assert len(hg) == len(eg) == 1, (br.special_points, ex.special_points)
    assert abs(hg[0].value - eg[0].value) <= 1e-8, (hg[0].value, eg[0].value)
    assert hg[0].label_before == eg[0].label_before == "1-0-0"
    assert hg[0].label_after == eg[0].label_after == "1-1-0"
    assert abs(hg[0].boundary) == pytest.approx(0.6)


@pytest.fixture(scope="module")
def seed_pd():
    g = geardyn.GearModel.seed_study(Omega=1.0)
    br = hb.frc(g, 1.3, H=10)
    ex = geardyn.continuation(g, "Omega", list(br.orbit(0).y0), 1.3)
    return g, br, ex


def test_switching_at_an_hb_period_doubling_follows_the_exact_period_two_branch(seed_pd):
    """The seed's PD near Omega = 1.12: the HB PD point against the exact one, and the period-2
    HB branch (harmonics of Omega / 2, 2 H = 20 of them) against the exact period-2 branch from
    exact branch switching: the amplitude max delta at the same Omega within the HB truncation
    error, every point a genuine period-2 orbit that exact shooting confirms."""
    g, br, ex = seed_pd
    pd, epd = br.special("PD"), ex.special("PD")
    assert len(pd) == len(epd) == 1
    assert abs(pd[0].value - epd[0].value) <= 1e-4, (pd[0].value, epd[0].value)
    br2 = hb.switch_at_pd(br, pd[0], 1.3)
    ex2 = exact_switch(ex.problem, epd[0], 1.3)
    assert br2.end_reason.startswith("reached stop") and ex2.end_reason.startswith("reached stop")
    assert br2.problem.period == 2 and br2.problem.H == 20
    H = br2.problem.H
    amp = np.array([hb.observable(z, H, 2, 0, "max") for z in br2.y0])
    order = np.argsort(ex2.param)
    ref = np.interp(br2.param, ex2.param[order], ex2.y1_max[order])
    assert np.max(np.abs(amp[1:] - ref[1:])) <= 2e-3, np.max(np.abs(amp - ref))
    odd = np.array([np.abs(z.reshape(2 * H + 1, 2)[1::4]).max() for z in br2.y0[1:]])
    assert np.all(odd > 1e-4)                       # harmonics of Omega / 2: period 2
    for i in (len(br2) // 2, len(br2) - 1):
        c = hb.check(br2.orbit(i))
        assert c.converged and c.orbit.period == 2 and c.state_error < 2e-3
        assert c.stable_agrees


def test_a_period_two_hb_branch_saves_and_loads(seed_pd, tmp_path):
    """The layout (harmonics of Omega / 2) travels with a saved period-2 branch."""
    g, br, ex = seed_pd
    br2 = hb.switch_at_pd(br, br.special("PD")[0], 1.15)
    back = geardyn.continuation.load_branch(br2.save(tmp_path / "p2.zarr"))
    assert back.problem.period == back.problem.layout == 2 and back.problem.H == 20
    assert np.array_equal(back.y0, br2.y0)
    view = back.problem.with_period(1)       # the period-1 view of the same unknowns
    assert view.layout == 2 and view.dim == back.problem.dim
    z1 = basis.embed(br.y0[-1], 10, 20, 2, 2)  # a period-1 orbit in the Omega / 2 layout
    ev = view.evaluate(z1, float(br.param[-1]), jacobian=False, details=False)
    assert np.max(np.abs(ev.y_end - z1)) <= 1e-9 * (1 + np.max(np.abs(z1)))


def test_switching_needs_a_pd_point_of_an_hb_branch(seed_pd):
    g, br, ex = seed_pd
    with pytest.raises(TypeError, match="harmonic-balance branch"):
        hb.switch_at_pd(ex, ex.special("PD")[0])
    fold_like = br.special_points[0].__class__(**{**vars(br.special("PD")[0]), "kind": "SN"})
    with pytest.raises(ValueError, match="needs a PD special point"):
        hb.switch_at_pd(br, fold_like)


def test_layout_must_be_a_multiple_of_the_period():
    from geardyn.hb.problem import HBProblem

    g = geardyn.GearModel.seed_study(Omega=1.0)
    with pytest.raises(ValueError, match="layout = 3 violates the rule"):
        HBProblem(g, "Omega", 5, 2, layout=3)
    assert HBProblem(g, "Omega", 5, 2).layout == 2

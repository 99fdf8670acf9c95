"""Basins by simple cell mapping, saddles and stable manifolds of any 2-state model (issue 10):
the gear pair's cell-graph analysis, saddle search and manifold growth run on the generic map."""

import numpy as np
import pytest

import geardyn
import geardyn.basins as gb
from geardyn.basins.attractors import AttractorRegistry
from geardyn.basins.manifolds import stable_manifold
from geardyn.basins.saddles import find_saddles
from geardyn.basins.slice import slice_basins
from geardyn.diagram.classify import detect_period
from geardyn.models import MultiHarmonicGear, TwoClearance, impact_pair, one_sided_stop

#: a soft-impact oscillator with a non-impacting (1-0) and an impacting (1-1) period-1 attractor
STOP = one_sided_stop(damping=0.05, stiffness=1.0, stop_stiffness=20.0, gap=1.0, amplitude=0.3,
                      Omega=1.4)
STOP_WINDOW = ((-3.0, 3.0), (-3.0, 3.0))
SEED_WINDOW = ((-1.5, 2.5), (-2.0, 2.0))


def _names(labels, attractors):
    """Label strings of a labels grid (attractor labels; outcome codes as 'none')."""
    lut = {k: a.label for k, a in enumerate(attractors)}
    return np.vectorize(lambda k: lut.get(int(k), "none"))(labels)


@pytest.fixture(scope="module")
def stop_scm():
    return geardyn.basins(STOP, STOP_WINDOW, (24, 24), "scm", saddles=True, manifolds=True)


def test_scm_of_a_generic_two_state_model_agrees_with_its_slice_basins(stop_scm):
    r = stop_scm
    assert isinstance(r, gb.BasinResult) and r.method == "scm"
    assert sorted(a.label for a in r.attractors) == ["1-0", "1-1"]
    sb = slice_basins(STOP, STOP_WINDOW, (24, 24))
    ours, theirs = _names(r.labels, r.attractors), _names(sb.labels, sb.attractors)
    share = float(np.mean(ours == theirs))
    # SCM labels a cell by the cell it maps into; the exact check of sampled cells verified it
    assert share >= 0.97, share
    assert r.stats["sample_agreement"] >= 0.97
    assert r.stats["kernel_maps"] > 0 and r.stats["periodic_groups"] >= 2
    assert abs(sum(a.fraction for a in r.attractors) - 1.0) < 1e-12
    for a in r.attractors:  # attractors are refined orbits of the generic map
        assert a.kind == "periodic" and a.period == 1 and np.all(np.abs(a.multipliers) < 1)
        y = geardyn.strobe(STOP, a.point, 1).y
        assert np.max(np.abs(y - a.point)) < 1e-9


def test_recurrence_of_a_generic_two_state_model_equals_its_slice_basins():
    r = geardyn.basins(STOP, STOP_WINDOW, (16, 16), "recurrence", saddles=False)
    assert isinstance(r, gb.BasinResult) and r.method == "recurrence"
    sb = slice_basins(STOP, STOP_WINDOW, (16, 16))
    ours, theirs = _names(r.labels, r.attractors), _names(sb.labels, sb.attractors)
    assert np.array_equal(ours, theirs)


def test_one_harmonic_multi_harmonic_gear_gives_the_fast_paths_scm_basins_to_the_cell():
    seed = geardyn.GearModel.seed_study(Omega=0.61)
    multi = MultiHarmonicGear(zeta=seed.zeta, Wm=seed.Wm, beta_deg=seed.beta_deg, b=seed.b,
                              Omega=seed.Omega, stiffness=((seed.chi, 0.0),),
                              error=((seed.We, seed.phi),))
    fast = geardyn.basins(seed, SEED_WINDOW, (30, 30), "scm", saddles=False)
    gen = geardyn.basins(multi, SEED_WINDOW, (30, 30), "scm", saddles=False)
    assert isinstance(gen, gb.BasinResult)
    assert [a.label for a in gen.attractors] == [a.label for a in fast.attractors]
    assert np.array_equal(gen.labels, fast.labels)
    assert gen.stats["periodic_groups"] == fast.stats["periodic_groups"]
    assert gen.stats["dynamics_resolution"] == fast.stats["dynamics_resolution"]
    for a, b in zip(gen.attractors, fast.attractors, strict=True):
        assert np.max(np.abs(a.points - b.points)) < 1e-9


def _fd_jacobian(model, x, n, h=1e-6):
    cols = []
    for k in range(len(x)):
        e = np.zeros(len(x))
        e[k] = h
        cols.append((geardyn.strobe(model, x + e, n).y - geardyn.strobe(model, x - e, n).y)
                    / (2 * h))
    return np.column_stack(cols)


@pytest.fixture(scope="module")
def stop_saddles():
    return find_saddles(STOP, STOP_WINDOW, periods=(1,))


def test_saddle_of_one_sided_stop_has_the_multipliers_of_the_map(stop_saddles):
    assert stop_saddles, "no saddle found"
    for s in stop_saddles:
        p = s.points[0]
        assert np.max(np.abs(geardyn.strobe(STOP, p, s.period).y - p)) < 1e-9
        mu = np.sort(np.abs(np.linalg.eigvals(_fd_jacobian(STOP, p, s.period))))
        assert abs(mu[0] - abs(s.mu_s)) < 1e-5 and abs(mu[1] - abs(s.mu_u)) < 1e-5
        assert abs(s.mu_s) < 1.0 < abs(s.mu_u)
        assert s.label.startswith("U1-")


def test_saddle_of_impact_pair_with_saltation_has_fd_multipliers():
    model = impact_pair(damping=0.1, force=0.0, harmonics=[(1, 1.0, 0.0)], lower=-1.0,
                        upper=1.0, restitution=0.8, Omega=1.0)
    window = ((-1.0, 1.0), (-3.0, 3.0))
    found = find_saddles(model, window, periods=(1, 2))
    assert found, "no saddle of the impact pair found"
    for s in found:
        p = s.points[0]
        jac = _fd_jacobian(model, p, s.period, h=1e-7)
        mu = np.sort(np.abs(np.linalg.eigvals(jac)))
        assert abs(mu[0] - abs(s.mu_s)) < 1e-4 * max(1.0, abs(s.mu_u))
        assert abs(mu[1] - abs(s.mu_u)) < 1e-4 * max(1.0, abs(s.mu_u))


def _distance_to_polylines(x, polylines):
    best = np.inf
    for pl in polylines:
        a, b = pl[:-1], pl[1:]
        ok = np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1)
        a, b = a[ok], b[ok]
        if not len(a):
            continue
        t = np.einsum("ij,ij->i", x - a, b - a) / np.maximum(np.einsum("ij,ij->i", b - a, b - a),
                                                              1e-300)
        q = a + np.clip(t, 0.0, 1.0)[:, None] * (b - a)
        best = min(best, float(np.min(np.linalg.norm(q - x, axis=1))))
    return best


def test_stable_manifold_of_one_sided_stop_is_invariant_and_goes_to_the_saddle(stop_saddles):
    s = stop_saddles[0]
    mani = stable_manifold(STOP, s, STOP_WINDOW)
    pts = np.vstack([pl[np.all(np.isfinite(pl), axis=1)] for pl in mani])
    (a1, b1), (a2, b2) = STOP_WINDOW
    inside = pts[(pts[:, 0] > a1) & (pts[:, 0] < b1) & (pts[:, 1] > a2) & (pts[:, 1] < b2)]
    assert len(inside) >= 50
    diag = float(np.hypot(b1 - a1, b2 - a2))
    rng = np.random.default_rng(1)
    sample = inside[rng.choice(len(inside), 40, replace=False)]
    n = s.period
    p = s.points[0]
    for x in sample:
        # P^n maps the manifold into itself
        y = geardyn.strobe(STOP, x, n).y
        assert _distance_to_polylines(y[None, :], mani) < 1e-6 * diag
        # and the forward orbit of a manifold point comes to the saddle (to 2 % of the
        # distance it started from; the unstable direction then takes the rounding away)
        d0 = np.linalg.norm(x - p)
        if d0 > 1e-9 * diag:
            rec = geardyn.strobe(STOP, x, 60 * n, record=60 * n).poincare
            assert np.min(np.linalg.norm(rec - p, axis=1)) < 0.02 * d0
    # points 5 % of the window's diagonal off the manifold turn away much earlier
    for x in sample[:8]:
        off = x + 0.05 * diag * np.array([1.0, -1.0]) / np.sqrt(2.0)
        if _distance_to_polylines(off[None, :], mani) > 0.02 * diag:
            rec = geardyn.strobe(STOP, off, 60 * n, record=60 * n).poincare
            assert np.min(np.linalg.norm(rec - p, axis=1)) > 0.05 * np.linalg.norm(off - p)


def test_generic_basins_carry_saddles_whose_unstable_branches_reach_both_attractors(stop_scm,
                                                                                   tmp_path):
    r = stop_scm
    assert r.saddles
    s = r.saddles[0]
    assert s.manifold and all(np.asarray(pl).shape[1] == 2 for pl in s.manifold)
    assert sorted(r.attractors[k].label for k in s.unstable_targets) == ["1-0", "1-1"]
    assert np.isfinite(s.boundary_fraction) and s.boundary_fraction > 0.5
    ds = r.to_dataset()
    assert ds.attrs["model"] == "OneSidedStop" and ds.attrs["model_gap"] == 1.0
    back = gb.BasinResult.load(r.save(tmp_path / "stop.zarr"))
    assert back.model == STOP and np.array_equal(back.labels, r.labels)
    assert [a.label for a in back.attractors] == [a.label for a in r.attractors]


def test_saved_basins_of_a_multi_harmonic_gear_rebuild_its_model(tmp_path):
    multi = MultiHarmonicGear(stiffness=((0.1, 0.3), (0.05, 1.0)), Omega=0.61)
    r = geardyn.basins(multi, SEED_WINDOW, (8, 8), "scm", saddles=False)
    back = gb.BasinResult.load(r.save(tmp_path / "multi.zarr"))
    assert back.model == multi and np.array_equal(back.labels, r.labels)


def test_registry_period_detection_is_the_diagrams_rule():
    """The registry's period detection gives what ``diagram.classify.detect_period`` gives
    (the one implementation) on records of period 1, 2, 3, of a chaotic set and of a transient."""
    seed = geardyn.GearModel.seed_study
    reg = AttractorRegistry(seed())
    cases = [(seed(Omega=0.61), [0.9, 0.0], 400), (seed(Omega=1.2), [0.5, 0.5], 600),
             (seed(Omega=0.85, b=0.4, zeta=0.03, chi=0.2), [0.2, 0.1], 800),
             (seed(Omega=1.4), [0.1, 0.1], 600), (seed(Omega=0.61), [2.0, 1.5], 2)]
    got = []
    for model, y0, transient in cases:
        rec = geardyn.strobe(model, y0, transient + reg.record, record=reg.record).poincare
        n = reg.period_of(rec)
        assert n == detect_period(rec, reg.max_period, reg.period_tol)
        got.append(n)
    assert got[0] >= 1 and got[-1] == 0


def test_registry_does_not_take_a_slowly_converging_transient_for_a_period_4_orbit():
    """A record still spiralling into the period-1 orbit closes with period 4 to tolerance
    before it closes with period 1; the diagrams' rule (the smallest divisor whose residual
    decays) says 1, and the registry must label the orbit 1-1-0, not 4-4-0."""
    model = geardyn.GearModel.seed_study(Omega=0.65, b=0.6)
    y0 = [0.5521513442250989, 0.9713440751783149]
    reg = AttractorRegistry(model, transient=40, chunk=40)
    rec = geardyn.strobe(model, y0, 40 + reg.record, record=reg.record).poincare
    assert reg.period_of(rec) == 1
    k = reg.identify(np.array([y0]))[0]
    assert reg[k].label == "1-1-0" and reg[k].period == 1


def test_generic_basins_input_rules():
    with pytest.raises(ValueError, match="method"):
        geardyn.basins(STOP, STOP_WINDOW, (8, 8), "cells")
    with pytest.raises(ValueError, match="resolution n1 = 1"):
        geardyn.basins(STOP, STOP_WINDOW, (1, 8))
    # four states: a 2-D slice, as before
    assert isinstance(geardyn.basins(TwoClearance(Omega=0.7), STOP_WINDOW, (4, 4),
                                     mapper_options={"max_periods": 50}), gb.SliceBasins)


def test_basin_continuation_and_figure_of_a_generic_model(stop_scm):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from geardyn.basins.continuation import basin_continuation
    from geardyn.plots.basins import plot_basins

    c = basin_continuation(STOP, "Omega", [1.38, 1.4], window=STOP_WINDOW, resolution=(12, 12))
    assert sorted(c.names) == ["1-0", "1-1"] and c.fractions.shape == (2, 2)
    assert np.allclose(c.fractions.sum(axis=1), 1.0)
    with pytest.raises(ValueError, match="unknown parameter 'b'"):
        basin_continuation(STOP, "b", [0.5], window=STOP_WINDOW, resolution=(8, 8))
    ax = plot_basins(stop_scm)
    assert ax.get_xlabel() == "y" and ax.get_ylabel() == "v"
    assert "b =" not in ax.get_title() and "1.4" in ax.get_title()
    plt.close(ax.figure)


def test_a_chaotic_attractor_of_a_generic_model_is_one_cloud_with_a_positive_exponent():
    seed = geardyn.GearModel.seed_study(Omega=1.45)
    multi = MultiHarmonicGear(zeta=seed.zeta, Wm=seed.Wm, beta_deg=seed.beta_deg, b=seed.b,
                              Omega=seed.Omega, stiffness=((seed.chi, 0.0),),
                              error=((seed.We, seed.phi),))
    r = geardyn.basins(multi, SEED_WINDOW, (6, 6), "scm", saddles=False,
                       mapper_options={"sample": 12})
    assert [(a.label, a.kind) for a in r.attractors] == [("chaos", "chaotic")]
    a = r.attractors[0]
    assert 0.03 < a.lyapunov < 0.15 and len(a.points) == 3000 and a.fraction == 1.0
    # impacts per period on y1 = b and y1 = -b: the model's first two label counts
    assert 0.0 < a.p_mean < 2.0 and 0.0 <= a.q_mean < 2.0


def test_the_user_model_of_the_docs_has_scm_basins_and_a_boundary_saddle():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "models.md").read_text()
    namespace = {}
    exec(compile(text.split("```python\n")[1].split("```")[0], "docs/models.md", "exec"),
         namespace)
    r = geardyn.basins(namespace["model"], ((-3.0, 3.0), (-3.0, 3.0)), (16, 16), "scm")
    assert sorted(a.label for a in r.attractors) == ["1-0-0", "1-1-1"]
    assert r.stats["sample_agreement"] >= 0.95 and not r.warnings
    s = r.saddles[0]
    assert s.label == "U1-1-1" and sorted(s.unstable_targets) == [0, 1]
    assert s.boundary_fraction > 0.5


def test_scm_of_the_impact_pair_is_caught_by_the_exact_check_and_relabelled():
    """Impacts make the map's cell graph lose attractors of the symmetric impact pair: the
    certification follows the cells exactly, every cell gets its own fate, and the result
    names the attractors that the cell graph lost."""
    model = impact_pair(damping=0.1, force=0.0, harmonics=[(1, 1.0, 0.0)], lower=-1.0,
                        upper=1.0, restitution=0.8, Omega=1.0)
    window = ((-1.0, 1.0), (-3.0, 3.0))
    r = geardyn.basins(model, window, (12, 12), "scm", saddles=False)
    assert r.stats["relabelled_exactly"] and r.stats["sample_agreement"] < 0.9
    cert = r.stats["certification"]
    assert cert["labels"] == "exact" and cert["certified"] and not r.warnings
    assert len(cert["cell_graph_lost"]) >= 1
    sb = slice_basins(model, window, (12, 12))
    base = np.vectorize(lambda s: s.split("#")[0])
    ours = base(_names(r.labels, r.attractors))
    theirs = base(_names(sb.labels, sb.attractors))
    assert np.array_equal(ours, theirs)

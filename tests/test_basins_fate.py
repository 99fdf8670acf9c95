"""Basin labels are the fate of each cell's own trajectory (issue 11).

Ground truth at a point no other test uses: every cell centre's own trajectory, run with
``geardyn.strobe`` until it is within 1e-7 of one of the three stable orbits found by shooting
(1-1-1, 1-1-0 and a 5-4-3 whose basin is about half a percent of the window).
"""

import numpy as np
import pytest

import geardyn
import geardyn.basins as gb
from geardyn import GearModel

WINDOW = ((-3.0, 3.5), (-3.5, 3.5))
GUESSES = {"1-1-1": ((-1.302, -1.9505), 1), "1-1-0": ((0.8917, -0.1182), 1),
           "5-4-3": ((0.4669, -0.1470), 5)}


@pytest.fixture(scope="module")
def unseen():
    return GearModel.seed_study(Omega=0.85, b=0.4, zeta=0.03, chi=0.2)


@pytest.fixture(scope="module")
def truth(unseen):
    """(labels (100, 100) as strings, {label: fraction}) from each centre's own trajectory."""
    orbits = {}
    for lab, (g, n) in GUESSES.items():
        orb = geardyn.shoot(unseen, g, period=n)
        assert orb.converged and orb.stable and orb.label == lab
        orbits[lab] = orb.poincare_points
    grid = gb.Grid.make(WINDOW, (100, 100))
    y = grid.centres()
    out = np.full(len(y), "", dtype=object)
    todo = np.arange(len(y))
    for _ in range(20):
        res = geardyn.strobe(unseen, y[todo], periods=150)
        assert np.all(res.status == 0)
        y[todo] = res.y
        for lab, pts in orbits.items():
            d = np.linalg.norm(res.y[:, None, :] - pts[None, :, :], axis=2).min(axis=1)
            out[todo[d < 1e-7]] = lab
        todo = todo[out[todo] == ""]
        if not len(todo):
            break
    assert not len(todo), f"{len(todo)} trajectories did not converge"
    out = out.reshape(grid.shape)
    return out, {lab: float(np.mean(out == lab)) for lab in GUESSES}


def test_truth_has_a_small_fifth_period_basin(truth):
    _, frac = truth
    assert 0.003 <= frac["5-4-3"] <= 0.008, frac


def test_recurrence_labels_are_each_cells_own_fate(unseen, truth):
    lab, frac = truth
    r = gb.basins(unseen, WINDOW, (100, 100), "recurrence", saddles=False)
    agree = float(np.mean(r.label_grid() == lab))
    assert agree >= 0.995, agree
    for name, f in frac.items():
        assert abs(r.fraction(name) - f) <= 0.005, (name, r.fraction(name), f)


def test_default_method_misses_no_attractor(unseen, truth):
    _, frac = truth
    r = gb.basins(unseen, WINDOW, (100, 100), saddles=False)
    assert r.method == "scm"
    for name, f in frac.items():
        if f >= 0.002:
            assert r.fraction(name) > 0.0, (name, r.census())
            assert abs(r.fraction(name) - f) <= 0.005, (name, r.fraction(name), f)


def test_window_of_initial_conditions_only_is_not_a_silent_sink():
    # all three attractors of Omega = 0.61 lie in y1 < 1.6: this window holds none of them
    m = GearModel.seed_study(b=0.6, Omega=0.61)
    win = ((2.0, 4.0), (-3.0, 3.0))
    r = gb.basins(m, win, (60, 60), saddles=False)
    sink = r.outcomes["sink"][0]
    assert sink <= 0.05 or any("sink" in w for w in r.warnings), (sink, r.warnings)
    assert sink <= 0.05, (sink, r.stats["dynamics_window"])
    dyn = r.stats["dynamics_window"]
    for a in r.attractors:
        if a.n_cells:
            assert dyn[0][0] <= a.points[:, 0].min() and a.points[:, 0].max() <= dyn[0][1]
    # the labels are those of the cells' own trajectories on a sample
    ex = gb.basins(m, win, (60, 60), "recurrence", saddles=False)
    assert np.mean(r.label_grid() == ex.label_grid()) >= 0.9


def test_a_coarse_grid_with_fractal_boundaries_gets_the_cells_own_fates():
    # Omega = 1.2: period-2 and period-4 basins with fractal boundaries; on a coarse grid the
    # cell graph's labels differ from the cells' own trajectories on many cells: the default
    # follows the boundary-chained cells exactly and certifies (or relabels) the rest
    m = GearModel.seed_study(b=0.6, Omega=1.2)
    r = gb.basins(m, gb.DEFAULT_WINDOW, (50, 50), saddles=False)
    raw = gb.basins(m, gb.DEFAULT_WINDOW, (50, 50), saddles=False,
                    mapper_options={"certify": False})
    ex = gb.basins(m, gb.DEFAULT_WINDOW, (50, 50), "recurrence", saddles=False)
    cert = r.stats["certification"]
    assert cert["certified"] and not r.warnings
    agree = float(np.mean(r.label_grid() == ex.label_grid()))
    raw_agree = float(np.mean(raw.label_grid() == ex.label_grid()))
    assert raw_agree < 0.99 and agree >= 0.995, (raw_agree, agree)
    fe = {lab: f for lab, f, _ in ex.census()}
    for lab, f, _ in r.census():
        lo, hi = cert["fraction_error"][lab]
        assert lo - 1e-12 <= f - fe[lab] <= hi + 1e-12, (lab, f, fe[lab], lo, hi)


@pytest.mark.parametrize("window", [((0.0, 1e-300), (0.0, 1.0)), ((1e12, 1e12 + 1e-4), (0, 1))])
def test_degenerate_windows_get_a_clear_message(window):
    m = GearModel.seed_study(b=0.6, Omega=0.61)
    with pytest.raises(ValueError, match="too narrow"):
        gb.basins(m, window, (10, 10))


def test_window_far_from_the_attractors_is_labelled():
    m = GearModel.seed_study(b=0.6, Omega=0.61)
    r = gb.basins(m, ((100.0, 101.0), (100.0, 101.0)), (10, 10), saddles=False)
    assert r.outcomes["sink"][0] <= 0.05 or r.warnings
    assert sum(a.fraction for a in r.attractors) > 0.95, (r.census(), r.warnings)


@pytest.mark.parametrize("point", ["unseen", "seed"])
def test_verified_ellipses_converge_to_their_attractor(point, unseen):
    # the recurrence kernel stops a trajectory once it enters the outermost verified ellipse
    # of an attractor point: points of that ellipse (near its boundary) must converge to it
    m = unseen if point == "unseen" else GearModel.seed_study(b=0.6, Omega=0.61)
    win = WINDOW if point == "unseen" else gb.DEFAULT_WINDOW
    r = gb.basins(m, win, (40, 40), "recurrence", saddles=False)
    reg = gb.AttractorRegistry(m)
    for a in r.attractors:
        reg.attractors.append(a)
    pts, pt_att, pt_q = reg.recurrence_targets()[:3]
    grown = [a for a in r.attractors if a.trap_regions is not None
             and np.any(a.trap_regions[1] > a.trap_regions[2])]
    assert grown, "no verified ellipse grew beyond the trapping disc"
    rng = np.random.default_rng(3)
    starts, want = [], []
    for k in range(len(pts)):
        q = np.array([[pt_q[k, 0], pt_q[k, 1]], [pt_q[k, 1], pt_q[k, 2]]])
        w, v = np.linalg.eigh(q)
        th = rng.uniform(0.0, 2.0 * np.pi, 60)
        u = np.column_stack((np.cos(th), np.sin(th))) * rng.uniform(0.9, 0.999, (60, 1))
        starts.append(pts[k] + u @ (v @ np.diag(w ** -0.5) @ v.T).T)
        want += [int(pt_att[k])] * 60
    res = geardyn.strobe(m, np.vstack(starts), periods=800)
    assert np.all(res.status == 0)
    dist = np.array([[a.distance(res.y)[i] for a in r.attractors] for i in range(len(res.y))])
    assert np.all(dist[np.arange(len(want)), want] < 1e-7)

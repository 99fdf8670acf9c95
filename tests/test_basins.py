"""Basins of attraction: mappers, attractor identification, saddles, measures, I/O (issue 5)."""

import numpy as np
import pytest

import geardyn
import geardyn.basins as gb
from geardyn import GearModel
from geardyn.basins.core import exact_mapper
from geardyn.basins.manifolds import project_to_stable, project_to_stable_points

WINDOW = gb.DEFAULT_WINDOW


@pytest.fixture(scope="module")
def model061():
    return GearModel.seed_study(b=0.6, Omega=0.61)


@pytest.fixture(scope="module")
def scm061(model061):
    return gb.basins(model061, WINDOW, (120, 120), "scm", manifolds=True)


@pytest.fixture(scope="module")
def rec061(model061):
    return gb.basins(model061, WINDOW, (150, 150), "recurrence", saddles=False)


def _label_of_endpoint(result, y):
    for a in result.attractors:
        if a.kind == "periodic" and a.distance(y)[0] < 1e-6:
            return a.index
    return None


def test_single_attractor_fills_the_window():
    from conftest import linear_contact_orbit

    # chi = 0 with a large mean load: permanent contact, a linear system, one attractor
    m = GearModel(chi=0.0, Wm=2.0, We=0.05, b=0.2, Omega=0.5)
    y_star, _ = linear_contact_orbit(m)
    win = ((y_star[0] - 1.0, y_star[0] + 1.0), (-1.0, 1.0))
    for method in ("scm", "recurrence"):
        r = gb.basins(m, win, (40, 40), method, saddles=False)
        present = set(np.unique(r.labels[r.labels >= 0]).tolist())
        assert len(present) == 1, (method, r.census())
        a = r.attractors[present.pop()]
        assert a.label == "1-0-0"
        assert np.linalg.norm(a.point - y_star) < 1e-9
        sink = r.outcomes["sink"][0]
        assert a.fraction == pytest.approx(1.0 - sink)
        assert np.all(r.labels >= -1)  # nothing diverged or unresolved


def test_multistable_point_attractors_confirmed_by_shooting(scm061, model061):
    labels = sorted(a.label for a in scm061.attractors if a.n_cells > 0)
    assert labels == ["1-0-0", "1-1-0", "1-1-1"]
    known = {"1-0-0": (0.8, 0.0), "1-1-0": (1.0, -0.5), "1-1-1": (0.3, -0.9)}
    for a in scm061.attractors:
        orb = geardyn.shoot(model061, a.point, period=a.period)
        assert orb.converged and orb.stable and orb.label == a.label
        assert np.linalg.norm(orb.y0 - a.point) < 1e-8
        ref = geardyn.shoot(model061, known[a.label])
        assert np.min(np.linalg.norm(a.points - ref.y0, axis=1)) < 1e-8
        assert np.allclose(np.sort(np.abs(a.multipliers)), np.sort(np.abs(ref.multipliers)))
        assert 0.0 < a.fraction < 1.0 and 0.0 < a.fraction_se < 0.01
    assert sum(a.fraction for a in scm061.attractors) + scm061.outcomes["sink"][0] == \
        pytest.approx(1.0)


def test_scm_and_recurrence_agree_on_bistable_point():
    m = GearModel.seed_study(b=0.6, Omega=0.56)
    s = gb.basins(m, WINDOW, (120, 120), "scm", saddles=False)
    r = gb.basins(m, WINDOW, (120, 120), "recurrence", saddles=False)
    assert sorted(a.label for a in s.attractors) == ["1-0-0", "1-1-1"]
    assert sorted(a.label for a in r.attractors) == ["1-0-0", "1-1-1"]
    agree = np.mean(s.label_grid() == r.label_grid())
    assert agree >= 0.95, agree


def test_recurrence_labels_match_forward_integration(rec061, model061, rng):
    g = rec061.grid
    cells = rng.choice(g.n_cells, 80, replace=False)
    centres = g.centres(cells)
    end = geardyn.strobe(model061, centres, periods=600).y
    truth = np.array([_label_of_endpoint(rec061, y) for y in end])
    assert all(t is not None for t in truth)
    fast = rec061.labels.ravel()[cells]
    assert np.mean(fast == truth) >= 0.95
    # the exact mode labels each point by its own trajectory: no mismatch allowed
    reg = gb.AttractorRegistry(model061)
    for a in rec061.attractors:
        reg.add_periodic(a.orbit)
    ex = exact_mapper(model061, g, reg)
    idx = ex.map_points(centres)
    names = [rec061.attractors[i].label for i in truth]
    assert [reg[i].label for i in idx] == names


def test_fractions_converge_under_refinement():
    m = GearModel.seed_study(b=0.6, Omega=0.56)
    res = [gb.basins(m, WINDOW, (n, n), "scm", saddles=False) for n in (60, 120, 240)]
    for lab in ("1-0-0", "1-1-1"):
        f = [r.fraction(lab) for r in res]
        se = [r.attractor(lab).fraction_se for r in res]
        assert abs(f[2] - f[1]) <= 3.0 * np.hypot(se[1], se[2]) + 0.01, (lab, f)
        assert abs(f[2] - f[0]) <= 3.0 * np.hypot(se[0], se[2]) + 0.02, (lab, f)


def test_saddles_found_and_their_stable_manifolds_are_boundaries(scm061, model061):
    by_label = {s.label: s for s in scm061.saddles}
    assert {"U1-1-0", "U1-1-1"} <= set(by_label)
    assert np.linalg.norm(by_label["U1-1-0"].point - [0.18179875, -0.06860184]) < 1e-6
    assert np.linalg.norm(by_label["U1-1-1"].point - [0.73702749, -0.7133658]) < 1e-6
    for s in scm061.saddles:
        assert abs(s.mu_s) < 1.0 < abs(s.mu_u)
        assert s.manifold and sum(len(p) for p in s.manifold) > 100
        if s.mu_u > 0 and len(set(s.unstable_targets)) == 2:
            assert s.boundary_fraction >= 0.9, (s.label, s.boundary_fraction)
    # points of the manifold, projected exactly, converge to the saddle under the forward map
    s = by_label["U1-1-0"]
    pl = np.vstack(s.manifold)
    pl = pl[np.all(np.isfinite(pl), axis=1)]
    pts = pl[np.linspace(20, len(pl) - 1, 5).astype(int)]
    nrms = []
    for x in pts:
        step = pl[np.argsort(np.linalg.norm(pl - x, axis=1))[1]] - x
        nrm = np.array([-step[1], step[0]]) / np.linalg.norm(step)
        nrms.append(nrm)
        q = project_to_stable(model061, s, x, nrm)
        assert q is not None and np.linalg.norm(q - x) < 1e-2
        rec = geardyn.strobe(model061, q, 30, record=30).poincare
        assert np.min(np.linalg.norm(rec - s.point, axis=1)) < 1e-3
    # all at once in compiled code: the same projections; moved off the manifold by 1e-3
    # along the normal, the points are projected back onto it (to second order in the
    # distance of the closest approach to the saddle)
    proj, ok = project_to_stable_points(model061, s, pts, np.array(nrms))
    assert ok.all()
    for x, nrm, q in zip(pts, nrms, proj, strict=True):
        assert np.linalg.norm(q - project_to_stable(model061, s, x, nrm)) < 1e-12
    back, ok = project_to_stable_points(model061, s, proj + 1e-3 * np.array(nrms),
                                        np.array(nrms))
    assert ok.all() and np.max(np.linalg.norm(back - proj, axis=1)) < 1e-5
    with pytest.raises(ValueError, match="shape"):
        project_to_stable_points(model061, s, pts, np.array(nrms)[:2])


@pytest.mark.parametrize(
    "window, match",
    [(((1.0, 1.0), (-1, 1)), "empty"), (((2.0, -1.0), (-1, 1)), "inverted"),
     (((-1, 1), (3.0, 2.0)), "inverted"), (((-1, np.inf), (0, 1)), "finite")],
)
def test_bad_windows(model061, window, match):
    with pytest.raises(ValueError, match=match):
        gb.basins(model061, window, (10, 10))


def test_bad_resolutions_and_methods(model061):
    with pytest.raises(ValueError, match="at least 2"):
        gb.basins(model061, WINDOW, (1, 10))
    with pytest.raises(TypeError, match="integer"):
        gb.basins(model061, WINDOW, (10.5, 10))
    with pytest.raises(ValueError, match="GiB"):
        gb.basins(model061, WINDOW, (10**6, 10**6))
    with pytest.raises(ValueError, match="unknown method 'cells'"):
        gb.basins(model061, WINDOW, (10, 10), "cells")
    with pytest.raises(TypeError, match="method must be a string"):
        gb.basins(model061, WINDOW, (10, 10), 3)
    with pytest.raises(TypeError, match="window must be"):
        gb.basins(model061, (1, 2, 3), (10, 10))
    with pytest.raises(TypeError, match="GearModel"):
        gb.basins("model", WINDOW, (10, 10))


def test_dataset_and_roundtrip(scm061, tmp_path):
    ds = scm061.to_dataset()
    assert ds["labels"].shape == scm061.grid.shape
    assert list(ds["attractor_label"].values) == [a.label for a in scm061.attractors]
    for suffix in (".nc", ".zarr"):
        p = scm061.save(tmp_path / f"basins{suffix}")
        back = gb.BasinResult.load(p)
        assert np.array_equal(back.labels, scm061.labels)
        assert [a.label for a in back.attractors] == [a.label for a in scm061.attractors]
        assert np.allclose([a.fraction for a in back.attractors],
                           [a.fraction for a in scm061.attractors])
        assert [s.label for s in back.saddles] == [s.label for s in scm061.saddles]
        assert back.model == scm061.model
    with pytest.raises(ValueError, match="unknown file type"):
        scm061.save(tmp_path / "basins.txt")

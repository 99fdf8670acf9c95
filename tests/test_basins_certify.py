"""The default basins are right on a model nobody tuned for (issue 22): the cell graph's labels
are certified by an exact sample, boundary-chained cells are followed exactly, and an
uncertified grid is relabelled exactly or reported with a warning."""

import numpy as np
import pytest
from scipy.stats import binomtest

import geardyn
import geardyn.basins as gb
from geardyn.basins.certify import fraction_errors, rate_interval, upper_bound
from geardyn.kernels.cellmap import label_boundary, scm_taint

#: the compliant gear-rattle model of Mason, Piiroinen, Wilson & Homer (2009) in the seed's
#: equation, and its window of initial conditions
MASON = geardyn.GearModel(zeta=0.0212132034, Wm=0.0376991118, We=0.1004549106,
                          phi=3.0463883737, Omega=0.4442882938, b=0.6, chi=0.0, beta_deg=0.0)
MASON_WINDOW = ((-0.5999, 0.5999), (-0.282843, 0.282843))
#: each cell's own fate (recurrence, and an independent solver), 150 x 150
MASON_FRACTIONS = {"1-1-0": 0.681, "1-0-0": 0.159, "1-1-1": 0.100, "1-2-0": 0.060}


@pytest.fixture(scope="module")
def mason():
    return gb.basins(MASON, MASON_WINDOW, (150, 150), saddles=False)


def _fates(model, attractors, starts, tol=1e-6, periods=400, rounds=10):
    """Attractor index of each start, from its own trajectory followed with ``geardyn.strobe``
    until it is within ``tol`` of an attractor's Poincare point (-1 if it never is)."""
    pts = [(a.index, a.points) for a in attractors if a.kind == "periodic"]
    y = np.array(starts, dtype=float)
    out = np.full(len(y), -1)
    todo = np.arange(len(y))
    for _ in range(rounds):
        y[todo] = geardyn.strobe(model, y[todo], periods=periods).y
        for idx, p in pts:
            d = np.linalg.norm(y[todo, None, :] - p[None, :, :], axis=2).min(axis=1)
            out[todo[d < tol]] = idx
        todo = todo[out[todo] < 0]
        if not len(todo):
            break
    return out


def test_mason_rattle_fractions_are_right_by_default(mason):
    got = {lab: f for lab, f, _ in mason.census()}
    assert set(got) == set(MASON_FRACTIONS), mason.census()
    for lab, want in MASON_FRACTIONS.items():
        assert abs(got[lab] - want) <= 0.01, (lab, got[lab], want)
    cert = mason.stats["certification"]
    assert cert["certified"] and cert["max_error"] <= 0.005 and not mason.warnings
    assert cert["sample"] > 0 and 0.0 <= cert["disagreement_rate"] <= 1.0
    lo, hi = cert["rate_interval"]
    assert lo <= cert["disagreement_rate"] <= hi


def test_mason_rattle_labels_are_each_cells_own_fate(mason):
    """Per initial condition: the default labels against the cell centres' own trajectories
    followed with the exact map to convergence, on random cells and on the cells where the
    uncertified cell graph gives another label."""
    raw = gb.basins(MASON, MASON_WINDOW, (150, 150), saddles=False,
                    mapper_options={"certify": False})
    assert raw.stats["certification"] == {"labels": "cell graph", "certified": False}
    assert any("not certified" in w for w in raw.warnings)
    grid = mason.grid
    rng = np.random.default_rng(11)
    differ = np.nonzero(raw.labels.ravel() != mason.labels.ravel())[0]
    assert len(differ) > 0.02 * grid.n_cells  # the cell graph misplaces > 2 % of the cells
    cells = np.concatenate((rng.choice(grid.n_cells, 200, replace=False),
                            rng.choice(differ, 200, replace=False)))
    fate = _fates(MASON, mason.attractors, grid.centres(cells))
    assert np.all(fate >= 0)
    ours = mason.labels.ravel()[cells]
    assert np.mean(ours[:200] == fate[:200]) >= 0.99
    assert np.mean(ours[200:] == fate[200:]) >= 0.98
    # the cell graph is wrong on most of those cells
    assert np.mean(raw.labels.ravel()[cells[200:]] == fate[200:]) <= 0.2


def test_period4_default_is_within_its_interval_of_recurrence():
    m = geardyn.GearModel(b=0.6, Omega=1.22, phi=np.pi)
    window = ((-2.0, 3.0), (-3.0, 3.0))
    s = gb.basins(m, window, (160, 160), saddles=False)
    r = gb.basins(m, window, (160, 160), "recurrence", saddles=False)
    cert = s.stats["certification"]
    assert cert["certified"] and not s.warnings
    fs = {lab: f for lab, f, _ in s.census()}
    fr = {lab: f for lab, f, _ in r.census()}
    assert set(fs) == set(fr) == {"4-2-0", "2-1-1", "2-1-0"}
    for lab in fs:
        lo, hi = cert["fraction_error"][lab]
        # the error of the returned fraction lies in its interval
        assert lo - 1e-12 <= fs[lab] - fr[lab] <= hi + 1e-12, (lab, fs[lab], fr[lab], lo, hi)
        assert max(-lo, hi) <= 0.005
    assert np.mean(s.labels == r.labels) >= 0.995


def test_an_uncertified_grid_is_relabelled_exactly_or_warned():
    """A sample too small to certify: by default every cell gets its own trajectory's fate
    (the recurrence labels, cell by cell); with ``exact_limit = 0`` a warning names the
    bound and the labels are reported uncertified."""
    res = (40, 40)
    rec = gb.basins(MASON, MASON_WINDOW, res, "recurrence", saddles=False)
    ex = gb.basins(MASON, MASON_WINDOW, res, saddles=False, mapper_options={"sample": 30})
    cert = ex.stats["certification"]
    assert cert["labels"] == "exact" and cert["certified"] and ex.stats["relabelled_exactly"]
    assert cert["sample_max_error"] > 0.005 and cert["max_error"] == 0.0
    assert [a.label for a in ex.attractors] == [a.label for a in rec.attractors]
    assert np.array_equal(ex.labels, rec.labels)
    assert not ex.warnings
    warned = gb.basins(MASON, MASON_WINDOW, res, saddles=False,
                       mapper_options={"sample": 30, "exact_limit": 0.0})
    cert = warned.stats["certification"]
    assert not cert["certified"] and cert["labels"] == "cell graph + exact"
    assert cert["max_error"] > 0.005 and not warned.stats["relabelled_exactly"]
    assert len(warned.warnings) == 1 and "not certified" in warned.warnings[0]
    assert f"{cert['max_error']:.4f}" in warned.warnings[0]


@pytest.mark.parametrize(("name", "value", "rule"), [
    ("tol", 0.0, "0 < tol < 1"), ("confidence", 1.0, "0 < confidence < 1"),
    ("exact_limit", 1.5, "0 <= exact_limit <= 1")])
def test_bad_certification_options_are_refused(name, value, rule):
    with pytest.raises(ValueError, match=rule):
        gb.basins(MASON, MASON_WINDOW, (10, 10), saddles=False, mapper_options={name: value})


def test_clopper_pearson_bounds_match_scipys_exact_interval():
    for k, n in ((0, 2000), (3, 2000), (17, 400), (5, 5)):
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
        lo, hi = rate_interval(k, n, 0.95)
        assert lo == pytest.approx(ci.low, abs=1e-12) and hi == pytest.approx(ci.high, abs=1e-12)
    # no disagreement: the closed form 1 - gamma^(1/n)
    assert upper_bound(0, 2000, 0.025) == pytest.approx(1 - 0.025 ** (1 / 2000), rel=1e-10)


def test_fraction_error_intervals_cover_the_true_errors():
    """Coverage: a grid with known wrong labels, many random samples; the interval of each
    fraction's error holds the true error in at least 95 % of the samples."""
    rng = np.random.default_rng(5)
    n_cells, pool_n, n = 40_000, 30_000, 800
    truth = rng.choice(3, n_cells, p=[0.6, 0.3, 0.1])
    labels = truth.copy()
    pool = rng.choice(n_cells, pool_n, replace=False)
    wrong = pool[:300]  # 1 % of the cells, all in the pool, mostly 2 -> 1
    labels[wrong] = np.where(truth[wrong] == 1, 0, 1)
    hits = np.zeros(3)
    trials = 300
    for _ in range(trials):
        s = rng.choice(pool, n, replace=False)
        errs = fraction_errors(labels[s], truth[s], (pool_n - n) / n_cells, 0.95, range(3))
        fixed = labels.copy()
        fixed[s] = truth[s]
        for a in range(3):
            e = np.mean(fixed == a) - np.mean(truth == a)
            hits[a] += errs[a][0] <= e <= errs[a][1]
    assert np.all(hits / trials >= 0.95), hits / trials


def test_boundary_and_taint_kernels_against_direct_definitions():
    rng = np.random.default_rng(2)
    n1, n2 = 17, 13
    lab = rng.choice([-1, 0, 0, 0, 1], n1 * n2).astype(np.int64)
    want = np.zeros((n1, n2), dtype=bool)
    g = lab.reshape(n1, n2)
    for i in range(n1):
        for j in range(n2):
            block = g[max(0, i - 1):i + 2, max(0, j - 1):j + 2]
            want[i, j] = g[i, j] < 0 or np.any(block != g[i, j])
    assert np.array_equal(label_boundary(lab, n1, n2), want.ravel())
    n = 500
    dest = rng.integers(0, n + 1, n)  # n = the sink
    seed = rng.random(n) < 0.05
    # fixed point of t = seed | t[dest], the sink tainted, from t = seed
    t = np.append(seed, True)
    d = np.append(dest, n)
    while True:
        t2 = t | t[d]
        if np.array_equal(t2, t):
            break
        t = t2
    assert np.array_equal(scm_taint(dest, seed), t[:n])

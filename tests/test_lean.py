"""The lean map mode: turning points resolved only where a bound says the extremum may reach
a surface, extrema statistics skipped; Poincare states, impacts, diagram and basin labels
identical to the full map."""

import numpy as np
import pytest

import geardyn
from geardyn.kernels import layout as L
from geardyn.kernels.cellmap import cell_index, scm_destinations
from geardyn.kernels.periodmap import strobe_batch
from geardyn.kernels.stepper import (
    _endpoint,
    _state,
    chord_bounds,
    chord_stays,
    hermite_hides_turning,
    hermite_vertex,
    lean_cross,
    region_of,
    resolve_step,
    y1_step_range,
)

CASES = [(0.61, 0.6), (1.22, 0.6), (1.5, 0.6), (0.9, 0.2), (1.8, 0.2), (0.35, 0.4)]


def _states(b, n, seed):
    rng = np.random.default_rng(seed)
    y = rng.uniform([-2.0, -2.0], [2.5, 2.0], size=(n, 2))
    # near-grazing starts: at rest just inside / outside the surfaces, and slow crossings
    d = 10.0 ** rng.uniform(-14, -2, size=n // 4)
    s = rng.choice([-1.0, 1.0], size=n // 4)
    near = np.column_stack((s * (b - d * rng.choice([-1.0, 1.0], size=n // 4)),
                            rng.normal(0.0, 1e-3, size=n // 4) * rng.integers(0, 2, n // 4)))
    return np.ascontiguousarray(np.vstack((y, near)))


@pytest.mark.parametrize("omega,b", CASES)
def test_lean_poincare_states_and_impacts_identical(omega, b):
    model = geardyn.GearModel.seed_study(Omega=omega, b=b)
    y0 = _states(b, 2000, int(100 * omega + 10 * b))
    full = geardyn.strobe(model, y0, periods=40, record=40, monodromy=True)
    lean = geardyn.strobe(model, y0, periods=40, record=40, monodromy=True, lean=True)
    ok = np.isfinite(full.poincare)
    assert np.array_equal(ok, np.isfinite(lean.poincare))
    assert np.max(np.abs(full.poincare[ok] - lean.poincare[ok])) <= 1e-12
    assert np.max(np.abs(full.monodromy - lean.monodromy)) <= 1e-12 * (
        1.0 + np.max(np.abs(full.monodromy)))
    assert np.array_equal(full.p, lean.p)
    assert np.array_equal(full.q, lean.q)
    assert np.array_equal(full.status, lean.status)
    # the lean mode performs the full map's floating-point operations on every step it
    # computes: bitwise the same points and monodromies (also over chaotic transients, where
    # any other rounding would have separated the trajectories after 40 periods)
    assert np.array_equal(full.poincare[ok], lean.poincare[ok])
    assert np.array_equal(full.monodromy, lean.monodromy)
    # extrema statistics are skipped in lean mode: reported as NaN, never as numbers
    assert np.all(np.isnan(lean.y1_min)) and np.all(np.isnan(lean.y1_max))
    assert np.all(np.isfinite(full.y1_min[full.status == 0]))


def test_lean_near_grazing_orbits():
    """Trajectories that graze y1 = b within 1e-12 .. 1e-3: states started on the grazing
    point of their own turning point (found with the full map's event log)."""
    model = geardyn.GearModel.seed_study(Omega=1.22, b=0.6)
    prop = geardyn.stroboscopic.propagators(model)
    rng = np.random.default_rng(3)
    starts = []
    for d in 10.0 ** rng.uniform(-12, -3, size=300):
        side = rng.choice([-1.0, 1.0])
        starts.append((side * (model.b - d), 0.0))   # turning point just inside the gap
        starts.append((side * (model.b + d), 0.0))   # turning point just inside the contact
    y0 = np.ascontiguousarray(starts)
    args = prop.args
    yf, pf, mf, sf = strobe_batch(*args, y0, 20, 20, True, 1e6, False)
    yl, pl, ml, sl = strobe_batch(*args, y0, 20, 20, True, 1e6, True)
    assert np.max(np.abs(pf - pl)) <= 1e-12
    assert np.array_equal(sf[:, L.ST_P], sl[:, L.ST_P])
    assert np.array_equal(sf[:, L.ST_Q], sl[:, L.ST_Q])


def _sampled_range(coef, k, r, w1, w2, n=4001):
    th = np.linspace(0.0, 1.0, n)
    ys = np.array([_state(coef, k, r, w1, w2, t)[0] for t in th])
    return ys.min(), ys.max()


@pytest.mark.parametrize("omega,b", [(0.61, 0.6), (1.5, 0.6), (0.3, 0.2)])
def test_step_range_bound_never_violated(omega, b):
    """The enclosure of y1 on a step contains the exact values (dense sampling, which only
    underestimates the true range) and is tight (within 1e-3 of them)."""
    model = geardyn.GearModel.seed_study(Omega=omega, b=b)
    coef, endmap, h, _ = geardyn.stroboscopic.propagators(model).args
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(300):
        k = int(rng.integers(endmap.shape[0]))
        w1, w2 = rng.uniform(-2.0, 2.0, 2)
        if rng.random() < 0.3:
            w2 = rng.normal(0.0, 0.05)  # a turning point inside the step is likely
        r = int(rng.integers(3))
        e1, e2 = _endpoint(endmap, k, r, w1, w2)
        lo, hi = y1_step_range(coef, k, r, w1, w2, e1, e2, h)
        slo, shi = _sampled_range(coef, k, r, w1, w2)
        assert lo <= slo and hi >= shi, (k, r, w1, w2, lo, slo, hi, shi)
        worst = max(worst, slo - lo, hi - shi)
    assert worst < 1e-3


@pytest.mark.parametrize("omega,b", [(0.61, 0.6), (1.5, 0.6), (0.3, 0.2)])
def test_chord_bound_encloses_step(omega, b):
    """|y1 - chord| <= A1 |w1| + A2 |w2| + A3 on every step (dense sampling), the bound is
    tight enough to be useful, and a step that chord_stays accepts stays in its region."""
    model = geardyn.GearModel.seed_study(Omega=omega, b=b)
    coef, endmap, h, _ = geardyn.stroboscopic.propagators(model).args
    bounds = chord_bounds(coef)
    assert bounds.shape == (endmap.shape[0], 3, 3) and np.all(bounds >= 0.0)
    rng = np.random.default_rng(11)
    th = np.linspace(0.0, 1.0, 2001)
    worst = 0.0
    accepted = 0
    for _ in range(300):
        k = int(rng.integers(endmap.shape[0]))
        r = int(rng.integers(3))
        w1, w2 = rng.uniform(-2.0, 2.0, 2)
        e1, e2 = _endpoint(endmap, k, r, w1, w2)
        ys = np.array([_state(coef, k, r, w1, w2, t)[0] for t in th])
        dev = np.max(np.abs(ys - ((1.0 - th) * w1 + th * e1)))
        bnd = bounds[k, r, 0] * abs(w1) + bounds[k, r, 1] * abs(w2) + bounds[k, r, 2]
        assert dev <= bnd, (k, r, w1, w2, dev, bnd)
        worst = max(worst, bnd - dev)
        if chord_stays(bounds, k, r, w1, w2, e1, e2, b):
            accepted += 1
            assert all(region_of(y, b) == r for y in ys), (k, r, w1, w2)
    assert worst < 0.2 * h
    assert accepted > 30


def _crossing_steps(omega, b, n, seed):
    """(k, r, w1, w2) of steps whose end in the start region lies in another region."""
    model = geardyn.GearModel.seed_study(Omega=omega, b=b)
    coef, endmap, h, b = geardyn.stroboscopic.propagators(model).args
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        k = int(rng.integers(endmap.shape[0]))
        r = int(rng.integers(3))
        lo, hi = {0: (-2.0, -b), 1: (-b, b), 2: (b, 2.5)}[r]
        w1 = rng.uniform(lo, hi)
        w2 = rng.uniform(-2.0, 2.0) if rng.random() < 0.8 else rng.normal(0.0, 1e-3)
        e1, _ = _endpoint(endmap, k, r, w1, w2)
        if region_of(e1, b) != r:
            out.append((k, r, w1, w2))
    return (coef, endmap, h, b), out


@pytest.mark.parametrize("omega,b", [(0.61, 0.6), (1.5, 0.6), (0.9, 0.2), (1.0, 0.0)])
@pytest.mark.parametrize("want_stm", [False, True])
def test_lean_cross_is_resolve_step(omega, b, want_stm):
    """On the steps it accepts (one crossing), lean_cross gives bitwise resolve_step's state,
    tangent map and region; it accepts most crossing steps and refuses every other kind."""
    (coef, endmap, h, b), steps = _crossing_steps(omega, b, 600, int(10 * omega + 3 * b))
    rng = np.random.default_rng(5)
    accepted = 0
    for k, r, w1, w2 in steps:
        j = rng.normal(size=(2, 2)) if want_stm else np.eye(2)
        e1, e2 = _endpoint(endmap, k, r, w1, w2)
        ok, rn, z1, z2, c00, c01, c10, c11 = lean_cross(coef, endmap, k, h, b, r, w1, w2, e1,
                                                         e2, want_stm, j[0, 0], j[0, 1],
                                                         j[1, 0], j[1, 1])
        x = np.array([w1, w2])
        jac = j.copy()
        st = np.zeros(L.N_STATS)
        log = np.zeros((8, 4))
        r_full = resolve_step(coef, endmap, k, h, b, x, r, jac, want_stm, st, log, 0.0)
        crossings = int(np.sum(log[: int(st[L.ST_NLOG]), 3] != L.EV_TURNING))
        turnings = int(st[L.ST_NLOG]) - crossings
        if not ok:
            continue
        accepted += 1
        assert crossings == 1 and turnings == 0, (k, r, w1, w2)
        assert rn == r_full
        assert (z1, z2) == (x[0], x[1])
        if want_stm:
            assert (c00, c01, c10, c11) == (jac[0, 0], jac[0, 1], jac[1, 0], jac[1, 1])
    assert accepted >= 0.8 * len(steps)


def test_hermite_vertex_is_one_function():
    from geardyn.kernels.pwl import flow as pwl_flow

    assert pwl_flow.hermite_vertex is hermite_vertex
    # two hidden turning points: y = t^3 - 1.5 t^2 + 0.6 t on [0, 1], y' = 0.6 at both ends,
    # y' < 0 around t = 1/2
    ya, yb, da, db = 0.0, 0.1, 0.6, 0.6
    tv = hermite_vertex(ya, da, yb, db, 1.0)
    assert tv == pytest.approx(0.5)
    assert hermite_hides_turning(ya, da, yb, db, 1.0)
    assert hermite_vertex(0.0, 1.0, 1.0, 1.0, 1.0) == -1.0
    assert not hermite_hides_turning(0.0, 1.0, 1.0, 1.0, 1.0)


def test_lean_bifurcation_diagram_unchanged():
    model = geardyn.GearModel.seed_study(b=0.6)
    values = np.linspace(1.0, 1.6, 7)
    kw = dict(grid=(3, 3), transient=150, record=32, lle_periods=64, max_period=8)
    full = geardyn.bifurcation_diagram(model, "Omega", values, **kw)
    lean = geardyn.bifurcation_diagram(model, "Omega", values, lean=True, **kw)
    for v in ("y1", "y2", "lle", "le2"):
        a, c = full[v].values, lean[v].values
        assert np.array_equal(np.isnan(a), np.isnan(c))
        assert np.nanmax(np.abs(a - c)) <= 1e-12, v
    for v in ("label", "period", "p", "q", "status", "motion", "attractor", "work"):
        assert np.array_equal(full[v].values, lean[v].values), v
    assert np.all(np.isnan(lean["y1_min"].values))
    assert lean.attrs["lean"] and not full.attrs["lean"]


def test_basin_cells_unchanged():
    """The SCM kernel (always lean) gives the image cells of the full map."""
    model = geardyn.GearModel.seed_study(Omega=0.61, b=0.6)
    args = geardyn.stroboscopic.propagators(model).args
    lo1, lo2, n1, n2 = -1.5, -2.0, 70, 60
    d1, d2 = 4.0 / n1, 4.0 / n2
    dest = scm_destinations(*args, lo1, lo2, d1, d2, n1, n2, 1e6, 0)
    i1, i2 = np.divmod(np.arange(n1 * n2), n2)
    c = np.ascontiguousarray(np.column_stack((lo1 + (i1 + 0.5) * d1, lo2 + (i2 + 0.5) * d2)))
    y, _, _, st = strobe_batch(*args, c, 1, 0, False, 1e6, False)
    ref = np.array([cell_index(a, e, lo1, lo2, d1, d2, n1, n2) if s == 0 else -1
                    for (a, e), s in zip(y, st[:, L.ST_STATUS], strict=True)])
    ref[ref < 0] = n1 * n2
    assert np.array_equal(dest, ref)


def test_lean_flag_checked():
    model = geardyn.GearModel.seed_study()
    with pytest.raises(TypeError, match="lean"):
        geardyn.strobe(model, (0.1, 0.0), lean="yes")
    with pytest.raises(TypeError, match="lean"):
        geardyn.bifurcation_diagram(model, "Omega", [1.0, 1.1], lean=1)


@pytest.mark.parametrize("omega", [0.61, 1.5])
def test_lyapunov_kernels_share_one_exponent_step(omega):
    """The diagram engine's exponents (kernels.sweep) and lyapunov_run's are one computation
    (lyapunov.advance_frame): bitwise equal on the same trajectory, in both map modes."""
    from geardyn.kernels.lyapunov import lyapunov_run
    from geardyn.kernels.sweep import FO_LE2, FO_LLE, run_tasks

    model = geardyn.GearModel.seed_study(Omega=omega, b=0.6)
    coef, endmap, h, b = geardyn.stroboscopic.propagators(model).args
    y0 = np.array([[0.8, 0.1], [1.0, -0.5]])
    n_tr, n_lle = 40, 60
    sums, nd, *_ = lyapunov_run(coef, endmap, h, b, y0[1], n_tr, n_lle, n_lle + 1, 1e6)
    period = h * endmap.shape[0]
    one = np.ones(1, dtype=np.int64)
    for lean in (False, True):
        _, _, fout = run_tasks(coef, endmap, np.zeros(1, dtype=np.int64),
                               np.array([endmap.shape[0]]), np.array([h]), np.array([b]),
                               np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), one,
                               y0[1:], y0[1:], np.array([n_lle]), n_tr, 8, 0.0, 1e-6, 4, 1e6,
                               lean)
        assert nd == n_lle
        assert fout[0, FO_LLE] == sums[0] / (nd * period)
        assert fout[0, FO_LE2] == sums[1] / (nd * period)

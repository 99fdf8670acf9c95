"""The period map under the basin tools: the gear pair's compiled fast path or the generic flow.

SCM, the recurrence method, attractor identification, the saddle search and the stable-manifold
growth are written once, against the few map operations below.  For the seed's ``GearModel``
each operation is its hand-unrolled compiled kernel (``geardyn.kernels.cellmap``,
``recurrence``, ``invariant``, ``manifolds``: the fast path, unchanged); for any other
``PiecewiseLinearModel`` with two states it is the exact generic flow (``geardyn.flow``:
``strobe_flow`` for batches, ``orbit_flow`` for single trajectories with their monodromy,
saltation matrices of crossings and impacts included):

* ``cell_images`` / ``cell_destinations``: the image cell of every cell centre in another grid
  or its own (simple cell mapping's graph);
* ``recurrence``: each initial condition's own trajectory until it lies in a verified region
  of a periodic attractor or stays ``chaos_hits`` periods in a chaotic cloud (or, given a
  trusted cell grid, lies in a trusted cell: the SCM certification's boundary step);
* ``monodromy``, ``orbit_points``, ``orbit_counts``, ``largest_lyapunov``: what the attractor
  registry and the saddles need of an orbit;
* ``periodic_points``: Newton on ``P^n(x) = x`` from many starts (the generic path shoots each
  start with ``geardyn.shooting.shoot_model``, the one Newton on ``P^n``);
* ``preimage_path``: the inverse map ``P^-n`` along a path of targets (manifold growth), and
  ``preimages``: many targets, each from its own anchor (the manifolds' refinement);
* ``stable_projection``: points moved along a normal onto a saddle's stable manifold.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _checks
from ..flow import lyapunov_flow, orbit_flow, require_pwl_model, strobe_flow
from ..kernels.cellmap import cell_images as cell_images_kernel
from ..kernels.invariant import lyapunov_batch, newton_periodic_batch, preimages_batch
from ..kernels.invariant import preimage_path as preimage_path_kernel
from ..kernels.invariant import preimage_paths as preimage_paths_kernel
from ..kernels.manifolds import project_to_stable_batch
from ..kernels.recurrence import recurrence_map
from ..models.gear import GearModel
from ..shooting import characterise, newton_fixed_point, shoot_model
from ..stroboscopic import propagators

#: cells per batch of the generic cell map (bounds the memory of one ``strobe_flow`` call)
CELL_BATCH = 65536
#: most periods per recorded chunk of the generic recurrence (the chunks grow from 2; decisions
#: are taken period by period)
RECURRENCE_CHUNK = 32
#: label codes of the recurrence (those of ``geardyn.kernels.recurrence``)
DIVERGED = -2
UNRESOLVED = -3


def is_fast(model) -> bool:
    """True for the seed's ``GearModel`` (its compiled kernels), False for the generic flow."""
    return isinstance(model, GearModel)


def require_planar(model):
    """``model`` as a model of the basin tools: the ``GearModel`` or any 2-state
    ``PiecewiseLinearModel`` (a TypeError / ValueError naming the rule otherwise)."""
    if isinstance(model, GearModel):
        return _checks.require_model(model)
    require_pwl_model(model)
    if model.dimension != 2:
        raise ValueError(f"cell mapping, saddles and stable manifolds need a 2-state model; "
                         f"{type(model).__name__} has dimension {model.dimension} (use "
                         f"geardyn.basins.slice_basins on a 2-D slice)")
    return model


def _prop(model):
    return propagators(model).args


# -- cell mapping -------------------------------------------------------------------------------
def cell_images(model, source, grid, bound: float, exterior: int) -> np.ndarray:
    """Cell of ``grid`` that the image after one period of every cell centre of the grid
    ``source`` lies in: ``grid.n_cells`` where it stayed outside, ``grid.n_cells + 1`` where
    it diverged; an image outside is followed up to ``exterior`` more periods until it
    re-enters (``geardyn.kernels.cellmap.cell_images``, the same rule on the generic flow)."""
    n = grid.n_cells
    if is_fast(model):
        return cell_images_kernel(*_prop(model), *source.kernel_args, *grid.kernel_args, bound,
                                  exterior)
    dest = np.full(source.n_cells, n, dtype=np.int64)
    for start in range(0, source.n_cells, CELL_BATCH):
        todo = np.arange(start, min(source.n_cells, start + CELL_BATCH))
        x = source.centres(todo)
        for extra in range(exterior + 1):
            res = strobe_flow(model, x, 1, bound=bound)
            ok = res.status == 0
            dest[todo[~ok]] = n + 1
            k = grid.locate(res.y)
            hit = ok & (k >= 0)
            dest[todo[hit]] = k[hit]
            more = ok & (k < 0)
            todo, x = todo[more], res.y[more]
            if not len(todo) or extra == exterior:
                break
    return dest


def cell_destinations(model, grid, bound: float, exterior: int) -> np.ndarray:
    """Image cell of every cell centre of ``grid`` after one period (``grid.n_cells`` = sink:
    left the window or diverged): ``cell_images`` of the grid onto itself."""
    return np.minimum(cell_images(model, grid, grid, bound, exterior), grid.n_cells)


# -- recurrence -------------------------------------------------------------------------------
def _converged_to(x, pts, pt_att, pt_q) -> np.ndarray:
    """Attractor of the first verified ellipse containing each state (m, 2), else -1
    (``geardyn.kernels.recurrence.converged_to``)."""
    out = np.full(len(x), -1, dtype=np.int64)
    if not len(pts) or not len(x):
        return out
    e0 = x[:, None, 0] - pts[None, :, 0]
    e1 = x[:, None, 1] - pts[None, :, 1]
    with np.errstate(invalid="ignore", over="ignore"):
        q = (pt_q[None, :, 0] * e0 * e0 + 2.0 * pt_q[None, :, 1] * e0 * e1
             + pt_q[None, :, 2] * e1 * e1)
    inside = q < 1.0
    any_in = inside.any(axis=1)
    out[any_in] = pt_att[np.argmax(inside[any_in], axis=1)]
    return out


def _in_cloud(x, occ, occ_box) -> np.ndarray:
    """Index of the first chaotic cloud whose occupied fine cells contain each state, else -1
    (``geardyn.kernels.recurrence.in_cloud``)."""
    out = np.full(len(x), -1, dtype=np.int64)
    m = occ.shape[1] if occ.ndim == 3 else 0
    for c in range(occ.shape[0]):
        lo1, hi1, lo2, hi2 = occ_box[c]
        with np.errstate(invalid="ignore"):
            box = ((out < 0) & (x[:, 0] >= lo1) & (x[:, 0] < hi1) & (x[:, 1] >= lo2)
                   & (x[:, 1] < hi2))
        idx = np.nonzero(box)[0]
        i1 = np.minimum(((x[idx, 0] - lo1) / (hi1 - lo1) * m).astype(np.int64), m - 1)
        i2 = np.minimum(((x[idx, 1] - lo2) / (hi2 - lo2) * m).astype(np.int64), m - 1)
        out[idx[occ[c, i1, i2]]] = c
    return out


def recurrence(model, ics, pts, pt_att, pt_q, occ, occ_box, occ_att, chaos_hits: int,
               max_iter: int, bound: float, cells=None):
    """Every initial condition (m, 2) mapped until its own trajectory has converged
    (``geardyn.kernels.recurrence.recurrence_map``: the same decisions, taken after every
    period).  ``cells = (grid, cell_lab)``: a trusted cell grid (``cell_lab`` per flat cell,
    -1 where not trusted); a trajectory that lies in a trusted cell after at least one period
    takes its label.  Returns ``(label (m,) int32, iterations (m,) int32, y_end (m, 2),
    by_cell (m,) bool)``."""
    if cells is None:
        cgrid, cell_lab = None, np.empty(0, dtype=np.int32)
    else:
        cgrid, cell_lab = cells[0], np.ascontiguousarray(cells[1], dtype=np.int32)
    if is_fast(model):
        cargs = cgrid.kernel_args if cgrid is not None else (0.0, 0.0, 1.0, 1.0, 0, 0)
        return recurrence_map(*_prop(model), np.ascontiguousarray(ics), pts, pt_att, pt_q, occ,
                              occ_box, occ_att, chaos_hits, max_iter, bound, cell_lab, *cargs)
    ics = np.ascontiguousarray(ics, dtype=float)
    m = len(ics)
    label = np.full(m, UNRESOLVED, dtype=np.int32)
    iters = np.zeros(m, dtype=np.int32)
    y_end = ics.copy()
    by_cell = np.zeros(m, dtype=bool)
    cand = np.full(m, -1, dtype=np.int64)
    cnt = np.zeros(m, dtype=np.int64)
    open_ = np.ones(m, dtype=bool)

    def decide(idx, x, it):
        """Apply the convergence tests to the states ``x`` of the open trajectories ``idx``
        after ``it`` periods; returns the ones that stay open."""
        a = _converged_to(x, pts, pt_att, pt_q)
        done = a >= 0
        label[idx[done]] = a[done]
        if occ.shape[0]:
            c = _in_cloud(x, occ, occ_box)
            same = (c >= 0) & (c == cand[idx])
            cnt[idx] = np.where(same, cnt[idx] + 1, np.where(c >= 0, 1, 0))
            cand[idx] = c
            hit = ~done & (c >= 0) & (cnt[idx] >= chaos_hits)
            label[idx[hit]] = occ_att[c[hit]]
            done |= hit
        if len(cell_lab) and it > 0:
            k = cgrid.locate(x)
            trusted = ~done & (k >= 0)
            trusted[trusted] = cell_lab[k[trusted]] >= 0
            label[idx[trusted]] = cell_lab[k[trusted]]
            by_cell[idx[trusted]] = True
            done |= trusted
        iters[idx[done]] = it
        y_end[idx[done]] = x[done]
        open_[idx[done]] = False
        return ~done

    active = np.arange(m)
    x = ics.copy()
    keep = decide(active, x, 0)
    active, x = active[keep], x[keep]
    it, span = 0, 2
    while len(active) and it < max_iter:
        # chunks of 2, 4, ... RECURRENCE_CHUNK periods: most states decide within a few periods
        k = min(span, max_iter - it)
        span = min(2 * span, RECURRENCE_CHUNK)
        res = strobe_flow(model, x, k, record=k, bound=bound)
        rec = res.poincare
        with np.errstate(invalid="ignore"):
            valid = np.all(np.isfinite(rec), axis=2) & np.all(np.abs(rec) <= bound, axis=2)
        valid &= np.cumprod(valid, axis=1).astype(bool)
        for j in range(k):
            sel = open_[active] & valid[:, j]
            if sel.any():
                decide(active[sel], rec[sel, j], it + j + 1)
        # trajectories that diverged before deciding
        div = open_[active] & (res.status != 0)
        label[active[div]] = DIVERGED
        iters[active[div]] = it + valid[div].sum(axis=1) + 1
        open_[active[div]] = False
        it += k
        still = open_[active]
        y_end[active[still]] = res.y[still]
        iters[active[still]] = it
        active, x = active[still], res.y[still]
    return label, iters, y_end, by_cell


# -- orbits -----------------------------------------------------------------------------------
def monodromy(model, y, n: int) -> np.ndarray:
    """``D P^n`` at ``y`` (the exact monodromy, saltation matrices included)."""
    if is_fast(model):
        return characterise(model, y, n).monodromy
    _, jac, _, _, _ = orbit_flow(model, np.asarray(y, dtype=float), int(n), monodromy=True,
                                 log_capacity=0)
    return jac


def orbit_points(model, orbit) -> np.ndarray:
    """The n section points (n, 2) of a periodic orbit (``PeriodicOrbit`` or ``ModelOrbit``),
    ``y0`` first."""
    if is_fast(model):
        return orbit.poincare_points
    return orbit_poincare(model, orbit.y0, orbit.period)


def orbit_poincare(model, y0, n: int) -> np.ndarray:
    """The n section points of the n-periodic orbit through ``y0`` on the generic flow (y0
    first): ``P^k(y0)``, k = 0..n-1."""
    res = strobe_flow(model, y0, n, record=n)
    return np.vstack((y0[None, :], res.poincare[:-1]))


def orbit_counts(model, orbit) -> tuple[float, float]:
    """The first two label counts of an orbit over its n periods (the gear pair's impacts
    p and q; NaN where the model has fewer label events)."""
    if is_fast(model):
        return float(orbit.p), float(orbit.q)
    counts = [float(orbit.crossings[i, 1 if direction > 0 else 0])
              for i, direction in model.description.label_events]
    counts += [float("nan")] * 2
    return counts[0], counts[1]


def largest_lyapunov(model, start, periods: int, bound: float) -> tuple[float, float, float]:
    """``(largest exponent per unit tau, p_mean, q_mean)`` of the trajectory from ``start``
    over ``periods`` periods (no transient); on the generic flow the means are the first two
    label counts per period (``orbit_counts``), NaN where the model has fewer."""
    start = np.ascontiguousarray(np.asarray(start, dtype=float).reshape(1, 2))
    if is_fast(model):
        lle, pm, qm = lyapunov_batch(*_prop(model), start, 0, periods, bound)
        return float(lle[0]), float(pm[0]), float(qm[0])
    ex, status = lyapunov_flow(model, start[0], periods, 0, bound=bound)
    if status != 0:
        return float("nan"), float("nan"), float("nan")
    res = strobe_flow(model, start[0], periods, bound=bound)
    counts = [float(c) / periods for c in res.stats.label_counts(model.description.label_events)]
    counts += [float("nan")] * 2
    return float(ex[0]), counts[0], counts[1]


def periodic_points(model, starts, n: int, tol: float, max_iter: int, bound: float):
    """Newton on ``P^n(x) = x`` from every start (m, 2): ``(x (m, 2), residual (m,))``,
    residual inf where it failed (``geardyn.kernels.invariant.newton_periodic_batch``; the
    generic path shoots every start with ``shoot_model``)."""
    starts = np.ascontiguousarray(starts, dtype=float)
    if is_fast(model):
        return newton_periodic_batch(*_prop(model), starts, n, tol, max_iter, bound)
    xs = np.array(starts, copy=True)
    res = np.full(len(starts), math.inf)
    for i, s in enumerate(starts):
        orb = shoot_model(model, s, n, tol=tol, max_iter=max_iter, bound=bound)
        if orb.converged and np.all(np.isfinite(orb.y0)):
            xs[i] = orb.y0
            res[i] = orb.residual
    return xs, res


# -- the inverse map ----------------------------------------------------------------------------
def _map_jac(model, x, n, bound):
    """``(P^n(x), D P^n(x), ok)`` on the generic flow."""
    y, jac, stats, _, _ = orbit_flow(model, x, n, monodromy=True, bound=bound, log_capacity=0)
    ok = int(stats.status) == 0 and bool(np.all(np.isfinite(y)))
    return y, jac, ok


def _newton_to(model, x0, target, n, tol, max_iter, bound):
    """``x`` with ``P^n(x) = target`` near ``x0``: ``(x, D P^n(x), residual)``, residual inf on
    failure.  The damped Newton is shooting's (``geardyn.shooting.newton_fixed_point``, the one
    Newton on ``P^n``): it solves ``G(x) = 0`` with the Jacobian ``J - I`` of the ``J`` it is
    handed, so ``G = P^n(x) - target`` comes with ``J = D P^n(x) + I``."""
    eye = np.eye(len(target))

    def residual_of(x):
        y, jac, ok = _map_jac(model, x, n, bound)
        return y - target, jac + eye, (0 if ok else 1)

    x = np.array(x0, dtype=float)
    g, jac, status = residual_of(x)
    if status:
        return x, jac - eye, math.inf
    x, norm, converged, _, _ = newton_fixed_point(residual_of, x, g, jac, tol, max_iter)
    if not converged:
        return x, jac - eye, math.inf
    _, jac, ok = _map_jac(model, x, n, bound)
    return x, jac, (norm if ok else math.inf)


def preimage_path(model, targets, x_start, y_start, jac_start, n: int, tol: float,
                  bound: float, max_halvings: int):
    """Preimages ``x_j = P^-n(targets[j])`` along an ordered path of targets, by continuation
    from the anchor ``(x_start, y_start = P^n(x_start), jac_start)``: returns
    ``(x (m, 2), ok (m,), jac (m, 2, 2))``: ``geardyn.kernels.invariant.preimage_path`` for the
    ``GearModel``; on the generic flow the same continuation (sub-steps halved at most
    ``max_halvings`` times, guesses ``x + M^-1 (y_new - y)``) with shooting's Newton."""
    targets = np.ascontiguousarray(targets, dtype=float)
    if is_fast(model):
        return preimage_path_kernel(*_prop(model), targets, x_start, y_start, jac_start, n,
                                    tol, bound, max_halvings)
    m = len(targets)
    out = np.full((m, 2), np.nan)
    ok = np.zeros(m, dtype=bool)
    jacs = np.full((m, 2, 2), np.nan)
    xc, yc, jc = (np.array(v, dtype=float) for v in (x_start, y_start, jac_start))
    for j in range(m):
        y0 = yc.copy()
        s_done, ds, failed = 0.0, 1.0, False
        while s_done < 1.0:
            s_try = min(1.0, s_done + ds)
            tgt = y0 + s_try * (targets[j] - y0)
            try:
                guess = xc + np.linalg.solve(jc, tgt - yc)
            except np.linalg.LinAlgError:
                failed = True
                break
            xn, jn, res = _newton_to(model, guess, tgt, n, tol, 30, bound)
            if math.isfinite(res):
                xc, yc, jc = xn, tgt, jn
                s_done = s_try
                ds = min(1.0, 2.0 * ds)
            else:
                ds *= 0.5
                if ds < 0.5**max_halvings:
                    failed = True
                    break
        if not failed:
            out[j], ok[j], jacs[j] = xc, True, jc
    return out, ok, jacs


def preimages(model, targets, xs, ys, jacs, ns, tol: float, bound: float, max_halvings: int):
    """``x_j = P^-ns[j](targets[j])`` for every row of ``targets`` (m, 2), each continued from
    its own anchor ``(xs[j], ys[j] = P^ns[j](xs[j]), jacs[j])``: ``preimage_path`` of that one
    target from that anchor (``geardyn.kernels.invariant.preimages_batch``, in parallel, for
    the ``GearModel``).  Returns ``(x (m, 2), ok (m,), jac (m, 2, 2))``."""
    targets = np.ascontiguousarray(targets, dtype=float)
    if is_fast(model):
        return preimages_batch(*_prop(model), targets, *_anchors(xs, ys, jacs, ns), tol, bound,
                               max_halvings)
    # on the generic flow: one path of one target per row
    return preimage_paths(model, targets, np.arange(len(targets) + 1), xs, ys, jacs, ns, tol,
                          bound, max_halvings)


def _anchors(xs, ys, jacs, ns):
    return (np.ascontiguousarray(xs, dtype=float), np.ascontiguousarray(ys, dtype=float),
            np.ascontiguousarray(jacs, dtype=float), np.ascontiguousarray(ns, dtype=np.int64))


def preimage_paths(model, targets, starts, xs, ys, jacs, ns, tol: float, bound: float,
                   max_halvings: int):
    """Several ``preimage_path`` continuations at once: path ``k`` is
    ``targets[starts[k]:starts[k + 1]]`` with ``P^ns[k]`` from the anchor ``(xs[k], ys[k],
    jacs[k])`` (``geardyn.kernels.invariant.preimage_paths``, the paths in parallel, for the
    ``GearModel``).  Returns ``(x (m, 2), ok (m,), jac (m, 2, 2))`` over all targets."""
    targets = np.ascontiguousarray(targets, dtype=float)
    starts = np.ascontiguousarray(starts, dtype=np.int64)
    xs, ys, jacs, ns = _anchors(xs, ys, jacs, ns)
    if is_fast(model):
        return preimage_paths_kernel(*_prop(model), targets, starts, xs, ys, jacs, ns, tol,
                                     bound, max_halvings)
    m = len(targets)
    out = np.full((m, 2), np.nan)
    ok = np.zeros(m, dtype=bool)
    jac = np.full((m, 2, 2), np.nan)
    for k in range(len(ns)):
        a, e = starts[k], starts[k + 1]
        out[a:e], ok[a:e], jac[a:e] = preimage_path(model, targets[a:e], xs[k], ys[k], jacs[k],
                                                    int(ns[k]), tol, bound, max_halvings)
    return out, ok, jac


def stable_projection(model, xs, normals, sp, u_left, k_max: int, iterations: int, max_shift,
                      bound: float):
    """Each ``xs[i]`` moved along ``normals[i]`` onto the stable manifold of the saddle orbit
    with points ``sp`` (n, 2) (``geardyn.kernels.manifolds.project_to_stable_batch``, the same
    rule): ``(proj (m, 2), ok (m,))``."""
    if is_fast(model):
        return project_to_stable_batch(*_prop(model), xs, normals, sp, u_left, int(k_max),
                                       int(iterations), max_shift, bound)
    n = len(sp)
    m = len(xs)
    proj = np.array(xs, dtype=float, copy=True)
    ok = np.zeros(m, dtype=bool)
    total = k_max * n
    res = strobe_flow(model, xs, total, record=total, bound=bound)
    rec = res.poincare  # (m, total, 2)
    for i in range(m):
        with np.errstate(invalid="ignore"):
            d = np.sum((rec[i][:, None, :] - sp[None, :, :]) ** 2, axis=2)  # (total, n)
        d = np.where(np.isfinite(d), d, np.inf)
        if not np.isfinite(d).any():
            continue
        flat = int(np.argmin(d))  # the first closest approach (period, saddle point)
        periods, jbest = flat // n + 1, flat % n
        if res.status[i] != 0 and not np.all(np.isfinite(rec[i, :periods])):
            continue
        u, p, v = u_left[jbest], sp[jbest], normals[i]
        t, good = 0.0, True
        for _ in range(iterations):
            y, jac, okm = _map_jac(model, xs[i] + t * v, periods, bound)
            if not okm:
                good = False
                break
            g = float(u @ (y - p))
            dg = float(u @ (jac @ v))
            if dg == 0.0:
                good = False
                break
            dt = -g / dg
            t += dt
            if abs(dt) < 1e-13 * (1.0 + abs(t)):
                break
        if good and abs(t) <= max_shift[i]:
            proj[i] = xs[i] + t * v
            ok[i] = True
    return proj, ok

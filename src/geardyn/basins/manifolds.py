"""Stable manifolds of saddles by exact backward iteration of the period map.

Backward integration here means iterating the *inverse* stroboscopic map: ``x = P^-N(y)`` is
found by Newton's method on ``P^N(x) = y`` with the exact monodromy as Jacobian, with
continuation along the curve (``geardyn.basins.maps.preimage_path``: the compiled
``geardyn.kernels.invariant.preimage_path`` for the seed's ``GearModel``, the same steps on the
generic flow for any other 2-state model).  This is the exact backward-time flow map (the flow
is a homeomorphism, so the preimage is unique and every solution is verified to ``tol``), it
reuses the fast forward map and it avoids the reversed-time integration of the anti-damped
system with event location.  Where a model's map is not invertible (states that stick to a stop
and release together), Newton fails there and those points are dropped (``ok`` False).

Algorithm (one branch of the stable manifold of the saddle point ``p`` of ``P^n`` with stable
eigenvector ``v`` and multiplier ``mu_s``; ``N = n``, or ``2n`` when ``mu_s < 0`` so that each
branch maps to itself): a fundamental segment ``p + s v``, ``s`` from ``delta |mu|`` to
``delta`` (``mu = mu_s^(N/n)``), is mapped backwards level by level; each level is refined by
inserting mid-points of its targets wherever consecutive preimages are further apart than
``ds``.  Inserted points are off the manifold by the interpolation error, which the inverse map
contracts (the manifold attracts under backward iteration).  Points far outside the window are
dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..models.gear import GearModel
from ..stroboscopic import DEFAULT_BOUND
from .maps import monodromy, preimage_paths, preimages, stable_projection
from .saddles import Saddle


def _box(window, pad):
    (a1, b1), (a2, b2) = window
    w1, w2 = b1 - a1, b2 - a2
    return a1 - pad * w1, b1 + pad * w1, a2 - pad * w2, b2 + pad * w2


def _inside(pts, box):
    return ((pts[:, 0] >= box[0]) & (pts[:, 0] <= box[1]) & (pts[:, 1] >= box[2])
            & (pts[:, 1] <= box[3]))


@dataclass
class _Branch:
    """One branch of a stable manifold while it grows: the targets of its next level, the
    anchor ``(x, y = P^n(x), D P^n(x))`` of their continuation, the levels so far."""

    n: int
    targets: np.ndarray
    anchor: tuple
    pieces: list
    total: int
    active: bool = True


def _start_branch(model, saddle: Saddle, j: int, sign: float, delta: float) -> _Branch:
    """The fundamental segment ``p + s v``, ``s`` from ``delta |mu|`` to ``delta`` (``mu`` the
    stable multiplier of ``P^N``, ``N = n`` or ``2n`` when ``mu_s < 0``), anchored at ``p``."""
    p = saddle.points[j].copy()
    v = saddle.stable_vectors[j]
    mu = saddle.mu_s
    big_n = saddle.period if mu > 0 else 2 * saddle.period
    mu_n = abs(mu) if mu > 0 else mu * mu
    mono = monodromy(model, p, big_n)
    s = delta * np.geomspace(mu_n, 1.0, 8)
    targets = p + sign * s[:, None] * v[None, :]
    return _Branch(big_n, targets, (p.copy(), p.copy(), mono.copy()),
                   [np.vstack((p, targets))], len(targets) + 1)


def grow_branches(model, branches: list, window, *, ds: float, max_levels: int,
                  max_points: int, pad: float, tol: float, bound: float) -> list:
    """Grow the branches level by level (module docstring), all together: each level's paths
    in one parallel call (``maps.preimage_paths``), each refinement round's mid-points of all
    branches in one (``_refine``); every branch gets the points it would get alone.  Returns
    one polyline per branch, NaN rows where it leaves the padded box."""
    box = _box(window, pad)
    for _level in range(max_levels):
        act = [br for br in branches if br.active]
        if not act:
            break
        sizes = np.array([len(br.targets) for br in act])
        starts = np.concatenate(([0], np.cumsum(sizes)))
        pre, ok, jac = preimage_paths(
            model, np.vstack([br.targets for br in act]), starts,
            [br.anchor[0] for br in act], [br.anchor[1] for br in act],
            [br.anchor[2] for br in act], [br.n for br in act], tol, bound, 12)
        level = [(br.targets, pre[a:e], ok[a:e], jac[a:e])
                 for br, a, e in zip(act, starts[:-1], starts[1:], strict=True)]
        refined = _refine(model, level, [br.n for br in act],
                          [max_points - br.total for br in act], box, ds, tol, bound)
        for br, (tg, pr, oks, jc) in zip(act, refined, strict=True):
            br.total += len(tg) - len(br.targets)
            keep = oks & _inside(np.where(np.isfinite(pr), pr, 1e300), box)
            if not keep.any():
                br.active = False
                continue
            level_pts = pr.copy()
            level_pts[~keep] = np.nan
            br.pieces.append(level_pts)
            br.total += int(keep.sum())
            # next level: the kept preimages, anchored at the last kept (x, y) pair
            last = np.nonzero(keep)[0][-1]
            br.anchor = (pr[last].copy(), tg[last].copy(), jc[last].copy())
            br.targets = pr[keep]
            if br.total >= max_points:
                br.active = False
    return [_break_long(np.vstack(br.pieces), 2.0 * ds) for br in branches]


def _options(window, delta, ds):
    (a1, b1), (a2, b2) = window
    diag = float(np.hypot(b1 - a1, b2 - a2))
    return (1e-4 * diag if delta is None else float(delta),
            0.01 * diag if ds is None else float(ds))


def stable_branch(model: GearModel, saddle: Saddle, j: int, sign: float, window, *,
                  delta: float | None = None, ds: float | None = None, max_levels: int = 14,
                  max_points: int = 1200, pad: float = 0.5, tol: float = 1e-11,
                  bound: float = DEFAULT_BOUND) -> np.ndarray:
    """One branch (``sign`` = +-1) of the stable manifold at orbit point ``j``: a polyline
    (k, 2) ordered from the saddle outwards, with NaN rows where it leaves the padded box
    (``delta`` default 1e-4, ``ds`` 1e-2 of the window's diagonal)."""
    delta, ds = _options(window, delta, ds)
    return grow_branches(model, [_start_branch(model, saddle, j, sign, delta)], window, ds=ds,
                         max_levels=max_levels, max_points=max_points, pad=pad, tol=tol,
                         bound=bound)[0]


def _refine(model, level, ns, rooms, box, ds, tol, bound):
    """Insert target mid-points where consecutive preimages are further apart than ``ds``
    (one of the two in the padded ``box``), in up to 8 rounds per branch (a branch stops after
    a round without insertion), at most ``rooms[k]`` points in branch ``k`` (taken in path
    order; a mid-point whose preimage fails is not inserted and does not count).  Each
    mid-point's preimage is continued from its left neighbour's solution; a round's mid-points
    of all branches are solved at once (``maps.preimages``).  ``level``: per branch
    ``(targets, preimages, ok, jacobians)``; returns them refined."""
    level = [list(v) for v in level]
    inserted = [0] * len(level)
    going = [True] * len(level)
    for _round in range(8):
        cands = []
        for k, (_tg, pr, oks, _jc) in enumerate(level):
            if not going[k]:
                cands.append(np.empty(0, dtype=np.int64))
                continue
            left_in = _inside(np.where(np.isfinite(pr), pr, 1e300), box)
            gap = np.linalg.norm(pr[1:] - pr[:-1], axis=1)
            with np.errstate(invalid="ignore"):
                cands.append(np.nonzero(oks[1:] & oks[:-1] & (gap > ds)
                                        & (left_in[1:] | left_in[:-1]))[0] + 1)
        accepted = [[] for _ in level]
        while True:
            take = [c[: max(0, rooms[k] - inserted[k])] for k, c in enumerate(cands)]
            cands = [c[len(t):] for c, t in zip(cands, take, strict=True)]
            if not sum(len(t) for t in take):
                break
            mid = np.vstack([0.5 * (level[k][0][t] + level[k][0][t - 1])
                             for k, t in enumerate(take)])
            rows = [(k, i) for k, t in enumerate(take) for i in t]
            xm, okm, jm = preimages(model, mid, [level[k][1][i - 1] for k, i in rows],
                                    [level[k][0][i - 1] for k, i in rows],
                                    [level[k][3][i - 1] for k, i in rows],
                                    [ns[k] for k, _ in rows], tol, bound, 12)
            for r, (k, i) in enumerate(rows):
                if okm[r]:
                    accepted[k].append((i, mid[r], xm[r], jm[r]))
                    inserted[k] += 1
        for k, acc in enumerate(accepted):
            if not going[k]:
                continue
            if not acc:
                going[k] = False
                continue
            at = np.array([a[0] for a in acc])
            tg, pr, oks, jc = level[k]
            level[k] = [np.insert(tg, at, np.array([a[1] for a in acc]), axis=0),
                        np.insert(pr, at, np.array([a[2] for a in acc]), axis=0),
                        np.insert(oks, at, True),
                        np.insert(jc, at, np.array([a[3] for a in acc]), axis=0)]
        if not any(going):
            break
    return [tuple(v) for v in level]


def _break_long(pl, limit):
    """Insert NaN rows between consecutive points further apart than ``limit`` (where the
    refinement stopped), so that no chord across a fold is drawn or sampled."""
    if len(pl) < 2:
        return pl
    step = np.linalg.norm(np.diff(pl, axis=0), axis=1)
    cut = np.nonzero(step > limit)[0]
    if not len(cut):
        return pl
    return np.insert(pl, cut + 1, np.nan, axis=0)


def stable_manifold(model: GearModel, saddle: Saddle, window, **options) -> list[np.ndarray]:
    """Both branches of the stable manifold at every point of the saddle orbit (list of
    polylines, in the order (point 0, +), (point 0, -), (point 1, +), ...; NaN rows separate
    pieces), grown together (``stable_manifolds``)."""
    return stable_manifolds(model, [saddle], window, **options)[0]


def stable_manifolds(model: GearModel, saddles, window, *, delta: float | None = None,
                     ds: float | None = None, max_levels: int = 14, max_points: int = 1200,
                     pad: float = 0.5, tol: float = 1e-11,
                     bound: float = DEFAULT_BOUND) -> list[list[np.ndarray]]:
    """The stable manifolds (``stable_manifold``) of several saddles, every branch of every
    saddle grown together (``grow_branches``: the same polylines as one branch at a time,
    computed in parallel)."""
    delta, ds = _options(window, delta, ds)
    branches, owner = [], []
    for k, s in enumerate(saddles):
        for j in range(s.period):
            for sign in (1.0, -1.0):
                branches.append(_start_branch(model, s, j, sign, delta))
                owner.append(k)
    lines = grow_branches(model, branches, window, ds=ds, max_levels=max_levels,
                          max_points=max_points, pad=pad, tol=tol, bound=bound)
    out = [[] for _ in saddles]
    for k, pl in zip(owner, lines, strict=True):
        out[k].append(pl)
    return out


def project_to_stable_points(model: GearModel, saddle: Saddle, xs, normals, *,
                             k_max: int = 40, iterations: int = 8):
    """Move each point ``xs[i]`` (m, 2) along ``normals[i]`` onto the stable manifold of the
    saddle orbit, all points at once in compiled code
    (``geardyn.kernels.manifolds.project_to_stable_batch``).

    The forward orbit of a point on the stable manifold converges to the saddle.  With ``k``
    the number of periods (at most ``k_max n``) after which the orbit of ``x`` comes closest to
    a point ``p`` of the saddle orbit, Newton solves ``u . (P^k(x + t normal) - p) = 0`` for
    ``t`` (``u`` the left eigenvector of the unstable multiplier of the monodromy of ``P^n`` at
    ``p``, the derivative from the exact monodromy of ``P^k``).  Returns ``(proj (m, 2),
    ok (m,))``: ``ok`` is False where the orbit diverged or the shift exceeds
    ``1e-2 (1 + max|x|)``."""
    xs = np.ascontiguousarray(np.atleast_2d(np.asarray(xs, dtype=float)))
    normals = np.ascontiguousarray(np.atleast_2d(np.asarray(normals, dtype=float)))
    if xs.shape != normals.shape or xs.ndim != 2 or xs.shape[1] != 2:
        raise ValueError(f"xs and normals must both have shape (m, 2), got {xs.shape} and "
                         f"{normals.shape}")
    if not len(xs):
        return np.empty((0, 2)), np.zeros(0, dtype=bool)
    n = saddle.period
    u = np.empty((n, 2))
    for j, p in enumerate(saddle.points):
        w, vl = np.linalg.eig(monodromy(model, p, n).T)  # left eigenvectors
        u[j] = np.real(vl[:, int(np.argmax(np.abs(w)))])
    max_shift = 1e-2 * (1.0 + np.abs(xs).max(axis=1))
    return stable_projection(model, xs, normals,
                             np.ascontiguousarray(saddle.points, dtype=float), u, int(k_max),
                             int(iterations), max_shift, DEFAULT_BOUND)


def project_to_stable(model: GearModel, saddle: Saddle, x, normal, *, k_max: int = 40,
                      iterations: int = 8) -> np.ndarray | None:
    """One point ``x`` moved along ``normal`` onto the stable manifold of the saddle orbit
    (``project_to_stable_points``), or None when the orbit never comes close."""
    proj, ok = project_to_stable_points(model, saddle, np.asarray(x, dtype=float)[None, :],
                                        np.asarray(normal, dtype=float)[None, :],
                                        k_max=k_max, iterations=iterations)
    return proj[0] if ok[0] else None


def sample_manifold(polylines, window, n: int, rng, margin: float):
    """Up to ``n`` points of the polylines inside the window (at least ``margin`` from its
    edges) with unit normals from their neighbours: at ``x_i`` the chord ``t = x_(i+1) -
    x_(i-1)`` turned by 90 degrees, ``(-t_2, t_1) / |t|`` (points whose chord is zero or
    longer than 5 % of the window's diagonal, or next to a NaN row, are skipped)."""
    (a1, b1), (a2, b2) = window
    limit = 0.05 * np.hypot(b1 - a1, b2 - a2)
    pts, nrm = [], []
    for pl in polylines:
        pl = np.asarray(pl, dtype=float)
        if len(pl) < 3:
            continue
        a, x, c = pl[:-2], pl[1:-1], pl[2:]
        t = c - a
        nt = np.linalg.norm(t, axis=1)
        with np.errstate(invalid="ignore"):
            good = (np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(c), axis=1)
                    & np.all(np.isfinite(x), axis=1)
                    & (a1 + margin < x[:, 0]) & (x[:, 0] < b1 - margin)
                    & (a2 + margin < x[:, 1]) & (x[:, 1] < b2 - margin)
                    & (nt != 0) & (nt <= limit))
        pts.append(x[good])
        nrm.append(np.column_stack((-t[good, 1], t[good, 0])) / nt[good, None])
    pts = np.vstack(pts) if pts else np.empty((0, 2))
    nrm = np.vstack(nrm) if nrm else np.empty((0, 2))
    if not len(pts):
        return np.empty((0, 2)), np.empty((0, 2))
    if len(pts) > n:
        idx = rng.choice(len(pts), n, replace=False)
        pts, nrm = pts[idx], nrm[idx]
    return pts, nrm

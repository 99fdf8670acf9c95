"""The least-squares fit of an identification: matching the jumps to the folds, the weighted
fit under a matching (work-capped), the other matchings the data allow, and the chi^2
goodness-of-fit test with the standardized residuals that name the measurements that do not
fit."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.stats

from ..continuation.sensitivity import EventSolveError
from .forward import WorkCapReached

#: relative singular value below which a parameter combination is not determined by the data
RANK_TOL = 1e-8
#: most measurement-to-fold assignments screened for alternative matchings
MAX_ASSIGNMENTS = 5000
#: significance level of the goodness-of-fit test: with known errors a weighted SSR above the
#: ``1 - MISFIT_ALPHA`` quantile of chi^2_dof is a misfit
MISFIT_ALPHA = 1e-3
#: residual (weighted) of a measurement whose model value cannot be solved
FAILED_RESIDUAL = 1e3


@dataclass
class FitResult:
    """The end of one least-squares fit: ``x`` the best point evaluated, ``fun`` its weighted
    residuals, ``success`` (converged), ``message``, ``nfev``, ``capped`` (stopped by the work
    cap)."""

    x: np.ndarray
    fun: np.ndarray
    success: bool
    message: str
    nfev: int
    capped: bool = False

    @property
    def ssr(self) -> float:
        return float(self.fun @ self.fun)


def nearest_matching(forward, theta, directions, omega) -> tuple:
    """Each jump's nearest fold of its direction at ``theta``."""
    cands = forward.cands
    pred = [forward.folds.value(theta, k) for k in range(len(cands))]
    out = []
    for d, w in zip(directions, omega, strict=True):
        ks = [k for k, (dk, _) in enumerate(cands) if dk == d and math.isfinite(pred[k])]
        if not ks:
            raise ValueError(f"no {d!r} fold of the model can be followed to "
                             f"{dict(zip(forward.names, theta.tolist(), strict=True))}")
        out.append(min(ks, key=lambda k, w=w: abs(pred[k] - w)))
    return tuple(out)


def fit(forward, index, start, obs, s, lb, ub, max_nfev) -> FitResult:
    """``scipy.optimize.least_squares`` (trf, bounded) on ``(model - obs) / s`` with the jumps
    matched to the folds ``index``; the best point evaluated is kept, so a fit stopped by the
    work cap (``WorkCapReached``) ends there."""
    m, n = len(obs), len(start)
    best = {"ssr": math.inf, "x": np.asarray(start, dtype=float), "r": np.full(m, math.nan)}
    count = [0]

    def fun(th):
        count[0] += 1
        try:
            vals, _ = forward(th, index)
        except EventSolveError:
            return np.full(m, FAILED_RESIDUAL)
        r = (vals - obs) / s
        if float(r @ r) < best["ssr"]:
            best.update(ssr=float(r @ r), x=np.array(th, dtype=float), r=r)
        return r

    def jac(th):
        try:
            _, rows = forward(th, index)
        except EventSolveError:
            return np.zeros((m, n))
        return rows / s[:, None]

    try:
        sol = scipy.optimize.least_squares(fun, start, jac=jac, bounds=(lb, ub), method="trf",
                                           x_scale=_x_scale(jac(start)), max_nfev=max_nfev,
                                           xtol=1e-12, ftol=1e-12, gtol=1e-12)
    except WorkCapReached as exc:
        return FitResult(best["x"], best["r"], False, str(exc), count[0], capped=True)
    return FitResult(sol.x, sol.fun, bool(sol.success), str(sol.message), int(sol.nfev))


def _x_scale(j0):
    """The trust region's variable scales: ``"jac"`` (the inverse column norms of the Jacobian,
    updated as it goes), unless a parameter is invisible to the data at the start (a column
    below ``RANK_TOL`` of the largest, e.g. b for jumps of the low branch only): its inverse
    norm would be unbounded and the fit would carry it off to 1e4, so the scales are then
    fixed, those of the invisible parameters at the largest column's."""
    norms = np.linalg.norm(j0, axis=0)
    top = float(np.max(norms)) if norms.size else 0.0
    if not top > 0 or np.all(norms > RANK_TOL * top):
        return "jac"
    return 1.0 / np.where(norms > RANK_TOL * top, norms, top)


def fit_matched(forward, theta, meas, lb, ub, max_nfev, cap):
    """Fit with the nearest matching at ``theta``, match again at the estimate and refit until
    the matching is stable (at most 5 times); the fits may use ``cap`` Newton solves of the
    fold systems.  Returns (index, FitResult, nfev)."""
    index = nearest_matching(forward, theta, meas.directions, meas.omega)
    forward.folds.set_cap(cap)
    nfev = 0
    sol = None
    for _ in range(5):
        sol = fit(forward, index, theta, meas.obs, meas.s, lb, ub, max_nfev)
        nfev += sol.nfev
        theta = sol.x
        if sol.capped:
            break
        try:
            new = nearest_matching(forward, theta, meas.directions, meas.omega)
        except (ValueError, WorkCapReached):
            break
        if new == index:
            break
        index = new
    return index, sol, nfev


def other_matchings(forward, index, sol, meas, lb, ub, max_nfev, threshold):
    """Fits of the other matchings whose linearised refit from ``sol.x`` comes within
    ``threshold`` (``[(ssr, matching, FitResult)]``), their number of evaluations, and whether
    the work cap ended the screening (the fit of the matching it stopped in is left out)."""
    others, nfev = [], 0
    try:
        alts = assignments(sol.x, index, forward, meas, threshold)
    except WorkCapReached:
        return others, nfev, True
    for alt in alts:
        sa = fit(forward, alt, sol.x, meas.obs, meas.s, lb, ub, max_nfev)
        nfev += sa.nfev
        if sa.capped:
            return others, nfev, True
        others.append((sa.ssr, alt, sa))
    return others, nfev, False


def assignments(theta, index, forward, meas, threshold) -> list[tuple]:
    """Matchings of the jumps to the folds other than ``index`` worth a fit: every assignment
    of each jump to a fold of its direction (folds may change order with the parameters, so
    none is excluded by order), whose linearised refit from ``theta`` (values and derivatives
    of every fold at ``theta``) has a weighted SSR below ``threshold`` and a regular Jacobian.
    At most ``MAX_ASSIGNMENTS`` are screened (none beyond: the intervals then cover the best
    matching only)."""
    cands, directions, omega, obs, s = (forward.cands, meas.directions, meas.omega, meas.obs,
                                        meas.s)
    n = len(theta)
    pred, drow = {}, {}
    for k in range(len(cands)):
        try:
            v, d = forward.folds(theta, (k,))
        except EventSolveError:
            continue
        pred[k], drow[k] = float(v[0]), d[0]
    try:
        base_vals, base_rows = forward(theta, index)
    except EventSolveError:
        return []
    per_dir = []
    for d in ("up", "down"):
        idx = sorted((i for i, dd in enumerate(directions) if dd == d), key=lambda i: omega[i])
        if not idx:
            continue
        ks = sorted((k for k, (dk, _) in enumerate(cands) if dk == d and k in pred),
                    key=lambda k: pred[k])
        if not ks:
            return []
        per_dir.append((idx, ks))
    if math.prod(len(ks) ** len(idx) for idx, ks in per_dir) > MAX_ASSIGNMENTS:
        return []
    nj = len(directions)
    out = []
    for combos in itertools.product(*[itertools.product(range(len(ks)), repeat=len(idx))
                                      for idx, ks in per_dir]):
        alt = [0] * nj
        for (idx, ks), combo in zip(per_dir, combos, strict=True):
            for i, c in zip(idx, combo, strict=True):
                alt[i] = ks[c]
        alt = tuple(alt)
        if alt == tuple(index):
            continue
        vals, rows = base_vals.copy(), base_rows.copy()
        vals[:nj] = [pred[k] for k in alt]
        rows[:nj] = [drow[k] for k in alt]
        r = (vals - obs) / s
        jw = rows / s[:, None]
        sv = np.linalg.svd(jw, compute_uv=False)
        if len(sv) < n or not sv[-1] > RANK_TOL * sv[0]:
            continue
        step = np.linalg.lstsq(jw, r, rcond=None)[0]
        res = r - jw @ step
        if float(res @ res) <= threshold:
            out.append(alt)
    return out


def standardized_residuals(r, jw, free=None) -> np.ndarray:
    """``t_i = r_i / sqrt(1 - h_ii)``, ``h = J (J^T J)^+ J^T`` the hat matrix of the weighted
    Jacobian ``jw`` (its columns ``free``: a parameter held at a bound of the fit is not fitted
    there): ``t_i^2`` is the drop of the weighted SSR when measurement ``i`` is left out of the
    (linearised) fit.  NaN where ``1 - h_ii`` vanishes (the measurement alone determines a
    parameter combination; leaving it out, the others fit exactly as well)."""
    r = np.asarray(r, dtype=float)
    if not np.all(np.isfinite(jw)) or not np.all(np.isfinite(r)):
        return np.full(len(r), math.nan)
    jw = jw if free is None else jw[:, np.asarray(free, dtype=bool)]
    if jw.shape[1] == 0:
        return r.copy()
    h = np.einsum("ij,ji->i", jw, np.linalg.pinv(jw))
    free = 1.0 - h
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(free > 1e-9, r / np.sqrt(np.maximum(free, 1e-300)), math.nan)


def goodness_of_fit(ssr, dof) -> float:
    """``P(chi^2_k > ssr)`` with ``k = max(dof, 1)`` (with known errors the minimum weighted SSR
    of a correct model is chi^2_dof; with no degree of freedom left a correct model fits
    exactly, and a positive SSR is tested as if one were)."""
    return float(scipy.stats.chi2.sf(ssr, max(int(dof), 1)))


def misfit_limit(dof) -> float:
    """The weighted SSR above which a fit is a misfit: the ``1 - MISFIT_ALPHA`` quantile of
    ``chi^2_k``, ``k = max(dof, 1)``."""
    return float(scipy.stats.chi2.isf(MISFIT_ALPHA, max(int(dof), 1)))


def linearised_ssr(r, jw) -> float:
    """The weighted SSR a Gauss-Newton step from the point would reach (the linear model's
    minimum): ``|| r - J dtheta ||^2`` minimised over ``dtheta``."""
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(jw))):
        return math.nan
    step = np.linalg.lstsq(jw, r, rcond=None)[0]
    res = r - jw @ step
    return float(res @ res)


def misfit_indices(r, jw, free) -> tuple[list[int], bool]:
    """The measurements that do not fit, by greedy deletion on the linearised fit (Jacobian
    ``jw``, its columns ``free`` fitted): while the measurements kept fail the goodness-of-fit
    test, the one with the largest standardized residual of the refit without those already
    named is named, until the rest fit or leave no degree of freedom.  Returns (named,
    ambiguous): ambiguous when one degree of freedom is left and several standardized residuals
    are equal (as they all are with one degree of freedom): the data cannot tell which of them
    is off, and all are named."""
    r = np.asarray(r, dtype=float)
    keep = np.ones(len(r), dtype=bool)
    jf = jw[:, np.asarray(free, dtype=bool)] if np.all(np.isfinite(jw)) else None
    n_free = 0 if jf is None else jf.shape[1]
    named: list[int] = []
    while True:
        left = int(keep.sum()) - n_free
        rk = r[keep]
        if n_free:
            jk = jf[keep]
            e = rk - jk @ np.linalg.lstsq(jk, rk, rcond=None)[0]
            t = standardized_residuals(e, jk)
        else:
            e, t = rk, rk.copy()
        if named and (left < 1 or float(e @ e) <= misfit_limit(left)):
            return named, False
        score = np.where(np.isfinite(t), np.abs(t), 0.0)
        if left < 1 or not np.any(score > 0):
            return (named or [int(np.argmax(np.where(np.isfinite(r), np.abs(r), 0.0)))]), False
        idx = np.flatnonzero(keep)
        order = np.argsort(-score, kind="stable")
        ties = [int(idx[j]) for j in order if score[j] >= score[order[0]] * (1 - 1e-6)]
        if len(ties) > 1 and left == 1:
            return named + ties, True
        named.append(ties[0])
        keep[ties[0]] = False

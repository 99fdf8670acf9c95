"""The assessment of a fit: separability, conditioning, the chi^2 goodness-of-fit test (which
measurements do not fit, and whether any fold reached them), the status and its message, and
the estimates and linearised intervals the status supports."""

from __future__ import annotations

import math

import numpy as np

from ..continuation.sensitivity import EventSolveError
from . import fit as _fit
from . import intervals as _iv
from .result import NO_ESTIMATE, Identification, Match

#: condition number of the weighted Jacobian above which the estimates are flagged
COND_LIMIT = 1e6


def assess(forward, meas, names, index, sol, lb, ub) -> dict:
    """Status, message and the quantities at the end of the fit ``sol`` (a dict: status,
    message, r, jw, sv, cond, inf_params, t, ssr, p, dof, scale, quant, qj; ``lb``, ``ub`` the
    fit's bounds: a parameter held at one is left out of the standardized residuals)."""
    m, n = len(meas.obs), len(names)
    dof = m - n
    failed = None
    try:
        vals, rows = forward(sol.x, index)
        r, jw = (vals - meas.obs) / meas.s, rows / meas.s[:, None]
    except EventSolveError as exc:
        failed = exc
        r, jw = np.asarray(sol.fun, dtype=float), np.full((m, n), math.nan)
    finite = bool(np.all(np.isfinite(jw)))
    sv = np.linalg.svd(jw, compute_uv=False) if finite else np.full(n, math.nan)
    sv = np.concatenate([sv, np.zeros(max(0, n - len(sv)))])
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    ssr = float(r @ r)
    p = _fit.goodness_of_fit(ssr, dof) if meas.known and math.isfinite(ssr) else math.nan
    x = np.asarray(sol.x, dtype=float)
    tol = 1e-10 * np.maximum(1.0, np.abs(x))
    free = ~((x - lb <= tol) | (ub - x <= tol))
    t = _fit.standardized_residuals(r, jw, free)
    out = {"r": r, "jw": jw, "sv": sv, "cond": cond, "inf_params": set(), "t": t, "ssr": ssr,
           "p": p, "dof": dof, "status": "ok", "message": ""}
    misfit = p < _fit.MISFIT_ALPHA
    if failed is not None:
        out["status"] = "misfit" if misfit else "forward_failed"
        out["message"] = (_misfit_message(out, forward, meas, index, names, free)
                          + f"; the fit was driven to where the model events cannot be "
                          f"solved ({failed})" if misfit
                          else f"the model events could not be solved: {failed}")
    elif m < n or not sv[-1] > _fit.RANK_TOL * sv[0]:
        _not_separable(out, names, index, meas)
    elif misfit and (sol.success or _fit.goodness_of_fit(_fit.linearised_ssr(r, jw), dof)
                     < _fit.MISFIT_ALPHA):
        out["status"] = "misfit"
        out["message"] = _misfit_message(out, forward, meas, index, names, free) + (
            "" if sol.success else f" (the fit stopped: {sol.message}; a Gauss-Newton step "
            f"from there would not fit either)")
    elif not sol.success:
        out["status"] = "not_converged"
        out["message"] = (f"least squares did not converge ({sol.message}) at weighted SSR "
                          f"{ssr:.4g}: no estimate")
    elif cond > COND_LIMIT:
        out["status"] = "ill_conditioned"
        out["message"] = (f"the weighted Jacobian is ill conditioned (condition {cond:.3g} > "
                          f"{COND_LIMIT:g}): the parameters are barely separable by these data")
    _scale(out, meas.known, dof, m, n)
    return out


def _not_separable(out, names, index, meas):
    m, n = len(meas.obs), len(names)
    sv, jw = out["sv"], out["jw"]
    rank = int(np.sum(sv > _fit.RANK_TOL * sv[0]))
    _, _, vt = np.linalg.svd(jw, full_matrices=True)
    null = vt[rank:]
    out["inf_params"] = {p for k, p in enumerate(names) if np.any(np.abs(null[:, k]) > 1e-6)}
    n_events = len(set(index)) + (0 if meas.runup_omegas is None else len(meas.runup_omegas))
    out["status"] = "not_separable"
    out["message"] = (f"the data cannot separate the parameters: {m} measurement"
                      f"{'s' if m != 1 else ''} of {n_events} distinct quantit"
                      f"{'ies' if n_events != 1 else 'y'} for {n} parameters "
                      f"({', '.join(names)}); not determined: "
                      f"{', '.join(sorted(out['inf_params']))} (rank {rank} < {n}): no estimate "
                      f"of {'it' if len(out['inf_params']) == 1 else 'them'}")


def _scale(out, known, dof, m, n):
    """The variance factor and the quantiles (a missing variance is "no_variance")."""
    out["scale"] = 1.0
    out["quant"], out["qj"] = _iv.quantiles(known, dof, n)
    if not known:
        if dof > 0:
            out["scale"] = out["ssr"] / dof
        else:
            out["scale"] = math.nan
            if out["status"] == "ok":
                out["status"] = "no_variance"
                out["message"] = (f"{m} measurements for {n} parameters leave no degree of "
                                  f"freedom to estimate the measurement error: pass sigma or "
                                  f"rel_sigma")


def _misfit_message(out, forward, meas, index, names, free) -> str:
    """Which measurements do not fit (``fit.misfit_indices``: by their standardized residuals),
    and which jumps no fold of their direction reached over the parameters the fit explored."""
    t, r, ssr, dof = out["t"], out["r"], out["ssr"], out["dof"]
    bad, ambiguous = _fit.misfit_indices(r, out["jw"], free)
    out["misfits"] = bad
    k = max(dof, 1)
    text = (f"the measurements do not fit the model: weighted SSR {ssr:.4g} on {k} degree"
            f"{'s' if k != 1 else ''} of freedom (goodness-of-fit p = {out['p']:.3g} < "
            f"{_fit.MISFIT_ALPHA:g}); ")
    text += ("the data cannot tell which of these is off: " if ambiguous else "not fitting: ")
    parts = []
    for i in bad:
        z = (f"standardized residual {t[i]:+.3g}" if math.isfinite(t[i])
             else f"weighted residual {r[i]:+.3g}")
        if i >= meas.n_jumps:
            parts.append(f"run-up amplitude {i - meas.n_jumps} at Omega = "
                         f"{meas.runup_omegas[i - meas.n_jumps]:.6g} ({z})")
        else:
            parts.append(f"{meas.directions[i]} jump at Omega = {float(meas.omega[i]):.6g} "
                         f"({forward.name(index[i])}, {z})")
    return text + "; ".join(parts) + _unreached(forward, meas, bad, names)


def _unreached(forward, meas, bad, names) -> str:
    """The named jumps outside the range of Omega every fold of their direction was solved at
    during the fit (the range, and the parameter box the fit explored)."""
    folds = forward.folds
    out = []
    for d in ("up", "down"):
        ks = [k for k, (dk, _) in enumerate(forward.cands) if dk == d]
        far = [float(meas.omega[i]) for i in bad if i < meas.n_jumps
               and meas.directions[i] == d
               and not any(folds.reach[k][0] <= meas.omega[i] <= folds.reach[k][1] for k in ks)]
        if far:
            spans = ", ".join(f"{forward.name(k)} {folds.reach[k][0]:.4g}.."
                              f"{folds.reach[k][1]:.4g}" for k in ks)
            out.append(f"no {d} fold reached Omega = {', '.join(f'{w:.6g}' for w in far)} "
                       f"({spans})")
    if not out:
        return ""
    box = ", ".join(f"{p} {folds.box[j, 0]:.4g}..{folds.box[j, 1]:.4g}"
                    for j, p in enumerate(names))
    return f"; over the parameters the fit explored ({box}) " + " and ".join(out)


def result(a, forward, meas, names, index, sol, nfev, theta0, lb, ub) -> Identification:
    """The ``Identification`` of the assessment ``a`` with linearised intervals (NaN where the
    status supports no estimate, the admissible range for undetermined parameters)."""
    n = len(names)
    status, jw, scale = a["status"], a["jw"], a["scale"]
    inf_params = a["inf_params"]
    theta = np.asarray(sol.x, dtype=float)
    none = status in NO_ESTIMATE
    if none or not np.all(np.isfinite(jw)):
        cov, se = np.full((n, n), math.nan), np.full(n, math.nan)
    elif status == "not_separable":
        cov = np.full((n, n), math.nan)
        se = np.sqrt(np.abs(np.diag(np.linalg.pinv(jw.T @ jw) * scale)))
    else:
        cov = np.linalg.inv(jw.T @ jw) * scale
        se = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(np.sqrt(np.diag(cov)), np.sqrt(np.diag(cov)))
    est = theta.copy()
    if none:
        est[:] = math.nan
    ci, ci_joint = _iv.linear(names, est, se, a["quant"]), _iv.linear(names, est, se, a["qj"])
    for k, p in enumerate(names):
        if p in inf_params:
            est[k], se[k] = math.nan, math.inf
            ci[p] = ci_joint[p] = (float(lb[k]), float(ub[k]))
    nj = meas.n_jumps
    pred = a["r"] * meas.s + meas.obs
    matches = [Match(d, float(w), forward.name(index[i]), float(pred[i]), float(meas.s[i]),
                     float(a["t"][i]))
               for i, (d, w) in enumerate(zip(meas.directions, meas.omega, strict=True))]
    res = Identification(
        names, {p: float(est[k]) for k, p in enumerate(names)},
        {p: float(se[k]) for k, p in enumerate(names)}, ci, cov, corr, status,
        status in ("ok", "no_variance"), a["message"], matches, a["r"], a["dof"],
        "given" if meas.known else "residuals", a["sv"], a["cond"], nfev,
        {p: float(theta0[k]) for k, p in enumerate(names)},
        np.asarray(pred[nj:] if meas.runup_omegas is not None else np.empty(0), dtype=float),
        "linear", ci_joint, [], a["p"], a.get("misfits", []),
        {p: float(theta[k]) for k, p in enumerate(names)}, a["t"])
    return res


def alternatives_message(alternatives, s_best, forward, index) -> str:
    alt = alternatives[0]
    more = len(alternatives) - 1
    return (f"the jumps also fit as {', '.join(alt['events'])} (weighted SSR {alt['ssr']:.3g} "
            f"against {s_best:.3g} for {', '.join(forward.name(k) for k in index)})"
            + (f" and {more} more matching{'s' if more > 1 else ''}" if more else "")
            + ": the intervals cover every matching the data do not exclude")

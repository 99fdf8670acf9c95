"""The 95 % intervals of an identification: linearised, profile likelihood, and the union over
the matchings of the jumps to the folds that the data do not exclude."""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize
import scipy.stats

from ..continuation.sensitivity import EventSolveError
from .fit import FAILED_RESIDUAL

#: profile intervals: relative accuracy of the signed root at the interval ends, secant steps
PROFILE_RTOL = 2e-3
PROFILE_STEPS = 12
#: alternative matchings whose intervals are profiled (the next ones add their linearised
#: intervals to the union: their cost stays bounded when many matchings fit)
MAX_PROFILED = 3


def quantiles(known, dof, n) -> tuple[float, float]:
    """(marginal, simultaneous) quantiles: ``z_0.975`` and ``sqrt(chi2_n(0.95))`` with known
    errors, ``t_dof(0.975)`` and ``sqrt(n F(n, dof)(0.95))`` with the variance estimated."""
    if known or dof <= 0:
        return (float(scipy.stats.norm.ppf(0.975)),
                math.sqrt(float(scipy.stats.chi2.ppf(0.95, n))))
    return (float(scipy.stats.t.ppf(0.975, dof)),
            math.sqrt(n * float(scipy.stats.f.ppf(0.95, n, dof))))


def linear(names, theta, se, q) -> dict:
    """``theta_k +- q se_k``."""
    return {p: (float(theta[k] - q * se[k]), float(theta[k] + q * se[k]))
            for k, p in enumerate(names)}


def _scaled(forward, matching, obs, s, m, n):
    """The weighted residuals and their Jacobian under ``matching`` (None / zeros where the
    events cannot be solved or leave the model's rules)."""
    def resid(th):
        try:
            return (forward(th, matching)[0] - obs) / s
        except (EventSolveError, ValueError):
            return None

    def rjac(th):
        try:
            return forward(th, matching)[1] / s[:, None]
        except (EventSolveError, ValueError):
            return np.zeros((m, n))
    return resid, rjac


def profile_union(forward, meas, names, theta, se, lb, ub, index, others, scale, quant, qj,
                  ci, ci_joint):
    """Profile intervals (marginal and simultaneous) of the best matching ``index``, widened to
    cover each alternative matching whose misfit lies within the threshold (the first
    ``MAX_PROFILED`` profiled, the next linearised).  Returns ``(ci, ci_joint,
    alternatives)``."""
    obs, s = meas.obs, meas.s
    m, n = len(obs), len(names)
    resid, rjac = _scaled(forward, index, obs, s, m, n)
    r0 = resid(theta)
    s_best = float(r0 @ r0) if r0 is not None else math.nan
    ci = profile(resid, rjac, theta, se, lb, ub, s_best, scale, quant, ci)
    ci_joint = ci if n == 1 else profile(resid, rjac, theta, se, lb, ub, s_best, scale, qj,
                                         ci_joint)
    alternatives: list = []
    for rank, (s_alt, alt, sa) in enumerate(sorted(others, key=lambda o: o[0])):
        gap = (s_alt - s_best) / scale      # the alternative's misfit above the best
        if not sa.success or gap >= qj ** 2:
            continue
        try:
            ja = forward(sa.x, alt)[1] / s[:, None]
            se_a = np.sqrt(np.diag(np.linalg.inv(ja.T @ ja) * scale))
        except (EventSolveError, np.linalg.LinAlgError):
            continue
        if not np.all(np.isfinite(se_a)):
            continue
        resid_a, rjac_a = _scaled(forward, alt, obs, s, m, n)
        widened = []
        for target, q in ((ci, quant), (ci_joint, qj)):
            if gap >= q ** 2:
                widened.append(target)
                continue
            qa = math.sqrt(q ** 2 - gap)
            lin = linear(names, sa.x, se_a, qa)
            got = lin if rank >= MAX_PROFILED else profile(
                resid_a, rjac_a, sa.x, se_a, lb, ub, s_alt, scale, qa, lin)
            widened.append({p: (min(target[p][0], got[p][0]), max(target[p][1], got[p][1]))
                            for p in names})
        ci, ci_joint = widened
        alternatives.append({"events": [forward.name(k) for k in alt], "ssr": s_alt,
                             "estimate": {p: float(sa.x[k]) for k, p in enumerate(names)}})
    if n == 1:
        ci_joint = ci
    return ci, ci_joint, alternatives


def profile(resid, rjac, theta, se, lb, ub, s_min, scale, quant, linear_ci) -> dict:
    """Profile-likelihood 95 % intervals.

    ``resid(th)``: weighted residuals (None where the forward model fails), ``rjac(th)``: their
    Jacobian; ``theta`` the estimate, ``se`` the linearised standard errors, ``s_min`` the
    weighted SSR at ``theta``, ``scale`` the variance factor (1 for a given sigma, else
    ``SSR / dof``), ``quant`` the quantile of the linear interval (normal or Student's t).  For
    each parameter ``k`` the interval is where the signed root
    ``z(v) = sign(v - theta_k) sqrt((S_k(v) - s_min) / scale)`` of the profile
    ``S_k(v) = min {SSR(th) : th_k = v}`` (the other parameters refitted) lies within
    ``+- quant``; each end by secant steps on ``z`` from the linear end, clipped to the
    admissible bounds (an end at a bound where ``|z| < quant`` stays there).  An end that
    cannot be found keeps its linear value.  Returns ``{name: (lo, hi)}`` keyed like
    ``linear_ci``."""
    if resid(theta) is None:    # the forward model fails at the estimate itself: keep linear
        return dict(linear_ci)
    out = {}
    for k, name in enumerate(linear_ci):
        z = _signed_root(resid, rjac, theta, k, lb, ub, s_min, scale)
        ends = list(linear_ci[name])
        for j, side in ((1, 1), (0, -1)):
            found = _profile_end(z, theta[k], se[k], side, lb[k], ub[k], quant)
            if found is not None:
                ends[j] = float(found)
        out[name] = (ends[0], ends[1])
    return out


def _signed_root(resid, rjac, theta, k, lb, ub, s_min, scale):
    """``z(v, side)``: the signed root of the profile of parameter ``k`` at ``v``, the others
    refitted from the last solution on the same side (NaN where the model fails)."""
    n = len(theta)
    others = [i for i in range(n) if i != k]
    n_res = len(resid(theta))
    warm = {1: theta.copy(), -1: theta.copy()}

    def z(v, side):
        th = warm[side].copy()
        th[k] = v
        if others:
            def f(x):
                t = th.copy()
                t[others] = x
                r = resid(t)
                return np.full(n_res, FAILED_RESIDUAL) if r is None else r

            def fj(x):
                t = th.copy()
                t[others] = x
                return rjac(t)[:, others]

            sol = scipy.optimize.least_squares(
                f, th[others], jac=fj, bounds=(lb[others], ub[others]), method="trf",
                x_scale="jac", max_nfev=30, xtol=1e-10, ftol=1e-12, gtol=1e-12)
            th[others] = sol.x
            rr = sol.fun
        else:
            rr = resid(th)
            if rr is None:
                return math.nan
        warm[side] = th
        return side * math.sqrt(max(float(rr @ rr) - s_min, 0.0) / scale)
    return z


def _profile_end(z, theta_k, se_k, side, lo, hi, quant):
    """The end of the interval on ``side`` where ``z = side x quant``: secant steps from the
    linear end, staying on the estimate's side and at most doubling the distance per step;
    None where it is not found (a non-monotone profile)."""
    limit = hi if side > 0 else lo
    target = side * quant
    v0, z0 = float(theta_k), 0.0
    v1 = float(np.clip(theta_k + side * quant * se_k, lo, hi))
    if v1 == v0:
        return None
    z1 = z(v1, side)
    for _ in range(PROFILE_STEPS):
        if not math.isfinite(z1):
            v1 = 0.5 * (v0 + v1)
            z1 = z(v1, side)
            continue
        if abs(z1 - target) <= PROFILE_RTOL * quant:
            return v1
        if v1 == limit and abs(z1) < quant:
            return v1          # the profile stays below the threshold up to the bound
        slope = (z1 - z0) / (v1 - v0)
        if not slope * side > 0:      # non-monotone profile: give up on this end
            return None
        v2 = v1 + (target - z1) / slope
        v2 = theta_k + side * min(max(side * (v2 - theta_k), 0.1 * abs(v1 - theta_k)),
                                  2.0 * abs(v1 - theta_k))
        v2 = float(np.clip(v2, lo, hi))
        v0, z0, v1 = v1, z1, v2
        z1 = z(v1, side)
    return None

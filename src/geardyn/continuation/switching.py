"""Branch switching at period-doubling points and the period-doubling cascade.

At a PD point ``(y*, mu*)`` of an n-periodic branch with eigenvector ``v`` of the multiplier
-1, the 2n-periodic branch crosses the n-periodic one (seen as fixed points of ``P^{2n}``)
with tangent ``(v, 0)``.  The switch predicts ``(y* + eps v, mu*)`` and corrects with the
pseudo-arclength condition ``v . (y - y*) = eps`` and the parameter free (no PD normal form).
The corrected point is accepted only if it is a genuine 2n-periodic orbit (not a fixed point of
``P^n``); ``eps`` is varied over a few sizes otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from .algorithm import make_options, run
from .branch import Branch, SpecialPoint
from .points import Corrector, CorrectorFailure
from .problem import MapProblem


def switch_at_pd(problem: MapProblem, sp: SpecialPoint, stop=None, *, bounds=None,
                 options=None, **overrides) -> Branch:
    """Follow the period-2n branch born at the PD special point ``sp`` of ``problem``'s family.

    The new branch's first point is the PD orbit itself (counted twice); it ends at ``stop``,
    at ``bounds`` (default: the bounds of the branch ``sp`` was found on, widened to ``stop``)
    or when it merges back into the n-periodic branch (at another PD point).
    """
    if not isinstance(sp, SpecialPoint):
        raise TypeError(f"start must be a SpecialPoint, got {type(sp).__name__}")
    if sp.kind != "PD":
        raise ValueError(f"branch switching needs a PD special point, got kind {sp.kind!r}")
    if sp.eigenvector is None or not np.all(np.isfinite(sp.eigenvector)):
        raise ValueError(f"the PD point {sp.name or ''} at {sp.value} has no eigenvector")
    if not sp.located:
        raise ValueError(f"the PD point at {sp.value} was not located ({sp.note}); "
                         f"cannot switch branches there")
    opts = make_options(options, overrides)
    lo, hi = bounds if bounds is not None else sp.bounds
    if stop is not None:
        if isinstance(stop, bool) or not isinstance(stop, int | float | np.integer | np.floating):
            raise TypeError(f"stop must be a real number, got {stop!r}")
        lo, hi = min(lo, float(stop)), max(hi, float(stop))
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"switching at {sp.value} needs finite bounds, got [{lo}, {hi}]; "
                         f"pass stop or bounds")
    if not lo <= sp.value <= hi:
        raise ValueError(f"the PD value {sp.value} lies outside bounds [{lo}, {hi}]")
    prob2 = problem.with_period(2 * sp.period)
    corr = Corrector(prob2, opts.param_scale, opts)
    y_star = np.asarray(sp.y0, dtype=float)
    v = np.asarray(sp.eigenvector, dtype=float) / np.linalg.norm(sp.eigenvector)
    try:
        p_pd = corr.point_at(y_star, sp.value)
    except CorrectorFailure as exc:
        raise ValueError(f"cannot evaluate the PD orbit at {sp.value}: {exc}") from exc
    p_pd.gmu = corr.gmu(y_star, sp.value)
    t = np.concatenate((v, [0.0]))
    p_pd.tangent = t
    sub = problem.with_period(sp.period)
    last = "no attempt"
    for eps in (opts.step, opts.step / 3, opts.step / 10, 3 * opts.step, opts.step / 30):
        u_pred = p_pd.u + eps * t
        try:
            pt = corr.solve(u_pred, tangent=t, u_pred=u_pred, gmu=p_pd.gmu)
        except CorrectorFailure as exc:
            last = str(exc)
            continue
        ev = sub.evaluate(pt.y, pt.mu, jacobian=False, details=False)
        gap = float(np.max(np.abs(ev.y_end - pt.y))) if ev.ok else math.inf
        if gap < 1e-3 * eps or not lo <= pt.mu <= hi:
            last = (f"eps = {eps:g} converged back to the period-{sp.period} orbit"
                    if gap < 1e-3 * eps else f"eps = {eps:g} left the bounds")
            continue
        tangent = corr.tangent(pt, orient=t)
        parent = f"PD at {sp.param} = {sp.value:.12g} of a period-{sp.period} branch"
        return run(prob2, corr, pt, tangent, (lo, hi), stop, opts, parent=parent, head=[p_pd])
    raise ValueError(f"branch switching at the PD point {sp.param} = {sp.value} failed: {last}")


def follow_cascade(branch: Branch, *, max_period: int = 8, max_branches: int = 32,
                   options=None, **overrides) -> list[Branch]:
    """Switch at every PD point of ``branch`` and, recursively, of the branches born there, up
    to period ``max_period``.  Returns the new branches (breadth first).

    A period-2n branch that merges back into its parent at another PD point (a bubble) makes
    switching at that point redundant; it is skipped.  Switches that fail are skipped and listed
    with their reason in the result's ``failures``.
    """
    result = CascadeResult()
    queue = [branch]
    while queue and len(result) < max_branches:
        br = queue.pop(0)
        pds = br.special("PD")
        covered: set[int] = set()
        for k, sp in enumerate(pds):
            if 2 * sp.period > max_period or len(result) >= max_branches or k in covered:
                continue
            try:
                child = switch_at_pd(br.problem, sp, bounds=br.bounds, options=options,
                                     **overrides)
            except ValueError as exc:
                result.failures.append((sp, str(exc)))
                continue
            result.append(child)
            queue.append(child)
            if child.end_reason.startswith("merged into") and len(pds) > 1:
                # the bubble ends at the parent's PD point nearest to its last point
                end = float(child.param[-1])
                others = [i for i in range(len(pds)) if i != k]
                near = min(others, key=lambda i: abs(pds[i].value - end))
                if abs(pds[near].value - end) <= 1e-6 * max(1.0, abs(end)):
                    covered.add(near)
    return result


class CascadeResult(list):
    """The branches found by ``follow_cascade``; ``failures`` lists ``(PD point, reason)`` of
    switches that failed."""

    def __init__(self, *args):
        super().__init__(*args)
        self.failures: list[tuple[SpecialPoint, str]] = []

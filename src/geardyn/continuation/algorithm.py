"""Pseudo-arclength predictor-corrector continuation of fixed points of ``P^n`` (the algorithm).

Unknown ``u = (y, mu / scale)``.  Tangent predictor ``u + h t``; Keller's corrector on
``[P^n(y; mu) - y ; t . (u - u_pred)] = 0`` with the exact monodromy and a central-difference
``dG/dmu``.  Step control: Newton effort, tangent angle, the grazing cap (the map is only C^1 at
grazing) and rejection of steps that change the impact signature ``(p, q)`` by more than one
impact or cross more than one grazing.  Every loop is bounded; a branch that cannot go on ends
with a recorded reason and keeps its points.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .branch import Branch, BranchPoint, SpecialPoint
from .events import Located, Locator, detect_and_locate, grazing_crossings
from .options import ContinuationOptions
from .points import ContPoint, Corrector, CorrectorFailure
from .problem import MapProblem
from .steps import after_accept, after_reject, predictor, step_cap


def _proper_divisors(n: int) -> list[int]:
    return [d for d in range(1, n) if n % d == 0]


def _check_stop(problem: MapProblem, mu0: float, stop, direction) -> tuple[float, int]:
    if isinstance(stop, bool) or not isinstance(stop, int | float | np.integer | np.floating):
        raise TypeError(f"stop must be a real number (the final {problem.param}), got {stop!r}")
    stop = float(stop)
    if not math.isfinite(stop):
        raise ValueError(f"stop must be finite, got {stop!r}")
    rule = problem.check_value(stop)
    if rule is not None:
        raise ValueError(f"stop = {stop!r} is not an admissible {problem.param}: {rule}")
    if stop == mu0:
        raise ValueError(f"stop = {stop!r} equals the start value of {problem.param}; "
                         f"nothing to continue")
    natural = 1 if stop > mu0 else -1
    if direction is not None:
        if direction not in (1, -1):
            raise ValueError(f"direction must be +1 or -1, got {direction!r}")
        if direction != natural:
            raise ValueError(f"stop = {stop!r} lies in the wrong direction: from "
                             f"{problem.param} = {mu0!r} direction {direction:+d} moves "
                             f"{'up' if direction > 0 else 'down'}")
    return stop, natural


def make_options(options, overrides) -> ContinuationOptions:
    if options is None:
        options = ContinuationOptions()
    elif not isinstance(options, ContinuationOptions):
        raise TypeError(f"options must be a ContinuationOptions, got {type(options).__name__}")
    return options.replace(**overrides) if overrides else options


def continue_problem(problem: MapProblem, start, stop, *, direction=None, bounds=None,
                     options=None, parent: str = "", **overrides) -> Branch:
    """Continue the fixed points of ``problem`` from ``start`` towards ``stop``.

    ``start``: a ``BranchPoint``, a ``ContPoint``, or a state (guess, corrected at the problem's
    parameter value).  See ``geardyn.continuation`` for the public front end.
    """
    opts = make_options(options, overrides)
    corr = Corrector(problem, opts.param_scale, opts)
    tangent0 = None
    if isinstance(start, BranchPoint):
        if start.period != problem.period:
            problem = problem.with_period(start.period)
            corr = Corrector(problem, opts.param_scale, opts)
        mu0 = start.value
        y0 = np.asarray(start.y0, dtype=float)
        if start.tangent is not None and np.all(np.isfinite(start.tangent)):
            tangent0 = np.asarray(start.tangent, dtype=float)
    elif isinstance(start, ContPoint):
        mu0, y0 = start.mu, start.y
        tangent0 = start.tangent
    else:
        mu0 = problem.value
        y0 = np.asarray(start, dtype=float)
        if y0.shape != (problem.dim,) or not np.all(np.isfinite(y0)):
            raise ValueError(f"start state must be {problem.dim} finite numbers, got {start!r}")
    stop, natural = _check_stop(problem, mu0, stop, direction)
    if bounds is None:
        bounds = (min(mu0, stop), max(mu0, stop))
    lo, hi = float(min(bounds)), float(max(bounds))
    if not lo <= mu0 <= hi:
        raise ValueError(f"the start {problem.param} = {mu0!r} lies outside bounds [{lo}, {hi}]")
    try:
        p0 = corr.solve(np.concatenate((y0, [mu0 / opts.param_scale])), fixed_mu=mu0)
    except CorrectorFailure as exc:
        raise ValueError(f"the start state {y0.tolist()} is not a converged {problem.period}-"
                         f"periodic orbit at {problem.param} = {mu0!r} and Newton failed: "
                         f"{exc}") from exc
    if tangent0 is not None and tangent0.shape == (problem.dim + 1,):
        orient = tangent0 if (direction is None or tangent0[-1] * natural > 0) else -tangent0
        t0 = corr.tangent(p0, orient=orient)
    else:
        t0 = corr.tangent(p0, direction=natural)
        if abs(t0[-1]) < 1e-10:
            raise ValueError(f"the start orbit at {problem.param} = {mu0!r} is a fold point "
                             f"(tangent has no {problem.param} component); start next to it")
    return run(problem, corr, p0, t0, (lo, hi), stop, opts, parent=parent)


def restart(branch: Branch, index: int, stop: float, **kwargs) -> Branch:
    """Continue ``branch`` again from its point ``index``, in its direction there (the stored
    tangent), within its bounds widened to ``stop`` (other keywords as for ``continuation``;
    ``direction=+1/-1`` forces a direction; the branch's own options unless ``options``)."""
    if "bounds" not in kwargs:
        s = float(stop)
        kwargs["bounds"] = (min(branch.bounds[0], s), max(branch.bounds[1], s))
    kwargs.setdefault("options", None)
    if kwargs["options"] is None and branch.options:
        opts = dict(branch.options)
        opts["detect"] = tuple(opts.get("detect", ()))
        kwargs["options"] = ContinuationOptions(**opts)
    return continue_problem(branch.problem, branch.point(index), stop, **kwargs)


def run(problem: MapProblem, corr: Corrector, start: ContPoint, tangent: np.ndarray,
        bounds: tuple[float, float], stop: float | None, opts: ContinuationOptions, *,
        parent: str = "", head: list[ContPoint] | None = None) -> Branch:
    """The predictor-corrector loop from ``start`` (tangent oriented) within ``bounds``."""
    t_start = time.perf_counter()
    lo, hi = bounds
    pts: list[ContPoint] = list(head or []) + [start]
    first_detect = len(pts) - 1           # no detection on segments of the head (PD switch)
    events: list[tuple[int, Located, str, str]] = []
    t = tangent
    h = opts.step
    n_rejected = 0
    divisors = _proper_divisors(problem.period)
    end = None
    while end is None:
        if len(pts) >= opts.max_points:
            end = f"max_points ({opts.max_points}) reached"
            break
        cur = pts[-1]
        h = min(h, step_cap(opts, cur.min_grazing))
        u_pred = predictor(cur.u, t, h)
        reason = None
        new = None
        try:
            new = corr.solve(u_pred, tangent=t, u_pred=u_pred, gmu=cur.gmu)
        except CorrectorFailure as exc:
            reason = str(exc)
        if new is not None:
            tn = corr.tangent(new, orient=t)
            angle = math.acos(min(1.0, abs(float(t @ tn))))
            dsig = sum(abs(a - b) for a, b in zip(new.ev.signature, cur.ev.signature,
                                                  strict=False))
            n_gr = len(grazing_crossings(cur, new, problem.boundaries_at(new.mu)))
            if angle > opts.max_angle:
                reason = f"tangent turned by {angle:.3g} rad"
            elif (dsig > 1 or n_gr > 1) and h > 16 * opts.min_step:
                reason = (f"impact signature changed from {cur.signature} to {new.signature} "
                          f"({n_gr} grazing crossings)")
            elif float(tn @ t) <= 0.0:
                reason = "branch reversed"
        if reason is not None:
            n_rejected += 1
            h = after_reject(opts, h)
            if h is None:
                end = f"step below min_step {opts.min_step:g}: {reason}"
                break
            continue
        # -- the bounds: stop exactly on them
        final = None
        if new.mu > hi or new.mu < lo:
            target = hi if new.mu > hi else lo
            frac = (target - cur.mu) / (new.mu - cur.mu)
            guess = cur.u + frac * (new.u - cur.u)
            try:
                bpt = corr.solve(guess, fixed_mu=target, gmu=cur.gmu)
                corr.tangent(bpt, orient=t)
                new = bpt
                hit_stop = stop is not None and target == stop
                final = (f"reached stop ({problem.param} = {target:.10g})" if hit_stop
                         else f"reached the bound {problem.param} = {target:.10g}")
            except CorrectorFailure as exc:
                end = f"could not land on the bound {problem.param} = {target}: {exc}"
                break
        if len(pts) - 1 >= first_detect:
            prev = pts[-2] if len(pts) >= 2 and len(pts) - 2 >= first_detect else None
            found = detect_and_locate(corr, prev, cur, new, problem.boundaries_at(new.mu), opts)
            merge = _branch_point(corr, problem, divisors, cur, new, found)
            if merge is not None:
                k, dv, bp = merge
                _label_events(corr, cur, new, found[:k], events, len(pts) - 1)
                bp.tangent = cur.tangent
                pts.append(bp)
                end = (f"merged into the period-{dv} branch at {problem.param} = "
                       f"{bp.mu:.10g} (a period-doubling point of it)")
                break
            _label_events(corr, cur, new, found, events, len(pts) - 1)
        pts.append(new)
        t = new.tangent
        h = after_accept(opts, h, new.iterations)
        if final is not None:
            end = final
            break
        # -- a closed branch (isola, or a period-2n bubble back at its start)
        if len(pts) > 10 and np.linalg.norm(new.u - start.u) < 0.5 * h and t @ start.tangent > 0.9:
            end = "closed loop: back at the start point"
            break
        # -- merging into a lower-period branch (a period-doubling point of that branch)
        dv = _sub_period(problem, divisors, new.y, new.mu, 1e-7)
        if dv is not None:
            try:
                pd_d = Corrector(problem.with_period(dv), corr.scale, opts).solve_flip(
                    new.y, new.mu)
                pts[-1] = corr.point_at(pd_d.y, pd_d.mu)
                pts[-1].tangent = new.tangent
            except CorrectorFailure:
                pass
            end = (f"merged into the period-{dv} branch at {problem.param} = "
                   f"{pts[-1].mu:.10g} (a period-doubling point of it)")
    specials = _special_points(problem, events, opts)
    stats = {"points": len(pts), "corrector_solves": corr.n_solves,
             "newton_iterations": corr.n_iterations, "rejected_steps": n_rejected,
             "seconds": time.perf_counter() - t_start}
    direction = 1 if tangent[-1] >= 0 else -1
    return Branch(problem, _arrays(problem, pts, opts.param_scale), specials, end,
                  options=opts.as_dict(), bounds=(lo, hi), direction=direction, stats=stats,
                  parent=parent)


def _sub_period(problem: MapProblem, divisors, y, mu, tol: float = 1e-6) -> int | None:
    """The smallest proper divisor d of the period with ``P^d(y) = y`` (within ``tol``)."""
    for dv in divisors:
        ev = problem.with_period(dv).evaluate(y, mu, jacobian=False, details=False)
        if ev.ok and np.max(np.abs(ev.y_end - y)) <= tol * (1 + np.max(np.abs(y))):
            return dv
    return None


def _branch_point(corr, problem, divisors, a: ContPoint, b: ContPoint, found):
    """Where a period-n branch meets a period-d branch (d | n, at a PD point of the latter).

    Along the period-n branch the vector ``r = P^d(y) - y`` shrinks to zero at the meeting
    point and reverses its direction through it; the test function ``e . r`` (``e`` the
    direction of ``r`` at ``a``) changes sign there and is located like every other test.
    Returns ``(number of events before it, d, located point)`` or None.
    """
    if not divisors:
        return None
    for dv in divisors:
        sub = problem.with_period(dv)
        ra = sub.evaluate(a.y, a.mu, jacobian=False, details=False)
        rb = sub.evaluate(b.y, b.mu, jacobian=False, details=False)
        if not (ra.ok and rb.ok):
            continue
        va, vb = ra.y_end - a.y, rb.y_end - b.y
        na = float(np.linalg.norm(va))
        seg = float(np.linalg.norm(b.u - a.u))
        if na == 0.0 or float(va @ vb) >= 0.0 or min(na, float(np.linalg.norm(vb))) > 4 * seg:
            continue
        e = va / na

        def fn(pt, s, sub=sub, e=e):
            r = sub.evaluate(pt.y, pt.mu, jacobian=False, details=False)
            return float(e @ (r.y_end - pt.y))

        loc = Locator(corr, a, b, corr.opt)
        try:
            pt, sig, ok, _ = loc.locate(fn)
        except CorrectorFailure:
            continue
        if _sub_period(problem, [dv], pt.y, pt.mu, 1e-6) is None:
            continue
        # the located point lies on the period-d branch near its PD point: refine the PD point
        try:
            pd_d = Corrector(sub, corr.scale, corr.opt).solve_flip(pt.y, pt.mu)
            pt = corr.point_at(pd_d.y, pd_d.mu)
        except CorrectorFailure:
            pass
        k = sum(1 for f in found if f.sigma < sig and not (
            f.kind == "SN" and _sub_period(problem, [dv], f.point.y, f.point.mu, 1e-3)))
        return k, dv, pt
    return None


def _label_events(corr, a: ContPoint, b: ContPoint, found: list[Located], events, index):
    """Attach labels before/after to the events of one segment (midpoints between events)."""
    if not found:
        return
    labels = [a.label]
    if len(found) > 1:
        loc = Locator(corr, a, b, corr.opt)
        for f0, f1 in zip(found[:-1], found[1:], strict=True):
            try:
                labels.append(loc.point(0.5 * (f0.sigma + f1.sigma)).label)
            except CorrectorFailure:
                labels.append(f0.point.label)
    labels.append(b.label)
    for k, f in enumerate(found):
        events.append((index, f, labels[k], labels[k + 1]))


def _special_points(problem: MapProblem, events, opts) -> list[SpecialPoint]:
    sps: list[SpecialPoint] = []
    for index, f, before, after in events:
        pt = f.point
        sp = SpecialPoint(kind=f.kind, value=pt.mu, y0=pt.y.copy(), period=problem.period,
                          multipliers=pt.mults.copy(), label_before=before, label_after=after,
                          index=index, param=problem.param, test_value=f.test_value,
                          grazing=pt.nearest_grazing(), located=f.located, note=f.note,
                          tangent=None if pt.tangent is None else pt.tangent.copy())
        if f.boundary is not None:   # GR, and the sliding bifurcations SLC / SLG
            sp.boundary = float(problem.boundaries_at(pt.mu)[f.boundary])
        mono = problem.floquet_matrix(pt.ev)
        if f.kind == "PD" and mono.shape[0] == problem.dim:
            lam, vec = np.linalg.eig(mono)
            k = int(np.argmin(np.abs(lam + 1.0)))
            v = np.real(vec[:, k])
            sp.eigenvector = v / np.linalg.norm(v)
        sps.append(sp)
    sps = _merge_grsn(sps, opts)
    _name(sps)
    return sps


def _merge_grsn(sps: list[SpecialPoint], opts) -> list[SpecialPoint]:
    """A fold and a grazing that coincide (within ``coincidence_tol`` in the parameter, adjacent
    along the branch) are one GR-SN event; so is a fold whose own orbit grazes."""
    out: list[SpecialPoint] = []
    i = 0
    while i < len(sps):
        sp = sps[i]
        nxt = sps[i + 1] if i + 1 < len(sps) else None
        if (nxt is not None and {sp.kind, nxt.kind} == {"SN", "GR"}
                and abs(sp.value - nxt.value) <= opts.coincidence_tol):
            fold, gr = (sp, nxt) if sp.kind == "SN" else (nxt, sp)
            fold.kind = "GR-SN"
            fold.label_before, fold.label_after = sp.label_before, nxt.label_after
            fold.boundary = gr.boundary
            fold.separation = abs(fold.value - gr.value)
            fold.index = sp.index
            fold.note = (fold.note + "; " if fold.note else "") + (
                f"grazing located at {gr.value:.12g}")
            fold.located = fold.located and gr.located
            out.append(fold)
            i += 2
            continue
        if sp.kind == "SN" and abs(sp.grazing) <= opts.grsn_distance:
            sp.kind = "GR-SN"
            sp.note = (sp.note + "; " if sp.note else "") + "the fold orbit grazes"
        out.append(sp)
        i += 1
    return out


def _name(sps: list[SpecialPoint]) -> None:
    count = {"GR": 0, "SN": 0, "PD": 0, "NS": 0, "SLC": 0, "SLG": 0, "SL": 0}
    for sp in sps:
        if sp.kind == "GR-SN":
            count["GR"] += 1
            count["SN"] += 1
            sp.name = f"GR{count['GR']}-SN{count['SN']}"
        else:
            count[sp.kind] += 1
            sp.name = f"{sp.kind}{count[sp.kind]}"


def _arrays(problem: MapProblem, pts: list[ContPoint], scale: float) -> dict:
    n = len(pts)
    d = problem.dim
    kmax = max([p.ev.turning.shape[0] for p in pts] + [1])
    nsec = problem.period
    out = {
        "param": np.array([p.mu for p in pts]),
        "y0": np.array([p.y for p in pts]).reshape(n, d),
        "multipliers": np.array([p.mults for p in pts], dtype=complex).reshape(n, -1),
        "stable": np.array([p.stable for p in pts], dtype=bool),
        "label": np.array([p.label for p in pts], dtype=object),
        "period": np.full(n, problem.period, dtype=np.int64),
        "p": np.array([p.ev.p for p in pts], dtype=np.int64),
        "q": np.array([p.ev.q for p in pts], dtype=np.int64),
        "y1_max": np.array([p.ev.y1_max for p in pts]),
        "y1_min": np.array([p.ev.y1_min for p in pts]),
        "fold": np.array([p.fold for p in pts]),
        "flip": np.array([p.flip for p in pts]),
        "ns": np.array([p.ns for p in pts]),
        "iterations": np.array([p.iterations for p in pts], dtype=np.int64),
        "residual": np.array([p.residual for p in pts]),
    }
    gp = np.full(n, np.nan)
    gm = np.full(n, np.nan)
    tph = np.full((n, kmax), np.nan)
    ty1 = np.full((n, kmax), np.nan)
    poin = np.full((n, nsec), np.nan)
    tang = np.full((n, d + 1), np.nan)
    for i, p in enumerate(pts):
        k = p.ev.turning.shape[0]
        if k:
            tph[i, :k] = p.ev.turning[:, 0]
            ty1[i, :k] = p.ev.turning[:, 1]
            cols = p.graze
            if cols.shape[1] >= 1:
                gp[i] = cols[np.argmin(np.abs(cols[:, 0])), 0]
            if cols.shape[1] >= 2:
                gm[i] = cols[np.argmin(np.abs(cols[:, 1])), 1]
        if p.ev.poincare.shape[0]:
            poin[i, : p.ev.poincare.shape[0]] = p.ev.poincare[:nsec, 0]
        if p.tangent is not None:
            tang[i] = p.tangent
    out.update(grazing_plus=gp, grazing_minus=gm, turning_phase=tph, turning_y1=ty1,
               poincare_y1=poin, tangent=tang)
    du = np.diff(np.array([p.u for p in pts]).reshape(n, d + 1), axis=0)
    out["arclength"] = np.concatenate(([0.0], np.cumsum(np.linalg.norm(du, axis=1))))
    return out

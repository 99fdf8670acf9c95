"""Marching a codimension-1 curve: pseudo-arclength in both directions from a start point,
through grazing junctions, to the edges of the parameter box.

The predictor, the step control and the rejection rules are those of the one-parameter branches
(``geardyn.continuation.steps``); the corrector is Newton on the curve's extended system
(``ExtendedSystem``).
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from ..events import grazing_crossings
from ..options import CurveOptions
from ..steps import after_accept, after_reject, predictor, step_cap
from .codim2 import CurveSpecialPoint, detect, nearest_grazing, sign, special_point
from .system import CurveFailure, CurvePoint, ExtendedSystem, TwoParameterMap


class Trace(NamedTuple):
    """A marched curve: its corrected points in curve order (the backward half reversed, then
    the forward half), its codimension-2 points (``index`` set, named), the end reasons
    (backward end first), the index of the start point, the tracked phase at the start (GR)
    and the work done."""

    points: list
    special_points: list
    end_reasons: tuple
    start_index: int
    phase: float
    stats: dict


def trace(tp: TwoParameterMap, kind: str, u0, bounds: dict, opts: CurveOptions, *,
          boundary=None, phase=math.nan) -> Trace:
    """Correct ``u0`` onto the curve and follow it in both directions within ``bounds``."""
    t_start = time.perf_counter()
    sys_ = ExtendedSystem(tp, kind, opts, boundary=boundary, phase=phase)
    try:
        p0 = sys_.solve(u0)
    except CurveFailure as exc:
        raise ValueError(f"the start point is not on a {kind} curve: Newton on the extended "
                         f"system at {tp.p1} = {u0[tp.dim]!r} failed ({exc})") from exc
    if kind == "GR":
        sys_.phase = p0.phase
    t0 = sys_.tangent(p0)
    halves, ends, events = [], [], []
    for sgn in (1.0, -1.0):
        if ends and ends[0].startswith("closed"):
            halves.append([p0])
            ends.append("closed curve")
            events.append([])
            break
        sys_.phase = p0.phase
        pts, reason, evs = _march(sys_, p0, sgn * t0, bounds)
        for _ in range(4):   # at most 4 codimension-2 grazing junctions crossed per direction
            if kind not in ("SN", "PD") or reason.startswith(("reached", "closed")):
                break
            end = _end_on_grazing(tp, kind, pts[-1], bounds, opts)
            if end is None:
                break
            if any(abs(end.values[tp.p1] - e.values[tp.p1]) + abs(end.values[tp.p2] -
                                                               e.values[tp.p2]) < 1e-5
                   for _, e in evs if e.kind == end.kind):
                # back at the junction just crossed: the curve runs alongside the grazing
                # curve on this side, too close to it for Newton on a C^1 map
                reason = (f"runs alongside the GR curve after the {end.kind} point (grazing "
                          f"distance below end_grazing); stopped: {reason}")
                break
            evs.append((len(pts) - 1, end))
            reason = (f"ends on the grazing curve at the {end.kind} point (the map is only "
                      f"C^1 at grazing); stopped: {reason}")
            nxt = _cross(sys_, end, pts[-1])
            if nxt is None:
                break
            end.note = end.note.replace(" ends here on ", " meets ") + (
                "; followed on through it, with the orbit on the other side of the surface")
            more, reason, evs2 = _march(sys_, nxt[0], nxt[1], bounds)
            evs += [(len(pts) + i, e) for i, e in evs2]
            pts = pts + more
        halves.append(pts)
        ends.append(reason)
        events.append(evs)
    fwd, back = halves
    pts = back[::-1] + fwd[1:]
    nb = len(back) - 1
    sps = []
    for idx, ev in events[1][::-1]:
        ev.index = nb - idx - 1
        sps.append(ev)
    for idx, ev in events[0]:
        ev.index = nb + idx
        sps.append(ev)
    _name(sps)
    stats = {"points": len(pts), "map_evaluations": sys_.n_evals,
             "seconds": time.perf_counter() - t_start}
    return Trace(pts, sps, tuple(ends[::-1]), nb, p0.phase, stats)


def _march(sys_: ExtendedSystem, p0: CurvePoint, t: np.ndarray, bounds: dict):
    """Pseudo-arclength from ``p0`` along ``t``; returns (points, end reason, events)."""
    opts, tp, d = sys_.opt, sys_.tp, sys_.d
    lo = np.array([bounds[tp.p1][0], bounds[tp.p2][0]])
    hi = np.array([bounds[tp.p1][1], bounds[tp.p2][1]])
    pts = [p0]
    p0.tangent = t
    events: list[tuple[int, CurveSpecialPoint]] = []
    h = opts.step
    while True:
        if len(pts) >= opts.max_points:
            return pts, f"max_points ({opts.max_points}) reached", events
        cur = pts[-1]
        dmin = cur.min_grazing
        # the arclength at which the nearest grazing distance would reach zero at its present
        # rate of change (the whole zone's width when it does not move)
        rate = opts.grazing_zone
        if dmin < opts.grazing_zone and len(pts) > 1:
            ds = float(np.linalg.norm(cur.u - pts[-2].u))
            rate = max(abs(dmin - pts[-2].min_grazing) / ds if ds > 0 else rate, 1e-2)
        h = min(h, step_cap(opts, dmin, rate))
        u_pred = predictor(cur.u, cur.tangent, h)
        new, reason = None, None
        try:
            new = sys_.solve(u_pred, tangent=cur.tangent, u_pred=u_pred)
            tn = sys_.tangent(new, orient=cur.tangent)
            ang = math.acos(min(1.0, abs(float(tn @ cur.tangent))))
            n_gr = len(grazing_crossings(_Others(cur), _Others(new),
                                         range(cur.graze.shape[1])))
            if ang > opts.max_angle:
                reason = f"tangent turned by {ang:.3g} rad"
            elif n_gr > 1 and h > 16 * opts.min_step:
                reason = f"{n_gr} grazing crossings in one step"
        except CurveFailure as exc:
            reason = str(exc)
        near_end = sys_.kind != "GR" and dmin < opts.end_grazing
        if near_end and (reason is not None or new.iterations > 6):
            # an SN / PD curve running into a grazing: the map is only C^1 there and the
            # curve meets the GR curve (tangentially for a fold); stop and let the caller
            # locate the meeting point on the GR curve
            return pts, (f"grazing distance {dmin:.2g} < end_grazing {opts.end_grazing:g}: "
                         f"{reason or 'Newton slows down'}"), events
        if reason is not None:
            h_next = after_reject(opts, h)
            if h_next is None:
                return pts, stop_reason(reason, cur, opts, events, len(pts) - 1), events
            h = h_next
            continue
        if sys_.kind == "GR":
            sys_.phase = new.phase
        # the edge of the domain: land on it
        pv = new.u[d:]
        out = (pv < lo) | (pv > hi)
        if out.any():
            cv = cur.u[d:]
            fr = []
            for k in range(2):
                if out[k]:
                    edge = lo[k] if pv[k] < lo[k] else hi[k]
                    fr.append(((edge - cv[k]) / (pv[k] - cv[k]), k, edge))
            frac, k, edge = min(fr)
            guess = cur.u + frac * (new.u - cur.u)
            try:
                end = sys_.solve(guess, fix=(d + k, float(edge)))
                sys_.tangent(end, orient=cur.tangent)
            except CurveFailure as exc:
                return pts, f"could not land on the edge {(tp.p1, tp.p2)[k]} = {edge:g}: " \
                            f"{exc}", events
            for ev in detect(sys_, cur, end):
                events.append((len(pts) - 1, ev))
            pts.append(end)
            name = (tp.p1, tp.p2)[k]
            events.append((len(pts) - 1, special_point(sys_, end, "EP", note=f"edge {name} = "
                                                  f"{edge:g}")))
            return pts, f"reached the edge {name} = {edge:g}", events
        for ev in detect(sys_, cur, new):
            events.append((len(pts) - 1, ev))
        pts.append(new)
        h = after_accept(opts, h, new.iterations)
        if len(pts) > 10 and _passes_near(p0.u, cur.u, new.u, 1e-6) and \
                float(new.tangent @ p0.tangent) > 0.9:
            pts[-1] = p0
            return pts, "closed curve: back at the start point", events


def stop_reason(failure: str, cur: CurvePoint, opts: CurveOptions, events=(),
                index: int = -1) -> str:
    """Why a curve stops when its step falls below ``min_step``: what happened, in words,
    then the step and the last failure (``failure``) of the corrector.

    * the tangent turned by more than ``max_angle`` over the smallest step: the curve turns
      back sharply (a corner of a non-smooth curve, or a cusp);
    * the last point is a codimension-2 point located on this curve (``events``, at curve
      point ``index``): the curve ends there;
    * a parameter left the model's admissible domain; the orbit diverged or chattered; the
      tracked turning point of a GR curve disappeared;
    * Newton does not converge next to a grazing of another turning point (``grazing_zone``):
      the map is only C^1 there;
    * several grazings in one step; else the corrector does not converge on the curve.
    """
    tail = f" (step below min_step {opts.min_step:g}; last failure: {failure})"
    at_point = [e for i, e in events if i >= index - 1 and e.kind != "EP"]
    if "tangent turned" in failure:
        what = "the curve turns back sharply (a corner or a cusp of the curve)"
    elif at_point:
        what = f"the curve ends at the codimension-2 point {at_point[-1].kind} located here"
    elif "not admissible" in failure:
        what = "the curve leaves the admissible parameter domain"
    elif "diverged" in failure:
        what = "the orbit diverges"
    elif "chattering" in failure:
        what = "the orbit chatters (too many crossings in one step)"
    elif "turning point was lost" in failure:
        what = "the tracked turning point disappears (the grazing orbit ends)"
    elif "grazing crossings in one step" in failure:
        what = "several turning points graze their surfaces at once"
    elif cur.min_grazing < opts.grazing_zone:
        what = (f"the corrector fails next to a grazing of another turning point (distance "
                f"{cur.min_grazing:.2g}: the map is only C^1 there)")
    else:
        what = "the corrector does not converge on the curve"
    return what + tail


def _end_on_grazing(tp: TwoParameterMap, kind: str, last: CurvePoint, bounds: dict,
                    opts: CurveOptions, near: float = 1e-3, box: float = 0.02):
    """An SN / PD curve that stops next to a grazing (a tracked distance below ``near``):
    the codimension-2 point where it meets the GR curve, located on that GR curve (on a GR
    curve the fold / flip test is smooth, on the SN / PD curve the multipliers move like the
    square root of the contact depth).  Returns the ``CurveSpecialPoint`` or None."""
    g = np.where(np.isfinite(last.graze), np.abs(last.graze), np.inf) if last.graze.size \
        else last.graze
    if not g.size or float(np.min(g)) > near:
        return None
    i, j = np.unravel_index(int(np.argmin(g)), g.shape)
    d = tp.dim
    small = {}
    for k, name in enumerate((tp.p1, tp.p2)):
        v = float(last.u[d + k])
        small[name] = (max(bounds[name][0], v - box), min(bounds[name][1], v + box))
    want = "GR-SN" if kind == "SN" else "PD-GR"
    try:
        gr = trace(tp, "GR", last.u, small, CurveOptions(
            max_points=200, max_step=min(opts.max_step, 0.2 * box),
            step=min(opts.step, 0.1 * box)), boundary=int(j),
            phase=float(last.ev.turning[i, 0]))
    except (ValueError, CurveFailure):
        return None
    cands = [s for s in gr.special_points if s.kind == want and s.located]
    if not cands:
        return None
    best = min(cands, key=lambda s: abs(s.values[tp.p1] - last.u[d]) +
               abs(s.values[tp.p2] - last.u[d + 1]))
    best.note = (f"the {kind} curve ends here on the GR curve (located on the GR curve; the "
                 f"last {kind} point is {abs(best.values[tp.p2] - last.u[d + 1]):.2g} away in "
                 f"{tp.p2})")
    ustar = np.concatenate((best.y0, [best.values[tp.p1], best.values[tp.p2]]))
    u_gr = np.array([p.u for p in gr.points])
    best._gr_tangent = gr.points[int(np.argmin(np.linalg.norm(u_gr - ustar, axis=1)))].tangent
    return best


def _cross(sys_: ExtendedSystem, junction, last: CurvePoint, steps=(2e-4, 5e-4, 1e-3, 3e-3)):
    """Continue an SN / PD curve through the grazing junction ``junction`` (reached from
    ``last``): the curve goes on with the orbit on the other side of the switching surface.
    Predict straight through (``u* + delta (u* - u_last) / |.|``), correct by the
    Moore-Penrose Newton and accept a point whose grazing distance nearest the junction's
    has the other sign.  Returns ``(point, tangent)`` or None."""
    tp = sys_.tp
    ustar = np.concatenate((junction.y0, [junction.values[tp.p1], junction.values[tp.p2]]))
    direc = ustar - last.u
    if not np.linalg.norm(direc) > 0:
        return None
    direc = direc / np.linalg.norm(direc)
    g_last = nearest_grazing(last.graze)
    d = sys_.d
    k = int(np.argmax(np.abs(direc[d:])))
    # predictors: straight through (a tangential junction, e.g. the fold at GR-SN) and along
    # the GR curve (a corner: the curve turns to run alongside the grazing curve)
    dirs = [direc]
    t_gr = getattr(junction, "_gr_tangent", None)
    if t_gr is not None and np.all(np.isfinite(t_gr)):
        dirs.append(t_gr if float(t_gr @ direc) >= 0 else -t_gr)
    tries = [(delta, None, v) for v in dirs for delta in steps] + \
        [(delta, k, v) for v in dirs for delta in steps]
    for delta, fixed, v in tries:
        guess = ustar + delta * v
        try:
            if fixed is None:
                pt = sys_.solve(guess)
            else:   # step on in the parameter the curve moved in most
                pt = sys_.solve(guess, fix=(d + fixed, float(guess[d + fixed])))
        except CurveFailure:
            continue
        g = nearest_grazing(pt.graze)
        if not (math.isfinite(g) and sign(g) * sign(g_last) < 0):
            continue
        if float((pt.u - ustar) @ direc) <= 0 or np.linalg.norm(pt.u - ustar) > (
                4 * delta if fixed is None else 0.05):
            continue
        t = sys_.tangent(pt, orient=v)
        return pt, t
    return None



class _Others:
    """A view of a point whose ``graze`` is the distances of its untracked turning points."""

    def __init__(self, pt: CurvePoint):
        self.ev, self.graze = pt.ev, pt.others


def _passes_near(x, a, b, tol) -> bool:
    """Whether the segment ``a -> b`` passes within ``tol + 0.1 |b - a|`` of ``x`` (the
    chord of a curve through ``x`` misses it by about ``|b - a|^2`` times the curvature)."""
    ab = b - a
    n2 = float(ab @ ab)
    w = 0.0 if n2 == 0 else min(1.0, max(0.0, float((x - a) @ ab) / n2))
    return 0.0 < w < 1.0 and float(np.linalg.norm(a + w * ab - x)) <= tol + 0.1 * math.sqrt(n2)



def _name(sps) -> None:
    count: dict[str, int] = {}
    for sp in sps:
        count[sp.kind] = count.get(sp.kind, 0) + 1
        sp.name = f"{sp.kind}{count[sp.kind]}"

"""Sliding bifurcations of periodic orbits of Filippov models (di Bernardo, Budd, Champneys &
Kowalczyk 2008, ch. 8; Kowalczyk & di Bernardo 2005): their test functions along a branch.

A surface ``s_i = n_i . x - c_i = 0`` *slides* where the model has a sliding region on it
(``Description.sliding``): between the regions ``r-`` (side -1) and ``r+`` (side +1) whose fields
jump along one direction.  At a point of the surface write ``a- = n . f-``, ``a+ = n . f+``;
the surface is crossed where ``a- a+ > 0``, attracts (sliding region) where ``a- > 0 > a+``.
The boundary of the sliding region is where one side's normal rate vanishes.  Two sliding
bifurcations occur on the branches of the shipped friction models, and both are detected:

* **SLC crossing-sliding**: a crossing of the surface reaches the boundary of the sliding region,
  the field of the side it crosses into becomes tangent there.  Past it the hit is an entry into
  sliding and a sliding segment is born (from the entry to the exit at ``n . f_new = 0``).  The
  test function of a hit at ``x*`` reached from side ``sigma`` is the new side's normal rate
  away from the surface,

      q = -sigma n . f_new(x*, tau*)      (> 0: the orbit crosses, < 0: it slides),

  continuous through the event because the orbit up to the hit is the same free flow on both
  sides of it.  Den Hartog's (1931) boundary between non-stop and stick-slip motion of the forced
  Coulomb oscillator is one (``docs/continuation.md``).
* **SLG grazing-sliding**: the orbit touches the surface from a free region at a point where the
  other side's field points back (the closure of the sliding region).  Past it the orbit hits
  the surface inside the sliding region and slides.  The test function is the signed distance
  ``G = sigma s_i`` of the free flow's turning point of ``s_i`` to the surface (``sigma`` the
  side of the free flow): a real turning point has ``G = |s_i| > 0``; after a hit, the free
  field of the arriving side continued beyond the surface as if it were absent has a virtual
  turning point on the other side, ``G < 0`` (integrated from the exact hit state with
  ``solve_ivp`` and its own event, ``virtual_turning``).  A zero of ``G`` whose other side does
  not point back is an ordinary grazing and is reported as ``GR``.

Every quantity comes from the exact event log of the orbit (``geardyn.flow.orbit_flow``) and the
model's fields (``Description.field_at``), never from the Newton corrector's data.  Turning
points within the kernel's noise band of the surface (``NOISE_KAPPA eps (|c_i| + |n_i|_1
|x|_inf)``) lie on it (a sliding exit) and are not turning points of a free flow.  Detection
runs with the discontinuity-induced bifurcations, ``"GR"`` in ``ContinuationOptions.detect``; a
model without sliding regions gets no sliding test functions (nothing is computed for it).
Switching-sliding and adding-sliding have no test function here: a step on which the number of
sliding phases changes without a located SLC / SLG is reported as ``SL``, not located
(``events._sliding_points``; ``docs/continuation.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..flow import orbit_flow
from ..kernels.pwl import flow as K
from .turning import cyclic, match_turning_points

#: a located sliding test function must be below this (relative to its values at the segment
#: ends), else the sign change was a jump (hits matched anew), not a zero
SLIDING_JUMP_TOL = 1e-8
#: hits and turning points of two nearby orbits are matched within this phase gap
PHASE_GAP = 0.05
#: tolerances of the virtual free flow beyond the surface (``virtual_turning``)
VIRTUAL_RTOL = 1e-12
VIRTUAL_ATOL = 1e-14


def sliding_surfaces(problem, mu: float) -> tuple[int, ...]:
    """The surfaces of ``problem``'s model at ``mu`` that have a sliding region (empty for a
    problem without a piecewise-linear model, such as the gear pair's ``GearProblem``)."""
    from .problem import ModelProblem

    if not isinstance(problem, ModelProblem):
        return ()
    desc = problem.model_at(mu).description
    if desc.sliding is None:
        return ()
    return tuple(int(i) for i in range(desc.n_surfaces) if np.any(desc.sliding[i] >= 0))


@dataclass
class SlidingEvents:
    """The hits and free turning points of the sliding surfaces along one orbit.

    phase (k,): ``tau / (n T)`` in [0, 1); surface (k,); hit (k,): True for a hit (crossing or
    entry into sliding), False for a turning point of ``s_i`` in a free region; side (k,): the
    side of the free flow (the arriving side of a hit); value (k,): ``q`` for a hit, ``|s_i|``
    for a turning point; tau (k,), x (k, d): the event states.
    """

    phase: np.ndarray
    surface: np.ndarray
    hit: np.ndarray
    side: np.ndarray
    value: np.ndarray
    tau: np.ndarray
    x: np.ndarray
    desc: object
    period_span: float
    _virtual: dict

    def nearest(self, j: int, phase: float, hit: bool | None = None) -> int | None:
        """Index of the event of surface ``j`` nearest ``phase`` (of the kind ``hit`` if given),
        None if none lies within ``PHASE_GAP``."""
        sel = self.surface == j
        if hit is not None:
            sel &= self.hit == hit
        idx = np.flatnonzero(sel)
        if not len(idx):
            return None
        gaps = np.abs(cyclic(self.phase[idx] - phase))
        k = int(np.argmin(gaps))
        return int(idx[k]) if gaps[k] <= PHASE_GAP else None

    def distance(self, k: int) -> float:
        """The grazing test ``G`` of event ``k``: ``|s|`` at a free turning point, the virtual
        turning point's signed distance after a hit (nan where the free flow does not turn
        within one period)."""
        if not self.hit[k]:
            return float(self.value[k])
        if k not in self._virtual:
            self._virtual[k] = virtual_turning(self.desc, int(self.surface[k]),
                                               int(self.side[k]), float(self.tau[k]),
                                               self.x[k], self.period_span)
        return self._virtual[k]


def _region(desc, i: int, side: int, x) -> int:
    """The free region on ``side`` of surface i at ``x`` (the other surfaces' signs from x)."""
    s = desc.normals @ x - desc.offsets
    code = sum(1 << j for j in range(len(s)) if j != i and s[j] > 0.0)
    return int(desc.lookup[code + ((1 << i) if side > 0 else 0)])


def _rate(desc, region: int, i: int, tau: float, x) -> float:
    """``n_i . f_region(x, tau)``."""
    m = desc.field_at(region, tau)
    d = desc.d
    return float(desc.normals[i] @ (m[:d, :d] @ x + m[:d, d]))


def _noise(desc, i: int, x) -> float:
    """The kernel's noise band of ``s_i`` at ``x``: ``NOISE_KAPPA eps (|c_i| + |n_i|_1
    |x|_inf)``."""
    return K.NOISE_KAPPA * K.EPS * (abs(desc.offsets[i])
                                    + float(np.abs(desc.normals[i]).sum() * np.abs(x).max()))


def sliding_events(problem, pt, surfaces) -> SlidingEvents:
    """The ``SlidingEvents`` of the orbit of ``pt`` (cached on the point)."""
    cached = getattr(pt, "_sliding_events", None)
    if cached is not None:
        return cached
    model = problem.model_at(pt.mu)
    desc = model.description
    cap = 512
    while True:
        _, _, stats, log, _ = orbit_flow(model, np.ascontiguousarray(pt.y, dtype=float),
                                         problem.period, monodromy=False, bound=problem.bound,
                                         log_capacity=cap, n_steps=problem.n_steps)
        if log.shape[0] < cap or cap >= 1 << 16:
            break
        cap *= 8
    span = problem.period * model.period
    rows = []
    for row in log:
        tau, kind, i, rate, x = row[0], int(row[1]), int(row[2]), row[3], row[4:]
        if i not in surfaces:
            continue
        s = float(desc.normals[i] @ x - desc.offsets[i])
        if kind == K.EV_TURNING:
            if abs(s) <= _noise(desc, i, x):
                continue   # on the surface: a sliding exit, not a free flow's turning point
            side = 1 if s > 0 else -1
            rows.append((tau, i, False, side, abs(s), x))
        elif kind in (K.EV_CROSSING, K.EV_SLIDE):
            # the arriving side: the old side's rate ds/dt for a crossing, the new side's
            # normal rate (which points back) for an entry into sliding
            side = -1 if (rate > 0) == (kind == K.EV_CROSSING) else 1
            r_new = _region(desc, i, -side, x)
            if r_new < 0:
                continue
            rows.append((tau, i, True, side, side * _rate(desc, r_new, i, tau, x) * -1.0, x))
    d = desc.d
    ev = SlidingEvents(
        phase=np.array([(r[0] / span) % 1.0 for r in rows]),
        surface=np.array([r[1] for r in rows], dtype=np.int64),
        hit=np.array([r[2] for r in rows], dtype=bool),
        side=np.array([r[3] for r in rows], dtype=np.int64),
        value=np.array([r[4] for r in rows], dtype=float),
        tau=np.array([r[0] for r in rows], dtype=float),
        x=np.array([r[5] for r in rows], dtype=float).reshape(len(rows), d),
        desc=desc, period_span=span, _virtual={})
    pt._sliding_events = ev
    return ev


def virtual_turning(desc, i: int, side: int, tau: float, x, span: float) -> float:
    """The signed distance ``side * s_i`` of the turning point of ``s_i`` along the free field of
    the region on ``side`` of surface i continued from the hit ``(tau, x)`` beyond the surface
    (as if it were absent): ``x' = A(tau) x + g(tau)`` by ``solve_ivp`` (DOP853,
    ``VIRTUAL_RTOL``) with the terminal event ``n_i . f = 0``; nan if it does not turn within
    ``span``."""
    region = _region(desc, i, side, x)
    if region < 0:
        return math.nan
    d = desc.d
    n, c = desc.normals[i], desc.offsets[i]

    def rhs(t, z):
        m = desc.field_at(region, t)
        return m[:d, :d] @ z + m[:d, d]

    def turn(t, z):
        return float(n @ rhs(t, z))

    turn.terminal = True
    turn.direction = side   # the rate goes from -side (beyond the surface) through 0
    sol = solve_ivp(rhs, (tau, tau + span), np.asarray(x, dtype=float), method="DOP853",
                    rtol=VIRTUAL_RTOL, atol=VIRTUAL_ATOL, events=turn)
    if not len(sol.t_events[0]):
        return math.nan
    return float(side * (n @ sol.y_events[0][0] - c))


def sliding_candidates(ea: SlidingEvents, eb: SlidingEvents, surfaces) -> list[dict]:
    """Sign changes of sliding test functions between two orbits: one dict per candidate with
    ``kind`` ("SLC": a hit's ``q``, "SLG": a grazing distance ``G``), the surface ``j`` and the
    phases at both ends."""

    out = []
    for j in surfaces:
        ia, ib = np.flatnonzero(ea.surface == j), np.flatnonzero(eb.surface == j)
        pairs = match_turning_points(ea.phase[ia], eb.phase[ib], max_gap=PHASE_GAP)
        for p, q in pairs:
            ka, kb = int(ia[p]), int(ib[q])
            if abs(cyclic(ea.phase[ka] - eb.phase[kb])) > PHASE_GAP:
                continue
            if ea.hit[ka] and eb.hit[kb]:
                va, vb, kind = ea.value[ka], eb.value[kb], "SLC"
            else:
                va, vb, kind = ea.distance(ka), eb.distance(kb), "SLG"
            if va * vb < 0.0:
                out.append({"kind": kind, "j": j, "phase_a": float(ea.phase[ka]),
                            "phase_b": float(eb.phase[kb]), "scale": max(abs(va), abs(vb))})
    return out


def sliding_function(problem, surfaces, cand: dict, sigma_b: float):
    """The test function ``fn(point, sigma)`` of one candidate, tracked by interpolated phase;
    raises ValueError where the tracked hit or turning point is gone (the location then stops
    with that reason)."""
    j = cand["j"]

    def fn(pt, sigma: float) -> float:
        ev = sliding_events(problem, pt, surfaces)
        frac = sigma / sigma_b if sigma_b else 0.0
        phase = cand["phase_a"] + frac * float(cyclic(cand["phase_b"] - cand["phase_a"]))
        k = ev.nearest(j, phase, hit=True if cand["kind"] == "SLC" else None)
        if k is None:
            raise ValueError(f"no event of surface {j} near phase {phase:.6f}")
        val = float(ev.value[k]) if cand["kind"] == "SLC" else ev.distance(k)
        if not math.isfinite(val):
            raise ValueError(f"the free flow does not turn after the hit at phase {phase:.6f}")
        return val

    return fn


def grazing_kind(problem, surfaces, cand: dict, pt) -> str:
    """"SLG" where the other side's field points back into the surface at the located grazing
    (the orbit touches the closure of the sliding region), else "GR" (an ordinary grazing)."""
    ev = sliding_events(problem, pt, surfaces)
    k = ev.nearest(cand["j"], cand["phase_a"])
    if k is None:
        return "SLG"
    desc, i, side, x, tau = ev.desc, cand["j"], int(ev.side[k]), ev.x[k], float(ev.tau[k])
    other = _region(desc, i, -side, x)
    if other < 0:
        return "GR"
    return "SLG" if side * _rate(desc, other, i, tau, x) > 0.0 else "GR"

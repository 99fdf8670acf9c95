"""The exact flow of a forced piecewise-linear model: steps, events, periods, batches.

Kernel tuple ``P`` (built by ``geardyn.flow.flow_tables``)::

    P = (coef, endmap, rates, normals, offsets, lookup, signs, harm, resets, rvel,
         stick_map, stick_of, hw, stab, first, unique, slide_map, slide_proj)

``coef``/``endmap`` are the step propagators of every region (``tables.build_tables``), ``rates``
the surface rates at the grid points, ``normals`` (m, d) / ``offsets`` (m,) the surfaces
``n_i . x = c_i``; ``lookup`` maps a sign code to a region, ``signs`` (R, m) the regions' sign
vectors (sticking regions carry their base region's); ``harm`` the fields' harmonics;
``resets`` (m, 2) the restitution on reaching surface i from side -1 (column 0) or +1 (column 1),
-1 where none; ``rvel`` (m,) the velocity coordinate ``n_i . x'``; ``stick_map`` (m, 2, R_free)
the sticking region entered from a base region (-1: no sticking); ``stick_of`` (R, 4) for each
constrained region (surface, kind, base region, other region): kind 0 / 1 sticking on a stop
reached from side -1 / +1, kind 2 sliding between the base (side -1) and the other region (side
+1), surface -1 for a free region; ``slide_map`` (m, R_free) the sliding region entered on
surface i from a free region (-1 none, -2 sliding there is not supported), ``slide_proj``
(n_sliding, d, d) the projection of each sliding region (the last ones); ``hw`` = (h,
Omega); ``stab`` (n_steps, R, U, d + 1, nc) the theta-polynomials of ``n . x`` for the U distinct
normals (``tables.build_surface_tables``), ``first`` / ``unique`` (m,) for each surface the first
surface with the same normal and the index of its normal among the distinct ones
(``tables.surface_normal_classes``).

A step that stays in its region, keeps the sign of every surface rate ``n_i . x'`` and whose
cubic Hermite interpolant of ``n_i . x`` hides no pair of turning points is one exact affine
map.  Any other step is resolved exactly (``resolve_step``): on the virtual-state polynomial
``x(theta) = Phi_r(theta) w + c_r(theta)`` the turning points of every surface function
``s_i = n_i . x - c_i`` and its crossings are roots found by safeguarded Newton; the earliest
event is applied and the step goes on.  At a crossing the state-transition matrix jumps by the
saltation matrix

    S = R + (f+ - R f-) n_i^T / (n_i . f-),

with ``R`` the reset's matrix (identity without reset, ``I - (1 + r) e_v e_v^T`` for an impact
with restitution ``r``).

Contact bookkeeping.  Every event that puts the state on a stop puts it there exactly: an
impact, the start of sticking and a release set ``x[p] = c`` (an impact surface is a coordinate
surface) and sticking and release the normal velocity to 0, to the bit, and a sticking region's
virtual state carries them exactly (its propagator keeps them).  The virtual state that
continues after an event is reconstructed through the new region's propagator, so the surface
polynomials reproduce the event state only to rounding: right after an event, and at the start
of a step, the surfaces the state lies on within ``delta_i = NOISE_KAPPA eps (|c_i| + |n_i|_1
|x|_inf)`` (``noise_band``, 256 eps times the size of the terms of ``s_i``) have their noise
band armed for the rest of the step, and a crossing of such a surface is taken only where the
surface function lies beyond it by more than ``delta_i`` (``beyond``).  An excursion shallower
than that is rounding, never a crossing: without the band a state released one ulp beyond its
stop started thousands of zero-speed impacts at one instant.

Sticking and chatter.  An impact whose post-impact field presses into a stop that allows
sticking (normal acceleration ``a < 0`` towards it) starts sticking at once when the speed
after it is zero (restitution 0, or a contact at zero speed).  Otherwise its flights are
resolved as impacts while they can be, and the sequence is accumulated once its predicted
remaining time ``2 v+ / (|a| (1 - r))`` is below ``ACC_WINDOW`` of a grid step or its next
flight rises less than ``ACC_NOISE`` noise bands: ``accumulation_time`` sums the remaining
flights under the local field (closed form under a constant field, first order in its rate
otherwise) and the sticking phase is logged from that accumulation point; the constrained
flow holds the stuck state from the last resolved impact on (within the window the true state
is within the sequence's amplitude, ``v+`` in velocity, of the stuck one).  The uninterrupted
run of impacts on one stop that ends in sticking is one chatter sequence: its impacts are
counted apart (``st_chrun``) so that orbit labels count the sequence, not the impacts resolved
before its accumulation point.  The state-transition matrix enters sticking through
``S = R + (f_s - R f-) n^T / (n . f-)`` with ``R = I - e_v e_v^T`` written in closed form
(column p: ``-A[o, v]`` in the rows o of the other coordinates, zero in rows p and v), which is
also its limit at a zero-speed contact; release has ``S = I`` (the free and the constrained
field agree where the normal acceleration vanishes).  The stuck state stays on the stop until
the normal acceleration of the free field, ``a(tau)``, turns away from it; that release time is
a root of ``a`` located by bracketing on 8 sub-intervals per step and the Illinois method.

Sliding.  A sliding region (``Description``, ``models.base._sliding_regions``) is a constrained
region like sticking: its field is ``P f-`` with ``P = I - u n^T / (n . u)`` for a field jump
``f+ - f- = u phi`` along a constant direction, Filippov's convex combination.  A crossing of
its surface enters it when the new side's field points back into the surface by more than the
rounding of the normal rates, ``sigma n . f_new < -NOISE_KAPPA eps sum_a |n_a| (|f-_a| +
|f+_a|)``; the crossing is then not counted, the state is put on the surface and the
state-transition matrix jumps by the entry saltation ``S = I + (f_s - f-) n^T / (n . f-)``,
which for such a jump is ``P`` itself (``(f_s - f-) / (n . f-) = -u / (n . u)`` from either
side), so ``P`` is used: exact, and bounded at a tangential entry.  Sliding ends at the first
root of ``max(-n . f-, n . f+)`` along the sliding flow (``release_function``, located like a
release) into the side whose field then points away, with ``S = I``.  A crossing whose new side
points back on a surface with ``slide_map`` -2 stops the trajectory with
``STATUS_SLIDING_UNSUPPORTED``.

Cost.  A resolved step allocates nothing: every scratch array lives in the trajectory's workspace
(``make_workspace``, allocated once per trajectory by the batch and orbit kernels;
``resolve_step`` / ``run_period`` are the same kernels with a fresh workspace).  The surface
polynomials come from the precomputed surface tables (one small dot product per coefficient and
distinct normal; surfaces with the same normal, such as ``y = +-b``, share every coefficient but
the constant one and their turning-point roots), their values at theta = 1 are computed once per
polynomial, and the state at a turning point is evaluated only when the event log has room.
Horner evaluations run in scalar accumulators (no store and reload per coefficient), a step
that stays in its region reuses the rate of an earlier surface with the same normal, and
``strobe_batch`` allocates one workspace per chunk of ``BATCH_CHUNK`` trajectories.  Without
an event log, a step where only the surfaces of one normal turn (an extremum of a displacement
between its crossings) goes to ``turning_step``, which computes that normal's
polynomials only and records the turning point as ``resolve_step_ws`` would, handing the step
over to it for anything else.  These change no arithmetic: results are bitwise those of the
plain formulation (``tests/test_models.py::test_generic_flow_equals_stored_outputs``,
``test_batch_turning_steps_equal_resolved_steps``).  The kernels use numba's
``error_model="numpy"`` (IEEE division without ZeroDivisionError checks; the divisors that
can vanish, a Newton derivative or a crossing rate, are tested before dividing).  The kernels
that run per step or per period (``run_period_ws``, ``turning_step``, ``affine_at``, the release
search, ``run_batch_row``) are compiled without numba's reference-counting runtime
(``geardyn.kernels.STEP_KERNEL``): unpacking the kernel tuple and the workspace cost an atomic
increment and decrement per array and call, a third of the run time.
"""

import math

import numpy as np
from numba import njit, prange

from .. import STEP_KERNEL
from ..stepper import hermite_vertex

MAX_EVENTS_PER_STEP = 4096
#: trajectories per work item of ``strobe_batch`` (one workspace per item)
BATCH_CHUNK = 32
#: a chatter sequence is accumulated (``accumulation_time``) once its predicted remaining time
#: ``2 v+ / (|a| (1 - r))`` is below this fraction of a grid step, or once its next flight
#: rises less than ``ACC_NOISE`` noise bands above the stop (no longer resolvable)
ACC_WINDOW = 1e-3
ACC_NOISE = 1e3
#: after a turning point of a surface function the next one is sought from this theta later
TURNING_GAP = 1e-7
NO_TURNING_POINT = 1e300
#: the noise band of a surface function: ``delta_i = NOISE_KAPPA * eps * scale_i`` with
#: ``scale_i = |c_i| + sum_p |n_ip x_p|`` (``noise_band``)
NOISE_KAPPA = 256.0
EPS = 2.220446049250313e-16

STATUS_OK = 0
STATUS_DIVERGENT = 1
STATUS_EVENT_OVERFLOW = 2
STATUS_FORBIDDEN = 3
STATUS_SLIDING_UNSUPPORTED = 4

EV_TURNING = 0
EV_CROSSING = 1
EV_IMPACT = 2
EV_STICK = 3
EV_RELEASE = 4
EV_CHATTER = 5
EV_SLIDE = 6
EV_SLIDE_EXIT = 7


# -- statistics layout (m surfaces) -------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def n_stats(m):
    """Length of the statistics vector: crossings (2m: surface i, direction -/+), s_min (m),
    s_max (m) (the range of ``n_i . x - c_i``: step ends, turning points and event states),
    grazing distance (m), impacts that belong to chatter sequences (2m, as the crossings),
    chatter sequences per surface (m), sticking phases, chatter sequences, log count, status,
    the current impact run (surface, impacts), sliding phases."""
    return 8 * m + 7


@njit(cache=True, error_model="numpy")
def st_cross(i, direction):
    return 2 * i + (1 if direction > 0 else 0)


@njit(cache=True, error_model="numpy")
def st_smin(m, i):
    return 2 * m + i


@njit(cache=True, error_model="numpy")
def st_smax(m, i):
    return 3 * m + i


@njit(cache=True, error_model="numpy")
def st_graze(m, i):
    return 4 * m + i


@njit(cache=True, error_model="numpy")
def st_chrun(m, i, direction):
    """Impacts on surface i (direction as ``st_cross``) that belong to a chatter sequence: the
    uninterrupted run of impacts on one stop that ends in sticking."""
    return 5 * m + 2 * i + (1 if direction > 0 else 0)


@njit(cache=True, error_model="numpy")
def st_chseq(m, i):
    """Chatter sequences (runs of impacts ending in sticking) on surface i."""
    return 7 * m + i


@njit(cache=True, error_model="numpy")
def st_stick(m):
    return 8 * m


@njit(cache=True, error_model="numpy")
def st_chatter(m):
    """Chatter sequences whose accumulation point was computed (``accumulation_time``)."""
    return 8 * m + 1


@njit(cache=True, error_model="numpy")
def st_nlog(m):
    return 8 * m + 2


@njit(cache=True, error_model="numpy")
def st_status(m):
    return 8 * m + 3


@njit(cache=True, error_model="numpy")
def st_run(m):
    """The surface of the current run of impacts (-1: none); ``st_run(m) + 1`` its impacts."""
    return 8 * m + 4


@njit(cache=True, error_model="numpy")
def st_slide(m):
    return 8 * m + 6


# -- small dense helpers --------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def surface_value(normals, offsets, i, x):
    acc = -offsets[i]
    for p in range(x.shape[0]):
        acc += normals[i, p] * x[p]
    return acc


@njit(cache=True, error_model="numpy")
def region_of(P, x):
    """Region of state ``x``; -1 if undeclared.  A state on a surface belongs to its -1 side,
    or, where the model declares no region there, to its +1 side (a state resting on a stop
    reached from the +1 side, such as an impact pair's lower stop)."""
    normals = P[3]
    lookup = P[5]
    code = 0
    on = 0
    for i in range(normals.shape[0]):
        s = surface_value(normals, P[4], i, x)
        if s > 0.0:
            code += 1 << i
        elif s == 0.0:
            on += 1 << i
    r = lookup[code]
    if r < 0 and on:
        for i in range(normals.shape[0]):
            if on & (1 << i) and lookup[code + (1 << i)] >= 0:
                return lookup[code + (1 << i)]
        r = lookup[code + on]
    return r


@njit(cache=True, error_model="numpy")
def field_value(harm, r, omega, tau, x, out):
    """``out = A_r(tau) x + g_r(tau)``."""
    K = harm.shape[1]
    d = x.shape[0]
    for i in range(d):
        out[i] = 0.0
    for q in range(K):
        c = math.cos(q * omega * tau)
        s = math.sin(q * omega * tau)
        for i in range(d):
            acc = c * harm[r, q, 0, i, d] + s * harm[r, q, 1, i, d]
            for j in range(d):
                acc += (c * harm[r, q, 0, i, j] + s * harm[r, q, 1, i, j]) * x[j]
            out[i] += acc


@njit(error_model="numpy", **STEP_KERNEL)
def affine_at(coef, k, r, th, out):
    """``out`` (d, d + 1, C-contiguous) = ``[Phi_r(th) | c_r(th)]`` of step ``k`` (Horner in
    ``th`` for every entry)."""
    nc = coef.shape[2]
    d = coef.shape[3]
    E = d * (d + 1)
    c = coef[k, r].reshape(nc, E)
    o = out.reshape(E)
    # eight, then four entries at a time in scalar accumulators (the same Horner steps per
    # entry as one loop over the array, without a store and reload per coefficient)
    e = 0
    while e + 8 <= E:
        a0 = c[nc - 1, e]
        a1 = c[nc - 1, e + 1]
        a2 = c[nc - 1, e + 2]
        a3 = c[nc - 1, e + 3]
        a4 = c[nc - 1, e + 4]
        a5 = c[nc - 1, e + 5]
        a6 = c[nc - 1, e + 6]
        a7 = c[nc - 1, e + 7]
        for n in range(nc - 2, -1, -1):
            a0 = a0 * th + c[n, e]
            a1 = a1 * th + c[n, e + 1]
            a2 = a2 * th + c[n, e + 2]
            a3 = a3 * th + c[n, e + 3]
            a4 = a4 * th + c[n, e + 4]
            a5 = a5 * th + c[n, e + 5]
            a6 = a6 * th + c[n, e + 6]
            a7 = a7 * th + c[n, e + 7]
        o[e] = a0
        o[e + 1] = a1
        o[e + 2] = a2
        o[e + 3] = a3
        o[e + 4] = a4
        o[e + 5] = a5
        o[e + 6] = a6
        o[e + 7] = a7
        e += 8
    while e + 4 <= E:
        a0 = c[nc - 1, e]
        a1 = c[nc - 1, e + 1]
        a2 = c[nc - 1, e + 2]
        a3 = c[nc - 1, e + 3]
        for n in range(nc - 2, -1, -1):
            a0 = a0 * th + c[n, e]
            a1 = a1 * th + c[n, e + 1]
            a2 = a2 * th + c[n, e + 2]
            a3 = a3 * th + c[n, e + 3]
        o[e] = a0
        o[e + 1] = a1
        o[e + 2] = a2
        o[e + 3] = a3
        e += 4
    while e < E:
        a0 = c[nc - 1, e]
        for n in range(nc - 2, -1, -1):
            a0 = a0 * th + c[n, e]
        o[e] = a0
        e += 1


@njit(cache=True, error_model="numpy")
def apply_affine(a, w, out):
    d = w.shape[0]
    for i in range(d):
        acc = a[i, d]
        for j in range(d):
            acc += a[i, j] * w[j]
        out[i] = acc


@njit(cache=True, error_model="numpy")
def solve_in_place(a, b):
    """Solve ``a X = b`` (a: d x d, b: d x c) by Gaussian elimination with partial pivoting;
    ``b`` is overwritten with X, ``a`` destroyed."""
    d = a.shape[0]
    c = b.shape[1]
    for col in range(d):
        piv = col
        for i in range(col + 1, d):
            if abs(a[i, col]) > abs(a[piv, col]):
                piv = i
        if piv != col:
            for j in range(d):
                a[col, j], a[piv, j] = a[piv, j], a[col, j]
            for j in range(c):
                b[col, j], b[piv, j] = b[piv, j], b[col, j]
        inv = 1.0 / a[col, col]
        for i in range(col + 1, d):
            f = a[i, col] * inv
            if f != 0.0:
                for j in range(col, d):
                    a[i, j] -= f * a[col, j]
                for j in range(c):
                    b[i, j] -= f * b[col, j]
    for i in range(d - 1, -1, -1):
        for j in range(c):
            acc = b[i, j]
            for p in range(i + 1, d):
                acc -= a[i, p] * b[p, j]
            b[i, j] = acc / a[i, i]


# -- polynomials of the surface functions ---------------------------------------------------------
@njit(cache=True, error_model="numpy")
def surface_coefs(stab, k, r, w, offsets, first, unique, sc, dsc, ends):
    """``sc[i, n]``: theta^n coefficient of ``s_i(theta) = n_i . x(theta) - c_i`` from the
    surface tables ``stab`` (``tables.build_surface_tables``); ``dsc[i, n]`` = (n + 1)
    ``sc[i, n + 1]`` (the theta-derivative); ``ends[0, i]``, ``ends[1, i]``: value and
    theta-derivative of ``s_i`` at theta = 1, ``ends[2, i]`` the offset-free constant term; for
    every surface, one distinct normal after the other (``class_coefs``)."""
    for u in range(stab.shape[2]):
        class_coefs(stab, k, r, w, offsets, first, unique, u, sc, dsc, ends)


@njit(cache=True, error_model="numpy")
def peval_all(sc, nc, t, first, fv, dv):
    """``fv[i], dv[i]`` = value and derivative at ``t`` of every ``s_i`` (the same Horner steps
    as ``peval``, in scalar accumulators); the surfaces with the same normal (``first``) share
    every step but the last, which adds their constant term."""
    m = sc.shape[0]
    if t == 0.0:  # Horner at 0 gives the first two coefficients exactly
        for i in range(m):
            fv[i] = sc[i, 0]
            dv[i] = sc[i, 1]
        return
    for i in range(m):
        if first[i] < i:
            continue
        v = 0.0
        dd = 0.0
        for j in range(nc - 1, 0, -1):
            dd = dd * t + v
            v = v * t + sc[i, j]
        dd = dd * t + v
        for i2 in range(i, m):
            if first[i2] == i:
                fv[i2] = v * t + sc[i2, 0]
                dv[i2] = dd


@njit(cache=True, error_model="numpy")
def peval(a, i, n, t):
    """Value and derivative at ``t`` of the polynomial ``sum_{j < n} a[i, j] t^j`` (Horner)."""
    v = 0.0
    dv = 0.0
    for j in range(n - 1, -1, -1):
        dv = dv * t + v
        v = v * t + a[i, j]
    return v, dv


@njit(cache=True, error_model="numpy")
def proot(a, i, n, ta, tb, fa, fb):
    """Root in [ta, tb] of the polynomial ``sum_{j < n} a[i, j] t^j`` given bracketing values
    ``fa``, ``fb`` of opposite signs: Newton from the secant estimate, safeguarded by
    bisection."""
    if fb == 0.0:
        return tb
    lo = ta
    hi = tb
    flo = fa
    t = ta + (tb - ta) * fa / (fa - fb)
    for _ in range(80):
        f, df = peval(a, i, n, t)
        if f == 0.0:
            return t
        if (f < 0.0) == (flo < 0.0):
            lo = t
            flo = f
        else:
            hi = t
        tn = t - f / df if df != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 1e-15 or hi - lo <= 1e-15:
            return tn
        t = tn
    return t


@njit(cache=True, error_model="numpy")
def parallel(normals, i, j):
    """True if surfaces i and j have parallel normals (their functions turn together)."""
    dot = 0.0
    ni = 0.0
    nj = 0.0
    for p in range(normals.shape[1]):
        dot += normals[i, p] * normals[j, p]
        ni += normals[i, p] * normals[i, p]
        nj += normals[j, p] * normals[j, p]
    return dot * dot >= (1.0 - 1e-14) * ni * nj


@njit(cache=True, error_model="numpy")
def flipped_code(signs, r, i):
    """Sign code of region ``r`` with the sign of surface ``i`` flipped."""
    code = 0
    for q in range(signs.shape[1]):
        sq = signs[r, q] if q != i else -signs[r, q]
        if sq > 0:
            code += 1 << q
    return code


@njit(cache=True, error_model="numpy")
def outside(sign, s):
    """True if the surface value ``s`` lies beyond the side ``sign`` of the current region."""
    return s <= 0.0 if sign > 0 else s > 0.0


@njit(cache=True, error_model="numpy")
def beyond(sign, s, band):
    """``outside`` with a noise band: with ``band > 0`` the value must lie beyond the side
    ``sign`` by more than ``band`` (a state on the surface within rounding is not a crossing)."""
    if band == 0.0:
        return outside(sign, s)
    return s < -band if sign > 0 else s > band


@njit(cache=True, error_model="numpy")
def noise_band(normals, offsets, i, x):
    """``delta_i = NOISE_KAPPA eps (|c_i| + |n_i|_1 |x|_inf)``: the rounding level of the
    surface function ``s_i = n_i . x - c_i`` at the state ``x`` (after an event the state is
    reconstructed through a propagator that mixes every coordinate, so the size of the whole
    state counts, not only of the coordinates the normal names: on ``v = 0`` at ``v = 0``)."""
    nrm = 0.0
    big = 0.0
    for p in range(x.shape[0]):
        nrm += abs(normals[i, p])
        big = max(big, abs(x[p]))
    return NOISE_KAPPA * EPS * (abs(offsets[i]) + nrm * big)


@njit(cache=True, error_model="numpy")
def arm_bands(normals, offsets, x, band):
    """Arm the noise band of every surface that the state ``x`` lies on within rounding
    (``|s_i| <= delta_i``); bands already armed in the step stay."""
    big = 0.0
    for p in range(x.shape[0]):
        big = max(big, abs(x[p]))
    for i in range(normals.shape[0]):
        # surface_value and noise_band in one pass over the coordinates
        acc = -offsets[i]
        nrm = 0.0
        for p in range(x.shape[0]):
            acc += normals[i, p] * x[p]
            nrm += abs(normals[i, p])
        b = NOISE_KAPPA * EPS * (abs(offsets[i]) + nrm * big)
        if abs(acc) <= b:
            band[i] = b


@njit(cache=True, error_model="numpy")
def on_surface(normals, offsets, i, x):
    """Put ``x`` on surface i: exactly (``x[p] = c / n_p`` to the bit for a coordinate surface
    with ``n_p = +-1``), otherwise by the orthogonal projection (to rounding)."""
    p = -1
    nn = 0.0
    for a in range(x.shape[0]):
        if normals[i, a] != 0.0:
            p = a if nn == 0.0 else -2
            nn += normals[i, a] * normals[i, a]
    if p >= 0 and abs(normals[i, p]) == 1.0:
        x[p] = offsets[i] * normals[i, p]
        return
    s = surface_value(normals, offsets, i, x) / nn
    for a in range(x.shape[0]):
        x[a] -= s * normals[i, a]


@njit(cache=True, error_model="numpy")
def axis_of(normals, i):
    """The first coordinate with a nonzero component of normal i (the coordinate p of an
    impact surface ``x[p] = c``)."""
    for p in range(normals.shape[1]):
        if normals[i, p] != 0.0:
            return p
    return -1


@njit(cache=True, error_model="numpy")
def field_column(harm, r, omega, tau, j, out):
    """``out = A_r(tau)[:, j]`` (column ``j`` of the field's matrix)."""
    K = harm.shape[1]
    d = out.shape[0]
    for i in range(d):
        out[i] = 0.0
    for q in range(K):
        c = math.cos(q * omega * tau)
        s = math.sin(q * omega * tau)
        for i in range(d):
            out[i] += c * harm[r, q, 0, i, j] + s * harm[r, q, 1, i, j]


# -- release of a sticking phase ------------------------------------------------------------------
@njit(error_model="numpy", **STEP_KERNEL)
def release_function(P, k, r, w, tau0, t, xs, fs, f2):
    """The exit function of the constrained region ``r`` at ``theta = t``, positive where the
    state leaves the constraint: sticking on a stop, ``sigma a(tau)``, the free field's normal
    acceleration at the stuck state signed so that it is positive when it pulls away from the
    stop; sliding on ``n . x = c`` between the base region (side -1, field ``f-``) and the other
    (side +1, ``f+``), ``max(-n.f-, n.f+)`` at the sliding state (sliding needs ``n.f- > 0 >
    n.f+``).  ``xs`` receives the constrained state, ``fs`` / ``f2`` the fields there."""
    coef = P[0]
    stick_of = P[11]
    i = stick_of[r, 0]
    nc = coef.shape[2]
    d = w.shape[0]
    for a in range(d):
        acc = 0.0
        for n in range(nc - 1, -1, -1):
            row = coef[k, r, n, a, d]
            for j in range(d):
                row += coef[k, r, n, a, j] * w[j]
            acc = acc * t + row
        xs[a] = acc
    tau = tau0 + t * P[12][0]
    field_value(P[7], stick_of[r, 2], P[12][1], tau, xs, fs)
    if stick_of[r, 1] == 2:
        field_value(P[7], stick_of[r, 3], P[12][1], tau, xs, f2)
        normals = P[3]
        gm = 0.0
        gp = 0.0
        for a in range(d):
            gm += normals[i, a] * fs[a]
            gp += normals[i, a] * f2[a]
        return max(-gm, gp)
    sign = -1.0 if stick_of[r, 1] == 0 else 1.0
    return sign * fs[P[9][i]]


@njit(error_model="numpy", **STEP_KERNEL)
def release_time(P, k, r, w, tau0, ta, tb, xs, fs, f2):
    """First time in (ta, tb] where the release function turns positive, or -1."""
    ga = release_function(P, k, r, w, tau0, ta, xs, fs, f2)
    n_sub = 8
    for j in range(1, n_sub + 1):
        t = ta + (tb - ta) * j / n_sub
        g = release_function(P, k, r, w, tau0, t, xs, fs, f2)
        if g > 0.0:
            if ga > 0.0:
                return ta
            # Illinois method on [t_prev, t]
            lo = ta + (tb - ta) * (j - 1) / n_sub
            hi = t
            flo = ga
            fhi = g
            side = 0
            for _ in range(100):
                tm = (lo * fhi - hi * flo) / (fhi - flo)
                if not (lo <= tm <= hi):
                    tm = 0.5 * (lo + hi)
                fm = release_function(P, k, r, w, tau0, tm, xs, fs, f2)
                if fm > 0.0:
                    hi = tm
                    fhi = fm
                    if side == 1:
                        flo *= 0.5
                    side = 1
                else:
                    lo = tm
                    flo = fm
                    if side == -1:
                        fhi *= 0.5
                    side = -1
                if hi - lo <= 1e-15:
                    break
            return hi
        ga = g
    return -1.0


@njit(error_model="numpy", **STEP_KERNEL)
def accumulation_time(harm, r, omega, tau, xs, p, jv, sg, u, e, fs):
    """Remaining time of a chatter sequence on the stop ``x[p] = c`` (normal velocity ``x[jv]``)
    after an impact at ``tau`` with post-impact speed ``u > 0`` away from it, restitution
    ``0 < e < 1``, in the free region ``r`` on the side ``sg``; ``xs`` is the stuck state (on the
    stop, zero normal velocity), ``fs`` scratch.

    In the oriented distance ``s = sg (x[p] - c) >= 0`` the flights obey
    ``s'' = a0 + a1 t + beta s'`` to first order: ``a0 < 0`` the normal acceleration at the stuck
    state (pressing), ``a1`` its rate along the constrained flow (``d/dtau`` of
    ``sg (A x + g)[jv]`` with ``x' = f_s``), ``beta = A[jv, jv]``.  A flight from speed ``u``
    lasts ``t = t0 (1 + beta t0 / 6 + a1 t0 / (3 |a|))`` and returns with speed
    ``u (1 + beta t0 / 3 - a1 t0 / (3 |a|))``, ``t0 = 2 u / |a|``, ``a = a0 + a1 (elapsed)``;
    the flights are summed until the next one is below rounding of the sum, and the rest of
    the geometric sequence ``t e / (1 - e)`` is added.  Under a constant field (the bouncing
    ball) this is the closed form ``2 u / (|a0| (1 - e))``; otherwise its error is
    ``O(T^3 (|beta| + |a1 / a0|)^2)`` for a remaining time ``T``.  Returns 0 when the field does
    not press into the stop."""
    field_value(harm, r, omega, tau, xs, fs)
    a0 = sg * fs[jv]
    if not a0 < 0.0:
        return 0.0
    fs[p] = 0.0
    fs[jv] = 0.0
    K = harm.shape[1]
    d = xs.shape[0]
    beta = 0.0
    a1 = 0.0
    for q in range(K):
        c = math.cos(q * omega * tau)
        s = math.sin(q * omega * tau)
        dc = -q * omega * s
        ds = q * omega * c
        beta += c * harm[r, q, 0, jv, jv] + s * harm[r, q, 1, jv, jv]
        acc = dc * harm[r, q, 0, jv, d] + ds * harm[r, q, 1, jv, d]
        for j in range(d):
            acc += (dc * harm[r, q, 0, jv, j] + ds * harm[r, q, 1, jv, j]) * xs[j]
            acc += (c * harm[r, q, 0, jv, j] + s * harm[r, q, 1, jv, j]) * fs[j]
        a1 += acc
    a1 *= sg
    total = 0.0
    for _ in range(1_000_000):
        a = a0 + a1 * total
        if not a < 0.0:
            break  # the field stops pressing: the sequence ends here
        t0 = 2.0 * u / -a
        t = t0 * (1.0 + beta * t0 / 6.0 + a1 * t0 / (-3.0 * a))
        total += t
        u *= e * (1.0 + beta * t0 / 3.0 - a1 * t0 / (-3.0 * a))
        if not u > 0.0:
            break
        if t * e <= EPS * total * (1.0 - e):
            total += t * e / (1.0 - e)
            break
    return total


@njit(error_model="numpy", **STEP_KERNEL)
def chatter_accumulates(P, i, r, tau, xp, jv, sg, vplus, acc, e, xs, fs):
    """The remaining time of the chatter sequence after an impact on surface i (post-impact
    state ``xp``, speed ``vplus`` away from the stop, normal acceleration ``acc < 0``), or -1
    while its flights are still resolved: it is accumulated once ``2 v+ / (|a| (1 - e))`` is
    below ``ACC_WINDOW`` of a grid step or the next flight rises less than ``ACC_NOISE`` noise
    bands (``accumulation_time`` from the stuck state ``xs``)."""
    normals = P[3]
    dt = 2.0 * vplus / (-acc * (1.0 - e))
    if dt <= ACC_WINDOW * P[12][0] or vplus * vplus <= (
            -2.0 * acc * ACC_NOISE * noise_band(normals, P[4], i, xp)):
        for a in range(xp.shape[0]):
            xs[a] = xp[a]
        xs[jv] = 0.0
        return accumulation_time(P[7], r, P[12][1], tau, xs, axis_of(normals, i), jv, sg,
                                 vplus, e, fs)
    return -1.0


@njit(error_model="numpy", **STEP_KERNEL)
def points_back(P, i, r, rn, tau, xm, fm, fp):
    """At a crossing of surface i from region r into rn at ``xm``: whether rn's field points
    back into the surface beyond the rounding of the normal rates (``sigma n . f_rn <
    -NOISE_KAPPA eps sum_a |n_a| (|f_r,a| + |f_rn,a|)``), and ``n . f_rn`` (``fm``, ``fp``
    receive the two fields)."""
    normals = P[3]
    field_value(P[7], rn, P[12][1], tau, xm, fp)
    field_value(P[7], r, P[12][1], tau, xm, fm)
    qn = 0.0
    qs = 0.0
    for a in range(xm.shape[0]):
        qn += normals[i, a] * fp[a]
        qs += abs(normals[i, a]) * (abs(fp[a]) + abs(fm[a]))
    return P[6][rn, i] * qn < -NOISE_KAPPA * EPS * qs, qn


@njit(error_model="numpy", **STEP_KERNEL)
def sliding_exit(P, r, i, tau, xm, fm, fp):
    """Leave the sliding region r on surface i at ``xm`` (put on the surface): ``(region,
    rate)``, the side whose field points away (``n.f+ >= -n.f-``: the side +1) and its normal
    rate."""
    normals = P[3]
    stick_of = P[11]
    on_surface(normals, P[4], i, xm)
    field_value(P[7], stick_of[r, 2], P[12][1], tau, xm, fm)
    field_value(P[7], stick_of[r, 3], P[12][1], tau, xm, fp)
    gm = 0.0
    gp = 0.0
    for a in range(xm.shape[0]):
        gm += normals[i, a] * fm[a]
        gp += normals[i, a] * fp[a]
    if gp >= -gm:
        return stick_of[r, 3], gp
    return stick_of[r, 2], gm


@njit(cache=True, error_model="numpy")
def log_event(st, log, m, tau, kind, surface, rate, x):
    n = int(st[st_nlog(m)])
    if n < log.shape[0]:
        log[n, 0] = tau
        log[n, 1] = kind
        log[n, 2] = surface
        log[n, 3] = rate
        for a in range(x.shape[0]):
            log[n, 4 + a] = x[a]
    st[st_nlog(m)] = n + 1


# -- scratch space of one trajectory --------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def make_workspace(P, d):
    """Scratch arrays of one trajectory for ``resolve_step_ws`` and ``run_period_ws``, allocated
    once per trajectory (resolving a step allocates nothing):

    ``(w, jw, sc, dsc, phi, phin, xm, xp, fm, fp, salt, tmp, lu, rhs, sv, pa, xn, jt, pv,
    no_trace, band)``: the virtual state and its state-transition matrix, the surface
    polynomials and their derivatives (m, nc), affine maps, states and fields at an event,
    saltation and elimination scratch; ``sv`` (8, m) holds per surface the theta of its last
    turning point, its crossing candidate, ``s_i`` and ``s_i'`` at theta = 1, its offset-free
    constant term and the (start, root, method) of its turning-point search in the current
    event iteration;
    ``pa`` (2, m) the surface values and derivatives at the current theta; ``pv`` (4, m) the
    surface values and rates at the current and next grid point in ``run_period_ws``;
    ``no_trace`` an empty trace; ``band`` (m,) the armed noise bands of the current step."""
    m = P[3].shape[0]
    nc = P[0].shape[2]
    return (np.empty(d), np.empty((d, d)), np.empty((m, nc)), np.empty((m, nc)),
            np.empty((d, d + 1)), np.empty((d, d + 1)), np.empty(d), np.empty(d), np.empty(d),
            np.empty(d), np.empty((d, d)), np.empty((d, d)), np.empty((d, d)), np.empty((d, 1)),
            np.empty((8, m)), np.empty((2, m)), np.empty(d), np.empty((d, d)), np.empty((4, m)),
            np.empty((0, d)), np.empty(m))


# -- one step with events -------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def resolve_step(P, k, x, r, jac, want_stm, st, log, tau0):
    """``resolve_step_ws`` with a fresh workspace."""
    return resolve_step_ws(P, k, x, r, jac, want_stm, st, log, tau0,
                           make_workspace(P, x.shape[0]))


@njit(cache=True, error_model="numpy", inline="always")
def resolve_step_ws(P, k, x, r, jac, want_stm, st, log, tau0, W):
    """Advance ``x`` (in place) exactly over grid step ``k`` from region ``r`` through every
    turning point, crossing, impact, sticking and release (see the module docstring); ``jac`` is
    left-multiplied by the step's state-transition matrix when ``want_stm``; ``W`` is the
    trajectory's workspace (``make_workspace``).  Returns the region at the step end, or -1
    (event overflow) / -3 (an undeclared region was reached)."""
    coef = P[0]
    endmap = P[1]
    normals = P[3]
    offsets = P[4]
    lookup = P[5]
    signs = P[6]
    harm = P[7]
    resets = P[8]
    rvel = P[9]
    stick_map = P[10]
    stick_of = P[11]
    slide_map = P[16]
    h = P[12][0]
    omega = P[12][1]
    d = x.shape[0]
    m = normals.shape[0]
    nc = coef.shape[2]
    w = W[0]
    jw = W[1]
    sc = W[2]
    dsc = W[3]
    phi = W[4]
    phin = W[5]
    xm = W[6]
    xp = W[7]
    fm = W[8]
    fp = W[9]
    salt = W[10]
    tmp = W[11]
    lu = W[12]
    rhs = W[13]
    sv = W[14]
    twin = P[14]
    band = W[20]
    logging = log.shape[0] > 0
    for a in range(d):
        w[a] = x[a]
    for i in range(m):
        band[i] = 0.0
    arm_bands(normals, offsets, x, band)
    if want_stm:
        for a in range(d):
            for b in range(d):
                jw[a, b] = jac[a, b]
    ends = sv[2:5]
    pfa = W[15][0]
    pda = W[15][1]
    for i in range(m):
        sv[0, i] = -1.0  # theta of the last turning point
    surface_coefs(P[13], k, r, w, offsets, twin, P[15], sc, dsc, ends)
    tc = 0.0
    nev = 0
    while True:
        nev += 1
        if nev > MAX_EVENTS_PER_STEP:
            return -1
        best_t = 2.0
        best_kind = -1
        best_i = -1
        stuck_on = stick_of[r, 0]
        peval_all(sc, nc, tc, twin, pfa, pda)
        for i in range(m):
            sv[1, i] = 2.0
            sv[7, i] = 0.0
        for i in range(m):
            if i == stuck_on:
                continue
            sg = signs[r, i]
            fa = pfa[i]
            da = pda[i]
            fb = sv[2, i]
            db = sv[3, i]
            ya = fa
            if outside(sg, fa):
                fa = 1e-300 if sg > 0 else -1e-300
            # just after this surface's own turning point, look for the next one from slightly
            # later (the rate there has its new sign)
            ta = tc
            method = 1.0
            if tc - sv[0, i] <= 1e-12:
                ta = tc + TURNING_GAP * (1.0 - tc)
                da = peval(dsc, i, nc - 1, ta)[0]
                method = 2.0
            t_tp = -1.0
            if (da > 0.0 and db < 0.0) or (da < 0.0 and db > 0.0):
                j = twin[i]
                if j < i and sv[7, j] == method and sv[5, j] == ta:
                    t_tp = sv[6, j]
                else:
                    t_tp = proot(dsc, i, nc - 1, ta, 1.0, da, db)
                sv[5, i] = ta
                sv[6, i] = t_tp
                sv[7, i] = method
            elif da != 0.0:
                if method == 2.0:
                    ya = peval(sc, i, nc, ta)[0]
                tv = hermite_vertex(ya, da, fb, db, 1.0 - ta)
                if tv > 0.0:
                    tv = ta + (1.0 - ta) * tv
                    dv = peval(dsc, i, nc - 1, tv)[0]
                    if (dv < 0.0) != (da < 0.0):
                        t_tp = proot(dsc, i, nc - 1, ta, tv, da, dv)
            if t_tp >= 0.0:
                ftp = peval(sc, i, nc, t_tp)[0]
                if beyond(sg, ftp, band[i]):
                    tcr = proot(sc, i, nc, tc, t_tp, fa, ftp)
                    sv[1, i] = tcr
                    if tcr < best_t:
                        best_t = tcr
                        best_kind = EV_CROSSING
                        best_i = i
                elif t_tp < best_t:
                    best_t = t_tp
                    best_kind = EV_TURNING
                    best_i = i
            elif beyond(sg, fb, band[i]):
                tcr = proot(sc, i, nc, tc, 1.0, fa, fb)
                sv[1, i] = tcr
                if tcr < best_t:
                    best_t = tcr
                    best_kind = EV_CROSSING
                    best_i = i
        if stuck_on >= 0:
            t_rel = release_time(P, k, r, w, tau0, tc, min(best_t, 1.0), xm, fm, fp)
            if t_rel >= 0.0 and t_rel <= best_t:
                best_t = t_rel
                best_kind = EV_RELEASE
                best_i = stuck_on
        if best_kind < 0:
            break
        t = best_t
        tau = tau0 + t * h
        room = logging and int(st[st_nlog(m)]) < log.shape[0]
        if best_kind == EV_TURNING:
            if room:  # the state is needed for the log only
                affine_at(coef, k, r, t, phi)
                apply_affine(phi, w, xm)
            # the turning point is one of every surface parallel to this one (e.g. y1 = +-b)
            for j in range(m):
                if j != best_i and (j == stuck_on or not parallel(normals, best_i, j)):
                    continue
                f = peval(sc, j, nc, t)[0]
                if abs(f) < abs(st[st_graze(m, j)]):
                    st[st_graze(m, j)] = f
                if f < st[st_smin(m, j)]:
                    st[st_smin(m, j)] = f
                if f > st[st_smax(m, j)]:
                    st[st_smax(m, j)] = f
                log_event(st, log, m, tau, EV_TURNING, j, 0.0, xm)
                sv[0, j] = t
            tc = t
            continue
        # a crossing, impact or release: the state at t and the new region
        affine_at(coef, k, r, t, phi)
        apply_affine(phi, w, xm)
        for a in range(d):
            xp[a] = xm[a]
        for a in range(d):
            for b in range(d):
                salt[a, b] = 1.0 if a == b else 0.0
        i = best_i
        base = stick_of[r, 2] if stuck_on >= 0 else r
        sticks = False
        if best_kind == EV_RELEASE and stick_of[r, 1] == 2:
            # exit from sliding to the side whose field points away from the surface
            rn, rate = sliding_exit(P, r, i, tau, xm, fm, fp)
            for a in range(d):
                xp[a] = xm[a]
            log_event(st, log, m, tau, EV_SLIDE_EXIT, i, rate, xm)
        elif best_kind == EV_RELEASE:
            # the stuck state lies on the stop with zero normal velocity, exactly
            xm[axis_of(normals, i)] = offsets[i]
            xm[rvel[i]] = 0.0
            for a in range(d):
                xp[a] = xm[a]
            rn = base
            log_event(st, log, m, tau, EV_RELEASE, i, 0.0, xm)
        else:
            sg = signs[r, i]
            col = 0 if sg < 0 else 1
            if want_stm:
                field_value(harm, r, omega, tau, xm, fm)
            st[st_cross(i, -sg)] += 1.0
            e = resets[i, col]
            if e >= 0.0:
                jv = rvel[i]
                # the impact state lies on the stop exactly (an impact surface is x[p] = c)
                xm[axis_of(normals, i)] = offsets[i]
                xp[axis_of(normals, i)] = offsets[i]
                xp[jv] = -e * xm[jv]
                salt[jv, jv] = -e
                rn = r
                log_event(st, log, m, tau, EV_IMPACT, i, xm[jv], xm)
                # the run of impacts on this stop (a chatter sequence if it ends in sticking)
                if st[st_run(m)] == i:
                    st[st_run(m) + 1] += 1.0
                else:
                    st[st_run(m)] = i
                    st[st_run(m) + 1] = 1.0
                if stick_map[i, col, base] >= 0:
                    field_value(harm, r, omega, tau, xp, fp)
                    acc = sg * fp[jv]
                    vplus = sg * xp[jv]
                    stick_now = acc < 0.0 and (e == 0.0 or vplus <= 0.0)
                    t_acc = 0.0
                    if acc < 0.0 and not stick_now and e < 1.0:
                        # accumulating impacts: resolved while the flights are, then summed
                        # scratch: xn (free inside a resolved step) and fp (recomputed below)
                        t_acc = chatter_accumulates(P, i, r, tau, xp, jv, sg, vplus, acc, e,
                                                    W[16], fp)
                        if t_acc >= 0.0:
                            stick_now = True
                            st[st_chatter(m)] += 1.0
                            log_event(st, log, m, tau, EV_CHATTER, i, xp[jv], xp)
                        else:
                            t_acc = 0.0
                    if stick_now:
                        xp[jv] = 0.0
                        salt[jv, jv] = 0.0
                        rn = stick_map[i, col, base]
                        sticks = True
                        st[st_stick(m)] += 1.0
                        st[st_chrun(m, i, -sg)] += st[st_run(m) + 1]
                        st[st_chseq(m, i)] += 1.0
                        st[st_run(m)] = -1.0
                        st[st_run(m) + 1] = 0.0
                        log_event(st, log, m, tau + t_acc, EV_STICK, i, 0.0, xp)
            else:
                rn = lookup[flipped_code(signs, r, i)]
                if rn < 0:
                    # simultaneous crossings (coincident surfaces, e.g. b = 0): take first the
                    # one that leads into a declared region
                    for j in range(m):
                        if j != i and abs(sv[1, j] - t) <= 1e-12 and resets[j, 0] < 0.0 \
                                and resets[j, 1] < 0.0 and lookup[flipped_code(signs, r, j)] >= 0:
                            i = j
                            sg = signs[r, i]
                            st[st_cross(best_i, -signs[r, best_i])] -= 1.0
                            st[st_cross(i, -sg)] += 1.0
                            rn = lookup[flipped_code(signs, r, i)]
                            break
                if rn >= 0 and stuck_on >= 0:
                    if stick_of[r, 1] == 2:
                        rn = slide_map[stuck_on, rn]
                        if rn < 0:
                            for a in range(d):
                                x[a] = xm[a]
                            return -4
                    else:
                        rn = stick_map[stuck_on, stick_of[r, 1], rn]
                if rn < 0:
                    for a in range(d):
                        x[a] = xm[a]
                    return -3
                st[st_run(m)] = -1.0  # a crossing ends any run of impacts
                st[st_run(m) + 1] = 0.0
                rs = slide_map[i, rn] if stuck_on < 0 else -1
                slides = False
                qn = 0.0
                if rs != -1:
                    # the new side's field pointing back into the surface: Filippov sliding
                    slides, qn = points_back(P, i, r, rn, tau, xm, fm, fp)
                    if slides and rs < 0:
                        for a in range(d):
                            x[a] = xm[a]
                        return -4
                if slides:
                    sticks = True  # the saltation is the region's projection (below)
                    st[st_cross(i, -sg)] -= 1.0  # an entry into sliding is not a crossing
                    on_surface(normals, offsets, i, xm)
                    for a in range(d):
                        xp[a] = xm[a]
                    rn = rs
                    st[st_slide(m)] += 1.0
                    log_event(st, log, m, tau, EV_SLIDE, i, qn, xm)
                else:
                    rate = peval(sc, i, nc, t)[1] / h if room else 0.0
                    log_event(st, log, m, tau, EV_CROSSING, i, rate, xm)
            if want_stm and sticks and stick_of[rn, 1] == 2:
                sp = P[17]
                q = rn - (stick_of.shape[0] - sp.shape[0])
                for a in range(d):
                    for b in range(d):
                        salt[a, b] = sp[q, a, b]
            elif want_stm and sticks:
                # S = R + (f_s - R f-) n^T / (n . f-) with R = I - e_v e_v^T, in closed form:
                # n = e_p, and f_s - R f- is -v- (row p), 0 (row v) and -A[o, v] v- (rows o)
                p = axis_of(normals, i)
                field_column(harm, r, omega, tau, jv, fp)
                for a in range(d):
                    if a == p:
                        salt[a, p] -= 1.0
                    elif a != jv:
                        salt[a, p] -= fp[a]
            elif want_stm:
                # S = R + (f+ - R f-) n^T / (n . f-)
                field_value(harm, rn, omega, tau, xp, fp)
                rate = 0.0
                for a in range(d):
                    rate += normals[i, a] * fm[a]
                if rate != 0.0:  # exactly tangent (rate 0): the saltation is unbounded
                    for a in range(d):
                        rf = salt[a, a] * fm[a]
                        for b in range(d):
                            salt[a, b] += (fp[a] - rf) * normals[i, b] / rate
        # the range of every surface function includes the event state: it lies on surface i
        # (s_i = 0 exactly: the extremum of a stop's distance at an impact, the start and end
        # of a sticking phase), and a reset changes the normal velocity xp[jv] only
        jv = rvel[i]
        for j in range(m):
            s = 0.0 if j == i else surface_value(normals, offsets, j, xm)
            if s < st[st_smin(m, j)]:
                st[st_smin(m, j)] = s
            if s > st[st_smax(m, j)]:
                st[st_smax(m, j)] = s
            if jv >= 0 and xp[jv] != xm[jv] and normals[j, jv] != 0.0:
                s = surface_value(normals, offsets, j, xp)
                if s < st[st_smin(m, j)]:
                    st[st_smin(m, j)] = s
                if s > st[st_smax(m, j)]:
                    st[st_smax(m, j)] = s
        affine_at(coef, k, rn, t, phin)
        if want_stm:
            # jw' = Phi_rn(t)^-1 S Phi_r(t) jw
            for a in range(d):
                for b in range(d):
                    acc = 0.0
                    for c in range(d):
                        acc += phi[a, c] * jw[c, b]
                    tmp[a, b] = acc
            for a in range(d):
                for b in range(d):
                    acc = 0.0
                    for c in range(d):
                        acc += salt[a, c] * tmp[c, b]
                    jw[a, b] = acc
            for a in range(d):
                for b in range(d):
                    lu[a, b] = phin[a, b]
            solve_in_place(lu, jw)
        for a in range(d):
            rhs[a, 0] = xp[a] - phin[a, d]
        for a in range(d):
            for b in range(d):
                lu[a, b] = phin[a, b]
        solve_in_place(lu, rhs)
        for a in range(d):
            w[a] = rhs[a, 0]
        q = stick_of[rn, 0]
        if q >= 0 and stick_of[rn, 1] < 2:
            # a sticking region's propagator keeps the stop's position and normal velocity:
            # its virtual state carries them exactly
            w[axis_of(normals, q)] = offsets[q]
            w[rvel[q]] = 0.0
        elif q >= 0:
            # sliding on a coordinate surface keeps that coordinate
            on_surface(normals, offsets, q, w)
        # the state lies on surface i (and maybe others) within rounding: a crossing right after
        # must exceed the noise band
        arm_bands(normals, offsets, xp, band)
        band[i] = max(band[i], noise_band(normals, offsets, i, xp))
        r = rn
        tc = t
        surface_coefs(P[13], k, r, w, offsets, twin, P[15], sc, dsc, ends)
    # end of the step
    for a in range(d):
        acc = endmap[k, r, a, d]
        for b in range(d):
            acc += endmap[k, r, a, b] * w[b]
        x[a] = acc
    if want_stm:
        for a in range(d):
            for b in range(d):
                acc = 0.0
                for c in range(d):
                    acc += endmap[k, r, a, c] * jw[c, b]
                jac[a, b] = acc
    for i in range(m):
        s = surface_value(normals, offsets, i, x)
        if s < st[st_smin(m, i)]:
            st[st_smin(m, i)] = s
        if s > st[st_smax(m, i)]:
            st[st_smax(m, i)] = s
    return r


@njit(cache=True, error_model="numpy", inline="always")
def class_coefs(stab, k, r, w, offsets, first, unique, u, sc, dsc, ends):
    """The rows of ``surface_coefs`` for the surfaces whose normal is the distinct normal ``u``.
    A surface whose normal equals that of an earlier one (``first``) copies its coefficients and
    differs only in the offset; their values at theta = 1 share every Horner step (those of
    ``peval``) but the last addition, that of their constant term."""
    nc = stab.shape[4]
    d = w.shape[0]
    m = offsets.shape[0]
    i0 = -1
    for i in range(m):
        if unique[i] != u:
            continue
        j0 = first[i]
        if j0 < i:
            for n in range(1, nc):
                sc[i, n] = sc[j0, n]
            for n in range(nc - 1):
                dsc[i, n] = dsc[j0, n]
            ends[2, i] = ends[2, j0]
            sc[i, 0] = ends[2, i] - offsets[i]
            continue
        # sc[i, n] = stab[.., d, n] + sum_j stab[.., j, n] w[j], the sum in the order of j,
        # swept over n contiguously
        i0 = i
        su = stab[k, r, u]
        sci = sc[i]
        for n in range(nc):
            sci[n] = su[d, n]
        for j in range(d):
            wj = w[j]
            sj = su[j]
            for n in range(nc):
                sci[n] += sj[n] * wj
        ends[2, i] = sc[i, 0]
        sc[i, 0] -= offsets[i]
        for n in range(nc - 1):
            dsc[i, n] = sc[i, n + 1] * (n + 1)
    v = 0.0
    dv = 0.0
    for j in range(nc - 1, 0, -1):
        dv = dv + v
        v = v + sc[i0, j]
    dv = dv + v
    for i in range(i0, m):
        if unique[i] == u:
            ends[0, i] = v + sc[i, 0]
            ends[1, i] = dv


@njit(error_model="numpy", **STEP_KERNEL)
def turning_step(P, k, x, r, u, st, W):
    """A step that stays in its free region ``r`` and where only the surfaces of the distinct
    normal ``u`` turn (their rate changes sign, no crossing at the step end, every other surface
    passes the checks of an affine step): the turning point is located and recorded exactly as
    ``resolve_step_ws`` does (the same polynomials, root and statistics), and True is returned.
    False (nothing recorded) whenever ``resolve_step_ws`` would find anything else on the step
    for these surfaces: no single sign change of the rate polynomial, the turning point beyond a
    surface, a second turning point or a crossing after it, a parallel surface of another
    normal; the caller then resolves the step."""
    normals = P[3]
    offsets = P[4]
    signs = P[6]
    first = P[14]
    unique = P[15]
    nc = P[0].shape[2]
    d = x.shape[0]
    m = normals.shape[0]
    w = W[0]
    sc = W[2]
    dsc = W[3]
    sv = W[14]
    ends = sv[2:5]
    i0 = -1
    for i in range(m):
        if unique[i] == u:
            if i0 < 0:
                i0 = i
        elif i0 >= 0 and parallel(normals, i0, i):
            return False
    for i in range(i0):
        if parallel(normals, i0, i):
            return False
    for a in range(d):
        w[a] = x[a]
    class_coefs(P[13], k, r, w, offsets, first, unique, u, sc, dsc, ends)
    # from theta = 0: the rate polynomial changes sign once between the step's ends
    da = sc[i0, 1]
    db = ends[1, i0]
    if not ((da > 0.0 and db < 0.0) or (da < 0.0 and db > 0.0)):
        return False
    t = proot(dsc, i0, nc - 1, 0.0, 1.0, da, db)
    for i in range(i0, m):
        if unique[i] == u and outside(signs[r, i], peval(sc, i, nc, t)[0]):
            return False
    # after the turning point (from TURNING_GAP later): no other turning point, no crossing
    ta = t + TURNING_GAP * (1.0 - t)
    da = peval(dsc, i0, nc - 1, ta)[0]
    if (da > 0.0 and db < 0.0) or (da < 0.0 and db > 0.0):
        return False
    for i in range(i0, m):
        if unique[i] != u:
            continue
        fb = ends[0, i]
        if outside(signs[r, i], fb):
            return False
        if da != 0.0:
            ya = peval(sc, i, nc, ta)[0]
            if hermite_vertex(ya, da, fb, db, 1.0 - ta) > 0.0:
                return False
    # the turning point's statistics, as resolve_step_ws records them
    for j in range(i0, m):
        if unique[j] != u:
            continue
        f = peval(sc, j, nc, t)[0]
        if abs(f) < abs(st[st_graze(m, j)]):
            st[st_graze(m, j)] = f
        if f < st[st_smin(m, j)]:
            st[st_smin(m, j)] = f
        if f > st[st_smax(m, j)]:
            st[st_smax(m, j)] = f
        st[st_nlog(m)] += 1.0  # the event count of a log without room
    return True


# -- one period -----------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def reset_stats(P, st, x):
    """Start a statistics window at state ``x``."""
    normals = P[3]
    m = normals.shape[0]
    st[:] = 0.0
    st[st_run(m)] = -1.0
    for i in range(m):
        s = surface_value(normals, P[4], i, x)
        st[st_smin(m, i)] = s
        st[st_smax(m, i)] = s
        st[st_graze(m, i)] = NO_TURNING_POINT


@njit(cache=True, error_model="numpy")
def run_period(P, x, r, jac, want_stm, st, log, tau0, bound, trace):
    """``run_period_ws`` with a fresh workspace."""
    return run_period_ws(P, x, r, jac, want_stm, st, log, tau0, bound, trace,
                         make_workspace(P, x.shape[0]))


@njit(error_model="numpy", **STEP_KERNEL)
def run_period_ws(P, x, r, jac, want_stm, st, log, tau0, bound, trace, W):
    """Advance ``x`` (in place) over one period from region ``r``; returns the end region or -1
    with the status in the statistics (divergence beyond ``bound``, event overflow, an
    undeclared region).  When ``trace`` has n_steps rows the state after each step goes there.
    ``W`` is the trajectory's workspace (``make_workspace``)."""
    endmap = P[1]
    rates = P[2]
    normals = P[3]
    offsets = P[4]
    signs = P[6]
    stick_of = P[11]
    h = P[12][0]
    twin = P[14]
    unique_of = P[15]
    n_steps = endmap.shape[0]
    d = x.shape[0]
    m = normals.shape[0]
    tracing = trace.shape[0] == n_steps
    # a step where only the surfaces of one normal turn is handled by turning_step when no
    # event log is kept (with a log, resolve_step_ws records the turning point's state)
    quick_turning = log.shape[0] == 0
    xn = W[16]
    jt = W[17]
    pv = W[18]
    s0 = pv[0]
    v0 = pv[1]
    s1 = pv[2]
    v1 = pv[3]
    for i in range(m):
        s0[i] = surface_value(normals, offsets, i, x)
        acc = rates[0, r, i, d]
        for j in range(d):
            acc += rates[0, r, i, j] * x[j]
        v0[i] = acc
    for k in range(n_steps):
        ok = stick_of[r, 0] < 0
        turning = -1  # the distinct normal whose surfaces turn on the step (only their rates)
        if ok:
            for a in range(d):
                acc = endmap[k, r, a, d]
                for b in range(d):
                    acc += endmap[k, r, a, b] * x[b]
                xn[a] = acc
            for i in range(m):
                sn = surface_value(normals, offsets, i, xn)
                j0 = twin[i]
                if j0 < i:  # same normal as surface j0: the same rate row, the same rate
                    vn = v1[j0]
                else:
                    vn = rates[k + 1, r, i, d]
                    for j in range(d):
                        vn += rates[k + 1, r, i, j] * xn[j]
                if outside(signs[r, i], sn):
                    ok = False
                    break
                if (v0[i] > 0.0) != (vn > 0.0):
                    if unique_of[i] != turning and (turning >= 0 or not quick_turning):
                        ok = False
                        break
                    turning = unique_of[i]
                elif hermite_vertex(s0[i], v0[i], sn, vn, h) > 0.0:
                    ok = False
                    break
                s1[i] = sn
                v1[i] = vn
            if ok and turning >= 0:
                ok = turning_step(P, k, x, r, turning, st, W)
        if ok:
            if want_stm:
                for a in range(d):
                    for b in range(d):
                        acc = 0.0
                        for c in range(d):
                            acc += endmap[k, r, a, c] * jac[c, b]
                        jt[a, b] = acc
                for a in range(d):
                    for b in range(d):
                        jac[a, b] = jt[a, b]
            for a in range(d):
                x[a] = xn[a]
            for i in range(m):
                s0[i] = s1[i]
                v0[i] = v1[i]
                if s1[i] < st[st_smin(m, i)]:
                    st[st_smin(m, i)] = s1[i]
                elif s1[i] > st[st_smax(m, i)]:
                    st[st_smax(m, i)] = s1[i]
        else:
            r = resolve_step_ws(P, k, x, r, jac, want_stm, st, log, tau0 + k * h, W)
            if r < 0:
                st[st_status(m)] = STATUS_EVENT_OVERFLOW if r == -1 else (
                    STATUS_FORBIDDEN if r == -3 else STATUS_SLIDING_UNSUPPORTED)
                return -1
            for i in range(m):
                s0[i] = surface_value(normals, offsets, i, x)
                acc = rates[k + 1, r, i, d]
                for j in range(d):
                    acc += rates[k + 1, r, i, j] * x[j]
                v0[i] = acc
        if tracing:
            for a in range(d):
                trace[k, a] = x[a]
        for a in range(d):
            if not abs(x[a]) <= bound:
                st[st_status(m)] = STATUS_DIVERGENT
                return -1
    return r


@njit(cache=True, error_model="numpy")
def start_region(P, x, st):
    r = region_of(P, x)
    if r < 0:
        st[st_status(P[3].shape[0])] = STATUS_FORBIDDEN
    return r


@njit(cache=True, error_model="numpy")
def orbit_map(P, y0, n_periods, want_stm, bound, log_capacity):
    """Map one state ``n_periods`` periods: ``(x_end, jac, st, log, poincare, region)``."""
    d = y0.shape[0]
    m = P[3].shape[0]
    x = y0.copy()
    jac = np.eye(d)
    st = np.empty(n_stats(m))
    reset_stats(P, st, x)
    log = np.zeros((max(log_capacity, 1), 4 + d))
    poincare = np.full((n_periods, d), np.nan)
    period = P[12][0] * P[1].shape[0]
    W = make_workspace(P, d)
    r = start_region(P, x, st)
    for j in range(n_periods):
        if r < 0:
            break
        r = run_period_ws(P, x, r, jac, want_stm, st, log, j * period, bound, W[19], W)
        if r < 0:
            break
        for a in range(d):
            poincare[j, a] = x[a]
    return x, jac, st, log[: min(int(st[st_nlog(m)]), log_capacity)], poincare, r


@njit(parallel=True, cache=True, error_model="numpy")
def strobe_batch(P, y0, n_periods, n_record, want_stm, bound):
    """Map every row of ``y0`` (n, d) ``n_periods`` periods in parallel: ``(y_end, poincare
    (n, n_record, d), monodromy (n, d, d), stats (n, n_stats))``; diverged or stopped
    trajectories keep their last state, unreached Poincaré points are NaN."""
    n = y0.shape[0]
    d = y0.shape[1]
    m = P[3].shape[0]
    ns = n_stats(m)
    y_end = np.empty((n, d))
    poincare = np.full((n, n_record, d), np.nan)
    mono = np.zeros((n, d, d))
    stats = np.empty((n, ns))
    first = n_periods - n_record
    n_chunks = (n + BATCH_CHUNK - 1) // BATCH_CHUNK
    for c in prange(n_chunks):
        # one set of arrays per chunk of trajectories (each trajectory starts them afresh)
        x = np.empty(d)
        jac = np.empty((d, d))
        st = np.empty(ns)
        log = np.empty((0, 4 + d))
        W = make_workspace(P, d)
        for t in range(c * BATCH_CHUNK, min(n, (c + 1) * BATCH_CHUNK)):
            run_batch_row(P, y0, t, n_periods, first, want_stm, bound, x, jac, st, log, W,
                          y_end, poincare, mono, stats)
    return y_end, poincare, mono, stats


@njit(error_model="numpy", **STEP_KERNEL)
def run_batch_row(P, y0, t, n_periods, first, want_stm, bound, x, jac, st, log, W, y_end,
                  poincare, mono, stats):
    """Row ``t`` of ``strobe_batch`` on the chunk's arrays ``x``, ``jac``, ``st``, ``W``."""
    d = y0.shape[1]
    ns = st.shape[0]
    for a in range(d):
        x[a] = y0[t, a]
        for b in range(d):
            jac[a, b] = 1.0 if a == b else 0.0
    reset_stats(P, st, x)
    r = start_region(P, x, st)
    for j in range(n_periods):
        if r < 0:
            break
        r = run_period_ws(P, x, r, jac, want_stm, st, log, 0.0, bound, W[19], W)
        if r < 0:
            break
        if j >= first:
            for a in range(d):
                poincare[t, j - first, a] = x[a]
    for a in range(d):
        y_end[t, a] = x[a]
        for b in range(d):
            mono[t, a, b] = jac[a, b]
    for a in range(ns):
        stats[t, a] = st[a]


@njit(cache=True, error_model="numpy")
def sample_trajectory(P, y0, n_periods, bound, log_capacity):
    """States at every grid point (n_periods * n_steps + 1, d), rows after ``n_done`` NaN."""
    d = y0.shape[0]
    m = P[3].shape[0]
    n_steps = P[1].shape[0]
    states = np.full((n_periods * n_steps + 1, d), np.nan)
    x = y0.copy()
    jac = np.eye(d)
    st = np.empty(n_stats(m))
    reset_stats(P, st, x)
    log = np.zeros((max(log_capacity, 1), 4 + d))
    for a in range(d):
        states[0, a] = x[a]
    period = P[12][0] * n_steps
    W = make_workspace(P, d)
    r = start_region(P, x, st)
    n_done = 0
    for j in range(n_periods):
        if r < 0:
            break
        trace = states[1 + j * n_steps: 1 + (j + 1) * n_steps]
        r = run_period_ws(P, x, r, jac, False, st, log, j * period, bound, trace, W)
        if r < 0:
            for i in range(n_steps):
                if np.isnan(trace[i, 0]):
                    break
                n_done += 1
            break
        n_done += n_steps
    return states, n_done, st, log[: min(int(st[st_nlog(m)]), log_capacity)]


@njit(cache=True, error_model="numpy")
def lyapunov_spectrum(P, y0, transient, periods, bound):
    """All d Lyapunov exponents (per unit tau) by QR of the exact per-period tangent maps after
    ``transient`` periods: ``(exponents, status)``."""
    d = y0.shape[0]
    m = P[3].shape[0]
    x = y0.copy()
    st = np.empty(n_stats(m))
    reset_stats(P, st, x)
    log = np.empty((0, 4 + d))
    period = P[12][0] * P[1].shape[0]
    jac = np.eye(d)
    W = make_workspace(P, d)
    r = start_region(P, x, st)
    for _ in range(transient):
        if r < 0:
            break
        r = run_period_ws(P, x, r, jac, False, st, log, 0.0, bound, W[19], W)
    sums = np.zeros(d)
    q = np.eye(d)
    for _ in range(periods):
        if r < 0:
            break
        jac = q.copy()
        r = run_period_ws(P, x, r, jac, True, st, log, 0.0, bound, W[19], W)
        if r < 0:
            break
        q, rr = np.linalg.qr(jac)
        for a in range(d):
            v = abs(rr[a, a])
            sums[a] += math.log(v) if v > 0.0 else -math.inf
            if rr[a, a] < 0.0:
                for b in range(d):
                    q[b, a] = -q[b, a]
    return sums / (periods * period), st[st_status(m)]

"""One grid step of the exact flow: the affine step's fallback ``resolve_step_ws``, which runs
the step's event loop (``events``), and ``turning_step``, the cheap path of a step where only
the surfaces of one normal turn.  See ``flow`` for the semantics and the cost model.
"""

import numpy as np
from numba import njit

from .. import STEP_KERNEL
from ..stepper import hermite_vertex
from .events import (
    crossing_event,
    impact_event,
    next_event,
    record_turning,
    release_event,
    saltation,
)
from .horner import (
    affine_at,
    apply_affine,
    class_coefs,
    peval,
    proot,
    solve_in_place,
    surface_coefs,
)
from .layout import (
    EV_RELEASE,
    EV_TURNING,
    MAX_EVENTS_PER_STEP,
    P_COEF,
    P_ENDMAP,
    P_FIRST,
    P_HARM,
    P_HW,
    P_NORMALS,
    P_OFFSETS,
    P_RESETS,
    P_RVEL,
    P_SIGNS,
    P_STAB,
    P_STICK_OF,
    P_UNIQUE,
    SV_TURNED,
    TURNING_GAP,
    W_BAND,
    W_DSC,
    W_FM,
    W_JW,
    W_LU,
    W_PHI,
    W_PHIN,
    W_RHS,
    W_SALT,
    W_SC,
    W_SV,
    W_TMP,
    W_W,
    W_XM,
    W_XP,
    st_cross,
    st_nlog,
)
from .surfaces import (
    arm_bands,
    axis_of,
    field_value,
    noise_band,
    note_range,
    note_turning,
    on_surface,
    outside,
    parallel,
    surface_value,
)


# -- one step with events -------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def resolve_step(P, k, x, r, jac, want_stm, st, log, tau0):
    """``resolve_step_ws`` with a fresh workspace."""
    return resolve_step_ws(P, k, x, r, jac, want_stm, st, log, tau0,
                           make_workspace(P, x.shape[0]))


@njit(cache=True, error_model="numpy", inline="always")
def resolve_step_ws(P, k, x, r, jac, want_stm, st, log, tau0, W):
    """Advance ``x`` (in place) exactly over grid step ``k`` from region ``r`` through every
    turning point, crossing, impact, sticking and release (see ``flow``); ``jac`` is
    left-multiplied by the step's state-transition matrix when ``want_stm``; ``W`` is the
    trajectory's workspace (``make_workspace``).  Returns the region at the step end, or -1
    (event overflow) / -3 (an undeclared region was reached) / -4 (unsupported sliding)."""
    m = P[P_NORMALS].shape[0]
    h = P[P_HW][0]
    logging = log.shape[0] > 0
    begin_step(P, k, x, r, jac, want_stm, W)
    tc = 0.0
    nev = 0
    while True:
        nev += 1
        if nev > MAX_EVENTS_PER_STEP:
            return -1
        t, kind, i = next_event(P, k, r, tc, tau0, W)
        if kind < 0:
            break
        tau = tau0 + t * h
        room = logging and int(st[st_nlog(m)]) < log.shape[0]
        if kind == EV_TURNING:
            record_turning(P, k, r, t, tau, i, st, log, room, W)
            tc = t
            continue
        rn, i = take_event(P, k, r, t, tau, kind, i, want_stm, room, st, log, W)
        if rn < 0:
            xm = W[W_XM]
            for a in range(x.shape[0]):
                x[a] = xm[a]
            return rn
        event_ranges(P, i, st, W)
        restart(P, k, rn, t, i, want_stm, W)
        r = rn
        tc = t
    end_step(P, k, x, r, jac, want_stm, st, W)
    return r


@njit(cache=True, error_model="numpy", inline="always")
def begin_step(P, k, x, r, jac, want_stm, W):
    """The virtual state ``w = x``, its tangent ``jw = jac``, the noise bands of the surfaces
    ``x`` lies on, no turning point yet, and the surface polynomials of region ``r``."""
    normals = P[P_NORMALS]
    offsets = P[P_OFFSETS]
    w = W[W_W]
    jw = W[W_JW]
    sv = W[W_SV]
    band = W[W_BAND]
    d = x.shape[0]
    m = normals.shape[0]
    for a in range(d):
        w[a] = x[a]
    for i in range(m):
        band[i] = 0.0
    arm_bands(normals, offsets, x, band)
    if want_stm:
        for a in range(d):
            for b in range(d):
                jw[a, b] = jac[a, b]
    for i in range(m):
        sv[SV_TURNED, i] = -1.0  # theta of the last turning point
    surface_coefs(P[P_STAB], k, r, w, offsets, P[P_FIRST], P[P_UNIQUE], W[W_SC], W[W_DSC],
                  sv[2:5])


@njit(cache=True, error_model="numpy", inline="always")
def take_event(P, k, r, t, tau, kind, i, want_stm, room, st, log, W):
    """Apply the crossing, impact or release at ``t`` on surface i: the state before (``xm``) and
    after (``xp``) it, the saltation matrix ``salt`` when ``want_stm``, and the new region.
    Returns ``(region, surface)``, the region negative when the trajectory stops there."""
    stick_of = P[P_STICK_OF]
    xm = W[W_XM]
    xp = W[W_XP]
    salt = W[W_SALT]
    d = xm.shape[0]
    affine_at(P[P_COEF], k, r, t, W[W_PHI])
    apply_affine(W[W_PHI], W[W_W], xm)
    for a in range(d):
        xp[a] = xm[a]
    for a in range(d):
        for b in range(d):
            salt[a, b] = 1.0 if a == b else 0.0
    stuck_on = stick_of[r, 0]
    base = stick_of[r, 2] if stuck_on >= 0 else r
    if kind == EV_RELEASE:
        return release_event(P, r, i, tau, st, log, W), i
    sg = P[P_SIGNS][r, i]
    col = 0 if sg < 0 else 1
    if want_stm:
        field_value(P[P_HARM], r, P[P_HW][1], tau, xm, W[W_FM])
    st[st_cross(i, -sg)] += 1.0
    e = P[P_RESETS][i, col]
    if e >= 0.0:
        rn, sticks = impact_event(P, r, i, base, sg, col, e, tau, st, log, W)
    else:
        rn, i, sticks = crossing_event(P, r, i, t, tau, stuck_on, room, st, log, W)
        if rn < 0:
            return rn, i
    if want_stm:
        saltation(P, r, rn, i, tau, sticks, W)
    return rn, i


@njit(cache=True, error_model="numpy", inline="always")
def event_ranges(P, i, st, W):
    """The range of every surface function includes the event state: it lies on surface i
    (``s_i = 0`` exactly: the extremum of a stop's distance at an impact, the start and end of a
    sticking phase), and a reset changes the normal velocity ``xp[jv]`` only."""
    normals = P[P_NORMALS]
    offsets = P[P_OFFSETS]
    xm = W[W_XM]
    xp = W[W_XP]
    m = normals.shape[0]
    jv = P[P_RVEL][i]
    for j in range(m):
        note_range(st, m, j, 0.0 if j == i else surface_value(normals, offsets, j, xm))
        if jv >= 0 and xp[jv] != xm[jv] and normals[j, jv] != 0.0:
            note_range(st, m, j, surface_value(normals, offsets, j, xp))


@njit(cache=True, error_model="numpy", inline="always")
def restart(P, k, rn, t, i, want_stm, W):
    """Continue the step at ``t`` in region ``rn`` from the state ``xp`` after the event on
    surface i: the virtual state ``w = Phi_rn(t)^-1 (xp - c_rn(t))``, its tangent
    ``jw' = Phi_rn(t)^-1 S Phi_r(t) jw``, the noise bands of the surfaces ``xp`` lies on and the
    surface polynomials of ``rn``."""
    normals = P[P_NORMALS]
    offsets = P[P_OFFSETS]
    rvel = P[P_RVEL]
    stick_of = P[P_STICK_OF]
    w = W[W_W]
    jw = W[W_JW]
    phi = W[W_PHI]
    phin = W[W_PHIN]
    tmp = W[W_TMP]
    lu = W[W_LU]
    rhs = W[W_RHS]
    salt = W[W_SALT]
    xp = W[W_XP]
    band = W[W_BAND]
    d = w.shape[0]
    affine_at(P[P_COEF], k, rn, t, phin)
    if want_stm:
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
    surface_coefs(P[P_STAB], k, rn, w, offsets, P[P_FIRST], P[P_UNIQUE], W[W_SC], W[W_DSC],
                  W[W_SV][2:5])


@njit(cache=True, error_model="numpy", inline="always")
def end_step(P, k, x, r, jac, want_stm, st, W):
    """The step end in region ``r``: ``x = endmap w``, ``jac = endmap jw`` and the ranges."""
    endmap = P[P_ENDMAP]
    normals = P[P_NORMALS]
    offsets = P[P_OFFSETS]
    w = W[W_W]
    jw = W[W_JW]
    d = x.shape[0]
    m = normals.shape[0]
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
        note_range(st, m, i, surface_value(normals, offsets, i, x))


# -- scratch space and the turning step -----------------------------------------------------------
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
    m = P[P_NORMALS].shape[0]
    nc = P[P_COEF].shape[2]
    return (np.empty(d), np.empty((d, d)), np.empty((m, nc)), np.empty((m, nc)),
            np.empty((d, d + 1)), np.empty((d, d + 1)), np.empty(d), np.empty(d), np.empty(d),
            np.empty(d), np.empty((d, d)), np.empty((d, d)), np.empty((d, d)), np.empty((d, 1)),
            np.empty((8, m)), np.empty((2, m)), np.empty(d), np.empty((d, d)), np.empty((4, m)),
            np.empty((0, d)), np.empty(m))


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
    normals = P[P_NORMALS]
    offsets = P[P_OFFSETS]
    signs = P[P_SIGNS]
    first = P[P_FIRST]
    unique = P[P_UNIQUE]
    nc = P[P_COEF].shape[2]
    d = x.shape[0]
    m = normals.shape[0]
    w = W[W_W]
    sc = W[W_SC]
    dsc = W[W_DSC]
    sv = W[W_SV]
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
    class_coefs(P[P_STAB], k, r, w, offsets, first, unique, u, sc, dsc, ends)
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
        note_turning(st, m, j, f)
        st[st_nlog(m)] += 1.0  # the event count of a log without room
    return True


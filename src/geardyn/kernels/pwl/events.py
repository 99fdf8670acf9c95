"""The events inside one grid step: the earliest turning point, crossing or release after the
current theta, and what each does to the state, the region, the statistics and the saltation
matrix (impacts, the start of sticking after a chatter sequence, crossings, entries into and
exits from sliding, releases); see ``flow`` for the semantics.  ``step.resolve_step_ws`` runs
them in its event loop; they are inlined into it.
"""

from numba import njit

from ..stepper import hermite_vertex
from .contact import chatter_accumulates, points_back, release_time, sliding_exit
from .horner import affine_at, apply_affine, peval, peval_all, proot
from .layout import (
    EV_CHATTER,
    EV_CROSSING,
    EV_IMPACT,
    EV_RELEASE,
    EV_SLIDE,
    EV_SLIDE_EXIT,
    EV_STICK,
    EV_TURNING,
    P_COEF,
    P_FIRST,
    P_HARM,
    P_HW,
    P_LOOKUP,
    P_NORMALS,
    P_OFFSETS,
    P_RESETS,
    P_RVEL,
    P_SIGNS,
    P_SLIDE_MAP,
    P_SLIDE_PROJ,
    P_STICK_MAP,
    P_STICK_OF,
    SV_CANDIDATE,
    SV_END,
    SV_END_RATE,
    SV_TP_METHOD,
    SV_TP_ROOT,
    SV_TP_START,
    SV_TURNED,
    TURNING_GAP,
    W_BAND,
    W_DSC,
    W_FM,
    W_FP,
    W_PA,
    W_PHI,
    W_SALT,
    W_SC,
    W_SV,
    W_W,
    W_XM,
    W_XN,
    W_XP,
    st_chatter,
    st_chrun,
    st_chseq,
    st_cross,
    st_run,
    st_slide,
    st_stick,
)
from .surfaces import (
    axis_of,
    beyond,
    field_column,
    field_value,
    flipped_code,
    log_event,
    note_turning,
    on_surface,
    outside,
    parallel,
)


# -- the next event ------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def surface_event(i, sg, tc, band_i, sc, dsc, nc, sv, fa, da, twin):
    """The first event of surface i (side ``sg`` of the region) after ``tc``: ``(theta, kind)``,
    a turning point of ``s_i`` inside the region (``EV_TURNING``), the crossing before it or
    before the step end (``EV_CROSSING``, also stored as the surface's candidate), or (2, -1).
    ``fa``, ``da``: ``s_i`` and ``s_i'`` at ``tc``."""
    fb = sv[SV_END, i]
    db = sv[SV_END_RATE, i]
    ya = fa
    if outside(sg, fa):
        fa = 1e-300 if sg > 0 else -1e-300
    # just after this surface's own turning point, look for the next one from slightly
    # later (the rate there has its new sign)
    ta = tc
    method = 1.0
    if tc - sv[SV_TURNED, i] <= 1e-12:
        ta = tc + TURNING_GAP * (1.0 - tc)
        da = peval(dsc, i, nc - 1, ta)[0]
        method = 2.0
    t_tp = -1.0
    if (da > 0.0 and db < 0.0) or (da < 0.0 and db > 0.0):
        j = twin[i]
        if j < i and sv[SV_TP_METHOD, j] == method and sv[SV_TP_START, j] == ta:
            t_tp = sv[SV_TP_ROOT, j]
        else:
            t_tp = proot(dsc, i, nc - 1, ta, 1.0, da, db)
        sv[SV_TP_START, i] = ta
        sv[SV_TP_ROOT, i] = t_tp
        sv[SV_TP_METHOD, i] = method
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
        if beyond(sg, ftp, band_i):
            tcr = proot(sc, i, nc, tc, t_tp, fa, ftp)
            sv[SV_CANDIDATE, i] = tcr
            return tcr, EV_CROSSING
        return t_tp, EV_TURNING
    if beyond(sg, fb, band_i):
        tcr = proot(sc, i, nc, tc, 1.0, fa, fb)
        sv[SV_CANDIDATE, i] = tcr
        return tcr, EV_CROSSING
    return 2.0, -1


@njit(cache=True, error_model="numpy", inline="always")
def next_event(P, k, r, tc, tau0, W):
    """The earliest event of step ``k`` after ``tc`` in region ``r``: ``(theta, kind, surface)``,
    kind -1 when none is left; a constrained region's release competes with the surfaces."""
    stick_of = P[P_STICK_OF]
    signs = P[P_SIGNS]
    twin = P[P_FIRST]
    sc = W[W_SC]
    dsc = W[W_DSC]
    sv = W[W_SV]
    band = W[W_BAND]
    pfa = W[W_PA][0]
    pda = W[W_PA][1]
    m = sc.shape[0]
    nc = sc.shape[1]
    best_t = 2.0
    best_kind = -1
    best_i = -1
    stuck_on = stick_of[r, 0]
    peval_all(sc, nc, tc, twin, pfa, pda)
    for i in range(m):
        sv[SV_CANDIDATE, i] = 2.0
        sv[SV_TP_METHOD, i] = 0.0
    for i in range(m):
        if i == stuck_on:
            continue
        t_i, kind = surface_event(i, signs[r, i], tc, band[i], sc, dsc, nc, sv, pfa[i], pda[i],
                                  twin)
        if kind >= 0 and t_i < best_t:
            best_t = t_i
            best_kind = kind
            best_i = i
    if stuck_on >= 0:
        t_rel = release_time(P, k, r, W[W_W], tau0, tc, min(best_t, 1.0), W[W_XM], W[W_FM],
                             W[W_FP])
        if t_rel >= 0.0 and t_rel <= best_t:
            best_t = t_rel
            best_kind = EV_RELEASE
            best_i = stuck_on
    return best_t, best_kind, best_i


@njit(cache=True, error_model="numpy", inline="always")
def record_turning(P, k, r, t, tau, best_i, st, log, room, W):
    """Record the turning point at ``t`` of surface ``best_i`` and of every surface parallel to it
    (e.g. ``y1 = +-b``): the range and grazing statistics and the log (the state is computed only
    when the log has room)."""
    normals = P[P_NORMALS]
    sc = W[W_SC]
    xm = W[W_XM]
    sv = W[W_SV]
    m = sc.shape[0]
    nc = sc.shape[1]
    stuck_on = P[P_STICK_OF][r, 0]
    if room:  # the state is needed for the log only
        affine_at(P[P_COEF], k, r, t, W[W_PHI])
        apply_affine(W[W_PHI], W[W_W], xm)
    for j in range(m):
        if j != best_i and (j == stuck_on or not parallel(normals, best_i, j)):
            continue
        f = peval(sc, j, nc, t)[0]
        note_turning(st, m, j, f)
        log_event(st, log, m, tau, EV_TURNING, j, 0.0, xm)
        sv[SV_TURNED, j] = t


# -- what an event does ----------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def release_event(P, r, i, tau, st, log, W):
    """The end of the constrained phase of region ``r`` on surface i at ``xm``: sliding exits to
    the side whose field points away from the surface, sticking releases into its base region
    from the stuck state (on the stop with zero normal velocity, exactly).  Returns the region."""
    normals = P[P_NORMALS]
    stick_of = P[P_STICK_OF]
    xm = W[W_XM]
    xp = W[W_XP]
    m = normals.shape[0]
    d = xm.shape[0]
    if stick_of[r, 1] == 2:
        rn, rate = sliding_exit(P, r, i, tau, xm, W[W_FM], W[W_FP])
        for a in range(d):
            xp[a] = xm[a]
        log_event(st, log, m, tau, EV_SLIDE_EXIT, i, rate, xm)
        return rn
    xm[axis_of(normals, i)] = P[P_OFFSETS][i]
    xm[P[P_RVEL][i]] = 0.0
    for a in range(d):
        xp[a] = xm[a]
    log_event(st, log, m, tau, EV_RELEASE, i, 0.0, xm)
    return stick_of[r, 2]


@njit(cache=True, error_model="numpy", inline="always")
def impact_event(P, r, i, base, sg, col, e, tau, st, log, W):
    """An impact on the stop i (reached from side ``sg``, restitution ``e``): the post-impact state
    ``xp``, the saltation's velocity entry, the run of impacts, and the start of sticking (at
    once at zero speed, or at the accumulation point of a chatter sequence).  Returns ``(region,
    sticks)``."""
    normals = P[P_NORMALS]
    offsets = P[P_OFFSETS]
    stick_map = P[P_STICK_MAP]
    xm = W[W_XM]
    xp = W[W_XP]
    fp = W[W_FP]
    salt = W[W_SALT]
    m = normals.shape[0]
    jv = P[P_RVEL][i]
    # the impact state lies on the stop exactly (an impact surface is x[p] = c)
    xm[axis_of(normals, i)] = offsets[i]
    xp[axis_of(normals, i)] = offsets[i]
    xp[jv] = -e * xm[jv]
    salt[jv, jv] = -e
    rn = r
    sticks = False
    log_event(st, log, m, tau, EV_IMPACT, i, xm[jv], xm)
    # the run of impacts on this stop (a chatter sequence if it ends in sticking)
    if st[st_run(m)] == i:
        st[st_run(m) + 1] += 1.0
    else:
        st[st_run(m)] = i
        st[st_run(m) + 1] = 1.0
    if stick_map[i, col, base] >= 0:
        field_value(P[P_HARM], r, P[P_HW][1], tau, xp, fp)
        acc = sg * fp[jv]
        vplus = sg * xp[jv]
        stick_now = acc < 0.0 and (e == 0.0 or vplus <= 0.0)
        t_acc = 0.0
        if acc < 0.0 and not stick_now and e < 1.0:
            # accumulating impacts: resolved while the flights are, then summed
            # scratch: xn (free inside a resolved step) and fp (recomputed below)
            t_acc = chatter_accumulates(P, i, r, tau, xp, jv, sg, vplus, acc, e, W[W_XN], fp)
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
    return rn, sticks


@njit(cache=True, error_model="numpy", inline="always")
def crossing_event(P, r, i, t, tau, stuck_on, room, st, log, W):
    """A crossing of surface i at ``t`` from region ``r`` (counted before the call): the new
    region, the pick among simultaneous crossings, a constrained region's counterpart on the
    other side, and the entry into Filippov sliding.  Returns ``(region, surface, slides)``, the
    region -3 (an undeclared region) or -4 (sliding that is not supported)."""
    normals = P[P_NORMALS]
    lookup = P[P_LOOKUP]
    signs = P[P_SIGNS]
    resets = P[P_RESETS]
    stick_of = P[P_STICK_OF]
    slide_map = P[P_SLIDE_MAP]
    xm = W[W_XM]
    xp = W[W_XP]
    sv = W[W_SV]
    m = normals.shape[0]
    d = xm.shape[0]
    best_i = i
    sg = signs[r, i]
    rn = lookup[flipped_code(signs, r, i)]
    if rn < 0:
        # simultaneous crossings (coincident surfaces, e.g. b = 0): take first the
        # one that leads into a declared region
        for j in range(m):
            if j != i and abs(sv[SV_CANDIDATE, j] - t) <= 1e-12 and resets[j, 0] < 0.0 \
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
                return -4, i, False
        else:
            rn = P[P_STICK_MAP][stuck_on, stick_of[r, 1], rn]
    if rn < 0:
        return -3, i, False
    st[st_run(m)] = -1.0  # a crossing ends any run of impacts
    st[st_run(m) + 1] = 0.0
    rs = slide_map[i, rn] if stuck_on < 0 else -1
    slides = False
    qn = 0.0
    if rs != -1:
        # the new side's field pointing back into the surface: Filippov sliding
        slides, qn = points_back(P, i, r, rn, tau, xm, W[W_FM], W[W_FP])
        if slides and rs < 0:
            return -4, i, False
    if slides:
        st[st_cross(i, -sg)] -= 1.0  # an entry into sliding is not a crossing
        on_surface(normals, P[P_OFFSETS], i, xm)
        for a in range(d):
            xp[a] = xm[a]
        st[st_slide(m)] += 1.0
        log_event(st, log, m, tau, EV_SLIDE, i, qn, xm)
        return rs, i, True
    sc = W[W_SC]
    rate = peval(sc, i, sc.shape[1], t)[1] / P[P_HW][0] if room else 0.0
    log_event(st, log, m, tau, EV_CROSSING, i, rate, xm)
    return rn, i, False


@njit(cache=True, error_model="numpy", inline="always")
def saltation(P, r, rn, i, tau, sticks, W):
    """The saltation matrix ``salt`` of the event on surface i from region ``r`` into ``rn``
    (``salt`` holds the reset's matrix ``R``, ``fm`` the field before the event): a sliding
    region's projection; on entering sticking ``S = R + (f_s - R f-) n^T / (n . f-)`` with
    ``R = I - e_v e_v^T`` in closed form; otherwise ``S = R + (f+ - R f-) n^T / (n . f-)``."""
    normals = P[P_NORMALS]
    stick_of = P[P_STICK_OF]
    harm = P[P_HARM]
    omega = P[P_HW][1]
    salt = W[W_SALT]
    fm = W[W_FM]
    fp = W[W_FP]
    d = fm.shape[0]
    if sticks and stick_of[rn, 1] == 2:
        sp = P[P_SLIDE_PROJ]
        q = rn - (stick_of.shape[0] - sp.shape[0])
        for a in range(d):
            for b in range(d):
                salt[a, b] = sp[q, a, b]
    elif sticks:
        # n = e_p, and f_s - R f- is -v- (row p), 0 (row v) and -A[o, v] v- (rows o)
        jv = P[P_RVEL][i]
        p = axis_of(normals, i)
        field_column(harm, r, omega, tau, jv, fp)
        for a in range(d):
            if a == p:
                salt[a, p] -= 1.0
            elif a != jv:
                salt[a, p] -= fp[a]
    else:
        field_value(harm, rn, omega, tau, W[W_XP], fp)
        rate = 0.0
        for a in range(d):
            rate += normals[i, a] * fm[a]
        if rate != 0.0:  # exactly tangent (rate 0): the saltation is unbounded
            for a in range(d):
                rf = salt[a, a] * fm[a]
                for b in range(d):
                    salt[a, b] += (fp[a] - rf) * normals[i, b] / rate

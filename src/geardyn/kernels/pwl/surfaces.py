"""The switching surfaces ``s_i(x) = n_i . x - c_i`` and the fields ``f_r = A_r(tau) x + g_r(tau)``
at a state: region lookup, sides and noise bands, putting a state on a surface, the event log and
the surfaces' range statistics.
"""

import math

from numba import njit

from .layout import (
    EPS,
    NOISE_KAPPA,
    P_LOOKUP,
    P_NORMALS,
    P_OFFSETS,
    st_graze,
    st_nlog,
    st_smax,
    st_smin,
)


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
    normals = P[P_NORMALS]
    lookup = P[P_LOOKUP]
    code = 0
    on = 0
    for i in range(normals.shape[0]):
        s = surface_value(normals, P[P_OFFSETS], i, x)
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



@njit(cache=True, error_model="numpy")
def note_range(st, m, j, s):
    """Widen the range ``[s_min, s_max]`` of surface j's function to include the value ``s``."""
    if s < st[st_smin(m, j)]:
        st[st_smin(m, j)] = s
    if s > st[st_smax(m, j)]:
        st[st_smax(m, j)] = s


@njit(cache=True, error_model="numpy")
def note_turning(st, m, j, f):
    """A turning point of surface j's function with value ``f``: the grazing distance (the value
    nearest to the surface) and the range."""
    if abs(f) < abs(st[st_graze(m, j)]):
        st[st_graze(m, j)] = f
    note_range(st, m, j, f)

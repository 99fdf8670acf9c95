"""Polynomials in the step's local time theta: the region propagators
``[Phi_r(theta) | c_r(theta)]`` and the surface functions ``s_i(theta) = n_i . x(theta) - c_i``
of the virtual state ``x(theta) = Phi_r(theta) w + c_r(theta)``, evaluated by Horner's rule,
their roots by safeguarded Newton, and the small dense algebra of an event (``x = [Phi | c] w``,
``a X = b``).
"""

from numba import njit

from .. import STEP_KERNEL


# -- propagators ---------------------------------------------------------------------------------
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


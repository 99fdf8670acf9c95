"""Exact step propagators of the three linear regions, as Taylor polynomials in time.

Inside region ``r`` the model is the linear time-periodic system::

    x' = A_r(tau) x + g_r(tau),   x = (y1, y2)
    A_r = [[0, 1], [-s_r cb kappa(tau), -2 zeta cb]]
    g_r = [0, Wm + We Omega^2 cos(Omega tau + phi) + s_r cb kappa(tau) e_r]
    kappa(tau) = 1 + chi cos(Omega tau)

with ``s_r = 1, e_r = +b`` in contact (f = y1 - b), ``s_r = 1, e_r = -b`` in back contact
(f = y1 + b), and ``s_r = 0`` in free flight.  On the uniform grid ``tau_k = k h``,
``h = T / n_steps``, the solution starting at ``tau_k`` from any state ``w`` is::

    x(tau_k + theta h) = Phi_kr(theta) w + c_kr(theta),     theta in [0, 1]

with the fundamental matrix ``Phi_kr(0) = I`` and the particular solution ``c_kr(0) = 0``.  Both are
entire functions of ``theta``; we store their Taylor coefficients in the scaled variable theta,
computed exactly (to rounding) from the recurrence of the augmented system ``z = (x, 1)``::

    (n + 1) Z_{n+1} = h sum_{j<=n} Atilde_j Z_{n-j}

where ``Atilde_j`` are the Taylor coefficients of the augmented matrix, which are known in closed
form because ``kappa`` and the forcing are cosines.  ``coef[k, r, n]`` is the 2x3 matrix
``[Phi_n | c_n]`` (theta^n coefficient) and ``endmap[k, r] = sum_n coef[k, r, n]`` is the exact
affine step map ``x_{k+1} = Phi_k x_k + c_k`` of a step that stays in region ``r``; its 2x2 block
is also the step's state-transition matrix.
"""

import math

import numpy as np
from numba import njit

from .layout import P_B, P_CHI, P_COSB, P_OMEGA, P_PHI, P_WE, P_WM, P_ZETA


@njit(cache=True)
def build_tables(params, n_steps, degree):
    """Return ``(coef, endmap, h, tail)`` for the parameter vector ``params``.

    ``coef`` has shape (n_steps, 3, degree + 1, 2, 3), ``endmap`` (n_steps, 3, 2, 3); ``tail`` is
    the largest magnitude of the last stored coefficient relative to the largest entry of its
    step map, an upper estimate of the truncation error of the series at theta = 1.
    """
    zeta = params[P_ZETA]
    wm = params[P_WM]
    we = params[P_WE]
    chi = params[P_CHI]
    cb = params[P_COSB]
    b = params[P_B]
    om = params[P_OMEGA]
    phi = params[P_PHI]
    period = 2.0 * math.pi / om
    h = period / n_steps
    nc = degree + 1
    coef = np.zeros((n_steps, 3, nc, 2, 3))
    endmap = np.zeros((n_steps, 3, 2, 3))
    kap = np.empty(nc)  # Taylor coefficients of kappa(tau_k + theta h) in theta
    frc = np.empty(nc)  # Taylor coefficients of the external force
    a22 = -2.0 * zeta * cb * h
    tail = 0.0
    for k in range(n_steps):
        th = om * k * h
        fac = 1.0  # (Omega h)^n / n!
        for n in range(nc):
            kap[n] = chi * fac * math.cos(th + n * 0.5 * math.pi)
            frc[n] = we * om * om * fac * math.cos(th + phi + n * 0.5 * math.pi)
            fac *= om * h / (n + 1)
        kap[0] += 1.0
        frc[0] += wm
        for r in range(3):
            s = 0.0 if r == 1 else 1.0
            e = b if r == 2 else (-b if r == 0 else 0.0)
            z = coef[k, r]
            z[0, 0, 0] = 1.0
            z[0, 1, 1] = 1.0
            for n in range(nc - 1):
                inv = 1.0 / (n + 1)
                for j in range(3):
                    z[n + 1, 0, j] = h * z[n, 1, j] * inv
                    acc = a22 * z[n, 1, j]
                    if s != 0.0:
                        for i in range(n + 1):
                            acc -= h * cb * kap[i] * z[n - i, 0, j]
                    z[n + 1, 1, j] = acc * inv
                # forcing enters the third (particular-solution) column only
                g = frc[n] + s * cb * e * kap[n]
                z[n + 1, 1, 2] += h * g * inv
            big = 0.0
            for i in range(2):
                for j in range(3):
                    acc = 0.0
                    for n in range(nc - 1, -1, -1):
                        acc += z[n, i, j]
                    endmap[k, r, i, j] = acc
                    big = max(big, abs(acc))
            last = 0.0
            for i in range(2):
                for j in range(3):
                    last = max(last, abs(z[nc - 1, i, j]) + abs(z[nc - 2, i, j]))
            tail = max(tail, last / max(big, 1.0))
    return coef, endmap, h, tail

"""Baseline for bench_map: a plain fixed-step numba RK4 of the piecewise-linear model, with the
crossings of y1 = +-b located by secant iteration on the step length (no turning-point check).
Benchmark-only code: not part of the package."""

import math

import numpy as np
from numba import njit, prange


@njit(cache=True)
def _acc(tau, y1, y2, p, region):
    zeta, wm, we, chi, cb, b, om, phi = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]
    f = 0.0
    if region == 2:
        f = y1 - b
    elif region == 0:
        f = y1 + b
    return (wm + we * om * om * math.cos(om * tau + phi) - 2.0 * zeta * cb * y2
            - (1.0 + chi * math.cos(om * tau)) * cb * f)


@njit(cache=True)
def _rk4(tau, y1, y2, h, p, region):
    k1a = y2
    k1b = _acc(tau, y1, y2, p, region)
    k2a = y2 + 0.5 * h * k1b
    k2b = _acc(tau + 0.5 * h, y1 + 0.5 * h * k1a, k2a, p, region)
    k3a = y2 + 0.5 * h * k2b
    k3b = _acc(tau + 0.5 * h, y1 + 0.5 * h * k2a, k3a, p, region)
    k4a = y2 + h * k3b
    k4b = _acc(tau + h, y1 + h * k3a, k4a, p, region)
    return (y1 + h / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a),
            y2 + h / 6.0 * (k1b + 2 * k2b + 2 * k3b + k4b))


@njit(cache=True)
def _region(y1, b):
    return 2 if y1 > b else (0 if y1 < -b else 1)


@njit(parallel=True, cache=True)
def rk4_batch(p, y0, n_periods, n_steps):
    b = p[5]
    h = 2.0 * math.pi / p[6] / n_steps
    out = np.empty_like(y0)
    for i in prange(y0.shape[0]):
        y1 = y0[i, 0]
        y2 = y0[i, 1]
        r = _region(y1, b)
        for j in range(n_periods * n_steps):
            tau = j * h
            n1, n2 = _rk4(tau, y1, y2, h, p, r)
            rn = _region(n1, b)
            if rn != r:
                bnd = b if (r == 2 or (r == 1 and rn == 2)) else -b
                s0, g0 = 0.0, y1 - bnd
                s1, g1 = h, n1 - bnd
                for _ in range(30):
                    s = s1 - g1 * (s1 - s0) / (g1 - g0)
                    c1, c2 = _rk4(tau, y1, y2, s, p, r)
                    s0, g0 = s1, g1
                    s1, g1 = s, c1 - bnd
                    if abs(g1) < 1e-15:
                        break
                c1, c2 = _rk4(tau, y1, y2, s1, p, r)
                r = 1 if r != 1 else (2 if bnd > 0 else 0)
                n1, n2 = _rk4(tau + s1, bnd, c2, h - s1, p, r)
            y1 = n1
            y2 = n2
        out[i, 0] = y1
        out[i, 1] = y2
    return out

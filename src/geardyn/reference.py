"""Reference integration with ``scipy.integrate.solve_ivp`` (DOP853), for tests and off-grid use.

Segment by segment: inside a region the (smooth) vector field of that region is integrated
together with the variational equations ``Phi' = A_r(tau) Phi``.  A segment ends at the first
crossing of ``y1 = +-b``, found either by solve_ivp's terminal events (transversal crossings)
or by scanning the dense output for velocity turning points beyond the boundary (short
excursions that begin and end inside one solver step, which sign-change event detection
misses).  Crossings are located by ``scipy.optimize.brentq`` on the dense output and
integration restarts in the new region with the identity saltation matrix (the vector field is
continuous).  Independent of the Taylor propagators of the fast map.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .model import GearModel


def _region(y1: float, b: float) -> int:
    return 2 if y1 > b else (0 if y1 < -b else 1)


def _segment_rhs(model: GearModel, region: int):
    cb = model.cos_beta
    b = model.b
    s = 0.0 if region == 1 else 1.0
    e = b if region == 2 else (-b if region == 0 else 0.0)
    om = model.Omega
    a22 = -2.0 * model.zeta * cb

    def rhs(tau, z):
        kappa = 1.0 + model.chi * math.cos(om * tau)
        a21 = -s * kappa * cb
        acc = (model.Wm + model.We * om * om * math.cos(om * tau + model.phi)
               + a22 * z[1] + a21 * (z[0] - e))
        return np.array([z[1], acc, z[4], z[5], a21 * z[2] + a22 * z[4],
                         a21 * z[3] + a22 * z[5]])

    return rhs


def _first_exit(sol, region: int, b: float):
    """Earliest time in the solved segment at which y1 leaves ``region``, or None.

    Only solver steps whose end lies outside the region or across which the velocity changes
    sign are examined (on the dense output); the others cannot leave the region.
    """
    ts, y1, y2 = sol.t, sol.y[0], sol.y[1]
    regions = np.where(y1 > b, 2, np.where(y1 < -b, 0, 1))
    suspects = np.flatnonzero((y2[:-1] * y2[1:] < 0.0) | (regions[1:] != region))
    for i in suspects:
        t0, t1 = ts[i], ts[i + 1]
        tp = None
        if y2[i] * y2[i + 1] < 0.0:
            tp = brentq(lambda t: sol.sol(t)[1], t0, t1, xtol=1e-15, rtol=1e-15)
        left = t0  # latest time known to lie inside the region
        for t_end in ([tp] if tp is not None else []) + [t1]:
            y = sol.sol(t_end)[0]
            if _region(y, b) != region:
                bnd = b if (region == 2 or (region == 1 and y > b)) else -b
                return brentq(lambda t, c=bnd: sol.sol(t)[0] - c, left, t_end, xtol=1e-15,
                              rtol=1e-15), bnd
            left = t_end
    return None


def reference_map(model: GearModel, y0, periods: int = 1, *, rtol: float = 1e-12,
                  atol: float = 1e-13, max_step: float | None = None):
    """Map ``y0`` over ``periods`` periods with solve_ivp; returns ``(y_end, monodromy, events)``.

    ``events`` lists ``(tau, boundary)`` for every located crossing.  ``max_step`` defaults to
    ``T / 64``.
    """
    b = model.b
    t_end = periods * model.period
    max_step = model.period / 64 if max_step is None else max_step
    z = np.concatenate((np.asarray(y0, dtype=float), np.eye(2).ravel()))
    tau = 0.0
    region = _region(z[0], b)
    events = []
    for _ in range(100_000):
        if tau >= t_end:
            break
        sol = solve_ivp(_segment_rhs(model, region), (tau, t_end), z, method="DOP853",
                        rtol=rtol, atol=atol, max_step=max_step, dense_output=True)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        hit = _first_exit(sol, region, b)
        if hit is None:
            z = sol.y[:, -1].copy()
            tau = t_end
            break
        tau, bnd = hit
        z = sol.sol(tau).copy()
        z[0] = bnd
        if b == 0.0:
            region = 2 if z[1] > 0 else 0
        elif region == 1:
            region = 2 if bnd > 0 else 0
        else:
            region = 1
        events.append((tau, bnd))
    return z[:2], z[2:].reshape(2, 2), events

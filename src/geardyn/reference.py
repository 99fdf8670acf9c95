"""Reference integration with ``scipy.integrate.solve_ivp`` (DOP853), for tests and off-grid use.

Segment by segment: inside a region the (smooth) vector field of that region is integrated
together with the variational equations ``Phi' = A_r(tau) Phi``; the crossings of ``y1 = +-b``
are located by solve_ivp's event finder (terminal events), and integration restarts in the new
region with the identity saltation matrix (continuous vector field).  Independent of the Taylor
propagators of the fast map.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from .kernels.stepper import region_of
from .model import GearModel


def _segment_rhs(model: GearModel, region: int):
    cb = model.cos_beta
    b = model.b
    s = 0.0 if region == 1 else 1.0
    e = b if region == 2 else (-b if region == 0 else 0.0)
    om = model.Omega

    def rhs(tau, z):
        kappa = 1.0 + model.chi * math.cos(om * tau)
        y1, y2 = z[0], z[1]
        acc = (model.Wm + model.We * om * om * math.cos(om * tau + model.phi)
               - 2.0 * model.zeta * cb * y2 - s * kappa * cb * (y1 - e))
        a21 = -s * kappa * cb
        a22 = -2.0 * model.zeta * cb
        p = z[2:].reshape(2, 2)
        dp = np.array([[p[1, 0], p[1, 1]],
                       [a21 * p[0, 0] + a22 * p[1, 0], a21 * p[0, 1] + a22 * p[1, 1]]])
        return np.concatenate(([y2, acc], dp.ravel()))

    return rhs


def reference_map(model: GearModel, y0, periods: int = 1, *, rtol: float = 1e-12,
                  atol: float = 1e-13, max_step: float | None = None):
    """Map ``y0`` over ``periods`` periods with solve_ivp; returns ``(y_end, monodromy, events)``.

    ``events`` lists ``(tau, boundary)`` for every located crossing.  ``max_step`` (default
    ``T / 64``) limits how far a short excursion across a boundary can hide inside one step.
    """
    b = model.b
    t_end = periods * model.period
    max_step = model.period / 64 if max_step is None else max_step
    z = np.concatenate((np.asarray(y0, dtype=float), np.eye(2).ravel()))
    tau = 0.0
    region = region_of(z[0], b)
    events = []
    while tau < t_end:
        evs = []
        if region in (1, 2):
            def up(t, zz):
                return zz[0] - b

            up.terminal = True
            up.direction = -1.0 if region == 2 else 1.0
            evs.append(up)
        if region in (0, 1):
            def lo(t, zz):
                return zz[0] + b

            lo.terminal = True
            lo.direction = 1.0 if region == 0 else -1.0
            evs.append(lo)
        sol = solve_ivp(_segment_rhs(model, region), (tau, t_end), z, method="DOP853",
                        rtol=rtol, atol=atol, events=evs, max_step=max_step)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        z = sol.y[:, -1].copy()
        tau = sol.t[-1]
        if sol.status == 1:  # an event ended the segment
            bnd = b if abs(z[0] - b) <= abs(z[0] + b) else -b
            z[0] = bnd
            if b == 0.0:
                region = 2 if z[1] > 0 else 0
            elif region == 1:
                region = 2 if bnd > 0 else 0
            else:
                region = 1
            events.append((tau, bnd))
    return z[:2], z[2:].reshape(2, 2), events

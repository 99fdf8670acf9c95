"""An independent stick-slip integration of the forced Coulomb oscillator

    x'' + c x' + k x + mu sign(x') = P cos(Omega t),

with ``scipy.integrate.solve_ivp`` and explicit stick / release logic (nothing of geardyn):
slip phases integrate the smooth field of the current sign of ``x'`` until ``x' = 0`` (a
terminal event); there the mass sticks if the spring and applied force are within the friction
capacity, ``|P cos(Omega t) - k x| <= mu``, and stays at rest until that force reaches ``mu``
(a root located by a scan and ``brentq``), else it slips on in the direction of that force.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


def stickslip_map(y0, t_end, *, mu, P, Omega, c=0.0, k=1.0, rtol=1e-13, atol=1e-14):
    """State ``(x, v)`` at ``t_end`` from ``y0`` at t = 0; returns ``(state, phases)`` with
    ``phases`` the list of ``("slip", t0, t1)`` / ``("stick", t0, t1)`` intervals."""
    t = 0.0
    x, v = float(y0[0]), float(y0[1])
    phases = []

    def force(tt, xx):
        return P * math.cos(Omega * tt) - k * xx

    if v != 0.0:
        s = math.copysign(1.0, v)
    elif abs(force(t, x)) <= mu:
        s = 0.0
    else:
        s = math.copysign(1.0, force(t, x))
    while t < t_end:
        if s == 0.0:  # stuck at x: release where |P cos(Omega t) - k x| reaches mu
            def excess(tt, xx=x):
                return abs(force(tt, xx)) - mu

            grid = np.linspace(t, t_end, max(16, int((t_end - t) * Omega * 64)))
            vals = np.array([excess(g) for g in grid])
            hit = np.flatnonzero(vals[1:] >= 0.0)
            if len(hit) == 0:
                phases.append(("stick", t, t_end))
                return np.array([x, 0.0]), phases
            j = hit[0]
            t1 = grid[0] if vals[0] >= 0.0 else brentq(excess, grid[j], grid[j + 1],
                                                       xtol=1e-15, rtol=1e-15)
            phases.append(("stick", t, t1))
            t = t1
            s = math.copysign(1.0, force(t, x))
            v = 0.0
            continue

        def rhs(tt, z, s=s):
            return [z[1], P * math.cos(Omega * tt) - k * z[0] - c * z[1] - s * mu]

        def stop(tt, z):
            return z[1]

        stop.terminal = True
        stop.direction = -s
        # leave v = 0 first (the event would fire at the start otherwise)
        sol = solve_ivp(rhs, (t, t_end), [x, v], method="DOP853", rtol=rtol, atol=atol,
                        events=stop, dense_output=True,
                        first_step=None if v != 0.0 else 1e-10)
        if sol.status == 1 and len(sol.t_events[0]):
            t1 = float(sol.t_events[0][0])
            x = float(sol.sol(t1)[0])
            phases.append(("slip", t, t1))
            t, v = t1, 0.0
            f = force(t, x)
            s = 0.0 if abs(f) <= mu else math.copysign(1.0, f)
        else:
            phases.append(("slip", t, t_end))
            return sol.y[:, -1].copy(), phases
    return np.array([x, v]), phases

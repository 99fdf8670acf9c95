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

from .models.gear import GearModel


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
        kappa = model.mesh_stiffness(tau)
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


# -- any PiecewiseLinearModel ------------------------------------------------------------------
def reference_flow(model, y0, periods: int = 1, *, rtol: float = 1e-12, atol: float = 1e-13,
                   max_step: float | None = None, chatter_time: float = 1e-6,
                   events: bool = False):
    """Map ``y0`` of any ``geardyn.models.PiecewiseLinearModel`` over ``periods`` periods with
    solve_ivp (DOP853) and the variational equations, segment by segment.

    A segment ends at the first point where a surface function leaves the region's side: the
    dense output of every solver step is scanned at 16 interior points (so that short
    excursions inside one step are found) and the crossing refined with ``brentq``.  At a
    crossing the region's sign flips, or the reset (impact with restitution) is applied; the
    state-transition matrix is multiplied by the saltation matrix
    ``S = R + (f+ - R f-) n^T / (n . f-)``.  Impacts whose predicted remaining chatter time
    ``2 v+ / (|a| (1 - r))`` is below ``chatter_time`` stick on the stop until the free field's
    normal acceleration turns away from it; the sequence's accumulation point is taken as the
    closed form of the constant local field, ``tau + 2 v+ / (|a| (1 - r))`` (the kernels iterate
    the flights under a varying field instead).  On a sliding region (``Description.stick_of``
    kind 2) the state follows Filippov's convex combination ``(1 - alpha) f- + alpha f+``,
    ``alpha = n.f- / n.(f- - f+)``, with its Jacobian in the variational equations (computed
    here from the two fields, not from the kernels' projection); it slides from a crossing whose
    new side's field points back into the surface and leaves where ``n.f-`` or ``-n.f+``
    turns non-positive (events like the others).  Returns ``(y_end, monodromy, crossings (m, 2),
    sticking phases)``, crossings per surface in direction -1 (column 0) and +1 (column 1), every
    resolved impact included; with ``events=True`` also a dict with ``"isolated"`` (the
    crossings without the impacts of chatter sequences: runs of impacts on one stop that end in
    sticking), ``"stick"`` (the accumulation times) and ``"release"`` (the release times).

    Parameters
    ----------
    model : PiecewiseLinearModel
        Any model (the gear pair included).
    y0 : array_like, shape (d,)
        The initial state at ``tau = 0``.
    periods : int
        Forcing periods to integrate.
    rtol, atol : float
        solve_ivp's tolerances.
    max_step : float, optional
        solve_ivp's largest step (default ``T / 256``).
    chatter_time : float
        Impacts whose predicted remaining chatter time is below it stick (see above).
    events : bool
        Also return the event dict.

    Returns
    -------
    tuple
        ``(y_end (d,), monodromy (d, d), crossings (m, 2), sticking phases)``, and the event
        dict with ``events=True``.

    Examples
    --------
    >>> import numpy as np, geardyn
    >>> from geardyn.models import TwoClearance
    >>> m = TwoClearance()
    >>> y_ref, M_ref, _, _ = geardyn.reference_flow(m, [0.3, 0.0, 0.1, 0.0], periods=2)
    >>> res = geardyn.strobe(m, [0.3, 0.0, 0.1, 0.0], periods=2, monodromy=True)
    >>> err_y, err_m = np.max(np.abs(res.y - y_ref)), np.max(np.abs(res.monodromy - M_ref))
    >>> bool(err_y < 1e-9), bool(err_m < 1e-7)
    (True, True)
    """
    desc = model.description
    d, m = desc.d, desc.n_surfaces
    t_end = periods * model.period
    max_step = model.period / 256 if max_step is None else max_step
    x = np.asarray(y0, dtype=float).copy()
    phi = np.eye(d)
    tau = 0.0
    region = desc.region_of(x)
    if region < 0:
        raise ValueError(f"y0 = {x.tolist()} lies in a region the model does not declare")
    crossings = np.zeros((m, 2), dtype=np.int64)
    in_runs = np.zeros((m, 2), dtype=np.int64)
    run = [-1, 0]  # the surface of the current run of impacts, its impacts
    stick_times, release_times = [], []
    sticking = 0
    flight = math.inf  # predicted flight time 2 v+ / |a| after an impact pressed into its stop

    def field(r, t, state):
        a = desc.field_at(r, t)
        return a[:d, :d] @ state + a[:d, d]

    def filippov(r, t, state):
        """Filippov's sliding field on the surface of sliding region r and its Jacobian:
        ``(1 - alpha) f- + alpha f+``, ``alpha = n.f- / n.(f- - f+)``."""
        i, _, rm, rp = desc.stick_of[r]
        n = desc.normals[i]
        am, ap = desc.field_at(rm, t), desc.field_at(rp, t)
        fm = am[:d, :d] @ state + am[:d, d]
        fp = ap[:d, :d] @ state + ap[:d, d]
        den = n @ (fm - fp)
        alpha = (n @ fm) / den
        grad = (n @ am[:d, :d] * den - (n @ fm) * (n @ (am[:d, :d] - ap[:d, :d]))) / den ** 2
        jac = (1 - alpha) * am[:d, :d] + alpha * ap[:d, :d] + np.outer(fp - fm, grad)
        return (1 - alpha) * fm + alpha * fp, jac

    def field_any(r, t, state):
        return filippov(r, t, state)[0] if desc.stick_of[r, 1] == 2 else field(r, t, state)

    while tau < t_end:
        r = region
        stuck = desc.stick_of[r, 0]
        base = desc.stick_of[r, 2]
        sliding_here = stuck >= 0 and desc.stick_of[r, 1] == 2
        sg = desc.signs[base]
        watched = [i for i in range(m) if i != stuck]

        def rhs(t, z, r=r, sliding_here=sliding_here):
            if sliding_here:
                f, jac = filippov(r, t, z[:d])
                return np.concatenate((f, (jac @ z[d:].reshape(d, d)).ravel()))
            a = desc.field_at(r, t)
            return np.concatenate((a[:d, :d] @ z[:d] + a[:d, d],
                                   (a[:d, :d] @ z[d:].reshape(d, d)).ravel()))

        def inside(ts, X, sg=sg, stuck=stuck, base=base, watched=watched, r=r,
                   sliding_here=sliding_here):
            """(len(watched) [+ 1 or 2], n) values, positive inside the region."""
            s = desc.normals[watched] @ X[:d] - desc.offsets[watched][:, None]
            vals = [np.where(sg[watched][:, None] > 0, s, -s)]
            if sliding_here:  # sliding while n.f- > 0 > n.f+
                n = desc.normals[stuck]
                other = desc.stick_of[r, 3]
                vals.append(np.array([[n @ field(base, t, X[:d, q]) for q, t in enumerate(ts)],
                                      [-(n @ field(other, t, X[:d, q]))
                                       for q, t in enumerate(ts)]]))
            elif stuck >= 0:
                side = -1.0 if desc.stick_of[r, 1] == 0 else 1.0
                jv = desc.reset_velocity[stuck]
                acc = np.array([field(base, t, X[:d, q])[jv] for q, t in enumerate(ts)])
                vals.append(-side * acc[None, :])  # pressing (stuck) while positive
            return np.vstack(vals)

        # after an impact pressed into its stop the next flight is short: resolve it first
        t_stop = min(t_end, tau + 4.0 * flight)
        sol = solve_ivp(rhs, (tau, t_stop), np.concatenate((x, phi.ravel())), method="DOP853",
                        rtol=rtol, atol=atol, max_step=min(max_step, flight / 8),
                        dense_output=True)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed: {sol.message}")
        hit = _first_event(sol, inside)
        if hit is None:
            x = sol.y[:d, -1].copy()
            phi = sol.y[d:, -1].reshape(d, d).copy()
            tau, flight = t_stop, math.inf
            continue
        tau, which = hit
        z = sol.sol(tau)
        xm = z[:d].copy()
        phi = z[d:].reshape(d, d).copy()
        flight = math.inf
        if which >= len(watched) and sliding_here:  # one side's field turns tangent
            x, region = xm, (base if which == len(watched) else int(desc.stick_of[r, 3]))
            release_times.append(tau)
            continue
        if which == len(watched):  # release from the stop
            x, region = xm, base
            release_times.append(tau)
            continue
        i = watched[which]
        col = 0 if sg[i] < 0 else 1
        crossings[i, 1 - col] += 1
        run = [i, run[1] + 1] if run[0] == i else [i, 1]
        fm = field(r, tau, xm)
        R = np.eye(d)
        xp = xm.copy()
        e = desc.resets[i, col]
        if e >= 0.0:
            jv = desc.reset_velocity[i]
            xp[jv] = -e * xm[jv]
            R[jv, jv] = -e
            rn = r
            if desc.sticking[i, col, base] >= 0:
                acc = sg[i] * field(r, tau, xp)[jv]
                vplus = sg[i] * xp[jv]
                if acc < 0.0 and (e == 0.0 or vplus <= 0.0 or (
                        e < 1.0 and 2.0 * vplus < chatter_time * (-acc) * (1.0 - e))):
                    stick_times.append(tau + (2.0 * vplus / (-acc * (1.0 - e)) if vplus > 0.0
                                              else 0.0))
                    xp[jv] = 0.0
                    R[jv, jv] = 0.0
                    rn = int(desc.sticking[i, col, base])
                    sticking += 1
                    in_runs[i, 1 - col] += run[1]
                    run = [-1, 0]
                elif acc < 0.0:
                    flight = 2.0 * vplus / -acc
        else:
            run = [-1, 0]
            flipped = sg.copy()
            flipped[i] = -flipped[i]
            rn = int(desc.lookup[int(sum(1 << q for q in range(m) if flipped[q] > 0))])
            if rn >= 0 and stuck >= 0:
                rn = int(desc.sliding[stuck, rn] if sliding_here else
                         desc.sticking[stuck, desc.stick_of[r, 1], rn])
            if rn < 0:
                raise ValueError(f"reached an undeclared region at tau = {tau}")
            slide = int(desc.sliding[i, rn]) if desc.sliding is not None and stuck < 0 else -1
            if slide != -1 and flipped[i] * (desc.normals[i] @ field(rn, tau, xm)) < 0.0:
                if slide < 0:
                    raise ValueError(f"sliding on surface {i} at tau = {tau} is not supported "
                                     "(its field jump is not along one direction)")
                crossings[i, 1 - col] -= 1  # an entry into sliding is not a crossing
                rn = slide
        fp = field_any(rn, tau, xp)
        rate = desc.normals[i] @ fm
        if desc.stick_of[rn, 0] >= 0 and stuck < 0 and abs(rate) <= 1e-12 * (1 + abs(xm).max()):
            # entering sticking at zero normal speed: the limit of (f_s - R f-) / (n . f-) as the
            # speed vanishes, -e_p - A[o, v] (the field's dependence on the stop's velocity)
            jv = desc.reset_velocity[i]
            q = -desc.field_at(base, tau)[:d, jv].copy()
            q[desc.normals[i] != 0.0] = -1.0
            q[jv] = 0.0
            phi = (R + np.outer(q, desc.normals[i])) @ phi
        else:
            phi = (R + np.outer(fp - R @ fm, desc.normals[i]) / rate) @ phi
        x, region = xp, rn
    if events:
        return x, phi, crossings, sticking, {"isolated": crossings - in_runs,
                                             "stick": np.array(stick_times),
                                             "release": np.array(release_times)}
    return x, phi, crossings, sticking


def _first_event(sol, inside):
    """Earliest ``(tau, index)`` at which a row of ``inside(ts, X)`` turns non-positive after
    being positive, scanning each solver step of ``sol`` at 16 interior points; refined with
    ``brentq``.  None if no row does."""
    ts = sol.t
    for a in range(len(ts) - 1):
        grid = np.linspace(ts[a], ts[a + 1], 17)
        vals = inside(grid, sol.sol(grid))
        out = (vals[:, 1:] <= 0.0) & (vals[:, :-1] > 0.0)
        if not out.any():
            continue
        q = int(np.flatnonzero(out.any(axis=0))[0])
        best = None
        for j in np.flatnonzero(out[:, q]):
            t = brentq(lambda t, j=j: inside(np.array([t]), sol.sol(np.array([t])))[j, 0],
                       grid[q], grid[q + 1], xtol=1e-15, rtol=1e-15)
            if best is None or t < best[0]:
                best = (t, int(j))
        return best
    return None

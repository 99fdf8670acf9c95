"""Basin robustness of the desired attractor at a design's operating point.

Basins (``geardyn.basins``) at the operating point and nearby speeds; the fraction of the cells
within a box of half width r (in y1 and y2, i.e. r bc of transmission error and r bc omega_n of
velocity) around the desired attractor's Poincare points that belong to its basin, against r.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..basins import basins as _basins
from ..diagram.settings import check_values
from .geometry import HelicalPair
from .operating import Conventions, OperatingPoint


def basin_robustness(pair: HelicalPair, op: OperatingPoint, *, rpm=None, desired: str | None
                     = None, radii=None, window=None, resolution=(100, 100),
                     method: str = "recurrence", conventions: Conventions | None = None,
                     chi: float | None = None):
    """Basin robustness of the desired attractor around the operating point.

    ``rpm``: the speeds to examine (default: ``op.speed_rpm``); ``desired``: the label of the
    desired attractor (e.g. ``"1-0-0"``); default, at each speed, the attractor whose basin
    holds the static equilibrium ``(b + Wm / cos, 0)``.  For each speed the basins are computed
    on ``resolution`` cells of ``window`` (default ``y1`` in ``[-b - 1, b + Wm/cos + 1.5]``,
    ``y2`` in ``[-2, 2]``); for each radius r in ``radii`` (dimensionless, default 0.05..1)
    the fraction of the cells within ``|y - y*|_inf <= r`` of any Poincare point ``y*`` of the
    desired attractor (at least the cell holding ``y*``) that lie in its basin.

    Returns ``(xarray.Dataset, {rpm: BasinResult})``: ``fraction (rpm, radius)``,
    ``basin_fraction (rpm)`` (share of the whole window), ``desired (rpm)``,
    ``robust_radius (rpm)`` (largest radius with fraction >= 0.95), radius coordinates in
    um of DTE (``radius_um``) and m/s of velocity (``radius_velocity_m_s``).
    """
    if rpm is None:
        rpm = op.speeds
    rpms = np.atleast_1d(np.asarray(rpm, dtype=float))
    if radii is None:
        radii = np.array([0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0])
    radii = check_values(radii, "radii")
    if radii[0] <= 0:
        raise ValueError(f"radii must be > 0, got {radii[0]!r}")
    sc = op.scaling(pair, conventions)
    frac = np.full((rpms.size, radii.size), np.nan)
    whole = np.full(rpms.size, np.nan)
    names = []
    results = {}
    for i, r in enumerate(rpms):
        m = sc.model(float(r), op.backlash_um, op.te_amplitude_um, op.zeta,
                     backlash_kind=op.backlash_kind, chi=chi)
        ystat = m.static_equilibrium[0]
        win = window if window is not None else ((-m.b - 1.0, ystat + 1.5), (-2.0, 2.0))
        res = _basins(m, window=win, resolution=resolution, method=method, saddles=False,
                      manifolds=False, check_boundary=False)
        results[float(r)] = res
        g = res.grid
        y1 = g.lo1 + (np.arange(g.n1) + 0.5) * g.d1
        y2 = g.lo2 + (np.arange(g.n2) + 0.5) * (g.hi2 - g.lo2) / g.n2
        target = None
        if desired is not None:
            target = res.attractor(desired)
        else:
            i1 = int(np.clip((ystat - g.lo1) // g.d1, 0, g.n1 - 1))
            i2 = int(np.clip((0.0 - g.lo2) // ((g.hi2 - g.lo2) / g.n2), 0, g.n2 - 1))
            k = int(res.labels[i1, i2])
            target = next((a for a in res.attractors if a.index == k), None)
        names.append("" if target is None else target.label)
        if target is None:
            frac[i] = 0.0
            whole[i] = 0.0
            continue
        whole[i] = float(np.mean(res.labels == target.index))
        pts = np.atleast_2d(target.points)
        Y1, Y2 = np.meshgrid(y1, y2, indexing="ij")
        d2 = (g.hi2 - g.lo2) / g.n2
        mine = res.labels == target.index
        for k, rad in enumerate(radii):
            # cells whose centre is within r (at least the cell holding the point)
            inside = np.zeros(Y1.shape, dtype=bool)
            for pt in pts:
                inside |= (np.abs(Y1 - pt[0]) <= max(rad, 0.5 * g.d1)) & \
                    (np.abs(Y2 - pt[1]) <= max(rad, 0.5 * d2))
            frac[i, k] = float(mine[inside].mean()) if inside.any() else np.nan
    robust = np.array([float(radii[np.flatnonzero(f >= 0.95)].max())
                       if np.any(f >= 0.95) else 0.0 for f in np.nan_to_num(frac)])
    ds = xr.Dataset(
        {"fraction": (("rpm", "radius"), frac), "basin_fraction": ("rpm", whole),
         "desired": ("rpm", np.array(names, dtype=str)), "robust_radius": ("rpm", robust)},
        coords={"rpm": rpms, "radius": radii, "Omega": ("rpm", np.asarray(
            sc.omega_of_rpm(rpms), dtype=float)), "radius_um": ("radius", radii * sc.bc_um),
            "radius_velocity_m_s": ("radius", radii * sc.bc * sc.omega_n)})
    ds.attrs.update({"backlash_um": op.backlash_um, "backlash_kind": op.backlash_kind,
                     "torque_Nm": op.torque_Nm, "bc_um": sc.bc_um,
                     "resolution": list(np.atleast_1d(resolution).tolist()), "method": method,
                     "desired_rule": desired or "attractor of the static equilibrium"})
    return ds, results

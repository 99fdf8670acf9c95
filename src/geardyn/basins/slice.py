"""Basins of attraction of any ``PiecewiseLinearModel`` on a 2-D slice of initial conditions.

The initial conditions are the cell centres of a grid over two state coordinates (``axes``)
with the other coordinates fixed (``fixed``); every cell is labelled by the fate of its own
trajectory in the full state space (the generic exact flow):

1. all trajectories are mapped ``transient`` periods, then ``record`` more periods are
   recorded; the period of each recorded run is detected with the diagrams' rule;
2. the distinct periodic attractors are refined by shooting (``geardyn.shoot``) from their
   recorded points, merged when they are the same orbit, and kept when stable;
3. a cell gets an attractor's label only when its own state lies within ``tol`` of one of that
   orbit's points (its trajectory has converged to it); cells not yet converged are mapped on in
   batches of ``record`` periods up to ``max_periods``; the rest stay ``UNRESOLVED`` (or
   ``DIVERGED``), and their share is reported.

For d = 2 the slice is the whole section; the gear pair's dedicated methods (SCM and the
recurrence method with verified trapping regions, saddles, manifolds) are ``geardyn.basins``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from .. import _checks
from ..diagram.model_diagram import run_period
from ..flow import as_model_states, require_pwl_model, strobe_flow
from ..shooting import shoot_model
from .attractors import DIVERGED, UNRESOLVED
from .grid import check_resolution, check_window


@dataclass
class SliceBasins:
    """Labels per cell (``labels[i1, i2]``: index into ``attractors``, or ``UNRESOLVED`` /
    ``DIVERGED``) on the slice ``axes`` with the other coordinates at ``fixed``."""

    model: object
    window: tuple
    axes: tuple
    fixed: np.ndarray
    labels: np.ndarray
    attractors: list = field(default_factory=list)
    periods_mapped: int = 0

    @property
    def fractions(self) -> dict:
        """Share of the cells per attractor label (and "unresolved", "diverged")."""
        n = self.labels.size
        out = {a.label: float(np.sum(self.labels == k)) / n
               for k, a in enumerate(self.attractors)}
        out["unresolved"] = float(np.sum(self.labels == UNRESOLVED)) / n
        out["diverged"] = float(np.sum(self.labels == DIVERGED)) / n
        return out

    def to_dataset(self) -> xr.Dataset:
        n1, n2 = self.labels.shape
        (a0, a1), (b0, b1) = self.window
        names = self.model.state_names
        return xr.Dataset(
            {"label": ((names[self.axes[0]], names[self.axes[1]]), self.labels)},
            coords={names[self.axes[0]]: a0 + (np.arange(n1) + 0.5) * (a1 - a0) / n1,
                    names[self.axes[1]]: b0 + (np.arange(n2) + 0.5) * (b1 - b0) / n2},
            attrs={"model": type(self.model).__name__,
                   "attractors": [a.label for a in self.attractors],
                   "fixed": self.fixed.tolist(), "periods_mapped": self.periods_mapped})


def slice_basins(model, window, resolution=(100, 100), *, axes=(0, 1), fixed=None,
                 transient: int = 200, record: int = 32, max_periods: int = 5000,
                 max_period: int = 16, tol: float = 1e-7) -> SliceBasins:
    """Basins of ``model`` on the slice ``axes`` over ``window`` (see the module docstring)."""
    require_pwl_model(model)
    d = model.dimension
    window = check_window(window)
    n1, n2 = check_resolution(resolution)
    try:
        i, j = (int(a) for a in axes)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"axes must be two state indices, got {axes!r}") from exc
    if not (0 <= i < d and 0 <= j < d and i != j):
        raise ValueError(f"axes must be two different state indices in 0..{d - 1}, got {axes!r}")
    base = np.zeros(d) if fixed is None else as_model_states(model, fixed, "fixed")[0][0]
    transient = _checks.as_count(transient, "transient", 0)
    record = _checks.as_count(record, "record", 4)
    max_periods = _checks.as_count(max_periods, "max_periods", 1)
    tol = _checks.as_positive(tol, "tol")
    (a0, a1), (b0, b1) = window
    g1 = a0 + (np.arange(n1) + 0.5) * (a1 - a0) / n1
    g2 = b0 + (np.arange(n2) + 0.5) * (b1 - b0) / n2
    states = np.tile(base, (n1 * n2, 1))
    states[:, i] = np.repeat(g1, n2)
    states[:, j] = np.tile(g2, n1)
    labels = np.full(n1 * n2, UNRESOLVED, dtype=np.int64)
    attractors: list = []
    orbit_points: list[np.ndarray] = []
    active = np.arange(n1 * n2)
    done = 0
    x = states
    if transient:
        res = strobe_flow(model, x, transient)
        x, done = res.y, transient
        labels[active[res.status != 0]] = DIVERGED
    while active.size and done < max(max_periods, transient + record):
        res = strobe_flow(model, x, record, record=record)
        done += record
        bad = res.status != 0
        labels[active[bad]] = DIVERGED
        # new attractors from the runs that repeat
        for k in np.flatnonzero(~bad):
            if _nearest(orbit_points, res.y[k], tol) >= 0:
                continue
            n = run_period(res.poincare[k], max_period, 1e-6)
            if not n:
                continue
            orb = shoot_model(model, res.poincare[k, -1], n)
            if not (orb.converged and orb.stable):
                continue
            pts = orbit_poincare(model, orb.y0, n)
            if any(_nearest([p], orb.y0, 1e3 * tol) >= 0 for p in orbit_points):
                continue
            attractors.append(orb)
            orbit_points.append(pts)
        # label the runs whose own state has converged to an attractor
        hit = np.array([_nearest(orbit_points, y, tol) for y in res.y], dtype=np.int64)
        conv = (hit >= 0) & ~bad
        labels[active[conv]] = hit[conv]
        keep = ~conv & ~bad
        active, x = active[keep], res.y[keep]
    return SliceBasins(model, window, (i, j), base, labels.reshape(n1, n2), attractors, done)


def orbit_poincare(model, y0, n: int) -> np.ndarray:
    """The n section points of the n-periodic orbit through ``y0`` (y0 first)."""
    res = strobe_flow(model, y0, n, record=n)
    return np.vstack((y0[None, :], res.poincare[:-1]))


def _nearest(orbit_points, y, tol) -> int:
    """Index of the attractor one of whose orbit points lies within ``tol`` (max norm, relative
    to 1 + |y|) of ``y``, or -1."""
    scale = tol * (1.0 + float(np.max(np.abs(y))))
    for k, pts in enumerate(orbit_points):
        if np.min(np.max(np.abs(pts - y), axis=1)) <= scale:
            return k
    return -1

"""Saddle periodic orbits in a window: candidates from the cell graph, Newton, shooting.

Candidates for n-periodic saddles are the cells whose n-th cell image lies within two cells of
themselves on a cell grid of the window (the cell-level trace of a fixed point of ``P^n``),
one per connected cluster, together with a sparse uniform set of starts and any user guesses
(e.g. points of continuation branches).  From every candidate a damped Newton on
``P^n(y) = y`` runs (``geardyn.basins.maps.periodic_points``: in parallel in compiled code for
the seed's ``GearModel``, by ``geardyn.shoot`` on the generic flow for any other 2-state model);
converged points inside the window with minimal period n are polished and characterised by
``geardyn.shoot`` (monodromy with the saltation matrices of crossings and impacts); the orbits
with real multipliers ``|mu_s| < 1 < |mu_u|`` are the saddles.  In the gear pair
``det M = exp(-2 zeta cos(beta) n T) < 1``, so every unstable orbit is such a saddle; in other
models an unstable orbit with a complex pair or two multipliers outside the circle is skipped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from ..models.gear import GearModel
from ..shooting import PeriodicOrbit, shoot
from ..stroboscopic import DEFAULT_BOUND, strobe
from .grid import Grid
from .maps import cell_destinations, monodromy, orbit_points, periodic_points, require_planar


@dataclass
class Saddle:
    """An unstable periodic orbit (a saddle of ``P^n``).

    ``points`` (n, 2) are its Poincaré points, ``stable_vectors`` / ``unstable_vectors``
    (n, 2) the unit eigenvectors of ``D P^n`` at each point, ``mu_s`` / ``mu_u`` the stable and
    unstable multipliers.  ``unstable_targets`` are the attractor indices the two branches of
    the unstable manifold of ``points[0]`` lead to (filled by ``basins``), ``boundary_fraction``
    the share of sampled stable-manifold points whose two sides go to different attractors.
    """

    orbit: PeriodicOrbit = field(repr=False)
    label: str
    period: int
    points: np.ndarray
    multipliers: np.ndarray
    mu_s: float
    mu_u: float
    stable_vectors: np.ndarray = field(repr=False)
    unstable_vectors: np.ndarray = field(repr=False)
    unstable_targets: tuple = ()
    boundary_fraction: float = float("nan")
    manifold: list = field(default_factory=list, repr=False)

    @property
    def point(self):
        return self.points[0]

    @property
    def flip(self) -> bool:
        """True when the unstable multiplier is negative (the branches swap each period)."""
        return self.mu_u < 0


def _eigen(monodromy):
    w, v = np.linalg.eig(monodromy)
    w = np.real_if_close(w, tol=1e6)
    if np.iscomplexobj(w):
        return None
    order = np.argsort(np.abs(w))  # stable first
    w = w[order].real
    v = np.real(v[:, order])
    v = v / np.linalg.norm(v, axis=0)
    return w, v


def make_saddle(model: GearModel, orbit: PeriodicOrbit) -> Saddle | None:
    """Saddle data (eigenvectors at every orbit point) of an unstable orbit, or None."""
    pts = orbit_points(model, orbit)
    n = orbit.period
    vs, vu = [], []
    mus = None
    for p in pts:
        mono = monodromy(model, p, n)
        e = _eigen(mono)
        if e is None:
            return None
        w, v = e
        if not (abs(w[0]) < 1.0 < abs(w[1])):
            return None
        mus = w
        # orient deterministically
        s = v[:, 0] * (1.0 if v[np.argmax(np.abs(v[:, 0])), 0] > 0 else -1.0)
        u = v[:, 1] * (1.0 if v[np.argmax(np.abs(v[:, 1])), 1] > 0 else -1.0)
        vs.append(s)
        vu.append(u)
    return Saddle(orbit=orbit, label=orbit.label, period=n, points=pts,
                  multipliers=np.asarray(orbit.multipliers), mu_s=float(mus[0]),
                  mu_u=float(mus[1]), stable_vectors=np.array(vs), unstable_vectors=np.array(vu))


def _same_orbit(pa, pb, tol):
    d = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2)
    return bool(d.min() < tol)


def candidate_starts(model: GearModel, grid: Grid, period: int, *, bound=DEFAULT_BOUND,
                     dest=None, max_candidates=400) -> np.ndarray:
    """Cells whose ``period``-th cell image is within two cells of themselves, one per
    8-connected cluster (the one with the smallest cell displacement)."""
    if dest is None:
        dest = cell_destinations(model, grid, bound, 0)
    n = grid.n_cells
    ext = np.append(dest, n)
    d = np.arange(n)
    for _ in range(period):
        d = ext[d]
    ok = d < n
    i1, i2 = np.divmod(np.arange(n), grid.n2)
    j1, j2 = np.divmod(np.where(ok, d, 0), grid.n2)
    disp = np.maximum(np.abs(i1 - j1), np.abs(i2 - j2))
    mask = ok & (disp <= 2)
    lab, k = ndimage.label(mask.reshape(grid.shape), structure=np.ones((3, 3)))
    lab = lab.ravel()
    reps = []
    for comp in range(1, k + 1):
        cells = np.nonzero(lab == comp)[0]
        reps.append(cells[np.argmin(disp[cells])])
        if len(reps) >= max_candidates:
            break
    return grid.centres(np.asarray(reps, dtype=np.int64))


def find_saddles(model: GearModel, window, *, periods=(1, 2), search_resolution=(64, 64),
                 guesses=None, uniform=12, bound=DEFAULT_BOUND) -> list[Saddle]:
    """Saddle orbits of the given periods with a point in ``window`` (see module docstring).

    ``guesses`` is an optional (k, 2) array of extra starting points (e.g. from continuation
    branches); they are tried for every period.
    """
    require_planar(model)
    grid = Grid.make(window, search_resolution)
    dest = cell_destinations(model, grid, bound, 0)
    u = Grid.make(window, (uniform, uniform)).centres()
    found: list[Saddle] = []
    scale = 1.0 + max(abs(grid.lo1), abs(grid.hi1), abs(grid.lo2), abs(grid.hi2))
    for n in periods:
        starts = [candidate_starts(model, grid, n, dest=dest, bound=bound), u]
        if guesses is not None and len(guesses):
            starts.append(np.atleast_2d(np.asarray(guesses, dtype=float)))
        starts = np.ascontiguousarray(np.vstack(starts))
        xs, res = periodic_points(model, starts, n, 1e-11, 40, bound)
        good = np.isfinite(res) & grid.contains(xs)
        xs = xs[good]
        if not len(xs):
            continue
        # unique points
        keep = []
        for x in xs:
            if all(np.linalg.norm(x - k) > 1e-7 * scale for k in keep):
                keep.append(x)
        for x in keep:
            # minimal period: skip points that are fixed by a proper divisor of n
            if any(n % dd == 0 and np.linalg.norm(strobe(model, x, dd).y - x) < 1e-7 * scale
                   for dd in range(1, n)):
                continue
            orb = shoot(model, x, period=n)
            if not orb.converged or orb.stable:
                continue
            pts = orbit_points(model, orb)
            if any(s.period == n and _same_orbit(pts, s.points, 1e-6 * scale) for s in found):
                continue
            s = make_saddle(model, orb)
            if s is not None:
                found.append(s)
    return found

"""Occupied fine cells of a set of states in the full d-dimensional state space.

A chaotic attractor met on a slice of initial conditions (``geardyn.basins.slice``) is known by
the cells its recorded cloud occupies: the box of the cloud, widened by 5 %, cut into ``m``
cells per coordinate, a state's cell its quantised full state (an exact integer key, never a
projection onto the slice axes), a state *in* the cells when one of the ``3^d`` cells around
its own is occupied (the gear basins' one-cell dilation) and its own cell is not excluded.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

#: cells per coordinate tried for a chaotic set's fine cells, finest first
CELL_RESOLUTIONS = (256, 128, 64, 32)
#: share of each half of a record that the fine cells of the other half must hold
CELL_COVERAGE = 0.995


@dataclass(frozen=True)
class FineCells:
    """Occupied fine cells of a set of states in the full d-dimensional state space.

    The box ``[lo, hi)`` is cut into ``m`` cells per coordinate; a state's cell is its quantised
    full state (an exact integer key, no projection).  A state is *in* the cells when it lies
    in the box, one of the ``3^d`` cells around its own (its cell included, the gear basins'
    dilation by one cell) is occupied, and its own cell is not ``excluded``."""

    lo: np.ndarray
    hi: np.ndarray
    m: int
    keys: np.ndarray
    excluded: np.ndarray

    @classmethod
    def of_points(cls, points, lo, hi, m: int) -> FineCells:
        """The cells (box ``[lo, hi)``, ``m`` per coordinate) occupied by ``points``."""
        cells = cls(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), int(m),
                    np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64))
        q, inside = cells._cells(points)
        keys = np.unique(cells._key(q[inside]))
        return cls(cells.lo, cells.hi, cells.m, keys, cells.excluded)

    @classmethod
    def of_cloud(cls, cloud, resolutions=CELL_RESOLUTIONS,
                 coverage: float = CELL_COVERAGE) -> FineCells | None:
        """The cells of the record ``cloud`` (k, d) at the finest of ``resolutions`` (cells
        per coordinate) at which the record is *stationary*: the cells of its first half hold
        at least ``coverage`` of its second half, and those of the second half as much of the
        first (a transient drifting away, or spiralling into an orbit, fails one of the two).
        The box is the record's, widened by 5 % (the gear basins' occupancy grid).  None when
        no resolution passes."""
        cloud = np.asarray(cloud, dtype=float)
        k, d = cloud.shape
        if k < 2 or not np.all(np.isfinite(cloud)):
            return None
        first, second = cloud[: k // 2], cloud[k // 2:]
        lo, hi = cloud.min(axis=0), cloud.max(axis=0)
        pad = 0.05 * (hi - lo) + 1e-9
        lo, hi = lo - pad, hi + pad
        for m in resolutions:
            if d * np.log2(m + 2.0) >= 62.0:  # the integer key of a cell must fit int64
                continue
            if (cls.of_points(first, lo, hi, m).share(second) >= coverage
                    and cls.of_points(second, lo, hi, m).share(first) >= coverage):
                return cls.of_points(cloud, lo, hi, m)
        return None

    def _cells(self, y):
        """``(q (k, d) int64, inside (k,))``: the cell of each state and whether it is in the
        box."""
        y = np.atleast_2d(np.asarray(y, dtype=float))
        with np.errstate(invalid="ignore"):
            inside = np.all((y >= self.lo) & (y < self.hi), axis=1)
            t = np.where(inside[:, None], (y - self.lo) / (self.hi - self.lo) * self.m, 0.0)
        q = np.clip(t.astype(np.int64), 0, self.m - 1)
        return q, inside

    def _weights(self) -> np.ndarray:
        d = len(self.lo)
        return (self.m + 2) ** np.arange(d - 1, -1, -1, dtype=np.int64)

    def _key(self, q) -> np.ndarray:
        """The integer key of cells ``q`` (k, d), ``-1 <= q <= m`` (neighbours included)."""
        return (np.asarray(q, dtype=np.int64) + 1) @ self._weights()

    @staticmethod
    def _member(sorted_keys, key) -> np.ndarray:
        if not len(sorted_keys):
            return np.zeros(np.shape(key), dtype=bool)
        pos = np.minimum(np.searchsorted(sorted_keys, key), len(sorted_keys) - 1)
        return sorted_keys[pos] == key

    def _neighbourhood(self, q):
        """The keys (3^d, k) of the cells around each cell of ``q`` (k, d) (the key of a
        neighbour is the cell's key plus the offset's)."""
        d = q.shape[1]
        offs = np.array(list(itertools.product((-1, 0, 1), repeat=d)), dtype=np.int64)
        return self._key(q)[None, :] + (offs @ self._weights())[:, None]

    def contains(self, y) -> np.ndarray:
        """Whether each state (k, d) is in the cells (see the class docstring)."""
        q, inside = self._cells(y)
        out = np.zeros(len(q), dtype=bool)
        idx = np.flatnonzero(inside)
        if not len(idx):
            return out
        hit = self._member(self.keys, self._neighbourhood(q[idx])).any(axis=0)
        hit &= ~self._member(self.excluded, self._key(q[idx]))
        out[idx] = hit
        return out

    def share(self, y) -> float:
        """Share of the states (k, d) that are in the cells."""
        y = np.atleast_2d(y)
        return float(np.mean(self.contains(y))) if len(y) else 0.0

    def excluding(self, points) -> FineCells:
        """These cells without the cells around ``points`` (k, d) (each point's cell and its
        3^d - 1 neighbours)."""
        q, inside = self._cells(points)
        if not inside.any():
            return self
        near = self._neighbourhood(q[inside]).ravel()
        ex = np.unique(np.concatenate((self.excluded, near)))
        return FineCells(self.lo, self.hi, self.m, self.keys, ex)

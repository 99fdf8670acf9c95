"""The cell grid of a phase-space window, and the validation of windows and resolutions."""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass

import numpy as np

from .. import limits

#: bytes per cell the basin computations hold at once (destinations, groups, steps, labels,
#: initial conditions, per-cell outcomes), an upper estimate
BYTES_PER_CELL = 96
#: refuse grids that would use more than this share of the available memory
MEMORY_SHARE = 0.5
#: narrowest window range, relative to max(1, |bound|)
MIN_RELATIVE_WIDTH = 1e-9
#: hard cap on the number of cells, whatever the memory
MAX_CELLS = 400_000_000


def available_memory() -> int:
    """Available physical memory in bytes (MemAvailable; falls back to total pages)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 * 1024**3


def check_window(window) -> tuple[tuple[float, float], tuple[float, float]]:
    """``((y1_min, y1_max), (y2_min, y2_max))`` with finite, strictly increasing bounds, each
    range at least ``MIN_RELATIVE_WIDTH x max(1, |bound|)`` wide."""
    try:
        (a1, b1), (a2, b2) = window
    except (TypeError, ValueError) as exc:
        raise TypeError(f"window must be ((y1_min, y1_max), (y2_min, y2_max)), "
                        f"got {window!r}") from exc
    out = []
    for name, lo, hi in (("y1", a1, b1), ("y2", a2, b2)):
        for v in (lo, hi):
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise TypeError(f"window bounds must be real numbers, got {v!r} in the {name} "
                                f"range {(lo, hi)!r}")
            if not math.isfinite(float(v)):
                raise ValueError(f"window bounds must be finite, got {v!r} in the {name} range")
        lo, hi = float(lo), float(hi)
        if lo == hi:
            raise ValueError(f"window {name} range ({lo}, {hi}) is empty: need "
                             f"{name}_min < {name}_max")
        if lo > hi:
            raise ValueError(f"window {name} range ({lo}, {hi}) is inverted: need "
                             f"{name}_min < {name}_max")
        if hi - lo < MIN_RELATIVE_WIDTH * max(1.0, abs(lo), abs(hi)):
            raise ValueError(f"window {name} range ({lo!r}, {hi!r}) is too narrow: its width "
                             f"{hi - lo:.3g} is below {MIN_RELATIVE_WIDTH:g} x max(1, |{name}|), "
                             f"so cells could not be told apart in floating point")
        out.append((lo, hi))
    return out[0], out[1]


def check_resolution(resolution, *, bytes_per_cell: int = BYTES_PER_CELL) -> tuple[int, int]:
    """``(n1, n2)`` whole numbers >= 2 (an int means a square grid) whose grid fits memory.

    The memory check happens before anything is allocated.
    """
    if isinstance(resolution, numbers.Integral) and not isinstance(resolution, bool):
        resolution = (resolution, resolution)
    try:
        n1, n2 = resolution
    except (TypeError, ValueError) as exc:
        raise TypeError(f"resolution must be an int or a pair (n1, n2), got {resolution!r}"
                        ) from exc
    out = []
    for name, n in (("n1", n1), ("n2", n2)):
        if isinstance(n, bool) or not isinstance(n, numbers.Integral):
            raise TypeError(f"resolution {name} must be an integer, got {n!r}")
        n = int(n)
        if n < 2:
            raise ValueError(f"resolution {name} = {n} is too small: need at least 2 cells "
                             f"per axis")
        out.append(n)
    cells = out[0] * out[1]
    need = cells * bytes_per_cell
    avail = available_memory()
    if cells > MAX_CELLS or need > MEMORY_SHARE * avail:
        raise ValueError(
            f"resolution {out[0]} x {out[1]} = {cells:,} cells needs about {need / 2**30:.2f} GiB "
            f"({bytes_per_cell} bytes per cell) but only {MEMORY_SHARE * avail / 2**30:.2f} GiB "
            f"({MEMORY_SHARE:.0%} of the available memory) may be used (and at most "
            f"{MAX_CELLS:,} cells); choose a coarser resolution")
    # the user-raisable limit of every entry point (geardyn.limits)
    limits.check_memory(need, f"the basin grid {out[0]} x {out[1]} = {cells:,} cells "
                              f"({bytes_per_cell} bytes per cell)")
    return out[0], out[1]


@dataclass(frozen=True)
class Grid:
    """A uniform grid of ``n1 x n2`` cells over the window; flat index ``c = i1 n2 + i2``."""

    lo1: float
    hi1: float
    lo2: float
    hi2: float
    n1: int
    n2: int

    @classmethod
    def make(cls, window, resolution) -> Grid:
        (a1, b1), (a2, b2) = check_window(window)
        n1, n2 = check_resolution(resolution)
        return cls(a1, b1, a2, b2, n1, n2)

    @property
    def window(self):
        return (self.lo1, self.hi1), (self.lo2, self.hi2)

    @property
    def shape(self):
        return self.n1, self.n2

    @property
    def n_cells(self) -> int:
        return self.n1 * self.n2

    @property
    def d1(self) -> float:
        return (self.hi1 - self.lo1) / self.n1

    @property
    def d2(self) -> float:
        return (self.hi2 - self.lo2) / self.n2

    @property
    def y1(self) -> np.ndarray:
        """Cell-centre coordinates along y1."""
        return self.lo1 + (np.arange(self.n1) + 0.5) * self.d1

    @property
    def y2(self) -> np.ndarray:
        return self.lo2 + (np.arange(self.n2) + 0.5) * self.d2

    @property
    def kernel_args(self):
        """``(lo1, lo2, d1, d2, n1, n2)`` as the cell kernels take them."""
        return self.lo1, self.lo2, self.d1, self.d2, self.n1, self.n2

    def centres(self, flat=None) -> np.ndarray:
        """Centres of all cells (N, 2) in flat order, or of the given flat indices."""
        if flat is None:
            flat = np.arange(self.n_cells)
        flat = np.asarray(flat, dtype=np.int64)
        i1, i2 = np.divmod(flat, self.n2)
        return np.column_stack((self.lo1 + (i1 + 0.5) * self.d1, self.lo2 + (i2 + 0.5) * self.d2))

    def locate(self, points) -> np.ndarray:
        """Flat cell index of each point (m, 2); -1 outside the window (NaN-safe)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        with np.errstate(invalid="ignore"):
            inside = ((p[:, 0] >= self.lo1) & (p[:, 0] < self.hi1) & (p[:, 1] >= self.lo2)
                      & (p[:, 1] < self.hi2))
        i1 = np.zeros(len(p), dtype=np.int64)
        i2 = np.zeros(len(p), dtype=np.int64)
        i1[inside] = np.minimum(((p[inside, 0] - self.lo1) / self.d1).astype(np.int64),
                                self.n1 - 1)
        i2[inside] = np.minimum(((p[inside, 1] - self.lo2) / self.d2).astype(np.int64),
                                self.n2 - 1)
        return np.where(inside, i1 * self.n2 + i2, -1)

    def contains(self, points) -> np.ndarray:
        return self.locate(points) >= 0

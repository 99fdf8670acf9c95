"""Mappers from initial conditions to attractor labels (the idea of Attractors.jl).

``AttractorMapper`` is the one abstraction that basins, basin fractions, boundary measures and
continuation build on: it owns a model, a cell grid of the window and an
``AttractorRegistry`` (the attractors met so far), and maps

* a whole grid of cell centres (``map_grid`` -> (n1, n2) labels), and
* arbitrary initial conditions (``map_points`` -> (m,) labels)

to attractor indices (>= 0) or the outcomes ``SINK`` (-1: left the window, cell mapping
only), ``DIVERGED`` (-2).  Two implementations:

``SCMMapper``
    Simple cell mapping (Hsu): one exact period map per cell centre (images outside the window
    followed for up to ``exterior`` periods until they re-enter; 0 = Hsu's sink), the cell graph
    unravelled
    into periodic groups and domains in compiled code; each periodic group is refined with the
    true map and shooting (``AttractorRegistry.identify``), so groups that are pieces of one
    attractor (period-n orbits, chaotic sets, duplicated cycles) merge into one label and
    spurious groups are assigned to the attractor their cells really go to.  Arbitrary points
    get the label of their cell.

``RecurrenceMapper``
    Exact point mapping: each initial condition is iterated with the true map, in parallel,
    until it recurs in the cells of a known attractor or runs into cells already labelled (see
    ``geardyn.kernels.recurrence``); undecided ones are identified by long integration and
    shooting (which may discover new attractors).  Grid cells run coarse to fine so that the
    labelled cells of early passes shorten later trajectories.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod

import numpy as np

from ..kernels.cellmap import scm_destinations, scm_solve
from ..kernels.recurrence import UNRESOLVED as K_UNRESOLVED
from ..kernels.recurrence import recurrence_map
from ..model import GearModel
from ..stroboscopic import DEFAULT_BOUND, propagators
from .attractors import DIVERGED, SINK, AttractorRegistry
from .grid import Grid

METHODS = ("scm", "recurrence")


class AttractorMapper(ABC):
    """Initial condition -> attractor index, on a cell grid of a window."""

    name = "abstract"

    def __init__(self, model: GearModel, grid: Grid, registry: AttractorRegistry | None = None,
                 *, seeds=None, bound: float = DEFAULT_BOUND):
        self.model = model
        self.grid = grid
        self.registry = registry if registry is not None else AttractorRegistry(model,
                                                                                bound=bound)
        self.bound = float(bound)
        self.seeds = None if seeds is None else np.atleast_2d(np.asarray(seeds, dtype=float))
        self.timings: dict[str, float] = {}
        self.kernel_maps = 0  # period maps done inside the mapping kernels
        self.labels: np.ndarray | None = None

    @property
    def attractors(self):
        return self.registry.attractors

    def _tick(self, key, t0):
        self.timings[key] = self.timings.get(key, 0.0) + time.perf_counter() - t0

    def discover(self, resolution: int = 8) -> None:
        """Identify attractors from a coarse grid of the window and the user's seeds."""
        t0 = time.perf_counter()
        starts = [Grid.make(self.grid.window, (resolution, resolution)).centres()]
        if self.seeds is not None and len(self.seeds):
            starts.append(self.seeds)
        self.registry.identify(np.vstack(starts))
        self._tick("identify", t0)

    @abstractmethod
    def map_grid(self) -> np.ndarray:
        """Labels (n1, n2) of all cell centres."""

    @abstractmethod
    def map_points(self, points) -> np.ndarray:
        """Labels (m,) of arbitrary initial conditions."""

    def __call__(self, y0) -> int:
        """Label of one initial condition."""
        return int(self.map_points(np.asarray(y0, dtype=float)[None, :])[0])


class SCMMapper(AttractorMapper):
    """Simple cell mapping with attractor refinement by the true map (module docstring)."""

    name = "scm"

    def __init__(self, model, grid, registry=None, *, seeds=None, bound=DEFAULT_BOUND,
                 reps_per_group: int = 3, exterior: int = 16):
        super().__init__(model, grid, registry, seeds=seeds, bound=bound)
        self.reps_per_group = int(reps_per_group)
        self.exterior = int(exterior)
        self.dest = None
        self.group = None
        self.n_groups = 0
        self.group_attractor = None

    def map_grid(self) -> np.ndarray:
        g = self.grid
        prop = propagators(self.model)
        t0 = time.perf_counter()
        dest = scm_destinations(*prop.args, *g.kernel_args, self.bound, self.exterior)
        self._tick("map_kernel", t0)
        self.kernel_maps += g.n_cells
        t0 = time.perf_counter()
        group, periodic, _step, gper, ng = scm_solve(dest)
        self._tick("graph", t0)
        t0 = time.perf_counter()
        pc = np.nonzero(periodic)[0]
        pg = group[pc]
        order = np.argsort(pg, kind="stable")
        pc, pg = pc[order], pg[order]
        ids, first, counts = np.unique(pg, return_index=True, return_counts=True)
        reps, rep_group = [], []
        for gid, f, c in zip(ids, first, counts, strict=True):
            k = min(self.reps_per_group, int(c))
            sel = pc[f + (np.arange(k) * c) // k]
            reps.append(sel)
            rep_group.append(np.full(k, gid))
        reps = np.concatenate(reps)
        rep_group = np.concatenate(rep_group)
        self._tick("graph", t0)
        t0 = time.perf_counter()
        if self.seeds is not None and len(self.seeds):
            self.registry.identify(self.seeds)
        idx = self.registry.identify(g.centres(reps))
        self._tick("identify", t0)
        t0 = time.perf_counter()
        gatt = np.full(ng + 1, SINK, dtype=np.int64)
        for gid in ids:
            v = idx[rep_group == gid]
            good = v[v >= 0]
            if len(good):
                gatt[gid] = np.bincount(good).argmax()
            elif np.all(v == DIVERGED):
                gatt[gid] = DIVERGED
        gatt[1] = SINK
        labels = gatt[group].astype(np.int32).reshape(g.shape)
        self.dest, self.group, self.n_groups = dest, group, int(ng - 1)
        self.group_attractor = gatt
        self.labels = labels
        self._tick("graph", t0)
        return labels

    def map_points(self, points) -> np.ndarray:
        if self.labels is None:
            self.map_grid()
        c = self.grid.locate(points)
        out = np.full(len(c), SINK, dtype=np.int64)
        out[c >= 0] = self.labels.ravel()[c[c >= 0]]
        return out


class RecurrenceMapper(AttractorMapper):
    """Exact point mapping with cell bookkeeping (module docstring).

    Parameters
    ----------
    max_iter : periods per initial condition before it is handed to identification.
    att_hits : consecutive periods in one attractor's cells that decide.
    bas_hits : consecutive periods in cells labelled as one basin that decide (0: never; each
        label is then that of the initial condition's own trajectory). Both modes are
        bit-reproducible: basin labels are merged serially in waves.
    discovery : side of the coarse grid that seeds attractor identification.
    """

    name = "recurrence"

    def __init__(self, model, grid, registry=None, *, seeds=None, bound=DEFAULT_BOUND,
                 max_iter: int = 300, att_hits: int = 3, bas_hits: int = 3,
                 discovery: int = 8, strides=(16, 8, 4, 2, 1)):
        super().__init__(model, grid, registry, seeds=seeds, bound=bound)
        self.max_iter = int(max_iter)
        self.att_hits = int(att_hits)
        self.bas_hits = int(bas_hits)
        self.discovery = int(discovery)
        self.strides = tuple(strides)
        self._attr_cell = None
        self._attr_n = -1
        self.basin_cell = None
        self.iterations = None

    def attractor_cells(self) -> np.ndarray:
        """Flat (N,) int32: attractor index of the cells holding attractor points (3 x 3
        neighbourhood), -1 elsewhere or where two attractors claim a cell."""
        if self._attr_cell is not None and self._attr_n == len(self.registry):
            return self._attr_cell
        g = self.grid
        owner = np.full(g.shape, -1, dtype=np.int32)
        clash = np.zeros(g.shape, dtype=bool)
        for a in self.registry:
            c = g.locate(a.points)
            c = c[c >= 0]
            if not len(c):
                continue
            mark = np.zeros(g.shape, dtype=bool)
            i1, i2 = np.divmod(c, g.n2)
            for s1 in (-1, 0, 1):
                for s2 in (-1, 0, 1):
                    mark[np.clip(i1 + s1, 0, g.n1 - 1), np.clip(i2 + s2, 0, g.n2 - 1)] = True
            clash |= mark & (owner >= 0) & (owner != a.index)
            owner[mark & (owner < 0)] = a.index
        owner[clash] = -1
        self._attr_cell = np.ascontiguousarray(owner.ravel())
        self._attr_n = len(self.registry)
        return self._attr_cell

    def _run(self, ics, basin_cell, bas_hits, label_visited):
        prop = propagators(self.model)
        if not len(self.registry):
            self.discover(self.discovery)
        t0 = time.perf_counter()
        lab, it, yend = recurrence_map(*prop.args, np.ascontiguousarray(ics),
                                       *self.grid.kernel_args, self.attractor_cells(),
                                       basin_cell, self.max_iter, self.att_hits, bas_hits,
                                       self.bound, label_visited)
        self._tick("map_kernel", t0)
        self.kernel_maps += int(it.sum())
        lab = lab.astype(np.int64)
        unres = np.nonzero(lab == K_UNRESOLVED)[0]
        if len(unres):
            t0 = time.perf_counter()
            lab[unres] = self.registry.identify(yend[unres])
            self._tick("identify", t0)
        return lab, it

    def map_points(self, points) -> np.ndarray:
        """Labels of arbitrary initial conditions, each from its own exact trajectory."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        empty = np.full(self.grid.n_cells, -1, dtype=np.int32)
        lab, _ = self._run(pts, empty, 0, False)
        return lab

    def map_grid(self) -> np.ndarray:
        g = self.grid
        if not len(self.registry):
            self.discover(self.discovery)
        basin_cell = np.full(g.n_cells, -1, dtype=np.int32)
        labels = np.full(g.n_cells, SINK, dtype=np.int64)
        iters = np.zeros(g.n_cells, dtype=np.int32)
        i1, i2 = np.divmod(np.arange(g.n_cells), g.n2)
        taken = np.zeros(g.n_cells, dtype=bool)
        centres = g.centres()
        for s in self.strides:
            sel = np.nonzero(~taken & (i1 % s == 0) & (i2 % s == 0))[0]
            if not len(sel):
                continue
            taken[sel] = True
            lab, it = self._run(centres[sel], basin_cell, self.bas_hits, self.bas_hits > 0)
            labels[sel] = lab
            iters[sel] = it
            ok = lab >= 0
            basin_cell[sel[ok]] = lab[ok].astype(np.int32)
        self.basin_cell = basin_cell
        self.iterations = iters.reshape(g.shape)
        self.labels = labels.astype(np.int32).reshape(g.shape)
        return self.labels


def make_mapper(method: str, model: GearModel, grid: Grid, registry=None, **options):
    """The mapper of ``method`` ("scm" or "recurrence")."""
    if not isinstance(method, str):
        raise TypeError(f"method must be a string, one of {list(METHODS)}, got {method!r}")
    if method == "scm":
        return SCMMapper(model, grid, registry, **options)
    if method == "recurrence":
        return RecurrenceMapper(model, grid, registry, **options)
    raise ValueError(f"unknown method {method!r}: choose one of {list(METHODS)}")

"""Mappers from initial conditions to attractor labels (the idea of Attractors.jl).

``AttractorMapper`` is the one abstraction that basins, basin fractions, boundary measures and
continuation build on: it owns a model (the seed's ``GearModel`` or any 2-state
``PiecewiseLinearModel``: the map operations are ``geardyn.basins.maps``, compiled kernels for
the gear pair, the exact generic flow otherwise), a cell grid of the window and an
``AttractorRegistry`` (the attractors met so far), and maps

* a whole grid of cell centres (``map_grid`` -> (n1, n2) labels), and
* arbitrary initial conditions (``map_points`` -> (m,) labels)

to attractor indices (>= 0) or the outcomes ``SINK`` (-1: left the window, cell mapping
only), ``DIVERGED`` (-2).  Two implementations:

``SCMMapper``
    Simple cell mapping (Hsu) on a *dynamics window* that holds the initial-condition window
    and the attractors (as Attractors.jl separates the two): attractors are first identified
    from a coarse grid of the window; when their points lie outside it (or more than
    ``SINK_WARN`` of the cells end in the sink) the dynamics window grows (same cell size, at
    most ``DYN_MAX_FACTOR`` times the cells; coarser beyond that), and each window cell gets the
    label of the dynamics cell its centre's exact image lies in.  One exact period map per cell
    centre (images outside the dynamics window followed for up to ``exterior`` periods until
    they re-enter; 0 = Hsu's sink), the cell graph unravelled into periodic groups and domains
    in compiled code; each periodic group is refined with the true map and shooting
    (``AttractorRegistry.identify``), so groups that are pieces of one attractor merge into one
    label and spurious groups are assigned to the attractor their cells really go to.
    The labels are then *certified* (``SCMMapper.certify_labels``): a cell labelled by the
    cell its centre's image lies in inherits that cell's fate, which is wrong when the image
    cell straddles a basin boundary (a cell-size artefact that spreads to every pre-image), so
    the window cells whose chain of image cells meets a boundary cell are followed with the
    exact map (until they converge or lie in a cell whose chain meets none); ``sample`` of the
    remaining cells are followed exactly to their fates, their disagreements bound the error
    of every basin fraction (Clopper-Pearson, ``geardyn.basins.certify``), and when a bound
    exceeds ``tol`` the remaining cells are relabelled with their own fates (or, beyond
    ``exact_limit``, the result says it is not certified); a sink share above ``SINK_WARN``
    is a warning in ``warnings``.
    Arbitrary points get the label of their cell.

``RecurrenceMapper``
    Exact point mapping: each initial condition is iterated with the true map, in parallel,
    until its own trajectory has *converged* to a known attractor: inside the verified trapping
    disc of a periodic attractor's point (``attractors.trapping_radius``), or ``chaos_hits``
    consecutive periods in the fine occupied cells of a chaotic cloud (see
    ``geardyn.kernels.recurrence``); undecided ones are identified by long integration and
    shooting (which may discover new attractors).  No labels are shared between cells, so each
    label is the fate of that cell centre's own trajectory.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod

import numpy as np

from .._checks import as_count, as_real
from ..kernels.cellmap import label_boundary, scm_solve, scm_taint
from ..kernels.recurrence import UNRESOLVED as K_UNRESOLVED
from ..models.gear import GearModel
from ..stroboscopic import DEFAULT_BOUND
from .attractors import CHAOS_HITS, DIVERGED, OUTCOME_NAMES, SINK, AttractorRegistry
from .certify import fraction_errors, rate_interval
from .grid import Grid
from .maps import cell_destinations, cell_images, recurrence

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


#: a sink share of the window above this grows the SCM dynamics window, and is a warning
SINK_WARN = 0.05
#: two label grids of one window agreeing on less than this share: warning (the basin study's
#: SCM-vs-recurrence cross-check)
AGREEMENT_WARN = 0.9
#: cells of the exact certification sample of the SCM labels
CERTIFY_SAMPLE = 2000
#: largest error of a basin fraction that certified labels may have (interval half-width)
CERTIFY_TOL = 0.005
#: confidence of the certification's interval on each fraction error
CERTIFY_CONFIDENCE = 0.95
#: the SCM dynamics grid has at most this many times the cells of the window's grid
DYN_MAX_FACTOR = 4


class SCMMapper(AttractorMapper):
    """Simple cell mapping with attractor refinement by the true map, certified by an exact
    sample (module docstring).

    Parameters
    ----------
    reps_per_group : cells of each periodic group identified with the true map.
    exterior : periods an image outside the dynamics window is followed until it re-enters.
    discovery : side of the coarse grid of the window whose attractors shape the dynamics
        window.
    grow : grow the dynamics window (False: the cell graph lives on the window only).
    max_growth : growth rounds while the sink share exceeds ``SINK_WARN``.
    certify : make the labels right (default): the cells whose cell-graph chain meets a
        boundary cell are followed exactly, a sample certifies the rest, and an uncertified
        grid is relabelled exactly (``certify``).  False: the cell graph's labels as they are
        (not certified; a warning says so).
    sample : cells of the certification sample (followed with the exact map to their fates).
    tol : largest error of any basin fraction that the sample may leave (the half-width of
        its interval at ``confidence``).
    confidence : confidence of the intervals of the fraction errors.
    exact_limit : largest share of the grid that an uncertified grid may have relabelled with
        the exact map; beyond it the labels stay uncertified and a warning says so.
    """

    name = "scm"

    def __init__(self, model, grid, registry=None, *, seeds=None, bound=DEFAULT_BOUND,
                 reps_per_group: int = 3, exterior: int = 16, discovery: int = 8,
                 grow: bool = True, max_growth: int = 3, certify: bool = True,
                 sample: int = CERTIFY_SAMPLE, tol: float = CERTIFY_TOL,
                 confidence: float = CERTIFY_CONFIDENCE, exact_limit: float = 1.0,
                 seed: int = 0):
        super().__init__(model, grid, registry, seeds=seeds, bound=bound)
        self.reps_per_group = int(reps_per_group)
        self.exterior = int(exterior)
        self.discovery = int(discovery)
        self.grow = bool(grow)
        self.max_growth = int(max_growth)
        self.certify = bool(certify)
        self.sample = as_count(sample, "sample", minimum=0)
        self.tol = as_real(tol, "tol")
        if not 0.0 < self.tol < 1.0:
            raise ValueError(f"tol = {self.tol!r} violates the rule 0 < tol < 1")
        self.confidence = as_real(confidence, "confidence")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"confidence = {self.confidence!r} violates the rule "
                             f"0 < confidence < 1")
        self.exact_limit = as_real(exact_limit, "exact_limit")
        if not 0.0 <= self.exact_limit <= 1.0:
            raise ValueError(f"exact_limit = {self.exact_limit!r} violates the rule "
                             f"0 <= exact_limit <= 1")
        self.seed = int(seed)
        self.dynamics = grid
        self.dest = None
        self.group = None
        self.n_groups = 0
        self.group_attractor = None
        self.sample_agreement = float("nan")
        self.relabelled = False
        self.certification: dict = {}
        self.warnings: list[str] = []

    # -- the dynamics window ----------------------------------------------------------------
    def _extent_grid(self, lo1, hi1, lo2, hi2) -> Grid:
        """A grid of the box with the window's cell size (coarser beyond ``DYN_MAX_FACTOR``)."""
        g = self.grid
        n1 = max(2, int(np.ceil((hi1 - lo1) / g.d1)))
        n2 = max(2, int(np.ceil((hi2 - lo2) / g.d2)))
        cap = DYN_MAX_FACTOR * g.n_cells
        if n1 * n2 > cap:
            f = np.sqrt(n1 * n2 / cap)
            n1, n2 = max(2, int(n1 / f)), max(2, int(n2 / f))
        return Grid.make(((lo1, hi1), (lo2, hi2)), (n1, n2))

    def dynamics_grid(self) -> Grid:
        """The window, grown to hold every known attractor's points (with a margin)."""
        g = self.grid
        pts = [a.points for a in self.registry if len(a.points)]
        if not pts:
            return g
        p = np.vstack(pts)
        p = p[np.all(np.isfinite(p), axis=1)]
        m1, m2 = 2 * g.d1, 2 * g.d2
        if len(p) == 0 or (p[:, 0].min() >= g.lo1 + m1 and p[:, 0].max() <= g.hi1 - m1
                           and p[:, 1].min() >= g.lo2 + m2 and p[:, 1].max() <= g.hi2 - m2):
            return g
        span1 = max(p[:, 0].max() - p[:, 0].min(), g.hi1 - g.lo1)
        span2 = max(p[:, 1].max() - p[:, 1].min(), g.hi2 - g.lo2)
        pad1, pad2 = max(m1, 0.05 * span1), max(m2, 0.05 * span2)
        return self._extent_grid(min(g.lo1, p[:, 0].min() - pad1),
                                 max(g.hi1, p[:, 0].max() + pad1),
                                 min(g.lo2, p[:, 1].min() - pad2),
                                 max(g.hi2, p[:, 1].max() + pad2))

    def _grown(self, d: Grid) -> Grid:
        w1, w2 = 0.5 * (d.hi1 - d.lo1), 0.5 * (d.hi2 - d.lo2)
        return self._extent_grid(d.lo1 - w1, d.hi1 + w1, d.lo2 - w2, d.hi2 + w2)

    # -- cell mapping -----------------------------------------------------------------------
    def _scm(self, d: Grid) -> np.ndarray:
        """SCM labels of the cells of the dynamics grid ``d`` (flat)."""
        t0 = time.perf_counter()
        dest = cell_destinations(self.model, d, self.bound, self.exterior)
        self._tick("map_kernel", t0)
        self.kernel_maps += d.n_cells
        t0 = time.perf_counter()
        group, periodic, _step, gper, ng = scm_solve(dest)
        pc = np.nonzero(periodic)[0]
        pg = group[pc]
        order = np.argsort(pg, kind="stable")
        pc, pg = pc[order], pg[order]
        ids, first, counts = np.unique(pg, return_index=True, return_counts=True)
        reps, rep_group = [np.empty(0, dtype=np.int64)], [np.empty(0, dtype=np.int64)]
        for gid, f, c in zip(ids, first, counts, strict=True):
            k = min(self.reps_per_group, int(c))
            reps.append(pc[f + (np.arange(k) * c) // k])
            rep_group.append(np.full(k, gid))
        reps = np.concatenate(reps)
        rep_group = np.concatenate(rep_group)
        self._tick("graph", t0)
        t0 = time.perf_counter()
        idx = self.registry.identify(d.centres(reps))
        self._tick("identify", t0)
        gatt = np.full(ng + 1, SINK, dtype=np.int64)
        for gid in ids:
            v = idx[rep_group == gid]
            good = v[v >= 0]
            if len(good):
                gatt[gid] = np.bincount(good).argmax()
            elif np.all(v == DIVERGED):
                gatt[gid] = DIVERGED
        gatt[1] = SINK
        self.dest, self.group, self.n_groups = dest, group, int(ng - 1)
        self.group_attractor = gatt
        return gatt[group]

    def _window_labels(self, d: Grid, dlab: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Labels of the window's cells from those of the dynamics grid ``d``: each centre
        gets the label of the dynamics cell its exact image lies in (``exterior`` periods
        more while the image is outside).  Returns ``(labels, cell)``: ``cell`` is that
        dynamics cell (-1 where the image stayed outside or diverged)."""
        g = self.grid
        if d == g:
            return dlab, np.where(self.dest < g.n_cells, self.dest, -1)
        t0 = time.perf_counter()
        dest = cell_images(self.model, g, d, self.bound, self.exterior)
        self.kernel_maps += g.n_cells
        inside = dest < d.n_cells
        cell = np.where(inside, dest, -1)
        out = np.where(dest == d.n_cells + 1, DIVERGED, SINK).astype(np.int64)
        out[inside] = dlab[dest[inside]]
        self._tick("map_kernel", t0)
        return out, cell

    def map_grid(self) -> np.ndarray:
        g = self.grid
        self.warnings = []
        t0 = time.perf_counter()
        if self.seeds is not None and len(self.seeds):
            self.registry.identify(self.seeds)
        if self.grow:
            self.discover(self.discovery)
        self._tick("identify", t0)
        d = self.dynamics_grid() if self.grow else g
        for rnd in range(self.max_growth + 1):
            dlab = self._scm(d)
            labels, cell = self._window_labels(d, dlab)
            sink = float(np.mean(labels == SINK))
            if not self.grow or sink <= SINK_WARN or rnd == self.max_growth:
                break
            d = self._grown(d)
        self.dynamics = d
        self.labels = labels.astype(np.int32).reshape(g.shape)
        if self.certify:
            self.certify_labels(dlab, cell)
        else:
            self.certification = {"labels": "cell graph", "certified": False}
            self.warnings.append("the labels are the cell graph's, not certified "
                                 "(certify=False): cells straddling a basin boundary pass "
                                 "their image cell's fate on to their pre-images")
        sink = float(np.mean(self.labels == SINK))
        if sink > SINK_WARN:
            self.warnings.append(
                f"{100 * sink:.1f}% of the cells end in the sink (left the dynamics window "
                f"{_fmt_window(self.dynamics.window)} for more than {self.exterior} periods): "
                f"their attractors are not in the census; widen the window")
        return self.labels

    # -- certification ----------------------------------------------------------------------
    def certify_labels(self, dlab: np.ndarray, cell: np.ndarray) -> None:
        """Make the window's labels right, or say how far they may be wrong.

        1. *Boundary cells*: dynamics cells with a neighbour of another label, or an outcome
           (sink, diverged).  A cell graph labels a cell by the cell its centre's image lies
           in, so a cell whose chain of image cells meets a boundary cell - a cell that may
           straddle a basin boundary, whose centre's fate need not be that of the rest of the
           cell - may inherit the wrong fate (``scm_taint``).  Those window cells are
           followed with the exact map until their trajectory converges to an attractor or
           (after at least one period) lies in a dynamics cell whose chain meets no boundary
           cell (``RecurrenceMapper.map_points_via``).
        2. *Certification*: ``sample`` of the cells labelled by the cell graph (the pool) are
           followed exactly to their fates and take them; the disagreements bound the error
           of every fraction (``geardyn.basins.certify.fraction_errors``).
        3. When an error bound exceeds ``tol`` the rest of the pool is relabelled with its own
           trajectories' fates (all labels exact), unless that is more than ``exact_limit``
           of the grid: then the labels are reported uncertified, with a warning.
        ``self.certification`` records the outcome (see ``geardyn.basins.basins``)."""
        g = self.grid
        n_cells = g.n_cells
        d = self.dynamics
        raw = self.labels.ravel().astype(np.int64)
        flat = raw.copy()
        t0 = time.perf_counter()
        boundary = label_boundary(dlab, d.n1, d.n2)
        taint = scm_taint(self.dest, boundary)
        tainted = np.ones(n_cells, dtype=bool)
        inside = cell >= 0
        tainted[inside] = taint[cell[inside]]
        trusted = np.where(taint, -1, dlab).astype(np.int32)
        exact = RecurrenceMapper(self.model, g, self.registry, bound=self.bound)
        own = np.zeros(n_cells, dtype=bool)  # labels of the cell's own trajectory
        idx = np.nonzero(tainted)[0]
        if len(idx):
            lab, by_cell = exact.map_points_via(g.centres(idx), d, trusted)
            flat[idx] = lab
            own[idx[~by_cell]] = True
        self._tick("boundary_exact", t0)
        # the certification sample, from the cells labelled by the cell graph
        t0 = time.perf_counter()
        pool = np.nonzero(~own)[0]
        n = min(self.sample, len(pool))
        rng = np.random.default_rng(self.seed)
        cells = np.sort(rng.choice(pool, n, replace=False)) if n else pool[:0]
        truth = exact.map_points(g.centres(cells)) if n else np.empty(0, dtype=np.int64)
        before = flat[cells].copy()
        flat[cells] = truth
        own[cells] = True
        k = int(np.sum(truth != before))
        weight = (len(pool) - n) / n_cells
        codes = [a.index for a in self.registry] + [v for v in (SINK, DIVERGED)
                                                    if np.any(flat == v)]
        errors = fraction_errors(before, truth, weight, self.confidence, codes)
        worst = max((max(-lo, hi) for lo, hi in errors.values()), default=0.0)
        certified = worst <= self.tol
        self._tick("sample_check", t0)
        relabel = None if certified else np.nonzero(~own)[0]
        if relabel is not None and len(relabel) <= self.exact_limit * n_cells:
            t0 = time.perf_counter()
            if len(relabel):
                flat[relabel] = exact.map_points(g.centres(relabel))
            own[:] = True
            self._tick("relabel", t0)
        self.kernel_maps += exact.kernel_maps
        self.labels = flat.astype(np.int32).reshape(g.shape)
        exact_share = float(np.mean(own))
        zero = bool(own.all())  # every label is its cell's own trajectory's fate
        self.relabelled = zero
        # the cell graph's agreement with the exact fates: on the sample, or on every cell
        # when there was nothing to sample
        self.sample_agreement = (1.0 - k / n if n else
                                 float(np.mean(raw == flat)) if zero else float("nan"))
        # attractors that the exact fates meet and the cell graph never labelled
        graph_labels = set(np.unique(dlab).tolist())
        lost = sorted({self.registry[int(v)].label for v in np.unique(flat[own])
                       if v >= 0 and int(v) not in graph_labels})
        label_of = {a.index: a.label for a in self.registry}
        self.certification = {
            "labels": "exact" if zero else "cell graph + exact",
            "certified": bool(certified or zero),
            "tol": self.tol,
            "confidence": self.confidence,
            "boundary_cells": float(np.mean(tainted)),
            "exact_cells": exact_share,
            "sample": int(n),
            "pool": int(len(pool)),
            "disagreements": k,
            "disagreement_rate": k / n if n else float("nan"),
            "rate_interval": list(rate_interval(k, n, self.confidence)),
            "fraction_error": {label_of.get(c, OUTCOME_NAMES.get(c, str(c))):
                               ([0.0, 0.0] if zero else [lo, hi])
                               for c, (lo, hi) in errors.items()},
            "max_error": 0.0 if zero else worst,
            "sample_max_error": worst,
            "cell_graph_lost": lost,
        }
        if not (certified or zero):
            self.warnings.append(
                f"the cell-graph labels are not certified: the exact check of {n} of their "
                f"{len(pool)} cells bounds the error of a basin fraction by {worst:.4f} "
                f"(above tol = {self.tol:g} at {100 * self.confidence:g}% confidence), and "
                f"relabelling the remaining {len(relabel)} cells exactly exceeds exact_limit "
                f"= {self.exact_limit:g} of the grid: use method='recurrence', a larger sample "
                f"or a larger exact_limit")

    def map_points(self, points) -> np.ndarray:
        if self.labels is None:
            self.map_grid()
        c = self.grid.locate(points)
        out = np.full(len(c), SINK, dtype=np.int64)
        out[c >= 0] = self.labels.ravel()[c[c >= 0]]
        return out


def _fmt_window(w) -> str:
    return f"(({w[0][0]:.4g}, {w[0][1]:.4g}), ({w[1][0]:.4g}, {w[1][1]:.4g}))"


class RecurrenceMapper(AttractorMapper):
    """Exact point mapping: each label is the fate of the point's own trajectory (module
    docstring).

    Parameters
    ----------
    max_iter : periods per initial condition in the compiled kernel before it is handed to
        identification (long integration and shooting).
    chaos_hits : consecutive periods in the fine occupied cells of a chaotic cloud that decide.
    discovery : side of the coarse grid that seeds attractor identification.
    """

    name = "recurrence"

    def __init__(self, model, grid, registry=None, *, seeds=None, bound=DEFAULT_BOUND,
                 max_iter: int = 300, chaos_hits: int = CHAOS_HITS, discovery: int = 8):
        super().__init__(model, grid, registry, seeds=seeds, bound=bound)
        self.max_iter = int(max_iter)
        self.chaos_hits = int(chaos_hits)
        self.discovery = int(discovery)
        self._targets = None
        self._targets_n = -1
        self.iterations = None
        self.warnings: list[str] = []

    def targets(self):
        """The registry's convergence targets (``AttractorRegistry.recurrence_targets``),
        rebuilt when attractors were added."""
        if self._targets is None or self._targets_n != len(self.registry):
            self._targets = self.registry.recurrence_targets()
            self._targets_n = len(self.registry)
        return self._targets

    def _run(self, ics, cells=None):
        """``(labels, iterations, by_cell)`` of the initial conditions ``ics``; ``cells =
        (grid, cell_lab)`` is a trusted cell grid (``geardyn.basins.maps.recurrence``)."""
        if not len(self.registry):
            self.discover(self.discovery)
        t0 = time.perf_counter()
        tg = self.targets()
        self._tick("identify", t0)
        t0 = time.perf_counter()
        lab, it, yend, by_cell = recurrence(self.model, np.ascontiguousarray(ics), *tg,
                                            self.chaos_hits, self.max_iter, self.bound,
                                            cells=cells)
        self._tick("map_kernel", t0)
        self.kernel_maps += int(it.sum())
        lab = lab.astype(np.int64)
        unres = np.nonzero(lab == K_UNRESOLVED)[0]
        if len(unres):
            t0 = time.perf_counter()
            lab[unres] = self.registry.identify(yend[unres])
            self._tick("identify", t0)
        return lab, it, by_cell

    def map_points_via(self, points, grid: Grid, cell_labels) -> tuple[np.ndarray, np.ndarray]:
        """Labels of the initial conditions, each trajectory followed with the exact map until
        it converges or, after at least one period, lies in a trusted cell of ``grid``
        (``cell_labels`` per flat cell, -1 where not trusted), whose label it takes.
        Returns ``(labels, by_cell)``: ``by_cell`` marks the labels taken from a cell."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        lab, _, by_cell = self._run(pts, cells=(grid, cell_labels))
        return lab, by_cell

    def map_points(self, points) -> np.ndarray:
        """Labels of arbitrary initial conditions, each from its own exact trajectory."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        lab, _, _ = self._run(pts)
        return lab

    def map_grid(self) -> np.ndarray:
        g = self.grid
        if self.seeds is not None and len(self.seeds):
            t0 = time.perf_counter()
            self.registry.identify(self.seeds)
            self._tick("identify", t0)
        lab, it, _ = self._run(g.centres())
        self.iterations = it.reshape(g.shape)
        self.labels = lab.astype(np.int32).reshape(g.shape)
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

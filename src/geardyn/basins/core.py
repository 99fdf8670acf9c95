"""``basins()``: the basins of attraction of a model in a window, with saddles and manifolds."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from .._checks import as_choice
from ..models.gear import GearModel
from .attractors import DIVERGED, SINK, UNRESOLVED, AttractorRegistry
from .grid import Grid, check_resolution, check_window
from .manifolds import project_to_stable_points, sample_manifold, stable_manifolds
from .mappers import METHODS, SINK_WARN, RecurrenceMapper, make_mapper
from .maps import require_planar
from .measures import basin_entropy, fractions
from .result import BasinResult
from .saddles import find_saddles
from .slice import slice_basins

#: a window that holds the attractors of the seed's two coexistence intervals (b = 0.6)
DEFAULT_WINDOW = ((-1.5, 2.5), (-2.0, 2.0))


def check_method(method) -> str:
    return as_choice(method, "method", METHODS)


def exact_mapper(model, grid, registry, **options) -> RecurrenceMapper:
    """A recurrence mapper: its labels are those of each point's own exact trajectory."""
    return RecurrenceMapper(model, grid, registry, **options)


def unstable_targets(mapper, saddle, delta) -> tuple:
    """Attractors that the two branches of the unstable manifold of ``saddle.points[0]`` reach
    (a flip saddle's branches swap every period, so both are followed with the map as is)."""
    p, u = saddle.points[0], saddle.unstable_vectors[0]
    lab = mapper.map_points(np.array([p + delta * u, p - delta * u]))
    return tuple(int(v) for v in lab)


def boundary_fraction(mapper, saddle, window, *, n: int = 60, eps: float, rng) -> float:
    """Share of sampled stable-manifold points whose two sides (``+-eps`` along the normal) go
    to different outcomes (NaN if no manifold point lies in the window).  The sampled points
    are first projected exactly onto the manifold, all at once in compiled code
    (``project_to_stable_points``), and both sides of all points are mapped in one call."""
    pts, nrm = sample_manifold(saddle.manifold, window, n, rng, margin=10 * eps)
    proj, ok = project_to_stable_points(mapper.model, saddle, pts, nrm)
    if not ok.any():
        return float("nan")
    pts = proj[ok]
    nrm = nrm[ok]
    lab = mapper.map_points(np.vstack((pts + eps * nrm, pts - eps * nrm)))
    k = len(pts)
    return float(np.mean(lab[:k] != lab[k:]))


def basins(model: GearModel, window=DEFAULT_WINDOW, resolution=(200, 200), method: str = "scm",
           *, saddles: bool = True, manifolds: bool = True, saddle_periods=None,
           saddle_guesses=None, seeds=None, registry: AttractorRegistry | None = None,
           check_boundary: bool = True, entropy_box: int = 5, mapper_options=None,
           manifold_options=None, seed: int = 0) -> BasinResult:
    """Basins of attraction of ``model`` on a ``resolution`` grid of ``window``.

    Parameters
    ----------
    model : PiecewiseLinearModel
        The ``GearModel`` (its compiled fast path) or any 2-state model (``one_sided_stop``,
        ``impact_pair``, ``MultiHarmonicGear``, a user's model): the same methods, saddles and
        manifolds on the exact generic flow (``geardyn.basins.maps``).  A model with more
        states (or ``mapper_options`` with ``axes`` / ``fixed``) is labelled on a 2-D slice by
        ``geardyn.basins.slice_basins`` (``mapper_options`` go there: ``axes``, ``fixed``,
        ``transient``, ``record``, ``max_periods``, ``tol``) and gives a ``SliceBasins``.
    window : tuple of tuple of float
        ``((y1_min, y1_max), (y2_min, y2_max))`` on the section tau = 0.
    resolution : int or tuple of int
        ``(n1, n2)`` cells (an int for a square grid), each >= 2; grids that would not fit in
        memory are refused before anything is allocated.
    method : str
        ``"scm"`` (simple cell mapping on a dynamics window that holds the attractors, with
        true-map refinement, *certified*: the cells whose chain of image cells meets a
        boundary cell are followed with the exact map, an exact sample of the others bounds
        the error of every basin fraction at 95 % confidence, and a grid whose bound exceeds
        ``tol = 0.005`` is relabelled with each cell's own fate; ``stats["certification"]``
        says how the labels were made and how far they may be wrong) or ``"recurrence"``
        (each cell centre's own trajectory, run until it has converged to an attractor); see
        ``geardyn.basins.mappers``.  Problems the result should not hide (a large sink share,
        uncertified labels) are listed in ``result.warnings``.
    saddles : bool
        Search the saddle orbits in the window.
    manifolds : bool
        Grow the saddles' stable manifolds (every branch of every saddle grown together).
    saddle_periods : sequence of int, optional
        The saddles' periods (default 1, 2 and the periods <= 4 of the attractors found).
    saddle_guesses : array_like, optional
        Extra starting points of the saddle search (e.g. from continuation branches).
    seeds : array_like, optional
        Extra initial conditions for attractor identification (e.g. the previous parameter
        value's attractors).
    registry : AttractorRegistry, optional
        Shares attractors between calls (a parameter sweep of basins).
    check_boundary : bool
        Measure for each saddle the share of manifold points whose two sides go to different
        attractors.
    entropy_box : int
        Box side (cells) of the basin entropy.
    mapper_options : dict, optional
        Options of the mapper (``SCMMapper``: ``certify``, ``sample``, ``tol``,
        ``confidence``, ``exact_limit``, ``exterior``, ...; ``RecurrenceMapper``:
        ``max_iter``, ``chaos_hits``).
    manifold_options : dict, optional
        Options of ``stable_manifolds``.
    seed : int
        The seed of the certification sample.

    Returns
    -------
    BasinResult
        labels per cell, the attractor table with fractions, saddles, outcomes, entropy,
        timings, ``stats`` (``certification`` for SCM) and ``warnings``.

    Raises
    ------
    ValueError, TypeError
        A bad window, resolution, method or model (the message names the rule), or a grid
        above ``max_memory``.

    Examples
    --------
    Interval A of the seed study, where three period-1 orbits coexist:

    >>> import geardyn
    >>> res = geardyn.basins(geardyn.GearModel.seed_study(Omega=0.61),
    ...                      window=((-1.5, 2.5), (-2, 2)), resolution=(24, 24),
    ...                      saddles=False, manifolds=False)
    >>> sorted(a.label for a in res.attractors), round(sum(a.fraction for a in res.attractors), 6)
    (['1-0-0', '1-1-0', '1-1-1'], 1.0)
    """
    if not isinstance(model, GearModel) and (
            getattr(model, "dimension", 2) != 2
            or {"axes", "fixed"} & set(mapper_options or {})):
        return slice_basins(model, window, resolution, **(mapper_options or {}))
    require_planar(model)
    method = check_method(method)
    window = check_window(window)
    resolution = check_resolution(resolution)
    t_start = time.perf_counter()
    grid = Grid.make(window, resolution)
    if registry is None:
        registry = AttractorRegistry(model)
    elif registry.model != model:
        raise ValueError("registry belongs to a different model")
    mapper = make_mapper(method, model, grid, registry, seeds=seeds, **(mapper_options or {}))
    labels = mapper.map_grid()
    timings = dict(mapper.timings)
    stats = {"cells": grid.n_cells, "kernel_maps": mapper.kernel_maps,
             "identify_maps": registry.map_periods}
    warn = list(getattr(mapper, "warnings", []))
    if method == "scm":
        stats["periodic_groups"] = mapper.n_groups
        stats["dynamics_window"] = [list(w) for w in mapper.dynamics.window]
        stats["dynamics_resolution"] = list(mapper.dynamics.shape)
        stats["sample_agreement"] = mapper.sample_agreement
        stats["relabelled_exactly"] = mapper.relabelled
        stats["certification"] = mapper.certification
    # the attractor table of this result
    present = sorted(int(v) for v in np.unique(labels) if v >= 0)
    keys = list(range(len(registry))) + [SINK, DIVERGED, UNRESOLVED]
    fr = fractions(labels, keys)
    atts = []
    for a in registry.attractors:
        f, se, c = fr[a.index]
        atts.append(dataclasses.replace(a, fraction=f, fraction_se=se, n_cells=c))
    stats["attractors_in_grid"] = len(present)
    outcomes = {name: fr[code] for code, name in
                ((SINK, "sink"), (DIVERGED, "diverged"), (UNRESOLVED, "unresolved"))}
    # saddles and their stable manifolds
    found = []
    if saddles:
        t0 = time.perf_counter()
        if saddle_periods is None:
            saddle_periods = sorted({1, 2} | {a.period for a in atts if 0 < a.period <= 4})
        found = find_saddles(model, window, periods=tuple(saddle_periods),
                             guesses=saddle_guesses)
        timings["saddles"] = time.perf_counter() - t0
        exact = exact_mapper(model, grid, registry)
        diag = float(np.hypot(window[0][1] - window[0][0], window[1][1] - window[1][0]))
        rng = np.random.default_rng(seed)
        for s in found:
            s.unstable_targets = unstable_targets(exact, s, 1e-6 * diag)
        if manifolds:
            t0 = time.perf_counter()
            grown = stable_manifolds(model, found, window, **(manifold_options or {}))
            for s, manifold in zip(found, grown, strict=True):
                s.manifold = manifold
            timings["manifolds"] = time.perf_counter() - t0
            if check_boundary:
                t0 = time.perf_counter()
                for s in found:
                    s.boundary_fraction = boundary_fraction(exact, s, window,
                                                            eps=1e-4 * diag, rng=rng)
                timings["boundary_check"] = time.perf_counter() - t0
        # attractors met only by the saddle analysis are not in this grid's table
        for a in registry.attractors[len(atts):]:
            atts.append(dataclasses.replace(a, fraction=0.0, fraction_se=0.0, n_cells=0))
    entropy = basin_entropy(labels, min(entropy_box, *grid.shape))
    timings["total"] = time.perf_counter() - t_start
    if outcomes["diverged"][0] > SINK_WARN:
        warn.append(f"{100 * outcomes['diverged'][0]:.1f}% of the cells diverged "
                    f"(|y| > bound)")
    return BasinResult(model=model, grid=grid, method=method, labels=labels, attractors=atts,
                       saddles=found, outcomes=outcomes, entropy=entropy, timings=timings,
                       stats=stats, warnings=warn)

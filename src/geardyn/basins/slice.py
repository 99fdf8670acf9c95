"""Basins of attraction of any ``PiecewiseLinearModel`` on a 2-D slice of initial conditions.

The initial conditions are the cell centres of a grid over two state coordinates (``axes``)
with the other coordinates fixed (``fixed``); every cell is labelled by the fate of its own
trajectory in the full state space (the generic exact flow):

1. all trajectories are mapped ``transient`` periods, then in batches of ``record`` periods;
   the period of each batch's record is detected with the diagrams' rule;
2. the distinct periodic attractors are refined by shooting (``geardyn.shoot``) from their
   recorded points, merged when they are the same orbit, and kept when stable;
3. chaotic attractors (the gear basins' rule, ``geardyn.basins.attractors``): a run whose
   record shows no period and lies on no known chaotic set is followed ``CHAOS_PERIODS`` more
   periods and its next ``CHAOS_RECORD`` Poincaré points recorded (a copy: the cell's own
   trajectory goes on as before).  When that record still has no period, comes near no known
   periodic orbit, lies on no known set (share below ``CLOUD_MATCH``) and is stationary (the
   ``FineCells`` of each half hold ``CELL_COVERAGE`` of the other half), it is a new
   attractor, labelled ``"chaos"`` when its largest Lyapunov exponent (``lyapunov_flow`` over
   2000 periods, per unit tau) exceeds ``CHAOS_LLE``, else ``"P>max_period"`` (below
   ``-CHAOS_LLE`` it is no set but an orbit not yet converged: shooting with periods
   1..max_period from the record's end may add that stable orbit)
   (``attractors.chaotic_label``; ``#2``, ... for a second one).  Its fine cells live in the
   full d-dimensional state space (a cell of a point is its quantised full state, never a
   projection); the cells around every periodic attractor's points are excluded from them;
4. a cell gets a periodic attractor's label only when its own state lies within ``tol`` of one
   of that orbit's points (its trajectory has converged to it), and a chaotic attractor's label
   when its own trajectory has stayed ``chaos_hits`` consecutive periods in that set's fine
   cells and in no other set's (a state in the cells of two sets counts for neither, so two
   attractors are never merged); cells not yet converged are mapped on up to ``max_periods``;
   the rest stay ``UNRESOLVED`` (or ``DIVERGED``), and their share is reported.

For d = 2 the slice is the whole section; the gear pair's dedicated methods (SCM and the
recurrence method with verified trapping regions, saddles, manifolds) are ``geardyn.basins``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from .. import _checks
from ..diagram.model_diagram import run_period
from ..flow import as_model_states, require_pwl_model, strobe_flow
from ..shooting import characterise_model
from .attractors import CHAOS_HITS, CLOUD_MATCH, DIVERGED, UNRESOLVED, unique_label
from .finecells import FineCells
from .grid import check_resolution, check_window
from .maps import orbit_poincare
from .result import _model_attrs, _model_from_attrs, read_basin_file, write_basin_file
from .slice_attractors import CHAOS_TRIALS, ChaoticAttractor, SliceAttractors, _nearest


@dataclass
class SliceBasins:
    """Labels per cell (``labels[i1, i2]``: index into ``attractors``, or ``UNRESOLVED`` /
    ``DIVERGED``) on the slice ``axes`` with the other coordinates at ``fixed``.  The attractors
    are the stable periodic orbits (``ModelOrbit``) and the ``ChaoticAttractor`` s found, their
    labels distinct (``names``); ``settings`` are the options of ``slice_basins``.  ``save`` /
    ``load`` (``to_dataset`` / ``from_dataset``) write and read it."""

    model: object
    window: tuple
    axes: tuple
    fixed: np.ndarray
    labels: np.ndarray
    attractors: list = field(default_factory=list)
    periods_mapped: int = 0
    settings: dict = field(default_factory=dict)

    @property
    def kinds(self) -> list[str]:
        """``"periodic"`` or ``"chaotic"`` per attractor (the gear basins' ``kind``)."""
        return [attractor_kind(a) for a in self.attractors]

    @property
    def lyapunov(self) -> list[float]:
        """The largest Lyapunov exponent (per unit tau) of each attractor: ``ln|mu|max / (n T)``
        of a periodic orbit (the gear basins' rule), the measured one of a chaotic set."""
        return [attractor_lyapunov(self.model, a) for a in self.attractors]

    @property
    def names(self) -> list[str]:
        """The attractors' labels made distinct: a second attractor with a label another one
        already has is ``label#2`` (then ``#3``, ...; the gear basins' rule,
        ``attractors.unique_label``).  ``slice_basins`` names its attractors so already."""
        taken: set = set()
        out = []
        for a in self.attractors:
            out.append(unique_label(a.label, taken))
            taken.add(out[-1])
        return out

    @property
    def fractions(self) -> dict:
        """Share of the cells per attractor (keyed by ``names``: coexisting attractors with
        equal labels each keep their share), and "unresolved", "diverged"; the shares sum to
        1."""
        n = self.labels.size
        out = {name: float(np.sum(self.labels == k)) / n for k, name in enumerate(self.names)}
        out["unresolved"] = float(np.sum(self.labels == UNRESOLVED)) / n
        out["diverged"] = float(np.sum(self.labels == DIVERGED)) / n
        return out

    def to_dataset(self) -> xr.Dataset:
        """``labels`` over the two slice coordinates (the gear basins' name; int64, -2 diverged,
        -3 unresolved) and the attractor table (dim ``attractor``: ``attractor_label`` (the
        ``names``), ``attractor_kind``, ``attractor_period``, ``attractor_lyapunov``,
        ``attractor_state`` (the state ``y0``), ``attractor_multiplier_re`` / ``_im`` (NaN for a
        chaotic set), ``attractor_points`` (the n section points of an orbit, the recorded cloud
        of a chaotic set; NaN-padded over ``apoint``)).  The attributes say what was computed,
        for ``from_dataset``: the model (``model``, ``model_class``, ``model_<parameter>``,
        ``model_fields``: ``BasinResult``'s), ``method`` = "slice", and as JSON ``window``,
        ``resolution``, ``axes``, ``slice`` (their state names), ``state_names``, ``fixed``,
        ``attractors`` (the names), ``settings`` (``slice_basins``' options), and
        ``periods_mapped``."""
        n1, n2 = self.labels.shape
        (a0, a1), (b0, b1) = self.window
        names = self.model.state_names
        d = len(names)
        na = len(self.attractors)
        states = np.array([np.asarray(a.y0, dtype=float) for a in self.attractors]).reshape(na, d)
        mu = np.full((na, d), complex(np.nan, np.nan))
        pts = [attractor_points(self.model, a) for a in self.attractors]
        apts = np.full((na, max([len(p) for p in pts] + [1]), d), np.nan)
        for k, (a, p) in enumerate(zip(self.attractors, pts, strict=True)):
            apts[k, : len(p)] = p
            if a.multipliers is not None:
                mu[k, : len(a.multipliers)] = a.multipliers
        i, j = self.axes
        attrs = {"model": type(self.model).__name__}
        attrs.update(_model_attrs(self.model))
        attrs.update(method="slice", window=json.dumps([list(w) for w in self.window]),
                     resolution=json.dumps([n1, n2]), axes=json.dumps([int(i), int(j)]),
                     slice=json.dumps([names[i], names[j]]), state_names=json.dumps(list(names)),
                     fixed=json.dumps(np.asarray(self.fixed, dtype=float).tolist()),
                     attractors=json.dumps(self.names), settings=json.dumps(self.settings),
                     periods_mapped=int(self.periods_mapped))
        return xr.Dataset(
            {"labels": ((names[i], names[j]), self.labels,
                        {"description": "attractor index per cell; -2 diverged, -3 unresolved"}),
             "attractor_label": ("attractor", np.array(self.names, dtype=str)),
             "attractor_kind": ("attractor", np.array(self.kinds, dtype=str)),
             "attractor_period": ("attractor", np.array([int(a.period) for a in
                                                         self.attractors], dtype=np.int64)),
             "attractor_lyapunov": ("attractor", np.array(self.lyapunov, dtype=float)),
             "attractor_state": (("attractor", "state"), states),
             "attractor_multiplier_re": (("attractor", "multiplier"), mu.real),
             "attractor_multiplier_im": (("attractor", "multiplier"), mu.imag),
             "attractor_points": (("attractor", "apoint", "state"), apts)},
            coords={names[i]: a0 + (np.arange(n1) + 0.5) * (a1 - a0) / n1,
                    names[j]: b0 + (np.arange(n2) + 0.5) * (b1 - b0) / n2,
                    "state": list(names)},
            attrs=attrs)

    @classmethod
    def from_dataset(cls, ds, model=None) -> SliceBasins:
        """The ``SliceBasins`` that ``to_dataset`` (or ``geardyn basins --method slice``'s
        basins.nc) describes.  ``model``: None rebuilds it from the attributes; a model given
        must be the one stored (class and parameters; a file without model attributes needs
        it).  A periodic attractor is characterised again from its stored state and period
        (``ModelOrbit``: the same multipliers and crossings; ``converged`` True, no Newton
        counts); a chaotic set gets its stored cloud, exponent and state, and its fine cells
        again from the cloud (``FineCells.of_cloud``, the periodic orbits' points excluded:
        the same cells).  A file that lacks what is needed raises ``ValueError`` naming it."""
        attrs = ds.attrs
        model = _slice_model(attrs, model)
        names = list(model.state_names)
        for key in ("window", "fixed"):
            if key not in attrs:
                raise ValueError(f"the slice basins dataset has no {key!r} attribute (written "
                                 f"before it was stored); it cannot be loaded")
        if "axes" in attrs:
            axes = tuple(int(k) for k in json.loads(attrs["axes"]))
        else:  # geardyn basins wrote the labels over the slice coordinates' names
            dims = ds["labels"].dims
            if not all(dim in names for dim in dims):
                raise ValueError(f"the slice basins dataset has no 'axes' attribute and its "
                                 f"labels dims {dims} are not states of {type(model).__name__} "
                                 f"({', '.join(names)})")
            axes = tuple(names.index(dim) for dim in dims)
        window = tuple(tuple(float(v) for v in w) for w in json.loads(attrs["window"]))
        fixed = attrs["fixed"]
        fixed = np.array(json.loads(fixed) if isinstance(fixed, str) else fixed, dtype=float)
        settings = json.loads(attrs.get("settings", "{}"))
        periodic, chaotic = [], []
        kinds = [str(v) for v in ds["attractor_kind"].values]
        for k, kind in enumerate(kinds):
            label = str(ds["attractor_label"].values[k])
            y0 = np.array(ds["attractor_state"].values[k], dtype=float)
            if kind == "periodic":
                orb = characterise_model(model, y0, int(ds["attractor_period"].values[k]))
                periodic.append((k, dataclasses.replace(orb, label=label)))
                continue
            if "attractor_points" not in ds:
                raise ValueError(f"the slice basins dataset has no 'attractor_points' (the "
                                 f"cloud of the chaotic set {label!r}); it cannot be loaded")
            cloud = ds["attractor_points"].values[k]
            cloud = cloud[np.all(np.isfinite(cloud), axis=1)]
            cells = FineCells.of_cloud(cloud)
            if cells is None:
                raise ValueError(f"the stored cloud of the chaotic set {label!r} is not "
                                 f"stationary: its fine cells cannot be rebuilt")
            chaotic.append((k, ChaoticAttractor(label, cloud, cells, float(
                ds["attractor_lyapunov"].values[k]), y0)))
        for _, orb in periodic:
            pts = orbit_poincare(model, orb.y0, int(orb.period))
            chaotic = [(k, dataclasses.replace(c, cells=c.cells.excluding(pts)))
                       for k, c in chaotic]
        attractors = [a for _, a in sorted(periodic + chaotic, key=lambda t: t[0])]
        return cls(model, window, axes, fixed, np.asarray(ds["labels"].values, dtype=np.int64),
                   attractors, int(attrs.get("periods_mapped", 0)), settings)

    def save(self, path) -> Path:
        """Write ``to_dataset`` to ``path``: netCDF (``.nc``) or zarr (``.zarr``), atomically, as
        the gear basins are written (``result.write_basin_file``); returns the path."""
        return write_basin_file(self.to_dataset(), path)

    @classmethod
    def load(cls, path, model=None) -> SliceBasins:
        """Read a file ``save`` (or ``geardyn basins --method slice``) wrote; see
        ``from_dataset`` for ``model``."""
        return cls.from_dataset(read_basin_file(path), model)


def _slice_model(attrs, model):
    """The model of a slice basins dataset: rebuilt from its attributes (``_model_from_attrs``)
    when ``model`` is None, else ``model`` once it is checked to be the one stored."""
    stored = attrs.get("model")
    has_params = "model_class" in attrs or any(k.startswith("model_") for k in attrs)
    if model is None:
        if not has_params:
            raise ValueError(f"the slice basins dataset (model {stored!r}) stores no model "
                             f"parameters: pass the model (model=...)")
        return _model_from_attrs(attrs)
    require_pwl_model(model)
    if stored is not None and stored != type(model).__name__:
        raise ValueError(f"the slice basins dataset is of {stored}, not of the model given "
                         f"({type(model).__name__})")
    for key, value in _model_attrs(model).items():
        if key in attrs and key.startswith("model_") and attrs[key] != value:
            name = key.removeprefix("model_")
            raise ValueError(f"the slice basins dataset has {name} = {attrs[key]}, the model "
                             f"given {name} = {value}")
    return model


def attractor_kind(a) -> str:
    """``"chaotic"`` for a ``ChaoticAttractor``, ``"periodic"`` for a periodic orbit."""
    return "chaotic" if isinstance(a, ChaoticAttractor) else "periodic"


def attractor_lyapunov(model, a) -> float:
    """The largest Lyapunov exponent per unit tau of a slice attractor (``SliceBasins``)."""
    if isinstance(a, ChaoticAttractor):
        return float(a.lyapunov)
    mu = np.max(np.abs(np.asarray(a.multipliers)))
    with np.errstate(divide="ignore"):
        return float(np.log(mu) / (a.period * model.period))


def attractor_points(model, a) -> np.ndarray:
    """The section points of a slice attractor: the n points of a periodic orbit (y0 first),
    the recorded cloud of a chaotic set."""
    if isinstance(a, ChaoticAttractor):
        return a.points
    return orbit_poincare(model, a.y0, int(a.period))


@dataclass(frozen=True)
class SliceProgress:
    """Progress of ``slice_basins`` after a batch of periods: ``done`` of ``total`` cells
    decided (converged or diverged), ``periods`` mapped so far, ``elapsed`` seconds, ``rate``
    (cells decided per second) and ``eta`` (seconds left: the remaining cells at that rate, at
    most the time the remaining periods up to ``max_periods`` take at the mean period rate)."""

    done: int
    total: int
    periods: int
    elapsed: float
    rate: float
    eta: float

    def __str__(self) -> str:
        return (f"{self.done}/{self.total} cells, {self.rate:.3g} cells/s, "
                f"ETA {self.eta:.0f} s ({self.periods} periods)")


def slice_axes(model, axes) -> tuple[int, int]:
    """The two state indices of ``axes``: coordinate names (``model.state_names``, e.g.
    ``("x1", "v1")``) or indices; a ValueError names an unknown name or a bad index."""
    names = list(model.state_names)
    d = model.dimension
    if isinstance(axes, str) or not hasattr(axes, "__len__") or len(axes) != 2:
        raise TypeError(f"axes must be two coordinates (names of {names} or indices), got "
                        f"{axes!r}")
    out = []
    for a in axes:
        if isinstance(a, str):
            if a not in names:
                raise ValueError(f"axes: unknown coordinate {a!r}; {type(model).__name__} has "
                                 f"{names}")
            out.append(names.index(a))
            continue
        try:
            k = _checks.as_count(a, "axes", 0)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"axes must be two coordinates (names of {names} or indices), got "
                            f"{axes!r}") from exc
        out.append(k)
    i, j = out
    if not (0 <= i < d and 0 <= j < d and i != j):
        raise ValueError(f"axes must be two different coordinates of {names} (indices "
                         f"0..{d - 1}), got {axes!r}")
    return i, j


def slice_base(model, fixed) -> np.ndarray:
    """The full state that the slice passes through: ``fixed`` None (zeros), a full state
    (d values), or a mapping ``{name: value}`` of some coordinates (``model.state_names``; the
    others 0); a ValueError names an unknown coordinate."""
    d = model.dimension
    if fixed is None:
        return np.zeros(d)
    if isinstance(fixed, dict):
        names = list(model.state_names)
        base = np.zeros(d)
        for key, value in fixed.items():
            if key not in names:
                raise ValueError(f"fixed: unknown coordinate {key!r}; {type(model).__name__} "
                                 f"has {names}")
            base[names.index(key)] = _checks.as_real(value, f"fixed[{key!r}]")
        return base
    return as_model_states(model, fixed, "fixed")[0][0]


def slice_basins(model, window, resolution=(100, 100), *, axes=(0, 1), fixed=None,
                 transient: int = 200, record: int = 32, max_periods: int = 5000,
                 max_period: int = 16, tol: float = 1e-7,
                 chaos_hits: int = CHAOS_HITS, progress=None) -> SliceBasins:
    """Basins of ``model`` on the slice ``axes`` over ``window`` (see the module docstring).

    Parameters
    ----------
    axes : the two coordinates of the slice, by name (``model.state_names``, e.g.
        ``("x1", "v1")``) or index.
    fixed : the other coordinates: ``{name: value}`` (unnamed ones 0) or a full state (the
        values on the axes are ignored); None: all 0.
    tol : a cell counts as converged to a periodic attractor once its state is within ``tol``
        (max norm, relative to 1 + |y|) of one of the orbit's points; orbits within
        ``1000 tol`` are one (a record's period itself is detected to 1e-6, the diagrams'
        rule).
    progress : None or a callable receiving a ``SliceProgress`` (cells done / total, rate,
        ETA) after the transient and after every batch of ``record`` periods.

    Returns
    -------
    SliceBasins
        A second distinct attractor with a label another has is named ``label#2``, ...
        (``SliceBasins.names``)."""
    require_pwl_model(model)
    window = check_window(window)
    n1, n2 = check_resolution(resolution)
    i, j = slice_axes(model, axes)
    base = slice_base(model, fixed)
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be None or a callable, got {progress!r}")
    transient = _checks.as_count(transient, "transient", 0)
    record = _checks.as_count(record, "record", 4)
    max_periods = _checks.as_count(max_periods, "max_periods", 1)
    max_period = _checks.as_count(max_period, "max_period", 1)
    tol = _checks.as_positive(tol, "tol")
    chaos_hits = _checks.as_count(chaos_hits, "chaos_hits", 1)
    (a0, a1), (b0, b1) = window
    g1 = a0 + (np.arange(n1) + 0.5) * (a1 - a0) / n1
    g2 = b0 + (np.arange(n2) + 0.5) * (b1 - b0) / n2
    states = np.tile(base, (n1 * n2, 1))
    states[:, i] = np.repeat(g1, n2)
    states[:, j] = np.tile(g2, n1)
    labels = np.full(n1 * n2, UNRESOLVED, dtype=np.int64)
    found = SliceAttractors(model, max_period, tol)
    cand = np.full(n1 * n2, -1, dtype=np.int64)  # the chaotic set each run is counting in
    hits = np.zeros(n1 * n2, dtype=np.int64)  # consecutive periods in it
    tried: set[int] = set()
    active = np.arange(n1 * n2)
    done = 0
    x = states
    t_start = time.perf_counter()
    last = max(max_periods, transient + record)

    def report():
        if progress is None:
            return
        elapsed = time.perf_counter() - t_start
        decided = n1 * n2 - int(active.size)
        rate = decided / elapsed if elapsed > 0 else 0.0
        left = active.size / rate if rate > 0 else math.inf
        if done:  # at most the periods left (the last batch may pass max_periods)
            left = min(left, elapsed * max(0, last - done) / done)
        progress(SliceProgress(decided, n1 * n2, int(done), elapsed, rate,
                               0.0 if not active.size else left))

    if transient:
        res = strobe_flow(model, x, transient)
        x, done = res.y, transient
        labels[active[res.status != 0]] = DIVERGED
        report()
    while active.size and done < last:
        res = strobe_flow(model, x, record, record=record)
        done += record
        bad = res.status != 0
        labels[active[bad]] = DIVERGED
        # new periodic attractors from the runs that repeat
        aperiodic = np.zeros(len(active), dtype=bool)
        for k in np.flatnonzero(~bad):
            if _nearest(found.orbit_points, res.y[k], tol) >= 0:
                continue
            n = run_period(res.poincare[k], max_period, 1e-6)
            if n:
                found.add_periodic(res.poincare[k, -1], n)
            else:
                aperiodic[k] = True
        # consecutive periods of each run in the fine cells of one chaotic set
        chaotic = np.full(len(active), -1, dtype=np.int64)
        on_set = np.zeros(len(active))  # share of the record in some set's cells
        if found.chaotic:
            c_, h_ = cand[active], hits[active]
            for p in range(record):
                c, any_set = found.cloud_of(res.poincare[:, p])
                on_set += any_set / record
                h_ = np.where((c >= 0) & (c == c_), h_ + 1, np.where(c >= 0, 1, 0))
                c_ = c
                new = (chaotic < 0) & (h_ >= chaos_hits)
                chaotic[new] = c[new]
            cand[active], hits[active] = c_, h_
        # a new chaotic attractor from a run with no period that lies on no known set
        if len(tried) < CHAOS_TRIALS:
            for k in np.flatnonzero(aperiodic & (chaotic < 0)):
                if active[k] in tried or on_set[k] >= CLOUD_MATCH:
                    continue
                tried.add(int(active[k]))
                found.try_chaotic(res.y[k])
                break
        # label the runs whose own state has converged to a periodic attractor, or whose own
        # trajectory stayed chaos_hits periods in a chaotic set's cells
        hit = np.array([_nearest(found.orbit_points, y, tol) for y in res.y], dtype=np.int64)
        conv = (hit >= 0) & ~bad
        labels[active[conv]] = found.index_periodic(hit[conv])
        stay = ~conv & ~bad & (chaotic >= 0)
        labels[active[stay]] = found.index_chaotic(chaotic[stay])
        keep = ~conv & ~bad & ~stay
        active, x = active[keep], res.y[keep]
        report()
    settings = {"transient": transient, "record": record, "max_periods": max_periods,
                "max_period": max_period, "tol": tol, "chaos_hits": chaos_hits}
    return SliceBasins(model, window, (i, j), base, labels.reshape(n1, n2), found.attractors,
                       done, settings)

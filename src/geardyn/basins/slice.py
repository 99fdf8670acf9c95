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
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from .. import _checks
from ..diagram.model_diagram import run_period
from ..flow import as_model_states, lyapunov_flow, require_pwl_model, strobe_flow
from ..shooting import shoot_model
from .attractors import (
    CHAOS_HITS,
    CHAOS_LLE,
    CLOUD_MATCH,
    DIVERGED,
    UNRESOLVED,
    chaotic_label,
    unique_label,
)
from .grid import check_resolution, check_window
from .result import _model_attrs, _model_from_attrs, read_basin_file, write_basin_file

#: periods a candidate run for a chaotic attractor is followed before its record
CHAOS_PERIODS = 2000
#: Poincaré points recorded of a candidate chaotic attractor (its cloud)
CHAOS_RECORD = 10000
#: periods of the largest Lyapunov exponent of a chaotic attractor (the gear basins' 2000)
CHAOS_LYAPUNOV = 2000
#: candidate runs followed per call (one per batch at most)
CHAOS_TRIALS = 8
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


@dataclass
class ChaoticAttractor:
    """An attractor without a period <= ``max_period`` on a slice (module docstring, step 3).

    label : ``"chaos"`` (largest exponent > ``CHAOS_LLE``) or ``"P>N"``, ``#2``, ... for a
        second one with the same label; lyapunov : its largest Lyapunov exponent per unit tau;
    points : the recorded cloud (CHAOS_RECORD, d) of Poincaré points; y0 : a state on it (the
    last recorded point); cells : its ``FineCells`` in the full state space.  ``period`` is 0
    and ``multipliers`` is None (as for the gear basins' chaotic attractors)."""

    label: str
    points: np.ndarray = field(repr=False)
    cells: FineCells = field(repr=False)
    lyapunov: float
    y0: np.ndarray
    kind: str = "chaotic"
    period: int = 0
    multipliers: None = None
    stable: bool = True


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
        from ..shooting import characterise_model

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


def slice_basins(model, window, resolution=(100, 100), *, axes=(0, 1), fixed=None,
                 transient: int = 200, record: int = 32, max_periods: int = 5000,
                 max_period: int = 16, tol: float = 1e-7,
                 chaos_hits: int = CHAOS_HITS) -> SliceBasins:
    """Basins of ``model`` on the slice ``axes`` over ``window`` (see the module docstring).

    ``tol``: a cell counts as converged to a periodic attractor once its state is within ``tol``
    (max norm, relative to 1 + |y|) of one of the orbit's points; orbits within ``1000 tol`` are
    one (a record's period itself is detected to 1e-6, the diagrams' rule).  A second distinct
    attractor with a label another has is named ``label#2``, ... (``SliceBasins.names``)."""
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
    found = _Attractors(model, max_period, tol)
    cand = np.full(n1 * n2, -1, dtype=np.int64)  # the chaotic set each run is counting in
    hits = np.zeros(n1 * n2, dtype=np.int64)  # consecutive periods in it
    tried: set[int] = set()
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
    settings = {"transient": transient, "record": record, "max_periods": max_periods,
                "max_period": max_period, "tol": tol, "chaos_hits": chaos_hits}
    return SliceBasins(model, window, (i, j), base, labels.reshape(n1, n2), found.attractors,
                       done, settings)


class _Attractors:
    """The attractors met on a slice, in the order found: stable periodic orbits (their points
    in ``orbit_points``) and chaotic sets (``chaotic``: their indices into ``attractors``)."""

    def __init__(self, model, max_period: int, tol: float):
        self.model = model
        self.max_period = max_period
        self.tol = tol
        self.attractors: list = []
        self.orbit_points: list[np.ndarray] = []
        self.periodic: list[int] = []
        self.chaotic: list[int] = []

    def unique_label(self, label: str) -> str:
        """``label``, or ``label#2``, ... when an attractor found before has it."""
        return unique_label(label, {a.label for a in self.attractors})

    def index_periodic(self, k) -> np.ndarray:
        return np.asarray(self.periodic, dtype=np.int64)[k]

    def index_chaotic(self, c) -> np.ndarray:
        return np.asarray(self.chaotic, dtype=np.int64)[c]

    def add_periodic(self, guess, n: int) -> bool:
        """Shoot the n-periodic orbit from ``guess``; keep it when it converges, is stable and
        is new (then its points are excluded from every chaotic set's cells)."""
        orb = shoot_model(self.model, guess, n)
        if not (orb.converged and orb.stable):
            return False
        pts = orbit_poincare(self.model, orb.y0, n)
        if any(_nearest([p], orb.y0, 1e3 * self.tol) >= 0 for p in self.orbit_points):
            return False
        self.periodic.append(len(self.attractors))
        self.attractors.append(dataclasses.replace(orb, label=self.unique_label(orb.label)))
        self.orbit_points.append(pts)
        for c in self.chaotic:
            a = self.attractors[c]
            a.cells = a.cells.excluding(pts)
        return True

    def cloud_of(self, y):
        """``(index, any)``: index (into ``chaotic``) of the one chaotic set whose cells hold
        each state (k, d), -1 where none or more than one does; whether any set's do."""
        inn = np.array([self.attractors[c].cells.contains(y) for c in self.chaotic])
        one = inn.sum(axis=0) == 1
        return np.where(one, np.argmax(inn, axis=0), -1), inn.any(axis=0)

    def on_known_set(self, rec) -> bool:
        """Whether the record (k, d) lies on a known chaotic set (share >= ``CLOUD_MATCH``)."""
        return any(self.attractors[c].cells.share(rec) >= CLOUD_MATCH for c in self.chaotic)

    def try_chaotic(self, y) -> None:
        """Follow a copy of the run at ``y`` for a new attractor (module docstring, step 3)."""
        m = self.model
        res = strobe_flow(m, y, CHAOS_PERIODS + CHAOS_RECORD, record=CHAOS_RECORD)
        if res.status != 0:
            return
        rec = res.poincare
        if _nearest(self.orbit_points, rec[-1], 1e3 * self.tol) >= 0:
            return  # a long transient to a known orbit
        n = run_period(rec[-64:], self.max_period, 1e-6)
        if n:
            self.add_periodic(rec[-1], n)
            return
        if self.on_known_set(rec):
            return
        cells = FineCells.of_cloud(rec)
        if cells is None:
            return  # not stationary: a transient
        for pts in self.orbit_points:
            cells = cells.excluding(pts)
        ex, status = lyapunov_flow(m, rec[-1], CHAOS_LYAPUNOV, 0)
        lle = float(ex[0]) if status == 0 else float("nan")
        if not np.isfinite(lle):
            return
        if lle < -CHAOS_LLE:
            # contracting: an orbit not yet converged (to 1e-6), not a chaotic set
            for n in range(1, self.max_period + 1):
                if self.add_periodic(rec[-1], n):
                    break
            return
        name = self.unique_label(chaotic_label(lle, self.max_period))
        self.chaotic.append(len(self.attractors))
        self.attractors.append(ChaoticAttractor(name, rec, cells, lle, rec[-1].copy()))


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

"""Design maps of a helical pair: response type over pinion speed x backlash, danger zones in
rpm, bifurcation curves, basin robustness (the seed's section 4, in engineering units).

::

    from geardyn.gears import HelicalPair, OperatingPoint
    from geardyn.gears.design import design_map, danger_zones, bifurcation_curves

    pair = HelicalPair.seed_table2()
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=9000.0, backlash_um=8.0,
                        te_amplitude_um=1.5, zeta=0.04, bc_um=10.0)
    dm = design_map(pair, op, rpm=np.linspace(2000, 19000, 171),
                    backlash_um=np.linspace(4, 12, 9), scheduler="local", workers=2)
    zones = danger_zones(design_map(pair, op, rpm=..., backlash_um=[op.backlash_um]))
    print(format_danger_zones(zones))

How a map is computed.  A map is a ``geardyn.diagram`` parameter plane: every backlash value
is one *row*, a multi-initial-condition bifurcation diagram over Omega (the speed axis) computed
by the diagram engine (``make_settings`` / ``compute`` / ``assemble`` / ``summarize_row`` of
``geardyn.diagram``, the same compiled kernels): ``ics`` initial conditions per point (default a
3 x 3 grid in the diagram's default box) plus a run-up and a run-down sweep (each speed starts
from the previous speed's final state, the first from the static equilibrium).  Rows are the
pieces of the scale-out (``geardyn.scaleout``): independent, computed on dask workers (or in
this process), written into a resumable zarr ``ChunkStore`` one row per chunk.  The model is
the seed's one-harmonic ``GearModel`` by default; ``model="geometric"`` (or a
``MultiHarmonicGear``) computes the rows with the stiffness and TE harmonics from the geometry
on the generic flow, with the same initial conditions, sweep starts and classification
(``generic_row_diagram``, ``gear_row_dataset``).

Per point the map holds

* ``response``: class of the dominant attractor (reached by most grid ICs): ``no impact``
  (periodic, permanent contact, p = q = 0), ``single-sided`` (periodic, impacts on the drive
  side only), ``double-sided`` (periodic, back-side impacts q > 0), ``unresolved`` (no
  period <= max_period detected and largest exponent <= the chaos margin: a period above
  ``max_period`` or a transient that has not settled; ``geardyn.diagram.classify``),
  ``chaotic``, ``divergent``; ``worst_response`` the most severe class among all runs;
* ``dominant_label`` (``n-p-q``), ``dominant_period``, ``dominant_fraction`` (basin share over
  the grid ICs), ``n_attractors`` (distinct attractors among all runs: coexistence when > 1),
  ``hysteresis`` (run-up and run-down end on different attractors), ``max_lle`` (largest
  Lyapunov exponent over all runs, per unit tau), ``label_up`` / ``label_down``;
* danger flags ``chaos`` (any run chaotic), ``coexistence``, ``double_sided`` (any run with
  back-side impacts), ``divergent``, and per run the period, impacts, exponent, attractor index
  and y1 extrema (dimension ``run``).

Coordinates: ``b`` and ``Omega`` (dimensions) with ``backlash_um`` (the kind of
``op.backlash_kind``), ``backlash_transverse_um``, ``rpm`` and ``mesh_frequency_hz``; attrs hold
the pair, the operating point, the conventions, the dimensionless groups and the scales.

Bifurcation curves (``bifurcation_curves``): two-parameter tracing by repeated one-parameter
continuation: for each backlash value the period-1 branch (and optionally the period-2
branches born at its period doublings) is continued in Omega with ``geardyn.continuation``;
the located SN, PD, GR and GR-SN points of all rows are the curves' samples in the
(speed, backlash) plane.  Orbits that never touch the back flank do not depend on b other than
by the shift ``y1 -> y1 + db`` (tested in ``tests/test_diagram.py``), so their events are
vertical lines; only events of double-sided orbits move with the backlash.

Danger zones (``danger_zones``): along the speed axis of one row (the design backlash), the
maximal runs of speeds flagged for chaos, coexisting attractors, double-sided impacts or
divergence, merged over the reasons (and over gaps narrower than ``merge_rpm``); each zone
gives the flagged grid speeds and the band to the neighbouring clean speeds (the resolution
uncertainty).

Basin robustness (``basin_robustness``): basins (``geardyn.basins``) at the operating point and
nearby speeds; the fraction of the cells within a box of half width r (in y1 and y2, i.e. r bc
of transmission error and r bc omega_n of velocity) around the desired attractor's Poincare
points that belong to its basin, against r.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import _checks
from ..diagram import census as C
from ..diagram.classify import (
    CHAOS_MARGIN,
    CHAOTIC,
    DIVERGENT,
    PERIOD_TOL,
    PERIODIC,
    UNRESOLVED,
)
from ..diagram.plane import dominant_runs, summarize_row
from ..diagram.sweep import (
    MemorySink,
    assemble,
    check_resources,
    check_values,
    compute,
    engine_fingerprint,
    make_settings,
)
from ..storage import ChunkStore
from .geometry import HelicalPair
from .operating import Conventions, OperatingPoint, Scaling

__all__ = [
    "RESPONSES",
    "DANGER_REASONS",
    "DangerZone",
    "MapAxes",
    "basin_robustness",
    "bifurcation_curves",
    "danger_zones",
    "design_axes",
    "design_map",
    "format_danger_zones",
    "generic_row_diagram",
    "line_danger_zones",
    "report_section",
]

#: response classes in order of severity (codes 0..5)
RESPONSES = ("no impact", "single-sided", "double-sided", "unresolved", "chaotic",
             "divergent")
NO_IMPACT, SINGLE_SIDED, DOUBLE_SIDED, UNRESOLVED_RESPONSE, CHAOS, DIVERGED = range(6)
DANGER_REASONS = ("chaos", "coexistence", "double-sided", "divergent")

#: per-run arrays a row returns (name, dtype)
RUN_VARS = (("period", "i4"), ("p", "i4"), ("q", "i4"), ("lle", "f8"), ("motion", "i1"),
            ("attractor", "i4"), ("response_run", "i1"), ("y1_min", "f8"), ("y1_max", "f8"))
#: per-point arrays a row returns
POINT_VARS = (("response", "i1"), ("worst_response", "i1"), ("dominant_run", "i4"),
              ("dominant_fraction", "f8"), ("n_attractors", "i4"), ("hysteresis", "i1"),
              ("max_lle", "f8"), ("chaotic_fraction", "f8"), ("max_period", "i4"),
              ("chaos", "i1"), ("coexistence", "i1"), ("double_sided", "i1"),
              ("divergent", "i1"))


# -- axes -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MapAxes:
    """The two axes of a design map in both unit systems (all arrays increasing)."""

    scaling: Scaling
    rpm: np.ndarray
    Omega: np.ndarray
    backlash_um: np.ndarray
    b: np.ndarray
    backlash_kind: str
    te_amplitude_um: float
    zeta: float
    base: object = field(repr=False)  # GearModel at (rpm[0], backlash[0])


def _one_of(name_a, a, name_b, b, what):
    if (a is None) == (b is None):
        raise ValueError(f"give exactly one of {name_a}= and {name_b}= (the {what} axis), got "
                         f"{'both' if a is not None else 'neither'}")
    return (name_a, a) if a is not None else (name_b, b)


def design_axes(pair: HelicalPair, op: OperatingPoint, *, rpm=None, omega=None,
                backlash_um=None, b=None, conventions: Conventions | None = None,
                chi: float | None = None, scaling: Scaling | None = None) -> MapAxes:
    """Validate and convert the axes of a map: speeds in rpm or Omega, backlash in um (of
    ``op.backlash_kind``) or b.  Both ends of both axes go through ``Scaling.model``, so the
    unit checks of ``geardyn.gears`` (with their hints) apply.  ``chi`` overrides the pair's
    stiffness fluctuation (e.g. 0 for a study without parametric excitation).  ``scaling``
    (default ``op.scaling(pair, conventions)``) is the map's unit maps, e.g. the loaded
    contact's of a geometric model (``geardyn.gears.te.model_scaling``)."""
    if not isinstance(pair, HelicalPair):
        raise TypeError(f"pair must be a HelicalPair, got {type(pair).__name__}")
    if not isinstance(op, OperatingPoint):
        raise TypeError(f"op must be an OperatingPoint, got {type(op).__name__}")
    sc = op.scaling(pair, conventions) if scaling is None else scaling
    kind, speeds = _one_of("rpm", rpm, "omega", omega, "speed")
    speeds = check_values(np.atleast_1d(np.asarray(speeds, dtype=float))
                          if np.ndim(speeds) == 0 else speeds, kind)
    if kind == "rpm":
        rpm_v = speeds
        om = np.asarray(sc.omega_of_rpm(rpm_v), dtype=float)
    else:
        if speeds[0] <= 0:
            raise ValueError(f"omega must be > 0, got {speeds[0]!r}")
        om = speeds
        rpm_v = np.asarray(sc.rpm_of_omega(om), dtype=float)
    bkind, bl = _one_of("backlash_um", backlash_um, "b", b, "backlash")
    bl = check_values(np.atleast_1d(np.asarray(bl, dtype=float)) if np.ndim(bl) == 0 else bl,
                      bkind)
    if bkind == "backlash_um":
        bl_um = bl
        bv = np.asarray(sc.b_of_backlash(bl_um, op.backlash_kind), dtype=float)
    else:
        bv = bl
        if bv[0] < 0:
            raise ValueError(f"b must be >= 0, got {bv[0]!r}")
        bl_um = np.asarray(sc.backlash_of_b(bv, op.backlash_kind), dtype=float)
    for r in {float(rpm_v[0]), float(rpm_v[-1])}:
        for v in {float(bl_um[0]), float(bl_um[-1])}:
            op.replace(speed_rpm=r, backlash_um=v)  # the field checks, with their hints
            sc.model(r, v, op.te_amplitude_um, op.zeta, backlash_kind=op.backlash_kind,
                     chi=chi)
    base = sc.model(float(rpm_v[0]), float(bl_um[0]), op.te_amplitude_um, op.zeta,
                    backlash_kind=op.backlash_kind, chi=chi)
    return MapAxes(sc, rpm_v, om, bl_um, bv, op.backlash_kind, op.te_amplitude_um, op.zeta,
                   base)


# -- settings -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MapSettings:
    """What determines a design map's numbers (hashed into the store)."""

    base: object  # GearModel
    omega: tuple
    b: tuple
    ics: object
    sweeps: tuple
    transient: int
    record: int
    lle_periods: int
    grid_lle_periods: int | None
    max_period: int
    period_tol: float
    settle_tol: float
    chaos_margin: float
    match_tol: float
    cloud_tol: float
    #: the model the rows are computed with when it is not the seed's ``GearModel`` ``base``
    #: (e.g. ``geometric_model``'s ``MultiHarmonicGear``; ``b`` set per row, ``Omega`` per point)
    model: object = None

    def row(self, j: int):
        """The diagram settings of row ``j`` (backlash ``b[j]``, a diagram over Omega): those of
        the seed's ``GearModel`` ``base``, which also give the initial conditions and sweep
        starts of a generic ``model``'s row."""
        m = self.base.replace(b=float(self.b[j]))
        kw = {"grid": self.ics} if isinstance(self.ics, tuple) and len(self.ics) == 2 and \
            all(isinstance(v, int) for v in self.ics) else {"ics": np.array(self.ics)}
        n = len(self.omega)
        return make_settings(m, "Omega", np.array(self.omega), sweeps=self.sweeps,
                             transient=self.transient, record=self.record,
                             lle_periods=self.lle_periods,
                             grid_lle_periods=self.grid_lle_periods,
                             max_period=self.max_period, period_tol=self.period_tol,
                             settle_tol=self.settle_tol, chunk=min(n, 256),
                             what=f"row {j} of the design map", **kw)

    def row_model(self, j: int):
        """The model of row ``j`` (``model`` if given, else ``base``) at backlash ``b[j]``."""
        return (self.base if self.model is None else self.model).replace(b=float(self.b[j]))

    def store_settings(self) -> dict:
        return {"kind": "geardyn.design_map", "settings": self, "engine": engine_fingerprint()}


def _ics_setting(ics):
    if ics is None:
        return (3, 3)
    if isinstance(ics, int) and not isinstance(ics, bool):
        n = _checks.as_count(ics, "ics", 1)
        return (n, n)
    if np.ndim(ics) == 1 and len(ics) == 2 and all(isinstance(v, (int, np.integer))
                                                    for v in ics):
        return (_checks.as_count(int(ics[0]), "ics[0]", 1),
                _checks.as_count(int(ics[1]), "ics[1]", 1))
    arr, _ = _checks.as_states(ics, "ics")
    return tuple((float(a), float(c)) for a, c in arr)


# -- one row (runs on a worker) -------------------------------------------------------------------
def response_class(period, p, q, motion) -> np.ndarray:
    """Response code (``RESPONSES``) of runs from their period, impacts and motion codes."""
    period = np.asarray(period)
    p = np.asarray(p)
    q = np.asarray(q)
    motion = np.asarray(motion)
    periodic = np.where(q > 0, DOUBLE_SIDED, np.where(p > 0, SINGLE_SIDED, NO_IMPACT))
    out = np.select([motion == PERIODIC, motion == UNRESOLVED, motion == CHAOTIC],
                    [periodic, UNRESOLVED_RESPONSE, CHAOS], DIVERGED)
    return out.astype(np.int8)


def compute_row(rs, chaos_margin: float = CHAOS_MARGIN, match_tol: float = C.MATCH_TOL,
                cloud_tol: float = C.CLOUD_TOL) -> dict:
    """Compute one row (``DiagramSettings`` over Omega) and reduce it to the map's arrays
    (plain numpy, leading axis Omega)."""
    sink = MemorySink()
    compute(rs, sink, None)
    ds = assemble(rs, sink, chaos_margin=chaos_margin, match_tol=match_tol, cloud_tol=cloud_tol)
    return row_arrays(ds, chaos_margin)


def _counts(label: str) -> tuple[int, int]:
    """``(p, q)`` of a gear label ``"n-p-q"`` (``U`` prefix when unstable); (0, 0) otherwise."""
    parts = label.lstrip("U").split("-")
    if len(parts) == 3 and all(v.isdigit() for v in parts):
        return int(parts[1]), int(parts[2])
    return 0, 0


def gear_row_dataset(ds, model, *, grid_lle_periods: int, chaos_margin: float = CHAOS_MARGIN,
                     match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL):
    """A gear-pair model's generic diagram (``geardyn.diagram.model_diagram`` over Omega, state
    ``(y1, y2)``) completed with what a design-map row reads from the gear engine's diagrams:
    ``p`` / ``q`` (drive- and back-flank impacts per cycle, from the ``n-p-q`` labels), the
    largest exponent of every aperiodic, bounded grid run over ``grid_lle_periods`` periods from
    its last recorded state (``geardyn.flow.lyapunov_flow``; the generic diagram computes it for
    the sweeps only; periodic grid runs keep NaN, their class does not need it), the motion codes
    and ``attractor`` (``geardyn.diagram.census.assign_attractors``, the gear engine's census);
    ``y1_min`` / ``y1_max`` are NaN (not recorded by the generic flow).  ``model`` is the
    diagram's base model (``Omega`` is set per value)."""
    from ..diagram.classify import motion_codes
    from ..flow import lyapunov_flow

    ds = ds.copy()
    period = ds["period"].values
    status = ds["status"].values
    lab = ds["label"].values
    lle = ds["lle"].values.copy()
    kind = np.asarray(ds["kind"].values)
    pts = np.ascontiguousarray(ds["poincare"].values[..., :2])
    vals = ds["Omega"].values
    grid = np.flatnonzero(kind == "grid")
    for i, om in enumerate(vals):
        todo = [r for r in grid if period[i, r] == 0 and status[i, r] == 0]
        if not todo:
            continue
        m = model.replace(Omega=float(om))
        for r in todo:
            ex, st = lyapunov_flow(m, pts[i, r, -1], grid_lle_periods, 0)
            lle[i, r] = ex[0] if st == 0 else np.nan
    pq = np.array([[_counts(str(v)) for v in row] for row in lab], dtype=np.int64)
    p, q = pq[..., 0], pq[..., 1]
    motion = motion_codes(period, lle, status, chaos_margin)
    att = np.stack([C.assign_attractors(pts[i], period[i], p[i], q[i], motion[i],
                                        match_tol=match_tol, cloud_tol=cloud_tol)
                    for i in range(vals.size)])
    dims = ds["period"].dims
    from ..diagram.classify import motion_names

    ds["lle"] = (dims, lle)
    ds["p"] = (dims, p)
    ds["q"] = (dims, q)
    ds["attractor"] = (dims, att)
    ds["motion"] = (dims, np.asarray(motion_names(motion), dtype=str))
    ds["y1_min"] = (dims, np.full(period.shape, np.nan))
    ds["y1_max"] = (dims, np.full(period.shape, np.nan))
    if "y2" not in ds:
        ds["y2"] = ds["poincare"].sel(state="y2", drop=True)
    return ds


def compute_generic_row(model, rs, chaos_margin: float = CHAOS_MARGIN,
                        match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL) -> dict:
    """One row computed with a gear-pair ``model`` other than the seed's ``GearModel`` (e.g. a
    ``MultiHarmonicGear``) on the generic flow (``generic_row_diagram``), reduced to the map's
    arrays as ``compute_row`` does."""
    return row_arrays(generic_row_diagram(model, rs, chaos_margin, match_tol, cloud_tol),
                      chaos_margin)


def generic_row_diagram(model, rs, chaos_margin: float = CHAOS_MARGIN,
                        match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL):
    """The diagram over Omega of a gear-pair ``model`` on the generic flow
    (``geardyn.diagram.model_diagram``) with the initial conditions, sweep start, run lengths and
    period rule of the seed's diagram settings ``rs`` (``make_settings``), completed by
    ``gear_row_dataset``."""
    from ..diagram.model_diagram import model_diagram

    starts = set(rs.sweep_start)
    if len(starts) > 1:  # pragma: no cover - the static state does not depend on Omega
        raise ValueError("the generic row needs one sweep start for both sweeps")
    ds = model_diagram(model, "Omega", np.array(rs.values),
                       ics=np.array(rs.ics) if len(rs.ics) else None, sweeps=rs.sweeps,
                       sweep_start=np.array(next(iter(starts))) if starts else None,
                       transient=rs.transient, record=rs.record, lle_periods=rs.lle_periods,
                       max_period=rs.max_period, period_tol=rs.period_tol,
                       chaos_margin=chaos_margin, bound=rs.bound)
    return gear_row_dataset(ds, model, grid_lle_periods=rs.grid_lle_periods,
                            chaos_margin=chaos_margin, match_tol=match_tol, cloud_tol=cloud_tol)


def row_arrays(ds, chaos_margin: float = CHAOS_MARGIN) -> dict:
    """The map's arrays of one row from its 1-D diagram over Omega (the gear engine's, or a
    generic one completed by ``gear_row_dataset``)."""
    sm = summarize_row(ds)
    kind = ds["kind"].values
    period = ds["period"].values
    p = ds["p"].values
    q = ds["q"].values
    att = ds["attractor"].values
    from ..diagram.classify import motion_codes

    motion = motion_codes(period, ds["lle"].values, ds["status"].values, chaos_margin)
    resp = response_class(period, p, q, motion)
    n = period.shape[0]
    dom, dom_frac = dominant_runs(att, kind)  # the attractor summarize_row reports
    dom = dom.astype(np.int32)
    dresp = np.where(dom >= 0, resp[np.arange(n), np.maximum(dom, 0)], DIVERGED)
    ok = motion != DIVERGENT
    out = {
        "period": period.astype(np.int32), "p": p.astype(np.int32), "q": q.astype(np.int32),
        "lle": ds["lle"].values.astype(float), "motion": motion.astype(np.int8),
        "attractor": att.astype(np.int32), "response_run": resp,
        "y1_min": ds["y1_min"].values.astype(float), "y1_max": ds["y1_max"].values.astype(float),
        "response": dresp.astype(np.int8), "worst_response": resp.max(axis=1).astype(np.int8),
        "dominant_run": dom, "dominant_fraction": dom_frac,
        "n_attractors": sm["n_attractors"].astype(np.int32),
        "hysteresis": sm["hysteresis"].astype(np.int8), "max_lle": sm["max_lle"].astype(float),
        "chaotic_fraction": sm["chaotic_fraction"].astype(float),
        "max_period": sm["max_period"].astype(np.int32),
        "chaos": np.any(motion == CHAOTIC, axis=1).astype(np.int8),
        "coexistence": (sm["n_attractors"] > 1).astype(np.int8),
        "double_sided": np.any(ok & (q > 0), axis=1).astype(np.int8),
        "divergent": np.any(~ok, axis=1).astype(np.int8),
    }
    return out


def _row_piece(settings: MapSettings, j: int) -> dict:
    if settings.model is not None:
        return compute_generic_row(settings.row_model(j), settings.row(j),
                                   settings.chaos_margin, settings.match_tol,
                                   settings.cloud_tol)
    return compute_row(settings.row(j), settings.chaos_margin, settings.match_tol,
                       settings.cloud_tol)


# -- the map --------------------------------------------------------------------------------------
def design_map(pair: HelicalPair, op: OperatingPoint, *, rpm=None, omega=None,
               backlash_um=None, b=None, conventions: Conventions | None = None,
               chi: float | None = None, ics=None,
               sweeps=("up", "down"), transient: int = 300, record: int = 64,
               lle_periods: int = 300, grid_lle_periods: int | None = None,
               max_period: int = 16, period_tol: float = PERIOD_TOL, settle_tol: float = 1e-10,
               chaos_margin: float = CHAOS_MARGIN, match_tol: float = C.MATCH_TOL,
               cloud_tol: float = C.CLOUD_TOL, store=None, overwrite: bool = False,
               scheduler="local", workers: int = 2, threads_per_worker: int = 1,
               host: str | None = None, progress=None, check_only: bool = False,
               model="seed", geometry: dict | None = None):
    """Design map of ``pair`` at the load, error and damping of ``op`` over speed x backlash.

    Parameters
    ----------
    rpm / omega : the speed axis (pinion speed [rpm] or Omega; increasing), exactly one.
    backlash_um / b : the backlash axis (um of ``op.backlash_kind``, or b), exactly one.
    chi : override of the pair's stiffness fluctuation (default: the pair's value).
    ics : initial conditions per point: an int n (n x n grid), a pair (n1, n2), or an (m, 2)
        array of states; default 3 x 3 in the diagram's default box.
    sweeps, transient, record, lle_periods, grid_lle_periods, max_period, period_tol,
    settle_tol, chaos_margin, match_tol, cloud_tol : as in ``geardyn.bifurcation_diagram``.
    store : path of a zarr store that makes the map resumable (one row per piece);
        ``overwrite`` replaces a store made with other settings.
    scheduler : ``"local"`` (LocalCluster of ``workers`` x ``threads_per_worker``, loopback),
        ``"serial"`` (this process), a scheduler address or a ``distributed.Client``.
    progress : callable ``(rows_done, n_rows, key)``.
    check_only : validate the settings and check the resources (``geardyn.limits``) only, and
        return None without computing anything.
    model : which model of the pair the map is computed with: ``"seed"`` (default: the seed's
        one-harmonic ``GearModel`` from ``op``, ``chi`` and ``We`` as ``Scaling.model``),
        ``"geometric"`` (``geardyn.gears.te.geometric_model``: the harmonics, with phases, of the
        loaded mesh stiffness and of the kinematic TE from the thin-slice model; ``geometry``
        holds its keyword arguments ``order``, ``modifications``, ``deviations``, ``n_roll``,
        ``n_slices``, ``contact_damping``; ``op.te_amplitude_um`` and ``chi`` are then not used),
        or a ``MultiHarmonicGear`` of this pair and operating point (its ``Wm``, ``zeta`` and
        ``beta_deg`` must be the ``Scaling``'s; ``b`` and ``Omega`` are set by the axes).  A
        model other than the seed's runs on the generic flow (``geardyn.diagram.model_diagram``,
        about two orders of magnitude slower than the seed's fast path) with the same initial
        conditions, sweep starts, run lengths and classification rules (``gear_row_dataset``);
        its ``dte_min_um`` / ``dte_max_um`` are NaN.

    Returns an ``xarray.Dataset`` (see the module docstring); ``attrs["model"]`` says which
    model (``"seed"`` or ``"geometric"``, with ``stiffness`` / ``error`` harmonics for the
    latter).
    """
    from .. import scaleout

    ax = design_axes(pair, op, rpm=rpm, omega=omega, backlash_um=backlash_um, b=b,
                     conventions=conventions, chi=chi)
    generic = _map_model(model, geometry, pair, op, ax, conventions)
    if generic is not None and chi is not None:
        raise ValueError("chi= overrides the seed model's stiffness fluctuation; with "
                         "model='geometric' or a MultiHarmonicGear the stiffness harmonics are "
                         "the model's")
    if generic is not None:  # the model's own unit maps (a geometric model's loaded stiffness)
        from .te import model_scaling

        sc_m = model_scaling(pair, op, generic, conventions)
        if sc_m is not ax.scaling:
            ax = design_axes(pair, op, rpm=ax.rpm, backlash_um=ax.backlash_um,
                             conventions=conventions, scaling=sc_m)
            generic = generic.replace(b=float(ax.b[0]), Omega=float(ax.Omega[0]))
    ics_s = _ics_setting(ics)
    if isinstance(sweeps, str):
        sweeps = (sweeps,)
    settings = MapSettings(model=generic,
        base=ax.base, omega=tuple(float(v) for v in ax.Omega),
        b=tuple(float(v) for v in ax.b), ics=ics_s, sweeps=tuple(sweeps), transient=transient,
        record=record, lle_periods=lle_periods, grid_lle_periods=grid_lle_periods,
        max_period=max_period, period_tol=period_tol, settle_tol=settle_tol,
        chaos_margin=float(chaos_margin), match_tol=float(match_tol),
        cloud_tol=float(cloud_tol))
    s0 = settings.row(0)  # validates every diagram setting before anything starts
    if len(ax.b) > 1:
        settings.row(len(ax.b) - 1)
    n_runs = len(s0.ics) + len(s0.sweeps)
    nb, nx = len(ax.b), len(ax.Omega)
    check_resources(settings.row_model(0), "Omega", s0.values, n_runs, s0.transient, s0.record,
                    max(s0.record, s0.lle_periods, s0.grid_lle_periods), rows=nb,
                    what=f"the design map of {nb} backlash x {nx} speed points")
    if check_only:
        return None
    sink = MemorySink() if store is None else ChunkStore(store, settings.store_settings(),
                                                         overwrite=overwrite)
    for name, dt in RUN_VARS:
        sink.require_array(name, (nb, nx, n_runs), (1, nx, n_runs), dt,
                           dims=("b", "Omega", "run"))
    for name, dt in POINT_VARS:
        sink.require_array(name, (nb, nx), (1, nx), dt, dims=("b", "Omega"))

    def write(key, res):
        j = int(key.split("/")[1])
        for name, _ in RUN_VARS + POINT_VARS:
            sink.write(name, (slice(j, j + 1),), res[name][None])

    pieces = [scaleout.Piece(f"row/{j}", (settings, j)) for j in range(nb)]
    t0 = time.perf_counter()
    stats = scaleout.run_pieces(_row_piece, pieces, sink, write, scheduler=scheduler,
                                workers=workers, threads_per_worker=threads_per_worker,
                                host=host or scaleout.DEFAULT_HOST, progress=progress)
    seconds = time.perf_counter() - t0
    return _assemble_map(ax, settings, s0, sink, op, pair, stats, seconds)


def _map_model(model, geometry, pair, op, ax: MapAxes, conventions):
    """The generic model of ``design_map``'s ``model=`` (None for the seed's ``GearModel``)."""
    from ..models import MultiHarmonicGear
    from .te import geometric_model, model_scaling

    if isinstance(model, str):
        if model not in ("seed", "geometric"):
            raise ValueError(f"model = {model!r} violates the rule model in ('seed', "
                             f"'geometric') or a MultiHarmonicGear")
        if model == "seed":
            if geometry is not None:
                raise ValueError("geometry= applies to model='geometric' only")
            return None
        opts = dict(geometry or {})
        allowed = ("order", "modifications", "deviations", "n_roll", "n_slices",
                   "contact_damping")
        for k in opts:
            if k not in allowed:
                raise ValueError(f"geometry has an unknown key {k!r}; allowed: {allowed}")
        m = geometric_model(pair, op, rpm=float(ax.rpm[0]), conventions=conventions, **opts)
    elif isinstance(model, MultiHarmonicGear):
        if geometry is not None:
            raise ValueError("geometry= applies to model='geometric' only")
        m = model
        own = model_scaling(pair, op, m, conventions).model(
            float(ax.rpm[0]), float(ax.backlash_um[0]), 0.0, op.zeta,
            backlash_kind=op.backlash_kind)
        for name in ("Wm", "zeta", "beta_deg"):
            mine, theirs = getattr(m, name), getattr(own, name)
            if not math.isclose(mine, theirs, rel_tol=1e-9, abs_tol=1e-15):
                raise ValueError(f"model.{name} = {mine!r} is not this operating point's "
                                 f"{name} = {theirs!r} (build the model from the same pair, "
                                 f"op and conventions, e.g. with gears.te.geometric_model)")
    else:
        raise TypeError(f"model must be 'seed', 'geometric' or a MultiHarmonicGear, got "
                        f"{type(model).__name__}")
    return m.replace(b=float(ax.b[0]), Omega=float(ax.Omega[0]))


def _assemble_map(ax: MapAxes, settings: MapSettings, s0, sink, op, pair, stats, seconds):
    import xarray as xr

    from ..diagram.classify import MOTIONS, run_labels

    data = {}
    for name, _ in RUN_VARS:
        data[name] = (("b", "Omega", "run"), np.asarray(sink.read(name)))
    for name, _ in POINT_VARS:
        arr = np.asarray(sink.read(name))
        if name in ("hysteresis", "chaos", "coexistence", "double_sided", "divergent"):
            arr = arr.astype(bool)
        data[name] = (("b", "Omega"), arr)
    per, p, q, mot = (data[k][1] for k in ("period", "p", "q", "motion"))
    labels = run_labels(per, p, q, mot).astype(str)
    data["label"] = (("b", "Omega", "run"), labels)
    dom = data["dominant_run"][1]
    safe = np.maximum(dom, 0)[..., None]
    dl = np.take_along_axis(labels, safe, axis=-1)[..., 0]
    dl = np.where(dom >= 0, dl, "divergent")
    data["dominant_label"] = (("b", "Omega"), dl)
    data["dominant_period"] = (("b", "Omega"),
                               np.where(dom >= 0, np.take_along_axis(per, safe, -1)[..., 0], 0))
    data["motion_name"] = (("b", "Omega", "run"), np.array(MOTIONS)[mot])
    data["response_name"] = (("b", "Omega"), np.array(RESPONSES)[data["response"][1]])
    kinds = ["grid"] * len(s0.ics) + list(s0.sweeps)
    for k in s0.sweeps:
        data[f"label_{k}"] = (("b", "Omega"), labels[..., kinds.index(k)])
    sc = ax.scaling
    # the DTE: displacement from the drive-flank contact position, bc (y1 - b) (issue 22)
    half = np.asarray(ax.b, dtype=float)[:, None, None]
    data["dte_min_um"] = (("b", "Omega", "run"), (data["y1_min"][1] - half) * sc.bc_um)
    data["dte_max_um"] = (("b", "Omega", "run"), (data["y1_max"][1] - half) * sc.bc_um)
    # grid ICs per row (the default box depends on b; sweeps start from the static state)
    from ..diagram.sweep import initial_conditions

    y_start = np.full((len(ax.b), len(kinds), 2), np.nan)
    for j, bj in enumerate(ax.b):
        if isinstance(settings.ics[0], int):
            ic = initial_conditions(ax.base.replace(b=float(bj)), grid=settings.ics)
        else:
            ic = np.array(settings.ics)
        y_start[j, :len(ic)] = ic
    coords = {
        "b": ax.b, "Omega": ax.Omega, "run": np.arange(len(kinds)),
        "kind": ("run", np.array(kinds)), "y1_start": (("b", "run"), y_start[..., 0]),
        "y2_start": (("b", "run"), y_start[..., 1]),
        "backlash_um": ("b", ax.backlash_um),
        "backlash_transverse_um": ("b", np.asarray(sc.transverse_backlash_um(
            ax.backlash_um, ax.backlash_kind), dtype=float)),
        "rpm": ("Omega", ax.rpm),
        "mesh_frequency_hz": ("Omega", np.asarray(sc.mesh_frequency_hz(ax.rpm), dtype=float)),
    }
    ds = xr.Dataset(data, coords=coords)
    units = {"rpm": "rpm", "mesh_frequency_hz": "Hz", "backlash_um": "um",
             "backlash_transverse_um": "um", "dte_min_um": "um", "dte_max_um": "um",
             "max_lle": "1/tau", "lle": "1/tau"}
    for k, u in units.items():
        ds[k].attrs["units"] = u
    ds["backlash_um"].attrs["kind"] = ax.backlash_kind
    ds["response"].attrs["classes"] = list(RESPONSES)
    ds["worst_response"].attrs["classes"] = list(RESPONSES)
    c = sc.conventions
    m = ax.base

    from ..storage import canonical

    ds.attrs.update({
        "title": "geardyn design map", "pair": json.dumps(canonical(pair), sort_keys=True),
        "operating_point": json.dumps(canonical(op), sort_keys=True),
        "conventions": json.dumps(canonical(c), sort_keys=True),
        "torque_Nm": op.torque_Nm, "te_amplitude_um": op.te_amplitude_um, "zeta": op.zeta,
        "bc_um": sc.bc_um, "backlash_kind": ax.backlash_kind, "design_backlash_um":
        op.backlash_um, "Wm": m.Wm, "We": m.We, "chi": m.chi, "beta_deg": m.beta_deg,
        "phi": m.phi, "Km_N_per_m": sc.Km, "me_kg": sc.me, "omega_n_rad_s": sc.omega_n,
        "rpm_resonance": sc.rpm_resonance, "line_load_N_per_mm": sc.line_load,
        "n_ics": len(s0.ics), "sweeps": list(s0.sweeps), "transient": settings.transient,
        "record": settings.record, "lle_periods": settings.lle_periods,
        "grid_lle_periods": s0.grid_lle_periods, "max_period": settings.max_period,
        "chaos_margin": settings.chaos_margin, "responses": list(RESPONSES),
        "scheduler": stats.scheduler, "workers": stats.workers,
        "rows_computed": stats.computed, "rows_skipped": stats.skipped,
        "rows_resubmitted": stats.resubmitted, "compute_seconds": seconds,
        "points": int(len(ax.b) * len(ax.Omega)),
        "model": "seed" if settings.model is None else "geometric",
    })
    g = settings.model
    if g is not None:  # the first harmonics stand for chi, We and phi; all of them listed
        ds.attrs.update({
            "model_class": type(g).__name__, "chi": g.stiffness[0][0] if g.stiffness else 0.0,
            "We": g.error[0][0] if g.error else 0.0, "phi": g.error[0][1] if g.error else 0.0,
            "stiffness": json.dumps([list(h) for h in g.stiffness]),
            "error": json.dumps([list(h) for h in g.error]), "harmonics": len(g.stiffness),
            "stiffness_ratio": float(getattr(g, "stiffness_ratio", 1.0)),
            "error_mean_um": float(getattr(g, "error_mean", 0.0)) * sc.bc_um,
            "contact_damping": int(bool(g.contact_damping))})  # 0 / 1: netCDF has no bool
    return ds


# -- danger zones ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class DangerZone:
    """A speed interval to avoid (or pass quickly) at one backlash.

    ``rpm_lo`` / ``rpm_hi``: the first and last flagged grid speeds; ``band_lo`` / ``band_hi``:
    halfway to the neighbouring clean speeds (the axis ends when flagged up to the end);
    ``reasons``: the flags seen in the zone, with the sub-intervals per reason in ``parts``.
    """

    rpm_lo: float
    rpm_hi: float
    band_lo: float
    band_hi: float
    omega_lo: float
    omega_hi: float
    reasons: tuple
    parts: dict
    n_points: int

    def __str__(self) -> str:
        return (f"{self.rpm_lo:8.0f} - {self.rpm_hi:8.0f} rpm  (band {self.band_lo:.0f} - "
                f"{self.band_hi:.0f}; Omega {self.omega_lo:.3f} - {self.omega_hi:.3f}): "
                + ", ".join(self.reasons))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate(([idx[0]], idx[cuts + 1]))
    ends = np.concatenate((idx[cuts], [idx[-1]]))
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def danger_zones(ds, *, backlash_um: float | None = None, b: float | None = None,
                 reasons=("chaos", "coexistence", "double-sided", "divergent"),
                 merge_rpm: float = 0.0) -> list[DangerZone]:
    """Danger zones in rpm along the speed axis of a design map (see the module docstring).

    The row is the one nearest to ``backlash_um`` (or ``b``; default: the design backlash
    ``ds.attrs["design_backlash_um"]``, or the only row).  ``reasons`` picks the flags;
    zones separated by less than ``merge_rpm`` are merged.
    """
    for r in reasons:
        if r not in DANGER_REASONS:
            raise ValueError(f"unknown danger reason {r!r}; choose from {DANGER_REASONS}")
    if backlash_um is not None and b is not None:
        raise ValueError("give backlash_um= or b=, not both")
    if b is not None:
        j = int(np.argmin(np.abs(ds["b"].values - b)))
    else:
        target = ds.attrs.get("design_backlash_um") if backlash_um is None else backlash_um
        if target is None or ds.sizes["b"] == 1:
            j = 0
        else:
            j = int(np.argmin(np.abs(ds["backlash_um"].values - float(target))))
    row = ds.isel(b=j)
    rpm = row["rpm"].values
    om = row["Omega"].values
    var = {"chaos": "chaos", "coexistence": "coexistence", "double-sided": "double_sided",
           "divergent": "divergent"}
    flags = {r: row[var[r]].values.astype(bool) for r in reasons}
    anyf = np.zeros(rpm.size, dtype=bool)
    for f in flags.values():
        anyf |= f
    runs = _runs(anyf)
    merged: list[list[int]] = []
    for a, c in runs:
        if merged and rpm[a] - rpm[merged[-1][1]] <= merge_rpm:
            merged[-1][1] = c
        else:
            merged.append([a, c])
    zones = []
    n = rpm.size
    for a, c in merged:
        lo = rpm[0] if a == 0 else 0.5 * (rpm[a - 1] + rpm[a])
        hi = rpm[-1] if c == n - 1 else 0.5 * (rpm[c] + rpm[c + 1])
        parts = {}
        for r, f in flags.items():
            sub = f.copy()
            sub[:a] = False
            sub[c + 1:] = False
            pr = [(float(rpm[x]), float(rpm[y])) for x, y in _runs(sub)]
            if pr:
                parts[r] = pr
        zones.append(DangerZone(float(rpm[a]), float(rpm[c]), float(lo), float(hi),
                                float(om[a]), float(om[c]), tuple(parts), parts,
                                int(anyf[a:c + 1].sum())))
    return zones


def line_danger_zones(ds, rpm, *, chaos_margin: float = CHAOS_MARGIN, **kw) -> list[DangerZone]:
    """Danger zones (``danger_zones``, keyword arguments ``kw``) of one 1-D diagram over Omega at
    the pinion speeds ``rpm``: the gear engine's ``bifurcation_diagram`` of a ``GearModel`` or
    ``generic_row_diagram`` of another gear-pair model, reduced as a design-map row
    (``row_arrays``): the same zones a one-backlash ``design_map`` with these runs gives."""
    import xarray as xr

    arr = row_arrays(ds, chaos_margin)
    flags = {k: (("b", "Omega"), np.asarray(arr[k], dtype=bool)[None])
             for k in ("chaos", "coexistence", "double_sided", "divergent")}
    one = xr.Dataset(flags, coords={"b": [0.0], "Omega": ds["Omega"].values,
                                    "rpm": ("Omega", np.asarray(rpm, dtype=float))})
    return danger_zones(one, **kw)


def format_danger_zones(zones, ds=None, *, detail: bool = True) -> str:
    """Printable table of danger zones (with the map's backlash when ``ds`` is given;
    ``detail``: a second line per zone with the speed intervals of each reason)."""
    lines = []
    if ds is not None:
        bl = ds.attrs.get("design_backlash_um")
        lines.append(f"danger zones at backlash {bl:g} um ({ds.attrs.get('backlash_kind')}), "
                     f"torque {ds.attrs.get('torque_Nm'):g} N m, speeds "
                     f"{float(ds['rpm'].min()):.0f}-{float(ds['rpm'].max()):.0f} rpm:")
    if not zones:
        lines.append("  none: single attractor, no chaos, no back-side impacts on the grid")
    for z in zones:
        lines.append(f"  {z}")
        if detail and len(z.parts) > 1:
            lines.append("      " + "; ".join(
                f"{r} " + ", ".join(f"{a:.0f}" if a == b else f"{a:.0f}-{b:.0f}" for a, b in p)
                for r, p in z.parts.items()))
    return "\n".join(lines)


# -- bifurcation curves ---------------------------------------------------------------------------
def _curves_piece(model, omega_lo: float, omega_hi: float, max_period: int) -> list[dict]:
    from ..continuation import continuation, follow_cascade
    from ..continuation.study import period_one_start

    m = model.replace(Omega=float(omega_lo))
    rows = []
    try:
        main = continuation(m, "Omega", period_one_start(m), float(omega_hi))
    except Exception as exc:  # a failed row is reported, not fatal for the map
        return [{"kind": "error", "name": type(exc).__name__, "Omega": math.nan,
                 "period": 1, "label_before": "", "label_after": str(exc)[:200]}]
    branches = [main]
    if max_period > 1:
        try:
            branches += list(follow_cascade(main, max_period=max_period))
        except Exception:  # pragma: no cover - the period-1 curves still stand
            pass
    for br in branches:
        for sp in br.special_points:
            if not (omega_lo <= sp.value <= omega_hi):
                continue
            rows.append({"kind": sp.kind, "name": sp.name, "Omega": float(sp.value),
                         "period": int(sp.period), "label_before": sp.label_before,
                         "label_after": sp.label_after})
    return rows


def bifurcation_curves(pair: HelicalPair, op: OperatingPoint, *, rpm=None, omega=None,
                       backlash_um=None, b=None, conventions: Conventions | None = None,
                       chi: float | None = None, max_period: int = 1, scheduler="serial",
                       workers: int = 2):
    """SN, PD, NS, GR and GR-SN points of the period-1 branch (and, with ``max_period`` >= 2,
    of the branches born at its period doublings) over the speed range, one continuation per
    backlash value (two-parameter tracing by repeated one-parameter continuation).

    Returns an ``xarray.Dataset`` with dimension ``point``: ``kind``, ``name``, ``Omega``,
    ``rpm``, ``b``, ``backlash_um``, ``period``, ``label_before``, ``label_after``.
    Only the ends of the speed axis matter (``rpm`` / ``omega`` may be the map's axis).
    """
    import xarray as xr

    from .. import scaleout

    ax = design_axes(pair, op, rpm=rpm, omega=omega, backlash_um=backlash_um, b=b,
                     conventions=conventions, chi=chi)
    max_period = _checks.as_count(max_period, "max_period", 1)
    lo, hi = float(ax.Omega[0]), float(ax.Omega[-1])
    if hi <= lo:
        raise ValueError("bifurcation_curves needs a speed range (at least two speeds)")
    pieces = [scaleout.Piece(f"b/{j}", (ax.base.replace(b=float(bv)), lo, hi, max_period))
              for j, bv in enumerate(ax.b)]
    out: dict[int, list] = {}
    sink = MemorySink()
    scaleout.run_pieces(_curves_piece, pieces, sink,
                        lambda key, res: out.__setitem__(int(key.split("/")[1]), res),
                        scheduler=scheduler, workers=workers)
    rows = []
    for j in range(len(ax.b)):
        for r in out[j]:
            rows.append({**r, "b": float(ax.b[j]), "backlash_um": float(ax.backlash_um[j])})
    rows.sort(key=lambda r: (r["b"], r["Omega"]))
    sc = ax.scaling
    n = len(rows)

    def col(k, dtype=object):
        return np.array([r[k] for r in rows], dtype=dtype) if n else np.array([], dtype=dtype)

    om = col("Omega", float)
    ds = xr.Dataset(
        {"kind": ("point", col("kind").astype(str)), "name": ("point", col("name").astype(str)),
         "Omega": ("point", om), "rpm": ("point", np.asarray(sc.rpm_of_omega(om), float)),
         "b": ("point", col("b", float)), "backlash_um": ("point", col("backlash_um", float)),
         "period": ("point", col("period", np.int64)),
         "label_before": ("point", col("label_before").astype(str)),
         "label_after": ("point", col("label_after").astype(str))},
        coords={"point": np.arange(n)})
    ds.attrs.update({"method": "repeated one-parameter continuation in Omega per backlash",
                     "max_period": max_period, "omega_range": [lo, hi],
                     "backlash_values_um": [float(v) for v in ax.backlash_um],
                     "b_values": [float(v) for v in ax.b]})
    return ds


# -- basin robustness -----------------------------------------------------------------------------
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
    import xarray as xr

    from ..basins import basins as _basins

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


# -- report ---------------------------------------------------------------------------------------
def report_section(ds, zones, *, curves=None, robustness=None, figures=()) -> str:
    """A short markdown section: the design, the map's content, the danger zones."""
    a = ds.attrs
    lines = ["## Design map and danger zones", ""]
    res = (f"Omega = 1 at {a['rpm_resonance']:.0f} rpm (omega_n = {a['omega_n_rad_s']:.0f} "
           f"rad/s, the speed scale; the linear mesh resonance is at Omega = sqrt(cos beta))")
    if a.get("model", "seed") == "geometric":
        grade = a.get("accuracy_grade")
        flanks = ("perfect flanks" if grade is None or grade == "none" else
                  f"ISO 1328-1 grade-{grade} pitch and profile deviations")
        if "accuracy_grade" not in a:
            flanks = "the flank modifications and deviations it was given"
        lines.append(f"Model: stiffness and transmission error from the geometry "
                     f"({a['model_class']}, geardyn.gears.te.geometric_model: the thin-slice "
                     f"loaded contact with {flanks}), {a['harmonics']} harmonics of the loaded "
                     f"mesh stiffness and of the kinematic TE; mesh stiffness Km "
                     f"{a['Km_N_per_m']:.4g} N/m ({a.get('stiffness_ratio', 1.0):.3f} of the ISO "
                     f"6336-1 value at this load), mean kinematic TE "
                     f"{a.get('error_mean_um', 0.0):.3g} um.")
        st = json.loads(a["stiffness"])
        er = json.loads(a["error"])
        lines.append(f"Operating point: torque {a['torque_Nm']:g} N m, damping ratio "
                     f"{a['zeta']:g}, design backlash {a['design_backlash_um']:g} um "
                     f"({a['backlash_kind']}); bc = {a['bc_um']:g} um (the operating point's "
                     f"transmission-error amplitude is not used: the TE is the geometry's). "
                     f"Dimensionless: Wm = {a['Wm']:.4g}, zeta = {a['zeta']:g}, beta = "
                     f"{a['beta_deg']:.4g} deg, stiffness harmonics chi_j = "
                     f"{', '.join(f'{h[0]:.4g}' for h in st)}, TE harmonics We_j = "
                     f"{', '.join(f'{h[0]:.4g}' for h in er)} (phases in the map's attributes); "
                     f"{res}.")
    else:
        lines.append("Model: the seed's one-harmonic gear-pair model (GearModel).")
        lines.append(f"Operating point: torque {a['torque_Nm']:g} N m, transmission-error "
                     f"amplitude {a['te_amplitude_um']:g} um, damping ratio {a['zeta']:g}, "
                     f"design backlash {a['design_backlash_um']:g} um ({a['backlash_kind']}); "
                     f"bc = {a['bc_um']:g} um. Dimensionless: Wm = {a['Wm']:.4g}, We = "
                     f"{a['We']:.4g}, chi = {a['chi']:.4g}, zeta = {a['zeta']:g}, beta = "
                     f"{a['beta_deg']:.4g} deg; {res}.")
    lines.append("")
    rpm = ds["rpm"].values
    bl = ds["backlash_um"].values
    lines.append(f"Map: {ds.sizes['Omega']} speeds {rpm[0]:.0f}-{rpm[-1]:.0f} rpm x "
                 f"{ds.sizes['b']} backlash values {bl[0]:g}-{bl[-1]:g} um, {a['n_ics']} initial "
                 f"conditions per point plus run-up and run-down sweeps "
                 f"({a['points']} points, {a['compute_seconds']:.1f} s, scheduler "
                 f"{a['scheduler']}).")
    total = ds.sizes["Omega"] * ds.sizes["b"]
    shares = ", ".join(f"{name} {np.mean(ds['response'].values == k) * 100:.0f} %"
                       for k, name in enumerate(RESPONSES)
                       if np.any(ds["response"].values == k))
    lines.append(f"Dominant response over the map: {shares}; coexisting attractors at "
                 f"{int(ds['coexistence'].values.sum())} of {total} points, chaos reachable at "
                 f"{int(ds['chaos'].values.sum())}.")
    lines.append("")
    lines.append(f"Danger zones at the design backlash ({a['design_backlash_um']:g} um):")
    lines.append("")
    if not zones:
        lines.append("none on this grid.")
    else:
        lines.append("| from [rpm] | to [rpm] | band [rpm] | Omega | reasons |")
        lines.append("|---|---|---|---|---|")
        for z in zones:
            lines.append(f"| {z.rpm_lo:.0f} | {z.rpm_hi:.0f} | {z.band_lo:.0f}-{z.band_hi:.0f} "
                         f"| {z.omega_lo:.3f}-{z.omega_hi:.3f} | {', '.join(z.reasons)} |")
    if curves is not None and curves.sizes.get("point", 0):
        lines.append("")
        kinds = {}
        for k in curves["kind"].values:
            kinds[str(k)] = kinds.get(str(k), 0) + 1
        lines.append("Bifurcation curves (continuation of the period-1 branch per backlash): "
                     + ", ".join(f"{v} {k}" for k, v in sorted(kinds.items())) + " points.")
    if robustness is not None:
        lines.append("")
        for r in robustness["rpm"].values:
            row = robustness.sel(rpm=r)
            lines.append(f"Basin robustness at {r:.0f} rpm: desired attractor "
                         f"{str(row['desired'].values) or '-'}, basin share of the window "
                         f"{float(row['basin_fraction']):.2f}, robust radius "
                         f"{float(row['robust_radius']):g} (x bc = "
                         f"{float(row['robust_radius']) * robustness.attrs['bc_um']:.3g} um).")
    if figures:
        lines.append("")
        lines.extend(f"![{f}]({f})" for f in figures)
    lines.append("")
    return "\n".join(lines)

"""Design maps of a helical pair: response type over pinion speed x backlash, danger zones in
rpm, bifurcation curves, basin robustness (the seed's section 4, in engineering units).

::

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
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .. import _checks, scaleout
from ..diagram import census as C
from ..diagram.classify import (
    CHAOS_MARGIN,
    MOTIONS,
    PERIOD_TOL,
    run_labels,
)
from ..diagram.engine import MemorySink, engine_fingerprint
from ..diagram.runlog import attach_run
from ..diagram.settings import check_resources, initial_conditions, make_settings
from ..models import MultiHarmonicGear
from ..storage import ChunkStore, canonical
from .danger import (
    DANGER_REASONS,
    DangerZone,
    danger_zones,
    format_danger_zones,
    line_danger_zones,
)
from .design_axes import MapAxes, design_axes
from .design_basins import basin_robustness
from .design_curves import bifurcation_curves
from .design_report import report_section
from .design_rows import (
    POINT_VARS,
    RESPONSES,
    RUN_VARS,
    compute_generic_row,
    compute_row,
    generic_row_diagram,
    response_class,
)
from .geometry import HelicalPair
from .operating import Conventions, OperatingPoint
from .te import geometric_model, model_scaling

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
    "response_class",
]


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
    ax = design_axes(pair, op, rpm=rpm, omega=omega, backlash_um=backlash_um, b=b,
                     conventions=conventions, chi=chi)
    generic = _map_model(model, geometry, pair, op, ax, conventions)
    if generic is not None and chi is not None:
        raise ValueError("chi= overrides the seed model's stiffness fluctuation; with "
                         "model='geometric' or a MultiHarmonicGear the stiffness harmonics are "
                         "the model's")
    if generic is not None:  # the model's own unit maps (a geometric model's loaded stiffness)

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
    return attach_run(ds, {"scheduler": stats.scheduler, "workers": stats.workers,
                           "rows_computed": stats.computed, "rows_skipped": stats.skipped,
                           "rows_resubmitted": stats.resubmitted, "compute_seconds": seconds})



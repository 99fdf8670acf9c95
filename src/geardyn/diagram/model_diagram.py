"""Brute-force bifurcation diagrams of any ``PiecewiseLinearModel`` (the generic flow).

For every parameter value: the initial conditions ``ics`` and the ``up`` / ``down`` sweeps (each
value starts from the previous value's end state) are mapped ``transient + record`` periods
exactly (``geardyn.flow.strobe_flow``); the last ``record`` Poincaré points are kept, the period
is detected on every pair of state coordinates with the diagrams' rule
(``geardyn.diagram.classify.detect_period``; the run's period is their least common multiple),
the sweeps' largest Lyapunov exponent is averaged over ``lle_periods`` periods
(``geardyn.flow.lyapunov_flow``), and each periodic run is labelled ``n-c1-c2-...`` by the
model's label events over one cycle, an aperiodic bounded run by its motion (``unresolved`` /
``chaotic``, as the gear engine's ``classify.run_labels``), a diverged one ``diverged``.  The
gear pair's own diagram engine
(``geardyn.diagram.sweep``: early settling, census) is its fast path.

With ``store`` the mapped runs are checkpointed in a resumable ``geardyn.storage.ChunkStore``
as they finish: one piece per parameter value for the grid runs, and one per value and sweep
(whose end state, in the piece's metadata, starts the sweep's next value).  A run interrupted
at any moment resumes at its first unfinished piece, and the result is bitwise the one of an
uninterrupted run; the store's chunks are verified by their hashes when it is reopened.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import xarray as xr

from .. import _checks
from .._version import __version__
from ..floquet import is_stable, multipliers
from ..flow import (
    DEFAULT_BOUND,
    as_model_states,
    lyapunov_flow,
    orbit_flow,
    require_pwl_model,
    strobe_flow,
)
from ..shooting import model_label
from ..storage import ChunkStore, canonical
from .census import run_attractors
from .classify import CHAOS_MARGIN, PERIOD_TOL, detect_period, motion_codes, motion_names
from .engine import engine_fingerprint
from .settings import check_values, rest_starts


def run_period(points: np.ndarray, max_period: int, tol: float) -> int:
    """The period of recorded states (m, d): the lcm of the periods of the coordinate pairs
    (0, 1), (2, 3), ... (the last coordinate paired with the first when d is odd); 0 if any
    pair has none."""
    d = points.shape[1]
    cols = list(range(d)) + ([0] if d % 2 else [])
    n = 1
    for a in range(0, len(cols), 2):
        p = detect_period(points[:, [cols[a], cols[a + 1]]], max_period, tol)
        if p == 0:
            return 0
        n = math.lcm(n, p)
    return n if n <= max_period else 0


def model_diagram(model, param: str = "Omega", values=None, *, ics=None,
                  sweeps=("up", "down"), sweep_start=None, transient: int = 300,
                  record: int = 64, lle_periods: int = 0, max_period: int = 32,
                  period_tol: float = PERIOD_TOL, chaos_margin: float = CHAOS_MARGIN,
                  observable: str | None = None, bound: float = DEFAULT_BOUND, store=None,
                  overwrite: bool = False) -> xr.Dataset:
    """Bifurcation diagram of any model over ``param`` = ``values`` (see the module docstring).

    ``ics`` (m, d) initial conditions (default: none; the sweeps only), ``sweep_start`` the
    sweeps' first state (default, as for the gear pair: the model's ``static_equilibrium`` at
    each sweep's first value, the origin where it has none), ``observable`` the state
    coordinate shown as the diagram's main variable (default: the first).  Returns an xarray
    Dataset with dimensions (``param``, ``run``, ``point``, ``state``): ``poincare`` (all
    coordinates), the observable by its name, ``period``, ``label``, ``lle`` (sweeps; NaN for
    grid runs), ``status``, ``motion``, ``attractor`` (index per value, ``run_attractors``) and
    the ``kind`` of each run (grid / up / down).  ``store``: a directory for the resumable
    checkpoint store (see the module docstring; ``overwrite`` starts afresh when it holds other
    settings).
    """
    require_pwl_model(model)
    if values is None:
        raise ValueError("values must be given (the parameter values of the diagram)")
    if param not in model.parameters:
        raise ValueError(f"unknown parameter name {param!r}; the parameters of "
                         f"{type(model).__name__} are {list(model.parameters)}")
    vals = check_values(values)
    d = model.dimension
    names = tuple(model.state_names)
    observable = names[0] if observable is None else observable
    if observable not in names:
        raise ValueError(f"unknown observable {observable!r}; the state coordinates of "
                         f"{type(model).__name__} are {list(names)}")
    grid = np.empty((0, d)) if ics is None else as_model_states(model, ics, "ics")[0]
    sweeps = tuple(sweeps)
    for s in sweeps:
        if s not in ("up", "down"):
            raise ValueError(f"sweeps must be a subset of ('up', 'down'), got {s!r}")
    if sweep_start is None:
        starts = rest_starts(model, param, vals, sweeps)
    else:
        starts = [as_model_states(model, sweep_start, "sweep_start")[0][0]] * len(sweeps)
    transient = _checks.as_count(transient, "transient", 0)
    record = _checks.as_count(record, "record", 1)
    lle_periods = _checks.as_count(lle_periods, "lle_periods", 0)
    max_period = _checks.as_count(max_period, "max_period", 1)
    kinds = ["grid"] * len(grid) + list(sweeps)
    n_runs, n_vals = len(kinds), len(vals)
    poin = np.full((n_vals, n_runs, record, d), np.nan)
    status = np.zeros((n_vals, n_runs), dtype=np.int64)
    lle = np.full((n_vals, n_runs), np.nan)
    models = [model.replace(**{param: float(v)}) for v in vals]
    ck = _Checkpoint(store, overwrite, {
        "kind": "model_diagram", "model": model, "param": param, "values": vals,
        "ics": grid, "sweeps": sweeps, "starts": starts, "transient": transient,
        "record": record, "lle_periods": lle_periods, "bound": bound, "engine": engine()},
        n_vals, len(grid), len(sweeps), record, d)
    for j, m in enumerate(models):
        if len(grid):
            got = ck.grid(j)
            if got is None:
                res = strobe_flow(m, grid, transient + record, record=record, bound=bound)
                got = ck.put_grid(j, res.poincare, res.status)
            poin[j, : len(grid)], status[j, : len(grid)] = got
    for q, kind in enumerate(sweeps):
        col = len(grid) + q
        start = starts[q]
        state = start.copy()
        order = range(n_vals) if kind == "up" else range(n_vals - 1, -1, -1)
        for j in order:
            got = ck.sweep(q, j)
            if got is None:
                res = strobe_flow(models[j], state, transient + record, record=record,
                                  bound=bound)
                exponent = math.nan
                if res.status == 0 and lle_periods:
                    ex, st = lyapunov_flow(models[j], res.y, lle_periods, 0, bound=bound)
                    exponent = ex[0] if st == 0 else math.nan
                got = ck.put_sweep(q, j, res.poincare, int(res.status), exponent, res.y)
            poin[j, col], status[j, col], lle[j, col], end = got
            # a diverged sweep restarts from its first state
            state = start.copy() if status[j, col] != 0 else end
    period = np.zeros((n_vals, n_runs), dtype=np.int64)
    label = np.full((n_vals, n_runs), "", dtype=object)
    for j, m in enumerate(models):
        for i in range(n_runs):
            if status[j, i] != 0:
                label[j, i] = "diverged"
                continue
            n = run_period(poin[j, i], max_period, period_tol)
            period[j, i] = n
            if n:
                _, jac, st, _, _ = orbit_flow(m, poin[j, i, -1], n, log_capacity=0)
                label[j, i] = model_label(m, n, st, is_stable(multipliers(jac)))
    motion = motion_codes(period, lle, np.where(status == 0, 0, 1), chaos_margin)
    # an aperiodic bounded run is labelled by its motion, as the gear engine's run_labels does
    aperiodic = (period == 0) & (status == 0)
    label[aperiodic] = motion_names(motion)[aperiodic]
    attractor = np.stack([run_attractors(poin[j], period[j], label[j], motion[j])
                          for j in range(n_vals)])
    k = names.index(observable)
    return xr.Dataset(
        data_vars={
            "poincare": ((param, "run", "point", "state"), poin),
            observable: ((param, "run", "point"), poin[..., k]),
            "period": ((param, "run"), period),
            "label": ((param, "run"), label.astype(str)),
            "lle": ((param, "run"), lle),
            "status": ((param, "run"), status),
            "attractor": ((param, "run"), attractor),
            "motion": ((param, "run"), np.asarray(motion_names(motion), dtype=str)),
        },
        coords={param: vals, "run": np.arange(n_runs), "kind": ("run", kinds),
                "state": list(names)},
        attrs={"model": type(model).__name__, "param": param, "observable": observable,
               "transient": transient, "record": record, "lle_periods": lle_periods,
               "max_period": max_period, "period_tol": period_tol,
               "chaos_margin": chaos_margin})


def engine() -> str:
    """Digest of the generic flow's numerics (the diagram engine's fingerprint plus the
    generic kernels, the flow front end and this module): part of every store's settings."""
    pkg = Path(__file__).resolve().parent.parent
    h = hashlib.sha256(engine_fingerprint().encode())
    for f in sorted((pkg / "kernels" / "pwl").glob("*.py")) + [pkg / "flow.py",
                                                                Path(__file__)]:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


class _Checkpoint:
    """The pieces of a ``model_diagram`` in a ``ChunkStore`` (or nothing without a store):
    arrays ``grid_poincare`` (values, grid runs, record, d) and ``grid_status``, and per sweep
    ``q`` ``sweep{q}_poincare`` (values, record, d), ``sweep{q}_status``, ``sweep{q}_lle`` and
    ``sweep{q}_end`` (the end state), each chunked by value, so that no two pieces share a
    chunk."""

    def __init__(self, path, overwrite, settings, n_vals, n_grid, n_sweeps, record, d):
        self.store = None
        if path is None:
            return
        settings = canonical({**settings, "geardyn": __version__})
        self.store = st = ChunkStore(path, settings, overwrite=overwrite)
        self.corrupt = list(st.corrupt)
        if n_grid:
            st.require_array("grid_poincare", (n_vals, n_grid, record, d),
                             (1, n_grid, record, d), "f8", np.nan)
            st.require_array("grid_status", (n_vals, n_grid), (1, n_grid), "i8", 0)
        for q in range(n_sweeps):
            st.require_array(f"sweep{q}_poincare", (n_vals, record, d), (1, record, d), "f8",
                             np.nan)
            st.require_array(f"sweep{q}_status", (n_vals,), (1,), "i8", 0)
            st.require_array(f"sweep{q}_lle", (n_vals,), (1,), "f8", np.nan)
            st.require_array(f"sweep{q}_end", (n_vals, d), (1, d), "f8", np.nan)

    def grid(self, j):
        if self.store is None or not self.store.is_done(f"grid/{j}"):
            return None
        return (self.store.read("grid_poincare", j), self.store.read("grid_status", j))

    def put_grid(self, j, poincare, status):
        if self.store is not None:
            self.store.write("grid_poincare", j, poincare)
            self.store.write("grid_status", j, np.asarray(status, dtype=np.int64))
            self.store.mark_done(f"grid/{j}")
        return poincare, status

    def sweep(self, q, j):
        if self.store is None or not self.store.is_done(f"sweep{q}/{j}"):
            return None
        st = self.store
        return (st.read(f"sweep{q}_poincare", j), int(st.read(f"sweep{q}_status", j)),
                float(st.read(f"sweep{q}_lle", j)), st.read(f"sweep{q}_end", j))

    def put_sweep(self, q, j, poincare, status, lle, end):
        end = np.asarray(end, dtype=float)
        if self.store is not None:
            st = self.store
            st.write(f"sweep{q}_poincare", j, poincare)
            st.write(f"sweep{q}_status", j, np.int64(status))
            st.write(f"sweep{q}_lle", j, np.float64(lle))
            st.write(f"sweep{q}_end", j, end)
            st.mark_done(f"sweep{q}/{j}")
        return poincare, status, lle, end

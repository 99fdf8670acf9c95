"""Dense trajectories: exact states on a fine uniform time grid plus the located events.

The propagators are exact for any step, so dense output is simply the map on a finer grid:
``simulate`` builds the propagators with ``samples_per_period`` steps and records every step end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _checks, limits
from .flow import require_pwl_model
from .kernels import layout as L
from .kernels.periodmap import sample_trajectory
from .models.gear import GearModel
from .stroboscopic import DEFAULT_BOUND, propagators, strobe

EVENT_NAMES = {
    L.EV_TURNING: "turning point",
    L.EV_ENTER_CONTACT: "enter contact (y1 = b, upwards)",
    L.EV_LEAVE_CONTACT: "leave contact (y1 = b, downwards)",
    L.EV_ENTER_BACK: "enter back contact (y1 = -b, downwards)",
    L.EV_LEAVE_BACK: "leave back contact (y1 = -b, upwards)",
}


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Exact samples ``y[j] = (y1, y2)(tau[j])`` over ``n_periods`` periods and the event log.

    ``tau`` starts at 0 (the section after the transient) with ``samples_per_period`` samples per
    period.  ``events`` has rows ``(tau, y1, y2, kind)`` with ``kind`` one of ``EVENT_NAMES``;
    crossing rows carry the velocity at the crossing (impact velocity), turning points
    ``y2 = 0``.  ``status`` is 0, or 1 (divergent) / 2 (chattering) with the samples up to that
    point (3: an undeclared region, 4: sliding where it is not supported).  For a model other
    than the gear pair, ``stats`` holds the ``geardyn.flow.FlowStats`` of the dense periods
    (crossings per surface and direction, extrema and grazing distances of the surface
    functions, sticking phases, chatter sequences, sliding phases); None for the gear pair.
    """

    model: GearModel
    tau: np.ndarray
    y: np.ndarray
    events: np.ndarray
    status: int
    samples_per_period: int
    n_periods: int
    stats: object = None

    @property
    def ok(self) -> bool:
        return self.status == L.STATUS_OK

    @property
    def y_end(self) -> np.ndarray:
        return self.y[-1].copy()

    @property
    def poincare(self) -> np.ndarray:
        """States at tau = k T (the stroboscopic points), the initial state first."""
        return self.y[:: self.samples_per_period]


#: bytes held per dense grid step: the states (16), their times (8), the sampled copies (24)
DENSE_BYTES = 48

#: dense grids are large and a sweep uses each once: build them outside the LRU cache
_dense_propagators = propagators.__wrapped__


def simulate(model: GearModel, y0, periods: int = 1, *, samples_per_period: int = 256,
             transient: int = 0, bound: float = DEFAULT_BOUND) -> Trajectory:
    """Integrate ``periods`` periods (after discarding ``transient`` periods) with dense output.

    Returns a ``Trajectory`` sampled ``samples_per_period`` times per period (exact states, not
    interpolated), with every turning point and crossing of ``y1 = +-b`` located.  Any other
    ``PiecewiseLinearModel`` runs on the generic flow; its events are rows ``(tau, kind,
    surface, rate, x_1 .. x_d)`` (``geardyn.flow.EVENT_NAMES``).

    Parameters
    ----------
    model : PiecewiseLinearModel
        ``GearModel`` or any model of ``geardyn.models``.
    y0 : array_like, shape (d,)
        The initial state at ``tau = 0``.
    periods : int
        Periods recorded (>= 1).
    samples_per_period : int
        Dense samples per period (>= 2).
    transient : int
        Periods discarded first (>= 0).
    bound : float
        A trajectory leaving ``|y_i| <= bound`` is divergent.

    Returns
    -------
    Trajectory
        Times ``tau``, states ``y`` (exact at the samples), the located events, status.

    Raises
    ------
    ValueError
        ``y0`` of the wrong shape or not finite; the dense output exceeds ``max_memory``.

    Examples
    --------
    >>> import geardyn
    >>> tr = geardyn.simulate(geardyn.GearModel.seed_study(Omega=0.8), [0.8, 0.0], periods=2,
    ...                       samples_per_period=64)
    >>> tr.y.shape, tr.poincare.shape
    ((129, 2), (3, 2))
    """
    if not _checks.has_fast_path(model):
        return _simulate_model(model, y0, periods, samples_per_period, transient, bound)
    states, single = _checks.as_states(y0)
    if not single:
        raise ValueError(f"y0 must be one state of shape (2,), got shape {np.shape(y0)}")
    periods = _checks.as_count(periods, "periods", 1)
    transient = _checks.as_count(transient, "transient", 0)
    samples_per_period = _checks.as_count(samples_per_period, "samples_per_period", 2)
    # resources, before anything runs: the dense grid is a multiple of the map's grid
    n_map = limits.check_run(model, 1, transient + periods, what="simulate")
    n_dense = samples_per_period * -(-n_map // samples_per_period)
    limits.check_memory(float(periods) * (DENSE_BYTES * n_dense + 32 * 64)
                        + limits.propagator_bytes(n_dense),
                        f"simulate with dense output of {periods} periods x "
                        f"{samples_per_period} samples per period ({n_dense} steps per period)")
    x = states[0]
    if transient:
        res = strobe(model, x, transient, bound=bound)
        if res.status != L.STATUS_OK:
            return Trajectory(model, np.array([0.0]), res.y[None, :], np.empty((0, 4)),
                              int(res.status), samples_per_period, periods)
        x = res.y
    # exact propagators on a grid that is a multiple of the requested sampling
    mult = -(-propagators(model).n_steps // samples_per_period)
    prop = _dense_propagators(model, samples_per_period * mult)
    stride = prop.n_steps // samples_per_period
    capacity = 64 * periods + 64
    while True:
        ys, n_done, st, log = sample_trajectory(*prop.args, np.ascontiguousarray(x), periods,
                                                bound, capacity)
        if int(st[L.ST_NLOG]) <= capacity:
            break
        capacity = int(st[L.ST_NLOG]) + 16
    tau = np.arange(n_done + 1) * prop.h
    return Trajectory(model, tau[::stride], ys[: n_done + 1][::stride], log,
                      int(st[L.ST_STATUS]), samples_per_period, periods)


def _simulate_model(model, y0, periods, samples_per_period, transient, bound) -> Trajectory:
    """``simulate`` for any ``PiecewiseLinearModel`` (dense grid of the generic flow)."""
    from .flow import as_model_states, default_steps, flow_tables, sample_flow, strobe_flow

    require_pwl_model(model)
    states, single = as_model_states(model, y0)
    if not single:
        raise ValueError(f"y0 must be one state of shape ({model.dimension},), got shape "
                         f"{np.shape(y0)}")
    periods = _checks.as_count(periods, "periods", 1)
    transient = _checks.as_count(transient, "transient", 0)
    samples_per_period = _checks.as_count(samples_per_period, "samples_per_period", 2)
    n_dense = samples_per_period * -(-default_steps(model) // samples_per_period)
    limits.check_run(model, 1, transient + periods, n_steps=n_dense, what="simulate")
    limits.check_memory(float(periods) * n_dense * 8.0 * (2 * model.dimension + 1),
                        f"simulate with dense output of {periods} periods x "
                        f"{samples_per_period} samples per period ({n_dense} steps per period)")
    x = states[0]
    if transient:
        res = strobe_flow(model, x, transient, bound=bound)
        if res.status != 0:
            return Trajectory(model, np.array([0.0]), res.y[None, :],
                              np.empty((0, 4 + model.dimension)), int(res.status),
                              samples_per_period, periods)
        x = res.y
    stride = n_dense // samples_per_period
    capacity = 64 * periods + 64
    tab = flow_tables.__wrapped__(model, n_dense)  # large and used once: outside the cache
    while True:
        tau, ys, n_done, stats, log = sample_flow(model, x, periods, bound=bound,
                                                  log_capacity=capacity, tables=tab)
        if log.shape[0] < capacity:
            break
        capacity *= 8
    return Trajectory(model, tau[: n_done + 1][::stride], ys[: n_done + 1][::stride], log,
                      int(stats.status), samples_per_period, periods, stats)

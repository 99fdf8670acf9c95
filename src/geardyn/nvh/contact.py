"""Contact loss against speed: the fraction of time the teeth are apart, on the back flank, and
the impacts per mesh period, from the exact events of ``geardyn.simulate``.

On the mesh coordinate ``x`` with the flanks ``lower < upper`` (``-b, b`` of the gear pair;
``flank_levels``) the motion is in drive contact (``x > upper``), separated (``lower <= x <=
upper``, the teeth apart: contact loss) or in back-side contact (``x < lower``).  The region
changes only at a located crossing of a flank, so over the record ``[0, P T]``

    separation_fraction = sum of the separated intervals / (P T),

and likewise ``back_contact_fraction`` and ``contact_fraction`` (they sum to 1), from the region
of the first sample and the crossing times of the event log (the gear pair's ``enter/leave
contact`` and ``enter/leave back contact`` rows; any other model's ``crossing`` rows of the two
flank surfaces with the sign of their rate).  ``impacts_per_period`` counts the entries into
drive contact (``upper`` crossed upwards), ``back_impacts_per_period`` the entries into back
contact (``lower`` crossed downwards), per excitation (mesh) period.
"""

from __future__ import annotations

import numpy as np

from ..kernels import layout as L
from ..kernels.pwl.flow import EV_CROSSING
from ..models.gear import GearModel
from .observable import flank_levels
from .steady import period_of, speeds_to_omega, start_state, steady_trajectory
from .units import Units

__all__ = ["FIELDS", "FIELD_ATTRS", "contact_fractions", "contact_loss"]

BACK, FREE, CONTACT = 0, 1, 2

#: the fields of ``contact_fractions``, with their Dataset attrs
FIELDS = ("separation_fraction", "back_contact_fraction", "contact_fraction",
          "impacts_per_period", "back_impacts_per_period")
FIELD_ATTRS = {
    "separation_fraction": {"units": "1", "long_name": "contact-loss fraction (teeth apart, "
                            "|x| < b)"},
    "back_contact_fraction": {"units": "1", "long_name": "back-side contact fraction (x < -b)"},
    "contact_fraction": {"units": "1", "long_name": "drive-flank contact fraction (x > b)"},
    "impacts_per_period": {"units": "1/mesh period", "long_name": "drive-flank impacts per "
                           "mesh period"},
    "back_impacts_per_period": {"units": "1/mesh period", "long_name": "back-side impacts per "
                                "mesh period"}}

#: the gear pair's crossing events: kind -> (flank: 0 lower / 1 upper, direction)
_GEAR_KINDS = {L.EV_ENTER_CONTACT: (1, 1), L.EV_LEAVE_CONTACT: (1, -1),
               L.EV_ENTER_BACK: (0, -1), L.EV_LEAVE_BACK: (0, 1)}


def _crossings(traj, index: int, lo: float, hi: float):
    """``(tau, flank, direction)`` of every flank crossing in the trajectory's event log."""
    ev = traj.events
    if ev.size == 0:
        return np.empty(0), np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    if isinstance(traj.model, GearModel):
        kinds = ev[:, 3].astype(np.int64)
        keep = np.isin(kinds, list(_GEAR_KINDS))
        fl = np.array([_GEAR_KINDS[k][0] for k in kinds[keep]], dtype=np.int64)
        dr = np.array([_GEAR_KINDS[k][1] for k in kinds[keep]], dtype=np.int64)
        return ev[keep, 0], fl, dr
    desc = traj.model.description
    e = np.zeros(traj.model.dimension)
    e[index] = 1.0
    flank_of = {}
    for i in range(desc.n_surfaces):
        n = desc.normals[i]
        if np.array_equal(n, e) or np.array_equal(n, -e):
            level = float(desc.offsets[i] * n[index])
            flank_of[i] = (1 if level == hi else 0, float(n[index]))
    rows = ev[(ev[:, 1].astype(np.int64) == EV_CROSSING)
              & np.isin(ev[:, 2].astype(np.int64), list(flank_of))]
    fl = np.array([flank_of[int(s)][0] for s in rows[:, 2]], dtype=np.int64)
    # the rate is of n . x - c: its sign times the normal's sign is the direction of x
    dr = np.array([int(np.sign(r) * flank_of[int(s)][1]) for s, r in rows[:, 2:4]],
                  dtype=np.int64)
    keep = dr != 0  # a tangency (rate 0) touches the flank without changing the region
    return rows[keep, 0], fl[keep], dr[keep]


def contact_fractions(traj, index: int = 0) -> dict:
    """The exact time fractions and impact counts of a ``geardyn.simulate`` trajectory on the
    mesh coordinate ``index`` (see the module docstring): ``separation_fraction``,
    ``back_contact_fraction``, ``contact_fraction``, ``impacts_per_period``,
    ``back_impacts_per_period``.

    Raises
    ------
    ValueError
        the coordinate lacks two flank surfaces (``flank_levels``), or the trajectory failed.
    """
    model = traj.model
    lo, hi = flank_levels(model, index)
    if traj.status != 0:
        raise ValueError(f"the trajectory failed (status {traj.status}): no contact fractions")
    total = traj.n_periods * model.period
    x0 = float(traj.y[0, index])
    region = CONTACT if x0 > hi else (BACK if x0 < lo else FREE)
    times = np.zeros(3)
    t_prev = 0.0
    tau, flank, direction = _crossings(traj, index, lo, hi)
    order = np.argsort(tau, kind="stable")
    impacts = back = 0
    for t, f, d in zip(tau[order], flank[order], direction[order], strict=True):
        times[region] += t - t_prev
        t_prev = t
        if f == 1:
            region = CONTACT if d > 0 else FREE
            impacts += d > 0
        else:
            region = BACK if d < 0 else FREE
            back += d < 0
    times[region] += total - t_prev
    frac = times / total
    return {"separation_fraction": float(frac[FREE]), "back_contact_fraction": float(frac[BACK]),
            "contact_fraction": float(frac[CONTACT]),
            "impacts_per_period": impacts / traj.n_periods,
            "back_impacts_per_period": back / traj.n_periods}


def contact_loss(model, *, rpm=None, Omega=None, scaling=None, periods: int = 32,
                 transient: int = 300, samples_per_period: int = 16, y0=None,
                 sweep: bool = True, progress=None):
    """Contact-loss fraction, back-side contact fraction and impacts per mesh period against
    speed (the speeds in the order given).

    Parameters
    ----------
    model : ``geardyn.GearModel`` or any model with two flank surfaces on its first coordinate.
    rpm, Omega : the speeds, exactly one (``rpm`` needs ``scaling``).
    scaling : a ``geardyn.gears.Scaling`` (physical speed axis), or None.
    periods, transient : recorded and discarded periods per speed.
    samples_per_period : dense samples per period (the fractions come from the events, exact
        for any sampling; the samples only serve the state carried to the next speed).
    y0 : the first speed's start state (default the static equilibrium).
    sweep : True: each speed starts from the previous speed's end state (a quasi-static
        run-up when the speeds ascend); False: every speed from ``y0``.
    progress : optional callable ``progress(done, total)``.

    Returns
    -------
    xarray.Dataset
        over ``speed`` (coord ``rpm`` or ``Omega``, and ``Omega``): the ``contact_fractions``
        fields, ``period`` (0: none detected up to 16) and ``status`` (0 ok; NaN fields where
        the trajectory failed, and the next speed restarts from ``y0``).

    Raises
    ------
    ValueError
        a speed <= 0, both or neither of ``rpm`` / ``Omega``, a model without flanks.

    Examples
    --------
    >>> import geardyn
    >>> from geardyn.nvh import contact_loss
    >>> ds = contact_loss(geardyn.GearModel.seed_study(b=0.6), Omega=[0.3, 0.5], periods=4)
    >>> ds.separation_fraction.values.tolist()
    [0.0, 0.0]
    """
    import xarray as xr

    units = Units.of(scaling)
    flank_levels(model, 0)
    speed, om = speeds_to_omega(rpm, Omega, units)
    out = {n: np.full(speed.size, np.nan) for n in FIELDS}
    period = np.zeros(speed.size, dtype=np.int64)
    status = np.zeros(speed.size, dtype=np.int64)
    state = start_state(model, y0)
    for i, w in enumerate(om):
        _, tr = steady_trajectory(model, float(w), state if sweep else start_state(model, y0),
                                  periods=periods, transient=transient,
                                  samples_per_period=samples_per_period)
        status[i] = tr.status
        if tr.status == 0:
            for k, v in contact_fractions(tr).items():
                out[k][i] = v
            period[i] = period_of(tr)
            state = tr.y_end
        else:
            state = start_state(model, y0)
        if progress is not None:
            progress(i + 1, speed.size)
    data = {n: ("speed", out[n], FIELD_ATTRS[n]) for n in FIELDS}
    data["period"] = ("speed", period, {"units": "mesh periods", "long_name": "detected period "
                                        "(0: none up to 16)"})
    data["status"] = ("speed", status, {"long_name": "trajectory status (0 ok)"})
    coords = {"Omega": ("speed", om, {"units": "1", "long_name": "mesh frequency ratio"})}
    if units.physical:
        coords["rpm"] = ("speed", speed, units.speed_attrs)
        coords["mesh_frequency"] = ("speed", units.mesh_frequency(om),
                                    {"units": "Hz", "long_name": "mesh frequency"})
    return xr.Dataset(data, coords=coords,
                      attrs={**units.attrs(), "periods": int(periods),
                             "transient": int(transient), "sweep": int(bool(sweep))})

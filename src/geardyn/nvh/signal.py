"""The dense signal of a run-up: every excitation period of a ``geardyn.run_up`` transient
sampled exactly, uniformly in the mesh angle.

``run_up`` integrates period k (start ``tau_k``, length ``T_k = 2 pi / Omega_k``) at the fixed
mean frequency ``Omega_k`` from the state ``states[k]`` and keeps only per-period outputs.  Here
each period is integrated again from ``states[k]`` with ``geardyn.simulate`` at ``Omega_k``
(the same exact flow: the period's end state equals ``states[k + 1]`` to rounding, checked and
reported as ``attrs["boundary_mismatch"]``), sampled at

    tau_kj = tau_k + j T_k / S,     theta_kj = 2 pi (k + j / S),     j = 0 .. S - 1,

so the samples are uniform in the mesh angle ``theta`` (order tracking needs no resampling) and
uniform in time within each period.  For a model with two flanks on its first coordinate (every
gear model) each period's exact contact fractions and impact counts (``contact_fractions`` of
the period's events) come along: contact loss against speed along the ramp.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _checks
from ..runup import RunUp
from ..trajectory import simulate
from .contact import FIELD_ATTRS, FIELDS, contact_fractions
from .observable import flank_levels
from .observable import observable as resolve
from .units import Units

__all__ = ["runup_signal"]

#: largest accepted mismatch of a re-integrated period's end state against the run-up's
#: (relative to the state's size): both are the same exact flow, so only rounding differs
BOUNDARY_TOL = 1e-8


def runup_signal(model, runup: RunUp, *, observable="dte", scaling=None,
                 samples_per_period: int = 64):
    """The observable along the run-up ``runup`` of ``model``, sampled exactly.

    Parameters
    ----------
    model : the model ``runup`` was computed for (``geardyn.GearModel`` or any
        ``PiecewiseLinearModel``).
    runup : a ``geardyn.runup.RunUp`` (``geardyn.run_up(model, ramp)``).
    observable : ``"dte"``, ``"force"``, a state name or index (``geardyn.nvh.observable``).
    scaling : a ``geardyn.gears.Scaling`` for physical units (rpm, s, um, N), or None.
    samples_per_period : samples S per excitation period (>= 8).

    Returns
    -------
    xarray.Dataset
        dims ``(period, sample)``: ``value`` (the observable), ``time`` (s or tau), ``tau``,
        ``theta`` (mesh angle, rad); per period ``Omega``, the speed (``rpm`` or
        ``Omega``) and, for a model with flanks, the ``contact_fractions`` fields; attrs:
        the ramp, ``samples_per_period``, ``boundary_mismatch``.

    Raises
    ------
    ValueError
        an empty or failed-before-start run-up, a bad observable (see ``observable``), S < 8,
        or a period whose re-integration disagrees with the run-up (a model other than the one
        the run-up was computed for).

    Examples
    --------
    >>> import geardyn
    >>> from geardyn.nvh import runup_signal
    >>> m = geardyn.GearModel.seed_study(b=0.6)
    >>> r = geardyn.run_up(m, geardyn.SpeedRamp(0.55, 0.58, 1e-3))  # about 2.7 periods
    >>> runup_signal(m, r, observable="y1").value.shape[1]
    64
    """
    import xarray as xr

    if not isinstance(runup, RunUp):
        raise TypeError(f"runup must be a geardyn.runup.RunUp (from geardyn.run_up), got "
                        f"{type(runup).__name__}")
    S = _checks.as_count(samples_per_period, "samples_per_period", 8)
    obs = resolve(model, observable, scaling)
    units = Units.of(scaling)
    n = len(runup)
    if n == 0:
        raise ValueError(f"the run-up has no completed period ({runup.message}): nothing to "
                         "analyse")
    values = np.empty((n, S))
    taus = np.empty((n, S))
    try:
        flank_levels(model, 0)
        contact = {f: np.empty(n) for f in FIELDS}
    except ValueError:
        contact = None
    mismatch = 0.0
    j = np.arange(S)
    for k in range(n):
        om = float(runup.Omega[k])
        mk = model.replace(Omega=om)
        tr = simulate(mk, runup.states[k], 1, samples_per_period=S)
        if tr.status != 0 or tr.y.shape[0] != S + 1:
            raise ValueError(f"period {k} at Omega = {om:.6g} failed on re-integration "
                             f"(status {tr.status})")
        end = runup.states[k + 1]
        err = float(np.max(np.abs(tr.y[-1] - end)) / max(1.0, float(np.max(np.abs(end)))))
        if not err <= BOUNDARY_TOL:
            raise ValueError(f"period {k}: the re-integrated end state differs from the run-up's "
                             f"by {err:.3g} (> {BOUNDARY_TOL:g}): was the run-up computed for "
                             "this model?")
        mismatch = max(mismatch, err)
        if contact is not None:
            for f, v in contact_fractions(tr).items():
                contact[f][k] = v
        local = tr.tau[:S]
        values[k] = obs.values(mk, local, tr.y[:S])
        taus[k] = runup.tau[k] + local
    theta = 2.0 * math.pi * (np.arange(n)[:, None] + j[None, :] / S)
    ramp = runup.ramp
    ds = xr.Dataset(
        {"value": (("period", "sample"), values, obs.attrs),
         "time": (("period", "sample"), units.time(taus), units.time_attrs),
         "tau": (("period", "sample"), taus, {"units": "1", "long_name": "dimensionless time"}),
         "theta": (("period", "sample"), theta, {"units": "rad", "long_name": "mesh angle"}),
         **({f: ("period", contact[f], FIELD_ATTRS[f]) for f in FIELDS}
            if contact is not None else {})},
        coords={"Omega": ("period", np.asarray(runup.Omega, dtype=float),
                          {"units": "1", "long_name": "mean mesh frequency ratio of the period"}),
                units.speed_name: ("period", units.speed(runup.Omega), units.speed_attrs)}
        if units.physical else
        {"Omega": ("period", np.asarray(runup.Omega, dtype=float), units.speed_attrs)},
        attrs={"observable": obs.name, "Omega_start": ramp.Omega_start,
               "Omega_end": ramp.Omega_end, "rate": ramp.rate, "samples_per_period": S,
               "boundary_mismatch": mismatch, "model": type(model).__name__,
               **units.attrs()})
    return ds

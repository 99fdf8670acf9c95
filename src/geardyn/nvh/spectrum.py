"""The spectrum of the dynamic transmission error (or any observable) at a fixed speed.

A steady-state trajectory (``steady_trajectory``) of ``P`` periods with ``S`` exact samples per
period, ``x_j = x(j T / S)``, ``j = 0 .. N - 1``, ``N = P S``, is transformed as one block:

    A_m = 2 |sum_j x_j exp(-2 pi i j m / N)| / N   (m > 0),   A_0 = the mean,

at the frequencies ``f_m = m / (P T)``, i.e. the orders ``m / P`` of the mesh frequency.  For a
response of period n dividing ``P`` this is exact (no window, no leakage): the lines sit at
orders ``k / n`` and ``A`` is the Fourier amplitude of each harmonic up to the aliasing of
orders above ``S / 2``.  Of the permanent-contact linear pair (``chi = 0``) the DTE's first
order is the closed form ``bc We Omega^2 / sqrt((cos b - Omega^2)^2 + (2 zeta cos b Omega)^2)``
(tested).
"""

from __future__ import annotations

import numpy as np

from .. import _checks
from .observable import observable as resolve
from .steady import period_of, speeds_to_omega, steady_trajectory
from .units import Units

__all__ = ["dte_spectrum"]

def dte_spectrum(model, *, rpm=None, Omega=None, scaling=None, observable="dte",
                 periods: int = 32, transient: int = 300, samples_per_period: int = 128,
                 y0=None):
    """The amplitude spectrum of ``observable`` at one speed, in frequency and in mesh orders.

    Parameters
    ----------
    model : ``geardyn.GearModel`` (e.g. ``OperatingPoint.to_model(pair)``) or any
        ``PiecewiseLinearModel``.
    rpm, Omega : the speed, exactly one (``rpm`` needs ``scaling``).
    scaling : a ``geardyn.gears.Scaling`` for Hz, rpm, um and N; None: dimensionless.
    observable : ``"dte"``, ``"force"``, a state name or index.
    periods : periods P in the block (a multiple of the response's period for exact lines).
    transient : periods discarded first.
    samples_per_period : S (>= 8): orders up to S / 2.
    y0 : start state (default the static equilibrium).

    Returns
    -------
    xarray.Dataset
        ``amplitude`` over ``frequency`` (coord ``order`` on the same dimension); attrs: the
        speed, ``Omega``, the mean, the RMS of the fluctuation, the detected period (0: none up
        to 16), ``status`` (0 ok; else the trajectory failed and the spectrum is NaN).

    Raises
    ------
    ValueError
        a speed <= 0, both or neither of ``rpm`` / ``Omega``, a bad observable, bad counts.

    Examples
    --------
    >>> import geardyn
    >>> from geardyn.nvh import dte_spectrum
    >>> sp = dte_spectrum(geardyn.GearModel.seed_study(b=0.6), Omega=0.5, periods=8)
    >>> float(sp.order[8])
    1.0
    """
    import xarray as xr

    units = Units.of(scaling)
    obs = resolve(model, observable, scaling)
    speed, om = speeds_to_omega(rpm, Omega, units)
    if speed.size != 1:
        raise ValueError(f"dte_spectrum takes one speed, got {speed.size}")
    S = _checks.as_count(samples_per_period, "samples_per_period", 8)
    mk, tr = steady_trajectory(model, float(om[0]), y0, periods=periods, transient=transient,
                               samples_per_period=S)
    P = int(periods)
    N = P * S
    ok = tr.status == 0 and tr.y.shape[0] == N + 1
    if ok:
        x = obs.values(mk, tr.tau[:N], tr.y[:N])
        amp = np.abs(np.fft.rfft(x)) * (2.0 / N)
        amp[0] *= 0.5
        per = period_of(tr)
        mean, rms = float(x.mean()), float(np.sqrt(np.mean((x - x.mean()) ** 2)))
    else:
        amp = np.full(N // 2 + 1, np.nan)
        per, mean, rms = 0, float("nan"), float("nan")
    m = np.arange(N // 2 + 1)
    nu = m / (P * mk.period)
    coords = {"frequency": ("frequency", units.frequency(nu), units.frequency_attrs),
              "order": ("frequency", m / P, {"units": "1", "long_name": "mesh order"})}
    return xr.Dataset(
        {"amplitude": ("frequency", amp,
                       {"units": obs.units, "long_name": f"amplitude of the {obs.long_name}"})},
        coords=coords,
        attrs={**units.attrs(), "observable": obs.name, units.speed_name: float(speed[0]),
               "Omega": float(om[0]), "mean": mean, "rms": rms, "period": per,
               "periods": P, "transient": int(transient), "samples_per_period": S,
               "status": int(tr.status), "mesh_frequency": float(units.mesh_frequency(om[0]))})

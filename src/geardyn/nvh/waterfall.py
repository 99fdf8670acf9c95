"""The waterfall (Campbell map) of a run-up: the short-time amplitude spectrum of the observable
against speed, with the mesh-order lines.

The run-up signal (``runup_signal``: exact samples, uniform in the mesh angle) is interpolated
onto a uniform time grid of step ``h = T_min / S`` (the shortest period over ``S``; a cubic
spline through the exact samples, error O(h^4)) and cut into windows of ``nperseg = window / h``
samples, ``hop = nperseg (1 - overlap)`` apart (only windows lying wholly inside the run).  Each
window's mean is removed and its one-sided amplitude spectrum is, with the window ``w``,

    A(f) = 2 |sum_j w_j x_j exp(-2 pi i f t_j)| / sum_j w_j      (f > 0),

so that a sinusoid ``a cos(2 pi f0 t)`` at a bin frequency ``f0`` gives ``A(f0) = a``
(``scipy.signal.ShortTimeFFT``, ``scale_to="magnitude"``, ``fft_mode="onesided2X"``).  The
frequency resolution is ``df = 1 / window``; a ramp moves order k by ``k z1 (d rpm/dt) window /
60`` within one window (``attrs["order1_drift"]``).  Each window is placed at its centre time
``t_c`` and the speed there, ``Omega(t_c) = Omega_start + rate tau_c`` (the ramp's exact law);
the order-k line is ``f_k = k Omega / (2 pi)`` per tau, ``k z1 rpm / 60`` Hz.
"""

from __future__ import annotations

import math

import numpy as np

from .units import Units, as_orders

__all__ = ["WINDOWS", "waterfall"]

#: the window shapes offered (scipy.signal.get_window names)
WINDOWS = ("hann", "hamming", "blackmanharris", "flattop", "boxcar")


def _uniform(signal):
    """``(h, values)``: the signal on the uniform grid ``tau = j h`` (cubic spline)."""
    from scipy.interpolate import CubicSpline

    tau = signal["tau"].values.ravel()
    val = signal["value"].values.ravel()
    S = int(signal.attrs["samples_per_period"])
    h = 2.0 * math.pi / (S * float(signal["Omega"].max()))
    # the run ends one step after its last sample (the end of the last period)
    n = int(math.floor((tau[-1] - tau[0]) / h)) + 1
    grid = tau[0] + h * np.arange(n)
    return h, CubicSpline(tau, val)(grid)


def waterfall(signal, *, window: float, overlap: float = 0.5, orders=(1, 2, 3, 4, 5),
              window_type: str = "hann"):
    """Short-time amplitude spectra of a run-up signal against speed (see the module docstring).

    Parameters
    ----------
    signal : the Dataset of ``runup_signal``.
    window : window length, in s with physical units (else in tau); at most the run's length
        and at least 8 grid steps.
    overlap : fraction of a window shared by consecutive windows, ``0 <= overlap < 1``.
    orders : the mesh orders k (> 0) whose lines ``f_k`` are added (``order_frequency``).
    window_type : one of ``WINDOWS``.

    Returns
    -------
    xarray.Dataset
        ``amplitude`` (time, frequency) in the observable's units; coords ``time`` (window
        centres), the speed (``rpm`` or ``Omega``) and ``Omega`` on ``time``, ``frequency``;
        ``order_frequency`` (order, time); attrs ``frequency_resolution``, ``nperseg``,
        ``hop``, ``sampling_rate``, ``order1_drift``, ``enbw`` (the window's equivalent noise
        bandwidth in bins), the window and the units.

    Raises
    ------
    ValueError
        a window longer than the run or shorter than 8 steps, an overlap outside [0, 1), an
        order <= 0, an unknown window type.

    Examples
    --------
    >>> import geardyn
    >>> from geardyn.nvh import runup_signal, waterfall
    >>> m = geardyn.GearModel.seed_study(b=0.6)
    >>> r = geardyn.run_up(m, geardyn.SpeedRamp(0.55, 0.6, 1e-3))
    >>> wf = waterfall(runup_signal(m, r, observable="y1"), window=20.0)
    >>> round(wf.attrs["frequency_resolution"], 4)
    0.05
    """
    import xarray as xr
    from scipy.signal import ShortTimeFFT, get_window

    if window_type not in WINDOWS:
        raise ValueError(f"window_type = {window_type!r} is not one of {', '.join(WINDOWS)}")
    overlap = float(overlap)
    if not 0.0 <= overlap < 1.0:
        raise ValueError(f"overlap = {overlap!r} violates the rule 0 <= overlap < 1")
    ks = as_orders(orders)
    units = Units.from_attrs(signal.attrs)
    window = float(window)
    h, x = _uniform(signal)
    length = units.time(h * x.size)
    if not (math.isfinite(window) and window > 0.0):
        raise ValueError(f"window = {window!r} violates the rule window > 0")
    if window > float(length):
        raise ValueError(f"window = {window:g} {units.time_unit} is longer than the "
                         f"run ({float(length):.6g} {units.time_unit}): shorten the "
                         "window or run longer")
    nperseg = int(round(float(units.tau(window)) / h))
    if nperseg < 8:
        raise ValueError(f"window = {window:g} {units.time_unit} spans {nperseg} "
                         f"samples, fewer than 8: lengthen the window")
    nperseg = min(nperseg, x.size)
    hop = max(1, int(round(nperseg * (1.0 - overlap))))
    win = get_window(window_type, nperseg, fftbins=True)
    sft = ShortTimeFFT(win, hop, 1.0 / h, fft_mode="onesided2X", scale_to="magnitude")
    p0 = sft.lower_border_end[1]  # the slices p0 <= p < p1 lie wholly inside the run
    p1 = sft.upper_border_begin(x.size)[1]
    if p1 <= p0:
        raise ValueError(f"window = {window:g} {units.time_unit} leaves no window "
                         "wholly inside the run: shorten it")
    spec = np.abs(sft.stft_detrend(x, "constant", p0, p1))
    tau_c = sft.t(x.size, p0, p1) + float(signal["tau"].values.flat[0])  # centres p hop h
    a = signal.attrs
    om = float(a["Omega_start"]) + float(a["rate"]) * tau_c
    freq = units.frequency(sft.f)
    df = float(units.frequency(1.0 / (h * nperseg)))
    coords = {"time": ("time", units.time(tau_c), units.time_attrs),
              "frequency": ("frequency", freq, units.frequency_attrs),
              "order": ("order", ks, {"units": "1", "long_name": "mesh order"}),
              "Omega": ("time", om, {"units": "1", "long_name": "mesh frequency ratio Omega"})}
    if units.physical:
        coords["rpm"] = ("time", units.speed(om), units.speed_attrs)
    obs = signal["value"].attrs
    lines = ks[:, None] * units.mesh_frequency(om)[None, :]
    drift = float(units.frequency(abs(float(a["rate"])) * h * nperseg / (2.0 * math.pi)))
    return xr.Dataset(
        {"amplitude": (("time", "frequency"), spec.T,
                       {"units": obs.get("units", "1"),
                        "long_name": f"amplitude of the {obs.get('long_name', 'signal')}"}),
         "order_frequency": (("order", "time"), lines,
                             {**units.frequency_attrs, "long_name": "mesh-order line k f_mesh"})},
        coords=coords,
        attrs={**units.attrs(), "observable": a.get("observable", ""), "window": window,
               "window_type": window_type, "overlap": overlap, "nperseg": nperseg, "hop": hop,
               "sampling_rate": float(units.frequency(1.0 / h)), "frequency_resolution": df,
               "enbw": float(nperseg * np.sum(win**2) / np.sum(win) ** 2),
               "order1_drift": drift, "Omega_start": a["Omega_start"],
               "Omega_end": a["Omega_end"], "rate": a["rate"]})

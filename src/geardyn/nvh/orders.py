"""Order cuts of a run-up: the amplitude of mesh order k against speed.

Two ways:

* ``order_cuts(wf, orders)``, from a waterfall: in each window the energy of the band
  ``|f - f_k| <= width df + k D / 2`` around the order line ``f_k = k f_mesh(t_c)`` (``df`` the
  resolution, ``D`` the order-1 drift within a window), as the amplitude of one tone,

      A_k = sqrt(sum_band A(f)^2 / ENBW),     ENBW = n sum w^2 / (sum w)^2   (bins),

  which is free of the scalloping loss of the band's largest bin (``peak_amplitude``: up to
  15 % low with the Hann window for a tone between two bins).
* ``order_track(signal, periods_per_block)``, by order tracking: the run-up signal is sampled
  uniformly in the mesh angle, ``theta_kj = 2 pi (k + j / S)``, so a block of ``M`` periods
  (``N = M S`` samples) gives the order spectrum directly,

      A(q) = 2 |sum_j x_j exp(-i q theta_j)| / N,     q = m / M   (A(0): the mean),

  exact for a signal periodic in the angle with period ``2 pi M`` (period-M responses:
  order 1/2 for period 2), with no smearing by the speed change inside the block (the
  block's speed is its periods' mean).
"""

from __future__ import annotations

import math

import numpy as np

from .. import _checks
from .units import Units, as_orders

__all__ = ["order_cuts", "order_track"]


def order_cuts(wf, orders=None, *, width: float = 2.0):
    """The amplitude of each mesh order against speed, read off the waterfall ``wf``.

    Parameters
    ----------
    wf : the Dataset of ``waterfall``.
    orders : mesh orders k > 0 (default: the waterfall's ``order`` lines).
    width : half-width of the band around ``f_k`` in frequency bins, beyond the drift (>= 0.5;
        2 holds the Hann window's main lobe).

    Returns
    -------
    xarray.Dataset
        ``amplitude`` (band energy), ``peak_amplitude`` and ``peak_frequency`` (the band's
        largest bin), over (order, time) with the waterfall's time / speed coords; NaN where
        the band lies above the Nyquist frequency.

    Raises
    ------
    ValueError
        an order <= 0 or ``width < 0.5``.
    """
    import xarray as xr

    ks = as_orders(wf["order"].values if orders is None else orders)
    width = float(width)
    if not width >= 0.5:
        raise ValueError(f"width = {width!r} violates the rule width >= 0.5 (bins)")
    units = Units.from_attrs(wf.attrs)
    f = wf["frequency"].values
    amp = wf["amplitude"].values
    df = float(wf.attrs["frequency_resolution"])
    enbw = float(wf.attrs["enbw"])
    fk = ks[:, None] * units.mesh_frequency(wf["Omega"].values)[None, :]
    out, peak, f_peak = (np.full(fk.shape, np.nan) for _ in range(3))
    for i in range(fk.shape[0]):
        half = width * df + 0.5 * ks[i] * float(wf.attrs["order1_drift"])
        for j in range(fk.shape[1]):
            if fk[i, j] + half > f[-1]:
                continue
            band = np.flatnonzero(np.abs(f - fk[i, j]) <= half)
            m = band[np.argmax(amp[j, band])]
            out[i, j] = math.sqrt(float(np.sum(amp[j, band] ** 2)) / enbw)
            peak[i, j] = amp[j, m]
            f_peak[i, j] = f[m]
    coords = {k: v for k, v in wf.coords.items() if k != "frequency"}
    coords["order"] = ("order", ks, {"units": "1", "long_name": "mesh order"})
    obs = wf["amplitude"].attrs
    return xr.Dataset(
        {"amplitude": (("order", "time"), out,
                       {**obs, "long_name": "order amplitude (waterfall band energy at k "
                               "f_mesh)"}),
         "peak_amplitude": (("order", "time"), peak,
                            {**obs, "long_name": "largest waterfall bin in the band"}),
         "peak_frequency": (("order", "time"), f_peak,
                            {**units.frequency_attrs, "long_name": "frequency of the peak"})},
        coords=coords, attrs={**wf.attrs, "method": "waterfall", "width_bins": width})


def order_track(signal, periods_per_block: int = 16, orders=None):
    """The order spectrum of a run-up by order tracking (see the module docstring).

    Parameters
    ----------
    signal : the Dataset of ``runup_signal`` (samples uniform in the mesh angle).
    periods_per_block : periods M per block (>= 1, at most the run's periods): order
        resolution ``1 / M``.
    orders : None for the whole order axis ``0, 1/M, .., S/2``, else the orders to keep, each
        a multiple of ``1 / M`` (and > 0).

    Returns
    -------
    xarray.Dataset
        ``amplitude`` (block, order); per block ``Omega`` (the mean of its periods), the speed
        and ``time`` (the block's mid-time).

    Raises
    ------
    ValueError
        M longer than the run, an order <= 0 or not a multiple of 1 / M.

    Examples
    --------
    >>> import geardyn
    >>> from geardyn.nvh import order_track, runup_signal
    >>> m = geardyn.GearModel.seed_study(b=0.6)
    >>> r = geardyn.run_up(m, geardyn.SpeedRamp(0.55, 0.6, 1e-3))
    >>> order_track(runup_signal(m, r, observable="y1"), 2, orders=[1, 2]).amplitude.shape
    (2, 2)
    """
    import xarray as xr

    M = _checks.as_count(periods_per_block, "periods_per_block", 1)
    val = signal["value"].values
    n, S = val.shape
    if M > n:
        raise ValueError(f"periods_per_block = {M} is longer than the run ({n} periods)")
    nb = n // M
    spec = np.abs(np.fft.rfft(val[: nb * M].reshape(nb, M * S), axis=1)) * (2.0 / (M * S))
    spec[:, 0] *= 0.5
    q = np.arange(spec.shape[1]) / M
    if orders is not None:
        ks = as_orders(orders)
        idx = np.rint(ks * M).astype(np.int64)
        bad = np.flatnonzero(np.abs(idx - ks * M) > 1e-9 * np.maximum(1.0, ks * M))
        if bad.size:
            raise ValueError(f"order {float(ks[bad[0]])!r} is not a multiple of 1 / "
                             f"periods_per_block = 1/{M}: choose periods_per_block so that "
                             "order x M is an integer")
        if np.any(idx >= spec.shape[1]):
            raise ValueError(f"order {float(ks.max())!r} is above the Nyquist order {S // 2} of "
                             f"{S} samples per period")
        spec, q = spec[:, idx], ks
    units = Units.from_attrs(signal.attrs)
    om = signal["Omega"].values[: nb * M].reshape(nb, M).mean(axis=1)
    t = signal["time"].values[: nb * M].reshape(nb, M * S)
    coords = {"order": ("order", q, {"units": "1", "long_name": "mesh order"}),
              "Omega": ("block", om, {"units": "1", "long_name": "mean Omega of the block"}),
              "time": ("block", 0.5 * (t[:, 0] + t[:, -1]), units.time_attrs)}
    if units.physical:
        coords["rpm"] = ("block", units.speed(om), units.speed_attrs)
    obs = signal["value"].attrs
    return xr.Dataset(
        {"amplitude": (("block", "order"), spec,
                       {"units": obs.get("units", "1"),
                        "long_name": f"order amplitude of the {obs.get('long_name', 'signal')} "
                                     "(order tracking)"})},
        coords=coords,
        attrs={**units.attrs(), "method": "order tracking", "periods_per_block": M,
               "samples_per_period": S, "observable": signal.attrs.get("observable", "")})

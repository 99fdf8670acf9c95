"""The NVH views of one run-up in one Dataset (``runup_views``), for a study part or a report.

It chains the view functions of ``geardyn.nvh``: the run-up sampled exactly
(``runup_signal``), its waterfall (``waterfall``: short-time spectra of scipy.signal's
``ShortTimeFFT``, with the mesh-order lines ``k f_mesh``), the order cuts read off it
(``order_cuts``) and, per excitation period, the speed and the contact fractions of the exact
events, each under its own name on shared coordinates.
"""

from __future__ import annotations

from .orders import order_cuts
from .signal import runup_signal
from .waterfall import waterfall

#: per-sample variables of ``runup_signal`` left out of ``runup_views`` (the waterfall holds
#: their spectra)
SAMPLE_VARS = ("value", "time", "tau", "theta")


def runup_views(model, runup, *, window: float, observable="dte", scaling=None,
                overlap: float = 0.5, orders=(1, 2, 3, 4, 5), width: float = 2.0,
                samples_per_period: int = 64):
    """The waterfall, order cuts and per-period contact fractions of a run-up, in one Dataset.

    Parameters
    ----------
    model : GearModel or PiecewiseLinearModel
        The model ``runup`` was computed for.
    runup : geardyn.runup.RunUp
        ``geardyn.run_up(model, ramp, ...)``.
    window : float
        Waterfall window length (s with ``scaling``, else tau); see ``waterfall``.
    observable : str or int
        ``"dte"``, ``"force"``, a state name or index (``geardyn.nvh.observable``).
    scaling : geardyn.gears.Scaling, optional
        Physical units (rpm, s, Hz, um, N); None: dimensionless.
    overlap, orders, width, samples_per_period
        As for ``waterfall``, ``order_cuts`` and ``runup_signal``.

    Returns
    -------
    xarray.Dataset
        ``waterfall`` (time, frequency) and ``order_frequency`` (order, time) of
        ``waterfall``; ``order_amplitude``, ``order_peak_amplitude``, ``order_peak_frequency``
        (order, time) of ``order_cuts``; over ``period``: the coordinate ``period_Omega`` (and
        ``period_rpm`` with units) and, for a model with flanks, the contact fractions of
        ``runup_signal`` (``separation_fraction``, ``contact_fraction``,
        ``back_contact_fraction``, ``impacts_per_period``, ``back_impacts_per_period``).
        Attributes: the waterfall's (units, window, resolution, drift).

    Raises
    ------
    TypeError, ValueError
        As ``runup_signal``, ``waterfall`` and ``order_cuts`` (not a RunUp, a bad observable,
        a window longer than the run, an order <= 0, ...).

    Examples
    --------
    >>> import geardyn
    >>> from geardyn.nvh import runup_views
    >>> m = geardyn.GearModel.seed_study(b=0.6)
    >>> r = geardyn.run_up(m, geardyn.SpeedRamp(0.55, 0.6, 1e-3))
    >>> ds = runup_views(m, r, window=20.0, orders=(1, 2))
    >>> ds.waterfall.dims, ds.order_amplitude.dims
    (('time', 'frequency'), ('order', 'time'))
    """
    import xarray as xr

    sig = runup_signal(model, runup, observable=observable, scaling=scaling,
                       samples_per_period=samples_per_period)
    wf = waterfall(sig, window=window, overlap=overlap, orders=orders)
    cuts = order_cuts(wf, width=width)
    per = sig.drop_vars([v for v in SAMPLE_VARS if v in sig])
    per = per.rename({c: f"period_{c}" for c in per.coords})
    out = xr.Dataset(
        {"waterfall": wf["amplitude"], "order_frequency": wf["order_frequency"],
         "order_amplitude": cuts["amplitude"], "order_peak_amplitude": cuts["peak_amplitude"],
         "order_peak_frequency": cuts["peak_frequency"]},
        attrs=dict(wf.attrs))
    return out.merge(per, combine_attrs="override")

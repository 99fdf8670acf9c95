"""NVH views of the Table 2 gear pair (geardyn.nvh): the run-up waterfall's mesh orders at the
closed-form frequencies, order tracking, the DTE spectrum of the linear pair against its closed
form, and the errors of bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import geardyn
from geardyn import nvh
from geardyn.gears import HelicalPair, OperatingPoint

RPM0, RPM1, RPM_PER_S = 7800.0, 10000.0, 20000.0


@pytest.fixture(scope="module")
def table2():
    pair = HelicalPair.seed_table2()
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=8.0,
                        te_amplitude_um=1.5, zeta=0.04, bc_um=10.0)
    return pair, op.scaling(pair), op.to_model(pair)


@pytest.fixture(scope="module")
def runup(table2):
    """A fast Table 2 run-up through single-sided rattling (about 400 mesh periods)."""
    pair, sc, model = table2
    ramp = geardyn.SpeedRamp.from_rpm(sc, RPM0, RPM1, RPM_PER_S)
    r = geardyn.run_up(model, ramp, scaling=sc)
    assert r.status == 0
    return r, nvh.runup_signal(model, r, scaling=sc, samples_per_period=32)


def test_runup_signal_reproduces_the_runup(table2, runup):
    """The dense re-integration ends every period on the run-up's state and its samples lie
    within the run-up's exact per-period extrema."""
    r, s = runup
    assert s.attrs["boundary_mismatch"] < 1e-12
    x = s["value"].values / 10.0  # um -> y1 (bc = 10 um)
    assert np.all(x.max(axis=1) <= r.x_max + 1e-12)
    assert np.all(x.min(axis=1) >= r.x_min - 1e-12)
    assert s["value"].attrs["units"] == "um" and s["time"].attrs["units"] == "s"


def test_runup_contact_loss_per_period_agrees_with_the_runup(table2, runup):
    """Per period of the ramp: the drive-flank impacts are the run-up's own label counts (the
    generic flow's crossing counters), and the teeth are apart for a positive time exactly in
    the periods whose exact minimum of x lies below b."""
    pair, sc, model = table2
    r, s = runup
    imp = s["impacts_per_period"].values
    # (the gear label events: entries into contact on either flank)
    np.testing.assert_array_equal(imp + s["back_impacts_per_period"].values, r.impacts)
    sep = s["separation_fraction"].values
    b = model.b
    clear = np.abs(r.x_min - b) > 1e-6  # no decision at a grazing
    assert clear.sum() > 0.9 * len(r)
    np.testing.assert_array_equal((sep > 0)[clear], (r.x_min < b)[clear])
    assert np.all((s["back_contact_fraction"].values > 0) == (r.x_min < -b))
    assert 0.3 < sep[-50:].mean() < 0.7  # single-sided rattling at the end of the ramp


def test_waterfall_shows_the_mesh_orders_at_the_closed_form_frequency(table2, runup):
    """In every window the spectral peak near order k sits at k z1 rpm / 60 (rpm of the
    window's centre time on the ramp's rpm law) to within the frequency resolution."""
    pair, sc, model = table2
    r, s = runup
    wf = nvh.waterfall(s, window=0.01, overlap=0.5, orders=[1, 2, 3])
    df = wf.attrs["frequency_resolution"]
    assert df == pytest.approx(100.0, rel=1e-3)
    t = wf["time"].values
    rpm = RPM0 + RPM_PER_S * t  # the ramp in physical units, independently of geardyn
    np.testing.assert_allclose(wf["rpm"].values, rpm, rtol=1e-9)
    assert wf.sizes["time"] >= 15
    f = wf["frequency"].values
    amp = wf["amplitude"].values
    for j in range(t.size):
        fm = pair.z1 * rpm[j] / 60.0
        for k in (1, 2, 3):
            band = np.abs(f - k * fm) <= 0.5 * fm
            f_peak = f[band][np.argmax(amp[j, band])]
            assert abs(f_peak - k * fm) <= df, (j, k, f_peak, k * fm)
        # the mesh order dominates the spectrum above the mean
        assert abs(f[np.argmax(amp[j, 1:]) + 1] - fm) <= df
    np.testing.assert_allclose(wf["order_frequency"].values,
                               np.outer([1, 2, 3], pair.z1 * rpm / 60.0), rtol=1e-9)


def test_order_cuts_agree_with_order_tracking(runup):
    """The waterfall's order-1 cut (band energy) and the order-tracked amplitude (exact DFT in
    the mesh angle over 16-period blocks) of the same run-up agree to 1 %."""
    r, s = runup
    wf = nvh.waterfall(s, window=0.01, orders=[1, 2])
    cuts = nvh.order_cuts(wf)
    track = nvh.order_track(s, periods_per_block=16, orders=[1, 2])
    a_track = np.interp(cuts["rpm"].values, track["rpm"].values,
                        track["amplitude"].sel(order=1.0).values)
    a_cut = cuts["amplitude"].sel(order=1.0).values
    # (the first window holds the start from rest, where a window and a block average
    # different stretches of a fast-changing transient)
    inside = (cuts["time"].values > cuts["time"].values[0]) & \
        (cuts["rpm"].values <= track["rpm"].values[-1])
    assert inside.sum() >= 15
    np.testing.assert_allclose(a_cut[inside], a_track[inside], rtol=1e-2)
    # the largest bin alone reads low by the scalloping loss (at most 1.42 dB for Hann)
    peak = cuts["peak_amplitude"].sel(order=1.0).values
    assert np.all(peak <= a_cut * 1.001) and np.all(peak >= a_cut * 10 ** (-1.5 / 20))
    assert track["amplitude"].attrs["units"] == "um"


def test_dte_spectrum_of_the_linear_pair_is_the_closed_form(table2):
    """chi = 0 in permanent contact: y1'' + 2 zeta c y1' + c (y1 - b) = Wm + We W^2 cos(W tau
    + phi), so the DTE's order 1 is bc We W^2 / sqrt((c - W^2)^2 + (2 zeta c W)^2) and every
    other order vanishes."""
    pair, sc, model = table2
    lin = model.replace(chi=0.0)
    sp = nvh.dte_spectrum(lin, rpm=3000.0, scaling=sc, periods=8, samples_per_period=64)
    W = float(sc.omega_of_rpm(3000.0))
    c = math.cos(math.radians(lin.beta_deg))
    amp = 10.0 * lin.We * W**2 / math.sqrt((c - W**2) ** 2 + (2 * lin.zeta * c * W) ** 2)
    order = sp["order"].values
    a = sp["amplitude"].values
    assert a[order == 1.0][0] == pytest.approx(amp, rel=1e-9)
    assert np.all(a[(order > 0) & (order != 1.0)] < 1e-9 * amp)
    # the mean is the static deflection bc (b + Wm / c)
    assert a[0] == pytest.approx(10.0 * (lin.b + lin.Wm / c), rel=1e-9)
    f1 = sp["frequency"].values[order == 1.0][0]
    assert f1 == pytest.approx(pair.z1 * 3000.0 / 60.0, rel=1e-12)
    assert sp.attrs["period"] == 1 and sp["amplitude"].attrs["units"] == "um"


def test_force_spectrum_is_in_newtons(table2):
    """The mean dynamic mesh force is the static force Fm / cos beta = T1 / (rb1 cos^2 beta)."""
    pair, sc, model = table2
    sp = nvh.dte_spectrum(model.replace(chi=0.0), rpm=3000.0, scaling=sc, observable="force",
                          periods=4)
    beta = math.radians(pair.beta_deg)
    f_static = 17.0 / (pair.db1 / 2000.0) / math.cos(beta) ** 2
    assert sp["amplitude"].values[0] == pytest.approx(f_static, rel=1e-9)
    assert sp["amplitude"].attrs["units"] == "N"


# -- bad input ------------------------------------------------------------------------------
def test_bad_speeds_orders_and_windows(table2, runup):
    pair, sc, model = table2
    r, s = runup
    with pytest.raises(ValueError, match=r"rpm = -100.0 violates the rule rpm > 0"):
        nvh.dte_spectrum(model, rpm=-100.0, scaling=sc)
    with pytest.raises(ValueError, match="rpm needs a scaling"):
        nvh.dte_spectrum(model, rpm=3000.0)
    with pytest.raises(ValueError, match="exactly one of rpm"):
        nvh.contact_loss(model, rpm=[3000.0], Omega=[0.3], scaling=sc)
    with pytest.raises(ValueError, match=r"order 0.0 violates the rule order > 0"):
        nvh.waterfall(s, window=0.01, orders=[1, 0])
    with pytest.raises(ValueError, match=r"order -2.0 violates"):
        nvh.order_cuts(nvh.waterfall(s, window=0.01), orders=[-2])
    with pytest.raises(ValueError, match=r"window = 1 s is longer than the run \(0.11"):
        nvh.waterfall(s, window=1.0)
    with pytest.raises(ValueError, match="overlap = 1.0 violates"):
        nvh.waterfall(s, window=0.01, overlap=1.0)
    with pytest.raises(ValueError, match="periods_per_block = 100000 is longer than the run"):
        nvh.order_track(s, periods_per_block=100000)
    with pytest.raises(ValueError, match=r"order 0.3 is not a multiple of 1 / periods_per_block"):
        nvh.order_track(s, periods_per_block=4, orders=[0.3])
    with pytest.raises(TypeError, match="runup must be a geardyn.runup.RunUp"):
        nvh.runup_signal(model, s)


def test_models_without_the_observable():
    stop = geardyn.models.OneSidedStop()
    with pytest.raises(ValueError, match="observable 'dte' needs a gear model"):
        nvh.observable(stop, "dte")
    mh = geardyn.models.MultiHarmonicGear()
    assert nvh.observable(mh, "dte").index == 0
    with pytest.raises(ValueError, match="observable 'force'.*needs the GearModel"):
        nvh.observable(mh, "force")
    with pytest.raises(ValueError, match="observable 'speed' is not"):
        nvh.observable(mh, "speed")
    with pytest.raises(ValueError, match="observable index 5 violates"):
        nvh.observable(mh, 5)
    with pytest.raises(ValueError, match="a Scaling gives physical units to a gear pair"):
        pair = HelicalPair.seed_table2()
        sc = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=8.0).scaling(pair)
        nvh.observable(stop, stop.state_names[0], sc)
    with pytest.raises(ValueError, match="not the two flanks"):
        nvh.contact_loss(stop, Omega=[1.0])


def test_dimensionless_views_of_a_bare_model():
    """Without a scaling: speed Omega, time tau, frequency in cycles per tau; order 1 of the
    seed model's run-up at Omega / (2 pi)."""
    m = geardyn.GearModel.seed_study(b=0.6)
    r = geardyn.run_up(m, geardyn.SpeedRamp(0.30, 0.34, 2e-5))
    s = nvh.runup_signal(m, r, observable="y1", samples_per_period=16)
    wf = nvh.waterfall(s, window=400.0, orders=[1])
    assert "rpm" not in wf.coords and wf["time"].attrs["units"] == "1"
    f = wf["frequency"].values
    df = wf.attrs["frequency_resolution"]
    assert df == pytest.approx(1 / 400.0, rel=1e-2)
    om = 0.30 + 2e-5 * wf["time"].values  # the ramp's law Omega(tau)
    peak = f[np.argmax(wf["amplitude"].values[:, 1:], axis=1) + 1]
    assert np.all(np.abs(peak - om / (2 * math.pi)) <= df)
    sp = nvh.dte_spectrum(m, Omega=0.3, periods=4)
    assert sp["frequency"].attrs["units"] == "1/tau" and sp.attrs["speed_name"] == "Omega"


def test_figures(table2, runup):
    """Every view draws on the Agg canvas with its units on the axes."""
    import matplotlib

    matplotlib.use("Agg")
    from geardyn.plots import nvh as P

    pair, sc, model = table2
    r, s = runup
    wf = nvh.waterfall(s, window=0.01, orders=[1, 2, 3])
    fig = P.plot_waterfall(wf)
    ax = fig.axes[0]
    assert "[rpm]" in ax.get_xlabel() and "[Hz]" in ax.get_ylabel()
    assert len(ax.get_lines()) == 3  # the order lines
    fig.canvas.draw()
    cuts = P.plot_order_cuts(nvh.order_cuts(wf))
    assert "[um]" in cuts.axes[0].get_ylabel() and len(cuts.axes[0].get_lines()) == 3
    sp = nvh.dte_spectrum(model, rpm=9000.0, scaling=sc, periods=4)
    for axis, unit in (("order", "mesh order"), ("frequency", "[Hz]")):
        assert unit in P.plot_spectrum(sp, axis=axis, max_order=5).axes[0].get_xlabel()
    with pytest.raises(ValueError, match="axis = 'rpm' is not"):
        P.plot_spectrum(sp, axis="rpm")
    cl = nvh.contact_loss(model, rpm=[4000.0, 9000.0], scaling=sc, periods=4)
    fig = P.plot_contact_loss(cl)
    assert len(fig.axes) == 2 and "[rpm]" in fig.axes[1].get_xlabel()
    fig.canvas.draw()
    fig = P.plot_contact_loss(s)  # per mesh period along the run-up
    assert len(fig.axes[0].get_lines()[0].get_xdata()) == len(r)


def test_docstring_examples_run():
    import doctest
    import importlib

    for name in ("contact", "orders", "signal", "spectrum", "waterfall"):
        mod = importlib.import_module(f"geardyn.nvh.{name}")
        res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
        assert res.failed == 0 and res.attempted > 0, mod.__name__

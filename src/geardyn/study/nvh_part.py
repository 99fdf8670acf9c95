"""The study part ``nvh``: NVH views of the seed's Table 2 pair in engineering units
(``geardyn.nvh``, docs/nvh.md).

At the operating point of the part (``geardyn.gears.OperatingPoint`` of
``HelicalPair.seed_table2()``) it computes, each piece resumable (``geardyn.study.pieces``):

* ``runup``: a run-up over ``runup_rpm`` at ``rpm_per_s`` (``geardyn.run_up``), its dense
  signal of the DTE or the mesh force (``runup_signal``), the waterfall with the mesh-order
  lines ``f_k = k z1 rpm / 60`` (``waterfall``), the order cuts (``order_cuts``), the
  order-tracked spectrum (``order_track``) and the contact loss per mesh period; per order the
  largest cut amplitude and its speed, and whether the band's peak frequency there lies on the
  order line (within the frequency resolution plus the order's drift over a window);
* ``spectrum/<rpm>``: the steady-state spectrum at each of ``spectrum_rpm`` (``dte_spectrum``;
  a whole number of periods, lines in Hz and mesh orders);
* ``contact``: the contact-loss and back-side contact fractions and impacts per mesh period
  against speed over ``contact_rpm`` (``contact_loss``, exact crossing events), with the mean
  contact-loss fraction of each detected response period (the period-1 and period-2 regimes).

Every result is an xarray dataset (netCDF) and a figure (``geardyn.plots.nvh``), drawn from the
stored datasets.
"""

from __future__ import annotations

import math

import numpy as np

from .. import nvh as N
from ..gears import HelicalPair, OperatingPoint
from ..plots import save_figure
from ..plots.nvh import plot_contact_loss, plot_order_cuts, plot_spectrum, plot_waterfall
from ..runup import SpeedRamp, run_up
from ..storage import load_dataset, write_netcdf
from .model_parts import _rel, _tag
from .pieces import part_pieces, stored_piece

#: spectral lines listed per speed at most (the largest above 1e-3 of the largest)
LINES = 12


def operating_point(s):
    """The Table 2 pair, its operating point, scaling and model of the part's settings."""
    pair = HelicalPair.seed_table2()
    op = OperatingPoint(torque_Nm=s["torque_Nm"], speed_rpm=float(s["runup_rpm"][0]),
                        backlash_um=s["backlash_um"], te_amplitude_um=s["te_amplitude_um"],
                        zeta=s["zeta"], bc_um=s["bc_um"])
    return pair, op, op.scaling(pair), op.to_model(pair)


def order_checks(wf, cuts, orders) -> list[dict]:
    """Per mesh order k: the largest cut amplitude, its speed, the band's peak frequency there
    and the order line ``f_k`` at that window; ``on_line`` when they differ by at most the
    frequency resolution plus the order's drift over one window."""
    df = float(wf.attrs["frequency_resolution"])
    drift = float(wf.attrs.get("order1_drift", 0.0))
    speed = "rpm" if "rpm" in cuts.coords else "Omega"
    out = []
    for k in orders:
        a = cuts["amplitude"].sel(order=float(k)).values
        if not np.any(np.isfinite(a)):
            out.append({"order": k, "max": None, "rpm": None, "on_line": None})
            continue
        j = int(np.nanargmax(a))
        f_peak = float(cuts["peak_frequency"].sel(order=float(k)).values[j])
        f_k = float(wf["order_frequency"].sel(order=float(k)).values[j])
        tol = df + k * drift
        out.append({"order": k, "max": float(a[j]), "rpm": float(cuts[speed].values[j]),
                    "peak_frequency_hz": f_peak, "order_line_hz": f_k,
                    "tolerance_hz": tol, "on_line": bool(abs(f_peak - f_k) <= tol)})
    return out


def _runup_piece(s, work):
    pair, op, scaling, model = operating_point(s)
    lo, hi = s["runup_rpm"]
    r = run_up(model, SpeedRamp.from_rpm(scaling, lo, hi, s["rpm_per_s"]), scaling=scaling)
    sig = N.runup_signal(model, r, observable=s["observable"], scaling=scaling,
                         samples_per_period=s["samples"])
    orders = list(range(1, s["orders"] + 1))
    wf = N.waterfall(sig, window=s["window"], overlap=s["overlap"], orders=orders)
    cuts = N.order_cuts(wf)
    track = N.order_track(sig, min(s["block"], len(r)))
    per_period = sig.drop_vars(["value", "time", "tau", "theta"])
    files = []
    for name, ds in (("waterfall", wf), ("order_cuts", cuts), ("order_track", track),
                     ("runup_contact_loss", per_period)):
        write_netcdf(ds, work / f"{name}.nc")
        files.append(f"{name}.nc")
    return {"mesh_periods": len(r), "status": int(r.status), "message": str(r.message),
            "units": wf["amplitude"].attrs.get("units", ""),
            "windows": int(wf.sizes["time"]),
            "frequency_resolution_hz": float(wf.attrs["frequency_resolution"]),
            "orders": order_checks(wf, cuts, orders),
            "separation_fraction_max": float(per_period["separation_fraction"].max()),
            "back_impacts": int(round(float(per_period["back_impacts_per_period"].sum())))}, files


def _spectrum_piece(s, rpm, work):
    _, _, scaling, model = operating_point(s)
    sp = N.dte_spectrum(model, rpm=rpm, scaling=scaling, observable=s["observable"],
                        periods=s["spectrum_periods"], transient=s["transient"],
                        samples_per_period=s["spectrum_samples"])
    name = f"spectrum_{_tag(rpm)}.nc"
    write_netcdf(sp, work / name)
    order, amp = sp["order"].values, sp["amplitude"].values
    sel = (order > 0) & (order <= s["max_order"])
    top = float(amp[sel].max()) if sel.any() else 0.0
    idx = [i for i in np.flatnonzero(sel) if amp[i] >= 1e-3 * top]
    idx = sorted(sorted(idx, key=lambda i: -amp[i])[:LINES])
    return {"rpm": float(rpm), "dataset": name, "status": int(sp.attrs["status"]),
            "period": int(sp.attrs["period"]), "mean": float(sp.attrs["mean"]),
            "rms": float(sp.attrs["rms"]), "mesh_frequency_hz": float(sp.attrs["mesh_frequency"]),
            "units": sp["amplitude"].attrs.get("units", ""),
            "lines": [{"order": float(order[i]), "frequency_hz": float(sp["frequency"].values[i]),
                       "amplitude": float(amp[i])} for i in idx]}, [name]


def regimes(ds) -> list[dict]:
    """The mean contact-loss and back-contact fractions of each detected response period
    (0: none detected) over the speeds where it was found."""
    speed = "rpm" if "rpm" in ds.coords else "Omega"
    per = ds["period"].values
    out = []
    for n in sorted({int(x) for x in per[np.isfinite(per)]}):
        sel = per == n
        out.append({"period": n, "speeds": int(sel.sum()),
                    "rpm": [float(ds[speed].values[sel].min()),
                            float(ds[speed].values[sel].max())],
                    "separation_fraction": float(np.nanmean(ds["separation_fraction"]
                                                            .values[sel])),
                    "back_contact_fraction": float(np.nanmean(ds["back_contact_fraction"]
                                                              .values[sel]))})
    return out


def _contact_piece(s, work):
    _, _, scaling, model = operating_point(s)
    rpm = np.linspace(*s["contact_rpm"], s["contact_points"])
    ds = N.contact_loss(model, rpm=rpm, scaling=scaling, periods=s["contact_periods"],
                        transient=s["transient"], sweep=s["sweep"])
    write_netcdf(ds, work / "contact_loss.nc")
    sep = ds["separation_fraction"].values
    return {"points": int(rpm.size), "regimes": regimes(ds),
            "separation_fraction_max": None if not np.any(np.isfinite(sep)) else
            float(np.nanmax(sep)),
            "failed": int(np.sum(ds["status"].values != 0))}, ["contact_loss.nc"]


def _figures(s, work, spectra) -> tuple[list[str], list[str]]:
    """Every figure from the stored datasets: ``(files, png names)``."""
    items = [("waterfall", plot_waterfall(load_dataset(work / "waterfall.nc", "waterfall"))),
             ("order_cuts", plot_order_cuts(load_dataset(work / "order_cuts.nc", "cuts"))),
             ("runup_contact_loss", plot_contact_loss(
                 load_dataset(work / "runup_contact_loss.nc", "contact"))),
             ("contact_loss", plot_contact_loss(load_dataset(work / "contact_loss.nc",
                                                             "contact")))]
    items += [(sp["dataset"][:-3], plot_spectrum(load_dataset(work / sp["dataset"], "spectrum"),
                                                 max_order=s["max_order"])) for sp in spectra]
    files, names = [], []
    for stem, fig in items:
        files += _rel(work, save_figure(fig, work / stem, formats=s["formats"], dpi=120))
        names.append(f"{stem}.png")
    return files, names


def run_nvh_part(part, work, progress):
    """The ``nvh`` part (see the module docstring): ``(results, files)``."""
    s = part.settings
    pieces = part_pieces(work, part)
    lo, hi = s["runup_rpm"]
    task = progress.task(f"Table 2 pair run-up {lo:g} -> {hi:g} rpm at {s['rpm_per_s']:g} rpm/s, "
                         f"waterfall and order cuts")
    run = stored_piece(pieces, work, "runup", lambda: _runup_piece(s, work))
    task.done()
    spectra = []
    for rpm in s["spectrum_rpm"]:
        task = progress.task(f"{s['observable']} spectrum at {rpm:g} rpm")
        spectra.append(stored_piece(pieces, work, f"spectrum/{rpm!r}",
                                    lambda rpm=rpm: _spectrum_piece(s, rpm, work)))
        task.done()
    task = progress.task(f"contact loss at {s['contact_points']} speeds "
                         f"{s['contact_rpm'][0]:g} -> {s['contact_rpm'][1]:g} rpm")
    contact = stored_piece(pieces, work, "contact", lambda: _contact_piece(s, work))
    task.done()
    files = [f for piece in (run, *spectra, contact) for f in piece["files"]]
    figs, names = _figures(s, work, spectra)

    def plain(d):
        return {k: v for k, v in d.items() if k != "files"}

    results = {"pair": "HelicalPair.seed_table2()",
               "operating_point": {k: s[k] for k in ("torque_Nm", "backlash_um",
                                                     "te_amplitude_um", "bc_um", "zeta")},
               "observable": s["observable"], "runup_rpm": [lo, hi],
               "rpm_per_s": s["rpm_per_s"], "window": s["window"], "overlap": s["overlap"],
               "runup": plain(run), "spectra": [plain(sp) for sp in spectra],
               "contact": {**plain(contact), "rpm": list(s["contact_rpm"]),
                           "periods": s["contact_periods"], "transient": s["transient"],
                           "sweep": s["sweep"]},
               "figures": names}
    return _json(results), files + figs


def _json(obj):
    """Non-finite floats as None (strict JSON)."""
    if isinstance(obj, dict):
        return {k: _json(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_json(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj

"""The report sections of the harmonic-balance part ``frf`` and the NVH part ``nvh``
(``geardyn.study.frf_part``, ``geardyn.study.nvh_part``), in the seed study's report and in the
report of a study on any model.  Each reads the part's ``results.json`` and its figures."""

from __future__ import annotations

from pathlib import Path

from .document import Doc, _f, _mults, _pct


def _e(v) -> str:
    return "-" if v is None else f"{v:.2e}"


def frf_section(doc: Doc, run: Path, pname: str, res: dict) -> None:
    """Frequency response by harmonic balance: the branch, its special points, the checks
    against exact shooting with their verdicts, the folds against the exact branch."""
    p, (lo, hi) = res["param"], res["range"]
    model = res["model"]
    doc.h(2, f"Frequency response by harmonic balance in {p}")
    doc.p(f"{model['class']}: harmonic balance with H = {res['harmonics']} harmonics of "
          f"{p} / {res['period']} (geardyn.hb.frc: Newton on the Fourier coefficients, the "
          f"piecewise-linear force integrated exactly between the switching phases of the "
          f"iterate; Hill stability), continued from {p} = {lo:g} towards {hi:g}.")
    if res["status"] != "ok":
        doc.p(f"No branch: {res['status']}.")
        return
    doc.p(f"{res['points']} points; ended: {res['end_reason']}. Peak amplitude of "
          f"{res['observables'][0]}: {_f(res['peak'], 6)}.")
    rel = f"parts/{pname}"
    for f in res["figures"]:
        cap = (f"{', '.join(res['observables'])} max / min against {p}: HB stable solid, "
               f"unstable dashed, special points circled; exact shooting branch black "
               f"(dotted where unstable), brute-force sweeps up / down as triangles, checks "
               f"crossed." if f == "frf.png" else
               f"HB state error over the peak at each shooting check, against the tolerance "
               f"{res['tolerance']:g}.")
        doc.fig(run / "parts" / pname / f, f"{rel}/{f}", cap)
    if res["special_points"]:
        doc.table(["name", "kind", p, "Hill multipliers"],
                  [[s["name"], s["kind"], _f(s["value"], 6), _mults(s["multipliers"])]
                   for s in res["special_points"]])
    doc.h(3, "Harmonic balance against exact shooting")
    doc.p(f"geardyn.hb.check: the exact periodic orbit shot from the HB state, its multipliers "
          f"and the largest state difference over the period. A check agrees when that "
          f"difference is at most {res['tolerance']:g} of the peak amplitude and the stabilities "
          f"agree (a stability difference within {res['near_bifurcation']:g} of a bifurcation "
          f"is not held against it).")
    doc.table([p, "HB stable", "exact label", "state error", "/ peak", "multiplier error",
               "verdict", "note"],
              [[_f(c["value"], 6), _yes(c.get("hb_stable")), c.get("exact_label") or "-",
                _e(c.get("state_error")), _e(c.get("relative_error")),
                _e(c.get("multiplier_error")), c["verdict"], c.get("note", "")]
               for c in res["checks"]])
    counts = res.get("counts", {})
    doc.p("Checks: " + (", ".join(f"{n} {v}" for v, n in counts.items()) or "none") + ".")
    ex = res.get("exact")
    if ex is not None:
        doc.p(f"Exact shooting branch (geardyn.continuation from the HB state at {p} = {lo:g}): "
              + (f"{ex['points']} points, ended: {ex['end_reason']}." if ex["status"] == "ok"
                 else f"{ex['status']}."))
    if res.get("folds"):
        doc.table(["HB fold", f"HB {p}", "exact fold", f"exact {p}", "difference", "verdict"],
                  [[f["hb"], _f(f["hb_value"], 7), f["exact"] or "-", _f(f["exact_value"], 7),
                    _e(f["delta"]), f["verdict"]] for f in res["folds"]])
        doc.p(f"A fold agrees when HB and exact shooting place it within "
              f"{res['fold_tolerance']:g} in {p}.")
    doc.p(f"Dataset: {rel}/{res['dataset']} (xarray/zarr: per branch point the parameter, "
          f"stability, label, max / min / RMS and first harmonic of each observable, the "
          f"truncation estimate)" + (f", {rel}/exact_branch.zarr" if ex and ex["status"] == "ok"
                                     else "") +
          (f", {rel}/sweep.zarr" if res.get("sweep") else "") + ".")


def _rpm_span(rpm) -> str:
    lo, hi = rpm
    return f"[{lo:.0f}]" if lo == hi else f"[{lo:.0f}, {hi:.0f}]"


def _yes(v) -> str:
    return "-" if v is None else ("yes" if v else "no")


def nvh_section(doc: Doc, run: Path, res: dict) -> None:
    """NVH views of the Table 2 pair: waterfall with mesh orders, order cuts, DTE spectra,
    contact loss against speed."""
    op = res["operating_point"]
    ru = res["runup"]
    lo, hi = res["runup_rpm"]
    units = ru["units"]
    doc.h(2, "NVH views of the Table 2 pair")
    doc.p(f"{res['pair']} at {op['torque_Nm']:g} N m, normal backlash {op['backlash_um']:g} um, "
          f"TE amplitude {op['te_amplitude_um']:g} um, zeta {op['zeta']:g} (geardyn.nvh). "
          f"Run-up {lo:g} -> {hi:g} rpm at {res['rpm_per_s']:g} rpm/s: {ru['mesh_periods']} "
          f"mesh periods, {ru['windows']} windows of {res['window']:g} s (frequency "
          f"resolution {ru['frequency_resolution_hz']:.4g} Hz); observable: {res['observable']} "
          f"[{units}].")
    fig = {f: run / "parts" / "nvh" / f for f in res["figures"]}

    def show(name, caption):
        if name in fig:
            doc.fig(fig[name], f"parts/nvh/{name}", caption)

    show("waterfall.png", "Waterfall (Campbell map) of the run-up: frequency against speed, "
         "colour the amplitude in dB; mesh-order lines k z1 rpm / 60 dashed.")
    show("order_cuts.png", "Order cuts: the amplitude of each mesh order against speed.")
    doc.table(["order", f"largest [{units}]", "at rpm", "peak frequency [Hz]",
               "order line [Hz]", "on the line"],
              [[o["order"], _f(o["max"], 4), _f(o["rpm"], 0), _f(o.get("peak_frequency_hz"), 1),
                _f(o.get("order_line_hz"), 1),
                "-" if o["on_line"] is None else ("agrees" if o["on_line"] else "disagrees")]
               for o in ru["orders"]])
    doc.p("On the line: the band's peak frequency at the order's largest amplitude lies within "
          "the frequency resolution (plus the order's drift over one window) of k z1 rpm / 60.")
    show("runup_contact_loss.png", "Contact loss per mesh period along the run-up.")
    for sp in res["spectra"]:
        stem = sp["dataset"][:-3]
        show(f"{stem}.png", f"{res['observable']} spectrum at {sp['rpm']:g} rpm (mesh "
             f"frequency {sp['mesh_frequency_hz']:.6g} Hz; a whole number of response periods, "
             f"no window).")
        doc.table(["order", "frequency [Hz]", f"amplitude [{sp['units']}]"],
                  [[_f(ln["order"], 3), _f(ln["frequency_hz"], 1), _f(ln["amplitude"], 5)]
                   for ln in sp["lines"]])
        doc.p(f"At {sp['rpm']:g} rpm: response period {sp['period'] or 'not detected'}, mean "
              f"{_f(sp['mean'], 4)} {sp['units']}, RMS {_f(sp['rms'], 4)} {sp['units']}.")
    c = res["contact"]
    show("contact_loss.png", f"Contact-loss (teeth apart) and back-side contact fractions of "
         f"time and impacts per mesh period at {c['points']} speeds "
         f"{c['rpm'][0]:g} - {c['rpm'][1]:g} rpm ({'a sweep' if c['sweep'] else 'each from rest'}, "
         f"{c['transient']} transient + {c['periods']} recorded mesh periods per speed).")
    doc.table(["response period", "speeds", "rpm", "time apart", "back-side contact"],
              [[r["period"] or "none detected", r["speeds"], _rpm_span(r["rpm"]),
                _pct(r["separation_fraction"]), _pct(r["back_contact_fraction"])]
               for r in c["regimes"]])
    doc.p("Datasets (netCDF): parts/nvh/waterfall.nc, order_cuts.nc, order_track.nc, "
          "runup_contact_loss.nc, contact_loss.nc and one spectrum per speed.")

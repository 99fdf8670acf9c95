"""``geardyn nvh``: NVH views of a helical pair in engineering units (``geardyn.nvh``).

Subcommands: ``waterfall`` (a run-up's waterfall / Campbell map with mesh-order lines, order
cuts and order tracking), ``spectrum`` (the DTE or mesh-force spectrum at one speed, in Hz and
orders) and ``contact-loss`` (contact-loss and back-side contact fractions and impacts per mesh
period against speed).  The pair is the seed's Table 2 (``HelicalPair.seed_table2()``) at the
operating point of the flags.  Bad input ends with one line ``geardyn: error: ...`` on stderr
and exit code 2 (a library ``ValueError`` / ``TypeError`` becomes a ``click.UsageError``, before
any long computation where it can be checked up front).
"""

from __future__ import annotations

import functools
import math

import click

from .common import emit, ensure_out, json_option, out_option, save_fig
from .options import declare
from .progress import CommandProgress, progress_option

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}
#: spectral lines listed by ``geardyn nvh spectrum`` at most
LINES = 20


def _fail(exc: Exception):
    raise click.UsageError(" ".join(str(exc).split())) from None


def _positive(name: str, value: float) -> float:
    if not (math.isfinite(value) and value > 0.0):
        raise click.UsageError(f"{name} {value:g} violates the rule {name} > 0")
    return value


def pair_options(f):
    """The operating point of the Table 2 pair; the command receives ``pair``, ``op``,
    ``scaling`` and ``model`` (at the operating point's speed)."""

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        from ..gears import HelicalPair, OperatingPoint

        keys = ("torque", "te_um", "backlash_um", "zeta", "bc_um", "chi")
        torque, te, backlash, zeta, bc, chi = (kwargs.pop(k) for k in keys)
        try:
            pair = HelicalPair.seed_table2()
            op = OperatingPoint(torque_Nm=torque, speed_rpm=6000.0, backlash_um=backlash,
                                te_amplitude_um=te, zeta=zeta, bc_um=bc)
            kwargs.update(pair=pair, op=op, scaling=op.scaling(pair),
                          model=op.to_model(pair, chi=chi))
        except (ValueError, TypeError) as exc:
            _fail(exc)
        return f(*args, **kwargs)

    for opt in reversed((
            click.option("--torque", type=float, default=17.0, show_default=True,
                         help="input (pinion) torque [N m]"),
            click.option("--te", "te_um", type=float, default=1.5, show_default=True,
                         help="transmission-error amplitude [um]"),
            click.option("--backlash", "backlash_um", type=float, default=8.0,
                         show_default=True, help="normal backlash [um]"),
            click.option("--zeta", type=float, default=0.04, show_default=True,
                         help="damping ratio (a fraction)"),
            click.option("--bc", "bc_um", type=float, default=10.0, show_default=True,
                         help="characteristic length bc of y = x / bc [um]"),
            click.option("--chi", type=float, default=None,
                         help="mesh-stiffness fluctuation chi [default: the pair's first "
                              "contact-line harmonic]"),
            click.option("--observable", type=click.Choice(("dte", "force")), default="dte",
                         show_default=True,
                         help="dte: dynamic transmission error [um]; force: dynamic mesh "
                              "force [N]"))):
        wrapper = opt(wrapper)
    return wrapper


def _check_speeds(scaling, op, *rpm):
    """The unit checks of ``geardyn.gears`` (pitch-line velocity, quasi-static Omega) at the
    speeds ``rpm``, before any work."""
    for r in rpm:
        scaling.model(r, op.backlash_um)


def _write(out, items, figures) -> list[str]:
    """Write the Datasets (netCDF, atomically) and the figures (png, svg) into ``out``."""
    from ..storage import write_netcdf

    files = [str(write_netcdf(ds, out / f"{name}.nc")) for name, ds in items]
    for stem, fig in figures:
        files += save_fig(fig, out / stem)
    return files


@click.group("nvh", context_settings=CONTEXT,
             epilog="\b\nExamples:\n"
             "  geardyn nvh waterfall --from 7800 --to 10000 --rate 20000 --out runs/nvh\n"
             "  geardyn nvh spectrum --rpm 12000 --json\n"
             "  geardyn nvh contact-loss --from 4000 --to 19000 --points 31 --out runs/nvh")
def nvh():
    """NVH views of the Table 2 helical pair in engineering units: run-up waterfall with mesh
    orders, order cuts, DTE spectra, contact loss against speed."""


@nvh.command("waterfall", context_settings=CONTEXT)
@pair_options
@declare(("--from", "rpm_from", float, 7800.0, "run-up start speed [rpm]"),
         ("--to", "rpm_to", float, 10000.0, "end speed [rpm] (below --from: a run-down)"),
         ("--rate", float, 20000.0, "speed change [rpm/s] (> 0; its sign follows --from/--to)"),
         ("--window", float, 0.01,
          "window of the short-time spectra [s] (frequency resolution 1 / window)"),
         ("--overlap", float, 0.5, "overlap of consecutive windows, 0 <= overlap < 1"))
@click.option("--orders", "max_order", type=click.IntRange(1, 100), default=5,
              show_default=True, help="mesh orders 1..N drawn and cut")
@click.option("--samples", type=click.IntRange(8, 1024), default=32, show_default=True,
              help="exact samples per mesh period (orders up to samples / 2)")
@click.option("--block", type=click.IntRange(1, 100_000), default=16, show_default=True,
              help="mesh periods per order-tracking block (order resolution 1 / block)")
@out_option(help_text="write waterfall.nc, order_cuts.nc, order_track.nc, "
                      "runup_contact_loss.nc (per mesh period) and their figures (png, svg) "
                      "here")
@progress_option
@json_option
def waterfall_cmd(pair, op, scaling, model, observable, rpm_from, rpm_to, rate, window,
                  overlap, max_order, samples, block, out, progress, as_json):
    """A run-up (geardyn.run_up) from --from to --to at --rate rpm/s as a waterfall of the DTE
    or mesh force against speed with the mesh-order lines k z1 rpm / 60, its order cuts and
    the order-tracked order spectrum."""
    from .. import nvh as N
    from ..plots.nvh import plot_contact_loss, plot_order_cuts, plot_waterfall
    from ..runup import SpeedRamp, run_up

    for name, v in (("--from", rpm_from), ("--to", rpm_to), ("--rate", rate),
                    ("--window", window)):
        _positive(name, v)
    if rpm_from == rpm_to:
        raise click.UsageError(f"--from and --to are both {rpm_from:g} rpm: a run-up must "
                               "change the speed")
    duration = abs(rpm_to - rpm_from) / rate
    if window > duration:
        raise click.UsageError(f"--window {window:g} s is longer than the run "
                               f"({duration:.4g} s from {rpm_from:g} to {rpm_to:g} rpm at "
                               f"{rate:g} rpm/s)")
    if not 0.0 <= overlap < 1.0:
        raise click.UsageError(f"--overlap {overlap:g} violates the rule 0 <= overlap < 1")
    out = ensure_out(out)
    orders = list(range(1, max_order + 1))
    try:
        _check_speeds(scaling, op, rpm_from, rpm_to)
        ramp = SpeedRamp.from_rpm(scaling, rpm_from, rpm_to,
                                          math.copysign(rate, rpm_to - rpm_from))
        N.observable(model, observable, scaling)
        with CommandProgress("nvh waterfall", progress, as_json) as pg:
            with pg.stage(f"run-up {rpm_from:g} -> {rpm_to:g} rpm at {rate:g} rpm/s"):
                r = run_up(model, ramp, scaling=scaling)
            with pg.stage(f"dense signal, {len(r)} mesh periods x {samples} samples"):
                sig = N.runup_signal(model, r, observable=observable, scaling=scaling,
                                     samples_per_period=samples)
            with pg.stage("waterfall, order cuts, order tracking"):
                wf = N.waterfall(sig, window=window, overlap=overlap, orders=orders)
                cuts = N.order_cuts(wf)
                track = N.order_track(sig, min(block, len(r)))
    except (ValueError, TypeError) as exc:
        _fail(exc)
    a1 = cuts["amplitude"].sel(order=1.0).values
    j = int(a1.argmax())
    units = wf["amplitude"].attrs["units"]
    data = {"operating_point": {"torque_Nm": op.torque_Nm, "backlash_um": op.backlash_um,
                                "te_amplitude_um": op.te_amplitude_um, "zeta": op.zeta,
                                "bc_um": op.bc_um},
            "observable": observable, "units": units, "rpm_from": rpm_from, "rpm_to": rpm_to,
            "rpm_per_s": rate, "mesh_periods": len(r), "status": r.status,
            "message": r.message, "windows": int(wf.sizes["time"]),
            "frequency_resolution_hz": wf.attrs["frequency_resolution"],
            "order1_max": float(a1[j]), "order1_max_rpm": float(cuts["rpm"].values[j]),
            "order_max": {f"{k:g}": float(cuts["amplitude"].sel(order=float(k)).max())
                          for k in orders}}
    per_period = sig.drop_vars(["value", "time", "tau", "theta"])  # the period axis
    data["separation_fraction_max"] = float(per_period["separation_fraction"].max())
    data["back_impacts"] = int(round(float(per_period["back_impacts_per_period"].sum())))
    if out is not None:
        data["files"] = _write(out, (("waterfall", wf), ("order_cuts", cuts),
                                     ("order_track", track), ("runup_contact_loss", per_period)),
                               (("waterfall", plot_waterfall(wf)),
                                ("order_cuts", plot_order_cuts(cuts)),
                                ("runup_contact_loss", plot_contact_loss(per_period))))
    text = "\n".join(
        [f"run-up {rpm_from:g} -> {rpm_to:g} rpm at {rate:g} rpm/s: {len(r)} mesh periods, "
         f"{data['windows']} windows of {window:g} s (df = "
         f"{data['frequency_resolution_hz']:.4g} Hz)",
         f"  order 1 of the {observable}: largest {a1[j]:.4g} {units} at "
         f"{data['order1_max_rpm']:.0f} rpm",
         f"  contact loss per mesh period: up to {data['separation_fraction_max']:.3f} of the "
         f"time apart; {data['back_impacts']} back-flank impacts"]
        + [f"  order {k}: max {v:.4g} {units}" for k, v in data["order_max"].items()]
        + ([f"  files: {', '.join(data['files'])}"] if out is not None else []))
    emit(as_json, data, text)


@nvh.command("spectrum", context_settings=CONTEXT)
@pair_options
@click.option("--rpm", type=float, default=9000.0, show_default=True, help="pinion speed [rpm]")
@click.option("--periods", type=click.IntRange(1, 100_000), default=32, show_default=True,
              help="mesh periods in the transform (a multiple of the response's period)")
@click.option("--transient", type=click.IntRange(0, 10_000_000), default=300,
              show_default=True, help="mesh periods discarded first")
@click.option("--samples", type=click.IntRange(8, 8192), default=128, show_default=True,
              help="exact samples per mesh period (orders up to samples / 2)")
@click.option("--max-order", type=float, default=10.0, show_default=True,
              help="largest order drawn and listed")
@out_option(help_text="write spectrum.nc and the figure spectrum (png, svg) here")
@progress_option
@json_option
def spectrum_cmd(pair, op, scaling, model, observable, rpm, periods, transient, samples,
                 max_order, out, progress, as_json):
    """The steady-state spectrum of the DTE (or mesh force) at one speed, in Hz and in mesh
    orders (exact lines: a whole number of periods, no window)."""
    import numpy as np

    from .. import nvh as N
    from ..plots.nvh import plot_spectrum

    _positive("--rpm", rpm)
    _positive("--max-order", max_order)
    out = ensure_out(out)
    try:
        _check_speeds(scaling, op, rpm)
        with CommandProgress("nvh spectrum", progress, as_json) as pg:
            with pg.stage(f"{transient} transient + {periods} mesh periods at {rpm:g} rpm"):
                sp = N.dte_spectrum(model, rpm=rpm, scaling=scaling, observable=observable,
                                    periods=periods, transient=transient,
                                    samples_per_period=samples)
    except (ValueError, TypeError) as exc:
        _fail(exc)
    order = sp["order"].values
    amp = sp["amplitude"].values
    units = sp["amplitude"].attrs["units"]
    sel = (order > 0) & (order <= max_order)
    top = float(amp[sel].max()) if sel.any() else 0.0
    # the lines above 1e-3 of the largest, at most LINES of them (the largest), by order
    idx = [i for i in np.flatnonzero(sel) if amp[i] >= 1e-3 * top]
    idx = sorted(sorted(idx, key=lambda i: -amp[i])[:LINES])
    lines = [(float(order[i]), float(sp["frequency"].values[i]), float(amp[i])) for i in idx]
    data = {"rpm": rpm, "observable": observable, "units": units,
            "mesh_frequency_hz": sp.attrs["mesh_frequency"], "period": sp.attrs["period"],
            "status": sp.attrs["status"], "mean": sp.attrs["mean"], "rms": sp.attrs["rms"],
            "lines": [{"order": o, "frequency_hz": f, "amplitude": a} for o, f, a in lines]}
    if out is not None:
        data["files"] = _write(out, (("spectrum", sp),),
                               (("spectrum", plot_spectrum(sp, max_order=max_order)),))
    text = "\n".join(
        [f"{observable} spectrum at {rpm:g} rpm (mesh {data['mesh_frequency_hz']:.6g} Hz, "
         f"period {data['period'] or 'not detected'}): mean {data['mean']:.5g} {units}, "
         f"RMS {data['rms']:.4g} {units}"]
        + [f"  order {o:7.4g}  {f:10.1f} Hz  {a:.4g} {units}" for o, f, a in lines]
        + ([f"  files: {', '.join(data['files'])}"] if out is not None else []))
    emit(as_json, data, text)
    return 0 if sp.attrs["status"] == 0 else 1


@nvh.command("contact-loss", context_settings=CONTEXT)
@pair_options
@declare(("--from", "rpm_from", float, 4000.0, "first speed [rpm]"),
         ("--to", "rpm_to", float, 19000.0, "last speed [rpm]"),
         ("--points", click.IntRange(1, 100_000), 31, "speeds from --from to --to"),
         ("--periods", click.IntRange(1, 100_000), 32, "mesh periods recorded per speed"))
@click.option("--transient", type=click.IntRange(0, 10_000_000), default=300,
              show_default=True, help="mesh periods discarded per speed")
@click.option("--sweep/--no-sweep", default=True, show_default=True,
              help="start each speed from the previous end state (else from rest)")
@out_option(help_text="write contact_loss.nc and the figure contact_loss (png, svg) here")
@progress_option
@json_option
def contact_loss_cmd(pair, op, scaling, model, observable, rpm_from, rpm_to, points, periods,
                     transient, sweep, out, progress, as_json):
    """Contact-loss (teeth apart) and back-side contact fractions of time and impacts per mesh
    period against speed, exact from the crossing events of geardyn.simulate."""
    import numpy as np

    from .. import nvh as N
    from ..plots.nvh import plot_contact_loss

    _positive("--from", rpm_from)
    _positive("--to", rpm_to)
    out = ensure_out(out)
    rpm = np.linspace(rpm_from, rpm_to, points)
    try:
        _check_speeds(scaling, op, rpm_from, rpm_to)
        with CommandProgress("nvh contact-loss", progress, as_json) as pg:
            with pg.stage(f"{points} speeds {rpm_from:g} -> {rpm_to:g} rpm", total=points) as st:
                ds = N.contact_loss(model, rpm=rpm, scaling=scaling, periods=periods,
                                    transient=transient, sweep=sweep, progress=st.update)
    except (ValueError, TypeError) as exc:
        _fail(exc)
    names = ("separation_fraction", "back_contact_fraction", "impacts_per_period",
             "back_impacts_per_period", "period")
    data = {"rpm": rpm, "sweep": sweep, **{n: ds[n].values for n in names}}
    if out is not None:
        data["files"] = _write(out, (("contact_loss", ds),),
                               (("contact_loss", plot_contact_loss(ds)),))
    rows = [f"{'rpm':>9} {'apart':>7} {'back':>7} {'imp/T':>6} {'back/T':>6} period"]
    rows += [f"{r:9.0f} {a:7.4f} {b:7.4f} {i:6.3f} {j:6.3f} {p or '-':>6}" for r, a, b, i, j, p
             in zip(rpm, *(data[n] for n in names), strict=True)]
    emit(as_json, data, "\n".join(
        [f"contact loss of the Table 2 pair at {op.torque_Nm:g} N m, backlash "
         f"{op.backlash_um:g} um ({'sweep' if sweep else 'each from rest'}):"] + rows
        + ([f"  files: {', '.join(data['files'])}"] if out is not None else [])))

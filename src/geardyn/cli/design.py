"""``geardyn design``: design maps, danger zones in rpm and a report section for a helical pair.

The click command object is ``design`` (registered lazily by the CLI group in
``geardyn.cli.main``).  Bad input ends with one line ``geardyn: error: ...`` on stderr and exit
code 2: click's usage errors do that themselves, and a ``ValueError`` / ``TypeError`` from the
library (impossible geometry, unit mistakes with hints) is turned into a ``click.UsageError``
here, so the command behaves the same when it is run on its own.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from .common import OutDir, limit_options

BACKLASH_KINDS = ("normal", "transverse", "circumferential")


class _Error(click.UsageError):
    """A usage error printed as the single line ``geardyn: error: <message>``."""

    def show(self, file=None):
        click.echo(f"geardyn: error: {self.format_message()}", err=True,
                   file=file or sys.stderr)


def _fail(exc: Exception):
    msg = " ".join(str(exc).split())
    raise _Error(msg) from exc


def _range(name, lo, hi):
    if not lo < hi:
        raise _Error(f"{name}: the lower end must be below the upper end, got {lo:g} {hi:g}")


@click.command("design", context_settings={"help_option_names": ["-h", "--help"],
                                             "max_content_width": 100},
               epilog="\b\nExamples:\n"
               "  geardyn design --out runs/design\n"
               "  geardyn design --torque 17 --backlash 8 --out runs/design_8um")
@click.option("--z1", type=int, default=25, show_default=True, help="pinion teeth")
@click.option("--z2", type=int, default=46, show_default=True, help="gear teeth")
@click.option("--module", "mn", type=float, default=3.0, show_default=True,
              help="normal module [mm]")
@click.option("--pressure-angle", "alpha_n", type=float, default=20.0, show_default=True,
              help="normal pressure angle [deg]")
@click.option("--helix-angle", "beta", type=float, default=21.0, show_default=True,
              help="helix angle [deg]")
@click.option("--face-width", "width", type=float, default=30.0, show_default=True,
              help="face width [mm]")
@click.option("--torque", type=float, default=17.0, show_default=True,
              help="input (pinion) torque [N m]")
@click.option("--te", "te_um", type=float, default=1.5, show_default=True,
              help="transmission-error amplitude [um]")
@click.option("--zeta", type=float, default=0.04, show_default=True,
              help="damping ratio (a fraction)")
@click.option("--bc", "bc_um", type=float, default=10.0, show_default=True,
              help="characteristic length bc of y = x / bc [um]")
@click.option("--backlash", "backlash_um", type=float, default=None,
              help="design backlash [um] (danger zones are computed there); default: the "
                   "recommended minimum normal backlash of ISO/TR 10064-2, jbn,min = 2/3 (0.06 "
                   "+ 0.0005 a + 0.03 mn) mm (138 um for the default pair)")
@click.option("--backlash-kind", type=click.Choice(BACKLASH_KINDS), default="normal",
              show_default=True, help="what the backlash values are")
@click.option("--speed-range", nargs=2, type=float, default=(2000.0, 19000.0),
              show_default=True, help="pinion speed range of the maps [rpm]")
@click.option("--speed-points", type=click.IntRange(2, 100_000), default=120,
              show_default=True, help="speeds on the map axis")
@click.option("--backlash-range", nargs=2, type=float, default=None,
              help="backlash range of the maps [um]; default: 0.5 to 1.5 times the design "
                   "backlash")
@click.option("--backlash-points", type=click.IntRange(2, 100_000), default=9,
              show_default=True, help="backlash values on the map axis")
@click.option("--ics", type=click.IntRange(1, 20), default=3, show_default=True,
              help="initial conditions per point: an n x n grid (plus run-up and run-down)")
@click.option("--line-ics", type=click.IntRange(1, 20), default=5, show_default=True,
              help="n x n initial conditions per speed at the design backlash (danger zones)")
@click.option("--transient", type=click.IntRange(1, 100_000), default=300, show_default=True,
              help="transient periods per run")
@click.option("--record", type=click.IntRange(8, 10_000), default=64, show_default=True,
              help="recorded periods per run (period detection up to record / 2, max 16)")
@click.option("--speed", "speeds", type=float, multiple=True, default=(6000.0, 9000.0),
              show_default=True, help="operating speed(s) for the basin robustness [rpm]")
@click.option("--basin-resolution", type=click.IntRange(10, 2000), default=100,
              show_default=True, help="cells per axis of the basin grids")
@click.option("--model", "map_model", type=click.Choice(("seed", "geometric")), default="seed",
              show_default=True,
              help="the model of the maps and danger zones: the seed's one-harmonic model "
                   "(stiffness fluctuation chi, TE amplitude --te) or the mesh stiffness and "
                   "transmission error from the geometry (thin-slice model, --harmonics, "
                   "--grade; generic flow, about 100x slower); curves and basins are the seed "
                   "model's")
@click.option("--harmonics", type=click.IntRange(1, 50), default=5, show_default=True,
              help="harmonics of stiffness and TE kept with --model geometric")
@click.option("--grade", type=int, default=None,
              help="ISO 1328 accuracy grade of the pitch and profile deviations with --model "
                   "geometric [default: none, perfect flanks]")
@click.option("--curves/--no-curves", default=True, show_default=True,
              help="overlay SN / PD / GR curves (period-1 continuation per backlash value)")
@click.option("--basins/--no-basins", "do_basins", default=True, show_default=True,
              help="basin-robustness figure")
@click.option("--out", "out_dir", type=OutDir(file_okay=False), default="design_out",
              show_default=True, help="output directory")
@click.option("--store/--no-store", default=True, show_default=True,
              help="resumable zarr stores under OUT (rerun to resume an interrupted map)")
@click.option("--overwrite", is_flag=True, help="replace stores made with other settings")
@click.option("--scheduler", default="local", show_default=True,
              help="'local' (LocalCluster on loopback), 'serial' (this process) or a "
                   "scheduler address tcp://HOST:PORT")
@click.option("--workers", type=click.IntRange(1, 1024), default=2, show_default=True,
              help="workers of the local cluster")
@click.option("--formats", default="png,svg", show_default=True,
              help="figure formats, comma separated")
@click.option("--json", "as_json", is_flag=True,
              help="print machine-readable JSON on stdout (the danger zones, the map's axes, "
                   "the files written) instead of the text")
@limit_options
def design(z1, z2, mn, alpha_n, beta, width, torque, te_um, zeta, bc_um, backlash_um,
           backlash_kind, speed_range, speed_points, backlash_range, backlash_points, ics,
           line_ics, transient, record, speeds, map_model, harmonics, grade,
           basin_resolution, curves, do_basins, out_dir, store, overwrite, scheduler, workers,
           formats, as_json):
    """Design maps of a helical pair (default: the seed's Table 2, 25/46 teeth, mn 3 mm,
    alpha_n 20 deg, beta 21 deg, b 30 mm, steel) over pinion speed x backlash; prints the
    danger zones in rpm at the design backlash and writes the maps (PNG + SVG), the datasets
    and a report section to OUT."""
    import numpy as np

    from ..gears import HelicalPair, OperatingPoint
    from ..gears import design as D
    from ..scaleout import check_scheduler, cluster_client

    _range("--speed-range", *speed_range)
    if backlash_range is not None:
        _range("--backlash-range", *backlash_range)
    fmts = tuple(f.strip().lower() for f in formats.split(",") if f.strip())
    for f in fmts:
        if f not in ("png", "svg", "pdf"):
            raise _Error(f"--formats: unknown format {f!r} (png, svg, pdf)")
    iso_default = backlash_um is None
    try:
        sched = check_scheduler(scheduler)
        pair = HelicalPair.seed_table2(z1=z1, z2=z2, mn=mn, alpha_n_deg=alpha_n,
                                       beta_deg=beta, width=width)
        if iso_default:
            backlash_um = _iso_min_backlash(pair, backlash_kind)
        if backlash_range is None:
            backlash_range = (0.5 * backlash_um, 1.5 * backlash_um)
        op = OperatingPoint(torque_Nm=torque, speed_rpm=float(speeds[0]) if speeds else
                            float(np.mean(speed_range)), backlash_um=backlash_um,
                            te_amplitude_um=te_um, zeta=zeta, bc_um=bc_um,
                            backlash_kind=backlash_kind)
        rpm = np.linspace(*speed_range, speed_points)
        bl = np.linspace(*backlash_range, backlash_points)
        D.design_axes(pair, op, rpm=rpm, backlash_um=bl)  # unit checks before any work
        D.design_axes(pair, op, rpm=rpm, backlash_um=[backlash_um])
        for s in speeds:
            D.design_axes(pair, op, rpm=[s], backlash_um=[backlash_um])
        settings = {"transient": transient, "record": record,
                    "max_period": min(16, record // 2), "lle_periods": max(record, 300)}
        if map_model == "geometric":
            from ..gears.te import Deviations

            geometry = {"order": harmonics}
            if grade is not None:
                geometry["deviations"] = Deviations.from_grade(pair, grade, lead=False)
            settings.update(model="geometric", geometry=geometry)
        elif grade is not None:
            raise ValueError(f"--grade {grade}: the accuracy grade enters the geometric model "
                             f"only (--model geometric)")
        for axis, n_ics in ((bl, ics), ([backlash_um], line_ics)):  # resources, up front
            D.design_map(pair, op, rpm=rpm, backlash_um=axis, ics=n_ics, check_only=True,
                         **settings)
    except (ValueError, TypeError) as exc:
        _fail(exc)
    if iso_default:  # after the checks: an error stays one line on stderr
        click.echo(f"design backlash {backlash_um:.4g} um ({backlash_kind}): the recommended "
                   f"minimum of ISO/TR 10064-2 for this pair (jbn,min = "
                   f"{pair.min_backlash_um:.4g} um normal)", err=True)
    if map_model == "geometric" and (curves or (do_basins and speeds)):
        click.echo("--model geometric: the maps and danger zones use the stiffness and TE from "
                   "the geometry; the curves and the basin robustness are the seed "
                   "one-harmonic model's", err=True)
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _Error(f"--out: cannot create {out}: {exc.strerror}") from exc
    from ..storage import directory_lock

    click.get_current_context().with_resource(directory_lock(
        out, f"--out {out}: another geardyn process is writing into this directory (it holds "
             f"the lock {out / '.geardyn.lock'})", _Error))

    def bar(label):
        state = {"t": time.perf_counter()}

        def cb(done, total, key):
            if time.perf_counter() - state["t"] > 5 or done == total:
                state["t"] = time.perf_counter()
                click.echo(f"  {label}: {done}/{total} rows", err=True)
        return cb

    from ..plots.design import plot_basin_robustness, plot_danger_zones, plot_design_map
    from ..plots.diagram import save_figure
    from ..storage import atomic_write_text, write_netcdf

    t0 = time.perf_counter()
    try:
        with cluster_client(sched, workers) as client:
            where = client if client is not None else "serial"
            click.echo(f"geardyn design: map {speed_points} x {backlash_points} "
                       f"({speed_points * backlash_points} points, {ics * ics} ICs + 2 "
                       f"sweeps each) on {scheduler}"
                       + (f" ({workers} workers)" if scheduler == "local" else ""), err=True)
            dm = D.design_map(pair, op, rpm=rpm, backlash_um=bl, ics=ics, scheduler=where,
                              store=out / "design_map.zarr" if store else None,
                              overwrite=overwrite, progress=bar("map"), **settings)
            line = D.design_map(pair, op, rpm=rpm, backlash_um=[backlash_um], ics=line_ics,
                                scheduler=where,
                                store=out / "design_line.zarr" if store else None,
                                overwrite=overwrite, **settings)
            cv = None
            if curves:
                cv = D.bifurcation_curves(pair, op, rpm=rpm, backlash_um=bl, scheduler=where)
        rob = bas = None
        if do_basins and speeds:
            rob, bas = D.basin_robustness(pair, op, rpm=list(speeds),
                                          resolution=(basin_resolution, basin_resolution))
    except (ValueError, TypeError) as exc:
        _fail(exc)
    if map_model == "geometric":  # the report says which flanks the geometric model has
        for ds in (dm, line):
            ds.attrs["accuracy_grade"] = "none" if grade is None else int(grade)
    zones = D.danger_zones(line)
    if not as_json:
        click.echo(D.format_danger_zones(zones, line))
    figs = []
    for stem, fig in (("design_map", plot_design_map(dm, cv)),
                      ("danger_zones", plot_danger_zones(line, zones))):
        figs += save_figure(fig, out / stem, fmts, dpi=150)
    if rob is not None:
        figs += save_figure(plot_basin_robustness(rob, bas), out / "basin_robustness", fmts,
                            dpi=150)
    for name, ds in (("design_map", dm), ("design_line", line)):
        write_netcdf(ds, out / f"{name}.nc")
    if cv is not None:
        write_netcdf(cv, out / "bifurcation_curves.nc")
    if rob is not None:
        write_netcdf(rob, out / "basin_robustness.nc")
    pngs = [p.name for p in figs if p.suffix == ".png"] or [p.name for p in figs]
    text = D.report_section(dm, zones, curves=cv, robustness=rob, figures=pngs)
    atomic_write_text(out / "design_report.md", text)
    seconds = time.perf_counter() - t0
    click.echo(f"wrote {len(figs)} figures, datasets and design_report.md to {out} "
               f"({seconds:.1f} s)", err=True)
    if as_json:
        import dataclasses

        from .common import emit

        files = [str(p) for p in figs] + [str(out / f"{n}.nc") for n in (
            "design_map", "design_line", *(["bifurcation_curves"] if cv is not None else []),
            *(["basin_robustness"] if rob is not None else []))] + [str(out / "design_report.md")]
        data = {"pair": pair.summary(), "operating_point": dataclasses.asdict(op),
                "design_backlash_um": backlash_um, "backlash_kind": backlash_kind,
                "map": {"speed_range_rpm": list(speed_range), "speed_points": speed_points,
                        "backlash_range_um": list(backlash_range),
                        "backlash_points": backlash_points, "ics": ics, "line_ics": line_ics,
                        **{k: v for k, v in settings.items() if k not in ("model", "geometry")}},
                "model": map_model, **({"harmonics": harmonics, "grade": grade}
                                       if map_model == "geometric" else {}),
                "danger_zones": [dataclasses.asdict(z) for z in zones],
                "files": files, "seconds": seconds}
        emit(True, data, "")


def _iso_min_backlash(pair, kind):
    """ISO/TR 10064-2's recommended minimum normal backlash of ``pair``, as backlash ``kind``."""
    from ..gears import OperatingPoint

    sc = OperatingPoint(torque_Nm=0.0, speed_rpm=1000.0, backlash_um=0.0).scaling(pair)
    return float(sc.backlash_um_of_transverse(sc.transverse_backlash_um(pair.min_backlash_um),
                                              kind))



"""``geardyn plane``: a two-parameter brute-force map (``geardyn.parameter_plane``) of the gear
pair or any model: per point the dominant attractor, coexistence, hysteresis and the largest
Lyapunov exponent, in this process or on the dask scale-out (``--scheduler``)."""

from __future__ import annotations

import click

from . import common
from .progress import CommandProgress, progress_option
from .sweeps import (
    SWEEPS,
    axes_options,
    check_axes,
    check_plane_budget,
    max_period_of,
    round_sig,
    run_options,
)

#: the gear pair's grid of initial conditions per point (``--grid``'s default)
GRID = (3, 3)


@click.command("plane", epilog="\b\nExamples:\n"
               "  geardyn plane --x-from 0.8 --x-to 1.6 --nx 41 --y b --y-from 0.2 --y-to 0.8 "
               "--ny 13\n"
               "  geardyn plane --x-from 0.8 --x-to 1.6 --nx 161 --y-from 0.2 --y-to 0.8 "
               "--ny 61 --scheduler local --workers 2 --out runs/plane\n"
               "  geardyn plane --model one_sided_stop --x-from 0.6 --x-to 1.6 --nx 21 "
               "--y gap --y-from 0.3 --y-to 0.9 --ny 7 --json")
@common.any_model_options
@axes_options(x_help="the parameter along the rows (the sweeps run along it)", counts=True,
              x_lo="first x value", x_hi="last x value (> --x-from)", y_lo="first y value",
              y_hi="last y value (> --y-from)")
@click.option("--grid", type=common.Cells(1, 50), default=None,
              help="grid of initial conditions per point (N or NxM) in the gear pair's "
                   "default box [default 3x3]; other models run the sweeps only")
@click.option("--sweeps", type=click.Choice(tuple(SWEEPS)), default="both", show_default=True,
              help="continuation sweeps along x (each value starts from the last)")
@click.option("--observable", default=None, metavar="NAME",
              help="state coordinate whose range is mapped for a model other than the gear "
                   "pair [default: its first]")
@run_options(transient=300, record=64, lle_periods=500, each="point", chunk_of="x values",
             big="planes")
@common.out_option(help_text="write the plane (plane.zarr), its figure (plane.png, plane.svg); the "
                      "rows are resumable there (store.zarr)")
@progress_option
@common.json_option
def plane(model, x_param, x_lo, x_hi, nx, y_param, y_lo, y_hi, ny, grid, sweeps, observable,
          transient, record, lle_periods, max_period, chunk, scheduler, workers, out, progress,
          as_json):
    """Two-parameter brute-force map: every row (one y value) is a multi-initial-condition
    bifurcation diagram over x; every point is reduced to its dominant attractor, the number
    of coexisting attractors, sweep hysteresis and the largest Lyapunov exponent."""
    gear = common.gear_engine(model)
    name = type(model).__name__
    if ny == 1 and y_hi != y_lo:
        raise click.UsageError(f"--ny 1 is the single row --y-from {y_lo:g}; give --y-to "
                               f"{y_lo:g} too")
    y_param = check_axes(model, x_param, y_param, x_lo, x_hi, y_lo,
                         y_hi if ny > 1 else y_lo + 1.0)
    if not gear and grid is not None:
        raise click.UsageError(f"--grid is the gear pair's grid of initial conditions; the "
                               f"plane of {name} runs the sweeps")
    if gear and observable is not None:
        raise click.UsageError("--observable applies to a model other than the gear pair")
    if not gear and observable is not None and observable not in model.state_names:
        raise click.UsageError(f"Invalid value for '--observable': {observable!r} is not a "
                               f"state coordinate of {name}; choose from "
                               f"{', '.join(model.state_names)}")
    sw = SWEEPS[sweeps]
    if not gear and not sw:
        raise click.UsageError(f"--sweeps none leaves no runs: the plane of {name} runs the "
                               f"sweeps only")
    mp = max_period_of(record, max_period)
    if scheduler != "auto":
        from ..scaleout import check_scheduler

        check_scheduler(scheduler)
    import numpy as np  # (not the numerics: the plane is refused before those load)

    xv, yv = np.linspace(x_lo, x_hi, nx), np.linspace(y_lo, y_hi, ny)
    grid = (GRID if grid is None else grid) if gear else None
    n_runs = (grid[0] * grid[1] if gear else 0) + len(sw)
    try:
        check_plane_budget(model, x_param, xv, y_param, yv, n_runs, transient, record,
                           max(record, lle_periods), in_memory=out is None)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    out = common.ensure_out(out)

    import warnings

    from ..diagram.plane import parameter_plane
    from ..diagram.runlog import run_record

    kw = {"grid": grid, "chunk": chunk} if gear else \
        {"observable": observable}  # sweeps start at the static equilibrium, else the origin
    with warnings.catch_warnings(), CommandProgress("plane", progress, as_json) as pg, \
            pg.stage(f"{y_param} x {x_param} plane, {ny} x {nx} points (rows done)",
                     total=ny) as st:
        warnings.simplefilter("ignore")
        done: set[int] = set()

        def report(row, n_rows, ev):
            if ev is None or ev.step == ev.n_steps - 1:
                done.add(row)
                st.update(len(done), n_rows)

        ds = parameter_plane(model, x_param, xv, y_param, yv, sweeps=sw, transient=transient,
                             record=record, lle_periods=lle_periods, max_period=mp,
                             store=None if out is None else out / "store.zarr",
                             scheduler=scheduler, workers=workers, progress=report, **kw)
    data = plane_summary(ds)
    data.update({"model": common.model_dict(model), "x_param": x_param, "y_param": y_param,
                 "scheduler": run_record(ds).get("scheduler", "none (this process)"),
                 "workers": int(run_record(ds).get("workers", 1))})
    if out is not None:
        from ..plots.diagram import plot_plane
        from ..storage import write_zarr
        from .common import save_fig

        write_zarr(ds, out / "plane.zarr")
        data["files"] = [str(out / "plane.zarr")] + save_fig(plot_plane(ds), out / "plane")
    common.emit(as_json, data, _text(data, model, out))
    return 0


def plane_summary(ds) -> dict:
    """The plane's axes and per-point maps (rows: y values) as JSON-able data, with counts of
    the dominant motions, coexistence, hysteresis and positive exponents."""
    import numpy as np

    xp, yp = ds.attrs["x_param"], ds.attrs["y_param"]
    motion = ds["dominant_motion"].values
    lle = ds["max_lle"].values
    kinds, counts = np.unique(motion.astype(str), return_counts=True)
    return {
        "x_values": [round_sig(v) for v in ds[xp].values],
        "y_values": [round_sig(v) for v in ds[yp].values],
        "points": int(motion.size),
        "dominant_motion_counts": {str(k): int(c) for k, c in zip(kinds, counts, strict=True)},
        "coexistence_points": int((ds["n_attractors"].values > 1).sum()),
        "hysteresis_points": int(ds["hysteresis"].values.astype(bool).sum()),
        "positive_lle_points": int(np.nansum(lle > 0)),
        "dominant_label": ds["dominant_label"].values.astype(str).tolist(),
        "dominant_motion": motion.astype(str).tolist(),
        "dominant_period": ds["dominant_period"].values.astype(int).tolist(),
        "n_attractors": ds["n_attractors"].values.astype(int).tolist(),
        "max_lle": lle.tolist(),
    }


def _text(data, model, out) -> str:
    xs, ys = data["x_values"], data["y_values"]
    where = "" if str(data["scheduler"]).startswith("none") else f", on {data['scheduler']}"
    lines = [f"parameter plane {data['y_param']} x {data['x_param']}: {data['x_param']} in "
             f"[{xs[0]:g}, {xs[-1]:g}] ({len(xs)} values) x {data['y_param']} in "
             f"[{ys[0]:g}, {ys[-1]:g}] ({len(ys)} values){where} at {common.model_line(model)}",
             "  dominant attractor: " + ", ".join(
                 f"{k} {v}" for k, v in sorted(data["dominant_motion_counts"].items(),
                                               key=lambda kv: -kv[1])),
             f"  coexisting attractors at {data['coexistence_points']} of {data['points']} "
             f"points; sweep hysteresis at {data['hysteresis_points']}; largest exponent > 0 "
             f"at {data['positive_lle_points']}"]
    if out is not None:
        lines.append(f"  files in {out}")
    return "\n".join(lines)

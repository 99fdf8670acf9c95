"""``geardyn diagram``: multi-initial-condition bifurcation diagram with Lyapunov exponents,
of the gear pair or any model (``--model NAME --set k=v,...``), in this process or on the dask
scale-out (``--scheduler``)."""

from __future__ import annotations

import click

from ..models.gear import PARAMETERS
from . import common
from .export import check_csv_path, csv_option, diagram_rows, write_csv
from .options import slice_options
from .progress import CommandProgress, progress_option
from .sweeps import SWEEPS, interval_text, max_period_of, round_sig, run_options

PARAMS = ("Omega", *(p for p in PARAMETERS if p != "Omega"))  # Omega first: the default


@click.command("diagram", epilog="\b\nExamples:\n"
               "  geardyn diagram --b 0.6 --from 0.2 --to 2.0 --n 181 --out runs/b06\n"
               "  geardyn diagram --omega 1.2 --param b --from 0.2 --to 0.6 --n 41 --grid 3\n"
               "  geardyn diagram --b 0.6 --from 0.2 --to 2.0 --n 721 --scheduler local "
               "--workers 2 --out runs/b06\n"
               "  geardyn diagram --model one_sided_stop --set gap=0.63 --from 0.4 --to 1.6 "
               "--observable v")
@common.any_model_options
@click.option("--param", default="Omega", show_default=True,
              help=f"the swept model parameter ({', '.join(PARAMS)} for the gear pair)")
@click.option("--from", "lo", type=common.NUMBER, required=True, help="first parameter value")
@click.option("--to", "hi", type=common.NUMBER, required=True,
              help="last parameter value (> --from)")
@click.option("--n", "n", type=click.IntRange(2, 100_000), default=181, show_default=True,
              help="number of parameter values")
@click.option("--grid", type=common.Cells(1, 50), default=None,
              help="grid of initial conditions per value (N or NxM): cell centres of --window "
                   "[default: 5x5 in the gear pair's box; none for other models, which then run "
                   "the sweeps only]")
@click.option("--window", type=common.Numbers(4, "xmin,xmax,ymin,ymax"), default=None,
              help="the box of the --grid over the two slice coordinates (write --window=...) "
                   "[default: the gear pair's box; -1,1,-1,1 for other models, as study files]")
@slice_options("the two state coordinates the --grid spans (a model other than the gear "
               "pair) [default: the first two]",
               "the coordinates off the --slice of every grid point [default: the static "
               "equilibrium's; the origin for a model without one]")
@click.option("--sweeps", type=click.Choice(("both", "up", "down", "none")), default="both",
              show_default=True, help="continuation sweeps (each value starts from the last)")
@click.option("--guess", default=None, metavar="X1,X2,...",
              help="first state of the sweeps [default: the gear pair's static equilibrium; "
                   "the origin for other models]")
@click.option("--observable", default=None, metavar="NAME",
              help="state coordinate shown for a model other than the gear pair [default: its "
                   "first]")
@run_options(transient=500, record=128, lle_periods=1000, each="value",
             chunk_of="parameter values", big="diagrams")
@common.out_option(help_text="write the dataset (zarr), figure (png, svg), census and chaos "
                             "tables; the run is resumable there")
@csv_option("every recorded Poincare point (value, run, kind, point, state, label, period, "
            "motion, lle)")
@progress_option
@common.json_option
def diagram(model, param, lo, hi, n, grid, window, slice_, fix, sweeps, guess, observable,
            transient, record, lle_periods, max_period, chunk, scheduler, workers, out, csv_path,
            progress, as_json):
    """Bifurcation diagram over one parameter from a grid of initial conditions and the up /
    down sweeps, with the largest Lyapunov exponent of every run; prints the chaotic and
    hysteresis intervals ([lo, hi]).  Any model: --model NAME --set k=v,... (the observable by
    --observable; a --grid of initial conditions over --window on the --slice coordinates, the
    others --fix'ed, as study files have it)."""
    gear = common.gear_engine(model)
    if param not in model.parameters:
        raise click.UsageError(f"Invalid value for '--param': {param!r} is not a parameter of "
                               f"{type(model).__name__}; choose from "
                               f"{', '.join(model.parameters)}")
    if gear and observable is not None:
        raise click.UsageError("--observable applies to a model other than the gear pair (the "
                               "gear pair's diagram shows y1 and y2)")
    if gear and (slice_ is not None or fix):
        raise click.UsageError(f"--{'slice' if slice_ is not None else 'fix'} applies to a "
                               f"model other than the gear pair (its --grid spans y1, y2)")
    if grid is None and not gear and (window is not None or slice_ is not None or fix):
        raise click.UsageError("--window / --slice / --fix place the --grid of initial "
                               "conditions: give --grid N[xM] too")
    ics = None
    if window is not None and not (window[0] < window[1] and window[2] < window[3]):
        raise click.UsageError(f"--window needs xmin < xmax and ymin < ymax, got "
                               f"{','.join(f'{v:g}' for v in window)}")
    if not gear and grid is not None:
        ics = _grid_ics(model, grid, window, slice_, fix)
    grid = (5, 5) if grid is None else grid
    if not hi > lo:
        raise click.UsageError(f"--to ({hi:g}) must be greater than --from ({lo:g})")
    sw = SWEEPS[sweeps]
    mp = max_period_of(record, max_period)
    if not gear and not sw and ics is None:
        raise click.UsageError(f"--sweeps none leaves no runs: give the diagram of "
                               f"{type(model).__name__} a --grid of initial conditions or "
                               f"sweeps")
    if scheduler != "auto":
        from ..scaleout import check_scheduler

        check_scheduler(scheduler)  # a bad value is one error line before anything runs
    try:
        model.replace(**{param: float(lo)}), model.replace(**{param: float(hi)})
    except (ValueError, TypeError) as exc:
        raise click.UsageError(f"--from {lo:g} / --to {hi:g} leave the admissible {param}: "
                               f"{exc}") from None
    check_csv_path(csv_path)
    out = common.ensure_out(out)

    import warnings

    import numpy as np

    from ..diagram.census import census_table, hysteresis_intervals, model_census_table
    from ..diagram.events import chaos_intervals
    from ..diagram.runlog import run_record
    from ..diagram.sweep import bifurcation_diagram

    values = np.linspace(lo, hi, n)
    if gear:
        kw = {"grid": grid, "chunk": chunk, "store": None if out is None else
              out / "store.zarr", "scheduler": scheduler, "workers": workers,
              "sweep_start": None if guess is None else list(common.start_state(model, guess)),
              "box": None if window is None else (tuple(window[:2]), tuple(window[2:]))}
    else:
        kw = {"sweep_start": list(common.start_state(model, guess)), "observable": observable,
              "scheduler": scheduler, "ics": ics}
    with warnings.catch_warnings(), CommandProgress("diagram", progress, as_json) as pg, \
            pg.stage(f"{param} {lo:g} .. {hi:g}, {n} values (chunks done)") as st:
        warnings.simplefilter("ignore")
        ds = bifurcation_diagram(model, param, values, sweeps=sw, transient=transient,
                                 record=record, lle_periods=lle_periods, max_period=mp,
                                 progress=st.chunk_callback, **kw)
    chaos = chaos_intervals(ds, "any", merge_gap=0.005)
    hyst = hysteresis_intervals(ds) if len(sw) == 2 else None
    tab = census_table(ds) if gear else model_census_table(ds)
    data = {"model": common.model_dict(model), "param": param,
            "values": {"param": param, "from": lo, "to": hi, "n": n},
            "chaos_intervals": _rounded(chaos.to_dict("records")),
            "hysteresis_intervals": [] if hyst is None else _rounded(hyst.to_dict("records")),
            "attractor_rows": int(len(tab)),
            "labels": {str(k): int(v) for k, v in tab["label"].value_counts().items()},
            "scheduler": run_record(ds).get("scheduler", "none (this process)"),
            "workers": int(run_record(ds).get("workers", 1))}
    if not gear:
        data["observable"] = ds.attrs["observable"]
        data["grid_runs"] = 0 if ics is None else len(ics)
    if out is not None:
        from ..plots.diagram import plot_diagram
        from ..storage import atomic_path, write_zarr
        from .common import save_fig

        write_zarr(ds, out / "diagram.zarr")
        with atomic_path(out / "census.csv") as tmp:
            tab.to_csv(tmp, index=False)
        with atomic_path(out / "chaos.csv") as tmp:
            chaos.to_csv(tmp, index=False)
        if gear:
            fig = plot_diagram(ds, title=f"b = {model.b:g}" if param != "b" else None)
        else:  # the observable in the place of y1
            obs = ds.attrs["observable"]
            fig = plot_diagram(ds.drop_vars("y1", errors="ignore").assign(y1=ds[obs]),
                               title=type(model).__name__)
            fig.axes[0].set_ylabel(f"{obs} (Poincare section)")
        files = [str(out / "diagram.zarr"), str(out / "census.csv"), str(out / "chaos.csv")]
        files += save_fig(fig, out / "diagram")
        data["files"] = files
    if csv_path is not None:
        data.setdefault("files", []).append(write_csv(csv_path, *diagram_rows(ds)))
    runs = f"{grid[0]}x{grid[1]} ICs" if gear else \
        (f"{data['grid_runs']} ICs, " if ics is not None else "") + \
        f"observable {data['observable']}"
    where = "" if str(data["scheduler"]).startswith("none") else f", on {data['scheduler']}"
    lines = [f"bifurcation diagram over {param} in [{lo:g}, {hi:g}] ({n} values, "
             f"{runs}, sweeps {sweeps}{where}) at {common.model_line(model)}"]
    lines.append("  chaotic intervals: " + (", ".join(
        f"{interval_text(r['lo'], r['hi'])} (max lle {r['max_lle']:.3g})" for r in
        data["chaos_intervals"]) or "none"))
    if hyst is not None:
        lines.append("  hysteresis intervals: " + (", ".join(
            interval_text(r["lo"], r["hi"]) for r in data["hysteresis_intervals"]) or "none"))
    top = sorted(data["labels"].items(), key=lambda kv: -kv[1])[:12]
    lines.append("  attractor labels (values where present): "
                 + ", ".join(f"{k} {v}" for k, v in top))
    if out is not None:
        lines.append(f"  files in {out}")
    common.emit(as_json, data, "\n".join(lines))
    return 0



def _rounded(records: list[dict]) -> list[dict]:
    """Interval records with their ends ``lo`` / ``hi`` rounded to 10 significant digits (grid
    values ``lo + k step`` read 1.3, not 1.2999999999999998)."""
    return [{k: round_sig(v) if k in ("lo", "hi") else v for k, v in r.items()}
            for r in records]


def _grid_ics(model, grid, window, slice_, fix):
    """The initial conditions of a model's --grid: the cell centres of ``window`` (default
    -1,1,-1,1, as study files) on the ``--slice`` coordinates, the others ``--fix``'ed (the
    study's model diagram part: ``geardyn.study.model_parts``)."""
    from .basins import _fixed_state, _slice_axes

    if model.dimension < 2:
        raise click.UsageError(f"--grid spans two state coordinates; {type(model).__name__} "
                               f"has {model.dimension}")
    axes = _slice_axes(model, slice_)
    base = _fixed_state(model, axes, fix)
    w = (-1.0, 1.0, -1.0, 1.0) if window is None else window
    from ..study.model_parts import _slice_ics

    return _slice_ics(model, {"axes": [model.state_names[k] for k in axes],
                              "window": [list(w[:2]), list(w[2:])], "grid": list(grid),
                              "fixed": base})

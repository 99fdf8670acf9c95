"""``geardyn diagram``: multi-initial-condition bifurcation diagram with Lyapunov exponents."""

from __future__ import annotations

import click

from ..model import PARAMETERS
from .common import (
    NUMBER,
    Cells,
    emit,
    ensure_out,
    json_option,
    model_dict,
    model_line,
    model_options,
    out_option,
)
from .progress import CommandProgress, progress_option

PARAMS = ("Omega", *(p for p in PARAMETERS if p != "Omega"))  # Omega first: the default


@click.command("diagram", epilog="\b\nExamples:\n"
               "  geardyn diagram --b 0.6 --from 0.2 --to 2.0 --n 181 --out runs/b06\n"
               "  geardyn diagram --omega 1.2 --param b --from 0.2 --to 0.6 --n 41 --grid 3")
@model_options
@click.option("--param", type=click.Choice(PARAMS), default="Omega", show_default=True,
              help="the swept model field")
@click.option("--from", "lo", type=NUMBER, required=True, help="first parameter value")
@click.option("--to", "hi", type=NUMBER, required=True, help="last parameter value (> --from)")
@click.option("--n", "n", type=click.IntRange(2, 100_000), default=181, show_default=True,
              help="number of parameter values")
@click.option("--grid", type=Cells(1, 50), default="5x5", show_default=True,
              help="grid of initial conditions per value (N or NxM)")
@click.option("--sweeps", type=click.Choice(("both", "up", "down", "none")), default="both",
              show_default=True, help="continuation sweeps (each value starts from the last)")
@click.option("--transient", type=click.IntRange(0, 100_000), default=500, show_default=True,
              help="periods discarded per run and value")
@click.option("--record", type=click.IntRange(2, 10_000), default=128, show_default=True,
              help="Poincare points recorded per run and value")
@click.option("--lle-periods", type=click.IntRange(1, 1_000_000), default=1000,
              show_default=True, help="periods of the exponent average along the sweeps")
@click.option("--max-period", type=click.IntRange(1, 5000), default=None,
              help="longest period detected [default: record / 2]")
@out_option(help_text="write the dataset (zarr), figure (png, svg), census and chaos tables; "
                      "the run is resumable there")
@progress_option
@json_option
def diagram(model, param, lo, hi, n, grid, sweeps, transient, record, lle_periods, max_period,
            out, progress, as_json):
    """Bifurcation diagram over one parameter from a grid of initial conditions and the up /
    down sweeps, with the largest Lyapunov exponent of every run; prints the chaotic and
    hysteresis intervals."""
    import warnings

    import numpy as np

    from ..diagram.census import census_table, hysteresis_intervals
    from ..diagram.events import chaos_intervals
    from ..diagram.sweep import bifurcation_diagram

    if not hi > lo:
        raise click.UsageError(f"--to ({hi:g}) must be greater than --from ({lo:g})")
    sw = {"both": ("up", "down"), "up": ("up",), "down": ("down",), "none": ()}[sweeps]
    mp = record // 2 if max_period is None else max_period
    if 2 * mp > record:
        raise click.UsageError(f"--max-period {mp} needs --record >= {2 * mp}")
    out = ensure_out(out)
    values = np.linspace(lo, hi, n)
    with warnings.catch_warnings(), CommandProgress("diagram", progress, as_json) as pg, \
            pg.stage(f"{param} {lo:g} .. {hi:g}, {n} values (chunks done)") as st:
        warnings.simplefilter("ignore")
        ds = bifurcation_diagram(model, param, values, grid=grid, sweeps=sw,
                                 transient=transient, record=record, lle_periods=lle_periods,
                                 max_period=mp,
                                 store=None if out is None else out / "store.zarr",
                                 progress=st.chunk_callback)
    chaos = chaos_intervals(ds, "any", merge_gap=0.005)
    hyst = hysteresis_intervals(ds) if len(sw) == 2 else None
    tab = census_table(ds)
    data = {"model": model_dict(model), "param": param, "values": [lo, hi, n],
            "chaos_intervals": chaos.to_dict("records"),
            "hysteresis_intervals": [] if hyst is None else hyst.to_dict("records"),
            "attractor_rows": int(len(tab)),
            "labels": {str(k): int(v) for k, v in tab["label"].value_counts().items()}}
    if out is not None:
        from ..plots.diagram import plot_diagram
        from ..storage import atomic_path, write_zarr
        from .common import save_fig

        write_zarr(ds, out / "diagram.zarr")
        with atomic_path(out / "census.csv") as tmp:
            tab.to_csv(tmp, index=False)
        with atomic_path(out / "chaos.csv") as tmp:
            chaos.to_csv(tmp, index=False)
        fig = plot_diagram(ds, title=f"b = {model.b:g}" if param != "b" else None)
        files = [str(out / "diagram.zarr"), str(out / "census.csv"), str(out / "chaos.csv")]
        files += save_fig(fig, out / "diagram")
        data["files"] = files
    lines = [f"bifurcation diagram over {param} in [{lo:g}, {hi:g}] ({n} values, "
             f"{grid[0]}x{grid[1]} ICs, sweeps {sweeps}) at {model_line(model)}"]
    lines.append("  chaotic intervals: " + (", ".join(
        f"{r['lo']:.4g}-{r['hi']:.4g} (max lle {r['max_lle']:.3g})" for r in
        data["chaos_intervals"]) or "none"))
    if hyst is not None:
        lines.append("  hysteresis intervals: " + (", ".join(
            f"{r['lo']:.4g}-{r['hi']:.4g}" for r in data["hysteresis_intervals"]) or "none"))
    top = sorted(data["labels"].items(), key=lambda kv: -kv[1])[:12]
    lines.append("  attractor labels (values where present): "
                 + ", ".join(f"{k} {v}" for k, v in top))
    if out is not None:
        lines.append(f"  files in {out}")
    emit(as_json, data, "\n".join(lines))
    return 0

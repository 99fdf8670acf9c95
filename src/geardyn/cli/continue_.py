"""``geardyn continue``: follow a branch of periodic orbits (and its PD cascade)."""

from __future__ import annotations

import click

from ..models.gear import PARAMETERS
from . import common
from .export import branch_rows, check_csv_path, csv_option, write_csv
from .progress import CommandProgress, progress_option

PARAMS = ("Omega", *(p for p in PARAMETERS if p != "Omega"))  # Omega first: the default


@click.command("continue", epilog="\b\nExamples:\n"
               "  geardyn continue --b 0.6 --omega 0.2 --to 2.0\n"
               "  geardyn continue --b 0.6 --omega 0.2 --to 2.0 --max-period 8 --out runs/b06\n"
               "  geardyn continue --omega 1.0 --param b --to 0.2 --guess 1.1,0\n"
               "  geardyn continue --model one_sided_stop --omega 0.6 --guess 0.2,0.5 --to 1.6")
@common.any_model_options
@click.option("--param", default="Omega", show_default=True,
              help=f"the continued model parameter ({', '.join(PARAMS)} for the gear pair); "
                   "the branch starts at the model's value of it")
@click.option("--to", "stop", type=common.NUMBER, required=True,
              help="final value of the parameter")
@click.option("--guess", default=None, metavar="X1,X2,...",
              help="start state of the orbit [default: the model's static equilibrium (the "
                   "gear pair's b + Wm/cos(beta), 0); the origin for a model without one]")
@click.option("--period", type=click.IntRange(1, 64), default=1, show_default=True,
              help="period multiplicity of the start orbit")
@click.option("--max-period", type=click.IntRange(1, 64), default=None,
              help="also follow the branches born at period doublings up to this period "
                   "[default: the start period, i.e. no cascade]")
@click.option("--step", type=common.FiniteRange(1e-8, 0.5), default=0.01, show_default=True,
              help="first arclength step")
@click.option("--max-step", type=common.FiniteRange(1e-8, 0.5), default=0.05, show_default=True,
              help="largest arclength step")
@click.option("--max-points", type=click.IntRange(10, 1_000_000), default=20000,
              show_default=True, help="points per branch at most")
@common.out_option(help_text="write the branches (zarr), bifurcation table (csv, md) and the "
                             "diagram (png, svg) here")
@csv_option("every branch point (branch, period, parameter, state, stable, label, "
            "multipliers)")
@progress_option
@common.json_option
def continue_cmd(model, param, stop, guess, period, max_period, step, max_step, max_points,
                 out, csv_path, progress, as_json):
    """Pseudo-arclength continuation of n-periodic orbits in one parameter, through
    saddle-node (SN), period-doubling (PD), grazing (GR) and grazing-saddle-node (GR-SN)
    points; prints the bifurcation table."""
    if step > max_step:
        raise click.UsageError(f"--step {step:g} must be <= --max-step {max_step:g}")
    if max_period is not None and max_period < period:
        raise click.UsageError(f"--max-period {max_period} must be >= --period {period}")
    if param not in model.parameters:
        raise click.UsageError(f"Invalid value for '--param': {param!r} is not a parameter of "
                               f"{type(model).__name__}; choose from "
                               f"{', '.join(model.parameters)}")
    start = float(getattr(model, param))
    if stop == start:
        raise click.UsageError(f"--to {stop:g} equals the start value {param} = {start:g}")
    try:
        model.replace(**{param: float(stop)})
    except (ValueError, TypeError) as exc:
        raise click.UsageError(f"Invalid value for '--to': {stop:g} is not an admissible "
                               f"{param}: {exc}") from None
    check_csv_path(csv_path)
    out = common.ensure_out(out)
    y0 = common.start_state(model, guess)

    from ..continuation import continuation, follow_cascade
    from ..continuation.table import format_table, save_table, special_point_rows

    kw = {"step": step, "max_step": max_step, "max_points": max_points}
    with CommandProgress("continue", progress, as_json) as pg:
        with pg.stage(f"period-{period} branch, {param} {start:g} -> {stop:g}"):
            main = continuation(model, param, list(y0), float(stop), period=period, **kw)
        branches = [main]
        if max_period is not None and max_period > period:
            with pg.stage(f"period-doubling cascade up to period {max_period}"):
                branches += list(follow_cascade(main, max_period=max_period, **kw))
    rows = special_point_rows(branches)
    info = [{"index": k, "period": br.n, "points": len(br), "range": [float(br.param.min()),
                                                                     float(br.param.max())],
             "end_reason": br.end_reason} for k, br in enumerate(branches)]
    # JSON: the multipliers as numbers ({"re", "im"} pairs), not the table's text
    mults = [[complex(z) for z in sp.multipliers] for br in branches
             for sp in br.special_points]
    data = {"model": common.model_dict(model), "param": param, "start": start, "stop": stop,
            "branches": info, "special_points": [dict(r, multipliers=m) for r, m in
                                                 zip(rows, mults, strict=True)]}
    if out is not None:
        files = [br.save(out / f"branch_{k:02d}_P{br.n}.zarr") for k, br in enumerate(branches)]
        files.append(save_table(branches, out / "bifurcations.csv"))
        files.append(save_table(branches, out / "bifurcations.md"))
        files += _figure(branches, out, model)
        data["files"] = [str(f) for f in files]
    if csv_path is not None:
        data.setdefault("files", []).append(
            write_csv(csv_path, *branch_rows(branches, model.state_names)))
    lines = [f"continuation in {param} from {start:g} to {stop:g} at {common.model_line(model)}"]
    for b in info:
        lines.append(f"  branch {b['index']}: period {b['period']}, {b['points']} points, "
                     f"{param} in [{b['range'][0]:.6f}, {b['range'][1]:.6f}]; "
                     f"{b['end_reason']}")
    lines.append(format_table(rows, "text") if rows else "  no special points")
    if out is not None:
        lines.append(f"files in {out}")
    common.emit(as_json, data, "\n".join(lines))
    return 0


def _figure(branches, out, model) -> list[str]:
    """continuation.png / .svg: every branch of any model over the continued parameter
    (``plots.branch.plot_branches``: special points on their branches, the axis named after
    the model's observable)."""
    from ..plots.branch import plot_branches

    files = []
    for fmt in ("png", "svg"):
        p = out / f"continuation.{fmt}"
        plot_branches(branches, p, title=f"{type(model).__name__}: periodic orbits (stable "
                                         f"solid, unstable dashed)")
        files.append(str(p))
    return files

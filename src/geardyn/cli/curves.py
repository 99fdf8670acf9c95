"""``geardyn curves``: the bifurcation set in the plane of two parameters
(``geardyn.continuation.curves.bifurcation_set``): the SN, PD and grazing curves of the
periodic orbits of the periods asked for, started at the events of one-parameter branches at
the seed values, with their codimension-2 points."""

from __future__ import annotations

import click

from . import common
from .export import check_csv_path, csv_option, curve_rows, write_csv
from .progress import CommandProgress, progress_option
from .sweeps import axes_options, check_axes, round_sig

KINDS = ("SN", "PD", "GR")


def _numbers(text: str, flag: str) -> list[float]:
    parts = [p for p in str(text).replace(",", " ").split() if p]
    if not parts:
        raise click.UsageError(f"Invalid value for '{flag}': give one or more numbers")
    try:
        return [common.NUMBER.convert(p, None, None) for p in parts]
    except click.BadParameter as exc:
        raise click.UsageError(f"Invalid value for '{flag}': {exc.message}") from None


def _periods(text: str) -> tuple[int, ...]:
    try:
        ps = tuple(sorted({int(p) for p in str(text).replace(",", " ").split()}))
    except ValueError:
        ps = ()
    if not ps or any(p < 1 or p & (p - 1) or p > 64 for p in ps):
        raise click.UsageError(f"Invalid value for '--periods': {text!r}; give powers of two "
                               f"1, 2, 4, ... up to 64 (the period-doubling cascade of the "
                               f"period-1 branch), comma-separated")
    return ps


def _kinds(text: str) -> tuple[str, ...]:
    ks = tuple(dict.fromkeys(k.strip().upper() for k in str(text).split(",") if k.strip()))
    bad = [k for k in ks if k not in KINDS]
    if not ks or bad:
        raise click.UsageError(f"Invalid value for '--kinds': {text!r}; choose among "
                               f"{', '.join(KINDS)}, comma-separated")
    return ks


@click.command("curves", epilog="\b\nExamples:\n"
               "  geardyn curves --x-from 1.0 --x-to 1.4 --y-from 0.58 --y-to 0.62\n"
               "  geardyn curves --x-from 0.2 --x-to 2.0 --y-from 0.05 --y-to 1.0 "
               "--seeds 0.2,0.6,0.95 --periods 1,2 --out runs/curves\n"
               "  geardyn curves --model one_sided_stop --x-from 0.5 --x-to 1.5 --y gap "
               "--y-from 0.5 --y-to 0.8 --kinds SN,GR --json")
@common.any_model_options
@axes_options(x_help="the parameter of the one-parameter branches (first of the pair)",
              counts=False, x_lo="lower bound of x", x_hi="upper bound of x (> --x-from)",
              y_lo="lower bound of y", y_hi="upper bound of y (> --y-from)")
@click.option("--seeds", default=None, metavar="Y1,Y2,...",
              help="y values at which the one-parameter branches in x start the curves "
                   "[default: the middle of the y range]")
@click.option("--periods", default="1", show_default=True, metavar="1,2,...",
              help="periods of the orbits whose curves are followed (powers of two)")
@click.option("--kinds", default="SN,PD,GR", show_default=True, metavar="SN,PD,GR",
              help="the curve kinds followed")
@click.option("--guess", default=None, metavar="X1,X2,...",
              help="start state of the period-1 branch at the lower x bound [default: the "
                   "model's static equilibrium there; the origin for a model without one]")
@click.option("--max-points", type=click.IntRange(10, 1_000_000), default=2000,
              show_default=True, help="points per curve at most")
@common.out_option(help_text="write every curve (curve_NN_KIND_Pn.zarr), the codimension-2 points "
                      "(codim2.csv) and the figure (curves.png, curves.svg) here")
@csv_option("every curve point (curve, kind, period, both parameters, state, stable, label)")
@progress_option
@common.json_option
def curves_cmd(model, x_param, x_lo, x_hi, y_param, y_lo, y_hi, seeds, periods, kinds, guess,
               max_points, out, csv_path, progress, as_json):
    """Two-parameter continuation: the saddle-node (SN), period-doubling (PD) and grazing (GR)
    curves of the periodic orbits in the plane (x, y), started at the located events of the
    one-parameter branches in x at each seed value of y, with their codimension-2 points
    (GR-SN, SN-PD, PD-GR, cusps, generalised flips, ends on the edge)."""
    y_param = check_axes(model, x_param, y_param, x_lo, x_hi, y_lo, y_hi)
    seed_values = [0.5 * (y_lo + y_hi)] if seeds is None else _numbers(seeds, "--seeds")
    outside = [s for s in seed_values if not y_lo <= s <= y_hi]
    if outside:
        raise click.UsageError(f"Invalid value for '--seeds': {outside[0]:g} lies outside "
                               f"[--y-from, --y-to] = [{y_lo:g}, {y_hi:g}]")
    ps, ks = _periods(periods), _kinds(kinds)
    if guess is not None:
        common.start_state(model, guess)  # the dimension and the numbers, before anything runs
    check_csv_path(csv_path)
    out = common.ensure_out(out)

    import warnings

    from ..continuation.curves import CurveOptions, bifurcation_set

    bounds = {x_param: (float(x_lo), float(x_hi)), y_param: (float(y_lo), float(y_hi))}
    base = model.replace(**{x_param: float(x_lo)})
    with warnings.catch_warnings(), CommandProgress("curves", progress, as_json) as pg, \
            pg.stage(f"bifurcation set ({x_param}, {y_param}), periods "
                     f"{', '.join(map(str, ps))}, seeds {y_param} = "
                     f"{', '.join(f'{v:g}' for v in seed_values)}"):
        warnings.simplefilter("ignore")
        curves = bifurcation_set(base, (x_param, y_param), bounds, seed_values,
                                 lambda m: list(common.start_state(m, guess)), periods=ps, kinds=ks,
                                 options=CurveOptions(max_points=max_points))
    data = {"model": common.model_dict(model), "x_param": x_param, "y_param": y_param,
            "bounds": {k: list(v) for k, v in bounds.items()}, "seeds": seed_values,
            "periods": list(ps), "kinds": list(ks), **curves_summary(curves)}
    if out is not None:
        data["files"] = _write(curves, data["codim2_points"], out, x_param, y_param)
    if csv_path is not None:
        data.setdefault("files", []).append(
            write_csv(csv_path, *curve_rows(curves, model.state_names)))
    common.emit(as_json, data, _text(data, model, out))
    return 0


def curves_summary(curves) -> dict:
    """The curves (kind, period, points, ranges, end reasons) and their codimension-2 points
    (a point on two curves, e.g. GR-SN on its SN and its GR curve, listed once with both)."""
    import numpy as np

    info, codim2 = [], []
    for k, c in enumerate(curves):
        p1, p2 = c.params
        info.append({"index": k, "kind": c.kind, "period": c.n, "points": len(c),
                     "range": {p: [round_sig(np.min(c.values[p])), round_sig(np.max(c.values[p]))]
                               for p in (p1, p2)},
                     "end_reasons": [str(r) for r in c.end_reasons]})
        for sp in c.special_points:
            if sp.kind == "EP":
                continue
            v1, v2 = float(sp.values[p1]), float(sp.values[p2])
            same = next((r for r in codim2 if r["kind"] == sp.kind and r["period"] == c.n
                         and abs(r[p1] - v1) < 1e-6 and abs(r[p2] - v2) < 1e-6), None)
            if same is not None:
                same["curves"].append(k)
                continue
            codim2.append({"name": sp.name or sp.kind, "kind": sp.kind, "period": c.n,
                           p1: v1, p2: v2, "located": bool(sp.located), "note": sp.note,
                           "curves": [k]})
    return {"curves": info, "codim2_points": codim2}


def _write(curves, codim2, out, p1, p2) -> list[str]:
    import csv
    import io

    from ..storage import atomic_write_text

    files = [str(c.save(out / f"curve_{k:02d}_{c.kind}_P{c.n}.zarr"))
             for k, c in enumerate(curves)]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["name", "kind", "period", p1, p2, "located", "curves", "note"])
    for r in codim2:
        w.writerow([r["name"], r["kind"], r["period"], repr(r[p1]), repr(r[p2]), r["located"],
                    " ".join(map(str, r["curves"])), r["note"]])
    files.append(str(atomic_write_text(out / "codim2.csv", buf.getvalue())))
    if curves:
        from ..plots.curves import plot_curves
        from .common import save_fig

        files += save_fig(plot_curves(curves), out / "curves")
    return files


def _text(data, model, out) -> str:
    p1, p2 = data["x_param"], data["y_param"]
    (a, b), (c, d) = data["bounds"][p1], data["bounds"][p2]
    lines = [f"bifurcation set in ({p1}, {p2}) over [{a:g}, {b:g}] x [{c:g}, {d:g}], periods "
             f"{', '.join(map(str, data['periods']))}, at {common.model_line(model)}"]
    if not data["curves"]:
        lines.append("  no curves: the branches at the seeds hold no located "
                     f"{'/'.join(data['kinds'])} point")
    for r in data["curves"]:
        rg = r["range"]
        lines.append(f"  curve {r['index']}: {r['kind']} of period {r['period']}, {r['points']} "
                     f"points, {p1} in [{rg[p1][0]:g}, {rg[p1][1]:g}], {p2} in "
                     f"[{rg[p2][0]:g}, {rg[p2][1]:g}]; ends: {'; '.join(r['end_reasons'])}")
    if data["codim2_points"]:
        lines.append("  codimension-2 points:")
        for r in data["codim2_points"]:
            lines.append(f"    {r['name']:>8s} (period {r['period']}): {p1} = {r[p1]:.8f}, "
                         f"{p2} = {r[p2]:.8f}" + ("" if r["located"] else " (not located)")
                         + (f"  {r['note']}" if r["note"] else ""))
    if out is not None:
        lines.append(f"  files in {out}")
    return "\n".join(lines)

"""``geardyn runup``: the transient while the speed ramps (``geardyn.run_up`` with a
``SpeedRamp``), of the gear pair or any model with a switching surface on its first
coordinate."""

from __future__ import annotations

import math

import click

from . import common
from .progress import CommandProgress, progress_option


def ramp_periods(lo: float, hi: float, rate: float) -> float:
    """The excitation periods a ramp from ``lo`` to ``hi`` at ``rate`` (dOmega/dtau) takes:
    the phase ``int Omega dtau = (hi^2 - lo^2) / (2 rate)`` over ``2 pi`` (the module docstring
    of ``geardyn.runup``)."""
    return abs(hi * hi - lo * lo) / (4.0 * math.pi * abs(rate))


@click.command("runup", epilog="\b\nExamples:\n"
               "  geardyn runup --from 0.5 --to 0.8 --rate 1e-4\n"
               "  geardyn runup --from 1.6 --to 0.9 --rate=-2e-4 --out runs/rundown\n"
               "  geardyn runup --model one_sided_stop --from 0.6 --to 1.4 --rate 1e-3 --json")
@common.any_model_options
@click.option("--from", "lo", type=common.NUMBER, required=True,
              help="Omega at the start of the ramp")
@click.option("--to", "hi", type=common.NUMBER, required=True, help="Omega at the end of the ramp")
@click.option("--rate", type=common.NUMBER, required=True,
              help="dOmega/dtau (> 0 for a run-up, < 0 for a run-down; write --rate=-1e-4)")
@click.option("--min-periods", type=click.IntRange(1, 1_000_000), default=10,
              show_default=True,
              help="fewest excitation periods the ramp must take: a faster ramp is refused "
                   "(it cannot sample the response period by period)")
@common.y0_option
@common.out_option(help_text="write the per-period outputs (runup.zarr, runup.csv) here")
@progress_option
@common.json_option
def runup(model, lo, hi, rate, min_periods, y0, out, progress, as_json):
    """Run-up / run-down transient: the model integrated exactly period by period while Omega
    ramps from --from to --to at --rate; prints the largest response, the impacts and (gear
    models) the dynamic factor along the ramp."""
    for flag, v in (("--from", lo), ("--to", hi)):
        if not v > 0:
            raise click.UsageError(f"Invalid value for '{flag}': Omega = {v:g} violates the "
                                   f"rule Omega > 0")
    if hi == lo:
        raise click.UsageError(f"--to equals --from ({lo:g}): a ramp must change the speed")
    if rate == 0 or (rate > 0) != (hi > lo):
        need = "> 0 (a run-up: --to > --from)" if hi > lo else "< 0 (a run-down: --to < --from)"
        raise click.UsageError(f"Invalid value for '--rate': {rate:g}; from {lo:g} to {hi:g} "
                               f"it must be {need}")
    n = ramp_periods(lo, hi, rate)
    if n < min_periods:
        raise click.UsageError(
            f"--rate {rate:g} is too fast: the ramp from {lo:g} to {hi:g} takes {n:.3g} "
            f"excitation periods, fewer than --min-periods {min_periods} (one period per "
            f"speed step); lower |--rate| to at most "
            f"{abs(hi * hi - lo * lo) / (4.0 * math.pi * min_periods):.3g}")
    try:
        model.replace(Omega=float(lo)), model.replace(Omega=float(hi))
    except (ValueError, TypeError) as exc:
        raise click.UsageError(f"--from {lo:g} / --to {hi:g}: {exc}") from None
    state = None if y0 is None else common.start_state(model, y0, "--y0")
    out = common.ensure_out(out)

    from ..runup import SpeedRamp, run_up

    ramp = SpeedRamp(float(lo), float(hi), float(rate))
    with CommandProgress("runup", progress, as_json) as pg, \
            pg.stage(f"ramp Omega {lo:g} -> {hi:g} at {rate:g} per unit tau (~{n:.0f} "
                     f"periods)"):
        res = run_up(model, ramp, state)
    data = runup_summary(res)
    data["model"] = common.model_dict(model)
    if out is not None:
        from ..storage import atomic_path, write_zarr

        ds = res.to_dataset()
        write_zarr(ds, out / "runup.zarr")
        with atomic_path(out / "runup.csv") as tmp:
            ds.drop_vars("state").to_dataframe().to_csv(tmp)
        data["files"] = [str(out / "runup.zarr"), str(out / "runup.csv")]
    common.emit(as_json, data, _text(data, model, out))
    return 0 if res.status == 0 else 1


def runup_summary(res) -> dict:
    """The ramp, the status and the per-period outputs (JSON-able), with the largest response
    and deflection factor (``RunUp.deflection_factor``) and where they occur."""
    import numpy as np

    r = res.ramp
    data = {"ramp": {"from": r.Omega_start, "to": r.Omega_end, "rate": r.rate},
            **common.status_fields(res.status), "message": res.message, "periods": len(res),
            "Omega": res.Omega, "x_max": res.x_max, "x_min": res.x_min,
            "impacts": res.impacts, "separations": res.separations,
            "total_impacts": int(np.sum(res.impacts))}
    if len(res):
        k = int(np.argmax(res.x_max))
        data["largest"] = {"x_max": float(res.x_max[k]), "Omega": float(res.Omega[k])}
    if res.deflection_factor is not None:
        data["deflection_factor"] = res.deflection_factor
        if len(res):
            k = int(np.argmax(res.deflection_factor))
            data["largest"]["deflection_factor"] = float(res.deflection_factor[k])
            data["largest"]["deflection_factor_Omega"] = float(res.Omega[k])
    return data


def _text(data, model, out) -> str:
    r = data["ramp"]
    kind = "run-up" if r["to"] > r["from"] else "run-down"
    x = model.state_names[0]
    lines = [f"{kind} Omega {r['from']:g} -> {r['to']:g} at {r['rate']:g} per unit tau: "
             f"{data['periods']} periods, {data['message']}, at {common.model_line(model)}"]
    if "largest" in data:
        lg = data["largest"]
        lines.append(f"  largest {x}: {lg['x_max']:.6g} at Omega = {lg['Omega']:.6g}; "
                     f"impacts {data['total_impacts']}")
        if "deflection_factor" in lg:
            lines.append(f"  largest deflection factor (x_max - b) / (Wm / cos beta): "
                         f"{lg['deflection_factor']:.4g} at Omega = "
                         f"{lg['deflection_factor_Omega']:.6g}")
    if out is not None:
        lines.append(f"  files in {out}")
    return "\n".join(lines)

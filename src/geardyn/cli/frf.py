"""``geardyn frf``: a frequency-response curve by harmonic balance, checked against shooting."""

from __future__ import annotations

import click

from . import common


@click.command("frf", epilog="\b\nExamples:\n"
               "  geardyn frf --model one_sided_stop --set damping=0.03,stop_stiffness=10,"
               "gap=1,amplitude=0.1 --from 0.8 --to 1.6 --harmonics 20\n"
               "  geardyn frf --b 0.6 --from 0.5 --to 0.8 --harmonics 20 --exact --out runs/frf\n"
               "  geardyn frf --model lateral_torsional --from 1.0 --to 1.6 --harmonics 10 --json")
@common.any_model_options
@click.option("--from", "start", type=common.NUMBER, required=True, help="first Omega")
@click.option("--to", "stop", type=common.NUMBER, required=True, help="last Omega")
@click.option("--harmonics", "H", type=click.IntRange(1, 10_000), default=20,
              show_default=True, help="harmonics H of Omega / period in the Fourier series")
@click.option("--period", type=click.IntRange(1, 64), default=1, show_default=True,
              help="period multiplicity n (harmonics of Omega / n)")
@click.option("--max-error", type=click.FloatRange(0.0, min_open=True), default=0.05,
              show_default=True, help="validity tolerance: the branch ends where the truncation "
                                      "estimate exceeds max_error (1 + max |x|)")
@click.option("--check", "n_check", type=click.IntRange(0, 10_000), default=5,
              show_default=True, help="points of the branch checked against exact shooting "
                                      "(evenly spaced; 0: none)")
@click.option("--exact", is_flag=True, help="also continue the exact shooting branch of the "
                                            "same range and overlay it")
@click.option("--sweep", "n_sweep", type=click.IntRange(0, 10_000), default=0,
              show_default=True, help="brute-force up/down sweep points overlaid (0: none)")
@click.option("--max-step", type=click.FloatRange(1e-8, 10.0), default=0.2, show_default=True,
              help="largest arclength step of the continuation")
@common.out_option(help_text="write the branch (zarr), the FRC table (csv) and figure (png, "
                             "svg) here")
@common.json_option
def frf(model, start, stop, H, period, max_error, n_check, exact, n_sweep, max_step, out,
        as_json):
    """Frequency-response curve of any model without impacts by harmonic balance (event-driven
    exact quadrature, Hill stability), folds / period doublings / Neimark-Sacker points
    located, checked against exact shooting."""
    import numpy as np

    from ..continuation.table import format_table, special_point_rows
    from ..hb.check import check
    from ..hb.frc import frc, frc_dataset, sweep

    if stop == start:
        raise click.UsageError(f"--to {stop:g} equals --from {start:g}")
    out = common.ensure_out(out)
    m = model.replace(Omega=float(start))
    br = frc(m, float(stop), H=H, period=period, max_error=max_error, max_step=max_step)
    rows = special_point_rows([br])
    checks = []
    if n_check:
        for i in np.unique(np.linspace(0, len(br) - 1, min(n_check, len(br))).astype(int)):
            c = check(br.orbit(int(i)))
            checks.append({"index": int(i), "Omega": float(br.param[i]),
                           "converged": c.converged, "state_error": c.state_error,
                           "mu_error": c.multiplier_error,
                           "stable_agrees": c.stable_agrees})
    data = {"model": common.model_dict(m), "harmonics": H, "period": period, "points": len(br),
            "range": [float(br.param.min()), float(br.param.max())],
            "end_reason": br.end_reason,
            "special_points": [dict(r, multipliers=[complex(z) for z in sp.multipliers])
                               for r, sp in zip(rows, br.special_points, strict=True)],
            "checks": checks}
    lines = [f"harmonic balance, H = {H}, Omega {start:g} -> {stop:g} at {common.model_line(m)}",
             f"  {len(br)} points, Omega in [{data['range'][0]:.6f}, {data['range'][1]:.6f}]; "
             f"{br.end_reason}",
             format_table(rows, "text") if rows else "  no special points"]
    for c in checks:
        lines.append(f"  shooting check at Omega = {c['Omega']:.6f}: state error "
                     f"{c['state_error']:.3g}, multiplier error {c['mu_error']:.3g}, "
                     f"stability {'agrees' if c['stable_agrees'] else 'differs'}")
    if out is not None:
        ex = sw = None
        if exact:
            from ..continuation import continuation

            ex = continuation(m, "Omega", list(br.orbit(0).y0), float(stop))
        if n_sweep:
            sw = sweep(m, np.linspace(min(start, stop), max(start, stop), n_sweep))
        files = [br.save(out / "frf_branch.zarr")]
        ds = frc_dataset(br)
        table = out / "frf.csv"
        ds.drop_vars(["y0_state", "label"]).to_dataframe().to_csv(table)
        files.append(str(table))
        files += _figure(br, ex, sw, out, H)
        data["files"] = [str(f) for f in files]
        lines.append(f"files in {out}")
    common.emit(as_json, data, "\n".join(lines))
    return 0


def _figure(br, exact, sw, out, H) -> list[str]:
    import matplotlib.pyplot as plt

    from ..plots.frc import plot_frc

    fig, ax = plt.subplots(figsize=(9, 5.5))
    plot_frc(br, ax, exact=exact, sweep=sw, title=f"frequency response, harmonic balance H = {H}")
    files = common.save_fig(fig, out / "frf")
    plt.close(fig)
    return files

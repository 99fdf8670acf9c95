"""``geardyn simulate``: time series, phase portrait and Poincare section of one trajectory."""

from __future__ import annotations

import click

from .common import (
    PAIR,
    default_state,
    emit,
    ensure_out,
    json_option,
    model_dict,
    model_line,
    model_options,
    out_option,
)
from .progress import CommandProgress, progress_option


@click.command("simulate", epilog="\b\nExamples:\n"
               "  geardyn simulate --b 0.6 --omega 1.5 --transient 500 --out runs/chaos\n"
               "  geardyn simulate --omega 0.61 --y0 0.8,0 --periods 5 --json")
@model_options
@click.option("--y0", type=PAIR, default=None,
              help="initial state y1,y2 [default: static equilibrium]")
@click.option("--transient", type=click.IntRange(0, 10_000_000), default=200,
              show_default=True, help="periods discarded first")
@click.option("--periods", type=click.IntRange(1, 10_000), default=10, show_default=True,
              help="periods of the dense time series and phase portrait")
@click.option("--samples", type=click.IntRange(8, 8192), default=256, show_default=True,
              help="exact samples per period")
@click.option("--section", type=click.IntRange(1, 1_000_000), default=1000, show_default=True,
              help="Poincare points (tau = 0 mod T) recorded after the time series")
@out_option(help_text="write timeseries.csv, events.csv, poincare.csv and the figures "
                      "timeseries / phase / poincare (png, svg) here")
@progress_option
@json_option
def simulate(model, y0, transient, periods, samples, section, out, progress, as_json):
    """Integrate one trajectory exactly: a dense time series over --periods periods (every
    crossing of y1 = +-b and every turning point located), then --section Poincare points."""
    import numpy as np

    from ..stroboscopic import strobe
    from ..trajectory import EVENT_NAMES
    from ..trajectory import simulate as sim

    out = ensure_out(out)
    y = default_state(model) if y0 is None else y0
    with CommandProgress("simulate", progress, as_json) as pg:
        with pg.stage(f"{transient} transient + {periods} dense periods"):
            tr = sim(model, list(y), periods, samples_per_period=samples, transient=transient)
        start = tr.y[-1]
        with pg.stage(f"Poincare section, {section} periods"):
            st = strobe(model, start, section, record=section)
    pts = np.asarray(st.poincare).reshape(-1, 2)
    kinds = {}
    for k in tr.events[:, 3].astype(int):
        kinds[EVENT_NAMES.get(k, str(k))] = kinds.get(EVENT_NAMES.get(k, str(k)), 0) + 1
    failed = tr.status != 0 or st.status != 0  # diverged / chattering: not classified
    per = None if failed else _period(pts)
    data = {"model": model_dict(model), "y0": list(y), "transient": transient,
            "periods": periods, "samples_per_period": samples, "status": tr.status,
            "y1_range": [float(tr.y[:, 0].min()), float(tr.y[:, 0].max())],
            "events": kinds, "section_points": int(len(pts)), "section_status": int(st.status),
            "period_detected": per, "last_section_points": pts[-min(8, len(pts)):].tolist()}
    if out is not None:
        data["files"] = _write(model, tr, pts, out)
    text = "\n".join([
        f"trajectory at {model_line(model)}",
        f"  after {transient} transient periods: {periods} periods x {samples} samples, "
        f"y1 in [{data['y1_range'][0]:.6g}, {data['y1_range'][1]:.6g}]",
        "  events: " + (", ".join(f"{v} {k}" for k, v in kinds.items()) or "none"),
        f"  Poincare section: {len(pts)} points, "
        + (f"the trajectory {_STATUS.get(max(tr.status, int(st.status)), 'failed')}, not "
           f"classified" if failed else f"period {per}" if per else
           "no period <= 64 (quasi-periodic or chaotic)"),
    ] + ([f"  files: {', '.join(data['files'])}"] if out is not None else []))
    emit(as_json, data, text)
    return 0 if tr.status == 0 else 1


_STATUS = {1: "diverged", 2: "chattered (too many crossings in one step)"}


def _period(pts):
    """The period of the section points (``geardyn.diagram.classify.detect_period``, its default
    tolerance, n <= 64), None when none is found."""
    from ..diagram.classify import detect_period

    return detect_period(pts, 64) or None


def _write(model, tr, pts, out) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..storage import atomic_path
    from .common import save_fig

    files = []
    for name, arr, head in (("timeseries.csv", np.column_stack((tr.tau, tr.y)), "tau,y1,y2"),
                            ("events.csv", tr.events, "tau,y1,y2,kind"),
                            ("poincare.csv", pts, "y1,y2")):
        with atomic_path(out / name) as tmp:
            np.savetxt(tmp, arr, delimiter=",", header=head, comments="", fmt="%.12g")
        files.append(str(out / name))
    fig, ax = plt.subplots(2, 1, figsize=(7, 4.8), sharex=True, constrained_layout=True)
    ax[0].plot(tr.tau, tr.y[:, 0], lw=0.9, color="#1f5fbf")
    for s in (-model.b, model.b):
        ax[0].axhline(s, color="k", lw=0.7, ls=":")
    ax[0].set_ylabel("$y_1$")
    ax[1].plot(tr.tau, tr.y[:, 1], lw=0.9, color="#d62728")
    ax[1].set_ylabel("$y_2$")
    ax[1].set_xlabel(r"$\tau$ (after the transient)")
    files += save_fig(fig, out / "timeseries")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    ax.plot(tr.y[:, 0], tr.y[:, 1], lw=0.8, color="#1f5fbf")
    for s in (-model.b, model.b):
        ax.axvline(s, color="k", lw=0.7, ls=":")
    ax.set_xlabel("$y_1$")
    ax.set_ylabel("$y_2$")
    ax.set_title("phase portrait", fontsize=10)
    files += save_fig(fig, out / "phase")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    ax.plot(pts[:, 0], pts[:, 1], ".", ms=2.5, color="k")
    ax.set_xlabel("$y_1$")
    ax.set_ylabel("$y_2$")
    ax.set_title(r"Poincare section $\tau = 0$ mod $T$", fontsize=10)
    files += save_fig(fig, out / "poincare")
    plt.close(fig)
    return files

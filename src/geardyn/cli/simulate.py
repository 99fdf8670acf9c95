"""``geardyn simulate``: time series, phase portrait and Poincare section of one trajectory,
of the gear pair or of any model (``--model NAME --set k=v,...``)."""

from __future__ import annotations

import click

from . import common
from .options import declare
from .progress import CommandProgress, progress_option

#: what the section says when no period is detected (no exponent is computed here)
UNRESOLVED_TEXT = ("unresolved (no period <= 64 detected in the section points: a longer period, "
                   "a transient that has not settled, or chaos; geardyn lyapunov tells chaos "
                   "apart)")


@click.command("simulate", epilog="\b\nExamples:\n"
               "  geardyn simulate --b 0.6 --omega 1.5 --transient 500 --out runs/chaos\n"
               "  geardyn simulate --omega 0.61 --y0 0.8,0 --periods 5 --json\n"
               "  geardyn simulate --model impact_pair --set restitution=0.8 --y0 0.5,0.5")
@common.any_model_options
@common.y0_option
@common.transient_option(200)
@declare(("--periods", click.IntRange(1, 10_000), 10,
          "periods of the dense time series and phase portrait"),
         ("--samples", click.IntRange(8, 8192), 256, "exact samples per period"),
         ("--section", click.IntRange(1, 1_000_000), 1000,
          "Poincare points (tau = 0 mod T) recorded after the time series"))
@common.out_option(help_text="write timeseries.csv, events.csv, poincare.csv and the figures "
                      "timeseries / phase / poincare (png, svg) here")
@progress_option
@common.json_option
def simulate(model, y0, transient, periods, samples, section, out, progress, as_json):
    """Integrate one trajectory exactly: a dense time series over --periods periods (every
    crossing of a switching surface, every impact and turning point located), then --section
    Poincare points.  For a model other than the gear pair the output names its state
    coordinates and gives per surface the crossings in each direction, the impacts, the range
    and the grazing distance of the surface function, and the sticking phases."""
    import numpy as np

    from ..trajectory import EVENT_NAMES
    from ..trajectory import simulate as sim

    out = common.ensure_out(out)
    y = common.start_state(model, y0, "--y0")
    gear = common.gear_engine(model)
    with CommandProgress("simulate", progress, as_json) as pg:
        with pg.stage(f"{transient} transient + {periods} dense periods"):
            tr = sim(model, list(y), periods, samples_per_period=samples, transient=transient)
        start = tr.y[-1]
        with pg.stage(f"Poincare section, {section} periods"):
            # (a model's trajectory that failed in its transient has no section)
            st = _section(model, start, section) if tr.status == 0 or gear else None
    if not gear:
        return _simulate_model(model, y, tr, st, transient, periods, samples, out, as_json)
    pts = np.asarray(st.poincare).reshape(-1, 2)
    kinds = {}
    for k in tr.events[:, 3].astype(int):
        kinds[EVENT_NAMES.get(k, str(k))] = kinds.get(EVENT_NAMES.get(k, str(k)), 0) + 1
    status = max(int(tr.status), int(st.status))
    per = None if status else _period(pts)
    data = {"model": common.model_dict(model), "state_names": list(model.state_names),
            "y0": list(y), "transient": transient, "periods": periods,
            "samples_per_period": samples, **common.status_fields(tr.status),
            "y1_range": [float(tr.y[:, 0].min()), float(tr.y[:, 0].max())],
            "events": kinds, **_flank_rows(model, tr), "sticking": 0, "sliding": 0,
            "chatter_cut": 0, "section_points": int(len(pts)), "section_status": int(st.status),
            "period_detected": per, "classification": _verdict(status, per),
            "last_section_points": pts[-min(8, len(pts)):].tolist()}
    if out is not None:
        data["files"] = _write(model, tr, pts, out)
    common.emit(as_json, data, simulate_text(model, data, transient_failed=False))
    return 0 if tr.status == 0 else 1


def _verdict(status: int, period) -> str:
    """The section's classification: unclassified when the trajectory failed, else its period
    or ``UNRESOLVED_TEXT``."""
    from ..flow import STATUS_TEXT

    if status:
        return f"unclassified: {STATUS_TEXT.get(status, status)}"
    return f"period {period}" if period else UNRESOLVED_TEXT


def _flank_rows(model, tr) -> dict:
    """``ranges`` and ``surfaces`` of the gear pair's trajectory as every model has them: the
    range of each state over the samples and events, and per flank the crossings from the event
    log (y1 = b up on entering contact, y1 = -b down on entering the back contact), the range
    of ``n.x - c`` and its grazing distance, ``n.x - c`` at the turning point (y2 = 0) nearest
    to the flank."""
    import numpy as np

    from ..kernels import layout as L

    desc = model.description
    states = np.vstack((tr.y, tr.events[:, 1:3]))
    at = states @ desc.normals.T - desc.offsets
    turning = tr.events[tr.events[:, 3] == L.EV_TURNING][:, 1:3] @ desc.normals.T - desc.offsets
    kinds = tr.events[:, 3].astype(int)
    # (flank, direction of y1) of each crossing kind; a surface's "up" is its n.x growing
    moves = {L.EV_ENTER_CONTACT: (0, 1), L.EV_LEAVE_CONTACT: (0, -1),
             L.EV_ENTER_BACK: (1, -1), L.EV_LEAVE_BACK: (1, 1)}
    rows = []
    for i, sf in enumerate(model.surfaces()):
        count = {1: 0, -1: 0}
        for kind, (j, dy) in moves.items():
            if j == i:
                count[1 if dy * desc.normals[i, 0] > 0 else -1] += int(np.sum(kinds == kind))
        near = turning[np.argmin(np.abs(turning[:, i])), i] if len(turning) else None
        rows.append({"name": sf.name or f"surface {i}", "impacts": 0,
                     "crossings_down": count[-1], "crossings_up": count[1],
                     "min": float(at[:, i].min()), "max": float(at[:, i].max()),
                     "grazing": None if near is None else float(near)})
    ranges = {n: [float(states[:, k].min()), float(states[:, k].max())]
              for k, n in enumerate(model.state_names)}
    return {"ranges": ranges, "surfaces": rows}


def simulate_text(model, data: dict, *, transient_failed: bool, last_state=()) -> str:
    """The printed trajectory, one form for every model, from its JSON: the ranges of the
    states, per switching surface the crossings, impacts, range of ``n.x - c`` and grazing
    distance, the contact phases, the events and the section's classification."""
    names = data["state_names"]
    if transient_failed:
        first = (f"  the trajectory failed within the {data['transient']} transient periods "
                 f"({data['classification']}); last state "
                 + ", ".join(f"{n} = {v:.6g}" for n, v in zip(names, last_state, strict=True)))
    else:
        first = (f"  after {data['transient']} transient periods: {data['periods']} periods x "
                 f"{data['samples_per_period']} samples, " + ", ".join(
                     f"{n} in [{lo:.6g}, {hi:.6g}]" for n, (lo, hi) in data["ranges"].items()))
    lines = [f"trajectory of {common.model_line(model)}", first]
    for row in data["surfaces"]:
        if "crossings_down" not in row:
            continue
        g = "none" if row["grazing"] is None else f"{row['grazing']:+.3e}"
        lines.append(f"  {row['name']}: crossings down {row['crossings_down']}, up "
                     f"{row['crossings_up']}, impacts {row['impacts']}; n.x - c in "
                     f"[{row['min']:.6g}, {row['max']:.6g}], grazing distance {g}")
    phases = common.contact_phases_line(data)
    if phases:
        lines.append(phases)
    lines.append("  events: " + (", ".join(f"{v} {k}" for k, v in data["events"].items())
                                 or "none"))
    lines.append(f"  Poincare section: {data['section_points']} points, "
                 f"{data['classification']}")
    if "files" in data:
        lines.append(f"  files: {', '.join(data['files'])}")
    return "\n".join(lines)


def _section(model, start, section):
    """``section`` Poincare points from ``start`` (the gear pair's map or the generic flow)."""
    from ..flow import strobe_flow
    from ..stroboscopic import strobe

    if common.gear_engine(model):
        return strobe(model, start, section, record=section)
    return strobe_flow(model, start, section, record=section)


def _simulate_model(model, y, tr, st, transient, periods, samples, out, as_json) -> int:
    """Print (and with ``--out`` write) the trajectory of a model other than the gear pair."""
    import numpy as np

    from ..diagram.classify import PERIOD_TOL
    from ..diagram.model_diagram import run_period
    from ..flow import EVENT_NAMES
    from ..kernels.pwl.flow import EV_IMPACT

    names = list(model.state_names)
    pts = np.empty((0, model.dimension)) if st is None else \
        np.asarray(st.poincare).reshape(-1, model.dimension)
    status = max(int(tr.status), 0 if st is None else int(st.status))
    failed = status != 0
    per = None if failed or len(pts) < 2 else (run_period(pts, 64, PERIOD_TOL) or None)
    kinds: dict = {}
    for k in tr.events[:, 1].astype(int):
        kinds[EVENT_NAMES.get(k, str(k))] = kinds.get(EVENT_NAMES.get(k, str(k)), 0) + 1
    # exact ranges: the samples and every logged event state (turning points, crossings, both
    # sides of each impact)
    every = np.vstack((tr.y, _event_states(model, tr.events)))
    ranges = {n: [float(every[:, i].min()), float(every[:, i].max())] for i, n in enumerate(names)}
    surfaces = []
    fs = tr.stats  # None when the transient already failed
    desc = model.description
    # the surface functions n.x - c at the samples and at every logged event (turning points,
    # crossings, impacts): their exact extrema over the dense periods
    at = every @ desc.normals.T - desc.offsets
    for i, sf in enumerate(model.surfaces()):
        row = {"name": sf.name or f"surface {i}",
               "impacts": int(np.sum((tr.events[:, 1] == EV_IMPACT) & (tr.events[:, 2] == i)))}
        if fs is not None:
            graze = float(fs.grazing[i])
            row.update(crossings_down=int(fs.crossings[i, 0]), crossings_up=int(fs.crossings[i, 1]),
                       min=float(at[:, i].min()), max=float(at[:, i].max()),
                       grazing=graze if abs(graze) < 1e299 else None)
        surfaces.append(row)
    verdict = _verdict(status, per)
    data = {"model": common.model_dict(model), "state_names": names, "y0": [float(v) for v in y],
            "transient": transient, "periods": periods, "samples_per_period": samples,
            **common.status_fields(tr.status), "ranges": ranges, "events": kinds,
            "surfaces": surfaces,
            "sticking": None if fs is None else int(fs.sticking),
            "sliding": None if fs is None else int(fs.sliding),
            "chatter_cut": None if fs is None else int(fs.chatter_cut),
            "section_points": int(len(pts)),
            "section_status": None if st is None else int(st.status),
            "period_detected": per, "classification": verdict,
            "last_section_points": pts[-min(8, len(pts)):].tolist()}
    if out is not None:
        data["files"] = _write_model(model, tr, pts, out)
    common.emit(as_json, data, simulate_text(model, data, transient_failed=fs is None,
                                             last_state=tr.y[-1]))
    return 0 if tr.status == 0 else 1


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


def _event_states(model, events):
    """The states of the event log (rows ``(tau, kind, surface, rate, x...)``), and after each
    impact the state the reset maps it to (the normal velocity reversed and multiplied by the
    restitution)."""
    import numpy as np

    from ..kernels.pwl.flow import EV_IMPACT

    desc = model.description
    states = events[:, 4:]
    imp = events[events[:, 1] == EV_IMPACT]
    after = imp[:, 4:].copy()
    for row, x in zip(imp, after, strict=True):
        i = int(row[2])
        v = int(desc.reset_velocity[i])
        # the stop is reached moving in the direction of the pre-impact velocity, from the side
        # opposite to it: side index 0 (from -1) when it moves up
        x[v] *= -desc.resets[i, 0 if x[v] > 0.0 else 1]
    return np.vstack((states, after))


def _write_model(model, tr, pts, out) -> list[str]:
    """CSV files headed by the model's state names, and the figures: every coordinate over
    time (with the surfaces that lie on it), the phase portrait and the section of the first
    two coordinates."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ..storage import atomic_path
    from .common import coordinate_levels, save_fig

    names = list(model.state_names)
    d = model.dimension
    files = []
    for name, arr, head in (
            ("timeseries.csv", np.column_stack((tr.tau, tr.y)), ",".join(["tau", *names])),
            ("events.csv", tr.events, ",".join(["tau", "kind", "surface", "rate", *names])),
            ("poincare.csv", pts, ",".join(names))):
        with atomic_path(out / name) as tmp:
            np.savetxt(tmp, arr, delimiter=",", header=head, comments="", fmt="%.12g")
        files.append(str(out / name))
    levels = coordinate_levels(model)
    fig, ax = plt.subplots(d, 1, figsize=(7, 1.2 + 1.6 * d), sharex=True,
                           constrained_layout=True, squeeze=False)
    for i in range(d):
        ax[i, 0].plot(tr.tau, tr.y[:, i], lw=0.9, color="#1f5fbf")
        for c in levels.get(i, []):
            ax[i, 0].axhline(c, color="k", lw=0.7, ls=":")
        ax[i, 0].set_ylabel(names[i])
    ax[-1, 0].set_xlabel(r"$\tau$ (after the transient)")
    files += save_fig(fig, out / "timeseries")
    plt.close(fig)
    a, b = (0, 1) if d > 1 else (0, 0)
    for stem, xy, style, title in (("phase", tr.y, "-", "phase portrait"),
                                   ("poincare", pts, ".", r"Poincare section $\tau = 0$ mod $T$")):
        fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
        ax.plot(xy[:, a], xy[:, b], style, lw=0.8, ms=2.5,
                color="#1f5fbf" if style == "-" else "k")
        for c in levels.get(a, []):
            ax.axvline(c, color="k", lw=0.7, ls=":")
        ax.set_xlabel(names[a])
        ax.set_ylabel(names[b])
        ax.set_title(title, fontsize=10)
        files += save_fig(fig, out / stem)
        plt.close(fig)
    return files

"""``geardyn orbit``: shoot one periodic orbit and print it."""

from __future__ import annotations

import math

import click

from .common import (
    FiniteRange,
    any_model_options,
    emit,
    ensure_out,
    fmt_mults,
    json_option,
    model_dict,
    model_line,
    out_option,
    start_state,
    status_fields,
)


@click.command("orbit", epilog="\b\nExamples:\n"
               "  geardyn orbit --b 0.6 --omega 0.61 --phi pi --guess 0.8,0 --period 1\n"
               "  geardyn orbit --omega 1.2 --period 2 --guess 1.3,-0.3 --json\n"
               "  geardyn orbit --model impact_pair --set restitution=0.8,force=0 "
               "--omega 1 --guess 0.5,0.5")
@any_model_options
@click.option("--guess", default=None, metavar="X1,X2,...",
              help="start state on the section tau = 0 [default: the model's static "
                   "equilibrium (the gear pair's b + Wm/cos(beta), 0); the origin for a model "
                   "without one]")
@click.option("--period", type=click.IntRange(1, 1024), default=1, show_default=True,
              help="period multiplicity n (fixed point of P^n)")
@click.option("--tol", type=FiniteRange(1e-15, 1e-3), default=1e-11, show_default=True,
              help="Newton tolerance on |P^n(y) - y|")
@click.option("--max-iter", type=click.IntRange(1, 1000), default=60, show_default=True,
              help="Newton iterations at most")
@out_option(help_text="also write orbit.json and a phase portrait (orbit.png, orbit.svg) here")
@json_option
def orbit(model, guess, period, tol, max_iter, out, as_json):
    """Shoot a periodic orbit (Newton on P^n(y) - y with the exact monodromy) and print its
    label n-p-q, Floquet multipliers, stability, impacts and grazing distances.

    Exit code 0 when Newton converged, 1 when it did not (the last iterate is printed).
    """
    out = ensure_out(out)
    y0 = start_state(model, guess)

    from ..model import GearModel
    from ..shooting import shoot

    orb = shoot(model, list(y0), period=period, tol=tol, max_iter=max_iter)
    if not isinstance(model, GearModel):
        return _model_orbit(model, y0, orb, out, as_json)
    failed = orb.status != 0  # diverged / chattering: no orbit, no multipliers, no stability
    mults = None if failed else [complex(z) for z in orb.multipliers]
    data = orbit_data(model, y0, orb)
    if out is not None:
        from ..storage import atomic_write_json
        from .common import _jsonable

        atomic_write_json(out / "orbit.json", _jsonable(data))
        data["files"] = [str(out / "orbit.json")]
        if orb.converged:
            data["files"] += _portrait(model, orb, out)
    text = "\n".join([
        f"orbit {orb.label} (period {orb.period}) at {model_line(model)}",
        f"  Newton: {orb.message} after {orb.iterations} iterations, residual "
        f"{orb.residual:.3g}",
        f"  y0 = ({orb.y0[0]:.12g}, {orb.y0[1]:.12g})",
    ] + ([f"  no orbit: the trajectory from y0 {orb.label} within {orb.period} period(s), so it "
          f"has no multipliers, stability or label"] if failed else [
        f"  multipliers: {fmt_mults(mults)}  -> {'stable' if orb.stable else 'unstable'}",
        f"  det M = {abs(math.prod(mults)):.10g} "
        f"(Liouville {model.liouville_det(orb.period):.10g})",
        f"  impacts over the orbit: p = {orb.p} (y1 = +b), q = {orb.q} (y1 = -b)",
        f"  y1 in [{orb.y1_min:.6g}, {orb.y1_max:.6g}]; grazing distances {orb.grazing_plus:+.3e} "
        f"(+b), {orb.grazing_minus:+.3e} (-b)",
    ]) + ([f"  files: {', '.join(data['files'])}"] if out is not None else []))
    emit(as_json, data, text)
    return 0 if orb.converged else 1


def orbit_data(model, y0, orb) -> dict:
    """The JSON of a shot orbit, one key set for every model.

    The model (``model_dict``), the status (``status_fields``), the label and its counts, the
    multipliers, and per switching surface its name, crossings (down, up), grazing distance
    and the range of ``n . x - c``.  ``liouville_det`` is Liouville's ``exp(integral of tr A)``
    where every region shares one trace and there are no resets (else null).  The gear pair's
    ``p``, ``q``, ``y1`` extrema and ``grazing_plus`` / ``grazing_minus`` are these
    per-surface values of its two flanks ``y1 = +-b``.
    """
    from ..model import GearModel

    failed = orb.status != 0
    mults = None if failed else [complex(z) for z in orb.multipliers]
    names = [s.name or f"surface {i}" for i, s in enumerate(model.surfaces())]
    if isinstance(model, GearModel):  # a periodic orbit exits each flank as often as it enters
        offsets = (model.b, -model.b)
        crossings = [[orb.p, orb.p], [orb.q, orb.q]]
        grazing = [orb.grazing_plus, orb.grazing_minus]
        s_min = [orb.y1_min - c for c in offsets]
        s_max = [orb.y1_max - c for c in offsets]
        counts = [orb.p, orb.q]
        sticking = chatter = 0
        det = model.liouville_det(orb.period)
    else:
        crossings, grazing = orb.crossings.tolist(), orb.grazing.tolist()
        s_min, s_max = orb.s_min.tolist(), orb.s_max.tolist()
        counts = [int(orb.crossings[i, 0 if d < 0 else 1])
                  for i, d in model.description.label_events]
        sticking, chatter = int(orb.sticking), int(orb.chatter_cut)
        tr = model.description.common_trace()
        det = None if tr is None else math.exp(tr * orb.period * model.period)
    return {"model": model_dict(model), "guess": [float(v) for v in y0], "period": orb.period,
            "label": orb.label, "label_counts": counts, **status_fields(orb.status, orb.converged),
            "converged": bool(orb.converged), "iterations": orb.iterations,
            "residual": orb.residual, "message": orb.message, "y0": orb.y0.tolist(),
            "stable": bool(orb.stable), "multipliers": mults,
            "max_abs_multiplier": None if failed else max(abs(z) for z in mults),
            "liouville_det": det, "surfaces": names, "crossings": crossings,
            "grazing": grazing, "s_min": s_min, "s_max": s_max, "sticking": sticking,
            "chatter_cut": chatter}


def _model_orbit(model, y0, orb, out, as_json) -> int:
    """Print (and with ``--out`` write) the orbit of a model other than the gear pair."""
    failed = orb.status != 0
    mults = None if failed else [complex(z) for z in orb.multipliers]
    names = [s.name or f"surface {i}" for i, s in enumerate(model.surfaces())]
    data = orbit_data(model, y0, orb)
    if out is not None:
        from ..storage import atomic_write_json
        from .common import _jsonable

        atomic_write_json(out / "orbit.json", _jsonable(data))
        data["files"] = [str(out / "orbit.json")]
    state = ", ".join(f"{n} = {v:.12g}" for n, v in zip(model.state_names, orb.y0, strict=True))
    lines = [f"orbit {orb.label} (period {orb.period}) of {type(model).__name__}",
             f"  Newton: {orb.message} after {orb.iterations} iterations, residual "
             f"{orb.residual:.3g}", f"  {state}"]
    if failed:
        lines.append(f"  no orbit: the trajectory {orb.label} within {orb.period} period(s)")
    else:
        lines.append(f"  multipliers: {fmt_mults(mults)}  -> "
                     f"{'stable' if orb.stable else 'unstable'}")
        for i, n in enumerate(names):
            lines.append(f"  {n}: crossings down {orb.crossings[i, 0]}, up "
                         f"{orb.crossings[i, 1]}; grazing distance {orb.grazing[i]:+.3e}")
        if orb.sticking or orb.chatter_cut:
            lines.append(f"  sticking phases {orb.sticking}, chatter sequences cut "
                         f"{orb.chatter_cut}")
    if out is not None:
        lines.append(f"  files: {', '.join(data['files'])}")
    emit(as_json, data, "\n".join(lines))
    return 0 if orb.converged else 1


def _portrait(model, orb, out) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..trajectory import simulate
    from .common import save_fig

    tr = simulate(model, orb.y0, orb.period, samples_per_period=512)
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    ax.plot(tr.y[:, 0], tr.y[:, 1], lw=1.4, color="#1f5fbf", label=orb.label)
    pts = orb.poincare_points
    ax.plot(pts[:, 0], pts[:, 1], "o", color="#d62728", ms=5, label="section tau = 0 mod T")
    for s in (-model.b, model.b):
        ax.axvline(s, color="k", lw=0.8, ls=":")
    ax.set_xlabel("$y_1$")
    ax.set_ylabel("$y_2$")
    ax.set_title(f"{orb.label}: b = {model.b:g}, $\\Omega$ = {model.Omega:g}", fontsize=10)
    ax.legend(fontsize=8)
    files = save_fig(fig, out / "orbit")
    plt.close(fig)
    return files

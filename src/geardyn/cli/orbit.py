"""``geardyn orbit``: shoot one periodic orbit and print it."""

from __future__ import annotations

import math

import click

from . import common


@click.command("orbit", epilog="\b\nExamples:\n"
               "  geardyn orbit --b 0.6 --omega 0.61 --phi pi --guess 0.8,0 --period 1\n"
               "  geardyn orbit --omega 1.2 --period 2 --guess 1.3,-0.3 --json\n"
               "  geardyn orbit --model impact_pair --set restitution=0.8,force=0 "
               "--omega 1 --guess 0.5,0.5")
@common.any_model_options
@click.option("--guess", default=None, metavar="X1,X2,...",
              help="start state on the section tau = 0 [default: the model's static "
                   "equilibrium (the gear pair's b + Wm/cos(beta), 0); the origin for a model "
                   "without one]")
@click.option("--period", type=click.IntRange(1, 1024), default=1, show_default=True,
              help="period multiplicity n (fixed point of P^n)")
@click.option("--tol", type=common.FiniteRange(1e-15, 1e-3), default=1e-11, show_default=True,
              help="Newton tolerance on |P^n(y) - y|")
@click.option("--max-iter", type=click.IntRange(1, 1000), default=60, show_default=True,
              help="Newton iterations at most")
@common.out_option(help_text="also write orbit.json and a phase portrait (orbit.png, "
                             "orbit.svg) here")
@common.json_option
def orbit(model, guess, period, tol, max_iter, out, as_json):
    """Shoot a periodic orbit (Newton on P^n(y) - y with the exact monodromy) and print its
    label n-p-q, Floquet multipliers, stability, impacts and grazing distances.

    Exit code 0 when Newton converged, 1 when it did not (the last iterate is printed).
    """
    out = common.ensure_out(out)
    y0 = common.start_state(model, guess)

    from ..shooting import shoot

    orb = shoot(model, list(y0), period=period, tol=tol, max_iter=max_iter)
    data = orbit_data(model, y0, orb)
    if out is not None:
        from ..storage import atomic_write_json
        from .common import _jsonable

        atomic_write_json(out / "orbit.json", _jsonable(data))
        data["files"] = [str(out / "orbit.json")]
        if orb.converged:
            data["files"] += _portrait(model, orb, out)
    common.emit(as_json, data, orbit_text(model, data))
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
    failed = orb.status != 0
    mults = None if failed else [complex(z) for z in orb.multipliers]
    names = [s.name or f"surface {i}" for i, s in enumerate(model.surfaces())]
    if not hasattr(orb, "crossings"):
        # the gear pair's orbit type: the counts of its flanks y1 = +-b (a periodic orbit
        # exits each flank as often as it enters it)
        offsets = (model.b, -model.b)
        crossings = [[orb.p, orb.p], [orb.q, orb.q]]
        grazing = [orb.grazing_plus, orb.grazing_minus]
        s_min = [orb.y1_min - c for c in offsets]
        s_max = [orb.y1_max - c for c in offsets]
        counts = [orb.p, orb.q]
        sticking = chatter = sliding = 0
        det = model.liouville_det(orb.period)
    else:
        crossings, grazing = orb.crossings.tolist(), orb.grazing.tolist()
        s_min, s_max = orb.s_min.tolist(), orb.s_max.tolist()
        counts = [int(orb.crossings[i, 0 if d < 0 else 1])
                  for i, d in model.description.label_events]
        sticking, chatter, sliding = int(orb.sticking), int(orb.chatter_cut), int(orb.sliding)
        tr = model.description.common_trace()
        det = None if tr is None else math.exp(tr * orb.period * model.period)
    return {"model": common.model_dict(model), "guess": [float(v) for v in y0],
            "period": orb.period, "label": orb.label, "label_counts": counts,
            **common.status_fields(orb.status, orb.converged),
            "converged": bool(orb.converged), "iterations": orb.iterations,
            "residual": orb.residual, "message": orb.message, "y0": orb.y0.tolist(),
            "stable": bool(orb.stable), "multipliers": mults,
            "max_abs_multiplier": None if failed else max(abs(z) for z in mults),
            "liouville_det": det, "surfaces": names, "crossings": crossings,
            "grazing": grazing, "s_min": s_min, "s_max": s_max, "sticking": sticking,
            "sliding": sliding, "chatter_cut": chatter}


def orbit_text(model, data: dict) -> str:
    """The printed orbit, one form for every model, from its JSON (``orbit_data``): Newton,
    the state, the multipliers and stability, Liouville's determinant where the model has one,
    per switching surface the crossings and grazing distance, the contact phases."""
    lines = [f"orbit {data['label']} (period {data['period']}) of {common.model_line(model)}",
             f"  Newton: {data['message']} after {data['iterations']} iterations, residual "
             f"{data['residual']:.3g}",
             "  " + ", ".join(f"{n} = {v:.12g}" for n, v in zip(model.state_names, data["y0"],
                                                                  strict=True))]
    if data["multipliers"] is None:
        lines.append(f"  no orbit: the trajectory {data['label']} within {data['period']} "
                     f"period(s), so it has no multipliers, stability or label")
    else:
        mults = data["multipliers"]
        lines.append(f"  multipliers: {common.fmt_mults(mults)}  -> "
                     f"{'stable' if data['stable'] else 'unstable'}")
        if data["liouville_det"] is not None:
            lines.append(f"  det M = {abs(math.prod(mults)):.10g} (Liouville "
                         f"{data['liouville_det']:.10g})")
        for name, (down, up), graze, lo, hi in zip(data["surfaces"], data["crossings"],
                                                   data["grazing"], data["s_min"],
                                                   data["s_max"], strict=True):
            lines.append(f"  {name}: crossings down {down}, up {up}; n.x - c in [{lo:.6g}, "
                         f"{hi:.6g}], grazing distance {graze:+.3e}")
        phases = common.contact_phases_line(data)
        if phases:
            lines.append(phases)
    if "files" in data:
        lines.append(f"  files: {', '.join(data['files'])}")
    return "\n".join(lines)


def _portrait(model, orb, out) -> list[str]:
    """orbit.png / .svg: the orbit over its periods in the plane of the first two state
    coordinates (a 1-state model: against itself), its section points, and the switching
    surfaces that lie on the horizontal coordinate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..trajectory import simulate
    from .common import coordinate_levels, save_fig

    names = model.state_names
    a, b = (0, 1) if model.dimension > 1 else (0, 0)
    samples = 512
    tr = simulate(model, orb.y0, orb.period, samples_per_period=samples)
    fig, ax = plt.subplots(figsize=(5.5, 4.2), constrained_layout=True)
    ax.plot(tr.y[:, a], tr.y[:, b], lw=1.4, color="#1f5fbf", label=orb.label)
    pts = tr.y[: samples * orb.period: samples]  # tau = 0, T, ..., (n - 1) T
    ax.plot(pts[:, a], pts[:, b], "o", color="#d62728", ms=5, label="section tau = 0 mod T")
    for c in coordinate_levels(model).get(a, []):
        ax.axvline(c, color="k", lw=0.8, ls=":")
    ax.set_xlabel(names[a])
    ax.set_ylabel(names[b])
    ax.set_title(f"{orb.label}: {type(model).__name__}, $\\Omega$ = {model.Omega:g}",
                 fontsize=10)
    ax.legend(fontsize=8)
    files = save_fig(fig, out / "orbit")
    plt.close(fig)
    return files

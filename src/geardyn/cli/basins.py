"""``geardyn basins``: basins of attraction on a grid of initial states: of the gear pair or any
2-state model (``--model NAME --set k=v,...``) by SCM or the recurrence method with saddles and
manifolds (``geardyn.basins.basins``), or of any model on a 2-D slice of its state space
(``--method slice --slice X,Y --fix Z=value,...``, ``geardyn.basins.slice_basins``)."""

from __future__ import annotations

import math

import click

from . import common
from .options import slice_options
from .progress import CommandProgress, progress_option

GEAR_WINDOW = (-1.5, 2.5, -2.0, 2.0)
SLICE_OPTIONS = ("slice", "fix", "transient", "max_periods", "max_period", "tol")


@click.command("basins", epilog="\b\nExamples:\n"
               "  geardyn basins --b 0.6 --omega 0.61 --resolution 200 --out runs/A061\n"
               "  geardyn basins --omega 1.22 --window=-1.5,2.5,-2,2 --method recurrence --json\n"
               "  geardyn basins --model one_sided_stop --set gap=0.63,stop_stiffness=20 "
               "--omega 0.6 --window=-1.5,1.5,-1.5,1.5\n"
               "  geardyn basins --model two_clearance --slice y1,y2 --fix v1=0,v2=0 "
               "--window=-1,1,-1,1")
@common.any_model_options
@click.option("--window", type=common.Numbers(4, "xmin,xmax,ymin,ymax"), default=None,
              help="window over the two slice coordinates (use --window=... when it starts "
                   "with '-') [default for the gear pair -1.5,2.5,-2,2; required for other "
                   "models]")
@click.option("--resolution", type=common.Cells(4, 4000), default=None,
              help="cells N or NxM [default 200 for scm / recurrence, 100 for slice]")
@click.option("--method", type=click.Choice(("scm", "recurrence", "slice")), default=None,
              help="simple cell mapping or recurrence (exact point) mapping on the section "
                   "plane (2-state models), or 'slice': each cell labelled by its own "
                   "trajectory's converged fate in the full state space (any model) [default "
                   "scm for 2 states, slice for more]")
@click.option("--saddles/--no-saddles", default=None,
              help="find the saddle orbits in the window (scm / recurrence) [default on]")
@click.option("--manifolds/--no-manifolds", default=None,
              help="grow the saddles' stable manifolds and test them against the boundaries "
                   "(scm / recurrence) [default on]")
@slice_options("the two state coordinates of the slice, by name (--method slice) [default: "
               "the first two]",
               "values of the other coordinates (--method slice) [default: the model's "
               "static equilibrium; the origin for a model without one]")
@click.option("--transient", type=click.IntRange(0, 10_000_000), default=None,
              help="periods mapped before the periods are detected (--method slice) "
                   "[default 200]")
@click.option("--max-periods", type=click.IntRange(1, 10_000_000), default=None,
              help="periods a cell is mapped at most before it stays unresolved "
                   "(--method slice) [default 5000]")
@click.option("--max-period", type=click.IntRange(1, 1024), default=None,
              help="longest period of an attractor (--method slice) [default 16]")
@click.option("--tol", type=common.FiniteRange(0.0, 1e-3, min_open=True), default=None,
              help="a cell counts as converged to a periodic attractor once its state is within "
                   "tol (max norm, relative to 1 + |y|) of one of the orbit's points; orbits "
                   "within 1000 tol are one (--method slice; 0 < tol <= 1e-3) [default 1e-7]")
@common.out_option(help_text="write basins.nc (xarray/netCDF) and the figure (png, svg) here")
@progress_option
@common.json_option
def basins_cmd(model, window, resolution, method, saddles, manifolds, slice_, fix, transient,
               max_periods, max_period, tol, out, progress, as_json):
    """Basins of attraction of the stroboscopic map on a cell grid: attractors with labels,
    basin fractions with binomial standard errors, basin entropies; for 2-state models (scm,
    recurrence) also saddles and their boundary shares, on a slice (--method slice, any model)
    the shares of the cells that did not converge or diverged."""
    gear = common.gear_engine(model)
    planar = model.dimension == 2
    name = type(model).__name__
    if method is None:
        method = "scm" if planar else "slice"
    slice_given = {"slice": slice_ is not None, "fix": bool(fix), "transient": transient
                   is not None, "max_periods": max_periods is not None,
                   "max_period": max_period is not None, "tol": tol is not None}
    if method != "slice":
        if not planar:
            raise click.UsageError(f"--method {method} needs a 2-state model (the section "
                                   f"plane); {name} has {model.dimension} states: use "
                                   f"--method slice (its default)")
        given = [k for k in SLICE_OPTIONS if slice_given[k]]
        if given:
            raise click.UsageError(f"--{given[0].replace('_', '-')} applies to --method slice, "
                                   f"not --method {method}")
    else:
        for flag, v in (("saddles", saddles), ("manifolds", manifolds)):
            if v:
                raise click.UsageError(f"--{flag} belong to --method scm / recurrence (2-state "
                                       f"models); --method slice has none")
    if window is None:
        if not gear:
            raise click.UsageError(f"--window is required for {name}: give the window over the "
                                   f"two slice coordinates, e.g. --window=-1,1,-1,1")
        window = GEAR_WINDOW
    if resolution is None:
        resolution = (100, 100) if method == "slice" else (200, 200)
    if method == "slice":
        axes = _slice_axes(model, slice_)
        base = _fixed_state(model, axes, fix)
    else:
        axes, base = (0, 1), None
    names = model.state_names
    x, y = names[axes[0]], names[axes[1]]
    (a, b, c, d) = window
    if not (a < b and c < d):
        raise click.UsageError(f"--window needs {x}min < {x}max and {y}min < {y}max, got "
                               f"{a:g},{b:g},{c:g},{d:g}")
    out = common.ensure_out(out)
    if method == "slice":
        options = {k: v for k, v in (("transient", transient), ("max_periods", max_periods),
                                     ("max_period", max_period), ("tol", tol))
                   if v is not None}
        return _slice(model, ((a, b), (c, d)), resolution, axes, base, options, out, progress,
                      as_json)
    return _planar(model, (a, b, c, d), resolution, method, saddles is not False,
                   manifolds is not False, out, progress, as_json)


def _planar(model, window, resolution, method, saddles, manifolds, out, progress, as_json):
    """SCM / recurrence basins of a 2-state model (the gear pair on its fast path) with saddles
    and manifolds (``geardyn.basins.basins``)."""
    import warnings

    from ..basins import basins

    (a, b, c, d) = window
    with warnings.catch_warnings(), CommandProgress("basins", progress, as_json) as pg, \
            pg.stage(f"basins on {resolution[0]}x{resolution[1]} cells ({method})"):
        warnings.simplefilter("ignore")
        r = basins(model, ((a, b), (c, d)), resolution, method, saddles=saddles,
                   manifolds=manifolds and saddles)
    att = {at.label: at for at in r.attractors}
    census = [{"label": lab, "fraction": f, "se": se, "kind": att[lab].kind,
               "point": att[lab].point,
               "multipliers": None if att[lab].multipliers is None else
               [complex(z) for z in att[lab].multipliers]} for lab, f, se in r.census()]
    sad = [{"label": s.label, "point": s.points[0].tolist(), "mu_u": s.mu_u,
            "multipliers": [complex(z) for z in s.multipliers],
            "boundary_fraction": s.boundary_fraction} for s in r.saddles]
    data = {"model": common.model_dict(model), "window": [[a, b], [c, d]],
            "resolution": list(resolution), "method": method, "census": census,
            "saddles": sad, "basin_entropy": r.entropy[0],
            "boundary_basin_entropy": r.entropy[1]}
    data["warnings"] = list(r.warnings)
    if out is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from ..plots.basins import basin_figure

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            files = [str(r.save(out / "basins.nc"))]
        fig, paths = basin_figure(r, out / "basins", ("png", "svg"))
        plt.close(fig)
        data["files"] = files + [str(p) for p in paths]
    lines = [f"basins on {resolution[0]}x{resolution[1]} cells ({method}) at "
             f"{common.model_line(model)}"]
    for row in census:
        lines.append(f"  {row['label']:>10s}  {100 * row['fraction']:6.2f}% "
                     f"(+- {100 * row['se']:.2f})")
    for s in sad:
        lines.append(f"  saddle {s['label']} at ({s['point'][0]:.5f}, {s['point'][1]:.5f}), "
                     f"mu_u = {s['mu_u']:.4g}, boundary share {s['boundary_fraction']:.2f}")
    lines.append(f"  basin entropy Sb = {r.entropy[0]:.4f}, Sbb = {r.entropy[1]:.4f}")
    for w in r.warnings:
        lines.append(f"  warning: {w}")
    if out is not None:
        lines.append(f"  files in {out}")
    common.emit(as_json, data, "\n".join(lines))
    return 0


# -- any model: a 2-D slice -----------------------------------------------------------------------
def _state_index(model, name: str, option: str) -> int:
    names = model.state_names
    if name not in names:
        raise click.UsageError(f"{option}: {name!r} is not a state of {type(model).__name__}; "
                               f"states are {', '.join(names)}")
    return names.index(name)


def _slice_axes(model, text) -> tuple[int, int]:
    """The two slice coordinates of ``--slice X,Y`` (state names), default the first two."""
    if text is None:
        return (0, 1)
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != 2 or not all(parts):
        raise click.UsageError(f"--slice expects two state names X,Y (of "
                               f"{', '.join(model.state_names)}), got {text!r}")
    i, j = (_state_index(model, p, "--slice") for p in parts)
    if i == j:
        raise click.UsageError(f"--slice needs two different state coordinates, got {text!r}")
    return (i, j)


def _fixed_state(model, axes, items) -> list[float]:
    """The full base state of the slice: ``--fix NAME=VALUE,...`` for the coordinates off the
    slice, the others from the default start state (static equilibrium or origin)."""
    from ..study.spec import parse_number

    changes = {}
    for item in items:
        for part in filter(None, (p.strip() for p in str(item).split(","))):
            key, eq, raw = part.partition("=")
            key, raw = key.strip(), raw.strip()
            if not eq or not key:
                raise click.UsageError(f"--fix expects name=value, got {part!r}")
            k = _state_index(model, key, "--fix")
            if k in axes:
                raise click.UsageError(f"--fix {key}: {key!r} is a slice coordinate (--slice "
                                       f"{model.state_names[axes[0]]},"
                                       f"{model.state_names[axes[1]]}); fix only the others")
            try:
                v = float(raw)
            except ValueError:
                try:
                    v = parse_number(raw, f"--fix {key}")
                except ValueError as exc:
                    raise click.UsageError(str(exc)) from None
            if not math.isfinite(v):
                raise click.UsageError(f"--fix {key} = {raw!r}: a fixed value must be a finite "
                                       f"number")
            changes[k] = v
    base = list(common.default_state(model)) if len(changes) < model.dimension - 2 else \
        [0.0] * model.dimension
    for k, v in changes.items():
        base[k] = v
    return base


def _slice(model, window, resolution, axes, base, options, out, progress, as_json) -> int:
    """``geardyn.basins.slice_basins`` on the slice ``axes`` through ``base``."""
    from ..basins import slice_basins
    from ..basins.attractors import DIVERGED, UNRESOLVED
    from ..basins.measures import basin_entropy, fractions
    from ..basins.slice import attractor_points

    names = model.state_names
    sx, sy = names[axes[0]], names[axes[1]]
    n1, n2 = resolution
    with CommandProgress("basins", progress, as_json) as pg, \
            pg.stage(f"basins on {n1}x{n2} cells (slice {sx}, {sy})") as st:
        r = slice_basins(model, window, resolution, axes=axes, fixed=base, **options,
                         progress=lambda p: st.update(p.done, p.total))
    labels = r.names
    codes = list(range(len(r.attractors))) + [UNRESOLVED, DIVERGED]
    fr = fractions(r.labels, codes)
    census = [{"label": lab, "fraction": fr[k][0], "se": fr[k][1], "cells": fr[k][2],
               "kind": kind, "period": int(a.period), "point": a.y0.tolist(),
               "multipliers": None if a.multipliers is None else
               [complex(z) for z in a.multipliers], "stable": bool(a.stable),
               "lyapunov": lle if math.isfinite(lle) else None}
              for k, (lab, a, kind, lle) in enumerate(zip(labels, r.attractors, r.kinds,
                                                          r.lyapunov, strict=True))]
    census.sort(key=lambda row: -row["fraction"])
    outcomes = {nm: {"fraction": fr[code][0], "se": fr[code][1], "cells": fr[code][2]}
                for nm, code in (("unresolved", UNRESOLVED), ("diverged", DIVERGED))}
    sb, sbb = basin_entropy(r.labels, min(5, n1, n2))
    warns = []
    if fr[UNRESOLVED][2]:
        warns.append(f"{100 * fr[UNRESOLVED][0]:.2f}% of the cells had not converged to an "
                     f"attractor after {r.periods_mapped} periods (unresolved; raise "
                     f"--max-periods or --max-period)")
    if fr[DIVERGED][2]:
        warns.append(f"{100 * fr[DIVERGED][0]:.2f}% of the cells diverged or reached a region "
                     f"the model does not declare")
    fixed = {names[k]: float(base[k]) for k in range(model.dimension) if k not in axes}
    (a, b), (c, d) = window
    data = {"model": common.model_dict(model), "window": [[a, b], [c, d]],
            "resolution": list(resolution), "method": "slice", "slice": [sx, sy],
            "fixed": fixed, "base_state": [float(v) for v in base], "census": census,
            "outcomes": outcomes, "saddles": [], "basin_entropy": sb,
            "boundary_basin_entropy": sbb, "periods_mapped": int(r.periods_mapped),
            "warnings": warns}
    if out is not None:
        pts = [attractor_points(model, at) for at in r.attractors]
        data["files"] = _write_slice(r, labels, pts, fr, out)
    where = ", ".join(f"{k} = {v:g}" for k, v in fixed.items())
    lines = [f"basins on {n1}x{n2} cells (slice {sx}, {sy}" + (f"; {where}" if where else "")
             + f") of {common.model_line(model)}"]
    for row in census:
        lines.append(f"  {row['label']:>10s}  {100 * row['fraction']:6.2f}% "
                     f"(+- {100 * row['se']:.2f})  at ("
                     + ", ".join(f"{v:.5f}" for v in row["point"]) + ")")
    lines.append(f"  unresolved {100 * outcomes['unresolved']['fraction']:.2f}%, diverged "
                 f"{100 * outcomes['diverged']['fraction']:.2f}% (after {r.periods_mapped} "
                 f"periods)")
    lines.append(f"  basin entropy Sb = {sb:.4f}, Sbb = {sbb:.4f}")
    for w in warns:
        lines.append(f"  warning: {w}")
    if out is not None:
        lines.append(f"  files in {out}")
    common.emit(as_json, data, "\n".join(lines))
    return 0


def _write_slice(r, labels, points, fr, out) -> list[str]:
    """basins.nc (``SliceBasins.save``: ``labels`` over the slice coordinates, the attractor
    table and what was computed; ``SliceBasins.load`` reads it back) and the figure
    basins.png / .svg (the basin figures' colours)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import to_rgb
    from matplotlib.patches import Patch

    from ..basins.attractors import DIVERGED, UNRESOLVED
    from ..plots.basins import OUTCOME_COLOURS, label_colour, marker_label, save_figure
    from ..plots.branch import place_labels

    names = r.model.state_names
    i, j = r.axes
    files = [str(r.save(out / "basins.nc"))]
    img = np.ones(r.labels.shape + (3,))
    for code in (UNRESOLVED, DIVERGED):
        img[r.labels == code] = to_rgb(OUTCOME_COLOURS[code])
    handles, names_at = [], []
    fig, ax = plt.subplots(figsize=(6.0, 5.0), constrained_layout=True)
    for k, (lab, pts) in enumerate(zip(labels, points, strict=True)):
        col = label_colour(lab)
        img[r.labels == k] = col
        handles.append(Patch(facecolor=col, edgecolor="k", lw=0.4,
                             label=f"{lab}  {100 * fr[k][0]:.1f}%"))
        if len(pts) > 64:  # a chaotic set's cloud: small dots (at most ~2000)
            cloud = pts[:: max(1, len(pts) // 2000)]
            ax.plot(cloud[:, i], cloud[:, j], ".", ms=1.0, color="k", ls="none")
        else:
            ax.plot(pts[:, i], pts[:, j], "o", ms=5, mfc=col, mec="k", mew=0.8, ls="none")
        names_at.append(marker_label(lab, (pts[0, i], pts[0, j]), "k", col))
    for code, what in ((UNRESOLVED, "unresolved"), (DIVERGED, "diverged")):
        if fr[code][2]:
            handles.append(Patch(facecolor=OUTCOME_COLOURS[code], edgecolor="k", lw=0.4,
                                 label=f"{what}  {100 * fr[code][0]:.1f}%"))
    (a1, b1), (a2, b2) = r.window
    ax.imshow(np.transpose(img, (1, 0, 2)), origin="lower", extent=(a1, b1, a2, b2),
              aspect="auto", interpolation="nearest")
    for sf in r.model.surfaces():  # the switching surfaces that lie on a slice coordinate
        n = np.asarray(sf.normal, dtype=float)
        nz = np.flatnonzero(n)
        if len(nz) == 1 and nz[0] in (i, j):
            (ax.axvline if nz[0] == i else ax.axhline)(float(sf.offset) / n[nz[0]], color="k",
                                                       lw=0.7, ls=":")
    ax.set_xlim(a1, b1)
    ax.set_ylim(a2, b2)
    ax.set_xlabel(names[i])
    ax.set_ylabel(names[j])
    others = ", ".join(f"{names[k]} = {r.fixed[k]:g}" for k in range(len(names))
                       if k not in (i, j))
    ax.set_title(f"{type(r.model).__name__}, $\\Omega$ = {r.model.Omega:g}"
                 + (f" ({others})" if others else ""), fontsize=9)
    if handles:
        ax.legend(handles=handles, fontsize=7, loc="upper right", framealpha=0.85)
    place_labels(ax, names_at)
    files += [str(p) for p in save_figure(fig, out / "basins", ("png", "svg"))]
    plt.close(fig)
    return files

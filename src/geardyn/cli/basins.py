"""``geardyn basins``: basins of attraction on a grid of initial states."""

from __future__ import annotations

import click

from .common import (
    Cells,
    Numbers,
    emit,
    ensure_out,
    json_option,
    model_dict,
    model_line,
    model_options,
    out_option,
)
from .progress import CommandProgress, progress_option


@click.command("basins", epilog="\b\nExamples:\n"
               "  geardyn basins --b 0.6 --omega 0.61 --resolution 200 --out runs/A061\n"
               "  geardyn basins --omega 1.22 --window=-1.5,2.5,-2,2 --method recurrence --json")
@model_options
@click.option("--window", type=Numbers(4, "y1min,y1max,y2min,y2max"),
              default="-1.5,2.5,-2,2", show_default=True,
              help="window on the section (use --window=... when it starts with '-')")
@click.option("--resolution", type=Cells(4, 4000), default="200", show_default=True,
              help="cells N or NxM")
@click.option("--method", type=click.Choice(("scm", "recurrence")), default="scm",
              show_default=True, help="simple cell mapping or recurrence (exact point) mapping")
@click.option("--saddles/--no-saddles", default=True, show_default=True,
              help="find the saddle orbits in the window")
@click.option("--manifolds/--no-manifolds", default=True, show_default=True,
              help="grow the saddles' stable manifolds and test them against the boundaries")
@out_option(help_text="write basins.nc (xarray/netCDF) and the figure (png, svg) here")
@progress_option
@json_option
def basins_cmd(model, window, resolution, method, saddles, manifolds, out, progress, as_json):
    """Basins of attraction of the stroboscopic map on a cell grid: attractors with labels,
    basin fractions with binomial standard errors, saddles and their boundary shares."""
    import warnings

    from ..basins import basins

    (a, b, c, d) = window
    if not (a < b and c < d):
        raise click.UsageError(f"--window needs y1min < y1max and y2min < y2max, got "
                               f"{a:g},{b:g},{c:g},{d:g}")
    out = ensure_out(out)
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
    data = {"model": model_dict(model), "window": [[a, b], [c, d]],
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
    lines = [f"basins on {resolution[0]}x{resolution[1]} cells ({method}) at {model_line(model)}"]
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
    emit(as_json, data, "\n".join(lines))
    return 0

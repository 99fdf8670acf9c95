"""``geardyn plot``: re-plot stored results with other limits, axes or observable, without
recomputing: a diagram (``diagram.zarr`` of ``geardyn diagram`` or a study part), a
continuation branch (``branch_*.zarr``, ``Branch.save``), a two-parameter curve
(``curve_*.zarr``), a parameter plane (``plane.zarr``) or a basin file (``basins.nc`` /
``.zarr``, ``BasinResult.save``).  A directory that is not itself a store (a run directory's
part, a command's ``--out``) has every such store directly inside it re-plotted."""

from __future__ import annotations

from pathlib import Path

import click

from .common import Numbers, emit, ensure_out, json_option, out_option

FORMATS = ("png", "svg", "pdf")
KINDS = ("diagram", "branch", "curve", "plane", "basins")


def _is_store(p: Path) -> bool:
    return p.suffix in (".zarr", ".nc") and (p.is_file() or (p / "zarr.json").exists()
                                             or (p / ".zgroup").exists())


def stores(path: Path) -> list[Path]:
    """``path`` if it is a store, else the stores directly inside the directory ``path``
    (a resumable ``store.zarr`` of chunks is not a result and is skipped)."""
    if _is_store(path):
        return [path]
    if path.is_dir():
        return sorted(p for p in path.iterdir() if _is_store(p) and p.name != "store.zarr")
    return []


def kind_of(ds) -> str:
    """Which stored result ``ds`` is (one of ``KINDS``); a ValueError naming what it holds
    otherwise."""
    fmt = str(ds.attrs.get("format", ""))
    if fmt.startswith("geardyn.Branch/"):
        return "branch"
    if fmt.startswith("geardyn.Curve/"):
        return "curve"
    if "dominant_motion" in ds and "x_param" in ds.attrs:
        return "plane"
    if "param" in ds.attrs and "kind" in ds.variables and "label" in ds:
        return "diagram"
    if "window" in ds.attrs and "method" in ds.attrs:
        return "basins"
    raise ValueError(f"not a geardyn result geardyn plot knows ({', '.join(KINDS)}): "
                     f"variables {sorted(map(str, ds.data_vars))[:8]}")


@click.command("plot", epilog="\b\nExamples:\n"
               "  geardyn plot runs/b06/diagram.zarr --xlim 1.2,1.9 --out runs/zoom\n"
               "  geardyn plot runs/stop --observable v --ylim=-2,2 --out runs/stop_v\n"
               "  geardyn plot runs/cont/branch_00_P1.zarr --measure amplitude --out runs/fig")
@click.argument("source", type=click.Path(exists=True, path_type=Path))
@click.option("--xlim", type=Numbers(2, "lo,hi"), default=None,
              help="x-axis limits (write --xlim=... for a negative lo)")
@click.option("--ylim", type=Numbers(2, "lo,hi"), default=None,
              help="y-axis limits of the main panel")
@click.option("--observable", default=None, metavar="NAME",
              help="diagram of a model other than the gear pair: the state coordinate shown "
                   "[default: the stored one]")
@click.option("--measure", type=click.Choice(("y1_max", "y1_min", "amplitude", "poincare")),
              default=None, help="branch: the measure drawn [default y1_max]")
@click.option("--title", default=None, help="figure title")
@click.option("--formats", default="png,svg", show_default=True, metavar="png,svg,pdf",
              help="figure formats written")
@out_option(required=True, help_text="directory for the figures (<store name>.<format>)")
@json_option
def plot_cmd(source, xlim, ylim, observable, measure, title, formats, out, as_json):
    """Re-plot stored results (diagram, branch, curve, plane, basins) with other axis limits,
    observable or measure, from the files alone."""
    fmts = tuple(dict.fromkeys(f.strip().lower() for f in formats.split(",") if f.strip()))
    if not fmts or any(f not in FORMATS for f in fmts):
        raise click.UsageError(f"Invalid value for '--formats': {formats!r}; choose among "
                               f"{', '.join(FORMATS)}")
    for flag, lim in (("--xlim", xlim), ("--ylim", ylim)):
        if lim is not None and not lim[0] < lim[1]:
            raise click.UsageError(f"Invalid value for '{flag}': needs lo < hi, got "
                                   f"{lim[0]:g},{lim[1]:g}")
    if out is None:
        raise click.UsageError("Missing option '--out': name the directory for the figures")
    found = stores(source)
    if not found:
        raise click.UsageError(f"SOURCE {source}: no stored result there (a .zarr or .nc "
                               f"store, or a directory holding some)")
    out = ensure_out(out)

    from ..plots import save_figure

    done, files = [], []
    for p in found:
        kind, fig = replot(p, xlim=xlim, ylim=ylim, observable=observable, measure=measure,
                           title=title)
        files += [str(f) for f in save_figure(fig, out / p.stem, formats=fmts, dpi=200)]
        done.append({"source": str(p), "kind": kind})
    data = {"plotted": done, "files": files}
    emit(as_json, data, "\n".join([f"{d['kind']}: {d['source']}" for d in done]
                                  + [f"figures in {out}"]))
    return 0


def replot(path: Path, *, xlim=None, ylim=None, observable=None, measure=None, title=None):
    """``(kind, figure)`` of the stored result ``path`` with the limits applied to the main
    axes."""
    import matplotlib

    matplotlib.use("Agg")
    from ..storage import load_dataset

    if path.suffix == ".nc" or path.name.startswith("basins"):
        from ..basins.result import read_basin_file

        ds = read_basin_file(path)
    else:
        ds = load_dataset(path, "result")
    kind = kind_of(ds)
    fig = _figure(kind, ds, path, observable, measure, title)
    ax = fig.axes[0]
    if xlim is not None:
        ax.set_xlim(*xlim)
    if ylim is not None:
        ax.set_ylim(*ylim)
    return kind, fig


def _figure(kind, ds, path, observable, measure, title):
    if observable is not None and kind != "diagram":
        raise click.UsageError(f"--observable applies to a diagram; {path} is a {kind}")
    if measure is not None and kind != "branch":
        raise click.UsageError(f"--measure applies to a branch; {path} is a {kind}")
    if kind == "diagram":
        from ..plots.diagram import plot_diagram

        obs = observable or ds.attrs.get("observable")
        if obs is not None:  # a model's diagram: the observable in the place of y1
            names = [str(s) for s in ds["state"].values] if "state" in ds.coords else []
            if obs not in names:
                raise click.UsageError(f"--observable {obs!r}: the stored state coordinates "
                                       f"are {', '.join(names) or 'y1, y2'}")
            ds = ds.drop_vars("y1", errors="ignore").assign(
                y1=ds["poincare"].sel(state=obs))
        fig = plot_diagram(ds, title=title)
        if obs is not None:
            fig.axes[0].set_ylabel(f"{obs} (Poincare section)")
        return fig
    if kind == "branch":
        from ..continuation import Branch
        from ..plots.branch import plot_branches

        return plot_branches([Branch.from_dataset(ds)], measure=measure or "y1_max",
                             title=title)
    if kind == "curve":
        from ..continuation.curves import Curve
        from ..plots.curves import plot_curves

        return plot_curves([Curve.load(path)], title=title)
    if kind == "plane":
        from ..plots.diagram import plot_plane

        fig = plot_plane(ds)
        if title:
            fig.suptitle(title)
        return fig
    from ..basins.result import BasinResult
    from ..plots.basins import plot_basins

    ax = plot_basins(BasinResult.load(path), title=title)
    return ax.figure

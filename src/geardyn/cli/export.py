"""``--csv FILE``: plain tables of what a command computed, written atomically (one header row;
numbers in full precision, ``repr``; a missing number is an empty field).

* ``diagram_rows``: every recorded Poincare point of a diagram (parameter value, run, its kind,
  the point's state coordinates, the run's label, period, motion and exponent);
* ``branch_rows``: every point of continuation branches (branch, period, parameter, the orbit's
  start state, stability, label, the multipliers as ``mu<k>_re`` / ``mu<k>_im``);
* ``curve_rows``: every point of two-parameter curves (curve, kind, period, both parameters, the
  orbit's start state, stability, label).
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import click


def csv_option(what: str):
    return click.option("--csv", "csv_path", type=click.Path(dir_okay=False, path_type=Path),
                        default=None, help=f"also write {what} to this CSV file")


def check_csv_path(path) -> None:
    """Refuse, before anything runs, a ``--csv`` path whose directory does not exist."""
    if path is not None and not Path(path).resolve().parent.is_dir():
        raise click.UsageError(f"--csv {path}: the directory {Path(path).parent} does not "
                               f"exist")


def _cell(v):
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return v


def write_csv(path, header: list[str], rows) -> str:
    """Write ``header`` and ``rows`` to ``path`` atomically (``geardyn.storage``)."""
    from ..storage import atomic_write_text

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([_cell(v) for v in r])
    return str(atomic_write_text(Path(path), buf.getvalue()))


def diagram_rows(ds) -> tuple[list[str], list]:
    """The recorded Poincare points of a ``bifurcation_diagram`` dataset, one row each."""
    import numpy as np

    param = ds.attrs.get("param", next(iter(ds.sizes)))
    if "poincare" in ds and "state" in ds.coords:
        names = [str(s) for s in ds["state"].values]
        pts = ds["poincare"].values  # (value, run, point, state)
    else:
        names = [n for n in ("y1", "y2") if n in ds]
        pts = np.stack([ds[n].values for n in names], axis=-1)
    vals = ds[param].values
    kinds = ds["kind"].values.astype(str) if "kind" in ds.coords or "kind" in ds else \
        np.array([""] * pts.shape[1])
    per_run = {k: ds[k].values for k in ("label", "period", "motion", "lle") if k in ds}
    header = [param, "run", "kind", "point", *names, *per_run]
    rows = []
    for i in range(pts.shape[0]):
        for r in range(pts.shape[1]):
            extra = [_scalar(per_run[k][i, r]) for k in per_run]
            for j in range(pts.shape[2]):
                p = pts[i, r, j]
                if not np.all(np.isfinite(p)):
                    continue
                rows.append([float(vals[i]), r, str(kinds[r]), j, *map(float, p), *extra])
    return header, rows


def _scalar(v):
    import numpy as np

    if isinstance(v, np.floating | float):
        return float(v)
    if isinstance(v, np.integer | int):
        return int(v)
    return str(v)


def branch_rows(branches, state_names) -> tuple[list[str], list]:
    """Every point of the continuation ``branches``, one row each."""
    d = len(state_names)
    param = branches[0].param_name if branches else "param"
    header = ["branch", "period", param, *state_names, "stable", "label",
              *[f"mu{k}_{part}" for k in range(1, d + 1) for part in ("re", "im")]]
    rows = []
    for b, br in enumerate(branches):
        for i in range(len(br)):
            mus = [float(x) for z in br.multipliers[i] for x in (z.real, z.imag)]
            rows.append([b, int(br.n), float(br.param[i]), *map(float, br.y0[i]),
                         bool(br.stable[i]), str(br.label[i]), *mus])
    return header, rows


def curve_rows(curves, state_names) -> tuple[list[str], list]:
    """Every point of the two-parameter ``curves``, one row each."""
    p1, p2 = curves[0].params if curves else ("p1", "p2")
    header = ["curve", "kind", "period", p1, p2, *state_names, "stable", "label"]
    rows = []
    for c, cv in enumerate(curves):
        for i in range(len(cv)):
            rows.append([c, cv.kind, int(cv.n), float(cv.values[p1][i]),
                         float(cv.values[p2][i]), *map(float, cv.y0[i]), bool(cv.stable[i]),
                         str(cv.label[i])])
    return header, rows

"""Bifurcation tables: one row per special point (kind, parameter value, labels, multipliers)."""

from __future__ import annotations

import csv
import io
import os

import numpy as np

COLUMNS = ("branch", "name", "kind", "param", "value", "label_before", "label_after",
           "multipliers", "grazing", "separation", "located", "note")


def _mults(m) -> str:
    out = []
    for z in np.asarray(m, dtype=complex):
        if abs(z.imag) < 1e-12 * max(1.0, abs(z)):
            out.append(f"{z.real:+.9f}")
        else:
            out.append(f"{z.real:+.6f}{z.imag:+.6f}j")
    return " ".join(out)


def special_point_rows(branches) -> list[dict]:
    """Rows of the special points of ``branches`` (a Branch or a list), in branch order."""
    if hasattr(branches, "special_points"):
        branches = [branches]
    rows = []
    for k, br in enumerate(branches):
        tag = f"{k}:P{br.n}"
        for sp in br.special_points:
            rows.append({"branch": tag, "name": sp.name, "kind": sp.kind, "param": sp.param,
                         "value": sp.value, "label_before": sp.label_before,
                         "label_after": sp.label_after, "multipliers": _mults(sp.multipliers),
                         "grazing": sp.grazing, "separation": sp.separation,
                         "located": sp.located, "note": sp.note})
    return rows


bifurcation_table = special_point_rows


def _cell(key, v) -> str:
    if key == "value":
        return f"{v:.10f}"
    if key in ("grazing", "separation"):
        return "" if v != v else f"{v:.3e}"
    return str(v)


def format_table(rows, fmt: str = "text") -> str:
    """``rows`` as plain text, markdown (``"markdown"``) or CSV (``"csv"``)."""
    if fmt not in ("text", "markdown", "csv"):
        raise ValueError(f"unknown table format {fmt!r}; use text, markdown or csv")
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(r[k]) if isinstance(r[k], float) else r[k]) for k in COLUMNS})
        return buf.getvalue()
    cells = [[_cell(k, r[k]) for k in COLUMNS] for r in rows]
    if fmt == "markdown":
        lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
        lines += ["| " + " | ".join(c) + " |" for c in cells]
        return "\n".join(lines)
    widths = [max([len(k)] + [len(c[i]) for c in cells]) for i, k in enumerate(COLUMNS)]
    lines = ["  ".join(k.ljust(w) for k, w in zip(COLUMNS, widths, strict=True))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join(lines)


def save_table(branches, path) -> str:
    """Write the bifurcation table to ``path`` (``.csv`` or ``.md``)."""
    path = os.fspath(path)
    rows = special_point_rows(branches)
    if path.endswith(".csv"):
        text = format_table(rows, "csv")
    elif path.endswith(".md"):
        text = format_table(rows, "markdown") + "\n"
    else:
        raise ValueError(f"table path {path!r} must end with '.csv' or '.md'")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    return path

"""``geardyn identify``: backlash, stiffness fluctuation and damping of the gear pair from
measured jump speeds (``geardyn.identify``), given on the command line or in a CSV file.

The result is printed generically: its ``summary()`` as text, and every field of the result
(``to_dict()``, or the dataclass fields) as JSON, so fields added to ``Identification`` appear
without a change here."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import click

from . import common
from .progress import CommandProgress, progress_option


def _speeds(text, flag) -> list[float]:
    parts = [p for p in str(text).replace(",", " ").split() if p]
    try:
        return [common.NUMBER.convert(p, None, None) for p in parts]
    except click.BadParameter as exc:
        raise click.UsageError(f"Invalid value for '{flag}': {exc.message}") from None


def read_jumps_csv(path: Path) -> list[tuple[str, float]]:
    """``(direction, speed)`` pairs from a CSV file with the columns ``direction`` (up / down)
    and ``speed`` (a header row; other columns are ignored); one error naming the file, line
    and value otherwise."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise click.UsageError(f"--csv {path}: cannot read it: {exc.strerror or exc}") from None
    rows = csv.DictReader(text.splitlines())
    cols = [c.strip().lower() for c in rows.fieldnames or []]
    if "direction" not in cols or "speed" not in cols:
        raise click.UsageError(f"--csv {path}: needs the header columns 'direction' and "
                               f"'speed', got {rows.fieldnames!r}")
    rows.fieldnames = cols
    out = []
    for line, row in enumerate(rows, start=2):
        d = (row["direction"] or "").strip().lower()
        if d not in ("up", "down"):
            raise click.UsageError(f"--csv {path}, line {line}: direction {row['direction']!r} "
                                   f"must be 'up' or 'down'")
        try:
            out.append((d, common.NUMBER.convert((row["speed"] or "").strip(), None, None)))
        except click.BadParameter as exc:
            raise click.UsageError(f"--csv {path}, line {line}: speed: {exc.message}") from None
    if not out:
        raise click.UsageError(f"--csv {path}: holds no jump rows")
    return out


def result_dict(res) -> dict:
    """Every field of an identification result: ``to_dict()`` where it has one, else its
    dataclass fields (nested dataclasses, e.g. the matches, as dicts)."""
    if callable(getattr(res, "to_dict", None)):
        return dict(res.to_dict())
    return {f.name: _plain(getattr(res, f.name)) for f in dataclasses.fields(res)}


def _plain(v):
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return {f.name: _plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


@click.command("identify", epilog="\b\nExamples:\n"
               "  geardyn identify --b 0.57 --chi 0.115 --up 0.5523,0.6899 --down 0.7144 "
               "--rel-sigma 0.01 --omega-range 0.45,0.8\n"
               "  geardyn identify --csv jumps.csv --params b,chi,zeta --json")
@common.model_options
@click.option("--up", default=None, metavar="W1,W2,...",
              help="jump speeds (Omega) of up sweeps (run-ups)")
@click.option("--down", default=None, metavar="W1,W2,...",
              help="jump speeds (Omega) of down sweeps (run-downs)")
@click.option("--csv", "csv_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="a CSV file of jumps: columns direction (up/down), speed")
@click.option("--params", default="b,chi", show_default=True, metavar="P1,P2,...",
              help="the parameters estimated (their model flags give the initial guess)")
@click.option("--sigma", type=common.NUMBER, default=None,
              help="measurement standard deviation in Omega [default: from the residuals]")
@click.option("--rel-sigma", type=common.NUMBER, default=None,
              help="measurement standard deviation relative to each speed")
@click.option("--omega-range", type=common.Numbers(2, "lo,hi"), default="0.2,2.0",
              show_default=True,
              help="admissible Omega interval (the reference branch spans it)")
@click.option("--intervals", type=click.Choice(("profile", "linear")), default="profile",
              show_default=True, help="profile-likelihood or linearised 95 % intervals")
@click.option("--no-rematch", is_flag=True,
              help="keep the nearest matching of jumps to folds only")
@common.out_option(help_text="write the result (identification.json) here")
@progress_option
@common.json_option
def identify_cmd(model, up, down, csv_path, params, sigma, rel_sigma, omega_range, intervals,
                 no_rematch, out, progress, as_json):
    """Estimate gear-pair parameters (default b and chi) from the speeds where the response
    jumps in up and down sweeps: each jump is matched to a fold of the period-1 branch and the
    fold speeds are fitted (least squares, 95 % intervals, a status saying whether the data
    separate the parameters)."""
    from ..models.gear import PARAMETERS

    jumps = [("up", v) for v in ([] if up is None else _speeds(up, "--up"))]
    jumps += [("down", v) for v in ([] if down is None else _speeds(down, "--down"))]
    if csv_path is not None:
        jumps += read_jumps_csv(csv_path)
    if not jumps:
        raise click.UsageError("give the measured jump speeds: --up, --down or --csv FILE")
    names = tuple(dict.fromkeys(p.strip() for p in params.split(",") if p.strip()))
    bad = [p for p in names if p not in PARAMETERS or p == "Omega"]
    if not names or bad:
        raise click.UsageError(f"Invalid value for '--params': {params!r}; choose among "
                               f"{', '.join(p for p in PARAMETERS if p != 'Omega')}")
    for flag, v in (("--sigma", sigma), ("--rel-sigma", rel_sigma)):
        if v is not None and not v > 0:
            raise click.UsageError(f"Invalid value for '{flag}': {v:g} must be > 0")
    if sigma is not None and rel_sigma is not None:
        raise click.UsageError("give --sigma or --rel-sigma, not both")
    lo, hi = omega_range
    if not 0 < lo < hi:
        raise click.UsageError(f"Invalid value for '--omega-range': need 0 < lo < hi, got "
                               f"{lo:g},{hi:g}")
    outside = [(d, v) for d, v in jumps if not lo <= v <= hi]
    if outside:
        d, v = outside[0]
        raise click.UsageError(f"the {d} jump at Omega = {v:g} lies outside --omega-range "
                               f"[{lo:g}, {hi:g}]")
    out = common.ensure_out(out)

    import warnings

    from .. import identify

    with warnings.catch_warnings(), CommandProgress("identify", progress, as_json) as pg, \
            pg.stage(f"fit of {', '.join(names)} to {len(jumps)} jump speeds"):
        warnings.simplefilter("ignore")
        res = identify(model, jumps, params=names, sigma=sigma, rel_sigma=rel_sigma,
                       omega_range=(lo, hi), intervals=intervals, rematch=not no_rematch)
    data = {"model": common.model_dict(model),
            "jumps": [{"direction": d, "speed": v} for d, v in jumps],
            "result": result_dict(res)}
    text = [f"identification of {', '.join(names)} from {len(jumps)} jumps, initial guess "
            f"{common.model_line(model)}",
            res.summary() if callable(getattr(res, "summary", None)) else str(res)]
    if out is not None:
        import json

        from ..storage import atomic_write_text
        from .common import _jsonable

        path = atomic_write_text(out / "identification.json",
                                 json.dumps(_jsonable(data), indent=1, sort_keys=True) + "\n")
        data["files"] = [str(path)]
        text.append(f"files in {out}")
    common.emit(as_json, data, "\n".join(text))
    return 0

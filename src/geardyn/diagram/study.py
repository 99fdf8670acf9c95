"""The seed study's Figure 1: diagrams for b = 0.2 and 0.6, figures, and the claims table.

``run_figure1(b_values, out_dir, resolution=1801)`` computes (resumably) the multi-initial-
condition diagram over ``Omega in [0.2, 2.0]`` for every ``b`` with the seed preset (phi = pi),
saves the figures (PNG + PDF + SVG), the census, hysteresis and event tables (CSV), and a table
of the events read off the diagrams next to the seed's claimed values (CSV + Markdown).

The seed's numbers are *claims to test*: nothing here is tuned towards them; every measured value
is read off the computed diagram by the rules of ``geardyn.diagram.events``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..models.gear import GearModel
from ..plots.diagram import plot_diagram, save_figure
from ..storage import atomic_path, atomic_write_text, write_zarr
from .census import _intervals, census_table, hysteresis_intervals
from .events import chaos_intervals, segments, sweep_events
from .sweep import bifurcation_diagram

OMEGA_RANGE = (0.2, 2.0)


@dataclass(frozen=True)
class Claim:
    b: float
    claim: str
    seed: str  # the seed's value as stated
    seed_value: float  # its number (NaN when only qualitative)
    source: str


#: the seed's statements about Figure 1 (section 3.1) and the b = 0.6 continuation (3.2):
#: b | claim | the seed's value as stated | section (its number: ``seed_number``)
_SEED_TABLE = """
    0.2 | SN jump                                 | ~0.62         | 3.1
    0.2 | SN jump                                 | ~0.69         | 3.1
    0.2 | SN jump                                 | ~0.88         | 3.1
    0.2 | SN jump                                 | ~0.92         | 3.1
    0.2 | PD P-1 -> P-2                           | ~1.11         | 3.1
    0.2 | end of the P-2 window                   | ~1.59         | 3.1
    0.2 | chaos starts                            | ~1.59         | 3.1
    0.2 | chaos ends                              | ~1.65         | 3.1
    0.2 | P-4 window after the chaos              | present       | 3.1
    0.2 | further chaotic band starts             | not mentioned | -
    0.2 | further chaotic band ends               | not mentioned | -
    0.2 | P-1 from                                | > 1.94        | 3.1
    0.6 | PD P-1 -> P-2 (PD1)                     | ~1.106        | 3.2
    0.6 | P-2 window starts                       | ~1.11         | 3.1
    0.6 | P-2 window ends                         | ~1.32         | 3.1
    0.6 | P-2 / P-4 coexist from (interval B)     | ~1.058        | 3.2
    0.6 | P-2 / P-4 coexist until (interval B)    | ~1.308        | 3.2
    0.6 | chaos starts                            | ~1.32         | 3.1
    0.6 | chaos ends                              | ~1.82         | 3.1
    0.6 | P-4 window after the chaos              | present       | 3.1
    0.6 | three P-1 attractors from (interval A)  | ~0.567        | 3.2
    0.6 | three P-1 attractors until (interval A) | ~0.689        | 3.2
"""


def seed_number(seed: str) -> float:
    """The number in a seed statement (``"~0.62"``, ``"> 1.94"``), NaN for a qualitative one
    (``"present"``, ``"not mentioned"``)."""
    m = re.search(r"[0-9]+(?:\.[0-9]+)?", seed)
    return float(m.group()) if m else math.nan


SEED_CLAIMS = tuple(
    Claim(float(b), claim, seed, seed_number(seed), source)
    for b, claim, seed, source in (
        [cell.strip() for cell in line.split("|")] for line in _SEED_TABLE.strip().splitlines()))


#: periodic windows narrower than this are merged into the surrounding chaotic band
CHAOS_MERGE = 0.005


def _sweep_chaos(ds):
    """Chaotic bands of the union of the sweeps (a value counts when either sweep is
    chaotic), windows narrower than ``CHAOS_MERGE`` merged."""
    param = ds.attrs["param"]
    vals = ds[param].values
    mot = ds["motion"].values
    lle = ds["lle"].values
    sw = np.isin(ds["kind"].values, ("up", "down"))
    mask = np.any(mot[:, sw] == "chaotic", axis=1)
    merged = []
    for i, j in _intervals(vals, mask):
        if merged and vals[i] - vals[merged[-1][1]] <= CHAOS_MERGE + 1e-12:
            merged[-1] = (merged[-1][0], j)
        else:
            merged.append((i, j))
    rows = [{"lo": float(vals[i]), "hi": float(vals[j]),
             "max_lle": float(np.nanmax(np.where(mot[i:j + 1][:, sw] == "chaotic",
                                                 lle[i:j + 1][:, sw], np.nan)))}
            for i, j in merged]
    return pd.DataFrame(rows, columns=["lo", "hi", "max_lle"])


def _band(chaos, b, second=False):
    """The band a claim refers to: the first (b = 0.2; ``second``: the next one at least
    0.05 wide) or the widest (otherwise)."""
    if len(chaos) == 0:
        return None
    if b == 0.2:
        if not second:
            return chaos.iloc[0]
        rest = chaos.iloc[1:]
        rest = rest[(rest.hi - rest.lo) >= 0.05]
        return rest.iloc[0] if len(rest) else None
    if second:
        return None
    return chaos.iloc[int(np.argmax((chaos.hi - chaos.lo).values))]


def _fmt(v) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.4g}"


def _first_pd(ev):
    pd_ = ev[(ev.kind == "PD") & ev["from"].str.startswith("1-")]
    if len(pd_) == 0:
        return None, "no PD from a period-1 orbit on the up sweep"
    r = pd_.iloc[0]
    return 0.5 * (r["at"] + r["next"]), f"up sweep {r['from']} -> {r['to']} between " \
                                        f"{r['at']:.4g} and {r['next']:.4g}"


def _p2_window(ds):
    """The up sweep's period-2 segment born at the first PD: (start, end)."""
    for sg in segments(ds, "up"):
        if sg["state"] == "P-2":
            return sg["start"], sg["end"], sg["labels"]
    return None, None, []


def _coexist(ds, tab, want: set, lo=None, hi=None):
    """Values where attractors of every period in ``want`` coexist (census)."""
    param = ds.attrs["param"]
    vals = []
    for v, g in tab.groupby(param):
        if lo is not None and not (lo <= v <= hi):
            continue
        if want <= set(g["period"].tolist()):
            vals.append(v)
    return vals


def _three_p1(tab, param):
    vals = []
    for v, g in tab.groupby(param):
        if (g["period"] == 1).sum() >= 3:
            vals.append(v)
    return vals


def measure_claims(datasets: dict, claims=SEED_CLAIMS):
    """The claims table: for each claim the value read off the diagram of its ``b``.

    ``datasets`` maps b -> Dataset.  Columns: ``b, claim, source, seed, measured, delta,
    how``."""
    rows = []
    cache = {}
    for c in claims:
        ds = datasets.get(c.b)
        if ds is None:
            continue
        if c.b not in cache:
            ev = pd.concat([sweep_events(ds, "up"), sweep_events(ds, "down")],
                           ignore_index=True)
            cache[c.b] = (ev, census_table(ds), _sweep_chaos(ds),
                          chaos_intervals(ds, "any", merge_gap=CHAOS_MERGE))
        ev, tab, chaos, chaos_any = cache[c.b]
        param = ds.attrs["param"]
        measured, how = None, ""
        if c.claim == "SN jump":
            j = ev[ev.kind == "jump"].copy()
            j = j[(j["at"] > 0.4) & (j["at"] < 1.05)]
            if len(j):
                mid = 0.5 * (j["at"] + j["next"])
                k = int(np.argmin(np.abs(mid.values - c.seed_value)))
                r = j.iloc[k]
                measured = float(r["at"])
                how = (f"nearest jump: {r['sweep']} sweep {r['from']} -> {r['to']} leaving the "
                       f"branch after {r['at']:.4g}")
            else:
                how = "no jump in 0.4 < Omega < 1.05"
        elif c.claim.startswith("PD P-1"):
            measured, how = _first_pd(ev[ev.sweep == "up"])
        elif c.claim in ("end of the P-2 window", "P-2 window starts", "P-2 window ends"):
            s, e, labels = _p2_window(ds)
            measured = s if c.claim == "P-2 window starts" else e
            how = f"up-sweep period-2 segment {_fmt(s)}-{_fmt(e)} ({', '.join(labels)})"
        elif c.claim in ("chaos starts", "chaos ends", "further chaotic band starts",
                         "further chaotic band ends"):
            further = c.claim.startswith("further")
            r = _band(chaos, c.b, second=further)
            if r is not None:
                measured = float(r.lo if c.claim.endswith("starts") else r.hi)
                what = "next" if further else ("first" if c.b == 0.2 else "widest")
                inside = chaos_any[(chaos_any.hi >= r.lo) & (chaos_any.lo <= r.hi)]
                how = (f"{what} chaotic band of the sweeps (windows < {CHAOS_MERGE:g} merged) "
                       f"{r.lo:.4g}-{r.hi:.4g}, max lle {r.max_lle:.3g}; including grid runs "
                       f"{inside.lo.min():.4g}-{inside.hi.max():.4g}")
            else:
                how = "no such chaotic band on the sweeps"
        elif c.claim == "P-4 window after the chaos":
            band = _band(chaos, c.b)
            if band is not None:
                found = []
                for sw in ("up", "down"):
                    for sg in segments(ds, sw):
                        lo, hi = sorted((sg["start"], sg["end"]))
                        if sg["state"] == "P-4" and hi >= band.hi - 0.02:
                            found.append((lo, hi, sw, sg["labels"]))
                if found:
                    found.sort()
                    lo, hi, sw, labels = found[0]
                    measured = lo
                    how = (f"first P-4 segment at the end of the band: {sw} sweep "
                           f"{lo:.4g}-{hi:.4g} ({', '.join(labels)}); "
                           f"{len(found)} P-4 segment(s) in all")
                else:
                    how = "no P-4 segment on either sweep at the end of the band"
        elif c.claim == "P-1 from":
            segs = segments(ds, "up")
            last = segs[-1]
            if last["state"] == "P-1":
                measured = last["start"]
                how = f"last up-sweep segment {last['state']} ({', '.join(last['labels'])})"
            else:
                how = f"last up-sweep segment is {last['state']}"
        elif c.claim.startswith("P-2 / P-4 coexist"):
            vals = _coexist(ds, tab, {2, 4}, 0.9, 1.5)
            if vals:
                measured = float(min(vals) if "from" in c.claim else max(vals))
                how = (f"census has period-2 and period-4 attractors at {len(vals)} values in "
                       f"{min(vals):.4g}-{max(vals):.4g}")
            else:
                how = "no value with coexisting period-2 and period-4 attractors"
        elif c.claim.startswith("three P-1"):
            vals = _three_p1(tab, param)
            if vals:
                measured = float(min(vals) if "from" in c.claim else max(vals))
                how = (f"census has >= 3 period-1 attractors at {len(vals)} values in "
                       f"{min(vals):.4g}-{max(vals):.4g}")
            else:
                how = "never three coexisting period-1 attractors"
        delta = round(measured - c.seed_value, 6) if (measured is not None
                                              and math.isfinite(c.seed_value)) else None
        rows.append({"b": c.b, "claim": c.claim, "source": f"seed {c.source}", "seed": c.seed,
                     "measured": measured, "delta": delta, "how": how})
    return pd.DataFrame(rows, columns=["b", "claim", "source", "seed", "measured", "delta",
                                       "how"])


def claims_markdown(table) -> str:
    lines = ["| b | claim | seed | measured | delta | how it was read off |",
             "|---|---|---|---|---|---|"]
    for r in table.itertuples():
        lines.append(f"| {r.b:g} | {r.claim} | {r.seed} | {_fmt(r.measured)} | "
                     f"{_fmt(r.delta)} | {r.how} |")
    return "\n".join(lines) + "\n"


def figure1_settings(**overrides) -> dict:
    """The settings of the seed's Figure 1 (overridable): 25 grid ICs, both sweeps, 500
    transient and 128 recorded periods, exponents over 1000 periods along the sweeps."""
    s = {"grid": (5, 5), "sweeps": ("up", "down"), "transient": 500, "record": 128,
         "lle_periods": 1000, "chunk": 64}
    s.update(overrides)
    return s


def run_figure1(b_values=(0.2, 0.6), out_dir="results/figure1", resolution: int = 1801, *,
                omega_range=OMEGA_RANGE, formats=("png", "pdf", "svg"), resume: bool = True,
                progress=True, model: GearModel | None = None, save_datasets: bool = True,
                **settings):
    """Compute and save Figure 1 for every b (see the module docstring).

    Returns a dict with ``datasets`` (b -> Dataset), ``figures`` (b -> paths), ``events``
    (DataFrame of all sweep events), ``claims`` (the claims table) and ``files``.  With
    ``save_datasets`` each assembled Dataset is also written to ``diagram_b<b>.zarr``
    (atomically; read it back with ``xarray.open_zarr``).
    ``settings`` override ``figure1_settings`` (e.g. ``grid=(3, 3)`` for a quick look).
    With ``resume`` the diagrams live in resumable stores under ``out_dir/store``.
    """
    if isinstance(resolution, bool) or not isinstance(resolution, int) or resolution < 2:
        raise ValueError(f"resolution must be an integer >= 2, got {resolution!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = GearModel.seed_study() if model is None else model
    values = np.linspace(omega_range[0], omega_range[1], resolution)
    kw = figure1_settings(**settings)
    datasets, figures, events, files = {}, {}, [], []
    for b in b_values:
        m = base.replace(b=float(b))
        store = out / "store" / f"b{b:g}_n{resolution}.zarr" if resume else None
        ds = bifurcation_diagram(m, "Omega", values, store=store, progress=progress, **kw)
        datasets[float(b)] = ds
        if save_datasets:
            write_zarr(ds, out / f"diagram_b{b:g}.zarr")
            files.append(out / f"diagram_b{b:g}.zarr")
        stem = out / f"figure1_b{b:g}"
        fig = plot_diagram(ds, title=f"b = {b:g}")
        figures[float(b)] = save_figure(fig, stem, formats=formats)
        files += figures[float(b)]
        tab = census_table(ds)
        with atomic_path(out / f"census_b{b:g}.csv") as tmp:
            tab.to_csv(tmp, index=False)
        with atomic_path(out / f"hysteresis_b{b:g}.csv") as tmp:
            hysteresis_intervals(ds).to_csv(tmp, index=False)
        files += [out / f"census_b{b:g}.csv", out / f"hysteresis_b{b:g}.csv"]
        for sw in ds.attrs["sweeps"]:
            ev = sweep_events(ds, sw)
            ev.insert(0, "b", float(b))
            events.append(ev)
    events = pd.concat(events, ignore_index=True) if events else pd.DataFrame()
    claims = measure_claims(datasets)
    with atomic_path(out / "events.csv") as tmp:
        events.to_csv(tmp, index=False)
    with atomic_path(out / "claims.csv") as tmp:
        claims.to_csv(tmp, index=False)
    atomic_write_text(out / "claims.md", claims_markdown(claims))
    files += [out / "events.csv", out / "claims.csv", out / "claims.md"]
    return {"datasets": datasets, "figures": figures, "events": events, "claims": claims,
            "files": files}

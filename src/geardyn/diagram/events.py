"""Reading bifurcation events off a diagram: jumps, period doublings, chaos intervals, windows.

All functions take the Dataset of ``bifurcation_diagram`` (parameter swept over increasing
values).  Events are read along one sweep in its own direction (``up``: increasing, ``down``:
decreasing values):

* the sweep is cut into *segments* of constant state (period n, ``chaotic`` or
  ``unresolved``); unresolved stretches of at most ``max_gap`` values between two
  periodic segments (slow convergence next to a bifurcation, where a multiplier is close to the
  unit circle) are attributed to the transition;
* between consecutive values the Hausdorff distance ``d`` of the Poincare point sets is compared
  with the local scale (median of the neighbouring ``d``): ``d > max(jump_tol, jump_factor *
  median)`` is a *jump* (the sweep's attractor disappeared, e.g. at a saddle-node or a crisis,
  and the state fell onto another attractor);
* transitions: ``n -> 2n`` without a jump is a period doubling (``PD``), ``2n -> n`` an inverse
  one (``inverse PD``), periodic -> chaotic ``chaos onset``, chaotic -> periodic ``window``,
  equal period with other impact counts and no jump ``grazing`` (impact count change), anything
  else ``period change``.

Each event has ``at`` (the last value of the old state, in sweep order), ``next`` (the first
value of the new state), ``kind``, ``from`` and ``to`` labels.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .census import _intervals

JUMP_TOL = 0.15
JUMP_FACTOR = 8.0


def _sweep_run(ds, sweep: str) -> int:
    runs = np.flatnonzero(ds["kind"].values == sweep)
    if runs.size == 0:
        raise ValueError(f"the diagram has no {sweep!r} sweep (kinds: "
                         f"{sorted(set(ds['kind'].values.tolist()))})")
    return int(runs[0])


def _hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    a = a[np.all(np.isfinite(a), axis=1)]
    b = b[np.all(np.isfinite(b), axis=1)]
    if len(a) == 0 or len(b) == 0:
        return np.inf
    d = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2))
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def _state(motion: str, period: int) -> str:
    if motion == "periodic":
        return f"P-{period}"
    return motion


def sweep_states(ds, sweep: str = "up"):
    """The sweep in its own order: ``(values, states, labels, point sets)``."""
    r = _sweep_run(ds, sweep)
    param = ds.attrs["param"]
    vals = ds[param].values
    order = np.arange(len(vals)) if sweep == "up" else np.arange(len(vals))[::-1]
    mot = ds["motion"].values[order, r]
    per = ds["period"].values[order, r]
    lab = ds["label"].values[order, r]
    y1 = ds["y1"].values[order, r]
    y2 = ds["y2"].values[order, r]
    sets = []
    for i in range(len(order)):
        pts = np.column_stack((y1[i], y2[i]))
        if per[i] > 0:
            pts = pts[-int(per[i]):]
        sets.append(pts)
    states = np.array([_state(m, int(n)) for m, n in zip(mot, per, strict=True)], dtype=object)
    return vals[order], states, lab, sets


def _collapse(pts: np.ndarray, n: int) -> np.ndarray:
    """Midpoints of ``x_j`` and ``x_{j+n}`` of a 2n-cycle: where a period doubling of an
    n-cycle puts the cycle it came from."""
    return 0.5 * (pts[:n] + pts[n:2 * n])


def _set_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Hausdorff distance; a 2n-cycle against an n-cycle is first collapsed (``_collapse``) so
    that the continuous splitting at a period doubling is not mistaken for a jump."""
    na, nb = len(a), len(b)
    if na == 2 * nb and nb < 64:
        a = _collapse(a, nb)
    elif nb == 2 * na and na < 64:
        b = _collapse(b, na)
    return _hausdorff(a, b)


def jumps_mask(sets, jump_tol: float = JUMP_TOL, jump_factor: float = JUMP_FACTOR):
    """(n-1,) bool: a jump between consecutive values of a sweep; and the distances."""
    d = np.array([_set_distance(sets[i], sets[i + 1]) for i in range(len(sets) - 1)])
    jump = np.zeros(len(d), dtype=bool)
    for i in range(len(d)):
        nb = np.concatenate((d[max(0, i - 5):i], d[i + 1:i + 6]))
        nb = nb[np.isfinite(nb)]
        scale = np.median(nb) if nb.size else 0.0
        jump[i] = np.isfinite(d[i]) and d[i] > max(jump_tol, jump_factor * scale)
    return jump, d


def segments(ds, sweep: str = "up", max_gap: int = 3):
    """Maximal stretches of constant state along a sweep (in sweep order).

    Returns a list of dicts ``state, labels, first, last, start, end`` (values at the first and
    last index) with short unresolved gaps between periodic segments removed."""
    vals, states, labs, _ = sweep_states(ds, sweep)
    segs = []
    i = 0
    n = len(vals)
    while i < n:
        j = i
        while j + 1 < n and states[j + 1] == states[i]:
            j += 1
        segs.append({"state": states[i], "labels": list(dict.fromkeys(labs[i:j + 1])),
                     "first": i, "last": j, "start": float(vals[i]), "end": float(vals[j])})
        i = j + 1
    # drop short unresolved gaps between two non-gap segments
    out = []
    for k, sg in enumerate(segs):
        short_qp = (sg["state"] == "unresolved" and sg["last"] - sg["first"] + 1 <= max_gap
                    and 0 < k < len(segs) - 1)
        if not short_qp:
            if out and out[-1]["state"] == sg["state"]:
                out[-1].update(last=sg["last"], end=sg["end"],
                               labels=list(dict.fromkeys(out[-1]["labels"] + sg["labels"])))
            else:
                out.append(dict(sg))
    return out


def sweep_events(ds, sweep: str = "up", *, max_gap: int = 3, jump_tol: float = JUMP_TOL,
                 jump_factor: float = JUMP_FACTOR):
    """Events along one sweep (see the module docstring); a pandas DataFrame."""
    vals, states, labs, sets = sweep_states(ds, sweep)
    jump, dist = jumps_mask(sets, jump_tol, jump_factor)
    rows = []
    segs = segments(ds, sweep, max_gap)
    # transitions between segments
    for a, b in zip(segs[:-1], segs[1:], strict=True):
        i, j = a["last"], b["first"]
        jumped = bool(np.any(jump[i:j]))
        sa, sb = a["state"], b["state"]
        kind = "period change"
        if sa.startswith("P-") and sb.startswith("P-"):
            na, nb = int(sa[2:]), int(sb[2:])
            if jumped:
                kind = "jump"
            elif nb == 2 * na:
                kind = "PD"
            elif na == 2 * nb:
                kind = "inverse PD"
        elif sb == "chaotic" and sa.startswith("P-"):
            kind = "chaos onset"
        elif sa == "chaotic" and sb.startswith("P-"):
            kind = "window"
        rows.append({"sweep": sweep, "kind": kind, "at": float(vals[i]), "next": float(vals[j]),
                     "from": labs[i], "to": labs[j], "jump": jumped,
                     "distance": float(np.nanmax(dist[i:j])) if j > i else 0.0})
    # jumps and impact changes inside segments of one period
    for sg in segs:
        for i in range(sg["first"], sg["last"]):
            if not sg["state"].startswith("P-"):
                continue
            if jump[i]:
                rows.append({"sweep": sweep, "kind": "jump", "at": float(vals[i]),
                             "next": float(vals[i + 1]), "from": labs[i], "to": labs[i + 1],
                             "jump": True, "distance": float(dist[i])})
            elif labs[i] != labs[i + 1]:
                rows.append({"sweep": sweep, "kind": "grazing", "at": float(vals[i]),
                             "next": float(vals[i + 1]), "from": labs[i], "to": labs[i + 1],
                             "jump": False, "distance": float(dist[i])})
    cols = ["sweep", "kind", "at", "next", "from", "to", "jump", "distance"]
    df = pd.DataFrame(rows, columns=cols)
    asc = sweep == "up"
    return df.sort_values("at", ascending=asc, kind="stable").reset_index(drop=True)


def chaos_intervals(ds, which: str = "any", merge_gap: float = 0.0):
    """Parameter intervals of chaotic motion.

    ``which``: ``"any"`` (some run is chaotic), ``"up"`` / ``"down"`` (that sweep), ``"all"``
    (every non-divergent run).  Intervals closer than ``merge_gap`` are merged (periodic windows
    inside a chaotic band).  Returns a DataFrame ``lo, hi, n_values, max_lle``."""
    param = ds.attrs["param"]
    vals = ds[param].values
    mot = ds["motion"].values
    lle = ds["lle"].values
    if which == "any":
        mask = np.any(mot == "chaotic", axis=1)
    elif which == "all":
        ok = mot != "divergent"
        mask = np.all((mot == "chaotic") | ~ok, axis=1) & np.any(ok, axis=1)
    elif which in ("up", "down"):
        mask = mot[:, _sweep_run(ds, which)] == "chaotic"
    else:
        raise ValueError(f"which must be 'any', 'all', 'up' or 'down', got {which!r}")
    ivs = _intervals(vals, mask)
    merged = []
    for i, j in ivs:
        if merged and vals[i] - vals[merged[-1][1]] <= merge_gap + 1e-12:
            merged[-1] = (merged[-1][0], j)
        else:
            merged.append((i, j))
    rows = [{"lo": float(vals[i]), "hi": float(vals[j]), "n_values": int(mask[i:j + 1].sum()),
             "max_lle": float(np.nanmax(np.where(mot[i:j + 1] == "chaotic", lle[i:j + 1],
                                                 np.nan)))}
            for i, j in merged]
    return pd.DataFrame(rows, columns=["lo", "hi", "n_values", "max_lle"])


def period_intervals(ds, period: int, which: str = "up"):
    """Intervals where the ``which`` sweep (or ``"any"`` run) is periodic with ``period``."""
    param = ds.attrs["param"]
    vals = ds[param].values
    per = ds["period"].values
    if which == "any":
        mask = np.any(per == period, axis=1)
    else:
        mask = per[:, _sweep_run(ds, which)] == period
    rows = [{"lo": float(vals[i]), "hi": float(vals[j]), "n_values": j - i + 1}
            for i, j in _intervals(vals, mask)]
    return pd.DataFrame(rows, columns=["lo", "hi", "n_values"])

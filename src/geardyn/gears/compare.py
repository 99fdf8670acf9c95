"""The seed's one-harmonic model next to the model built from the geometry, in rpm.

``compare_with_seed(pair, op, rpm)`` runs the same multi-initial-condition bifurcation diagram
(``geardyn.bifurcation_diagram`` over ``Omega``, run-up and run-down sweeps) for

* the seed's ``GearModel`` (``op.to_model``: ``chi`` the first harmonic of ``L(s)`` without
  phase, ``We`` from ``op.te_amplitude_um`` with ``Conventions.phi``), and
* ``geometric_model`` (``order`` harmonics of the loaded stiffness and of the kinematic TE from
  the thin-slice model with the given modifications and deviations),

each on its own ``Scaling`` (the same ``b`` and speeds in rpm; the geometric model's ``Km`` is the
loaded contact's, ``geardyn.gears.te.geometric_scaling``, so its ``Wm`` and ``Omega(rpm)``
differ from the seed's), and reports for each the events of
both sweeps (jumps, period changes, grazing; ``geardyn.diagram.events.sweep_events``), the
chaotic intervals and the hysteresis intervals (run-up and run-down on different attractors),
all in rpm, and the shift of each seed event to its geometric counterpart: the events of one
sweep and kind are paired one-to-one (``match_events``: only events at most ``max_shift_rpm``
apart, default 1000 rpm; among those as many pairs as possible, same labels first, then the
assignment of least total rpm distance), seed events left over have no counterpart and
geometric events left over are listed as ``unmatched_geometric``: events farther apart than
``max_shift_rpm`` are reported as existing in one model only.  Both diagrams are also reduced
to danger zones as a one-backlash design map would
(``geardyn.gears.design.line_danger_zones``: chaos, coexisting attractors, back-side impacts,
divergence), and the zones are paired one-to-one (``match_zones``) with the shift of their
ends in rpm.  The geometric model runs the seed's grid initial conditions (the same box in
``y = x / bc``) and starts its sweeps at its static deflection, as the seed's engine does
(``geardyn.gears.design.generic_row_diagram``).  ``plot_comparison`` draws the two
diagrams side by side against rpm.

The geometric model runs through the generic piecewise-linear kernels (one field per
harmonic), about two orders of magnitude slower than the seed's hand-unrolled fast path: keep
the grids small.
"""

from __future__ import annotations

import warnings

import numpy as np

from .._checks import as_positive
from .te import geometric_model, model_scaling

__all__ = ["DEFAULT_MAX_SHIFT_RPM", "compare_with_seed", "match_events", "match_zones",
           "plot_comparison"]

#: the largest rpm distance at which a seed event and a geometric event of the same sweep and
#: kind still count as one event that moved (``match_events``).  1000 rpm: under half the width
#: of the seed model's primary coexistence zone of the Table 2 pair (5300-7600 rpm): an end that
#: moved farther has left the zone it bounded.  It is about 10 % of the speeds of the events
#: (6000-12000 rpm), the resonance shift of a 20 % change of mean mesh stiffness (natural
#: frequency ~ sqrt(k)), and 2.5 steps of the quick study's 400 rpm grid, so the speed grid's
#: quantisation (an event's position is a midpoint between two speeds, +- step / 2) does not
#: split a real pair; on grids coarser than about 400 rpm pass a larger cap.  The geometric
#: model on the loaded contact of Table 2 at 17 N m (0.32 of ISO's stiffness) resonates
#: 1000-3000 rpm below the seed's model (docs/gears.md): most of its events are then reported
#: as existing in one model only, which they are.
DEFAULT_MAX_SHIFT_RPM = 1000.0

DEFAULT_DIAGRAM = {"grid": (2, 2), "transient": 200, "record": 32, "lle_periods": 100,
                   "max_period": 16}


def _summary(ds, sc):
    from ..diagram.events import chaos_intervals, sweep_events

    def rpm(v):
        return float(sc.rpm_of_omega(v))

    if "y2" not in ds and "poincare" in ds:  # a generic model's diagram: state as a dimension
        ds = ds.assign(y2=ds["poincare"].sel(state="y2", drop=True))

    events = []
    for sweep in ("up", "down"):
        ev = sweep_events(ds, sweep)
        for r in ev.to_dict("records"):
            events.append({"sweep": sweep, "kind": str(r["kind"]),
                           "rpm": rpm(0.5 * (r["at"] + r["next"])), "from": str(r["from"]),
                           "to": str(r["to"]), "jump": bool(r["jump"])})
    chaos = [{"lo_rpm": rpm(r.lo), "hi_rpm": rpm(r.hi)}
             for r in chaos_intervals(ds, "any", merge_gap=0.005).itertuples()]
    hyst = [{"lo_rpm": rpm(lo), "hi_rpm": rpm(hi)} for lo, hi in _hysteresis(ds)]
    return {"events": events, "chaos": chaos, "hysteresis": hyst}


def _hysteresis(ds, tol: float = 1e-4):
    """Intervals where run-up and run-down end on different attractors: other labels, or
    Poincare point sets (sorted ``y1``) further apart than ``tol (1 + |y1|)``."""
    kinds = list(ds["kind"].values)
    if "up" not in kinds or "down" not in kinds:
        return []
    iu, idn = kinds.index("up"), kinds.index("down")
    lab = ds["label"].values
    y1 = ds["y1"].values
    vals = ds[ds.attrs["param"]].values
    diff = np.zeros(vals.size, dtype=bool)
    for i in range(vals.size):
        a, b = np.sort(y1[i, iu]), np.sort(y1[i, idn])
        ok = np.isfinite(a).all() and np.isfinite(b).all()
        far = ok and np.max(np.abs(a - b)) > tol * (1.0 + np.max(np.abs(a)))
        diff[i] = lab[i, iu] != lab[i, idn] or bool(far)
    out, i = [], 0
    while i < vals.size:
        if diff[i]:
            j = i
            while j + 1 < vals.size and diff[j + 1]:
                j += 1
            out.append((float(vals[i]), float(vals[j])))
            i = j + 1
        else:
            i += 1
    return out


def match_events(seed_events, geo_events, *, max_shift_rpm: float = DEFAULT_MAX_SHIFT_RPM):
    """Pair the seed's events one-to-one with the geometric model's events of the same sweep
    and kind no more than ``max_shift_rpm`` apart (``|geometric rpm - seed rpm| <=
    max_shift_rpm``; default ``DEFAULT_MAX_SHIFT_RPM``, 1000 rpm, reasons there).

    Within each (sweep, kind) group one assignment (``scipy.optimize.linear_sum_assignment``)
    over the admissible pairs only: it forms as many pairs as it can, then pairs as many
    events with the same labels (``from`` -> ``to``) as it can, then minimises the total rpm
    distance; no geometric event is used twice.  Pairs farther apart are never formed (they
    cost more than any assignment of admissible pairs and are dropped): such a seed event and
    such a geometric event each exist in one model only, not one event that moved.

    Returns ``(shifts, unmatched)``: ``shifts`` one row per seed event (in the given order) with
    ``geometric_rpm``, ``shift_rpm``, ``geometric_from`` and ``geometric_to`` (``None`` where the
    event has no counterpart: no geometric event of its sweep and kind within
    ``max_shift_rpm`` was left for it), ``unmatched`` the geometric events assigned to no seed
    event (in the given order).  ``max_shift_rpm`` must be a finite number > 0 (``TypeError``
    / ``ValueError`` otherwise)."""
    from scipy.optimize import linear_sum_assignment

    cap = as_positive(max_shift_rpm, "max_shift_rpm")
    match: dict[int, int] = {}
    groups = sorted({(e["sweep"], e["kind"]) for e in seed_events})
    for key in groups:
        si = [i for i, e in enumerate(seed_events) if (e["sweep"], e["kind"]) == key]
        gi = [j for j, g in enumerate(geo_events) if (g["sweep"], g["kind"]) == key]
        if not gi:
            continue
        dist = np.array([[abs(geo_events[j]["rpm"] - seed_events[i]["rpm"]) for j in gi]
                         for i in si], dtype=float)
        other = np.array([[(geo_events[j].get("from"), geo_events[j].get("to"))
                           != (seed_events[i].get("from"), seed_events[i].get("to"))
                           for j in gi] for i in si], dtype=bool)
        ok = dist <= cap
        if not ok.any():
            continue
        # lexicographic costs sized to the group: one more pair outweighs any labels and
        # distances, one more same-label pair outweighs any total distance
        n = min(len(si), len(gi))
        d_max = float(dist[ok].max())
        label_penalty = n * d_max + 1.0
        inadmissible = n * (label_penalty + d_max) + 1.0
        cost = np.where(ok, dist + label_penalty * other, inadmissible)
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols, strict=True):
            if ok[r, c]:
                match[si[r]] = gi[c]
    shifts = []
    for i, e in enumerate(seed_events):
        if i in match:
            g = geo_events[match[i]]
            shifts.append({**e, "geometric_rpm": g["rpm"], "shift_rpm": g["rpm"] - e["rpm"],
                           "geometric_from": g.get("from"), "geometric_to": g.get("to")})
        else:
            shifts.append({**e, "geometric_rpm": None, "shift_rpm": None,
                           "geometric_from": None, "geometric_to": None})
    used = set(match.values())
    return shifts, [g for j, g in enumerate(geo_events) if j not in used]


def match_zones(seed_zones, geo_zones):
    """Pair the seed's danger zones one-to-one with the geometric model's: the assignment of
    least total ``|d rpm_lo| + |d rpm_hi|`` among the pairs whose bands overlap; zones left over
    have no counterpart.  One row per zone of either model, in rpm order: ``seed`` /
    ``geometric`` (``(rpm_lo, rpm_hi, reasons)`` or None), ``lo_shift_rpm`` / ``hi_shift_rpm``
    (geometric minus seed, None without a counterpart)."""
    from scipy.optimize import linear_sum_assignment

    big = 1e12
    pairs: list[tuple[int, int]] = []
    if seed_zones and geo_zones:
        cost = np.full((len(seed_zones), len(geo_zones)), big)
        for i, a in enumerate(seed_zones):
            for j, g in enumerate(geo_zones):
                if a.band_lo < g.band_hi and g.band_lo < a.band_hi:
                    cost[i, j] = abs(g.rpm_lo - a.rpm_lo) + abs(g.rpm_hi - a.rpm_hi)
        rows, cols = linear_sum_assignment(cost)
        pairs = [(int(r), int(c)) for r, c in zip(rows, cols, strict=True)
                 if cost[r, c] < big]

    def z(v):
        return None if v is None else (v.rpm_lo, v.rpm_hi, tuple(v.reasons))

    out = []
    for i, j in pairs:
        a, g = seed_zones[i], geo_zones[j]
        out.append({"seed": z(a), "geometric": z(g), "lo_shift_rpm": g.rpm_lo - a.rpm_lo,
                    "hi_shift_rpm": g.rpm_hi - a.rpm_hi})
    done_s, done_g = {i for i, _ in pairs}, {j for _, j in pairs}
    out += [{"seed": z(a), "geometric": None, "lo_shift_rpm": None, "hi_shift_rpm": None}
            for i, a in enumerate(seed_zones) if i not in done_s]
    out += [{"seed": None, "geometric": z(g), "lo_shift_rpm": None, "hi_shift_rpm": None}
            for j, g in enumerate(geo_zones) if j not in done_g]
    out.sort(key=lambda r: (r["seed"] or r["geometric"])[0])
    return out


def compare_with_seed(pair, op, rpm, *, order: int = 5, modifications=None, deviations=None,
                      conventions=None, diagram: dict | None = None,
                      n_roll: int = 128, n_slices: int = 40,
                      max_shift_rpm: float = DEFAULT_MAX_SHIFT_RPM) -> dict:
    """Both models' diagrams over the pinion speeds ``rpm`` (increasing) and their events in
    rpm (module docstring); events are paired only when at most ``max_shift_rpm`` apart
    (``match_events``; choose it at least two or three speed steps).  Returns ``{"seed":
    summary, "geometric": summary, "shifts": [...], "unmatched_geometric": [...],
    "max_shift_rpm": float, "danger_zones": {...}, "zone_shifts": [...], "models": {"seed":
    GearModel, "geometric": MultiHarmonicGear}, "datasets": {...}, "rpm": array}``."""
    from ..diagram.settings import make_settings
    from ..diagram.sweep import bifurcation_diagram
    from .design import generic_row_diagram, line_danger_zones

    max_shift_rpm = as_positive(max_shift_rpm, "max_shift_rpm")
    rpm = np.asarray(rpm, dtype=float)
    if rpm.ndim != 1 or rpm.size < 2 or np.any(np.diff(rpm) <= 0):
        raise ValueError(f"rpm must be at least two strictly increasing speeds, got {rpm!r}")
    seed = op.to_model(pair, conventions, rpm=float(rpm[0]))
    geo = geometric_model(pair, op, rpm=float(rpm[0]), order=order,
                          modifications=modifications, deviations=deviations,
                          conventions=conventions, n_roll=n_roll, n_slices=n_slices)
    scalings = {"seed": op.scaling(pair, conventions),
                "geometric": model_scaling(pair, op, geo, conventions)}
    settings = {**DEFAULT_DIAGRAM, **(diagram or {})}
    datasets, summaries, zones = {}, {}, {}
    for name in ("seed", "geometric"):
        sc = scalings[name]
        omega = np.asarray(sc.omega_of_rpm(rpm), dtype=float)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if name == "seed":
                ds = bifurcation_diagram(seed, "Omega", omega, **settings)
            else:  # the seed's grid initial conditions and run lengths, its own static start
                rs = make_settings(seed.replace(Wm=geo.Wm), "Omega", omega, **settings)
                ds = generic_row_diagram(geo, rs)
        datasets[name] = ds
        summaries[name] = _summary(ds, sc)
        zones[name] = line_danger_zones(ds, rpm)
    shifts, unmatched = match_events(summaries["seed"]["events"],
                                     summaries["geometric"]["events"],
                                     max_shift_rpm=max_shift_rpm)
    return {"seed": summaries["seed"], "geometric": summaries["geometric"],
            "shifts": shifts, "unmatched_geometric": unmatched,
            "max_shift_rpm": max_shift_rpm, "danger_zones": zones,
            "zone_shifts": match_zones(zones["seed"], zones["geometric"]),
            "models": {"seed": seed, "geometric": geo}, "scalings": scalings,
            "datasets": datasets, "rpm": rpm}


def plot_comparison(result: dict, *, path=None):
    """The seed's and the geometric model's diagrams (Poincare ``y1`` of all runs) side by side
    against rpm, each with its danger zones shaded (bands to the neighbouring clean speeds) and
    its jumps dashed.  Returns the figure; saves it to ``path`` when given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rpm = result["rpm"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, name in zip(axes, ("seed", "geometric"), strict=True):
        ds = result["datasets"][name]
        pts = np.asarray(ds["y1"].values)  # (values, runs, record)
        x = np.broadcast_to(rpm[:, None, None], pts.shape)
        ax.plot(x.ravel(), pts.ravel(), ",", color="k", alpha=0.6)
        for z in result.get("danger_zones", {}).get(name, ()):
            ax.axvspan(z.band_lo, z.band_hi, color="#c0282d", alpha=0.12, lw=0)
        for e in result[name]["events"]:
            if e["jump"]:
                ax.axvline(e["rpm"], color="C3" if e["sweep"] == "up" else "C0", lw=0.6,
                           ls="--")
        ax.set_xlabel("pinion speed [rpm]")
        ax.set_title("seed one-harmonic model" if name == "seed"
                     else "stiffness and TE from the geometry")
    axes[0].set_ylabel("Poincare y1")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig

"""The study part ``frf``: a frequency-response curve by harmonic balance, checked against exact
shooting (``geardyn.hb``, docs/harmonic-balance.md).

The part continues the harmonic-balance branch of its model in ``param`` over ``range``
(``geardyn.hb.frc``: Fourier coefficients of ``harmonics`` harmonics of ``Omega / period``,
Hill stability, folds, period doublings and Neimark-Sacker points), stores it as an xarray
dataset of the amplitudes of its ``observables`` (``geardyn.hb.frc_dataset``), and checks it
against exact shooting (``geardyn.hb.check``: the exact periodic orbit started from the HB
state, its multipliers, the largest state difference over the period) at every crossing of the
branch with the values ``check_at`` (or at ``checks`` points evenly spaced along it).  A check
*agrees* when

    max_tau |x_HB(tau) - x(tau)|_inf <= tolerance * peak,   peak = max over the branch of
                                                             max_tau |x_obs(tau)|,

and HB and exact stability agree (a stability difference within ``NEAR_BIFURCATION`` in the
parameter of a special point, or with an exact multiplier within ``NEAR_BIFURCATION`` of the
unit circle, is not held against it: Hill's and the exact multipliers cross the circle at
slightly different values).  Optionally the exact shooting branch of the same range
(``geardyn.continuation`` from the HB state at the first value; its folds are paired with the
HB folds, ``FOLD_TOLERANCE``) and brute-force up / down sweeps (``geardyn.hb.sweep``) are
computed and overlaid in the figure.

Pieces (resumable, ``geardyn.study.pieces``): the HB branch, each check, the exact branch, the
sweeps.  The figure is drawn from the stored datasets, so a resumed part draws the same one.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..continuation import continuation  # noqa: E402
from ..hb import check, frc, frc_dataset, observable, solve, sweep  # noqa: E402
from ..plots import save_figure  # noqa: E402
from ..storage import load_dataset, write_zarr  # noqa: E402
from .model_parts import _mults, _rel  # noqa: E402
from .pieces import part_pieces, stored_piece  # noqa: E402
from .resolve import build_model  # noqa: E402

#: a stability difference this close (in the parameter, or of |mu| to 1) to a bifurcation is
#: not a disagreement (the issue's "except within 1e-3 of a bifurcation")
NEAR_BIFURCATION = 1e-3
#: an HB fold and its exact counterpart agree when this close in the parameter
FOLD_TOLERANCE = 1e-3
MEASURES = ("max", "min", "rms")


def surface_coordinate(model) -> int | None:
    """The state index whose extrema an exact ``Branch`` stores as ``y1_max`` / ``y1_min``:
    the coordinate of the first switching surface when its normal is a coordinate axis."""
    surfaces = model.surfaces()
    if not surfaces:
        return None
    n = np.asarray(surfaces[0].normal, dtype=float)
    nz = np.flatnonzero(n)
    return int(nz[0]) if nz.size == 1 and n[nz[0]] == 1.0 else None


def check_points(param, z, values, count: int) -> list[dict]:
    """Where to check the branch: every crossing of the branch ``param`` with each of
    ``values`` (the coefficient guess interpolated linearly between the two points around it),
    or, without values, ``count`` points evenly spaced along the branch."""
    param = np.asarray(param, dtype=float)
    if not values:
        idx = np.unique(np.linspace(0, len(param) - 1, min(count, len(param))).astype(int))
        return [{"value": float(param[i]), "index": int(i), "z": z[i]} for i in idx]
    out = []
    for v in values:
        d = param - v
        for j in range(len(d) - 1):
            if d[j] == 0.0 or d[j] * d[j + 1] < 0.0:
                w = d[j] / (d[j] - d[j + 1])
                out.append({"value": float(v), "index": j, "z": (1 - w) * z[j] + w * z[j + 1]})
        if len(d) and d[-1] == 0.0:
            out.append({"value": float(v), "index": len(d) - 1, "z": z[-1]})
    return out


def _special(points) -> list[dict]:
    return [{"kind": sp.kind, "name": sp.name or sp.kind, "value": float(sp.value),
             "index": int(sp.index), "multipliers": _mults(sp.multipliers)} for sp in points]


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _hb_piece(s, model, work):
    """The HB branch (``frf.zarr``) and the coefficient guesses of the check points."""
    p, (lo, hi) = s["param"], s["range"]
    names = list(model.state_names)
    idx = [names.index(o) for o in s["observables"]]
    try:
        br = frc(model.replace(**{p: lo}), hi, param=p, H=s["harmonics"], period=s["period"],
                 max_error=s["max_error"], max_step=s["max_step"], max_points=s["max_points"])
    except ValueError as exc:  # no start solution: a reported status, no branch
        return {"status": f"start not converged: {exc}", "points": 0}, []
    ds = frc_dataset(br, observables=idx, measures=MEASURES, harmonics=(1,))
    ds["label"] = ds["label"].astype(str)
    ds.attrs.update({"observables": ",".join(s["observables"]), "param": p})
    write_zarr(ds, work / "frf.zarr")
    z = np.asarray(br.y0, dtype=float)
    checks = check_points(br.param, z, s["check_at"], s["checks"])
    i0 = idx[0]
    peak = float(max(np.max(np.abs(ds[f"x{i0}_max"].values)),
                     np.max(np.abs(ds[f"x{i0}_min"].values))))
    return {"status": "ok", "points": len(br), "end_reason": br.end_reason, "peak": peak,
            "start": [float(x) for x in ds["y0_state"].values[0]],
            "special_points": _special(br.special_points),
            "checks": [{"value": c["value"], "index": c["index"],
                        "z": [float(x) for x in c["z"]]} for c in checks]}, ["frf.zarr"]


def _check_piece(s, model, c, peak, specials):
    """One HB point against exact shooting, with its verdict."""
    m = model.replace(**{s["param"]: c["value"]})
    sol = solve(m, s["harmonics"], np.asarray(c["z"]), period=s["period"])
    row = {"value": c["value"], "index": c["index"], "hb_converged": bool(sol.converged)}
    if not sol.converged:
        return {**row, "verdict": "inconclusive", "note": f"HB not converged: {sol.message}"}, []
    res = check(sol)
    rel = res.state_error / peak if peak > 0 else math.inf
    exact_mu = np.abs(np.asarray(res.orbit.multipliers)) if res.converged else np.array([])
    near = any(abs(sp["value"] - c["value"]) <= NEAR_BIFURCATION for sp in specials) or \
        bool(np.any(np.abs(exact_mu - 1.0) <= NEAR_BIFURCATION))
    if not res.converged:
        verdict, note = "inconclusive", "shooting did not converge"
    elif rel > s["tolerance"]:
        verdict, note = "disagrees", f"state error {rel:.3g} of the peak > {s['tolerance']:g}"
    elif not res.stable_agrees and not near:
        verdict, note = "disagrees", "HB and exact stability differ"
    else:
        verdict = "agrees"
        note = "stability differs within 1e-3 of a bifurcation" if not res.stable_agrees else ""
    return {**row, "converged": bool(res.converged), "state_error": _finite(res.state_error),
            "y0_error": _finite(res.y0_error), "multiplier_error": _finite(res.multiplier_error),
            "relative_error": _finite(rel), "hb_stable": bool(sol.stable),
            "exact_stable": bool(res.orbit.stable) if res.converged else None,
            "stable_agrees": bool(res.stable_agrees), "near_bifurcation": near,
            "exact_label": str(getattr(res.orbit, "label", "")),
            "hb_multipliers": _mults(sol.multipliers),
            "exact_multipliers": _mults(res.orbit.multipliers) if res.converged else [],
            "hb_max": float(observable(sol.z, sol.H, sol.d,
                                       list(model.state_names).index(s["observables"][0]),
                                       "max")),
            "verdict": verdict, "note": note}, []


def _exact_piece(s, model, start, work):
    """The exact shooting branch of the same range (``exact_branch.zarr``)."""
    p, (lo, hi) = s["param"], s["range"]
    try:
        br = continuation(model.replace(**{p: lo}), p, list(start), hi,
                          max_points=s["max_points"])
    except ValueError as exc:
        return {"status": f"not started: {' '.join(str(exc).split())}"}, []
    br.save(work / "exact_branch.zarr")
    return {"status": "ok", "points": len(br), "end_reason": br.end_reason,
            "special_points": _special(br.special_points)}, ["exact_branch.zarr"]


def _sweep_piece(s, model, work):
    """Brute-force up / down sweeps of the first observable (``sweep.zarr``)."""
    p, (lo, hi) = s["param"], s["range"]
    index = list(model.state_names).index(s["observables"][0])
    sw = sweep(model.replace(**{p: lo}), np.linspace(lo, hi, s["sweep_points"]), param=p,
               index=index, transient=s["sweep_transient"])
    write_zarr(sw, work / "sweep.zarr")
    return {"status": "ok", "points": int(s["sweep_points"]), "index": index}, ["sweep.zarr"]


def pair_folds(hb_points, exact_points) -> list[dict]:
    """Each HB fold (SN or GR-SN) with the nearest exact fold (the same kinds) and their distance
    in the parameter; agrees within ``FOLD_TOLERANCE``."""
    exact = [e for e in exact_points if e["kind"] in ("SN", "GR-SN")]
    out = []
    for f in (h for h in hb_points if h["kind"] in ("SN", "GR-SN")):
        e = min(exact, key=lambda x: abs(x["value"] - f["value"]), default=None)
        d = abs(e["value"] - f["value"]) if e is not None else None
        out.append({"hb": f["name"], "hb_value": f["value"],
                    "exact": e["name"] if e else None, "exact_value": e["value"] if e else None,
                    "delta": d, "verdict": "not found" if e is None else
                    ("agrees" if d <= FOLD_TOLERANCE else "disagrees")})
    return out


def frf_figure(model, s, ds, specials, checks, exact, sw):
    """The FRC of every observable (max solid / dashed where unstable, min thin), special
    points and checks marked; the exact branch's extrema and the sweep points overlaid on the
    panel of their coordinate."""
    names = list(model.state_names)
    p = s["param"]
    fig = Figure(figsize=(8.0, 3.2 * len(s["observables"]) + 0.6), constrained_layout=True)
    axes = fig.subplots(len(s["observables"]), 1, squeeze=False)[:, 0]
    mu = ds["param"].values
    stable = ds["stable"].values.astype(bool)
    ecoord = surface_coordinate(model)
    for ax, name in zip(axes, s["observables"], strict=True):
        i = names.index(name)
        for m, lw in (("max", 1.6), ("min", 0.9)):
            y = ds[f"x{i}_{m}"].values
            for st, ls in ((True, "-"), (False, "--")):
                ax.plot(mu, np.where(stable == st, y, np.nan), color="tab:blue", lw=lw, ls=ls,
                        label=f"HB H = {s['harmonics']}, {'stable' if st else 'unstable'}"
                        if m == "max" else None)
        ymax = ds[f"x{i}_max"].values
        for sp in specials:
            j = min(sp["index"], len(mu) - 1)
            ax.plot([sp["value"]], [ymax[j]], "o", mfc="white", color="tab:blue", ms=6)
            ax.annotate(sp["name"], (sp["value"], ymax[j]), textcoords="offset points",
                        xytext=(4, 5), fontsize=7)
        if exact is not None and ecoord == i:
            est = exact["stable"].values.astype(bool)
            for col in ("y1_max", "y1_min"):
                y = exact[col].values
                ax.plot(exact["param"].values, np.where(est, y, np.nan), color="black", lw=0.7,
                        label="exact shooting" if col == "y1_max" else None)
                ax.plot(exact["param"].values, np.where(est, np.nan, y), color="black", lw=0.7,
                        ls=":")
        if sw is not None and sw.attrs["index"] == i:
            q = list(sw.coords)[0]
            for d, mk, col in (("up", "^", "tab:green"), ("down", "v", "tab:orange")):
                ax.plot(sw[q].values, sw[f"{d}_max"].values, mk, color=col, ms=4,
                        label=f"sweep {d}")
        if i == names.index(s["observables"][0]):
            for c in checks:
                if c.get("hb_max") is not None:
                    ax.plot([c["value"]], [c["hb_max"]], "x", color="tab:red", ms=7,
                            label="shooting check" if c is checks[0] else None)
        ax.set_ylabel(f"{name} max / min")
        ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel(p)
    axes[0].set_title(f"{type(model).__name__}: frequency response by harmonic balance",
                      fontsize=9)
    return fig


def error_figure(s, checks):
    """The HB state error over the peak at every check, against the tolerance (log scale)."""
    fig = Figure(figsize=(6.4, 3.2), constrained_layout=True)
    ax = fig.subplots()
    pts = [(c["value"], c["relative_error"], c["verdict"]) for c in checks
           if c.get("relative_error") is not None]
    for verdict, col in (("agrees", "tab:green"), ("disagrees", "tab:red")):
        xs = [v for v, _, k in pts if k == verdict]
        ys = [max(e, 1e-16) for _, e, k in pts if k == verdict]
        ax.semilogy(xs, ys, "o", color=col, label=verdict)
    ax.axhline(s["tolerance"], color="black", lw=0.8, ls="--",
               label=f"tolerance {s['tolerance']:g}")
    ax.set_xlabel(s["param"])
    ax.set_ylabel("HB state error / peak")
    ax.set_title(f"harmonic balance H = {s['harmonics']} vs exact shooting", fontsize=9)
    ax.legend(fontsize=7)
    return fig


def run_frf_part(part, work, progress):
    """The ``frf`` part (see the module docstring): ``(results, files)``."""
    s = part.settings
    model = build_model(s["model"])
    p, (lo, hi) = s["param"], s["range"]
    pieces = part_pieces(work, part)
    base = {"model": s["model"], "param": p, "range": [lo, hi], "harmonics": s["harmonics"],
            "period": s["period"], "observables": s["observables"],
            "tolerance": s["tolerance"], "near_bifurcation": NEAR_BIFURCATION,
            "fold_tolerance": FOLD_TOLERANCE}
    task = progress.task(f"harmonic balance of {type(model).__name__}, H = {s['harmonics']}, "
                         f"{p} {lo:g} -> {hi:g}")
    hb = stored_piece(pieces, work, "hb", lambda: _hb_piece(s, model, work))
    task.done()
    if hb["status"] != "ok":
        return {**base, "status": hb["status"], "points": 0, "figures": []}, []
    files = ["frf.zarr"]
    checks = []
    for k, c in enumerate(hb["checks"]):
        task = progress.task(f"exact shooting check {k + 1}/{len(hb['checks'])} at {p} = "
                             f"{c['value']:.6g}")
        checks.append(stored_piece(pieces, work, f"check/{k}", lambda c=c: _check_piece(
            s, model, c, hb["peak"], hb["special_points"])))
        task.done()
    exact = sw = None
    results = {**base, "status": "ok", "points": hb["points"], "end_reason": hb["end_reason"],
               "peak": hb["peak"], "special_points": hb["special_points"],
               "checks": [{k: v for k, v in c.items() if k != "files"} for c in checks],
               "exact": None, "sweep": None}
    if s["exact"]:
        task = progress.task(f"exact shooting branch, {p} {lo:g} -> {hi:g}")
        ex = stored_piece(pieces, work, "exact", lambda: _exact_piece(s, model, hb["start"],
                                                                      work))
        task.done()
        results["exact"] = {k: v for k, v in ex.items() if k != "files"}
        if ex["status"] == "ok":
            files.append("exact_branch.zarr")
            exact = load_dataset(work / "exact_branch.zarr", "branch")
            results["folds"] = pair_folds(hb["special_points"], ex["special_points"])
    if s["sweep_points"]:
        task = progress.task(f"brute-force up / down sweeps, {s['sweep_points']} values")
        swp = stored_piece(pieces, work, "sweep", lambda: _sweep_piece(s, model, work))
        task.done()
        results["sweep"] = {k: v for k, v in swp.items() if k != "files"}
        files.append("sweep.zarr")
        sw = load_dataset(work / "sweep.zarr", "sweep")
    ds = load_dataset(work / "frf.zarr", "frf")
    files += _rel(work, save_figure(frf_figure(model, s, ds, hb["special_points"],
                                               results["checks"], exact, sw),
                                    work / "frf", formats=s["formats"], dpi=130))
    figures = ["frf.png"]
    if results["checks"]:
        files += _rel(work, save_figure(error_figure(s, results["checks"]), work / "frf_errors",
                                        formats=s["formats"], dpi=130))
        figures.append("frf_errors.png")
    verdicts = [c["verdict"] for c in results["checks"]]
    results.update(counts={v: verdicts.count(v) for v in sorted(set(verdicts))},
                   figures=figures, dataset="frf.zarr")
    return results, files

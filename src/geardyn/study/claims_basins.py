"""The seed's basin claims (section 3.3) and the phase-convention rows, and how each is measured
from the stored results of the ``basins`` and ``phi_comparison`` parts."""

from __future__ import annotations

from .verdicts import BOUNDARY_SHARE, Measured, SeedClaim, _fmt, approx, interval, span


# -- basins ---------------------------------------------------------------------------------------
def _b_trend(name):
    def ev(res, c):
        t = next((t for t in res["trends"] if t["claim"] == name), None)
        if t is None:
            return Measured("-", "not found", "trend not computed (needs >= 2 Omega values)")
        fr = ", ".join(f"{100 * f:.1f}%" for f in t["fractions"])
        oms = ", ".join(f"{o:g}" for o in t["omegas"])
        return Measured(fr, t["verdict"],
                        f"basin fraction at Omega = {oms} (steps: {', '.join(t['steps'])}; "
                        f"2 combined binomial SE per step, {res['resolution'][0]} x "
                        f"{res['resolution'][1]} cells)")
    return ev


def _b_fractal(res, c):
    dims, verdicts = [], []
    for om in res["omegas"]:
        bd = res["boundary"].get(f"{om:g}")
        if bd is None or bd["alpha"] is None:
            continue
        a, se = bd["alpha"], bd["alpha_se"] or 0.0
        dims.append(f"{om:g}: d = {2 - a:.2f} +- {se:.2f}")
        verdicts.append("agrees" if a + 2 * se < 1 else ("disagrees" if a - 2 * se >= 1
                                                        else "inconclusive"))
    if not verdicts:
        return Measured("-", "not found", "no uncertainty exponent computed")
    v = "agrees" if all(x == "agrees" for x in verdicts) else (
        "disagrees" if all(x == "disagrees" for x in verdicts) else
        "partly disagrees" if "disagrees" in verdicts else "inconclusive")
    return Measured("; ".join(dims), v, "boundary dimension d = 2 - alpha from the uncertainty "
                                        "exponent; fractal when d > 1 by two standard errors")


def _b_saddles(labels, share=BOUNDARY_SHARE):
    def ev(res, c):
        if not res.get("manifolds", True):
            return Measured("-", "not found", "stable manifolds not computed (manifolds = "
                                              "false), so boundary shares are unknown")
        parts, ok = [], []
        for om in res["omegas"]:
            sd = res["saddles"].get(f"{om:g}", [])
            for lab in labels:
                f = max((s["boundary_fraction"] or 0.0 for s in sd if s["label"] == lab),
                        default=None)
                parts.append(f"{om:g} {lab}: " + ("absent" if f is None else f"{f:.2f}"))
                ok.append(f is not None and f >= share)
        v = "agrees" if all(ok) else ("disagrees" if not any(ok) else "partly disagrees")
        return Measured("; ".join(parts), v, f"share of stable-manifold points of the saddle "
                                             f"that separate two basins (>= {share:g} counts "
                                             f"as on the boundary)")
    return ev


def _b_coexist(check, describe, window=None):
    def ev(res, c):
        parts, ok = [], []
        for om in res["omegas"]:
            if window is not None and not window[0] <= om <= window[1]:
                continue
            labs = [a["label"].split("#")[0] for a in res["census"].get(f"{om:g}", [])
                    if a["fraction"] > 0]
            parts.append(f"{om:g}: {', '.join(labs)}")
            ok.append(check(set(labs)))
        if not ok:
            return Measured("-", "not found", f"no Omega value of the interval in {window}")
        v = "agrees" if all(ok) else ("disagrees" if not any(ok) else "partly disagrees")
        return Measured("; ".join(parts), v, describe)
    return ev


def _basin_claims() -> list[SeedClaim]:
    a, b = "basins_A", "basins_B"
    L = [SeedClaim("B-A-01", "3.3", "Basins, interval A", "the 1-0-0 basin shrinks as Omega "
                   "increases (0.56, 0.61, 0.65)", "shrinks", None, a,
                   _b_trend("A: 1-0-0 basin shrinks")),
         SeedClaim("B-A-02", "3.3", "Basins, interval A", "the 1-1-1 basin contracts",
                   "contracts", None, a, _b_trend("A: 1-1-1 basin contracts")),
         SeedClaim("B-A-03", "3.3", "Basins, interval A", "the 1-1-0 basin emerges and expands",
                   "expands", None, a, _b_trend("A: 1-1-0 basin expands")),
         SeedClaim("B-A-04", "3.3", "Basins, interval A", "1-0-0, 1-1-1 and 1-1-0 basins "
                   "coexist inside interval A [0.567, 0.689]", "three P-1 basins", None, a,
                   _b_coexist(lambda s: {"1-0-0", "1-1-1", "1-1-0"} <= s,
                              "attractor labels with cells, at the interval's Omega values "
                              "inside [0.567, 0.689]", (0.567, 0.689))),
         SeedClaim("B-A-05", "3.3", "Basins, interval A", "the 1-0-0 / 1-1-1 basin boundaries "
                   "are fractal", "fractal", None, a, _b_fractal),
         SeedClaim("B-A-06", "3.3", "Basins, interval A", "the U1-1-0 saddle lies on the basin "
                   "boundary", "U1-1-0 on the boundary", None, a,
                   _b_saddles(("U1-1-0",))),
         SeedClaim("B-B-01", "3.3", "Basins, interval B", "the P-4 basin expands as Omega "
                   "increases (1.20, 1.22, 1.24)", "expands", None, b,
                   _b_trend("B: period-4 basin grows")),
         SeedClaim("B-B-02", "3.3", "Basins, interval B", "the P-2 basin decreases", "decreases",
                   None, b, _b_trend("B: period-2 basin shrinks")),
         SeedClaim("B-B-03", "3.3", "Basins, interval B", "a P-2 and a P-4 attractor coexist",
                   "P-2 and P-4", None, b,
                   _b_coexist(lambda s: any(x.startswith("2-") for x in s)
                              and any(x.startswith("4-") for x in s),
                              "attractor labels with cells at each Omega of the interval")),
         SeedClaim("B-B-04", "3.3", "Basins, interval B", "the saddles U2-1-0 and U2-1-1 "
                   "form the basin boundaries", "U2-1-0, U2-1-1 on the boundary", None, b,
                   _b_saddles(("U2-1-0", "U2-1-1")))]
    return L


# -- the phase convention -------------------------------------------------------------------------
def _phi_pd(role):
    def ev(res, c):
        r = res[role]
        pd = r["pd"][0] if r["pd"] else None
        how = (f"first PD of the period-1 branch at phi = {r['phi']:.4g} (PDs: "
               f"{', '.join(_fmt(x) for x in r['pd']) or 'none'})")
        return approx(pd, c.value, c.seed, 0.0, how)
    return ev


def _widest(bands):
    return max(bands, key=lambda x: x["hi"] - x["lo"]) if bands else None


def _phi_chaos(role):
    def ev(res, c):
        r = res[role]
        d = r["diagram"]
        w = _widest(d["chaos_sweeps"])
        bands = ", ".join(span(x["lo"], x["hi"]) for x in d["chaos_sweeps"])
        grid = grid_only_bands(d)
        how = (f"widest chaotic band of the sweeps at phi = {r['phi']:.4g} ({d['values']} "
               f"values, step {d['step']:.4g}; bands of the sweeps: {bands or 'none'}; "
               f"chaotic on grid runs only: {', '.join(grid) or 'none'})")
        if w is None:
            return Measured("no chaos on the sweeps" + (
                f" (grid runs only: {', '.join(grid)})" if grid else ""), "not found", how)
        return interval(w["lo"], w["hi"], c.value[0], c.value[1], c.seed, d["step"], how)
    return ev


def grid_only_bands(d) -> list[str]:
    """The chaotic bands of a diagram summary (``chaos_any``) that no sweep band overlaps:
    chaos only grid runs found, as ``[lo, hi]`` strings."""
    sw = d.get("chaos_sweeps", [])
    out = []
    for x in d.get("chaos_any", []):
        if not any(s["lo"] <= x["hi"] and x["lo"] <= s["hi"] for s in sw):
            out.append(span(x["lo"], x["hi"]))
    return out


def _phi_finding(res, c):
    """Which phase reproduces the seed's PD ~1.11 and chaos 1.32-1.82 (b = 0.6): the one with
    more agreeing values, ties broken by the summed deviation from the seed."""
    score, text = {}, {}
    for role in ("alt", "preset"):
        pd = _phi_pd(role)(res, SeedClaim("", "", "", "", "~1.11", 1.11, "", None))
        ch = _phi_chaos(role)(res, SeedClaim("", "", "", "", "~1.32-1.82", (1.32, 1.82), "",
                                             None))
        agree = sum({"agrees": 1.0, "partly disagrees": 0.5}.get(m.verdict, 0.0)
                    for m in (pd, ch))
        dev = (abs(pd.delta) if pd.delta is not None else 1.0) + \
            (ch.delta if ch.delta is not None else 1.0)
        score[role] = (agree, -dev)
        text[role] = (f"phi = {res[role]['phi']:.4g}: PD {pd.measured}, chaos {ch.measured} "
                      f"({agree:g}/2 agree, summed deviation {dev:.3g})")
    best = max(score, key=lambda r: score[r])
    other = "alt" if best == "preset" else "preset"
    meas = "; ".join(text[r] for r in ("preset", "alt"))
    if score[best] == score[other]:
        how = "the two conventions are indistinguishable by these numbers"
    elif score[best][0] == 0:
        how = "neither convention reproduces the seed's numbers"
    else:
        how = (f"the seed's PD ~1.11 and chaos in [1.32, 1.82] correspond to phi = "
               f"{res[best]['phi']:.4g}, not to phi = {res[other]['phi']:.4g}")
    return Measured(how, "finding", meas)


def _phi_claims() -> list[SeedClaim]:
    part = "phi_comparison"
    t = "Phase convention, b = 0.6"
    return [
        SeedClaim("P-01", "3.1", t, "P-1 -> P-2 period doubling with phi = 0 (as written)",
                  "~1.11", 1.11, part, _phi_pd("alt")),
        SeedClaim("P-02", "3.1", t, "P-1 -> P-2 period doubling with the preset phi = pi",
                  "~1.11", 1.11, part, _phi_pd("preset")),
        SeedClaim("P-03", "3.1", t, "chaotic band with phi = 0 (as written)", "~1.32-1.82",
                  (1.32, 1.82), part, _phi_chaos("alt")),
        SeedClaim("P-04", "3.1", t, "chaotic band with the preset phi = pi", "~1.32-1.82",
                  (1.32, 1.82), part, _phi_chaos("preset")),
        SeedClaim("P-05", "1.2", t, "which phase reproduces the seed (the seed never states "
                  "phi; its equation as written has phi = 0)", "not stated", None, part,
                  _phi_finding),
    ]

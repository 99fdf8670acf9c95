"""The seed's claims, and how each is measured from a run directory's stored results.

``CLAIMS`` is the catalogue: every statement of the seed study that a part of the study can
test (Figure 1 for b = 0.2 and 0.6, the continuation of section 3.2, the basins of section 3.3)
plus the phase-convention finding.  ``evaluate(run_dir)`` reads the parts' ``results.json`` and
returns one row per claim -- always all of them; a claim whose part is not in the run is
``not run``.

Verdicts are computed, never written down:

* a value ("~0.62", "~1.106") *agrees* when ``|measured - seed| <= tol`` with
  ``tol = max(1.5 units of the seed's last stated digit, the Omega step of the data)``
  (0.015 for "~0.62", 0.0015 for "~1.106"; continuation values are located to ~1e-10, so
  only the first term counts for them), and otherwise *disagrees*; *not found* when the
  feature is absent;
* "present" features agree when found; a bound ("> 1.94") agrees when the measured onset is
  at most ``seed + tol``;
* interval claims compare both ends (measured intervals are written ``[lo, hi]``, so that
  they do not read like n-p-q orbit labels); basin trends use the step test of
  ``geardyn.basins.study.check_trend`` (each step of the fraction must move by more than
  two combined binomial standard errors: agrees / disagrees / partly disagrees / inconclusive);
* statements about labels (which orbits coexist, which orbit a bifurcation produces) agree
  when the computed labels contain the seed's;
* a saddle lies on a basin boundary when at least ``BOUNDARY_SHARE`` (one half) of its
  stable-manifold points separate two basins -- one threshold for every interval;
* chaotic bands of the phase comparison are those of the sweeps (as for Figure 1, and as the
  figures shade them); bands where only grid runs are chaotic are named beside them.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

#: a saddle is on a basin boundary when at least this share of its stable-manifold points
#: separates two basins (claims B-A-06 and B-B-04)
BOUNDARY_SHARE = 0.5

VERDICTS = ("agrees", "disagrees", "partly disagrees", "inconclusive", "not found", "not run",
            "beyond the seed", "finding")


@dataclass(frozen=True)
class SeedClaim:
    """One claim: ``part`` is the part whose results measure it, ``value`` the seed's number
    (None for qualitative claims), ``evaluate(results, claim) -> Measured``."""

    id: str
    section: str
    topic: str
    claim: str
    seed: str
    value: object
    part: str
    evaluate: Callable


@dataclass
class Measured:
    measured: str  # what the run gives (display)
    verdict: str
    how: str
    value: float | None = None
    tol: float | None = None
    delta: float | None = None


# -- rules ----------------------------------------------------------------------------------------
def seed_tolerance(seed: str, step: float = 0.0) -> float:
    """``max(1.5 units of the last stated digit of the seed's number, step)``."""
    m = re.search(r"\d+(?:\.(\d+))?", seed)
    if m is None:
        return step
    decimals = len(m.group(1) or "")
    return max(1.5 * 10.0 ** (-decimals), float(step))


def _fmt(v, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}f}".rstrip("0").rstrip(".") if isinstance(v, float) else str(v)


def span(lo, hi, digits: int = 4) -> str:
    """An interval as ``[lo, hi]`` (never ``lo-hi``, which reads like an orbit label); a
    single value when both ends are equal."""
    if _fmt(lo, digits) == _fmt(hi, digits):
        return _fmt(lo, digits)
    return f"[{_fmt(lo, digits)}, {_fmt(hi, digits)}]"


def _digits(step: float) -> int:
    """Decimals worth showing: 4 for diagram data, 6 for located (continuation) values."""
    return 6 if step == 0.0 else 4


def approx(measured, seed_value: float, seed: str, step: float, how: str) -> Measured:
    tol = seed_tolerance(seed, step)
    if measured is None:
        return Measured("-", "not found", how, None, tol)
    d = float(measured) - float(seed_value)
    verdict = "agrees" if abs(d) <= tol + 1e-9 else "disagrees"
    return Measured(_fmt(float(measured), _digits(step)), verdict, how, float(measured), tol, d)


def at_most(measured, seed_value: float, seed: str, step: float, how: str) -> Measured:
    tol = seed_tolerance(seed, step)
    if measured is None:
        return Measured("-", "not found", how, None, tol)
    d = float(measured) - float(seed_value)
    verdict = "agrees" if d <= tol + 1e-9 else "disagrees"
    return Measured(_fmt(float(measured), _digits(step)), verdict, how, float(measured), tol, d)


def interval(lo, hi, seed_lo: float, seed_hi: float, seed: str, step: float,
             how: str) -> Measured:
    tol = seed_tolerance(seed, step)
    if lo is None:
        return Measured("-", "not found", how, None, tol)
    ok = [abs(lo - seed_lo) <= tol + 1e-9, abs(hi - seed_hi) <= tol + 1e-9]
    verdict = "agrees" if all(ok) else ("partly disagrees" if any(ok) else "disagrees")
    return Measured(span(lo, hi), verdict, how, None, tol,
                    max(abs(lo - seed_lo), abs(hi - seed_hi)))


# -- Figure 1 (geardyn.diagram.study measures them; the verdict is ours) --------------------------
def _figure1_eval(res: dict, c: SeedClaim) -> Measured:
    step = res["diagram"]["step"]
    row = next((r for r in res["claims"] if r["claim"] == c.value[0] and r["seed"] == c.seed),
               None)
    if row is None:
        return Measured("-", "not found", "no such row in the part's claims table")
    m, how = row["measured"], row["how"] or ""
    seed_value = c.value[1]
    if c.seed == "not mentioned":
        return Measured(_fmt(m), "beyond the seed" if m is not None else "not found", how,
                        m)
    if c.seed == "present":
        return Measured(_fmt(m) if m is not None else "-",
                        "agrees" if m is not None else "not found", how, m)
    if c.seed.startswith(">"):
        return at_most(m, seed_value, c.seed, step, how + f" (data step {step:.4g})")
    return approx(m, seed_value, c.seed, step, how + f" (data step {step:.4g})")


def _figure1_claims() -> list[SeedClaim]:
    from ..diagram.study import SEED_CLAIMS

    out, count = [], {}
    for c in SEED_CLAIMS:
        count[c.b] = count.get(c.b, 0) + 1
        out.append(SeedClaim(f"F1-b{c.b:g}-{count[c.b]:02d}", c.source,
                             f"Figure 1, b = {c.b:g}", c.claim, c.seed,
                             (c.claim, c.seed_value), f"figure1_b{c.b:g}", _figure1_eval))
    return out


# -- continuation ---------------------------------------------------------------------------------
def _on_branch(res: dict, k: int, kinds) -> list[dict]:
    tag = f"{k}:"
    return [r for r in res["special_points"] if r["branch"].startswith(tag)
            and r["kind"] in kinds and r["value"] is not None]


def _nearest(rows, value):
    return min(rows, key=lambda r: abs(r["value"] - value)) if rows else None


def coverage(segments, select) -> list[tuple[float, float, int]]:
    """Pieces ``(lo, hi, count)`` of the parameter axis with the number of selected segments
    covering them (exact: breakpoints at the segments' ends)."""
    segs = [s for s in segments if select(s)]
    pts = sorted({s["lo"] for s in segs} | {s["hi"] for s in segs})
    out = []
    for a, b in zip(pts, pts[1:], strict=False):
        mid = 0.5 * (a + b)
        out.append((a, b, sum(1 for s in segs if s["lo"] <= mid <= s["hi"])))
    return out


def components(pieces, min_count: int) -> list[tuple[float, float]]:
    out = []
    for a, b, n in pieces:
        if n >= min_count:
            if out and abs(out[-1][1] - a) <= 1e-12:
                out[-1] = (out[-1][0], b)
            else:
                out.append((a, b))
    return out


def _all_segments(res):
    return [s for br in res["branches"] for s in br["segments"]]


def _labels_at(res, omega):
    st, un = set(), set()
    for s in _all_segments(res):
        if s["lo"] <= omega <= s["hi"]:
            (st if s["stable"] else un).add(s["label"])
    return st, un


def _interval_a(res):
    comps = [c for c in components(coverage(_all_segments(res),
                                            lambda s: s["stable"] and s["period"] == 1), 3)
             if c[1] > 0.4 and c[0] < 0.9]
    return max(comps, key=lambda c: c[1] - c[0]) if comps else None


def _interval_b(res):
    comps = [c for c in components(coverage(_all_segments(res),
                                            lambda s: s["stable"] and s["period"] >= 2), 1)
             if c[1] > 1.1 and c[0] < 1.3]
    return max(comps, key=lambda c: min(c[1], 1.3) - max(c[0], 1.1)) if comps else None


def _c_sn(res, c):
    rows = _on_branch(res, 0, ("SN", "GR-SN"))
    r = _nearest(rows, c.value)
    how = (f"nearest fold of the period-1 branch: {r['name']} ({r['label_before']} -> "
           f"{r['label_after']}); folds at {', '.join(_fmt(x['value']) for x in rows)}"
           if r else "no fold on the period-1 branch")
    return approx(r["value"] if r else None, c.value, c.seed, 0.0, how)


def _c_first_pd(res, c):
    rows = sorted(_on_branch(res, 0, ("PD",)), key=lambda r: r["value"])
    r = rows[0] if rows else None
    allpd = sorted((x for x in res["special_points"] if x["kind"] == "PD"),
                   key=lambda x: abs(x["value"] - c.value))
    near = allpd[0] if allpd else None
    how = (f"first PD of the period-1 branch: {r['name']} {r['label_before']} -> "
           f"{r['label_after']}" if r else "no PD on the period-1 branch")
    if near is not None and (r is None or near is not r):
        how += (f"; the PD nearest to the seed's value on any branch is {near['name']} of "
                f"branch {near['branch']} at {_fmt(near['value'], 6)} ({near['label_before']} "
                f"-> {near['label_after']})")
    return approx(r["value"] if r else None, c.value, c.seed, 0.0, how)


def _c_p1_again(res, c):
    rows = sorted(_on_branch(res, 0, ("PD",)), key=lambda r: r["value"])
    r = rows[-1] if len(rows) >= 2 else None
    how = (f"last PD of the period-1 branch, {r['name']} ({r['label_before']} -> "
           f"{r['label_after']}): stable period-1 above it" if r else
           "the period-1 branch does not regain stability through a second PD")
    return at_most(r["value"] if r else None, c.value, c.seed, 0.0, how)


def _c_label_event(kind, labels):
    want = set(labels)

    def ev(res, c):
        rows = [r for r in _on_branch(res, 0, (kind,))
                if {r["label_before"], r["label_after"]} == want]
        if not rows:
            seen = ", ".join(f"{r['name']} {r['label_before']}->{r['label_after']}"
                             for r in _on_branch(res, 0, (kind,))) or "none"
            return Measured("-", "not found", f"no {kind} between {' and '.join(labels)} on "
                                              f"the period-1 branch ({kind} points: {seen})")
        r = rows[0]
        extra = f"; located grazing/fold separation {r['separation']:.2e}" if \
            r.get("separation") is not None else ""
        return Measured(f"{r['name']} at {_fmt(r['value'], 6)}", "agrees",
                        f"{r['name']}: {r['label_before']} -> {r['label_after']}{extra}",
                        r["value"])
    return ev


def _c_grsn(res, c):
    rows = _on_branch(res, 0, ("GR-SN",))
    r = _nearest(rows, c.value)
    if r is None:
        sn = _nearest(_on_branch(res, 0, ("SN",)), c.value)
        how = "no GR-SN point on the period-1 branch" + (
            f"; nearest fold {sn['name']} at {_fmt(sn['value'], 6)}" if sn else "")
        return Measured("-", "not found", how)
    how = (f"{r['name']} ({r['label_before']} -> {r['label_after']}), fold and grazing "
           f"{_fmt(r['separation'], 6) if r['separation'] is not None else '0'} apart")
    return approx(r["value"], c.value, c.seed, 0.0, how)


def _c_pd_child(res, c):
    kids = [b for b in res["branches"] if b["period"] == 2]
    pd1 = sorted(_on_branch(res, 0, ("PD",)), key=lambda r: r["value"])
    if not kids or not pd1:
        return Measured("-", "not found", "no period-2 branch born at the first PD")
    kid = kids[0]
    lab = kid["first_stable_label"]
    return Measured(str(lab), "agrees" if lab == c.value else "disagrees",
                    f"first stable label of the period-2 branch born at {pd1[0]['name']} "
                    f"({_fmt(pd1[0]['value'], 6)}); its labels: "
                    f"{', '.join(dict.fromkeys(s['label'] for s in kid['segments']))}")


def _c_cascade(res, c):
    pds = [r for r in res["special_points"] if r["kind"] == "PD" and 1.0 <= r["value"] <= 1.5]
    per = {}
    for br in res["branches"]:
        per[f"{br['index']}:P{br['period']}"] = br["period"]
    if not pds:
        return Measured("-", "not found", "no PD in 1.0 <= Omega <= 1.5")
    top = max(per[r["branch"]] for r in pds)
    deepest = min((r for r in pds if per[r["branch"]] == top), key=lambda r: r["value"])
    seq = "; ".join(f"P{n}->P{2 * n}: " + ", ".join(
        _fmt(r["value"]) for r in sorted(pds, key=lambda r: r["value"])
        if per[r["branch"]] == n) for n in sorted({per[r['branch']] for r in pds}))
    how = (f"the deepest located doubling of the cascade (P{top} -> P{2 * top}, periods <= "
           f"{res['max_period']} followed); PDs in [1.0, 1.5]: {seq}")
    return approx(deepest["value"], c.value, c.seed, 0.0, how)


def _c_interval(which, end):
    def ev(res, c):
        iv = _interval_a(res) if which == "A" else _interval_b(res)
        rule = ("three stable period-1 orbits coexist (stable label segments of the "
                "continued branches)" if which == "A" else
                "connected range of stable orbits of period >= 2 around the P-2 window "
                "(bounded by the folds of the period-2 branch)")
        if iv is None:
            return Measured("-", "not found", f"no range where {rule}")
        how = f"{rule}: {span(iv[0], iv[1], 6)}"
        return approx(iv[0] if end == "lo" else iv[1], c.value, c.seed, 0.0, how)
    return ev


def _c_composition(which, stable_any, stable_all, unstable_all):
    def ev(res, c):
        if which == "A":  # the middle of the measured interval (of the seed's without one)
            iv = _interval_a(res)
            om = 0.5 * (iv[0] + iv[1]) if iv else 0.628
        else:  # the seed's first basin frequency in interval B
            om = 1.2
        st, un = _labels_at(res, om)
        ok = (not stable_any or bool(st & set(stable_any))) and set(stable_all) <= st and \
            set(unstable_all) <= un
        meas = f"stable {', '.join(sorted(st)) or '-'}; unstable {', '.join(sorted(un)) or '-'}"
        return Measured(meas, "agrees" if ok else "disagrees",
                        f"orbits of the continued branches at Omega = {om:.4g}")
    return ev


def _continuation_claims() -> list[SeedClaim]:
    p2, p6 = "continuation_b0.2", "continuation_b0.6"
    L = []

    def add(pid, section, topic, claim, seed, value, part, fn):
        L.append(SeedClaim(pid, section, topic, claim, seed, value, part, fn))

    t2 = "Continuation, b = 0.2"
    for k, v in enumerate((0.62, 0.69, 0.88, 0.92), 1):
        add(f"C-b0.2-{k:02d}", "3.1", t2, "saddle-node bifurcation of period-1 orbits",
            f"~{v:.2f}", v, p2, _c_sn)
    add("C-b0.2-05", "3.1", t2, "period doubling P-1 -> P-2", "~1.11", 1.11, p2, _c_first_pd)
    add("C-b0.2-06", "3.1", t2, "stable P-1 again (reverse bifurcation)", "> 1.94", 1.94, p2,
        _c_p1_again)
    t6 = "Continuation, b = 0.6 (Figure 2)"
    add("C-b0.6-01", "3.2", t6, "GR1: the 1-0-0 orbit grazes y = b and becomes 1-1-0",
        "present", None, p6, _c_label_event("GR", ("1-0-0", "1-1-0")))
    add("C-b0.6-02", "3.2", t6, "SN1: the 1-1-0 orbit loses stability at a fold", "present",
        None, p6, _c_label_event("SN", ("1-1-0", "U1-1-0")))
    add("C-b0.6-03", "3.2", t6, "GR2-SN2 grazing-saddle-node bifurcation", "~0.512", 0.512, p6,
        _c_grsn)
    add("C-b0.6-04", "3.2", t6, "GR2-SN2 restores stability and gives the 1-1-1 orbit",
        "present", None, p6, _c_label_event("GR-SN", ("U1-1-0", "1-1-1")))
    add("C-b0.6-05", "3.2", t6, "PD1 of the 1-1-0 orbit", "~1.106", 1.106, p6, _c_first_pd)
    add("C-b0.6-06", "3.2", t6, "PD1 gives the period-2 orbit 2-2-0", "2-2-0", "2-2-0", p6,
        _c_pd_child)
    add("C-b0.6-07", "3.2", t6, "period-doubling route to chaos", "~1.22", 1.22, p6,
        _c_cascade)
    add("C-b0.6-08", "3.2", t6, "interval A starts (three P-1 attractors)", "~0.567", 0.567,
        p6, _c_interval("A", "lo"))
    add("C-b0.6-09", "3.2", t6, "interval A ends", "~0.689", 0.689, p6,
        _c_interval("A", "hi"))
    add("C-b0.6-10", "3.2", t6, "interval B starts (P-2 / P-4 coexistence)", "~1.058", 1.058,
        p6, _c_interval("B", "lo"))
    add("C-b0.6-11", "3.2", t6, "interval B ends", "~1.308", 1.308, p6,
        _c_interval("B", "hi"))
    add("C-b0.6-12", "3.2", t6, "interval A: 1-0-0, 1-1-1 and 1-1-0 stable with the U1-1-0 "
        "saddle", "1-0-0, 1-1-1, 1-1-0; U1-1-0", None, p6,
        _c_composition("A", (), ("1-0-0", "1-1-1", "1-1-0"), ("U1-1-0",)))
    add("C-b0.6-13", "3.2", t6, "interval B: a P-2 (2-1-0 or 2-2-0) and the P-4 4-2-0 with "
        "the saddles U2-1-0, U2-1-1", "2-1-0|2-2-0, 4-2-0; U2-1-0, U2-1-1", None, p6,
        _c_composition("B", ("2-1-0", "2-2-0"), ("4-2-0",), ("U2-1-0", "U2-1-1")))
    return L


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


CLAIMS: tuple[SeedClaim, ...] = tuple(_figure1_claims() + _continuation_claims()
                                      + _basin_claims() + _phi_claims())


# -- evaluation -----------------------------------------------------------------------------------
def load_results(run_dir, corrupt: dict | None = None) -> dict:
    """``{part name: results}`` of the finished parts of a run directory.

    A part's ``results.json`` is read only when it matches the size and SHA-256 recorded in
    its ``part.json`` (``geardyn.study.runner`` writes both); a part that does not is left
    out, and when ``corrupt`` is a dict its ``{part name: reason naming the file}`` is added
    there."""
    from ..storage import check_record

    out = {}
    parts = Path(run_dir) / "parts"
    if parts.is_dir():
        for d in sorted(parts.iterdir()):
            f = d / "results.json"
            if not (f.is_file() and (d / "part.json").is_file()):
                continue
            shown = f"parts/{d.name}"
            try:
                with open(d / "part.json", encoding="utf-8") as fh:
                    rec = json.load(fh)["files"]["results.json"]
            except (OSError, ValueError, KeyError, TypeError):
                bad = f"{shown}/part.json is unreadable or lists no results.json"
            else:
                bad = check_record(f, rec, f"{shown}/results.json")
            if bad is None:
                try:
                    with open(f, encoding="utf-8") as fh:
                        out[d.name] = json.load(fh)
                    continue
                except (OSError, ValueError) as exc:
                    bad = f"{shown}/results.json is unreadable ({exc})"
            if corrupt is not None:
                corrupt[d.name] = bad
    return out


def evaluate(results: dict) -> list[dict]:
    """One row per claim of ``CLAIMS`` from ``{part: results}`` (see ``load_results``)."""
    rows = []
    for c in CLAIMS:
        res = results.get(c.part)
        if res is None:
            m = Measured("-", "not run", f"part {c.part} is not in this run")
        else:
            try:
                m = c.evaluate(res, c)
            except (KeyError, IndexError, TypeError, ValueError) as exc:
                m = Measured("-", "not found", f"could not be read from {c.part}: {exc!r}")
        assert m.verdict in VERDICTS, m.verdict
        rows.append({"id": c.id, "section": c.section, "topic": c.topic, "claim": c.claim,
                     "seed": c.seed, "measured": m.measured, "value": m.value,
                     "tolerance": m.tol, "delta": m.delta, "verdict": m.verdict,
                     "how": m.how, "part": c.part})
    return rows


def counts(rows) -> dict:
    out = {v: 0 for v in VERDICTS}
    for r in rows:
        out[r["verdict"]] += 1
    return out

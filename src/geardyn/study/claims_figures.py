"""The seed's Figure-1 and continuation claims (sections 3.1 and 3.2) and how each is measured
from the stored results of the ``figure1`` and ``continuation`` parts."""

from __future__ import annotations

from ..diagram.study import SEED_CLAIMS
from .verdicts import Measured, SeedClaim, _fmt, approx, at_most, span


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

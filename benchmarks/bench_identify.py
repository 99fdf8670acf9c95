"""Benchmark: one identification of (b, chi) from noisy jump speeds of the seed pair.

Synthetic measurements: the up jumps SN1 and SN3 and the down jump SN4 of the b = 0.6,
chi = 0.1 period-1 branch (seed_study), each in three sweeps with 1 % noise; initial guess
b = 0.57, chi = 0.115.  One identification includes the reference continuation at the guess (from
Omega = 0.2 to 1.25 x the highest jump) and the profile-likelihood intervals (marginal and
simultaneous, over every matching of the jumps to the folds the data do not exclude); the
same fit with the nearest matching only, with linearised intervals and with one sweep per jump
are timed too.  Printed, not asserted (target <= 10 s).
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

import geardyn
from geardyn.continuation.study import period_one_start


def main() -> dict:
    true = geardyn.GearModel.seed_study(Omega=0.2)
    br = geardyn.continuation(true, "Omega", period_one_start(true), 2.0)  # also warms kernels
    sn = {sp.name: sp.value for sp in br.special_points}
    rng = np.random.default_rng(0)
    jumps = {"up": [v * (1 + 0.01 * rng.standard_normal()) for v in [sn["SN1"], sn["SN3"]] * 3],
             "down": [sn["SN4"] * (1 + 0.01 * rng.standard_normal()) for _ in range(3)]}
    guess = geardyn.GearModel.seed_study().replace(b=0.57, chi=0.115)
    t0, c0 = time.perf_counter(), time.process_time()
    res = geardyn.identify(guess, jumps, rel_sigma=0.01)
    elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
    t1 = time.perf_counter()
    geardyn.identify(guess, jumps, rel_sigma=0.01)    # reference branch cached: the fit alone
    fit = time.perf_counter() - t1
    t1 = time.perf_counter()
    geardyn.identify(guess, jumps, rel_sigma=0.01, intervals="linear")
    linear = time.perf_counter() - t1
    t1 = time.perf_counter()
    geardyn.identify(guess, jumps, rel_sigma=0.01, rematch=False)
    nearest = time.perf_counter() - t1
    one = {k: v[: len(v) // 3] for k, v in jumps.items()}
    t1 = time.perf_counter()
    res1 = geardyn.identify(guess, one, rel_sigma=0.01)
    single = time.perf_counter() - t1
    print(f"load average {os.getloadavg()[0]:.2f}")
    print(f"bench_identify: (b, chi) from 9 jump speeds: {elapsed:.3f} s wall, {cpu:.3f} s CPU "
          f"(target <= 10 s); the fit alone (reference branch cached) {fit:.3f} s (profile "
          f"intervals over {1 + len(res.alternatives)} matching(s) of the jumps); nearest "
          f"matching only {nearest:.3f} s; linearised intervals {linear:.3f} s; one sweep per "
          f"jump (3 speeds) {single:.3f} s ({res1.status}, {1 + len(res1.alternatives)} "
          f"matching(s))")
    print(res.summary())
    print(f"  true b = 0.6, chi = 0.1; nfev {res.nfev}, condition {res.condition:.3g}")
    t2 = time.perf_counter()
    res3 = geardyn.identify(guess, jumps, params=("b", "chi", "zeta"), rel_sigma=0.01)
    print(f"  with zeta as well ({time.perf_counter() - t2:.3f} s): {res3.status}"
          + (f" ({res3.message})" if res3.message else ""))
    for p in res3.params:
        lo, hi = res3.ci95[p]
        print(f"    {p:>5s} = {res3.estimate[p]:.6g}  95 % [{lo:.6g}, {hi:.6g}]")
    misfits = misfit_cases(guess, jumps, fit)
    return {"seconds": elapsed, "cpu_seconds": cpu, "fit_seconds": fit,
            "linear_seconds": linear, "nearest_seconds": nearest, "one_sweep_seconds": single,
            "estimate": res.estimate, "ci95": res.ci95, "misfit_seconds": misfits}


def misfit_cases(guess, jumps, baseline) -> dict:
    """Data the model cannot explain, timed against the normal fit ``baseline`` (seconds, the
    reference branch cached, as here: each case's branch is continued before the clock
    starts): one SN3 measurement 10 % high, the up and down lists swapped, an extra up jump at
    0.55 and an extra down jump at 0.30 (speeds no fold of their direction produces near the
    guess)."""
    from geardyn.identify import REACH
    from geardyn.identify.forward import reference_branch

    off = {"up": list(jumps["up"]), "down": list(jumps["down"])}
    off["up"][1] *= 1.1
    cases = {"one jump 10 % off": off,
             "up and down swapped": {"up": jumps["down"], "down": jumps["up"]},
             "extra up jump at 0.55": {"up": jumps["up"] + [0.55], "down": jumps["down"]},
             "extra down jump at 0.30": {"up": jumps["up"], "down": jumps["down"] + [0.30]}}
    out = {}
    for label, data in cases.items():
        top = max(max(v) for v in data.values())
        reference_branch(guess, (0.2, min(2.0, REACH * top)))
        t1 = time.perf_counter()
        r = geardyn.identify(guess, data, rel_sigma=0.01)
        out[label] = time.perf_counter() - t1
        named = [f"{r.matches[i].direction} {r.matches[i].measured:.4g}" for i in r.misfits
                 if i < len(r.matches)]
        print(f"  {label}: {out[label]:.2f} s = {out[label] / baseline:.2f} x the normal fit; "
              f"{r.status}, p = {r.p_value:.3g}, named {named}")
    return out


if __name__ == "__main__" and not {"--coverage", "--coverage-lr", "--coverage-surrogate"} & set(
        __import__("sys").argv):
    main()


# -- coverage study (offline, expensive: python benchmarks/bench_identify.py --coverage 200) ----
COVERAGE_TRUE = {"b": 0.33, "chi": 0.05}
COVERAGE_GUESS = {"b": 0.31, "chi": 0.0575}
COVERAGE_RANGE = (0.45, 1.1)


def _write(sink, row) -> None:
    """One JSON line per trial (flushed: a study can be read while it runs)."""
    import json

    if sink:
        sink.write(json.dumps(row) + "\n")
        sink.flush()


def coverage(trials: int, seed: int = 0, sweeps: int = 3, out=None) -> dict:
    """Coverage of the 95 % intervals at (b, chi) = (0.33, 0.05): the up jumps SN1 and SN3 and
    the down jump SN4 of the true model, each in ``sweeps`` sweeps with 1 % Gaussian noise,
    guess (0.31, 0.0575).  Per trial (one JSON line to ``out``): the estimate, the intervals,
    the misfit, the status, and the likelihood-ratio statistic of each true value (the weighted
    SSR refitted with that parameter fixed at the truth, minus the minimum: chi2_1 if the
    linear-Gaussian theory holds), which tells a wrong interval construction from a wrong
    reference distribution."""
    true = geardyn.GearModel.seed_study(Omega=0.2).replace(**COVERAGE_TRUE)
    br = geardyn.continuation(true, "Omega", period_one_start(true), 1.0)
    sn = {sp.name: sp.value for sp in br.special_points}
    guess = geardyn.GearModel.seed_study().replace(**COVERAGE_GUESS)
    rng = np.random.default_rng(seed)
    inside = {"b": 0, "chi": 0, "joint": 0}
    t0 = time.perf_counter()
    sink = open(out, "a") if out else None   # noqa: SIM115
    for trial in range(trials):
        jumps = {"up": [v * (1 + 0.01 * rng.standard_normal())
                        for v in [sn["SN1"], sn["SN3"]] * sweeps],
                 "down": [sn["SN4"] * (1 + 0.01 * rng.standard_normal()) for _ in range(sweeps)]}
        t1 = time.perf_counter()
        res = geardyn.identify(guess, jumps, rel_sigma=0.01, omega_range=COVERAGE_RANGE)
        wall = time.perf_counter() - t1
        s_min = float(res.residuals @ res.residuals)
        lr = {}
        for p in ("b", "chi"):
            other = "chi" if p == "b" else "b"
            sub = geardyn.identify(guess.replace(**{p: COVERAGE_TRUE[p]}), jumps,
                                   params=(other,), rel_sigma=0.01, omega_range=COVERAGE_RANGE,
                                   intervals="linear", rematch=False)
            lr[p] = float(sub.residuals @ sub.residuals) - s_min
        hit = {p: bool(res.ci95[p][0] <= COVERAGE_TRUE[p] <= res.ci95[p][1]) for p in ("b", "chi")}
        hit["joint"] = all(res.ci95_joint[p][0] <= COVERAGE_TRUE[p] <= res.ci95_joint[p][1]
                           for p in ("b", "chi"))
        for k in inside:
            inside[k] += hit[k]
        row = {"trial": trial, "seed": seed, "status": res.status, "ssr": s_min, "dof": res.dof,
               "estimate": res.estimate, "ci95": res.ci95, "ci95_joint": res.ci95_joint,
               "stderr": res.stderr, "lr": lr, "hit": hit, "wall": wall,
               "events": [mm.event for mm in res.matches],
               "alternatives": [a["events"] for a in res.alternatives], "jumps": jumps}
        _write(sink, row)
    if sink:
        sink.close()
    elapsed = time.perf_counter() - t0
    print(f"coverage at b = 0.33, chi = 0.05, {sweeps} sweep(s) per jump, {trials} trials "
          f"({elapsed:.0f} s): b {inside['b']}, chi {inside['chi']}, both (joint) "
          f"{inside['joint']}")
    return {"trials": trials, "inside": inside, "seconds": elapsed}


def coverage_lr(trials: int, seed: int = 0, sweeps: int = 3, out=None) -> dict:
    """The same coverage study at a fifth of the cost, through the likelihood-ratio statistic
    of the truth: the profile interval of ``p`` contains its true value exactly when
    ``LR_p = SSR(p fixed at the truth, the other refitted) - SSR_min <= z_0.975^2 = 3.84`` (the
    joint one when ``SSR(truth) - SSR_min <= chi2_2(0.95) = 5.99``); the fits are linearised
    and of the nearest matching only (at b = 0.33 SN1 and SN3 lie 20 % apart: no other
    matching fits).  Also records the linearised intervals."""

    true = geardyn.GearModel.seed_study(Omega=0.2).replace(**COVERAGE_TRUE)
    br = geardyn.continuation(true, "Omega", period_one_start(true), 1.0)
    sn = {sp.name: sp.value for sp in br.special_points}
    guess = geardyn.GearModel.seed_study().replace(**COVERAGE_GUESS)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    sink = open(out, "a") if out else None   # noqa: SIM115
    counts = {"b": 0, "chi": 0, "joint": 0, "b_lin": 0, "chi_lin": 0}
    kw = {"rel_sigma": 0.01, "omega_range": COVERAGE_RANGE, "intervals": "linear",
          "rematch": False}
    for trial in range(trials):
        truth = [sn["SN1"], sn["SN3"]] * sweeps + [sn["SN4"]] * sweeps
        noisy = [v * (1 + 0.01 * rng.standard_normal()) for v in truth]
        jumps = {"up": noisy[:2 * sweeps], "down": noisy[2 * sweeps:]}
        t1 = time.perf_counter()
        res = geardyn.identify(guess, jumps, **kw)
        s_min = float(res.residuals @ res.residuals)
        obs = np.array(noisy)
        s_truth = float(np.sum(((np.array(truth) - obs) / (0.01 * obs)) ** 2))
        lr = {"joint": s_truth - s_min}
        for p in ("b", "chi"):
            other = "chi" if p == "b" else "b"
            sub = geardyn.identify(guess.replace(**{p: COVERAGE_TRUE[p]}), jumps,
                                   params=(other,), **kw)
            lr[p] = float(sub.residuals @ sub.residuals) - s_min
        est = getattr(res, "best_fit", None) or res.estimate
        row = {"trial": trial, "seed": seed, "status": res.status, "ssr": s_min,
               "estimate": est, "ci95_linear": res.ci95, "stderr": res.stderr, "lr": lr,
               "wall": time.perf_counter() - t1, "events": [mm.event for mm in res.matches]}
        counts["b"] += lr["b"] <= 3.841458820694124
        counts["chi"] += lr["chi"] <= 3.841458820694124
        counts["joint"] += lr["joint"] <= 5.991464547107979
        for p in ("b", "chi"):
            counts[p + "_lin"] += res.ci95[p][0] <= COVERAGE_TRUE[p] <= res.ci95[p][1]
        _write(sink, row)
    if sink:
        sink.close()
    elapsed = time.perf_counter() - t0
    print(f"coverage (likelihood ratio) at b = 0.33, chi = 0.05, {sweeps} sweep(s), {trials} "
          f"trials ({elapsed:.0f} s): {counts}")
    return {"trials": trials, "inside": counts, "seconds": elapsed}


if __name__ == "__main__" and "--coverage" in __import__("sys").argv:
    import sys

    argv = sys.argv
    coverage(int(argv[argv.index("--coverage") + 1]),
             seed=int(argv[argv.index("--seed") + 1]) if "--seed" in argv else 0,
             out=argv[argv.index("--out") + 1] if "--out" in argv else None)


if __name__ == "__main__" and "--coverage-lr" in __import__("sys").argv:
    import sys

    argv = sys.argv
    coverage_lr(int(argv[argv.index("--coverage-lr") + 1]),
                seed=int(argv[argv.index("--seed") + 1]) if "--seed" in argv else 0,
                out=argv[argv.index("--out") + 1] if "--out" in argv else None)


def coverage_surrogate(trials: int = 2000, seed: int = 0, sweeps: int = 3, grid: int = 7) -> dict:
    """The coverage study on a surrogate forward model: each fold's Omega (SN1, SN3, SN4 of the
    b = 0.33, chi = 0.05 branch) solved exactly (Newton on its defining system) on a
    ``grid`` x ``grid`` lattice of b in [0.30, 0.36], chi in [0, 0.125] (+-5 standard errors),
    fitted by a bicubic polynomial (its error checked on the cell centres); then ``trials``
    noisy data sets, each fitted by bounded least squares on the surrogate, and the
    likelihood-ratio statistic of each true value against chi2_1(0.95) (the profile interval)
    and the linearised interval.  Cheap enough for thousands of trials."""
    import itertools as it

    import scipy.optimize

    from geardyn.identify.forward import FoldForward, jump_events

    t0 = time.perf_counter()
    true = geardyn.GearModel.seed_study(Omega=0.45).replace(**COVERAGE_TRUE)
    br = geardyn.continuation(true, "Omega", period_one_start(true), 1.0)
    ev = jump_events(br)
    sps = [sp for sp in ev["up"] if sp.name in ("SN1", "SN3")] + \
        [sp for sp in ev["down"] if sp.name == "SN4"]
    theta_true = np.array([COVERAGE_TRUE["b"], COVERAGE_TRUE["chi"]])
    folds = FoldForward(sps, ("b", "chi"), theta_true)
    bs, cs = np.linspace(0.30, 0.36, grid), np.linspace(0.0, 0.125, grid)

    def design(b, c):
        u, v = (np.asarray(b) - 0.33) / 0.03, (np.asarray(c) - 0.0625) / 0.0625
        return np.stack([u ** i * v ** j for i in range(4) for j in range(4)], axis=-1)

    pts = [(b, c) for b, c in it.product(bs, cs)]
    vals = np.array([folds(np.array(p), (0, 1, 2))[0] for p in pts])
    coef = np.linalg.lstsq(design(*np.array(pts).T), vals, rcond=None)[0]
    mids = [(b, c) for b, c in it.product(0.5 * (bs[1:] + bs[:-1]), 0.5 * (cs[1:] + cs[:-1]))][::5]
    exact = np.array([folds(np.array(p), (0, 1, 2))[0] for p in mids])
    err = float(np.max(np.abs(design(*np.array(mids).T) @ coef - exact) / exact))
    build = time.perf_counter() - t0
    w_true = design(*theta_true) @ coef
    truth = np.repeat(w_true[None, :], sweeps, axis=0).ravel()
    rng = np.random.default_rng(seed)
    z95, c2 = 1.959963984540054, 5.991464547107979
    hits = {"b": 0, "chi": 0, "joint": 0, "b_lin": 0, "chi_lin": 0}
    lr_chi = []

    def ssr_fit(obs, fixed=None):
        s = 0.01 * obs

        def res(x):
            th = x if fixed is None else (np.array([x[0], fixed[1]]) if fixed[0] == "chi"
                                          else np.array([fixed[1], x[0]]))
            return (np.tile(design(*th) @ coef, sweeps) - obs) / s
        x0 = theta_true if fixed is None else theta_true[[0 if fixed[0] == "chi" else 1]]
        lb = [0.2, 0.0] if fixed is None else ([0.2] if fixed[0] == "chi" else [0.0])
        sol = scipy.optimize.least_squares(res, x0, bounds=(lb, np.inf), xtol=1e-13,
                                           ftol=1e-13, gtol=1e-13)
        return float(sol.fun @ sol.fun), sol
    for _ in range(trials):
        obs = truth * (1 + 0.01 * rng.standard_normal(truth.size))
        s_min, sol = ssr_fit(obs)
        r_true = (truth - obs) / (0.01 * obs)
        hits["joint"] += float(r_true @ r_true) - s_min <= c2
        for k, p in enumerate(("b", "chi")):
            lr = ssr_fit(obs, ("chi" if p == "chi" else "b", theta_true[k]))[0] - s_min
            hits[p] += lr <= z95 ** 2
            if p == "chi":
                lr_chi.append(lr)
            jw = sol.jac
            se = math.sqrt(np.linalg.inv(jw.T @ jw)[k, k])
            hits[p + "_lin"] += abs(sol.x[k] - theta_true[k]) <= z95 * se
    elapsed = time.perf_counter() - t0
    print(f"surrogate coverage at b = 0.33, chi = 0.05, {sweeps} sweeps, {trials} trials "
          f"(bicubic surrogate, max relative error {err:.2g}; built in {build:.0f} s, "
          f"{elapsed:.0f} s in all): " + ", ".join(f"{k} {v / trials:.3f}" for k, v in
                                                   hits.items()))
    q = np.quantile(lr_chi, [0.5, 0.9, 0.95])
    print(f"  LR(chi) quantiles 50/90/95 %: {q[0]:.3f} {q[1]:.3f} {q[2]:.3f} (chi2_1: 0.455 "
          f"2.706 3.841)")
    return {"trials": trials, "hits": hits, "surrogate_error": err, "seconds": elapsed}


if __name__ == "__main__" and "--coverage-surrogate" in __import__("sys").argv:
    import sys

    coverage_surrogate(int(sys.argv[sys.argv.index("--coverage-surrogate") + 1]),
                       sweeps=int(sys.argv[sys.argv.index("--sweeps") + 1])
                       if "--sweeps" in sys.argv else 3)

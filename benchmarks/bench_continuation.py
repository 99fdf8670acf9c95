"""Benchmark: the complete b = 0.6 period-1 branch over Omega in [0.2, 2.0] (seed_study preset)
with all special points located.  Printed, not asserted (target <= 5 s after compilation)."""

from __future__ import annotations

import time

import geardyn
from geardyn.continuation import continuation, format_table
from geardyn.continuation.study import SEED_CLAIMS_B06, period_one_start


def main() -> dict:
    model = geardyn.GearModel.seed_study(Omega=0.2, b=0.6)
    # warm-up: compile (or load from cache) every kernel on a short branch
    continuation(model.replace(Omega=0.6), "Omega", period_one_start(model), 0.62)
    t0 = time.perf_counter()
    br = continuation(model, "Omega", period_one_start(model), 2.0)
    elapsed = time.perf_counter() - t0
    st = br.stats
    print(f"bench_continuation: b = 0.6 period-1 branch, Omega in [0.2, 2.0]: {elapsed:.3f} s "
          f"(target <= 5 s)")
    print(f"  points {st['points']}, corrector solves {st['corrector_solves']}, Newton "
          f"iterations {st['newton_iterations']}, rejected steps {st['rejected_steps']}")
    print(f"  end: {br.end_reason}")
    print(format_table(br.table(), "text"))
    sp = {s.name: s.value for s in br.special_points}
    grsn = [s for s in br.special_points if s.kind == "GR-SN"]
    pd = br.special("PD")
    print("  seed claims vs located:")
    if grsn:
        print(f"    GR2-SN2 ~ {SEED_CLAIMS_B06['GR2-SN2']}: located {grsn[0].name} at "
              f"{grsn[0].value:.6f}")
    if pd:
        print(f"    PD1 ~ {SEED_CLAIMS_B06['PD1']}: located PD1 at {pd[0].value:.6f}")
    print(f"    interval A {SEED_CLAIMS_B06['interval A']}: located events "
          + ", ".join(f"{k} {v:.4f}" for k, v in sp.items() if 0.5 < v < 0.75))
    return {"seconds": elapsed, "points": st["points"],
            "corrector_solves": st["corrector_solves"],
            "newton_iterations": st["newton_iterations"], "special_points": sp}


if __name__ == "__main__":
    main()

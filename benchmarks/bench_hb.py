"""Benchmark: frequency-response curves by harmonic balance next to exact shooting continuation.

1. NLvib's unilateral spring (2 states, ``x'' + 0.03 x' + x + 10 max(x - 1, 0) = 0.1 cos Omega
   tau``): an FRC of 200 points at H = 15 from Omega = 0.8 (``geardyn.hb.frc``), and the exact
   shooting continuation of the same branch (``geardyn.continuation``) over the same Omega
   range.  Issue 21 target: <= 1 s for the HB curve.
2. The largest lateral-torsional gear model shipped, ``AxialLateralTorsionalGear`` (10 states:
   mesh deflection, two lateral and two axial bearing coordinates; backlash surfaces
   ``delta = +-b``): the HB branch at H = 10 from Omega = 1.0 to 1.6 and the exact shooting
   continuation of the same range.  Issue 21 target: <= 10 s for HB.

Wall-clock and CPU seconds of this process (the CPU time approximates an idle machine's wall
clock on the shared 2-core machine), with the ratio exact / HB; printed, not asserted.
"""

from __future__ import annotations

import time

import geardyn
from geardyn.continuation import ContinuationOptions
from geardyn.hb.check import check
from geardyn.hb.frc import DEFAULT_OPTIONS, frc
from geardyn.models import AxialLateralTorsionalGear, OneSidedStop


def _timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def _row(name, br, wall, cpu):
    print(f"  {name:<28s} {len(br):5d} points  Omega [{br.param.min():.4f}, "
          f"{br.param.max():.4f}]  {wall:7.2f} s wall  {cpu:7.2f} s CPU  "
          f"special {[sp.name for sp in br.special_points]}")


def nlvib(points: int = 200, H: int = 15) -> dict:
    m = OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1.0, amplitude=0.1,
                     Omega=0.8)
    frc(m, 0.85, H=H)  # compile and warm the caches
    opts = ContinuationOptions(**DEFAULT_OPTIONS, max_points=points)
    hbb, w_hb, c_hb = _timed(lambda: frc(m, 1.6, H=H, options=opts))
    top = float(hbb.param[-1])
    ex, w_ex, c_ex = _timed(lambda: geardyn.continuation(m, "Omega", [0.0, 0.0], top))
    print(f"NLvib unilateral spring, H = {H} (target: 200 HB points <= 1 s)")
    _row(f"harmonic balance H = {H}", hbb, w_hb, c_hb)
    _row("exact shooting continuation", ex, w_ex, c_ex)
    print(f"  exact / HB: {w_ex / w_hb:.2f}x wall, {c_ex / c_hb:.2f}x CPU; HB "
          f"{1e3 * c_hb / len(hbb):.2f} ms CPU per point")
    return {"hb_cpu": c_hb, "exact_cpu": c_ex, "points": len(hbb)}


def lateral(H: int = 10, lo: float = 1.0, hi: float = 1.6) -> dict:
    m = AxialLateralTorsionalGear(Omega=lo)
    hbb, w_hb, c_hb = _timed(lambda: frc(m, hi, H=H))
    ex, w_ex, c_ex = _timed(lambda: geardyn.continuation(m, "Omega",
                                                         list(m.static_equilibrium), hi))
    print(f"AxialLateralTorsionalGear (d = {m.dimension}), H = {H} "
          f"({(2 * H + 1) * m.dimension} coefficients; target <= 10 s)")
    _row(f"harmonic balance H = {H}", hbb, w_hb, c_hb)
    _row("exact shooting continuation", ex, w_ex, c_ex)
    c = check(hbb.orbit(len(hbb) // 2))
    print(f"  exact / HB: {w_ex / w_hb:.2f}x wall, {c_ex / c_hb:.2f}x CPU; {c.summary()}")
    return {"hb_cpu": c_hb, "exact_cpu": c_ex, "points": len(hbb)}


def main() -> dict:
    return {"nlvib": nlvib(), "lateral": lateral()}


if __name__ == "__main__":
    main()

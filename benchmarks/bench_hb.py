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
clock on the shared 2-core machine), with the ratio exact / HB; printed, not asserted.  The
BLAS is held to one thread (unless the environment says otherwise): HB's matrices are
(2 H + 1) d square, far too small for threads, and on a loaded machine OpenBLAS threads that
spin for a core multiply the CPU time of ``eig`` / ``svd`` by ten or more (measured: the NLvib
FRC at H = 20 took 23 s CPU with the default threads, 2.1 s with one).  The profile lines give
each part's share of the HB run (cProfile, so the shares, not the seconds, are the figures).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import cProfile  # noqa: E402
import pstats  # noqa: E402
import time  # noqa: E402

import geardyn  # noqa: E402
from geardyn.continuation import ContinuationOptions  # noqa: E402
from geardyn.hb.check import check  # noqa: E402
from geardyn.hb.frc import DEFAULT_OPTIONS, frc  # noqa: E402
from geardyn.models import AxialLateralTorsionalGear, OneSidedStop  # noqa: E402

#: the parts of an HB continuation step whose share the profile prints (file, function)
PARTS = (("hb/residual.py", "evaluate", "residual + Jacobian (event-driven quadrature)"),
         ("hb/kernels.py", "assemble", "  of which the convolution assembly (numba)"),
         ("hb/residual.py", "switching", "  of which the switching phases (numba)"),
         ("hb/hill.py", "hill", "Hill's eigenproblem"),
         ("_linalg.py", "solve", "linear solves (Newton)"),
         ("_linalg.py", "svd", "tangent SVD (continuation)"))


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
          f"{1e3 * c_hb / len(hbb):.2f} ms CPU per point, {200.0 * c_hb / len(hbb):.2f} s "
          f"CPU for 200 points")
    profile(lambda: frc(m, 1.6, H=H, options=opts))
    return {"hb_cpu": c_hb, "exact_cpu": c_ex, "points": len(hbb)}


def profile(fn) -> None:
    """Print the share of each of ``PARTS`` in the cumulative time of ``fn`` (cProfile)."""
    prof = cProfile.Profile()
    prof.runcall(fn)
    stats = pstats.Stats(prof).stats
    total = max(ct for (_, _, name), (_, _, _, ct, _) in stats.items() if name == "frc")
    for path, func, label in PARTS:
        cum = sum(ct for (fname, _, name), (_, _, _, ct, _) in stats.items()
                  if name == func and fname.endswith(path))
        print(f"    {label:<48s} {100.0 * cum / total:5.1f} %")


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

"""Benchmark: the lean map mode against the full map (printed as ratios, same run).

(a) a Figure-1-like workload: a multi-initial-condition bifurcation diagram over Omega at b = 0.6
    (seed study preset), reduced size;
(b) the basin workload: 1000 x 1000 one-period maps of the cell centres of the default basin
    window at Omega = 0.61 (what simple cell mapping computes).

Each workload runs in both modes, alternately, several times; the best times are compared and
the results are checked to be identical (Poincare points, labels, impacts).  Also printed: how
many grid steps per trajectory-period each mode resolves exactly (the lean mode saves the
steps with a turning point only; crossing steps are resolved exactly in both modes, so the
ratio is bounded by the share of turning-point steps of the workload).
"""

from __future__ import annotations

import sys
import time

import numba
import numpy as np

import geardyn
import geardyn.basins as gb
from geardyn.kernels.layout import ST_P, ST_Q, ST_STATUS
from geardyn.kernels.periodmap import strobe_batch


def _best(fn, repeats):
    """Best wall and CPU times of ``repeats`` calls of ``fn`` per mode, the modes alternating:
    ``({False: (wall, cpu), True: (wall, cpu)}, results)``.  The CPU time (all threads) is the
    steadier figure on a shared machine."""
    times = {False: [], True: []}
    out = {}
    for _ in range(repeats):
        for lean in (False, True):
            t0 = time.perf_counter()
            c0 = time.process_time()
            out[lean] = fn(lean)
            times[lean].append((time.perf_counter() - t0, time.process_time() - c0))
    best = {k: (min(t[0] for t in v), min(t[1] for t in v)) for k, v in times.items()}
    return best, out


def _report(best):
    (wf, cf), (wl, cl) = best[False], best[True]
    return (f"full {wf:.3f} s wall / {cf:.3f} s CPU, lean {wl:.3f} s / {cl:.3f} s: lean / full "
            f"speed-up {wf / wl:.2f}x wall, {cf / cl:.2f}x CPU (target >= 2.5x: "
            f"{'met' if cf / cl >= 2.5 else 'NOT met'})")


def _steps_resolved(args, y0):
    """Exactly resolved grid steps per trajectory-period over one period: (full, lean)."""
    from numba import njit

    from geardyn.kernels.layout import N_STATS
    from geardyn.kernels.periodmap import reset_stats
    from geardyn.kernels.stepper import lean_stays, region_of, resolve_step, stays_in_region

    @njit
    def count(coef, endmap, h, b, y0):
        full = 0
        lean = 0
        x = np.empty(2)
        jac = np.eye(2)
        st = np.empty(N_STATS)
        log = np.empty((0, 4))
        for i in range(y0.shape[0]):
            x[0] = y0[i, 0]
            x[1] = y0[i, 1]
            reset_stats(st, x[0])
            r = region_of(x[0], b)
            for k in range(endmap.shape[0]):
                x1 = x[0]
                x2 = x[1]
                n1 = endmap[k, r, 0, 0] * x1 + endmap[k, r, 0, 1] * x2 + endmap[k, r, 0, 2]
                n2 = endmap[k, r, 1, 0] * x1 + endmap[k, r, 1, 1] * x2 + endmap[k, r, 1, 2]
                if stays_in_region(x1, x2, n1, n2, r, b, h):
                    x[0] = n1
                    x[1] = n2
                    continue
                full += 1
                if not lean_stays(coef, k, r, x1, x2, n1, n2, h, b):
                    lean += 1
                r = resolve_step(coef, endmap, k, h, b, x, r, jac, False, st, log, 0.0)
                if r < 0:
                    break
        return full, lean

    f, le = count(*args, y0)
    return f / len(y0), le / len(y0)


class _KernelClock:
    """Wall time spent in ``geardyn.kernels.sweep.run_tasks`` (the diagram's compiled part)."""

    def __init__(self):
        import geardyn.kernels.sweep as K

        self.K = K
        self.inner = K.run_tasks
        self.seconds = 0.0

    def __enter__(self):
        def timed(*a):
            t0 = time.perf_counter()
            out = self.inner(*a)
            self.seconds += time.perf_counter() - t0
            return out

        self.K.run_tasks = timed
        return self

    def __exit__(self, *exc):
        self.K.run_tasks = self.inner


def figure1(n_values=48, repeats=3):
    model = geardyn.GearModel.seed_study(b=0.6)
    values = np.linspace(0.2, 2.0, n_values)
    kw = dict(grid=(3, 3), transient=300, record=64, lle_periods=300, max_period=16,
              settle_tol=0.0, progress=False)
    geardyn.bifurcation_diagram(model, "Omega", values[:2], lean=True, **kw)  # compile
    geardyn.bifurcation_diagram(model, "Omega", values[:2], lean=False, **kw)
    kernel = {False: [], True: []}

    def run(lean):
        with _KernelClock() as clock:
            out = geardyn.bifurcation_diagram(model, "Omega", values, lean=lean, **kw)
        kernel[lean].append(clock.seconds)
        return out

    best, ds = _best(run, repeats)
    kf, kl = min(kernel[False]), min(kernel[True])
    a, c = ds[False], ds[True]
    same = all(np.array_equal(a[v].values, c[v].values)
               for v in ("label", "period", "p", "q", "status", "motion"))
    diff = max(float(np.nanmax(np.abs(a[v].values - c[v].values))) for v in ("y1", "y2", "lle"))
    work = int(a["work"].sum())
    print(f"  (a) Figure-1-like diagram, b = 0.6, {n_values} values of Omega in [0.2, 2], "
          f"{a.sizes['run']} runs each, {work} periods:")
    print(f"      {_report(best)}")
    print(f"      labels, periods, impacts identical: {same}; max |difference| of points and "
          f"exponents {diff:.1e}")
    print(f"      compiled sweep kernel alone: full {kf:.3f} s, lean {kl:.3f} s: "
          f"speed-up {kf / kl:.2f}x wall (the rest is tables, census and the Dataset)")


def basin(n=1000, omega=0.61, repeats=3):
    model = geardyn.GearModel.seed_study(b=0.6, Omega=omega)
    args = geardyn.propagators(model).args
    (a1, b1), (a2, b2) = gb.DEFAULT_WINDOW
    i1, i2 = np.divmod(np.arange(n * n), n)
    y0 = np.ascontiguousarray(np.column_stack((a1 + (i1 + 0.5) * (b1 - a1) / n,
                                               a2 + (i2 + 0.5) * (b2 - a2) / n)))
    for lean in (False, True):
        strobe_batch(*args, y0[:64], 1, 0, False, 1e6, lean)
    best, out = _best(lambda lean: strobe_batch(*args, y0, 1, 0, False, 1e6, lean), repeats)
    (yf, _, _, sf), (yl, _, _, sl) = out[False], out[True]
    ok = sf[:, ST_STATUS] == 0
    same = all(np.array_equal(sf[:, c], sl[:, c]) for c in (ST_STATUS, ST_P, ST_Q))
    diff = float(np.max(np.abs(yf[ok] - yl[ok])))
    rf, rl = _steps_resolved(args, y0[:: max(1, len(y0) // 20000)])
    print(f"  (b) basin workload, Omega = {omega}, {n} x {n} one-period maps of the window "
          f"{gb.DEFAULT_WINDOW}:")
    print(f"      {_report(best)}")
    print(f"      impacts and status identical: {same}; max |difference| of the image states "
          f"{diff:.1e}")
    print(f"      exactly resolved steps per trajectory-period: full {rf:.2f}, lean {rl:.2f} "
          f"(of {args[1].shape[0]})")


def main(quick=False):
    print(f"bench_lean: lean map mode vs full map, {numba.get_num_threads()} threads")
    figure1(24 if quick else 48)
    basin(300 if quick else 1000)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)

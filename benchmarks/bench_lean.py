"""Benchmark: the lean map mode against the full map (printed as ratios, same run).

(a) a Figure-1-like workload: a multi-initial-condition bifurcation diagram over Omega at b = 0.6
    (seed study preset), reduced size;
(b) the basin workload: 1000 x 1000 one-period maps of the cell centres of the default basin
    window at Omega = 0.61 (what simple cell mapping computes).

Each workload runs in both modes, alternately, several times; the best times are compared and
the results are checked to be identical (Poincare points, labels, impacts).  Also printed for
the basin workload: the grid steps per trajectory-period by kind in each mode and the CPU time
per kind.  The lean mode computes bitwise the full map's states, so a crossing step costs
about the same in both modes (the same root, the same polynomial evaluations, only the event
loop's overhead saved); the printed "bitwise ceiling" is the ratio the lean mode would reach if
every other step were free.
"""

from __future__ import annotations

import sys
import time

import numba
import numpy as np
from numba import njit

import geardyn
import geardyn.basins as gb
from geardyn.kernels.layout import (
    EV_TURNING,
    MAX_EVENTS_PER_STEP,
    N_STATS,
    ST_NLOG,
    ST_P,
    ST_Q,
    ST_STATUS,
)
from geardyn.kernels.periodmap import strobe_batch
from geardyn.kernels.stepper import (
    _endpoint,
    chord_bounds,
    chord_stays,
    lean_cross,
    lean_stays,
    region_of,
    resolve_step,
    stays_in_region,
)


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


@njit(cache=True)
def _record(buf, n, k, r, x1, x2):
    """Store the step inputs (k, r, x1, x2) as row ``n`` of ``buf`` while it has room; returns
    the rows filled."""
    if n >= buf.shape[0]:
        return n
    buf[n, 0] = k
    buf[n, 1] = r
    buf[n, 2] = x1
    buf[n, 3] = x2
    return n + 1


@njit(cache=True)
def _classify(coef, endmap, bounds, h, b, y0, cap):
    """One period from each row of ``y0`` (the states of both modes are bitwise the same).
    Counts of grid steps per kind -- full map: fast path, resolved without a crossing (turning
    points), resolved with crossings; lean map: chord enclosure, fast-path test, Hermite
    enclosure, ``lean_cross``, ``resolve_step`` -- and the inputs (k, r, y1, y2) of up to
    ``cap`` crossing steps and chord-enclosure steps."""
    full = np.zeros(3, dtype=np.int64)
    lean = np.zeros(5, dtype=np.int64)
    cross = np.empty((cap, 4))
    chord = np.empty((cap, 4))
    nx = 0
    nch = 0
    x = np.empty(2)
    jac = np.eye(2)
    st = np.zeros(N_STATS)
    log = np.zeros((MAX_EVENTS_PER_STEP + 1, 4))
    for i in range(y0.shape[0]):
        x1 = y0[i, 0]
        x2 = y0[i, 1]
        r = region_of(x1, b)
        for k in range(endmap.shape[0]):
            n1, n2 = _endpoint(endmap, k, r, x1, x2)
            fast = stays_in_region(x1, x2, n1, n2, r, b, h)
            ch = chord_stays(bounds, k, r, x1, x2, n1, n2, b)
            if fast or ch or lean_stays(coef, k, r, x1, x2, n1, n2, h, b):
                full[0 if fast else 1] += 1
                lean[0 if ch else (1 if fast else 2)] += 1
                if ch:
                    nch = _record(chord, nch, k, r, x1, x2)
                x1 = n1
                x2 = n2
                continue
            ok = lean_cross(coef, endmap, k, h, b, r, x1, x2, n1, n2, False, 1.0, 0.0, 0.0,
                            1.0)[0]
            lean[3 if ok else 4] += 1
            x[0] = x1
            x[1] = x2
            st[ST_NLOG] = 0.0
            r1 = resolve_step(coef, endmap, k, h, b, x, r, jac, False, st, log, 0.0)
            crossings = 0
            for e in range(min(int(st[ST_NLOG]), log.shape[0])):
                if log[e, 3] != EV_TURNING:
                    crossings += 1
            full[2 if crossings > 0 else 1] += 1
            if crossings > 0:
                nx = _record(cross, nx, k, r, x1, x2)
            r = r1
            x1 = x[0]
            x2 = x[1]
            if r < 0 or not (abs(x1) < 1e6 and abs(x2) < 1e6):
                break
    return full, lean, cross[:nx], chord[:nch]


@njit(cache=True)
def _time_kind(coef, endmap, bounds, h, b, steps, kind, reps):
    """Run one kind of step computation over the recorded inputs ``reps`` times: 0
    resolve_step (the full map's crossing step), 1 lean_cross, 2 the full map's fast-path
    step, 3 the lean map's chord step.  Returns a checksum."""
    x = np.empty(2)
    jac = np.eye(2)
    st = np.zeros(N_STATS)
    log = np.empty((0, 4))
    s = 0.0
    for _ in range(reps):
        for i in range(steps.shape[0]):
            k = int(steps[i, 0])
            r = int(steps[i, 1])
            x1 = steps[i, 2]
            x2 = steps[i, 3]
            n1, n2 = _endpoint(endmap, k, r, x1, x2)
            if kind == 0:
                x[0] = x1
                x[1] = x2
                resolve_step(coef, endmap, k, h, b, x, r, jac, False, st, log, 0.0)
                s += x[0]
            elif kind == 1:
                s += lean_cross(coef, endmap, k, h, b, r, x1, x2, n1, n2, False, 1.0, 0.0, 0.0,
                                1.0)[2]
            elif kind == 2:
                s += n1 if stays_in_region(x1, x2, n1, n2, r, b, h) else n2
            else:
                s += n1 if chord_stays(bounds, k, r, x1, x2, n1, n2, b) else n2
    return s


def _step_profile(args, y0, cpu_full, cpu_lean, reps=3):
    """Steps by kind per trajectory-period and CPU time per kind (see ``_classify``); with the
    measured CPU seconds per trajectory-period of each mode (``cpu_full``, ``cpu_lean``),
    prints the share of the crossing steps and the ratio the lean map would reach if every
    step but the crossings were free."""
    coef, endmap, h, b = args
    bounds = chord_bounds(coef)
    full, lean, cross, chord = _classify(coef, endmap, bounds, h, b, y0, 200000)
    m = len(y0)
    n_cross = full[2] / m
    ns = {}
    for kind, steps in ((0, cross), (1, cross), (2, chord), (3, chord)):
        _time_kind(coef, endmap, bounds, h, b, steps[:8], kind, 1)
        best = np.inf
        for _ in range(reps):
            c0 = time.process_time()
            _time_kind(coef, endmap, bounds, h, b, steps, kind, 3)
            best = min(best, (time.process_time() - c0) / (3 * max(len(steps), 1)))
        ns[kind] = best * 1e9
    per_full = cpu_full * 1e9
    per_lean = cpu_lean * 1e9
    print(f"      steps per trajectory-period (of {endmap.shape[0]}): full map: fast path "
          f"{full[0] / m:.2f}, resolved turning-point steps {full[1] / m:.2f}, crossing steps "
          f"{n_cross:.2f}; lean map: chord enclosure {lean[0] / m:.2f}, fast-path test "
          f"{lean[1] / m:.2f}, Hermite enclosure {lean[2] / m:.3f}, lean_cross "
          f"{lean[3] / m:.3f}, resolve_step {lean[4] / m:.4f}")
    print(f"      CPU time per step (one thread): crossing step {ns[0]:.0f} ns full "
          f"(resolve_step), {ns[1]:.0f} ns lean (lean_cross); other steps {ns[2]:.1f} ns "
          f"full (fast path), {ns[3]:.1f} ns lean (chord test)")
    print(f"      per trajectory-period: full {per_full:.0f} ns, lean {per_lean:.0f} ns CPU, of "
          f"which crossings ~{n_cross * ns[1]:.0f} ns ({n_cross * ns[1] / per_lean:.0%}); "
          f"bitwise ceiling with every other step free: {per_full / (n_cross * ns[1]):.2f}x")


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
    args = geardyn.stroboscopic.propagators(model).args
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
    print(f"  (b) basin workload, Omega = {omega}, {n} x {n} one-period maps of the window "
          f"{gb.DEFAULT_WINDOW}:")
    print(f"      {_report(best)}")
    print(f"      impacts and status identical: {same}; max |difference| of the image states "
          f"{diff:.1e}")
    _step_profile(args, y0[:: max(1, len(y0) // 100000)], best[False][1] / len(y0),
                  best[True][1] / len(y0))


def main(quick=False):
    print(f"bench_lean: lean map mode vs full map, {numba.get_num_threads()} threads")
    figure1(24 if quick else 48)
    basin(300 if quick else 1000)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)

"""Classification of runs: periodic (period n), unresolved, chaotic, divergent.

The period of recorded Poincare points is the smallest ``n <= max_period`` with
``max_j |x_{j+n} - x_j|_inf <= period_tol (1 + max_j |x_j|_inf)`` (``PERIOD_TOL = 1e-6`` unless
a caller passes its own), or its smallest divisor whose residual clearly decays over the record
(a slowly converging cycle next to a period doubling).  One implementation, the compiled
``geardyn.kernels.sweep.detect_period``: the diagram kernel calls it on every run, Python callers
(``simulate`` on the command line, ``geardyn.gears.response``) through ``detect_period`` here.
This module also turns (period, largest exponent, status) into a motion type:

* ``divergent``: the run left ``|y| <= bound`` or chattered (status != 0);
* ``periodic``: a period ``1 <= n <= max_period`` was detected;
* ``chaotic``: aperiodic and the largest exponent exceeds ``chaos_margin`` (per unit tau);
* ``unresolved``: no period ``<= max_period`` was detected and the largest exponent does not
  exceed ``chaos_margin`` (``UNRESOLVED_REASON``).  Such a run is *not* called quasi-periodic:
  in this one-degree-of-freedom model a Neimark-Sacker bifurcation cannot occur (Liouville: a
  complex multiplier pair has modulus ``exp(-zeta cos(beta) n T) < 1``), so no invariant torus
  exists; the run is an orbit of period above ``max_period`` or a transient that has not
  settled (slow convergence next to a bifurcation).
"""

from __future__ import annotations

import numpy as np

from .. import _checks
from ..kernels.layout import STATUS_OK
from ..kernels.sweep import detect_period as _detect
from ..shooting import orbit_label

PERIODIC, UNRESOLVED, CHAOTIC, DIVERGENT = 0, 1, 2, 3
QUASI_PERIODIC = UNRESOLVED  # the former name of the code (kept for callers)
MOTIONS = ("periodic", "unresolved", "chaotic", "divergent")
#: why a run is "unresolved" (the report and the figures say so)
UNRESOLVED_REASON = ("no period <= max_period detected and largest exponent <= the chaos "
                     "margin: a period above max_period or a transient that has not settled "
                     "(Neimark-Sacker bifurcations, hence invariant tori, cannot occur in this "
                     "model)")

#: default margin on the largest exponent (per unit tau) for "chaotic"
CHAOS_MARGIN = 5e-3
#: default relative tolerance of period detection (``detect_period``, the diagrams' period_tol)
PERIOD_TOL = 1e-6
#: fewest recorded points in which ``detect_period`` looks for a period
MIN_PERIOD_RECORD = 4


def detect_period(points, max_period: int = 64, tol: float = PERIOD_TOL) -> int:
    """The period of the recorded section points ``points`` (m, 2), 0 when none is found.

    The smallest ``n <= max_period`` with ``max_j |x_{j+n} - x_j|_inf <= tol (1 + max|x|)``
    (or its smallest divisor whose residual decays over the record, see the module docstring),
    looked for only where the record holds two whole cycles (``2 n <= m``) and at least
    ``MIN_PERIOD_RECORD`` points; 0 as well when a point is not finite.  The compiled
    ``geardyn.kernels.sweep.detect_period`` computes it (the rule of the diagrams).
    """
    max_period = _checks.as_count(max_period, "max_period", 1)
    tol = _checks.as_positive(tol, "tol")
    pts = np.ascontiguousarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must be recorded states of shape (m, 2), got shape "
                         f"{np.shape(points)}")
    if pts.shape[0] < MIN_PERIOD_RECORD:
        return 0
    return int(_detect(pts, min(max_period, pts.shape[0] // 2), tol))


def motion_codes(period, lle, status, chaos_margin: float = CHAOS_MARGIN) -> np.ndarray:
    """Motion code (``PERIODIC`` ...) of every run (arrays broadcast together)."""
    period = np.asarray(period)
    lle = np.asarray(lle, dtype=float)
    status = np.asarray(status)
    out = np.full(np.broadcast(period, lle, status).shape, UNRESOLVED, dtype=np.int8)
    chaotic = np.isfinite(lle) & (lle > chaos_margin)
    out[chaotic] = CHAOTIC
    out[period > 0] = PERIODIC
    out[status != STATUS_OK] = DIVERGENT
    return out


def motion_names(codes) -> np.ndarray:
    """Names of motion codes (object array of str)."""
    names = np.array(MOTIONS, dtype=object)
    return names[np.asarray(codes, dtype=np.int64)]


def run_labels(period, p, q, codes) -> np.ndarray:
    """``"n-p-q"`` (``geardyn.shooting.orbit_label``) for periodic runs, the motion name
    otherwise (object array of str)."""
    period = np.asarray(period)
    p = np.asarray(p)
    q = np.asarray(q)
    codes = np.asarray(codes)
    out = np.empty(codes.shape, dtype=object)
    flat_out = out.reshape(-1)
    for i, (n, pp, qq, c) in enumerate(zip(period.reshape(-1), p.reshape(-1), q.reshape(-1),
                                           codes.reshape(-1), strict=True)):
        flat_out[i] = orbit_label(n, pp, qq, True) if c == PERIODIC else MOTIONS[int(c)]
    return out


def period_label(n: int) -> str:
    """``"P-n"`` (the seed's notation for a period-n motion)."""
    return f"P-{int(n)}"

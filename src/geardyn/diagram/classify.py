"""Classification of runs: periodic (period n), unresolved, chaotic, divergent.

The kernel (``geardyn.kernels.sweep``) detects the period on the recorded Poincare points: the
smallest ``n <= max_period`` with ``max_j |x_{j+n} - x_j|_inf <= period_tol (1 + scale)``.  This
module turns (period, largest exponent, status) into a motion type:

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

from ..kernels.layout import STATUS_OK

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
    """``"n-p-q"`` for periodic runs, the motion name otherwise (object array of str)."""
    period = np.asarray(period)
    p = np.asarray(p)
    q = np.asarray(q)
    codes = np.asarray(codes)
    out = np.empty(codes.shape, dtype=object)
    flat_out = out.reshape(-1)
    for i, (n, pp, qq, c) in enumerate(zip(period.reshape(-1), p.reshape(-1), q.reshape(-1),
                                           codes.reshape(-1), strict=True)):
        flat_out[i] = f"{int(n)}-{int(pp)}-{int(qq)}" if c == PERIODIC else MOTIONS[int(c)]
    return out


def period_label(n: int) -> str:
    """``"P-n"`` (the seed's notation for a period-n motion)."""
    return f"P-{int(n)}"

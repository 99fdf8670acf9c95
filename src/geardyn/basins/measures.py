"""Basin fractions and basin-boundary measures.

* ``fractions``: share of the window per outcome with the binomial standard error
  ``sqrt(f (1 - f) / N)`` (as if the N cells were independent samples; for a grid this is a
  conservative scale of the sampling error, not a rigorous bound).
* ``basin_entropy``: Daza et al. (Sci. Rep. 6, 31416, 2016).  The grid is covered by boxes of
  ``box x box`` cells; in each box the Gibbs entropy ``S = -sum_j p_j ln p_j`` of the outcome
  shares; ``Sb`` is the mean over all boxes, ``Sbb`` the mean over boxes that meet a boundary
  (``S > 0``).  ``Sbb > ln 2`` is a sufficient condition for a fractal boundary.
* ``uncertainty_exponent``: Grebogi, McDonald, Ott & Yorke (Phys. Lett. A 99, 415, 1983), by
  refinement of the perturbation with the exact mapper: the fraction ``f(eps)`` of random
  initial conditions whose outcome changes when displaced by ``+-eps`` along y1 scales as
  ``eps^alpha``; the boundary's box-counting dimension is ``d = 2 - alpha`` (``alpha = 1``:
  smooth boundary, ``alpha < 1``: fractal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def fractions(labels, keys) -> dict:
    """``{key: (fraction, standard error, count)}`` of each outcome in ``keys``."""
    lab = np.asarray(labels).ravel()
    n = lab.size
    out = {}
    for k in keys:
        c = int(np.count_nonzero(lab == k))
        f = c / n
        out[k] = (f, float(np.sqrt(f * (1.0 - f) / n)), c)
    return out


def basin_entropy(labels, box: int = 5) -> tuple[float, float]:
    """``(Sb, Sbb)`` of a label grid with boxes of ``box x box`` cells (see module)."""
    lab = np.asarray(labels)
    if lab.ndim != 2:
        raise ValueError(f"labels must be a 2-D grid, got shape {lab.shape}")
    if isinstance(box, bool) or not isinstance(box, int | np.integer) or box < 1:
        raise ValueError(f"box must be an integer >= 1, got {box!r}")
    n1, n2 = (lab.shape[0] // box) * box, (lab.shape[1] // box) * box
    if n1 == 0 or n2 == 0:
        raise ValueError(f"box {box} is larger than the grid {lab.shape}")
    blocks = lab[:n1, :n2].reshape(n1 // box, box, n2 // box, box).transpose(0, 2, 1, 3)
    blocks = blocks.reshape(-1, box * box)
    values = np.unique(blocks)
    s = np.zeros(len(blocks))
    for v in values:
        p = (blocks == v).mean(axis=1)
        nz = p > 0
        s[nz] -= p[nz] * np.log(p[nz])
    sb = float(s.mean())
    bnd = s > 0
    sbb = float(s[bnd].mean()) if bnd.any() else 0.0
    return sb, sbb


@dataclass(frozen=True)
class UncertaintyResult:
    """Uncertainty exponent ``alpha`` (+- standard error of the log-log fit) and the boundary
    dimension ``d = 2 - alpha``; ``eps``, ``f`` and ``counts`` are the data of the fit."""

    alpha: float
    alpha_se: float
    dimension: float
    eps: np.ndarray
    f: np.ndarray
    counts: np.ndarray
    n_samples: int


def uncertainty_exponent(mapper, *, eps=None, n_samples: int = 2000, seed: int = 0,
                         window=None) -> UncertaintyResult:
    """Uncertainty exponent by refinement of the perturbation (see module docstring).

    ``mapper.map_points`` labels the random initial conditions and their ``+-eps``
    displacements along y1 (use an exact mapper, e.g. ``RecurrenceMapper``, whose labels are
    those of each point's own trajectory).  ``eps`` defaults to 6 values from 1e-1 to 1e-4
    times the window's y1 width.
    """
    (a1, b1), (a2, b2) = mapper.grid.window if window is None else window
    w = b1 - a1
    eps = w * np.geomspace(1e-1, 1e-4, 6) if eps is None else np.asarray(eps, dtype=float)
    if np.any(~np.isfinite(eps)) or np.any(eps <= 0):
        raise ValueError(f"eps must be finite and > 0, got {eps!r}")
    n_samples = int(n_samples)
    if n_samples < 10:
        raise ValueError(f"n_samples must be >= 10, got {n_samples}")
    rng = np.random.default_rng(seed)
    emax = float(eps.max())
    x = np.column_stack((rng.uniform(a1 + emax, b1 - emax, n_samples),
                         rng.uniform(a2, b2, n_samples)))
    pts = [x]
    for e in eps:
        pts.append(x + [e, 0.0])
        pts.append(x - [e, 0.0])
    lab = mapper.map_points(np.vstack(pts)).reshape(2 * len(eps) + 1, n_samples)
    base = lab[0]
    counts = np.array([np.count_nonzero((lab[1 + 2 * k] != base) | (lab[2 + 2 * k] != base))
                       for k in range(len(eps))])
    f = counts / n_samples
    good = counts > 0
    if good.sum() >= 2:
        le, lf = np.log(eps[good]), np.log(f[good])
        wts = np.sqrt(counts[good])  # Poisson weights
        A = np.column_stack((le, np.ones_like(le))) * wts[:, None]
        coef, res, *_ = np.linalg.lstsq(A, lf * wts, rcond=None)
        alpha = float(coef[0])
        dof = max(int(good.sum()) - 2, 1)
        r = lf * wts - A @ coef
        cov = np.linalg.pinv(A.T @ A) * float(r @ r) / dof
        # at least the counting error of the two end points
        se = float(np.sqrt(max(cov[0, 0], 0.0)))
        se_count = float(np.sqrt(1.0 / counts[good][0] + 1.0 / counts[good][-1])
                         / abs(le[0] - le[-1]))
        alpha_se = max(se, se_count)
    else:
        alpha, alpha_se = float("nan"), float("nan")
    return UncertaintyResult(alpha=alpha, alpha_se=alpha_se, dimension=2.0 - alpha, eps=eps,
                             f=f, counts=counts, n_samples=n_samples)

"""Floquet multipliers of a periodic orbit and the test functions of its bifurcations.

For an n-periodic orbit of the stroboscopic map with monodromy ``M = D P^n``:

* stable iff every multiplier (eigenvalue of ``M``) has modulus < 1;
* saddle-node (fold): a multiplier crosses +1; test function ``det(M - I)``;
* period doubling (flip): a multiplier crosses -1; test function ``det(M + I)``;
* Neimark-Sacker: a complex pair crosses the unit circle; test function
  ``prod_{i<j} (lambda_i lambda_j - 1)`` (the bialternate-product determinant; ``det M - 1`` in
  two dimensions), meaningful while the pair is complex.

In the gear model ``det M = exp(-2 zeta cos(beta) n T) < 1`` (Liouville), so a complex pair has
modulus ``sqrt(det M) < 1`` and Neimark-Sacker cannot occur; the functions are general.
"""

from __future__ import annotations

import numpy as np


def multipliers(monodromy) -> np.ndarray:
    """Eigenvalues of the monodromy matrix (complex), sorted by decreasing modulus."""
    lam = np.linalg.eigvals(np.asarray(monodromy, dtype=float)).astype(complex)
    return lam[np.argsort(-np.abs(lam), kind="stable")]


def is_stable(mults, margin: float = 0.0) -> bool:
    """All multipliers strictly inside the circle of radius ``1 - margin``."""
    return bool(np.all(np.abs(mults) < 1.0 - margin))


def fold_test(monodromy) -> float:
    """``det(M - I)``: changes sign where a real multiplier crosses +1."""
    m = np.asarray(monodromy, dtype=float)
    return float(np.linalg.det(m - np.eye(m.shape[0])))


def flip_test(monodromy) -> float:
    """``det(M + I)``: changes sign where a real multiplier crosses -1."""
    m = np.asarray(monodromy, dtype=float)
    return float(np.linalg.det(m + np.eye(m.shape[0])))


def ns_test(monodromy) -> float:
    """``prod_{i<j}(lambda_i lambda_j - 1)``: zero where a complex pair has modulus 1."""
    lam = multipliers(monodromy)
    val = 1.0 + 0.0j
    for i in range(len(lam)):
        for j in range(i + 1, len(lam)):
            val *= lam[i] * lam[j] - 1.0
    return float(val.real)


def has_complex_pair(mults, tol: float = 1e-12) -> bool:
    return bool(np.any(np.abs(np.imag(mults)) > tol * np.maximum(1.0, np.abs(mults))))


def escape_type(mults) -> str | None:
    """How the orbit is unstable: ``"+1"`` (a real multiplier > 1, fold side), ``"-1"`` (a real
    multiplier < -1, flip side), ``"complex"`` (a complex pair outside), or None if stable."""
    lam = np.asarray(mults)
    out = lam[np.abs(lam) >= 1.0]
    if out.size == 0:
        return None
    lead = out[np.argmax(np.abs(out))]
    if abs(lead.imag) > 1e-12 * max(1.0, abs(lead)):
        return "complex"
    return "+1" if lead.real > 0 else "-1"

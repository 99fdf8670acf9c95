"""Stability of a harmonic-balance solution by Hill's method.

A perturbation ``dx = e^{lambda tau} p(tau)`` of the periodic solution, ``p`` of the solution's
period, satisfies ``p' + lambda p = A(tau) p`` (the field of the region the orbit is in; the
moving switching phases add the saltation of a discontinuous field).  Balanced on the same H
harmonics this is the eigenproblem of the harmonic-balance Jacobian ``J = dR/dz``::

    J v = -lambda v.

Its ``(2 H + 1) d`` eigenvalues approximate the d Floquet exponents, each repeated in the
family ``lambda + i k w`` (``w = Omega / n``) with its eigenvector shifted by k harmonics.  The d
exponents kept are those whose eigenvectors are the most *central* (Lanza et al.; Peletan et
al., "A comparison of stability computational methods for periodic solution of nonlinear
problems with application to rotordynamics", 2013): with ``P_k`` the complex harmonics of the
eigenvector, the weight centre ``c = sum_k k |P_k|^2 / sum_k |P_k|^2`` is closest to 0.  Two
members of one family (exponents a nonzero multiple of ``i w`` apart within
``FAMILY_TOL w`` in real and imaginary part, the truncation moving them slightly) are one
exponent: the second is skipped.  Where it is the conjugate of the first (``sigma +- i w / 2``,
a negative real multiplier) the multiplier is real.  Two distinct modes whose exponents differ
by ``i k w`` within that tolerance (equal multipliers to about ``2 pi FAMILY_TOL``) would be
taken for one.

The Hill monodromy is ``M = P0 diag(mu) P0^{-1}`` with ``P0`` the Floquet vectors ``p(0)`` of the
kept exponents (real where ``mu`` is real): a real d x d matrix with the Hill multipliers as
eigenvalues, comparable with the exact monodromy of shooting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: the tolerance (times w) of "a nonzero multiple of i w apart" in the family test
FAMILY_TOL = 1e-3


@dataclass(frozen=True)
class HillResult:
    """exponents (d,) complex: the kept Floquet exponents (per unit tau); multipliers (d,):
    ``exp(lambda T)`` sorted by decreasing modulus; monodromy (d, d): the Hill monodromy;
    centre (d,): the weight centres of the kept eigenvectors; stable: all ``|mu| < 1``."""

    exponents: np.ndarray
    multipliers: np.ndarray
    monodromy: np.ndarray
    centre: np.ndarray
    stable: bool


def hill(jac: np.ndarray, H: int, d: int, w: float) -> HillResult:
    """Hill's method on the harmonic-balance Jacobian ``jac`` (``dR/dz``) of ``H`` harmonics of
    the base frequency ``w`` (module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from geardyn.hb.basis import derivative
    >>> A = np.array([[0.0, 1.0], [-1.0, -0.1]])     # x'' + 0.1 x' + x = 0, harmonics of w = 2
    >>> J = 2.0 * derivative(3, 2) - np.kron(np.eye(7), A)
    >>> r = hill(J, 3, 2, 2.0)
    >>> bool(np.allclose(np.sort(r.exponents.real), -0.05))
    True
    """
    nu, vec = np.linalg.eig(-np.asarray(jac, dtype=float))
    N = vec.shape[0]
    blocks = vec.reshape(2 * H + 1, d, N)
    coeffs = np.empty((2 * H + 1, d, N), dtype=complex)
    a, b = blocks[1::2], blocks[2::2]
    coeffs[H] = blocks[0]
    coeffs[H + 1:] = 0.5 * (a - 1j * b)
    coeffs[:H] = (0.5 * (a + 1j * b))[::-1]
    weight = np.sum(np.abs(coeffs) ** 2, axis=1)              # (2H+1, N)
    k = np.arange(-H, H + 1)[:, None]
    centre = np.sum(k * weight, axis=0) / np.maximum(np.sum(weight, axis=0), 1e-300)
    T = 2.0 * math.pi / w
    order = np.argsort(np.abs(centre), kind="stable")
    tol = FAMILY_TOL * w
    kept: list[int] = []
    real_mode: list[bool] = []
    for j in order:
        dup = False
        for c, i in enumerate(kept):
            diff = nu[j] - nu[i]
            k = round(diff.imag / w)
            if k != 0 and abs(diff.imag - k * w) <= tol and abs(diff.real) <= tol:
                dup = True
                # the conjugate of a kept exponent in its own family: a real multiplier
                if abs(nu[j] - np.conj(nu[i])) <= 2 * tol:
                    real_mode[c] = True
                break
        if dup:
            continue
        kept.append(int(j))
        real_mode.append(False)
        if len(kept) == d:
            break
    lam = nu[kept]
    mus = np.exp(lam * T)
    p0 = blocks[0][:, kept] + blocks[1::2][:, :, kept].sum(axis=0)     # p(0) = a_0 + sum a_k
    for c, mu in enumerate(mus):
        if real_mode[c] or abs(mu.imag) <= 1e-12 * (1.0 + abs(mu)):
            v = p0[:, c]
            piv = v[np.argmax(np.abs(v))]
            p0[:, c] = (v * np.conj(piv) / abs(piv)).real if piv != 0 else v.real
            mus[c] = mu.real
    try:
        mono = (p0 @ np.diag(mus) @ np.linalg.inv(p0)).real
    except np.linalg.LinAlgError:
        mono = np.diag(mus.real)
    srt = np.argsort(-np.abs(mus), kind="stable")
    return HillResult(lam[srt], mus[srt], mono, centre[kept][srt],
                      bool(np.all(np.abs(mus) < 1.0)))


"""The truncated Fourier basis of harmonic balance: layouts, transforms and evaluation.

A periodic state of base frequency ``w = Omega / n`` (period ``T = 2 pi n / Omega``; ``n = 1``
for orbits of the forcing period, ``n > 1`` for period-n orbits) is, in the phase
``theta = w tau``::

    x(theta) = a_0 + sum_{k=1}^{H} a_k cos(k theta) + b_k sin(k theta),   a_k, b_k in R^d.

The real coefficient vector ``z`` holds the blocks ``(a_0, a_1, b_1, ..., a_H, b_H)``, each of
the d state components: ``z.reshape(2 H + 1, d)``, block ``0`` is ``a_0``, block ``2k - 1`` is
``a_k`` and block ``2k`` is ``b_k``.  The complex exponential coefficients are
``X_k = (a_k - i b_k) / 2``, ``X_{-k} = conj(X_k)``, ``X_0 = a_0``
(``x = sum_{k=-H}^{H} X_k e^{i k theta}``).
"""

from __future__ import annotations

import numpy as np


def n_coefficients(H: int, d: int) -> int:
    """Length of the real coefficient vector: ``(2 H + 1) d``."""
    return (2 * H + 1) * d


def to_complex(z: np.ndarray, H: int, d: int) -> np.ndarray:
    """The coefficients ``X_k``, ``k = -H..H`` (row ``k + H``), shape (2 H + 1, d), of the real
    vector (or of any complex vector in the same layout: the map is linear)."""
    blocks = np.asarray(z).reshape(2 * H + 1, d)
    a, b = blocks[1::2], blocks[2::2]
    out = np.empty((2 * H + 1, d), dtype=complex)
    out[H] = blocks[0]
    out[H + 1:] = 0.5 * (a - 1j * b)
    out[:H] = (0.5 * (a + 1j * b))[::-1]
    return out


def to_real(F: np.ndarray, H: int) -> np.ndarray:
    """Real blocks ``(a_0, a_1, b_1, ...)`` from complex coefficients ``F_k``, ``k = 0..H``
    (rows 0..H of ``F``, any trailing shape): ``a_0 = Re F_0``, ``a_k = 2 Re F_k``,
    ``b_k = -2 Im F_k``."""
    out = np.empty((2 * H + 1, *F.shape[1:]))
    out[0] = F[0].real
    out[1::2] = 2.0 * F[1:H + 1].real
    out[2::2] = -2.0 * F[1:H + 1].imag
    return out


def complex_transform(H: int) -> np.ndarray:
    """The (2 H + 1) x (2 H + 1) complex matrix ``Q`` with ``X = Q @ blocks`` (harmonic index
    only; it acts alike on every state component)."""
    q = np.zeros((2 * H + 1, 2 * H + 1), dtype=complex)
    q[H, 0] = 1.0
    for k in range(1, H + 1):
        q[H + k, 2 * k - 1], q[H + k, 2 * k] = 0.5, -0.5j
        q[H - k, 2 * k - 1], q[H - k, 2 * k] = 0.5, 0.5j
    return q


def derivative(H: int, d: int) -> np.ndarray:
    """The matrix of ``d/d theta`` on the real layout: ``(a_k, b_k) -> (k b_k, -k a_k)``."""
    m = np.zeros((2 * H + 1, 2 * H + 1))
    for k in range(1, H + 1):
        m[2 * k - 1, 2 * k] = k
        m[2 * k, 2 * k - 1] = -k
    return np.kron(m, np.eye(d))


def basis_values(theta, H: int) -> np.ndarray:
    """``phi(theta) = (1, cos theta, sin theta, ..., cos H theta, sin H theta)``, shape
    (len(theta), 2 H + 1)."""
    th = np.atleast_1d(np.asarray(theta, dtype=float))
    k = np.arange(1, H + 1)
    out = np.empty((th.size, 2 * H + 1))
    out[:, 0] = 1.0
    out[:, 1::2] = np.cos(np.outer(th, k))
    out[:, 2::2] = np.sin(np.outer(th, k))
    return out


def evaluate(z: np.ndarray, H: int, d: int, theta) -> np.ndarray:
    """``x(theta)`` at the phases ``theta``, shape (len(theta), d)."""
    return basis_values(theta, H) @ np.asarray(z, dtype=float).reshape(2 * H + 1, d)


def embed(z: np.ndarray, H_from: int, H_to: int, d: int, factor: int = 1) -> np.ndarray:
    """The coefficient vector of the same function with ``H_to`` harmonics: harmonics above
    ``H_to`` are dropped, missing ones are zero.  ``factor`` > 1 re-expresses it in the base
    frequency ``w / factor`` (harmonic k becomes ``factor k``), e.g. a period-1 orbit as a
    period-2 start."""
    src = np.asarray(z, dtype=float).reshape(2 * H_from + 1, d)
    out = np.zeros((2 * H_to + 1, d))
    out[0] = src[0]
    for k in range(1, H_from + 1):
        kk = factor * k
        if kk <= H_to:
            out[2 * kk - 1], out[2 * kk] = src[2 * k - 1], src[2 * k]
    return out.ravel()

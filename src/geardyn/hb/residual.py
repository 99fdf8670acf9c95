"""The harmonic-balance residual with event-driven exact quadrature and its analytic Jacobian.

With ``x(theta)`` the truncated series of ``geardyn.hb.basis`` the Galerkin residual is::

    R(z) = w D z - F(z),   F_j = (1 / 2 pi) int_0^{2 pi} psi_j(theta) f(x(theta), theta) dtheta

(``psi = (1, 2 cos k theta, 2 sin k theta)``: ``F`` holds the Fourier coefficients of the field
along the iterate).  The field is affine in each region, so with the switching phases of the
*current iterate* (``kernels.surface_roots``: every sign change of ``n_i . x(theta) - c_i``) the
integral is a sum over the sub-intervals between them, each in closed form.  With the indicator
``chi_r(theta)`` of region ``r`` along the iterate and its Fourier coefficients::

    C_{r,m} = (1 / 2 pi) sum_{[a, b] in region r} int_a^b e^{-i m theta} dtheta
            = (1 / 2 pi) sum e^{-i m (a + b) / 2} 2 sin(m (b - a) / 2) / m,

the complex coefficients of ``f`` are exact convolutions (no sampling)::

    F_j = sum_{r, p, k} C_{r, j - k - p n} Ahat_{r,p} X_k + sum_{r, p} C_{r, j - p n} ghat_{r,p}.

Given the switching phases ``F`` is linear in ``z``: ``F = P M Q z + P G`` (``Q``: real to
complex coefficients, ``P``: back).  The Jacobian is ``dR/dz = w D - P M Q - B`` where ``B``
collects the motion of the switching phases, ``d theta_c / dz = -n^T phi(theta_c) / s'(theta_c)``:
``B = (1 / 2 pi) sum_c psi(theta_c) [f_before - f_after](theta_c) (-n^T phi(theta_c)) /
s'(theta_c)``, zero for a field continuous across its surfaces.

Truncation estimate: the harmonics ``H < j <= 3 H`` of ``f`` along the iterate are what the
truncation discards; the first correction they drive is ``dX_j = (i j w I - Abar)^{-1} F_j``
(``Abar`` the time average of ``A`` along the orbit) and ``estimate = max_a sum_j 2 |dX_{j,a}|``
bounds its sup norm per state component.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import basis
from . import kernels as K
from .kernels import ROOTS_OK, surface_roots
from .system import HBSystem, operators

TWO_PI = 2.0 * math.pi


@dataclass
class HBEvaluation:
    """The residual at one coefficient vector.

    residual (N,); jac (N, N) or None; ok / message: whether the iterate stays in declared
    regions; crossings (q, 3): (theta, surface, direction) sorted by theta; intervals (q + 1,
    3): (start, end, region) over [0, 2 pi]; estimate: the truncation estimate (nan unless
    asked).
    """

    residual: np.ndarray
    jac: np.ndarray | None = None
    ok: bool = True
    message: str = ""
    crossings: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    intervals: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    estimate: float = math.nan


def switching(system: HBSystem, z: np.ndarray):
    """The sign changes of every surface along ``x(theta)``: ``(crossings, intervals, message)``
    (``message`` non-empty where the iterate enters a region the model does not declare)."""
    H, d = system.H, system.d
    Z = z.reshape(2 * H + 1, d)
    m = system.normals.shape[0]
    if m == 0:
        return np.empty((0, 3)), np.array([[0.0, TWO_PI, 0.0]]), ""
    coefs = np.ascontiguousarray((Z @ system.normals.T).T)
    coefs[:, 0] -= system.offsets
    cap = 2 * H + 2
    th = np.empty((m, cap))
    dr = np.empty((m, cap), dtype=np.int64)
    cnt = np.zeros(m, dtype=np.int64)
    if surface_roots(coefs, np.abs(system.offsets), th, dr, cnt) != ROOTS_OK:
        return None, None, "more switching phases than a degree-H polynomial has"
    signs = np.where(coefs[:, 0] + coefs[:, 1::2].sum(axis=1) > 0.0, 1, -1)   # s_i(0)
    crossings = np.empty((int(cnt.sum()), 3))
    intervals = np.empty((int(cnt.sum()) + 1, 3))
    q = K.switch_intervals(th, dr, cnt, signs, system.lookup, crossings, intervals)
    crossings, intervals = crossings[:q], intervals[:q + 1]
    bad = intervals[intervals[:, 2] < 0]
    if bad.size:
        return crossings, intervals, (f"the harmonic-balance iterate enters a region the model "
                                      f"does not declare (theta in [{bad[0, 0]:.6g}, "
                                      f"{bad[0, 1]:.6g}])")
    return crossings, intervals, ""


def indicator_coefficients(intervals: np.ndarray, n_regions: int, mmax: int) -> np.ndarray:
    """``C_{r,m}`` for ``m = -mmax..mmax`` (column ``m + mmax``), shape (R, 2 mmax + 1)."""
    out = np.empty((n_regions, 2 * mmax + 1), dtype=complex)
    K.indicator_coefficients(np.ascontiguousarray(intervals[:, 0]),
                             np.ascontiguousarray(intervals[:, 1]),
                             intervals[:, 2].astype(np.int64), n_regions, mmax, out)
    return out


def evaluate(system: HBSystem, z, *, jacobian: bool = True, estimate: bool = False
             ) -> HBEvaluation:
    """``R(z)``, with ``jacobian`` its exact Jacobian and with ``estimate`` the truncation
    estimate (module docstring)."""
    H, d, n = system.H, system.d, system.n
    z = np.asarray(z, dtype=float)
    crossings, intervals, msg = switching(system, z)
    if msg:
        return HBEvaluation(np.full(z.shape, np.nan), None, False, msg,
                            crossings if crossings is not None else np.empty((0, 3)),
                            intervals if intervals is not None else np.empty((0, 3)))
    rows = 3 * H + 1 if estimate else H + 1
    mmax = rows - 1 + H + n * system.K
    C = indicator_coefficients(intervals, system.n_regions, mmax)
    X = basis.to_complex(z, H, d)
    F = np.empty((rows, d), dtype=complex)
    M = np.empty((rows, 2 * H + 1, d, d), dtype=complex)
    K.assemble(C, system.Ahat, system.ghat, X, H, n, rows, mmax, F, M)
    D = operators(H, d)[1]
    res = system.w * (D @ z) - basis.to_real(F[:H + 1], H).ravel()
    ev = HBEvaluation(res, None, True, "", crossings, intervals)
    if jacobian:
        JF = np.empty((system.size, system.size))
        K.real_jacobian(M, H, JF)
        JF *= -1.0
        JF += system.w * D
        if system.jumps:
            JF -= _moving_switches(system, z, crossings, intervals)
        ev.jac = JF
    if estimate:
        abar = M[0, H]  # the time average of A along the orbit (C_{r,0} Ahat_{r,0} summed)
        jj = np.arange(H + 1, rows)
        ops = 1j * system.w * jj[:, None, None] * np.eye(d)[None] - abar[None]
        dx = np.linalg.solve(ops, F[H + 1:rows, :, None])[..., 0]
        ev.estimate = float(np.max(2.0 * np.abs(dx).sum(axis=0)))
    return ev


def _moving_switches(system, z, crossings, intervals) -> np.ndarray:
    """The term ``B`` of the module docstring (zero where the field is continuous)."""
    N = system.size
    out = np.zeros((N, N))
    if crossings.shape[0] == 0:
        return out
    H, d = system.H, system.d
    Z = z.reshape(2 * H + 1, d)
    Dth = operators(H, d)[1]
    dZ = (Dth @ z).reshape(2 * H + 1, d)
    for c, (theta, i, _) in enumerate(crossings):
        before, after = int(intervals[c, 2]), int(intervals[c + 1, 2])
        if before == after:
            continue
        phi = basis.basis_values(theta, H)[0]
        x = phi @ Z
        jump = system.field_at(before, theta, x) - system.field_at(after, theta, x)
        if np.max(np.abs(jump)) <= 1e-14 * (1.0 + np.max(np.abs(x))):
            continue
        nrm = system.normals[int(i)]
        rate = float(nrm @ (phi @ dZ))
        if rate == 0.0:
            continue
        psi = phi * np.where(np.arange(2 * H + 1) == 0, 1.0, 2.0)
        left = np.outer(psi, jump).ravel()
        right = np.outer(phi, nrm).ravel()
        out -= np.outer(left, right) / (TWO_PI * rate)
    return out

"""The harmonic-balance data of one model at fixed parameters (``HBSystem``) and its checks.

For ``x' = A_r(tau) x + g_r(tau)`` in region ``r`` the fields are trigonometric polynomials in
``Omega tau = n theta`` (``theta = w tau``, ``w = Omega / n``)::

    A_r = sum_{p=-K}^{K} Ahat_{r,p} e^{i p n theta},  Ahat_{r,+-p} = (Ac_p -+ i As_p) / 2,
    g_r = sum_{p=-K}^{K} ghat_{r,p} e^{i p n theta}.

Models with impact resets are refused: an impact makes the state discontinuous in time, which
no truncated Fourier series of the state represents (their orbits are left to exact shooting).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import limits
from .._checks import as_count
from . import basis

_C16 = 16


def check_harmonics(H, name: str = "H") -> int:
    """``H`` as a harmonic count (an integer >= 1), else ``TypeError`` / ``ValueError``."""
    if isinstance(H, bool) or not isinstance(H, int | np.integer):
        raise TypeError(f"{name} must be an integer number of harmonics (>= 1), got {H!r}")
    if H < 1:
        raise ValueError(f"{name} = {H!r} violates the rule {name} >= 1 (at least the first "
                         "harmonic)")
    return int(H)


def hb_bytes(H: int, d: int, regions: int, K: int, n: int = 1) -> int:
    """Bytes one harmonic-balance evaluation with Hill stability needs (closed form): the
    Jacobian and its Hill eigenvectors (``N = (2 H + 1) d``: about ``8 N^2`` real words), the
    convolution matrix ``M`` over ``3 H + 1`` rows and the gathered indicator coefficients."""
    N = (2 * H + 1) * d
    rows = 3 * H + 1
    return int(8 * 8 * N * N + _C16 * rows * (2 * H + 1) * (d * d + regions * (2 * K + 1)))


@dataclass(frozen=True, eq=False)
class HBSystem:
    """A model's harmonic-balance data at fixed parameters: H harmonics of ``w = Omega / n``.

    normals (m, d), offsets (m,), lookup (2^m,): the surfaces and the region of each sign code;
    Ahat (R, 2K + 1, d, d), ghat (R, 2K + 1, d): the field harmonics (index ``p + K``);
    harmonics: the model's real augmented field harmonics (for the field at a phase);
    jumps: whether the field jumps across some surface (then the Jacobian has the terms of the
    moving switching phases).
    """

    model: object
    H: int
    n: int
    d: int
    K: int
    w: float
    normals: np.ndarray
    offsets: np.ndarray
    lookup: np.ndarray
    Ahat: np.ndarray
    ghat: np.ndarray
    harmonics: np.ndarray
    jumps: bool

    @property
    def size(self) -> int:
        return basis.n_coefficients(self.H, self.d)

    @property
    def n_regions(self) -> int:
        return self.Ahat.shape[0]

    def field_at(self, r: int, theta: float, x: np.ndarray) -> np.ndarray:
        """``A_r x + g_r`` at phase ``theta``."""
        h = self.harmonics[r]
        p = np.arange(h.shape[0])[:, None, None]
        aug = (h[:, 0] * np.cos(p * self.n * theta) + h[:, 1] * np.sin(p * self.n * theta)).sum(0)
        d = self.d
        return aug[:d, :d] @ x + aug[:d, d]


def require_no_resets(model) -> None:
    """``ValueError`` for a model with impact resets (harmonic balance cannot represent them)."""
    desc = model.description
    if np.any(desc.resets >= 0.0):
        which = sorted({int(i) for i in np.argwhere(desc.resets >= 0.0)[:, 0]})
        raise ValueError(f"{type(model).__name__} has impact resets on surface(s) {which}: "
                         "harmonic balance needs a state continuous in time, and an impact "
                         "reverses the velocity in a jump that no truncated Fourier series "
                         "represents; use exact shooting (geardyn.shoot, geardyn.continuation) "
                         "for models with resets")


def build_system(model, H: int, n: int = 1) -> HBSystem:
    """The ``HBSystem`` of ``model`` (a ``PiecewiseLinearModel`` without resets) with ``H``
    harmonics of ``Omega / n``.

    Raises
    ------
    TypeError / ValueError
        ``H`` or ``n`` not an integer >= 1; a model with resets; the evaluation above the memory
        limit ``geardyn.limits.settings.max_memory``.
    """
    from ..flow import require_pwl_model

    require_pwl_model(model)
    H = check_harmonics(H)
    n = as_count(n, "period", 1)
    require_no_resets(model)
    desc = model.description
    d, R = desc.d, desc.n_regions
    harm = desc.harmonics[:R]
    K = harm.shape[1] - 1
    limits.check_memory(hb_bytes(H, d, R, K, n),
                        f"harmonic balance with H = {H} harmonics of a {d}-state model "
                        f"({(2 * H + 1) * d} Fourier coefficients)")
    Ahat = np.zeros((R, 2 * K + 1, d, d), dtype=complex)
    ghat = np.zeros((R, 2 * K + 1, d), dtype=complex)
    Ahat[:, K] = harm[:, 0, 0, :d, :d]
    ghat[:, K] = harm[:, 0, 0, :d, d]
    for p in range(1, K + 1):
        c, s = harm[:, p, 0], harm[:, p, 1]
        Ahat[:, K + p] = 0.5 * (c[:, :d, :d] - 1j * s[:, :d, :d])
        Ahat[:, K - p] = 0.5 * (c[:, :d, :d] + 1j * s[:, :d, :d])
        ghat[:, K + p] = 0.5 * (c[:, :d, d] - 1j * s[:, :d, d])
        ghat[:, K - p] = 0.5 * (c[:, :d, d] + 1j * s[:, :d, d])
    return HBSystem(model=model, H=H, n=n, d=d, K=K, w=float(model.Omega) / n,
                    normals=desc.normals, offsets=desc.offsets, lookup=desc.lookup,
                    Ahat=Ahat, ghat=ghat, harmonics=harm,
                    jumps=field_jumps(harm, desc.signs, desc.normals, desc.offsets))


def field_jumps(harm, signs, normals, offsets) -> bool:
    """Whether ``f_r - f_s = (A_r - A_s) x + (g_r - g_s)`` is nonzero somewhere on the surface
    ``n_i . x = c_i`` between two regions that differ in surface i only: it vanishes on the
    whole surface iff ``A_r - A_s = a n_i^T`` and ``g_r - g_s = -a c_i`` for every harmonic
    (``a = (A_r - A_s) n_i / |n_i|^2``); the test is to ``1e-14`` of the field's size."""
    d = normals.shape[1] if normals.size else harm.shape[-1] - 1
    scale = 1e-14 * (1.0 + float(np.max(np.abs(harm))))
    for r in range(len(signs)):
        for s in range(r + 1, len(signs)):
            diff = np.flatnonzero(signs[r] != signs[s])
            if len(diff) != 1:
                continue
            i = int(diff[0])
            nrm, c = normals[i], offsets[i]
            dA = harm[r, :, :, :d, :d] - harm[s, :, :, :d, :d]
            dg = harm[r, :, :, :d, d] - harm[s, :, :, :d, d]
            a = dA @ nrm / float(nrm @ nrm)
            if (np.max(np.abs(dA - a[..., None] * nrm)) > scale
                    or np.max(np.abs(dg + a * c)) > scale):
                return True
    return False


@lru_cache(maxsize=64)
def operators(H: int, d: int):
    """Cached ``(Q, D)``: the complex transform and the ``d/d theta`` matrix of the layout."""
    return basis.complex_transform(H), basis.derivative(H, d)

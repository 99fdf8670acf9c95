"""Mesh-stiffness fluctuation of a helical pair from the total length of the contact lines.

Model (ISO 21771 geometry, the usual "contact-line length" estimate of the stiffness variation):
the field of action is the rectangle ``0 <= u <= g_alpha`` (along the transverse path of
contact) times ``0 <= z <= b`` (face width).  The contact lines are straight, inclined at the
base helix angle ``beta_b`` to the axial direction, ``u = s - n p_bt + z tan(beta_b)``, and
follow each other at the transverse base pitch ``p_bt``.  Their total length inside the
rectangle is ``L(s)``, periodic in the roll position ``s`` with period ``p_bt``; the mesh
stiffness is taken proportional to ``L``.

Closed form.  Substituting ``w = z tan(beta_b)``, ``L = (1 / sin beta_b) sum_n
(1_[0, g_alpha] * 1_[0, b tan beta_b])(s - n p_bt)``, the periodised convolution of two boxes
whose widths are ``eps_alpha p_bt`` and ``eps_beta p_bt`` (``b tan beta_b = eps_beta p_bt``).
Its Fourier coefficients give

* mean ``L0 = b eps_alpha / cos(beta_b)``,
* relative k-th harmonic amplitude
  ``2 |sin(pi k eps_alpha) sin(pi k eps_beta)| / (pi^2 k^2 eps_alpha eps_beta)``,

so the fluctuation vanishes when ``eps_alpha`` or ``eps_beta`` is an integer.  For a spur pair
(``beta_b = 0``) the limit ``eps_beta -> 0`` gives ``2 |sin(pi eps_alpha)| / (pi eps_alpha)``.

Phases.  Writing ``L(s) / L0 = 1 + sum_k a_k cos(2 pi k s / p_bt + theta_k)`` with ``s`` the
roll position of the line whose ``z = 0`` end enters the field of action at ``s = 0``, the
complex relative coefficient is ``r_k = exp(-i pi k (eps_alpha - eps_beta)) sinc(k eps_alpha)
sinc(k eps_beta)`` (``sinc x = sin(pi x) / (pi x)``), so ``a_k = 2 |r_k|`` and ``theta_k =
arg r_k`` (``contact_line_harmonics``).  Ratios within ``INTEGER_TOL`` of an integer are taken
as that integer, so the harmonics are then exactly zero.  ``L(s)`` itself is the exact waveform
(piecewise constant for a spur pair, trapezoidal for a helical one); ``sampled_harmonics`` gives
the harmonics of any sampled periodic waveform (used for the loaded stiffness and TE).

``L(s)`` is piecewise linear with kinks only where a line end passes a corner of the
rectangle, i.e. at ``s = 0, g_alpha, -eps_beta p_bt, g_alpha - eps_beta p_bt (mod p_bt)``; its
extrema (for the half peak-to-peak measure) are the values there.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "INTEGER_TOL",
    "contact_line_harmonics",
    "contact_line_length",
    "fluctuation_harmonic",
    "fluctuation_peak",
    "harmonic_amplitude",
    "sampled_harmonics",
]

#: a contact ratio this close to an integer is taken as that integer (no fluctuation)
INTEGER_TOL = 1e-9


def _snap(eps: float) -> float:
    r = round(eps)
    return float(r) if abs(eps - r) <= INTEGER_TOL else eps


def _sinc(x: float) -> float:
    if x == 0.0:
        return 1.0
    if x == round(x):
        return 0.0
    return math.sin(math.pi * x) / (math.pi * x)


def contact_line_harmonics(eps_alpha: float, eps_beta: float,
                           order: int) -> tuple[tuple[float, float], ...]:
    """``((a_1, theta_1), ..., (a_order, theta_order))``: relative amplitudes and phases [rad]
    of ``L(s) / L0 = 1 + sum_k a_k cos(2 pi k s / p_bt + theta_k)`` (closed form, module
    docstring; ``eps_beta = 0`` for a spur pair).  Amplitudes are exactly 0 for integer ratios.
    """
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 1:
        raise ValueError(f"order = {order!r} violates the rule: a whole number >= 1")
    ea, eb = _snap(float(eps_alpha)), _snap(float(eps_beta))
    out = []
    for k in range(1, int(order) + 1):
        r = _sinc(k * ea) * _sinc(k * eb)
        if r == 0.0:
            out.append((0.0, 0.0))
            continue
        theta = -math.pi * k * (ea - eb) + (math.pi if r < 0.0 else 0.0)
        theta = math.remainder(theta, 2.0 * math.pi)
        out.append((2.0 * abs(r), theta))
    return tuple(out)


def sampled_harmonics(values, order: int) -> tuple[tuple[float, float], ...]:
    """Harmonics ``((A_1, theta_1), ...)`` of ``values`` sampled at ``n`` equally spaced points
    of one period (``f = mean + sum A_k cos(2 pi k i / n + theta_k)``), by FFT.  Needs
    ``n > 2 order``."""
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size <= 2 * order:
        raise ValueError(f"sampled_harmonics needs a 1-D array of more than 2 order = "
                         f"{2 * order} samples, got shape {v.shape}")
    c = np.fft.rfft(v)[1:order + 1] / v.size
    return tuple((float(2.0 * abs(ck)), float(np.angle(ck)) if ck != 0 else 0.0) for ck in c)


def contact_line_length(s, g_alpha: float, p_bt: float, width: float, beta_b: float):
    """Total contact-line length ``L(s)`` [same unit as the inputs] at roll positions ``s``.

    Parameters: ``s`` array of positions along the path of contact (any real values; ``L`` is
    ``p_bt``-periodic), ``g_alpha`` length of path of contact, ``p_bt`` transverse base pitch,
    ``width`` face width, ``beta_b`` base helix angle in radians.  Exact (segment clipping).
    """
    s = np.asarray(s, dtype=float)
    s0 = np.mod(s, p_bt)
    t = math.tan(beta_b)
    span = width * t  # extent of one line along u
    # lines meeting the rectangle: c <= g_alpha and c + span >= 0 with c = s0 - n p_bt
    n_min = -int(math.ceil(g_alpha / p_bt)) - 1
    n_max = int(math.ceil(span / p_bt)) + 2
    total = np.zeros_like(s0)
    for n in range(n_min, n_max + 1):
        c = s0 - n * p_bt  # u of the line at z = 0 is c ... at z = b it is c + span
        if t == 0.0:
            total += np.where((c >= 0.0) & (c <= g_alpha), width, 0.0)
            continue
        # z-range inside 0 <= c + z t <= g_alpha, clipped to [0, width]
        z_lo = np.clip(-c / t, 0.0, width)
        z_hi = np.clip((g_alpha - c) / t, 0.0, width)
        total += np.maximum(z_hi - z_lo, 0.0)
    return total / math.cos(beta_b)


def harmonic_amplitude(eps_alpha: float, eps_beta: float, k: int = 1) -> float:
    """Relative amplitude of the k-th harmonic of ``L`` (closed form, see module docstring)."""
    eps_alpha, eps_beta = _snap(eps_alpha), _snap(eps_beta)
    if eps_alpha == round(eps_alpha) or (eps_beta != 0.0 and eps_beta == round(eps_beta)):
        return 0.0
    if eps_beta == 0.0:
        return 2.0 * abs(math.sin(math.pi * k * eps_alpha)) / (math.pi * k * eps_alpha)
    return (2.0 * abs(math.sin(math.pi * k * eps_alpha) * math.sin(math.pi * k * eps_beta))
            / (math.pi**2 * k**2 * eps_alpha * eps_beta))


def fluctuation_harmonic(eps_alpha: float, eps_beta: float) -> float:
    """``chi`` as the relative first harmonic of the contact-line length."""
    return harmonic_amplitude(eps_alpha, eps_beta, 1)


def fluctuation_peak(g_alpha: float, p_bt: float, width: float, beta_b: float) -> float:
    """``chi`` as half the peak-to-peak of ``L`` relative to its mean (exact: kink values)."""
    span = width * math.tan(beta_b)
    kinks = np.array([0.0, g_alpha, -span, g_alpha - span])
    # evaluate just either side of every kink (L is continuous for beta_b > 0; for spur gears
    # it jumps, and both one-sided values are needed)
    if beta_b == 0.0:
        eps = 1e-9 * p_bt
        pts = np.concatenate([kinks - eps, kinks + eps])
    else:
        pts = kinks
    vals = contact_line_length(pts, g_alpha, p_bt, width, beta_b)
    mean = width * (g_alpha / p_bt) / math.cos(beta_b)
    return float((vals.max() - vals.min()) / (2.0 * mean))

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

``L(s)`` is piecewise linear with kinks only where a line end passes a corner of the
rectangle, i.e. at ``s = 0, g_alpha, -eps_beta p_bt, g_alpha - eps_beta p_bt (mod p_bt)``; its
extrema (for the half peak-to-peak measure) are the values there.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "contact_line_length",
    "fluctuation_harmonic",
    "fluctuation_peak",
    "harmonic_amplitude",
]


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

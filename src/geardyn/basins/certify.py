"""Binomial bounds on the error of basin fractions from an exactly followed sample of cells.

A grid of ``N`` cells has labels ``L`` of which the cells of a *pool* (``N_p`` cells: those
labelled by the cell graph rather than by their own trajectory) may be wrong.  A simple random
sample of ``n`` pool cells is followed with the exact map to its true fates ``T`` (and then
carries them).  For each label ``a`` the error of its returned fraction,

    e_a = F_L(a) - F_T(a) = (1/N) sum over the unsampled pool cells of (1[L = a] - 1[T = a]),

lies between ``-w p_a^-`` and ``w p_a^+`` with ``w = (N_p - n) / N`` and ``p_a^+`` (``p_a^-``)
the pool's share of cells labelled ``a`` whose fate is not ``a`` (whose fate is ``a`` but whose
label is not).  The sample counts ``k_a^+``, ``k_a^-`` of such cells give exact
(Clopper-Pearson) one-sided upper bounds of ``p_a^+`` and ``p_a^-`` at confidence
``1 - (1 - c) / 2`` each, so that ``[F_L(a) - w U(k_a^+), F_L(a) + w U(k_a^-)]`` holds the true
fraction with probability at least ``c`` (``confidence``) for every label.  The bounds hold
whatever the sample finds; with no disagreement at all the half-width is ``w U(0)`` with
``U(0) = 1 - ((1 - c) / 2)^(1 / n)`` (``2000`` cells at 95 %: ``0.0018 w``).
"""

from __future__ import annotations

import numpy as np
from scipy.stats import beta


def upper_bound(k: int, n: int, gamma: float) -> float:
    """Clopper-Pearson upper bound of a binomial share from ``k`` of ``n``: ``P(p > U) <=
    gamma`` (1 when ``n = 0`` or ``k = n``)."""
    if n <= 0 or k >= n:
        return 1.0
    return float(beta.ppf(1.0 - gamma, k + 1, n - k))


def lower_bound(k: int, n: int, gamma: float) -> float:
    """Clopper-Pearson lower bound of a binomial share from ``k`` of ``n`` (0 when ``k = 0``)."""
    if n <= 0 or k <= 0:
        return 0.0
    return float(beta.ppf(gamma, k, n - k + 1))


def fraction_errors(labels, truth, weight: float, confidence: float,
                    codes=()) -> dict[int, tuple]:
    """Interval ``(lo, hi)`` of the error ``e_a = F_L(a) - F_T(a)`` of every label ``a`` that
    occurs in ``codes``, ``labels`` or ``truth`` (the sampled pool cells' labels and exact
    fates; see the module docstring), at ``confidence`` for each label; ``weight`` is
    ``(N_p - n) / N``.

    Examples
    --------
    >>> lab = [0] * 1990 + [1] * 10
    >>> err = fraction_errors(lab, lab, 0.5, 0.95)   # no disagreement in 2000 sampled cells
    >>> round(err[0][1], 5), round(err[1][0], 5)
    (0.00092, -0.00092)
    """
    labels = np.asarray(labels, dtype=np.int64)
    truth = np.asarray(truth, dtype=np.int64)
    n = len(labels)
    gamma = 0.5 * (1.0 - confidence)
    out = {}
    for a in np.union1d(np.union1d(labels, truth), np.asarray(codes, dtype=np.int64)):
        plus = int(np.sum((labels == a) & (truth != a)))
        minus = int(np.sum((truth == a) & (labels != a)))
        out[int(a)] = (-weight * upper_bound(minus, n, gamma),
                       weight * upper_bound(plus, n, gamma))
    return out


def rate_interval(k: int, n: int, confidence: float) -> tuple[float, float]:
    """Two-sided Clopper-Pearson interval of a binomial share from ``k`` of ``n``."""
    gamma = 0.5 * (1.0 - confidence)
    return lower_bound(k, n, gamma), upper_bound(k, n, gamma)

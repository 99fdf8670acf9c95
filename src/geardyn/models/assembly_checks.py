"""Validation of the numeric parts of a mechanical system (``geardyn.models.assembly``):
matrices, the mass matrix (symmetric positive definite), element directions ``c`` over the
coordinates, integer orders and sides, forcing orders, modulation pairs and state names.  Each
refusal is a ``ValueError`` / ``TypeError`` naming the value (``where``) and the rule.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["as_direction", "as_int", "as_matrix", "as_sequence", "check_mass", "force_order",
           "modulation_pairs", "state_names"]


def as_matrix(value, n, where: str) -> np.ndarray:
    """``value`` as a finite n x n matrix (any square matrix when ``n`` is None)."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{where} must be a matrix of real numbers, got {value!r}") from exc
    if n is None:
        if arr.ndim != 2 or arr.shape[0] != arr.shape[1] or arr.shape[0] < 1:
            raise ValueError(f"{where} must be a square n x n matrix (n >= 1), got shape "
                             f"{arr.shape}")
    elif arr.shape != (n, n):
        raise ValueError(f"{where} must have shape ({n}, {n}) (n = {n} coordinates, from M), "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{where} must be finite, got {arr.tolist()}")
    return arr


def check_mass(M: np.ndarray, where: str = "M") -> None:
    """Refuse a mass matrix that is not symmetric positive definite (to rounding)."""
    scale = float(np.max(np.abs(M)))
    if np.max(np.abs(M - M.T)) > 1e-12 * scale:
        raise ValueError(f"{where} must be symmetric positive definite; it is not symmetric: "
                         f"{M.tolist()}")
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise ValueError(f"{where} must be symmetric positive definite (nonsingular, positive "
                         f"masses); eigenvalues {np.linalg.eigvalsh(M).tolist()}") from None
    if np.min(np.linalg.eigvalsh(M)) <= 1e-13 * scale:
        raise ValueError(f"{where} must be symmetric positive definite; it is singular to "
                         f"rounding: eigenvalues {np.linalg.eigvalsh(M).tolist()}")


def as_direction(value, coords: tuple, velocities: tuple, where: str) -> np.ndarray:
    """A direction ``c`` over the n coordinates: a coordinate name or n numbers."""
    n = len(coords)
    if isinstance(value, str):
        if value in coords:
            c = np.zeros(n)
            c[coords.index(value)] = 1.0
            return c
        if value in velocities:
            raise ValueError(f"{where} = {value!r} is a velocity, not a coordinate: an element "
                             f"acts on a coordinate combination c . q and its rate c . q' (give "
                             f"a coordinate with a velocity, one of {list(coords)})")
        raise ValueError(f"{where} = {value!r} names no coordinate; coordinates are "
                         f"{list(coords)}")
    try:
        c = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{where} must be a coordinate name or {n} real numbers, got "
                        f"{value!r}") from exc
    if c.shape == (2 * n,) and n > 0:
        raise ValueError(f"{where} has {2 * n} entries (the state); it must have {n}, one per "
                         f"coordinate (an element acts on c . q and its rate c . q', so every "
                         f"entry needs a coordinate with a velocity)")
    if c.shape != (n,):
        raise ValueError(f"{where} must have {n} entries (one per coordinate), got shape "
                         f"{c.shape}")
    if not np.all(np.isfinite(c)) or not np.any(c != 0.0):
        raise ValueError(f"{where} must be finite and nonzero, got {c.tolist()}")
    return c


def as_int(value, where: str, allowed=None, minimum=None) -> int:
    """An integer ``value``, one of ``allowed`` and ``>= minimum`` when given."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or \
            not float(value).is_integer():
        raise TypeError(f"{where} must be an integer, got {value!r}")
    v = int(value)
    if allowed is not None and v not in allowed:
        raise ValueError(f"{where} = {v} must be one of {list(allowed)}")
    if minimum is not None and v < minimum:
        raise ValueError(f"{where} = {v} must be >= {minimum}")
    return v


def force_order(part, where) -> int:
    """A ``Force``'s order (>= 0); a constant force (order 0) must not have a phase."""
    order = as_int(part.order, f"{where} Force.order", minimum=0)
    if order == 0 and not (isinstance(part.phase, numbers.Real) and part.phase == 0.0):
        raise ValueError(f"{where} is a constant force (order 0) and has no phase, got phase "
                         f"{part.phase!r}")
    return order


def as_sequence(value, where):
    """``value`` as a list (a sequence, not a string)."""
    if isinstance(value, str | bytes) or not hasattr(value, "__iter__"):
        raise TypeError(f"{where} must be a sequence, got {value!r}")
    return list(value)


def modulation_pairs(value, where):
    """``value`` as a list of ``(chi_j, psi_j)`` pairs."""
    try:
        pairs = [tuple(p) for p in value]
    except TypeError as exc:
        raise TypeError(f"{where} must be a sequence of (chi_j, psi_j) pairs, got "
                        f"{value!r}") from exc
    for p in pairs:
        if len(p) != 2:
            raise ValueError(f"{where} must be a sequence of (chi_j, psi_j) pairs, got {p!r}")
    return pairs


def state_names(names, n, owner) -> tuple:
    """The 2n state names: ``names`` (n coordinates, velocities ``<name>_dot``, or 2n
    states), default ``q1..qn, v1..vn``; distinct, non-empty strings."""
    if names is None:
        return tuple(f"q{k}" for k in range(1, n + 1)) + tuple(f"v{k}" for k in range(1, n + 1))
    if isinstance(names, str) or not all(isinstance(s, str) and s for s in names):
        raise TypeError(f"{owner}: names must be a sequence of non-empty strings, got "
                        f"{names!r}")
    names = tuple(names)
    if len(names) == n:
        names = names + tuple(f"{s}_dot" for s in names)
    if len(names) != 2 * n:
        raise ValueError(f"{owner}: names must hold {n} coordinate names or {2 * n} state "
                         f"names, got {len(names)}")
    if len(set(names)) != len(names):
        raise ValueError(f"{owner}: names must be distinct, got {list(names)}")
    return names

"""Argument checks shared by the public functions (clear errors naming the value and rule)."""

from __future__ import annotations

import numbers

import numpy as np

from .limits import check_count


def has_fast_path(model) -> bool:
    """Whether the seed gear pair's hand-unrolled 2-state kernels apply to ``model`` (its class
    sets ``FAST_PATH = True``: ``geardyn.GearModel``).  A capability test, so the analyses
    dispatch without naming the model class (and this base module imports no model)."""
    return bool(getattr(type(model), "FAST_PATH", False))


def require_model(model):
    """``model`` if the fast path applies to it (:func:`has_fast_path`), else a ``TypeError``."""
    if not has_fast_path(model):
        raise TypeError(f"model must be a geardyn.GearModel, got {type(model).__name__}")
    return model


def as_float_array(value, name: str, what: str = "an array of real numbers") -> np.ndarray:
    """``value`` as a float64 array; complex input is a ``TypeError`` (never a silent cast that
    drops the imaginary part), as is anything that is not numeric."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be {what}, got {value!r}") from exc
    if np.iscomplexobj(raw) or (raw.dtype == object and any(
            isinstance(v, complex | np.complexfloating) for v in raw.ravel())):
        raise TypeError(f"{name} must be real, got complex values: {value!r}")
    try:
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be {what}, got {value!r}") from exc


def as_states(y0, name: str = "y0") -> tuple[np.ndarray, bool]:
    """Return ``(states (m, 2) float64 C-contiguous, was_single)`` from shape (2,) or (m, 2)."""
    arr = as_float_array(y0, name, "an array of floats of shape (2,) or (m, 2)")
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape (2,) or (m, 2) with m >= 1, "
                         f"got shape {np.shape(y0)}")
    if not np.all(np.isfinite(arr)):
        bad = arr[~np.all(np.isfinite(arr), axis=1)][0]
        raise ValueError(f"{name} must be finite, got the state {bad.tolist()}")
    return np.ascontiguousarray(arr), single


def as_count(value, name: str, minimum: int = 1) -> int:
    """A whole number >= ``minimum`` (bools and non-integral floats are refused) that the
    compiled kernels can take (at most ``geardyn.limits.MAX_COUNT``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise TypeError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return check_count(value, name)


def as_real(value, name: str) -> float:
    """A finite real number (bools refused; numpy scalars accepted)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real | np.floating | np.integer):
        raise TypeError(f"{name} must be a real number, got {value!r} "
                        f"({type(value).__name__})")
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def as_positive(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real | np.floating | np.integer):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def as_choice(value, name: str, choices, what: str = "a string", noun: str | None = None) -> str:
    """One of ``choices`` (a string); the errors list them (``noun`` names the kind of value)."""
    if not isinstance(value, str):
        raise TypeError(f"{name} must be {what}, one of {list(choices)}, got {value!r}")
    if value not in choices:
        raise ValueError(f"unknown {noun or name} {value!r}: choose one of {list(choices)}")
    return value

"""The rules of a verdict: the claim and measurement types, the seed's tolerance (1.5 units of
its last stated digit, or the data's step) and the comparisons of a value, a bound and an
interval with the seed's (see ``geardyn.study.claims``)."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

#: a saddle is on a basin boundary when at least this share of its stable-manifold points
#: separates two basins (claims B-A-06 and B-B-04)
BOUNDARY_SHARE = 0.5

VERDICTS = ("agrees", "disagrees", "partly disagrees", "inconclusive", "not found", "not run",
            "beyond the seed", "finding")


@dataclass(frozen=True)
class SeedClaim:
    """One claim: ``part`` is the part whose results measure it, ``value`` the seed's number
    (None for qualitative claims), ``evaluate(results, claim) -> Measured``."""

    id: str
    section: str
    topic: str
    claim: str
    seed: str
    value: object
    part: str
    evaluate: Callable


@dataclass
class Measured:
    measured: str  # what the run gives (display)
    verdict: str
    how: str
    value: float | None = None
    tol: float | None = None
    delta: float | None = None


# -- rules ----------------------------------------------------------------------------------------
def seed_tolerance(seed: str, step: float = 0.0) -> float:
    """``max(1.5 units of the last stated digit of the seed's number, step)``."""
    m = re.search(r"\d+(?:\.(\d+))?", seed)
    if m is None:
        return step
    decimals = len(m.group(1) or "")
    return max(1.5 * 10.0 ** (-decimals), float(step))


def _fmt(v, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}f}".rstrip("0").rstrip(".") if isinstance(v, float) else str(v)


def span(lo, hi, digits: int = 4) -> str:
    """An interval as ``[lo, hi]`` (never ``lo-hi``, which reads like an orbit label); a
    single value when both ends are equal."""
    if _fmt(lo, digits) == _fmt(hi, digits):
        return _fmt(lo, digits)
    return f"[{_fmt(lo, digits)}, {_fmt(hi, digits)}]"


def _digits(step: float) -> int:
    """Decimals worth showing: 4 for diagram data, 6 for located (continuation) values."""
    return 6 if step == 0.0 else 4


def approx(measured, seed_value: float, seed: str, step: float, how: str) -> Measured:
    tol = seed_tolerance(seed, step)
    if measured is None:
        return Measured("-", "not found", how, None, tol)
    d = float(measured) - float(seed_value)
    verdict = "agrees" if abs(d) <= tol + 1e-9 else "disagrees"
    return Measured(_fmt(float(measured), _digits(step)), verdict, how, float(measured), tol, d)


def at_most(measured, seed_value: float, seed: str, step: float, how: str) -> Measured:
    tol = seed_tolerance(seed, step)
    if measured is None:
        return Measured("-", "not found", how, None, tol)
    d = float(measured) - float(seed_value)
    verdict = "agrees" if d <= tol + 1e-9 else "disagrees"
    return Measured(_fmt(float(measured), _digits(step)), verdict, how, float(measured), tol, d)


def interval(lo, hi, seed_lo: float, seed_hi: float, seed: str, step: float,
             how: str) -> Measured:
    tol = seed_tolerance(seed, step)
    if lo is None:
        return Measured("-", "not found", how, None, tol)
    ok = [abs(lo - seed_lo) <= tol + 1e-9, abs(hi - seed_hi) <= tol + 1e-9]
    verdict = "agrees" if all(ok) else ("partly disagrees" if any(ok) else "disagrees")
    return Measured(span(lo, hi), verdict, how, None, tol,
                    max(abs(lo - seed_lo), abs(hi - seed_hi)))

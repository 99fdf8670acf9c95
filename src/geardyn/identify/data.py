"""The measurements of an identification: jump speeds, run-up amplitudes and their errors."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

UNITS = ("Omega", "rpm")


@dataclass
class Measurements:
    """The parsed measurements: ``obs`` (jump speeds in Omega, then amplitudes), their standard
    deviations ``s``, whether those are given (``known``), the jump directions and the run-up
    speeds (``runup_omegas``, None without an amplitude curve)."""

    directions: list
    omega: np.ndarray
    obs: np.ndarray
    s: np.ndarray
    known: bool
    runup_omegas: np.ndarray | None

    @property
    def n_jumps(self) -> int:
        return len(self.directions)


def parse_jumps(jumps) -> list[tuple[str, float]]:
    """``{"up": [...], "down": [...]}`` or ``(direction, speed)`` pairs -> checked pairs."""
    if isinstance(jumps, dict):
        unknown = set(jumps) - {"up", "down"}
        if unknown:
            raise ValueError(f"jump direction(s) {sorted(unknown)} unknown: the keys of jumps "
                             f"are 'up' or 'down'")
        items = []
        for d in ("up", "down"):
            vals = jumps.get(d, ())
            if isinstance(vals, numbers.Real):
                vals = (vals,)
            items.extend((d, v) for v in vals)
    else:
        if isinstance(jumps, str | bytes):
            raise TypeError(f"jumps must be a dict {{'up': [...], 'down': [...]}} or a sequence "
                            f"of (direction, speed) pairs, got {jumps!r}")
        items = []
        for item in jumps:
            if (isinstance(item, str | bytes) or not hasattr(item, "__len__")
                    or len(item) != 2):
                raise ValueError(f"a jump must be a (direction, speed) pair, got {item!r}")
            items.append((item[0], item[1]))
    out = []
    for d, v in items:
        if d not in ("up", "down"):
            raise ValueError(f"jump direction {d!r} unknown: a jump is 'up' or 'down'")
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise TypeError(f"a jump speed must be a real number, got {v!r}")
        if not math.isfinite(float(v)):
            raise ValueError(f"jump speed {v!r} is not finite")
        out.append((d, float(v)))
    if not out:
        raise ValueError("the measurement list is empty: give at least one jump speed")
    return out


def to_omega(values, units, scaling, omega_range) -> np.ndarray:
    """Speeds in ``units`` -> Omega, each inside ``omega_range``."""
    if units not in UNITS:
        raise ValueError(f"units {units!r} unknown: give speeds as 'Omega' (dimensionless) or "
                         f"'rpm' (with scaling=, a geardyn.gears Scaling)")
    v = np.asarray(values, dtype=float)
    if units == "rpm":
        if scaling is None or not hasattr(scaling, "omega_of_rpm"):
            raise ValueError("units='rpm' needs scaling= (a geardyn.gears Scaling, e.g. "
                             "OperatingPoint(...).scaling(pair)) to convert rpm to Omega")
        if np.any(v <= 0):
            raise ValueError(f"speed {float(v[v <= 0][0]):g} rpm must be > 0")
        v = np.asarray(scaling.omega_of_rpm(v), dtype=float)
    lo, hi = omega_range
    for x in v:
        if not lo <= x <= hi:
            hint = (" (speeds in rpm? pass units='rpm' and scaling=)" if units == "Omega"
                    and x > 10 * hi else "")
            raise ValueError(f"Omega = {x:g} lies outside the model's range [{lo:g}, {hi:g}] "
                             f"(omega_range){hint}")
    return v


def parse_amplitude(amplitude, units, scaling, omega_range):
    """``(Omega, amplitude)`` pairs of a run-up -> (speeds in Omega, amplitudes)."""
    if isinstance(amplitude, str | bytes):
        raise TypeError(f"amplitude must be a sequence of (Omega, amplitude) pairs, got "
                        f"{amplitude!r}")
    pairs = list(amplitude)
    if not pairs:
        raise ValueError("the amplitude curve is empty: give (Omega, amplitude) pairs")
    for item in pairs:
        if isinstance(item, str | bytes) or not hasattr(item, "__len__") or len(item) != 2:
            raise ValueError(f"an amplitude measurement must be an (Omega, amplitude) pair, got "
                             f"{item!r}")
    arr = np.asarray(pairs, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"the amplitude curve has a non-finite value: {pairs!r}")
    bad = np.flatnonzero(np.diff(arr[:, 0]) <= 0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"a run-up amplitude curve must be strictly increasing in speed: "
                         f"{arr[i + 1, 0]:g} follows {arr[i, 0]:g}")
    if np.any(arr[:, 1] <= 0):
        raise ValueError(f"amplitude {float(arr[arr[:, 1] <= 0][0, 1]):g} must be > 0 (half the "
                         f"peak-to-peak of y1)")
    return to_omega(arr[:, 0], units, scaling, omega_range), arr[:, 1].copy()


def parse_range(omega_range) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in omega_range)
    except (TypeError, ValueError):
        raise ValueError(f"omega_range must be two numbers (lo, hi), got {omega_range!r}") \
            from None
    if not 0 < lo < hi:
        raise ValueError(f"omega_range must satisfy 0 < lo < hi, got {omega_range!r}")
    return lo, hi


def _jump_sigma(items, omega, sigma, rel_sigma, units) -> np.ndarray:
    m = len(items)
    if sigma is not None and rel_sigma is not None:
        raise ValueError("give sigma or rel_sigma, not both")
    if sigma is not None and not items:
        raise ValueError("sigma is the jumps' measurement error; for amplitudes give "
                         "amplitude_sigma (or rel_sigma)")
    if sigma is not None:
        s = np.broadcast_to(np.asarray(sigma, dtype=float), (m,)).copy() if np.ndim(sigma) == 0 \
            else np.asarray(sigma, dtype=float)
        if s.shape != (m,):
            raise ValueError(f"sigma must be one number or one per measurement ({m}), got "
                             f"shape {s.shape}")
        if units == "rpm":
            s = s * (omega / np.asarray([v for _, v in items]))
    elif rel_sigma is not None:
        s = float(rel_sigma) * omega
    else:
        s = np.ones(m)
    if not np.all(np.isfinite(s) & (s > 0)):
        given = sigma if sigma is not None else rel_sigma
        raise ValueError(f"sigma must be finite and > 0, got {given!r}")
    return s


def _amplitude_sigma(amps, amplitude_sigma, rel_sigma) -> np.ndarray:
    ma = len(amps)
    if amplitude_sigma is not None:
        sa = np.asarray(amplitude_sigma, dtype=float)
        sa = np.full(ma, float(sa)) if sa.ndim == 0 else sa
        if sa.shape != (ma,):
            raise ValueError(f"amplitude_sigma must be one number or one per amplitude "
                             f"({ma}), got shape {sa.shape}")
    elif rel_sigma is not None:
        sa = float(rel_sigma) * amps
    else:
        sa = np.ones(ma)
    if not np.all(np.isfinite(sa) & (sa > 0)):
        raise ValueError(f"amplitude_sigma must be finite and > 0, got {amplitude_sigma!r}")
    return sa


def measurements(jumps, amplitude, sigma, rel_sigma, amplitude_sigma, units, scaling,
                 omega_range) -> Measurements:
    """Parse and check every measurement and its error (ValueError / TypeError naming the
    value and the rule)."""
    items = parse_jumps(jumps) if jumps is not None else []
    omega = to_omega([v for _, v in items], units, scaling, omega_range)
    curve = parse_amplitude(amplitude, units, scaling, omega_range) if amplitude is not None \
        else None
    s = _jump_sigma(items, omega, sigma, rel_sigma, units)
    known = sigma is not None or rel_sigma is not None
    obs = omega
    if curve is not None:
        sa = _amplitude_sigma(curve[1], amplitude_sigma, rel_sigma)
        amp_known = amplitude_sigma is not None or rel_sigma is not None
        if items and amp_known != known:
            raise ValueError("give the errors of both jumps and amplitudes (sigma or rel_sigma, "
                             "and amplitude_sigma), or of neither")
        known = known or amp_known
        s = np.concatenate([s, sa])
        obs = np.concatenate([omega, curve[1]])
    return Measurements([d for d, _ in items], omega, obs, s, known,
                        None if curve is None else curve[0])

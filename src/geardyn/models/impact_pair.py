"""Gear rattle as an impact law: a free mass between two rigid stops.

    y'' + damping y' = force + sum_k (a_k cos k Omega tau + b_k sin k Omega tau),
    lower <= y <= upper,   y' -> -restitution y' at each impact.

State ``(y, v)``; surfaces ``y = lower`` and ``y = upper`` with impact resets; accumulating
impacts end in sticking on a stop while the applied force presses into it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import LinearField, PiecewiseLinearModel, Reset, Surface


@dataclass(frozen=True)
class ImpactPair(PiecewiseLinearModel):
    """The impact pair (see the module docstring); ``harmonics`` lists ``(k, a_k, b_k)``."""

    damping: float = 0.05
    force: float = 0.0
    harmonics: tuple = ((1, 1.0, 0.0),)
    lower: float = -1.0
    upper: float = 1.0
    restitution: float = 0.8
    Omega: float = 1.0

    dimension = 2
    state_names = ("y", "v")
    label_events = ((0, -1), (1, 1))
    rules = {
        "damping": (lambda v: v >= 0.0, "damping >= 0"),
        "restitution": (lambda v: 0.0 <= v <= 1.0, "0 <= restitution <= 1"),
    }

    def __post_init__(self):
        try:
            hs = tuple((int(k), float(a), float(b)) for k, a, b in self.harmonics)
        except (TypeError, ValueError) as exc:
            raise TypeError("ImpactPair.harmonics must be a sequence of (k, a_k, b_k), got "
                            f"{self.harmonics!r}") from exc
        for k, a, b in hs:
            if k < 1 or not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError(f"ImpactPair.harmonics entry {(k, a, b)} violates the rule "
                                 "k >= 1 with finite a_k, b_k")
        object.__setattr__(self, "harmonics", hs)
        if not self.upper > self.lower:
            raise ValueError(f"ImpactPair: upper = {self.upper!r} must exceed lower = "
                             f"{self.lower!r}")
        super().__post_init__()

    def surfaces(self):
        return [Surface((1.0, 0.0), self.lower, "lower stop"),
                Surface((1.0, 0.0), self.upper, "upper stop")]

    def field(self, signs):
        if not (signs[0] > 0 and signs[1] < 0):
            return None
        K = max((k for k, _, _ in self.harmonics), default=0)
        g = [np.array([0.0, self.force])] + [None] * K
        for k, a, b in self.harmonics:
            prev = g[k] if g[k] is not None else (np.zeros(2), np.zeros(2))
            g[k] = (prev[0] + np.array([0.0, a]), prev[1] + np.array([0.0, b]))
        return LinearField(A=[np.array([[0.0, 1.0], [0.0, -self.damping]])], g=g)

    def resets(self):
        return [Reset(0, +1, self.restitution), Reset(1, -1, self.restitution)]


def impact_pair(damping, force, harmonics, lower, upper, restitution, Omega):
    """``ImpactPair`` from its parameters (see the module docstring)."""
    return ImpactPair(damping=damping, force=force, harmonics=tuple(harmonics), lower=lower,
                      upper=upper, restitution=restitution, Omega=Omega)

"""A soft-impact oscillator: a linear oscillator against a one-sided elastic stop.

    y'' + damping y' + stiffness y + stop_stiffness H(y - gap) (y - gap)
        = amplitude cos(Omega tau + phase)

State ``(y, v)``; one surface ``y = gap``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import LinearField, PiecewiseLinearModel, Surface


@dataclass(frozen=True)
class OneSidedStop(PiecewiseLinearModel):
    """The soft-impact oscillator (see the module docstring)."""

    damping: float = 0.1
    stiffness: float = 1.0
    stop_stiffness: float = 20.0
    gap: float = 0.63
    amplitude: float = 1.0
    Omega: float = 1.0
    phase: float = 0.0

    dimension = 2
    state_names = ("y", "v")
    label_events = ((0, 1),)
    rules = {
        "damping": (lambda v: v >= 0.0, "damping >= 0"),
        "stiffness": (lambda v: v >= 0.0, "stiffness >= 0"),
        "stop_stiffness": (lambda v: v >= 0.0, "stop_stiffness >= 0"),
    }

    def surfaces(self):
        return [Surface((1.0, 0.0), self.gap, "stop y = gap")]

    def field(self, signs):
        k = self.stiffness + (self.stop_stiffness if signs[0] > 0 else 0.0)
        g0 = self.stop_stiffness * self.gap if signs[0] > 0 else 0.0
        a = self.amplitude
        return LinearField(
            A=[np.array([[0.0, 1.0], [-k, -self.damping]])],
            g=[np.array([0.0, g0]),
               (np.array([0.0, a * math.cos(self.phase)]),
                np.array([0.0, -a * math.sin(self.phase)]))])


def one_sided_stop(damping, stiffness, stop_stiffness, gap, amplitude, Omega, phase=0.0):
    """``OneSidedStop`` from its parameters (see the module docstring)."""
    return OneSidedStop(damping=damping, stiffness=stiffness, stop_stiffness=stop_stiffness,
                        gap=gap, amplitude=amplitude, Omega=Omega, phase=phase)

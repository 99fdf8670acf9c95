"""Two coupled oscillators, each with its own clearance (dead zone): 4 states, 4 surfaces.

    y1'' + 2 zeta1 y1' + (1 + chi cos Omega tau) f_{b1}(y1) + k12 (y1 - y2)
         = F1 + amplitude cos(Omega tau)
    y2'' + 2 zeta2 y2' + k2 f_{b2}(y2) + k12 (y2 - y1) = F2

with ``f_b(y) = y - b`` (y > b), 0 (|y| <= b), ``y + b`` (y < -b): a gear mesh with backlash
``b1`` coupled to a shaft in a bearing with radial clearance ``b2``.  State
``(y1, v1, y2, v2)``; surfaces ``y1 = +-b1``, ``y2 = +-b2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import LinearField, PiecewiseLinearModel, Surface


@dataclass(frozen=True)
class TwoClearance(PiecewiseLinearModel):
    """The two-clearance oscillator pair (see the module docstring)."""

    zeta1: float = 0.05
    zeta2: float = 0.05
    chi: float = 0.1
    b1: float = 0.5
    b2: float = 0.3
    k2: float = 2.0
    k12: float = 0.5
    F1: float = 0.1
    F2: float = 0.0
    amplitude: float = 0.5
    Omega: float = 1.0

    dimension = 4
    state_names = ("y1", "v1", "y2", "v2")
    label_events = ((0, 1), (1, -1), (2, 1), (3, -1))
    rules = {
        "zeta1": (lambda v: v >= 0.0, "zeta1 >= 0"),
        "zeta2": (lambda v: v >= 0.0, "zeta2 >= 0"),
        "chi": (lambda v: 0.0 <= v < 1.0, "0 <= chi < 1"),
        "b1": (lambda v: v >= 0.0, "b1 >= 0"),
        "b2": (lambda v: v >= 0.0, "b2 >= 0"),
        "k2": (lambda v: v >= 0.0, "k2 >= 0 (a stiffness)"),
        "k12": (lambda v: v >= 0.0, "k12 >= 0 (a stiffness)"),
    }

    def surfaces(self):
        return [Surface((1, 0, 0, 0), self.b1, "y1 = b1"),
                Surface((1, 0, 0, 0), -self.b1, "y1 = -b1"),
                Surface((0, 0, 1, 0), self.b2, "y2 = b2"),
                Surface((0, 0, 1, 0), -self.b2, "y2 = -b2")]

    def field(self, signs):
        s1p, s1m, s2p, s2m = signs
        if (s1p > 0 and s1m < 0) or (s2p > 0 and s2m < 0):
            return None
        c1 = 1.0 if (s1p > 0 or s1m < 0) else 0.0  # y1 in contact
        e1 = self.b1 if s1p > 0 else -self.b1
        c2 = 1.0 if (s2p > 0 or s2m < 0) else 0.0
        e2 = self.b2 if s2p > 0 else -self.b2
        k12, k2 = self.k12, self.k2
        A0 = np.array([[0.0, 1.0, 0.0, 0.0],
                       [-c1 - k12, -2.0 * self.zeta1, k12, 0.0],
                       [0.0, 0.0, 0.0, 1.0],
                       [k12, 0.0, -c2 * k2 - k12, -2.0 * self.zeta2]])
        A1 = np.zeros((4, 4))
        A1[1, 0] = -c1 * self.chi
        g0 = np.array([0.0, self.F1 + c1 * e1, 0.0, self.F2 + c2 * k2 * e2])
        g1 = np.array([0.0, self.amplitude + c1 * self.chi * e1, 0.0, 0.0])
        return LinearField(A=[A0, A1], g=[g0, g1])

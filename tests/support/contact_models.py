"""Small impact models written from scratch through the model contract, for the tests of exact
contact bookkeeping (sticking, release, accumulating impacts): the one-sided impact oscillator
of issue 18, a two-mass chain whose first mass meets a stop, and the bouncing ball."""

from dataclasses import dataclass

import numpy as np

from geardyn.models import LinearField, PiecewiseLinearModel, Reset, Surface


@dataclass(frozen=True)
class OneSidedImpact(PiecewiseLinearModel):
    """``y'' + c y' + y = F0 + A cos(Omega tau) + B sin(Omega tau)``, a rigid stop at ``y = 1``
    reached from below, restitution ``e``."""

    damping: float = 0.1
    F0: float = 0.5
    A: float = 0.8
    B: float = 0.3
    restitution: float = 0.6
    Omega: float = 0.35

    dimension = 2
    state_names = ("y", "v")

    def surfaces(self):
        return [Surface((1.0, 0.0), 1.0, "stop y = 1")]

    def field(self, signs):
        if signs[0] > 0:
            return None
        return LinearField(A=[np.array([[0.0, 1.0], [-1.0, -self.damping]])],
                           g=[np.array([0.0, self.F0]),
                              (np.array([0.0, self.A]), np.array([0.0, self.B]))])

    def resets(self):
        return [Reset(0, -1, self.restitution)]


@dataclass(frozen=True)
class StopChain(PiecewiseLinearModel):
    """Two unit masses: mass 1 (``y1``) on a spring to ground and a spring-damper ``(k, c)`` to
    mass 2; mass 1 meets a rigid stop ``y1 = 1`` from below (restitution ``e``); mass 1 is
    pushed by ``F0 + A cos(Omega tau)``, mass 2 by ``P cos(Omega tau)``.  State
    ``(y1, v1, y2, v2)``; the coupling damping makes the stuck mass's velocity enter the free
    mass's field (``A[v2, v1] = c``)."""

    k: float = 0.8
    c: float = 0.3
    F0: float = 3.0
    A: float = 0.3
    P: float = 0.4
    restitution: float = 0.0
    Omega: float = 1.3

    dimension = 4
    state_names = ("y1", "v1", "y2", "v2")

    def surfaces(self):
        return [Surface((1.0, 0.0, 0.0, 0.0), 1.0, "stop y1 = 1")]

    def field(self, signs):
        if signs[0] > 0:
            return None
        k, c = self.k, self.c
        a = np.array([[0.0, 1.0, 0.0, 0.0],
                      [-1.0 - k, -c - 0.05, k, c],
                      [0.0, 0.0, 0.0, 1.0],
                      [k, c, -k - 0.5, -c - 0.05]])
        return LinearField(A=[a], g=[np.array([0.0, self.F0, 0.0, 0.0]),
                                     np.array([0.0, self.A, 0.0, self.P])])

    def resets(self):
        return [Reset(0, -1, self.restitution)]


@dataclass(frozen=True)
class BouncingBall(PiecewiseLinearModel):
    """``y'' = -g`` above a floor ``y = 0`` (restitution ``e``); ``Omega`` only sets the grid."""

    g: float = 9.81
    restitution: float = 0.9
    Omega: float = 0.5

    dimension = 2
    state_names = ("y", "v")

    def surfaces(self):
        return [Surface((1.0, 0.0), 0.0, "floor y = 0")]

    def field(self, signs):
        if signs[0] < 0:
            return None
        return LinearField(A=[np.array([[0.0, 1.0], [0.0, 0.0]])], g=[np.array([0.0, -self.g])])

    def resets(self):
        return [Reset(0, +1, self.restitution)]


@dataclass(frozen=True)
class Coulomb(PiecewiseLinearModel):
    """``x'' + c x' + x + mu sign(x') = P cos(Omega tau)`` written with the surface ``v = 0``
    (dry friction: the field jumps by ``2 mu`` in the velocity row across it)."""

    mu: float = 0.5
    P: float = 1.0
    c: float = 0.0
    Omega: float = 0.5

    dimension = 2
    state_names = ("x", "v")

    def surfaces(self):
        return [Surface((0.0, 1.0), 0.0, "v = 0")]

    def field(self, signs):
        friction = -self.mu if signs[0] > 0 else self.mu
        return LinearField(A=[np.array([[0.0, 1.0], [-1.0, -self.c]])],
                           g=[np.array([0.0, friction]), np.array([0.0, self.P])])


@dataclass(frozen=True)
class ObliqueSwitch(PiecewiseLinearModel):
    """A planar switch on the oblique line ``x + 2 y = 0.5``: ``(x, y)' = A (x, y) +
    s (1 + modulation cos Omega tau) (1, 1)`` with ``s = strength`` on the side -1 and
    ``-strength`` on the side +1, so the field jumps along ``u = (1, 1)`` (``n . u = 3``) and
    both sides point into the line where ``|1.9 x - 1.2 y| < 3 strength (1 + modulation cos)``
    (``A = [[-0.1, -1], [1, -0.1]]``)."""

    strength: float = 0.8
    modulation: float = 0.9
    Omega: float = 1.0

    dimension = 2
    state_names = ("x", "y")

    def surfaces(self):
        return [Surface((1.0, 2.0), 0.5, "x + 2 y = 0.5")]

    def field(self, signs):
        s = -self.strength if signs[0] > 0 else self.strength
        a = np.array([[-0.1, -1.0], [1.0, -0.1]])
        return LinearField(A=[a], g=[np.array([s, s]),
                                     np.array([self.modulation * s, self.modulation * s])])

"""A forced Coulomb (dry-friction) oscillator with viscous damping and optional stops.

    x'' + 2 zeta x' + x + mu sign(x') = offset + P cos(Omega tau)    (|x| within the stops)

State ``(x, v)``; the friction surface ``v = 0``.  ``stops`` selects the stops at ``x = +gap``
and ``x = -gap``: 0 none, +1 the upper one only, -1 the lower one only, 2 both (symmetric).
With ``stop_stiffness = 0`` they are rigid, ``v -> -restitution v`` at each impact (sticking on
a stop after accumulating impacts); with ``stop_stiffness > 0`` they are soft, one-sided springs
``stop_stiffness (x - gap)`` beyond ``x = gap`` (and ``stop_stiffness (x + gap)`` below
``-gap``).  Built with :func:`geardyn.models.assembly.assemble`.  Without viscous damping
and stops, the non-stop periodic motion has Den Hartog's (1931) closed-form amplitude
``X = P sqrt(V^2 - (mu U / P)^2)``, ``V = 1 / (1 - Omega^2)``,
``U = sin(pi / Omega) / (Omega (1 + cos(pi / Omega)))``.  Sticking (``|x - offset| <= mu`` at
rest) is Filippov sliding on ``v = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .assembly import Force, Friction, Spring, Stop, assemble
from .mechanical import MechanicalModel


@dataclass(frozen=True)
class CoulombOscillator(MechanicalModel):
    """The forced Coulomb oscillator (see the module docstring)."""

    zeta: float = 0.0
    mu: float = 0.2
    P: float = 1.0
    Omega: float = 0.7
    offset: float = 0.0
    gap: float = 1.0
    restitution: float = 0.8
    stop_stiffness: float = 0.0
    stops: int = 0

    rules = {
        "zeta": (lambda v: v >= 0.0, "zeta >= 0"),
        "mu": (lambda v: v >= 0.0, "mu >= 0 (a friction coefficient)"),
        "gap": (lambda v: v > 0.0, "gap > 0"),
        "restitution": (lambda v: 0.0 <= v <= 1.0, "0 <= restitution <= 1"),
        "stop_stiffness": (lambda v: v >= 0.0, "stop_stiffness >= 0 (0: rigid stops)"),
    }

    def __post_init__(self):
        s = self.stops
        if isinstance(s, bool) or not (isinstance(s, int | float) and float(s) in (0, 1, -1, 2)):
            raise ValueError(f"CoulombOscillator.stops = {s!r} must be 0 (none), 1 (upper), "
                             "-1 (lower) or 2 (both)")
        object.__setattr__(self, "stops", int(s))
        super().__post_init__()

    def mechanics(self):
        sides = {0: (), 1: (1,), -1: (-1,), 2: (1, -1)}[self.stops]
        if self.stop_stiffness > 0.0:
            stops = [Spring("x", side * self.gap, self.stop_stiffness, side=side)
                     for side in sides]
        else:
            stops = [Stop("x", side * self.gap, self.restitution, side=side) for side in sides]
        return assemble([[1.0]], [[2.0 * self.zeta]], [[1.0]],
                        forcing=[Force("x", self.offset, order=0), Force("x", self.P)],
                        elements=[Friction("x", self.mu), *stops], names=("x", "v"),
                        owner="CoulombOscillator")


def coulomb_oscillator(mu=0.2, P=1.0, Omega=0.7, *, zeta=0.0, offset=0.0, stops=0, gap=1.0,
                       restitution=0.8, stop_stiffness=0.0):
    """``CoulombOscillator`` from its parameters (see the module docstring).

    Examples
    --------
    >>> from geardyn.models import coulomb_oscillator
    >>> coulomb_oscillator(mu=0.1, P=1.0, Omega=0.7).surfaces()[0].name
    'friction v = 0'
    """
    return CoulombOscillator(zeta=zeta, mu=mu, P=P, Omega=Omega, offset=offset, gap=gap,
                             restitution=restitution, stop_stiffness=stop_stiffness,
                             stops=stops)

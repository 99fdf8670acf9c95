"""A mass on a moving belt (the classical grazing-sliding example, di Bernardo et al. 2008,
ch. 8): ``x'' + c x' + x + mu sign(x' - belt) = P cos(Omega tau)`` written with the surface
``v = belt``.  While the mass slips slower than the belt (``v < belt``) the friction is the
constant ``+mu`` and the periodic orbit is the linear one, ``x = mu + Re(P e^{i Omega tau} /
(1 - Omega^2 + i c Omega))``, whose velocity peaks at ``P Omega / |1 - Omega^2 + i c Omega|``;
it grazes the belt speed at ``P* = belt |1 - Omega^2 + i c Omega| / Omega``, where the other
side's field points back (``n . f+ = n . f- - 2 mu``): a grazing-sliding bifurcation."""

from dataclasses import dataclass

from geardyn.models import Surface
from support.contact_models import Coulomb


@dataclass(frozen=True)
class BeltFriction(Coulomb):
    """See the module docstring: ``Coulomb``'s fields with the friction surface at the belt
    speed."""

    mu: float = 0.3
    P: float = 0.4
    c: float = 0.1
    Omega: float = 0.8
    belt: float = 1.0

    def surfaces(self):
        return [Surface((0.0, 1.0), self.belt, "v = belt")]


def grazing_sliding_amplitude(c: float, belt: float, Omega: float) -> float:
    """``P*`` at which the slip orbit's peak velocity reaches the belt speed."""
    return belt * abs(complex(1.0 - Omega ** 2, c * Omega)) / Omega

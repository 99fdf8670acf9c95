"""The gear pair with backlash as a piecewise-linear model, one or many mesh harmonics.

State ``(y1, y2)``; surfaces ``y1 = b`` (drive flank) and ``y1 = -b`` (back flank)::

    y1' = y2
    y2' = Wm + sum_j We_j (j Omega)^2 cos(j Omega tau + phi_j) - c(region) y2
          - kappa(tau) cos(beta) f(y1),     kappa = 1 + sum_j chi_j cos(j Omega tau + psi_j)

with the dead zone ``f`` of half-width ``b`` and ``c = 2 zeta cos(beta)`` (in every region, the
seed's convention, or only in contact with ``contact_damping=True``).  ``GearModel`` (the seed's
model) is the one-harmonic case with ``psi_1 = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import LinearField, PiecewiseLinearModel, Surface

#: the gear pair's label counts: p = entries into y1 > b, q = entries into y1 < -b
GEAR_LABEL_EVENTS = ((0, 1), (1, -1))


def gear_pair_field(signs, *, zeta, Wm, cos_beta, b, Omega, stiffness, error,
                    contact_damping=False):
    """The field of the region ``signs`` of the gear pair.

    ``stiffness``: ``[(chi_j, psi_j), ...]`` for harmonics j = 1, 2, ...; ``error``:
    ``[(We_j, phi_j), ...]``.  Returns ``None`` for the unreachable region (above b, below -b).
    """
    s_drive, s_back = signs
    if s_drive > 0 and s_back < 0:
        return None
    in_contact = s_drive > 0 or s_back < 0
    e = b if s_drive > 0 else -b
    cb = cos_beta
    c = 2.0 * zeta * cb if (in_contact or not contact_damping) else 0.0
    K = max(len(stiffness), len(error))
    A = [np.array([[0.0, 1.0], [-cb if in_contact else 0.0, -c]])]
    g = [np.array([0.0, Wm + (cb * e if in_contact else 0.0)])]
    for j in range(1, K + 1):
        chi, psi = stiffness[j - 1] if j <= len(stiffness) else (0.0, 0.0)
        we, phi = error[j - 1] if j <= len(error) else (0.0, 0.0)
        amp = we * (j * Omega) ** 2
        k_cos, k_sin = (chi * math.cos(psi), -chi * math.sin(psi)) if in_contact else (0.0, 0.0)
        A.append((np.array([[0.0, 0.0], [-cb * k_cos, 0.0]]),
                  np.array([[0.0, 0.0], [-cb * k_sin, 0.0]])))
        g.append((np.array([0.0, amp * math.cos(phi) + cb * e * k_cos]),
                  np.array([0.0, -amp * math.sin(phi) + cb * e * k_sin])))
    return LinearField(A, g)


def gear_surfaces(b):
    return [Surface((1.0, 0.0), b, "drive flank y1 = b"),
            Surface((1.0, 0.0), -b, "back flank y1 = -b")]


def _pairs(value, name, owner="MultiHarmonicGear"):
    """``value`` as a tuple of finite ``(amplitude, phase)`` pairs (errors name ``owner.name``)."""
    try:
        pairs = tuple((float(a), float(p)) for a, p in value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{owner}.{name} must be a sequence of (amplitude, phase) "
                        f"pairs, got {value!r}") from exc
    for j, (a, p) in enumerate(pairs):
        if not (math.isfinite(a) and math.isfinite(p)):
            raise ValueError(f"{owner}.{name}[{j}] = {(a, p)} must be finite")
    return pairs


def check_stiffness_positive(stiffness, owner="MultiHarmonicGear"):
    """The rule ``sum |chi_j| < 1``: the mesh stiffness ``1 + sum chi_j cos(...)`` stays > 0."""
    total = sum(abs(a) for a, _ in stiffness)
    if total >= 1.0:
        raise ValueError(f"{owner}.stiffness: sum of |chi_j| = {total} violates "
                         "the rule sum |chi_j| < 1 (the mesh stiffness must stay positive)")


@dataclass(frozen=True)
class MultiHarmonicGear(PiecewiseLinearModel):
    """The gear pair with a multi-harmonic mesh stiffness and transmission error.

    ``stiffness = ((chi_1, psi_1), (chi_2, psi_2), ...)`` and ``error = ((We_1, phi_1), ...)``
    list the harmonics j = 1, 2, ... (amplitude, phase in radians); ``contact_damping`` applies
    the mesh damping only while the teeth are in contact.  With one harmonic, ``psi_1 = 0`` and
    ``contact_damping=False`` it is the seed's ``GearModel``.
    """

    zeta: float = 0.04
    Wm: float = 0.15
    beta_deg: float = 21.0
    b: float = 0.6
    Omega: float = 1.2
    stiffness: tuple = ((0.1, 0.0),)
    error: tuple = ((0.15, math.pi),)
    contact_damping: bool = False

    dimension = 2
    state_names = ("y1", "y2")
    label_events = GEAR_LABEL_EVENTS
    rules = {
        "zeta": (lambda v: v >= 0.0, "zeta >= 0"),
        "beta_deg": (lambda v: 0.0 <= v < 90.0, "0 <= beta_deg < 90"),
        "b": (lambda v: v >= 0.0, "b >= 0"),
    }

    def __post_init__(self):
        object.__setattr__(self, "stiffness", _pairs(self.stiffness, "stiffness"))
        object.__setattr__(self, "error", _pairs(self.error, "error"))
        if not isinstance(self.contact_damping, bool | np.bool_):
            raise TypeError(f"MultiHarmonicGear.contact_damping must be a bool, got "
                            f"{self.contact_damping!r}")
        check_stiffness_positive(self.stiffness)
        super().__post_init__()

    @property
    def cos_beta(self) -> float:
        return math.cos(math.radians(self.beta_deg))

    def surfaces(self):
        return gear_surfaces(self.b)

    def field(self, signs):
        return gear_pair_field(signs, zeta=self.zeta, Wm=self.Wm, cos_beta=self.cos_beta,
                               b=self.b, Omega=self.Omega, stiffness=self.stiffness,
                               error=self.error, contact_damping=self.contact_damping)

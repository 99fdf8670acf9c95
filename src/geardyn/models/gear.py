"""The gear-pair model of the seed study (dimensionless single-degree-of-freedom form).

.. math::

    y_1' = y_2, \\qquad
    y_2' = W_m + W_e \\Omega^2 \\cos(\\Omega\\tau + \\varphi) - 2\\zeta\\cos\\beta\\, y_2
           - (1 + \\chi\\cos\\Omega\\tau)\\cos\\beta\\, f(y_1),

with the dead zone ``f(y) = y - b`` (``y > b``), ``0`` (``|y| <= b``), ``y + b`` (``y < -b``).
The stroboscopic section is ``tau = 0 mod T``, ``T = 2 pi / Omega``.

The phase convention
--------------------
The seed writes the transmission error as ``e(t) = E sin(omega_m t + phi)`` but forces with
``+ We Omega^2 cos(Omega tau + phi)`` and never states ``phi``; the sign of ``m_e e''`` is lost
on the way.  Taken literally (``phi = 0``) the model period-doubles near ``Omega = 1.40`` for
``b = 0.6`` and shows no chaos; the seed's claims (period doubling near 1.11, chaos in
1.32-1.82) appear with ``phi = pi``, i.e. ``e'' = -E omega^2 sin(...)`` projected with the
opposite sign.  ``phi`` is therefore an explicit field; ``GearModel()`` is the model as written
(``phi = 0``) and ``GearModel.seed_study()`` is the preset the study runs on (``phi = pi``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .._checks import as_real
from ..kernels.layout import N_PARAMS, P_B, P_CHI, P_COSB, P_OMEGA, P_PHI, P_WE, P_WM, P_ZETA
from .base import PiecewiseLinearModel
from .gear_pair import GEAR_LABEL_EVENTS, gear_pair_field, gear_surfaces

#: validation rules: field -> (predicate, rule text)
_RULES = {
    "zeta": (lambda v: v >= 0.0, "zeta >= 0"),
    "Wm": (lambda v: True, "finite"),
    "We": (lambda v: True, "finite"),
    "chi": (lambda v: 0.0 <= v < 1.0, "0 <= chi < 1"),
    "beta_deg": (lambda v: 0.0 <= v < 90.0, "0 <= beta_deg < 90"),
    "b": (lambda v: v >= 0.0, "b >= 0"),
    "Omega": (lambda v: v > 0.0, "Omega > 0"),
    "phi": (lambda v: True, "finite"),
}

#: the model fields, in order (also the parameters continuation and sweeps may vary)
PARAMETERS = tuple(_RULES)


@dataclass(frozen=True)
class GearModel(PiecewiseLinearModel):
    """Dimensionless helical gear pair with backlash (seed, eq. of section 1.2; Table 1).

    A ``geardyn.models.PiecewiseLinearModel`` (state ``(y1, y2)``, surfaces ``y1 = +-b``);
    the analyses use a hand-unrolled fast path for it, tested against the generic one.

    Parameters
    ----------
    zeta : float
        Damping ratio (>= 0).
    Wm : float
        Dimensionless mean load.
    We : float
        Dimensionless transmission-error amplitude.
    chi : float
        Mesh-stiffness fluctuation coefficient, ``0 <= chi < 1``.
    beta_deg : float
        Helix angle in degrees, ``0 <= beta < 90``.
    b : float
        Half backlash (>= 0).
    Omega : float
        Excitation (mesh) frequency ratio (> 0).
    phi : float
        Phase of the transmission-error forcing (radians); see the module docstring.

    Examples
    --------
    >>> import geardyn
    >>> m = geardyn.GearModel.seed_study(Omega=0.61)      # the preset "seed_study": phi = pi
    >>> m.dimension, m.state_names, round(m.period, 4)
    (2, ('y1', 'y2'), 10.3003)
    """

    zeta: float = 0.04
    Wm: float = 0.15
    We: float = 0.15
    chi: float = 0.1
    beta_deg: float = 21.0
    b: float = 0.6
    Omega: float = 1.2
    phi: float = 0.0

    dimension = 2
    state_names = ("y1", "y2")
    label_events = GEAR_LABEL_EVENTS
    PRESETS = {"seed_study": {"phi": math.pi}}
    DEFAULT_PRESET = "seed_study"
    #: the hand-unrolled 2-state kernels (kernels/stepper.py, periodmap.py) apply to this class
    FAST_PATH = True

    def __post_init__(self):
        for name, (ok, rule) in _RULES.items():
            v = as_real(getattr(self, name), f"GearModel.{name}")
            if not ok(v):
                raise ValueError(f"GearModel.{name} = {v!r} violates the rule {rule}")
            object.__setattr__(self, name, v)

    @classmethod
    def seed_study(cls, **changes) -> GearModel:
        """The preset of the seed study: Table 1 with ``phi = pi`` (see module docstring);
        the same as ``GearModel.preset("seed_study", **changes)``."""
        return cls.preset("seed_study", **changes)

    def replace(self, **changes) -> GearModel:
        """A copy with some fields changed (validated). Unknown names raise ``TypeError``."""
        unknown = set(changes) - set(PARAMETERS)
        if unknown:
            raise TypeError(f"unknown GearModel field(s) {sorted(unknown)}; "
                            f"fields are {list(PARAMETERS)}")
        return dataclasses.replace(self, **changes)

    # -- the model interface -------------------------------------------------------------------
    def surfaces(self):
        return gear_surfaces(self.b)

    def field(self, signs):
        return gear_pair_field(signs, zeta=self.zeta, Wm=self.Wm, cos_beta=self.cos_beta,
                               b=self.b, Omega=self.Omega, stiffness=((self.chi, 0.0),),
                               error=((self.We, self.phi),))

    # -- derived quantities -------------------------------------------------------------------
    @property
    def cos_beta(self) -> float:
        return math.cos(math.radians(self.beta_deg))

    @property
    def period(self) -> float:
        """Excitation period ``T = 2 pi / Omega`` (dimensionless time)."""
        return 2.0 * math.pi / self.Omega

    @property
    def trace(self) -> float:
        """Trace of the Jacobian of the vector field, the same in every region: -2 zeta cos b."""
        return -2.0 * self.zeta * self.cos_beta

    @property
    def static_equilibrium(self) -> tuple[float, float]:
        """The static deflection under the mean load: the rest point of the pair without
        excitation (``We = 0``, ``chi = 0``), ``(b + Wm / cos(beta), 0)`` in contact, or
        ``(-b + Wm / cos(beta), 0)`` on the back flank for a negative load ``Wm < 0``.  The start
        state of sweeps, continuation and simulations."""
        w = self.Wm / self.cos_beta
        return (self.b + w if w >= 0.0 else -self.b + w, 0.0)

    def mesh_stiffness(self, tau):
        """The mesh stiffness ``kappa(tau) = 1 + chi cos(Omega tau)`` (vectorised over tau)."""
        return 1.0 + self.chi * np.cos(self.Omega * np.asarray(tau, dtype=float))

    def liouville_det(self, n: int = 1) -> float:
        """Liouville's formula: ``det M = exp(-2 zeta cos(beta) n T)`` for any n periods."""
        return math.exp(self.trace * n * self.period)

    @property
    def params(self) -> np.ndarray:
        """The kernel parameter vector (see ``geardyn.kernels.layout``)."""
        p = np.empty(N_PARAMS)
        p[P_ZETA] = self.zeta
        p[P_WM] = self.Wm
        p[P_WE] = self.We
        p[P_CHI] = self.chi
        p[P_COSB] = self.cos_beta
        p[P_B] = self.b
        p[P_OMEGA] = self.Omega
        p[P_PHI] = self.phi
        return p

    def force(self, y1):
        """The dead-zone function ``f(y1)`` of half-width ``b`` (vectorised)."""
        y = np.asarray(y1, dtype=float)
        return np.where(y > self.b, y - self.b, np.where(y < -self.b, y + self.b, 0.0))

    def rhs(self, tau, y):
        """The vector field ``(y1', y2')`` at time ``tau`` (vectorised over trailing axes)."""
        y1, y2 = y[0], y[1]
        cb = self.cos_beta
        kappa = self.mesh_stiffness(tau)
        acc = (self.Wm + self.We * self.Omega**2 * np.cos(self.Omega * tau + self.phi)
               - 2.0 * self.zeta * cb * y2 - kappa * cb * self.force(y1))
        return np.array([y2, acc])

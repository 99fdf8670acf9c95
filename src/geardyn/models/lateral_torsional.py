"""The gear pair on bearings: torsional mesh coupled to the lateral (and axial) shaft motions.

Dimensional model (Kahraman-Singh type).  Along the transverse line of action the pinion and
the wheel move laterally by ``u1``, ``u2`` on bearings of stiffness ``kb_i``, damping ``cb_i``
and radial half-clearance ``C_i`` (a dead zone ``h_C(u) = u - C, 0, u + C``); the relative
torsional displacement is ``x = rb1 theta1 - rb2 theta2 - e(t)``.  The mesh deflection along the
line of action is ``delta = x + u1 - u2`` (plus ``tan(beta_b) (z1 - z2)`` with the axial option,
``z_i`` the axial displacements on thrust bearings ``ka_i``, ``ca_i``), and the mesh force is the
seed's ``F = cos(beta) [Km kappa(t) f_B(delta) + Cm delta']``.  The axial coupling uses the base
helix angle ``beta_b`` (``sin(beta_b) = sin(beta) cos(alpha_n)``): the normal mesh force lies in
the plane of action, inclined at ``beta_b`` to the transverse plane, so its axial component is
``tan(beta_b) = tan(beta) cos(alpha_t)`` times its transverse one (``tan(beta)`` is 7.3 %
above it for beta = 21 deg, alpha_n = 20 deg).  With the equivalent mass
``me`` of the torsional mode and the gear masses ``m_i``::

    me x''  = Fm - F + me (-e'')                  (torsion, the seed's equation for delta = x)
    m1 u1'' = -F          - cb1 u1' - kb1 h_C1(u1)
    m2 u2'' = +F          - cb2 u2' - kb2 h_C2(u2)
    m1 z1'' = -F tan(bb)  - ca1 z1' - ka1 z1       (axial option; the helical axial force)
    m2 z2'' = +F tan(bb)  - ca2 z2' - ka2 z2

Scaling: the seed's (``tau = omega_n t``, ``omega_n = sqrt(Km / me)``, lengths over ``bc``), and
``mu_i = me / m_i`` (mass ratios), ``k_i = kb_i / Km`` (bearing over mean mesh stiffness),
``zeta_i = cb_i / (2 sqrt(kb_i m_i))`` (bearing damping ratios), ``c_i = C_i / bc``
(dimensionless radial half-clearances), and ``ka_i``, ``zeta_a_i`` alike for the thrust
bearings.  The state is ``(delta, delta', u1, u1', u2, u2'[, z1, z1', z2, z2'])``: ``x`` is
eliminated (``x = delta - u1 + u2 - tan(beta_b)(z1 - z2)``), so the first coordinate is the mesh
deflection and its surfaces are the seed's ``delta = +-b``.  With ``-F~`` the mesh term of the
gear pair (``geardyn.models.gear_pair.gear_pair_field``: stiffness harmonics
``kappa = 1 + sum chi_j cos(j Omega tau + psi_j)``, damping ``2 zeta cos(beta)`` in every region
or only in contact) and ``B_i = k_i mu_i h_ci(u_i) + 2 zeta_i sqrt(k_i mu_i) u_i'``::

    u1'' = mu1 (-F~) - B1,   u2'' = -mu2 (-F~) - B2,   (z_i alike with tan(beta_b) mu_i, ka_i)
    delta'' = Wm + sum_j We_j (j Omega)^2 cos(j Omega tau + phi_j)
              + (1 + (mu1 + mu2)(1 + tan^2 beta_b)) (-F~) - B1 + B2 - tan(beta_b) (Bz1 - Bz2).

With rigid bearings (``k_i -> infinity``) ``u_i -> 0`` and ``delta`` obeys the torsional gear
pair's equation (``MultiHarmonicGear``; ``GearModel`` with one harmonic), to ``O(1 / k)``.
A clearance ``c_i = 0`` is a linear bearing and adds no surface; ``c_i > 0`` adds the surfaces
``u_i = +-c_i`` (Kahraman and Singh's multiple-clearance system).  Gravity and the bearing
preload are left out: the static bearing deflection comes from the mean mesh force only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import LinearField, PiecewiseLinearModel, Surface
from .gear_pair import (
    GEAR_LABEL_EVENTS,
    _pairs,
    check_stiffness_positive,
    gear_pair_field,
    gear_surfaces,
)


def _POSITIVE(v):
    return v > 0.0


def _NONNEG(v):
    return v >= 0.0


@dataclass(frozen=True)
class LateralTorsionalGear(PiecewiseLinearModel):
    """The gear pair on bearings, 6 states (see the module docstring for equations and scaling).

    Parameters: the gear pair's ``zeta, Wm, beta_deg, b, Omega, stiffness, error,
    contact_damping`` (``MultiHarmonicGear``'s conventions), and per bearing ``mu1, mu2`` (mass
    ratios me / m_i, > 0), ``k1, k2`` (bearing stiffness / mean mesh stiffness, > 0),
    ``zeta1, zeta2`` (bearing damping ratios, >= 0), ``c1, c2`` (radial half-clearances >= 0;
    0: no clearance surface).
    """

    zeta: float = 0.04
    Wm: float = 0.15
    beta_deg: float = 21.0
    b: float = 0.6
    Omega: float = 1.2
    mu1: float = 0.3
    mu2: float = 0.3
    k1: float = 2.0
    k2: float = 2.0
    zeta1: float = 0.05
    zeta2: float = 0.05
    c1: float = 0.0
    c2: float = 0.0
    stiffness: tuple = ((0.1, 0.0),)
    error: tuple = ((0.15, math.pi),)
    contact_damping: bool = False

    dimension = 6
    state_names = ("delta", "delta'", "u1", "u1'", "u2", "u2'")
    rules = {
        "zeta": (_NONNEG, "zeta >= 0"),
        "beta_deg": (lambda v: 0.0 <= v < 90.0, "0 <= beta_deg < 90"),
        "b": (_NONNEG, "b >= 0"),
        "mu1": (_POSITIVE, "mu1 > 0 (mass ratio me / m1)"),
        "mu2": (_POSITIVE, "mu2 > 0 (mass ratio me / m2)"),
        "k1": (_POSITIVE, "k1 > 0 (bearing stiffness)"),
        "k2": (_POSITIVE, "k2 > 0 (bearing stiffness)"),
        "zeta1": (_NONNEG, "zeta1 >= 0"),
        "zeta2": (_NONNEG, "zeta2 >= 0"),
        "c1": (_NONNEG, "c1 >= 0 (radial half-clearance)"),
        "c2": (_NONNEG, "c2 >= 0 (radial half-clearance)"),
    }

    def __post_init__(self):
        owner = type(self).__name__
        object.__setattr__(self, "stiffness", _pairs(self.stiffness, "stiffness", owner))
        object.__setattr__(self, "error", _pairs(self.error, "error", owner))
        if not isinstance(self.contact_damping, bool | np.bool_):
            raise TypeError(f"{owner}.contact_damping must be a bool, got "
                            f"{self.contact_damping!r}")
        check_stiffness_positive(self.stiffness, owner)
        super().__post_init__()

    # -- structure ------------------------------------------------------------------------------
    @property
    def cos_beta(self) -> float:
        return math.cos(math.radians(self.beta_deg))

    def _bearings(self):
        """``(state index, k, mu, zeta, clearance)`` of each bearing (radial, then axial)."""
        return [(2, self.k1, self.mu1, self.zeta1, self.c1),
                (4, self.k2, self.mu2, self.zeta2, self.c2)]

    def _coupling(self):
        """``a_i``: ``delta = x + sum a_i q_i`` over the bearing coordinates, and the mesh-force
        factor of each bearing coordinate's acceleration (``q_i'' = a_i mu_i (-F~) - B_i``)."""
        return [1.0, -1.0]

    def _clearances(self):
        """Bearings with a clearance: ``(bearing number, state index, c)``."""
        return [(j, q, c) for j, (q, _, _, _, c) in enumerate(self._bearings()) if c > 0.0]

    def surfaces(self):
        out = [Surface(s.normal + (0.0,) * (self.dimension - 2), s.offset, s.name)
               for s in gear_surfaces(self.b)]
        for j, q, c in self._clearances():
            n = [0.0] * self.dimension
            n[q] = 1.0
            out.append(Surface(tuple(n), c, f"bearing {j + 1} u{j + 1} = {c:g}"))
            out.append(Surface(tuple(n), -c, f"bearing {j + 1} u{j + 1} = {-c:g}"))
        return out

    @property
    def label_events(self):
        """Entries into mesh contact (drive, back flank) and into bearing contact (+c, -c)."""
        extra = []
        for i in range(len(self._clearances())):
            extra += [(2 + 2 * i, 1), (3 + 2 * i, -1)]
        return GEAR_LABEL_EVENTS + tuple(extra)

    # -- the field ------------------------------------------------------------------------------
    def field(self, signs):
        d = self.dimension
        mesh = gear_pair_field(signs[:2], zeta=self.zeta, Wm=0.0, cos_beta=self.cos_beta,
                               b=self.b, Omega=self.Omega, stiffness=self.stiffness, error=(),
                               contact_damping=self.contact_damping)
        if mesh is None:
            return None
        # Wm and the transmission-error forcing: the free-flight field without damping
        forcing = gear_pair_field((-1, 1), zeta=0.0, Wm=self.Wm, cos_beta=self.cos_beta,
                                  b=self.b, Omega=self.Omega, stiffness=(), error=self.error)
        contact = {}
        for i, (_, q, c) in enumerate(self._clearances()):
            sp, sm = signs[2 + 2 * i], signs[3 + 2 * i]
            if sp > 0 and sm < 0:
                return None
            contact[q] = (1.0 if (sp > 0 or sm < 0) else 0.0, c if sp > 0 else -c)
        K = max(len(mesh.A), len(mesh.g), len(forcing.g))
        A = [np.zeros((d, d))] + [(np.zeros((d, d)), np.zeros((d, d))) for _ in range(K - 1)]
        g = [np.zeros(d)] + [(np.zeros(d), np.zeros(d)) for _ in range(K - 1)]
        a = self._coupling()
        bearings = self._bearings()
        lam = 1.0 + sum(ai * ai * mu for ai, (_, _, mu, _, _) in zip(a, bearings, strict=True))
        factors = [(1, lam)] + [(q + 1, ai * mu) for ai, (q, _, mu, _, _) in
                                zip(a, bearings, strict=True)]
        for k in range(K):
            for part in range(1 if k == 0 else 2):
                ma = _term(mesh.A, k, part)
                mg = _term(mesh.g, k, part)
                Ak = A[k] if k == 0 else A[k][part]
                gk = g[k] if k == 0 else g[k][part]
                for row, fac in factors:
                    if ma is not None:
                        Ak[row, 0:2] += fac * ma[1]
                    if mg is not None:
                        gk[row] += fac * mg[1]
                fg = _term(forcing.g, k, part)
                if fg is not None:
                    gk[1] += fg[1]
        A0, g0 = A[0], g[0]
        for q in range(0, d, 2):
            A0[q, q + 1] = 1.0
        for ai, (q, k_b, mu, z_b, _) in zip(a, bearings, strict=True):
            on, e = contact.get(q, (1.0, 0.0))
            row_a = np.zeros(d)
            row_a[q] = -k_b * mu * on
            row_a[q + 1] = -2.0 * z_b * math.sqrt(k_b * mu)
            row_g = k_b * mu * on * e
            A0[q + 1] += row_a
            g0[q + 1] += row_g
            A0[1] += ai * row_a
            g0[1] += ai * row_g
        return LinearField(A, g)

    # -- derived quantities ---------------------------------------------------------------------
    @property
    def static_equilibrium(self) -> tuple:
        """The rest state under the mean load (no excitation): ``delta = +-b + Wm / cos(beta)``
        in contact, each bearing deflected by the static mesh force ``Wm``
        (``q_i = -a_i (Wm / k_i + c_i sign Wm)``)."""
        w = self.Wm / self.cos_beta
        x = [self.b + w if w >= 0.0 else -self.b + w, 0.0]
        sgn = 1.0 if self.Wm >= 0.0 else -1.0
        for ai, (_, k_b, _, _, c) in zip(self._coupling(), self._bearings(), strict=True):
            x += [-ai * (self.Wm / k_b + sgn * c), 0.0]
        return tuple(x)

    @property
    def trace(self) -> float:
        """The constant ``tr A`` (no stiffness term enters the trace): ``-lambda 2 zeta cos(beta)``
        for the mesh (``lambda = 1 + sum a_i^2 mu_i``) minus the bearing dampings."""
        return self.description.mean_trace(0)


@dataclass(frozen=True)
class AxialLateralTorsionalGear(LateralTorsionalGear):
    """``LateralTorsionalGear`` with the helical axial component: 10 states, the thrust bearings
    ``ka1, ka2`` (axial stiffness / mean mesh stiffness, > 0) and ``zeta_a1, zeta_a2`` (their
    damping ratios); the mesh deflection gains ``tan(beta_b) (z1 - z2)`` and each gear the axial
    force ``-+F tan(beta_b)``, with the base helix angle ``sin(beta_b) = sin(beta) cos(alpha_n)``
    from ``beta_deg`` (the reference helix angle) and ``alpha_n_deg`` (the normal pressure angle,
    default 20 deg; see the module docstring).  Where ``beta_deg`` already is the base helix
    angle (``geardyn.gears.Conventions(projection="base")``) pass ``alpha_n_deg=0``."""

    ka1: float = 2.0
    ka2: float = 2.0
    zeta_a1: float = 0.05
    zeta_a2: float = 0.05
    alpha_n_deg: float = 20.0

    dimension = 10
    state_names = ("delta", "delta'", "u1", "u1'", "u2", "u2'", "z1", "z1'", "z2", "z2'")
    rules = {**LateralTorsionalGear.rules,
             "ka1": (_POSITIVE, "ka1 > 0 (thrust bearing stiffness)"),
             "ka2": (_POSITIVE, "ka2 > 0 (thrust bearing stiffness)"),
             "zeta_a1": (_NONNEG, "zeta_a1 >= 0"),
             "zeta_a2": (_NONNEG, "zeta_a2 >= 0"),
             "alpha_n_deg": (lambda v: 0.0 <= v < 90.0, "0 <= alpha_n_deg < 90")}

    def _bearings(self):
        return super()._bearings() + [(6, self.ka1, self.mu1, self.zeta_a1, 0.0),
                                      (8, self.ka2, self.mu2, self.zeta_a2, 0.0)]

    @property
    def beta_b_deg(self) -> float:
        """Base helix angle [deg]: ``asin(sin(beta) cos(alpha_n))``."""
        return math.degrees(math.asin(math.sin(math.radians(self.beta_deg))
                                      * math.cos(math.radians(self.alpha_n_deg))))

    def _coupling(self):
        t = math.tan(math.radians(self.beta_b_deg))
        return [1.0, -1.0, t, -t]


def _term(terms, k, part):
    """Part ``part`` (0 cos, 1 sin) of harmonic ``k`` of a LinearField list, or None."""
    if k >= len(terms) or terms[k] is None:
        return None
    t = terms[k]
    if k == 0:
        return t if part == 0 else None
    if isinstance(t, tuple):
        return t[part]
    return t if part == 0 else None

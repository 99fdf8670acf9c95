"""Loaded static transmission error of a pair from a thin-slice model, and the multi-harmonic
model built from it.

Field of action (``geardyn.gears.fluctuation``): roll coordinate ``u`` along the transverse path
of contact, from ``u = 0`` (start of contact A, the gear tip) to ``u = g_alpha`` (end E, the
pinion tip), face coordinate ``0 <= z <= b``; tooth pair ``n`` touches along the straight line
``u = s - n p_bt + z tan(beta_b)`` at roll position ``s`` (one mesh cycle is ``0 <= s <
p_bt``, the mesh angle is ``theta = 2 pi s / p_bt``, the model's ``Omega tau``).

Thin slices.  The face width is cut into ``n_slices`` strips; in each strip the part of every
contact line inside the field is an independent spring of stiffness ``c_l dl`` (``dl`` its exact
length, so that the unloaded total is the exact ``L(s)``) with ``c_l = k / L0``: the ISO 6336-1
mesh stiffness ``k = c_gamma_alpha b`` (with ISO's low-load correction at this torque) spread
uniformly over the mean contact-line length ``L0 = b eps_alpha / cos(beta_b)``.  No coupling
between slices, stiffness uniform along the profile (the stated simplification; the ISO
alternative is a single mean stiffness).  Each spring has an initial gap ``g`` [um, normal to
the flanks] at its midpoint:

* tip relief (``TipRelief``; linear or parabolic, amount ``C_a`` and length ``L_a`` measured as
  roll length along the path of contact): pinion tip ``C_a ((u - (g_alpha - L_a)) / L_a)^e``
  for ``u > g_alpha - L_a``, gear tip ``C_a ((L_a - u) / L_a)^e`` for ``u < L_a``, ``e = 1``
  (linear) or 2 (parabolic);
* lead crowning ``C_b (2 z / b - 1)^2`` (amount ``C_b`` at both face ends);
* deviations (``Deviations``; signed, from ISO 1328 by ``Deviations.from_grade``, the larger
  gear's tolerance values): base pitch deviation ``f_pb u / p_bt`` (every pair offset by
  ``f_pb`` from the previous one: a pinion base pitch shorter than the gear's, the same on every
  tooth so the TE stays mesh-periodic), profile slope ``f_Halpha (u / g_alpha - 1/2)``,
  profile form ``f_falpha (1 - 4 (u / g_alpha - 1/2)^2)`` (a barrelled profile of depth
  ``f_falpha``); lead deviations along the face (ISO 1328-1:2013 class values by
  ``Deviations.from_grade``): helix slope ``|f_Hbeta| z / b`` for ``f_Hbeta > 0`` and
  ``|f_Hbeta| (1 - z / b)`` for ``f_Hbeta < 0`` (the flank recedes linearly across the face
  from the end that carries, ``z = 0`` or ``z = b``; the same on every tooth, i.e. a constant
  mesh misalignment; the gap is measured from that end, so the TE mean is the approach from
  first contact) and helix form ``f_fbeta (1 - (2 z / b - 1)^2)`` (an amount >= 0: a hollow
  lead of depth ``f_fbeta``, the opposite of crowning, loading both face ends).

The normal approach ``delta`` at each ``s`` solves ``sum c_l dl max(delta - g, 0) = F_bn``
exactly (sorted gaps, piecewise linear), ``F_bn = T1 / (rb1 cos(beta_b))`` the normal mesh
force.  Reported along the transverse line of action (the model's coordinate): the loaded
static TE ``te = delta / cos(beta_b)`` (the measured TE, ``x + e``), its split into the elastic
part ``F_bn / (k_t(s) cos(beta_b))`` and the kinematic part ``e = sum_loaded w g /
(sum_loaded w cos(beta_b))`` (the stiffness-weighted mean gap of the loaded springs), with
``k_t(s) = sum_loaded c_l dl`` the tangent mesh stiffness.

The model built from it (``geometric_model``, a ``GeometricGear``) carries the loaded contact at
the operating load: its stiffness harmonics are those of ``kappa = k_t / mean(k_t)``, its error
harmonics those of ``e / bc``, its ``error_mean`` the mean ``mean(e) / bc`` (the mean gap of the
deviations shifts the drive contact: it moves the measured TE, not the motion, since the
model's one TE moves both flanks), and its stiffness level is the loaded contact's mean
``mean(k_t)`` in place of ISO's full-contact ``k`` (0.314 of it for Table 2 at 17 N m with
grade-5 pitch and profile deviations, where one pair carries): ``geometric_scaling`` sets the
model's ``Km`` so that its static deflection ``Fm / (Km cos)`` is the contact's, ``F_bn /
(mean(k_t) cos(beta_b))`` along the transverse line of action,

    Km = mean(k_t) (Fm / F_bn) cos(beta_b) / cos,

i.e. ``mean(k_t)`` with ``Conventions(projection="base")`` and the seed's load, ``mean(k_t)
cos^2(beta_b) / cos^2(beta)`` (1.7 % above it for Table 2) with the seed's conventions, and
``mean(k_t) cos(beta_b)`` with ``projection="base", load="transverse"`` (then also ``Km cos =
mean(k_t) cos^2(beta_b)``, the transverse stiffness of the physical equation); ``omega_n``,
``Omega(rpm)`` and ``Wm`` follow (``Conventions.stiffness`` does not apply).  Its quasi-static
response (the dynamics removed: ``y1 = b + Wm / (cos kappa)``) then gives the thin-slice TE,
``bc (y1 - b + e) = F_bn / (cos(beta_b) k_t) + e``, up to the truncation of the harmonics
(tested to 0.5 % in the mean and the first harmonics).  Without gaps ``e = 0`` and ``te = F_bn /
(c_l L(s))``.  The load-dependent effective contact ratio is ``mean(L_loaded) cos(beta_b) / b``
(``eps_alpha`` without modifications) and the effective stiffness ``mean(k_t)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..models.gear_pair import MultiHarmonicGear
from . import _validate as V
from .fluctuation import sampled_harmonics
from .geometry import HelicalPair
from .iso import iso1328_deviations, iso1328_lead
from .operating import Scaling

__all__ = ["Deviations", "GeometricGear", "LoadedTE", "Modifications", "TipRelief",
           "geometric_model", "geometric_scaling", "loaded_te", "model_scaling"]

_SHAPES = {"linear": 1.0, "parabolic": 2.0}
_NO_CONTACT = 1e30


@dataclass(frozen=True)
class TipRelief:
    """Tip relief of one gear: ``amount_um`` (>= 0) at the tip, over ``length_mm`` (> 0) of roll
    length along the path of contact, ``shape`` ``"linear"`` or ``"parabolic"``."""

    amount_um: float
    length_mm: float
    shape: str = "linear"

    def __post_init__(self):
        a = V.real("TipRelief", "amount_um", self.amount_um)
        if a < 0.0:
            raise ValueError(f"TipRelief.amount_um = {a!r} violates the rule amount_um >= 0")
        n = V.real("TipRelief", "length_mm", self.length_mm)
        if n <= 0.0:
            raise ValueError(f"TipRelief.length_mm = {n!r} violates the rule length_mm > 0")
        if self.shape not in _SHAPES:
            raise ValueError(f"TipRelief.shape = {self.shape!r} violates the rule shape in "
                             f"{tuple(_SHAPES)}")
        object.__setattr__(self, "amount_um", a)
        object.__setattr__(self, "length_mm", n)

    def check(self, pair: HelicalPair, who: str):
        if self.length_mm > pair.g_alpha:
            raise ValueError(f"{who} TipRelief.length_mm = {self.length_mm:g} mm is longer than "
                             f"the active profile (roll length g_alpha = {pair.g_alpha:.6g} mm "
                             f"along the path of contact)")

    def gap(self, dist_from_tip):
        """Relief [um] at roll distance ``dist_from_tip`` [mm] from the tip end."""
        xi = np.clip((self.length_mm - dist_from_tip) / self.length_mm, 0.0, 1.0)
        return self.amount_um * xi ** _SHAPES[self.shape]


@dataclass(frozen=True)
class Modifications:
    """Flank modifications: ``pinion`` / ``gear`` tip relief (``TipRelief`` or None) and lead
    crowning ``crowning_um`` (>= 0) at the face ends."""

    pinion: TipRelief | None = None
    gear: TipRelief | None = None
    crowning_um: float = 0.0

    def __post_init__(self):
        for who in ("pinion", "gear"):
            v = getattr(self, who)
            if v is not None and not isinstance(v, TipRelief):
                raise TypeError(f"Modifications.{who} must be a TipRelief or None, got {v!r}")
        c = V.real("Modifications", "crowning_um", self.crowning_um)
        if c < 0.0:
            raise ValueError(f"Modifications.crowning_um = {c!r} violates the rule "
                             f"crowning_um >= 0")
        object.__setattr__(self, "crowning_um", c)

    @classmethod
    def long_relief(cls, pair: HelicalPair, torque_Nm: float,
                    shape: str = "linear") -> Modifications:
        """"Long relief, design load" on both tips: length ``(eps_alpha - 1) p_bt`` (the whole
        double-contact zone of a spur pair), amount the normal deflection of one tooth pair
        over the full face at the design load, ``F_bn / (c_l b / cos(beta_b))``."""
        f_bn, c_l, _ = _load(pair, torque_Nm)
        amount = f_bn / (c_l * pair.width / math.cos(pair.beta_b_rad))
        length = max(pair.eps_alpha - 1.0, 1e-6) * pair.p_bt
        tr = TipRelief(amount, length, shape)
        return cls(pinion=tr, gear=tr)


@dataclass(frozen=True)
class Deviations:
    """Manufacturing deviations [um] (module docstring for how each enters): signed base pitch
    ``f_pb_um``, profile slope ``f_Halpha_um``, profile form ``f_falpha_um`` and helix slope
    ``f_Hbeta_um``; the helix form ``f_fbeta_um`` is an amount (>= 0, the depth of a hollow
    lead)."""

    f_pb_um: float = 0.0
    f_Halpha_um: float = 0.0
    f_falpha_um: float = 0.0
    f_Hbeta_um: float = 0.0
    f_fbeta_um: float = 0.0

    def __post_init__(self):
        for n in ("f_pb_um", "f_Halpha_um", "f_falpha_um", "f_Hbeta_um", "f_fbeta_um"):
            object.__setattr__(self, n, V.real("Deviations", n, getattr(self, n)))
        if self.f_fbeta_um < 0.0:
            raise ValueError(f"Deviations.f_fbeta_um = {self.f_fbeta_um!r} violates the rule "
                             f"f_fbeta_um >= 0 (the helix form deviation is an amount: the "
                             f"depth of the hollow lead)")

    @classmethod
    def from_grade(cls, pair: HelicalPair, grade, *, lead: bool = True) -> Deviations:
        """ISO tolerance values of accuracy ``grade`` as deviations: base pitch and profile from
        ISO 1328-1:1995 (grades 0..12), with ``lead`` the helix slope and form from ISO
        1328-1:2013 (classes 1..11; ``lead=False`` leaves them 0 and admits grades 0 and 12)."""
        d = iso1328_deviations(pair, grade)
        kw = {}
        if lead:
            t = iso1328_lead(pair, grade)
            kw = {"f_Hbeta_um": t.f_Hbeta_um, "f_fbeta_um": t.f_fbeta_um}
        return cls(f_pb_um=d.f_pb_um, f_Halpha_um=d.f_Halpha_um, f_falpha_um=d.f_falpha_um,
                   **kw)


def _load(pair: HelicalPair, torque_Nm: float):
    t = V.real("loaded_te", "torque_Nm", torque_Nm)
    if t == 0.0:
        raise ValueError("loaded_te.torque_Nm = 0 violates the rule torque_Nm != 0 (no load)")
    w = pair.line_load(abs(t))
    k = pair.mesh_stiffness_at(w) * 1e-6  # N/um
    c_l = k / pair.mean_contact_line_length  # N/um per mm of contact line
    f_bn = abs(t) / (pair.db1 / 2000.0) / math.cos(pair.beta_b_rad)
    return f_bn, c_l, k


@dataclass(frozen=True)
class LoadedTE:
    """Loaded static TE over one mesh cycle (arrays over ``s_mm``; module docstring).

    ``te_um`` loaded TE along the transverse line of action (``x + e``), ``gap_um`` its
    kinematic part ``e``, ``stiffness_N_per_um`` the tangent mesh stiffness ``k_t(s)`` (normal
    force over normal approach), ``contact_length_mm`` the unloaded ``L(s)``,
    ``loaded_length_mm`` the loaded part of it, ``force_N`` the normal force ``F_bn``;
    ``face_load_N`` the load distribution along the face width: the normal force carried by
    each face slice (centres ``z_mm``), averaged over the mesh cycle (it sums to ``force_N``).
    """

    pair: HelicalPair
    s_mm: np.ndarray
    te_um: np.ndarray
    gap_um: np.ndarray
    stiffness_N_per_um: np.ndarray
    contact_length_mm: np.ndarray
    loaded_length_mm: np.ndarray
    force_N: float
    z_mm: np.ndarray | None = None
    face_load_N: np.ndarray | None = None

    @property
    def mean_te_um(self) -> float:
        return float(self.te_um.mean())

    @property
    def te_pp_um(self) -> float:
        return float(np.ptp(self.te_um))

    @property
    def eps_alpha_eff(self) -> float:
        """Load-dependent effective contact ratio ``mean(L_loaded) cos(beta_b) / b``."""
        return float(self.loaded_length_mm.mean() * math.cos(self.pair.beta_b_rad)
                     / self.pair.width)

    @property
    def k_eff_N_per_m(self) -> float:
        """Effective (mean tangent) mesh stiffness [N/m], ISO's normal convention."""
        return float(self.stiffness_N_per_um.mean() * 1e6)

    def te_harmonics(self, order: int):
        """``((A_j [um], phi_j), ...)`` of ``te_um`` against the mesh angle."""
        return sampled_harmonics(self.te_um, order)

    def gap_harmonics(self, order: int):
        """``((A_j [um], phi_j), ...)`` of the kinematic part ``gap_um``."""
        return sampled_harmonics(self.gap_um, order)

    def stiffness_harmonics(self, order: int):
        """Relative harmonics ``((chi_j, psi_j), ...)`` of ``k_t / mean(k_t)``."""
        k = self.stiffness_N_per_um
        return sampled_harmonics(k / k.mean(), order)


def _check_count(name, v, lo):
    return V.whole("loaded_te", name, v, lo)


def loaded_te(pair: HelicalPair, torque_Nm: float, modifications: Modifications | None = None,
              deviations: Deviations | None = None, *, n_roll: int = 128,
              n_slices: int = 40) -> LoadedTE:
    """Loaded static TE of ``pair`` at pinion torque ``torque_Nm`` [N m] (drive flank; the sign
    is ignored) over one mesh cycle sampled at ``n_roll`` roll positions, ``n_slices`` face
    slices (module docstring)."""
    if not isinstance(pair, HelicalPair):
        raise TypeError(f"loaded_te needs a HelicalPair, got {type(pair).__name__}")
    mods = modifications or Modifications()
    dev = deviations or Deviations()
    if not isinstance(mods, Modifications):
        raise TypeError("loaded_te.modifications must be a Modifications")
    if not isinstance(dev, Deviations):
        raise TypeError("loaded_te.deviations must be a Deviations")
    for who in ("pinion", "gear"):
        tr = getattr(mods, who)
        if tr is not None:
            tr.check(pair, who)
    n_roll = _check_count("n_roll", n_roll, 8)
    n_slices = _check_count("n_slices", n_slices, 1)
    f_bn, c_l, _ = _load(pair, torque_Nm)

    ga, p, b, bb = pair.g_alpha, pair.p_bt, pair.width, pair.beta_b_rad
    t = math.tan(bb)
    span = b * t
    s = np.arange(n_roll) * p / n_roll
    n = np.arange(-int(math.ceil(span / p)) - 2, int(math.ceil(ga / p)) + 2)
    z0 = np.arange(n_slices) * b / n_slices
    z1 = z0 + b / n_slices
    c = s[:, None, None] - n[None, :, None] * p  # u of line n at z = 0
    if t == 0.0:
        inside = (c >= 0.0) & (c <= ga)
        lo = np.broadcast_to(z0, c.shape[:2] + (n_slices,))
        hi = np.broadcast_to(z1, lo.shape)
        lo = np.where(inside, lo, 0.0)
        hi = np.where(inside, hi, 0.0)
    else:
        zin_lo = np.clip(-c / t, 0.0, b)
        zin_hi = np.clip((ga - c) / t, 0.0, b)
        lo = np.maximum(zin_lo, z0)
        hi = np.minimum(zin_hi, z1)
    dz = np.maximum(hi - lo, 0.0)
    zm = 0.5 * (lo + hi)
    u = c + zm * t
    dl = dz / math.cos(bb)
    gap = np.zeros_like(u)
    if mods.gear is not None:
        gap += mods.gear.gap(u)
    if mods.pinion is not None:
        gap += mods.pinion.gap(ga - u)
    if mods.crowning_um:
        gap += mods.crowning_um * (2.0 * zm / b - 1.0) ** 2
    if dev.f_pb_um:
        gap += dev.f_pb_um * u / p
    if dev.f_Halpha_um:
        gap += dev.f_Halpha_um * (u / ga - 0.5)
    if dev.f_falpha_um:
        gap += dev.f_falpha_um * (1.0 - 4.0 * (u / ga - 0.5) ** 2)
    if dev.f_Hbeta_um:  # zero at the loaded end, |f_Hbeta| at the other
        gap += abs(dev.f_Hbeta_um) * (zm / b if dev.f_Hbeta_um > 0.0 else 1.0 - zm / b)
    if dev.f_fbeta_um:
        gap += dev.f_fbeta_um * (1.0 - (2.0 * zm / b - 1.0) ** 2)

    on = dl > 0.0
    w = np.where(on, c_l * dl, 0.0).reshape(n_roll, -1)
    g = np.where(on, gap, _NO_CONTACT).reshape(n_roll, -1)
    length = dl.reshape(n_roll, -1)
    order = np.argsort(g, axis=1, kind="stable")
    gs = np.take_along_axis(g, order, axis=1)
    ws = np.take_along_axis(w, order, axis=1)
    W = np.cumsum(ws, axis=1)
    G = np.cumsum(ws * np.where(ws > 0.0, gs, 0.0), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        cand = (f_bn + G) / W
    g_next = np.concatenate([gs[:, 1:], np.full((n_roll, 1), np.inf)], axis=1)
    valid = (W > 0.0) & (cand >= gs) & (cand <= g_next)
    if not np.all(valid.any(axis=1)):
        raise ValueError("loaded_te: no contact at some roll position (gaps everywhere?)")
    m = np.argmax(valid, axis=1)
    rows = np.arange(n_roll)
    delta = cand[rows, m]
    k_t = W[rows, m]
    e = G[rows, m] / k_t
    loaded = (g < delta[:, None]) & (w > 0.0)
    cb = math.cos(bb)
    spring = np.where(loaded, w * (delta[:, None] - np.where(loaded, g, 0.0)), 0.0)
    face = spring.reshape(n_roll, n.size, n_slices).sum(axis=1).mean(axis=0)
    return LoadedTE(pair=pair, s_mm=s, te_um=delta / cb, gap_um=e / cb,
                    stiffness_N_per_um=k_t, contact_length_mm=length.sum(axis=1),
                    loaded_length_mm=np.where(loaded, length, 0.0).sum(axis=1),
                    force_N=f_bn, z_mm=0.5 * (z0 + z1), face_load_N=face)


@dataclass(frozen=True)
class GeometricGear(MultiHarmonicGear):
    """The ``MultiHarmonicGear`` built from the loaded contact (``geometric_model``; module
    docstring), with what its harmonics cannot hold:

    ``error_mean``
        the mean kinematic TE ``mean(e) / bc`` (the mean gap of the loaded springs): a constant
        shift of the drive-flank contact that enters the measured TE ``bc (y1 - b + e)``
        (``geardyn.gears.outputs.measured_te``) but not the motion (the model's TE moves both
        flanks alike);
    ``stiffness_ratio``
        the model's ``Km`` on the loaded contact (``geometric_scaling``) over the ``Km`` of
        ISO's full-contact stiffness at this load and with these conventions (> 0): the model's
        ``omega_n``, ``Omega(rpm)`` and ``Wm`` are those of ``Km = stiffness_ratio Km_ISO``
        (``model_scaling``).

    Neither enters the equation of motion, which is ``MultiHarmonicGear``'s.
    """

    error_mean: float = 0.0
    stiffness_ratio: float = 1.0

    rules = {**MultiHarmonicGear.rules,
             "stiffness_ratio": (lambda v: v > 0.0, "stiffness_ratio > 0")}


def geometric_scaling(pair: HelicalPair, op, loaded: LoadedTE, conventions=None) -> Scaling:
    """The ``Scaling`` of ``op`` (an ``OperatingPoint``) on the loaded contact ``loaded`` (a
    ``LoadedTE`` at ``op.torque_Nm``): the model's ``Km = mean(k_t) (Fm / F_bn) cos(beta_b) /
    cos`` (module docstring: the model's static deflection ``Fm / (Km cos)`` is the contact's
    ``F_bn / (mean(k_t) cos(beta_b))``), with ``omega_n = sqrt(Km / me)``, ``Omega(rpm)`` and
    ``Wm = Fm / (Km bc)`` from it and the ``conventions``."""
    if not isinstance(loaded, LoadedTE):
        raise TypeError(f"geometric_scaling needs a LoadedTE, got {type(loaded).__name__}")
    iso = op.scaling(pair, conventions)
    f_bn = _load(pair, op.torque_Nm)[0]
    if not math.isclose(loaded.force_N, f_bn, rel_tol=1e-12):
        raise ValueError(f"the LoadedTE's normal force {loaded.force_N:.6g} N is not that of "
                         f"op.torque_Nm = {op.torque_Nm:g} N m ({f_bn:.6g} N)")
    km = loaded.k_eff_N_per_m * abs(iso.Fm) / f_bn * math.cos(pair.beta_b_rad) / iso.cos
    return Scaling(pair, op.torque_Nm, op.bc_um, iso.conventions, op.application_factor,
                   model_stiffness_N_per_m=km)


def model_scaling(pair: HelicalPair, op, model, conventions=None) -> Scaling:
    """The ``Scaling`` a gear-pair ``model`` of ``pair`` at ``op`` is built on: ``op``'s (ISO
    stiffness), or for a ``GeometricGear`` the one with ``Km = stiffness_ratio Km_ISO``."""
    sc = op.scaling(pair, conventions)
    if not isinstance(model, GeometricGear):
        return sc
    return Scaling(pair, op.torque_Nm, op.bc_um, sc.conventions, op.application_factor,
                   model_stiffness_N_per_m=model.stiffness_ratio * sc.Km)


def geometric_model(pair: HelicalPair, op, *, rpm: float | None = None, order: int = 5,
                    modifications: Modifications | None = None,
                    deviations: Deviations | None = None, conventions=None,
                    stiffness=None, error=None, contact_damping: bool = False,
                    n_roll: int = 128, n_slices: int = 40) -> GeometricGear:
    """The gear-pair model of ``pair`` at ``op`` (an ``OperatingPoint``) built from the loaded
    contact of the thin-slice model (module docstring): a ``GeometricGear`` on
    ``geometric_scaling`` (stiffness level ``mean(k_t)``: ``Wm``, ``Omega`` at ``rpm``, ``b``,
    ``zeta``, ``beta_deg`` from it, ``conventions`` default the seed's) with ``stiffness`` = the
    first ``order`` harmonics (with phases) of ``k_t(s) / mean(k_t)``, ``error`` = those of the
    kinematic TE ``e(s) / bc``, both against the mesh angle ``Omega tau``, ``error_mean`` =
    ``mean(e) / bc`` and ``stiffness_ratio`` = ``Km / Km_ISO``.  Its quasi-static TE ``bc (y1
    - b + e)``, ``y1 = b + Wm / (cos kappa)``, is the thin-slice TE up to the truncation of the
    harmonics.  ``stiffness`` / ``error`` given
    explicitly override the geometric harmonics (not the level or the mean);
    ``op.te_amplitude_um`` is not used.

    Examples
    --------
    >>> from geardyn.gears import HelicalPair, OperatingPoint
    >>> pair = HelicalPair.seed_table2()
    >>> op = OperatingPoint(torque_Nm=150.0, speed_rpm=9000.0, backlash_um=100.0, bc_um=10.0)
    >>> m = geometric_model(pair, op, order=3, n_roll=32, n_slices=10)
    >>> len(m.stiffness), round(m.stiffness_ratio, 3)
    (3, 1.017)
    """
    if rpm is None:
        if np.ndim(op.speed_rpm) != 0:
            raise ValueError("OperatingPoint.speed_rpm is a range: pass rpm=...")
        rpm = op.speed_rpm
    r = loaded_te(pair, op.torque_Nm, modifications, deviations, n_roll=n_roll,
                  n_slices=n_slices)
    sc = geometric_scaling(pair, op, r, conventions)
    base = sc.model(rpm, op.backlash_um, 0.0, op.zeta, backlash_kind=op.backlash_kind)
    if stiffness is None:
        stiffness = r.stiffness_harmonics(order)
    if error is None:
        error = tuple((a / op.bc_um, ph) for a, ph in r.gap_harmonics(order))
    return GeometricGear(zeta=base.zeta, Wm=base.Wm, beta_deg=base.beta_deg, b=base.b,
                         Omega=base.Omega, stiffness=tuple(stiffness), error=tuple(error),
                         contact_damping=contact_damping,
                         error_mean=float(r.gap_um.mean()) / op.bc_um,
                         stiffness_ratio=sc.Km / op.scaling(pair, conventions).Km)

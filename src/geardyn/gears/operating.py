"""Operating point in physical units and the exact conversion to and from ``GearModel``.

The seed's dimensional model (section 1.1) is

    me x'' + Cm cos(beta) x' + Km(t) cos(beta) f(x) = Fm + me e''(t),

with ``x`` the relative displacement along the (transverse) line of action, ``f`` the dead
zone of half width ``B / 2`` and ``e(t)`` the transmission error of amplitude ``E``.  With
``omega_n = sqrt(Km / me)``, ``tau = omega_n t`` and ``y = x / bc`` it becomes the
``GearModel`` with

    zeta = Cm / (2 me omega_n),  Wm = Fm / (me omega_n^2 bc) = Fm / (Km bc),  We = E / bc,
    b = B / (2 bc),  Omega = omega_m / omega_n,  omega_m = 2 pi z1 n1 / 60,  chi (pair).

Conventions the seed leaves open (``Conventions``; defaults are the seed's):

``projection``
    ``"beta"`` (seed): the factor written ``cos(beta)`` uses the reference helix angle;
    ``"base"``: it uses the base helix angle ``beta_b`` (the strict projection of the normal
    mesh force onto the transverse plane).  The model's ``beta_deg`` is the chosen angle.
``stiffness``
    ``"mesh"`` (seed): ``Km = k = c_gamma_alpha b``; ``"projected"``: ``Km = k / cos``, so that
    the stiffness the model actually applies, ``Km cos``, is the ISO mesh stiffness.
``load``
    ``"seed"``: ``Fm = T1 / (rb1 cos)`` as written in section 1.1; ``"transverse"``:
    ``Fm = T1 / rb1``, the value the derivation of section 1.1 gives (the projection by
    ``cos`` is then applied only once, on the left-hand side).
``chi``
    ``"harmonic"`` (relative first harmonic of the contact-line length) or ``"peak"``.
``phi``
    phase of the transmission-error forcing; ``pi``, the foundation's ``seed_study`` preset.

ISO alternatives.  With the defaults the model's static deflection ``x = Fm / (Km cos) = T1 /
(rb1 k cos^2 beta)`` is ``1 / cos^2 beta`` (14.7 % for beta = 21 deg) above ``T1 / (rb1 k)`` and
``cos(beta_b) / cos^2 beta`` (8.0 %) above ISO 6336-1's normal approach ``F_bn / k``, ``F_bn =
T1 / (rb1 cos beta_b)``; ``projection="base", stiffness="projected"`` (with ``load="seed"``)
gives exactly ISO's ``F_bn / k``.  ``Omega = 1`` (``Scaling.rpm_resonance``) is the speed
scale; the linear resonance is at ``Omega = sqrt(cos)`` (``Scaling.rpm_linear_resonance``).
The thin-slice TE (``geardyn.gears.te``) uses ISO's normal force and stiffness, reported along
the transverse line of action.

Backlash.  ``backlash_kind`` says what ``backlash_um`` is: ``"normal"`` (``jn``, normal to the
flanks, the usual measured value; default), ``"transverse"`` (``jbt``, along the transverse line
of action, the model's coordinate) or ``"circumferential"`` (``jt``, arc on the reference
circle).  The model's total backlash is ``B = jbt = jn / cos(beta_b) = jt cos(alpha_t)``,
i.e. ``2 b_h = jn / cos(beta_b)``.  The transmission-error amplitude is along the model's
coordinate (transverse line of action).

Load.  ``Km`` depends on the torque through the ISO 6336-1 low-load correction
(``Conventions.line_load_correction``), so a ``Scaling`` is built per (pair, torque); speed,
backlash, error amplitude and damping are then linear maps, which makes a design map a grid of
``Scaling.model(rpm, backlash_um)`` calls (``Scaling.grid``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..models.gear import GearModel
from . import _validate as V
from .geometry import HelicalPair

__all__ = ["BACKLASH_KINDS", "Conventions", "OperatingPoint", "Scaling", "from_model"]

BACKLASH_KINDS = ("normal", "transverse", "circumferential")
#: plausibility limits used by the unit checks
MAX_LINE_LOAD = 5000.0  # N/mm, far above any tooth strength
MIN_LINE_LOAD = 0.1  # N/mm (a nonzero torque below this is most likely in kN m)
MAX_PITCH_LINE_VELOCITY = 200.0  # m/s
MIN_OMEGA = 0.005  # mesh frequency / natural frequency (quasi-static below)
MAX_OMEGA = 100.0


def _choice(owner, name, value, options):
    if value not in options:
        raise ValueError(f"{owner}.{name} = {value!r} violates the rule {name} in {options}")
    return value


@dataclass(frozen=True)
class Conventions:
    """The modelling choices the seed leaves open (see the module docstring)."""

    projection: str = "beta"
    stiffness: str = "mesh"
    load: str = "seed"
    chi: str = "harmonic"
    phi: float = math.pi
    line_load_correction: bool = True
    min_line_load: float = 1.0
    check_ranges: bool = True

    def __post_init__(self):
        _choice("Conventions", "projection", self.projection, ("beta", "base"))
        _choice("Conventions", "stiffness", self.stiffness, ("mesh", "projected"))
        _choice("Conventions", "load", self.load, ("seed", "transverse"))
        _choice("Conventions", "chi", self.chi, ("harmonic", "peak"))
        object.__setattr__(self, "phi", V.real("Conventions", "phi", self.phi))
        object.__setattr__(self, "min_line_load", V.in_range(
            "Conventions", "min_line_load", self.min_line_load, 0.0, 100.0, "N/mm",
            lo_open=True))

    def projection_deg(self, pair: HelicalPair) -> float:
        """The angle whose cosine the model carries (``GearModel.beta_deg``)."""
        return pair.beta_deg if self.projection == "beta" else pair.beta_b_deg


def _speeds(value) -> tuple[float, ...] | float:
    if np.ndim(value) == 0:
        return V.in_range("OperatingPoint", "speed_rpm", value, 0.0, 1e7, "rpm",
                          lo_open=True)
    arr = np.asarray(value, dtype=float).ravel()
    if arr.size == 0:
        raise ValueError("OperatingPoint.speed_rpm must not be empty")
    return tuple(V.in_range("OperatingPoint", "speed_rpm", v, 0.0, 1e7, "rpm", lo_open=True)
                 for v in arr)


@dataclass(frozen=True)
class OperatingPoint:
    """A working condition of a gear pair, in engineering units.

    Parameters
    ----------
    torque_Nm : input (pinion) torque T1 [N m] (0 and negative values allowed: rattle, reversal).
    speed_rpm : pinion speed n1 [rpm], one value or a sequence (a speed range for sweeps).
    backlash_um : total backlash [um] of kind ``backlash_kind`` (see module docstring).
    te_amplitude_um : amplitude E of the harmonic transmission error [um].
    zeta : damping ratio (a fraction: 0.04 for 4 %).
    bc_um : characteristic length bc [um] of the nondimensionalisation (``y = x / bc``).
    backlash_kind : ``"normal"`` (default), ``"transverse"`` or ``"circumferential"``.
    application_factor : KA, used for the ISO line load ``Ft KA / b``.
    """

    torque_Nm: float
    speed_rpm: float | tuple[float, ...]
    backlash_um: float
    te_amplitude_um: float = 0.0
    zeta: float = 0.04
    bc_um: float = 1.0
    backlash_kind: str = "normal"
    application_factor: float = 1.0

    def __post_init__(self):
        o = "OperatingPoint"
        s = object.__setattr__
        s(self, "torque_Nm", V.real(o, "torque_Nm", self.torque_Nm))
        s(self, "speed_rpm", _speeds(self.speed_rpm))
        bl = V.real(o, "backlash_um", self.backlash_um)
        if bl != 0.0:
            bl = V.in_range(o, "backlash_um", bl, 0.1, 1.0e5, "um",
                            "backlash is in micrometres; below 0.1 um is below any "
                            "manufacturing resolution (metres or millimetres given? "
                            "1e-4 m = 0.1 mm = 100 um)",
                            "backlash is in micrometres (nanometres given?)")
        s(self, "backlash_um", bl)
        te = V.real(o, "te_amplitude_um", self.te_amplitude_um)
        if te != 0.0:
            te = V.in_range(o, "te_amplitude_um", te, 1e-3, 1.0e4, "um",
                            "the transmission-error amplitude is in micrometres (metres "
                            "given? 5e-6 m = 5 um)",
                            "the transmission-error amplitude is in micrometres")
        s(self, "te_amplitude_um", te)
        s(self, "zeta", V.in_range(o, "zeta", self.zeta, 0.0, 1.0, "",
                                   hint_high="zeta is a damping ratio, a fraction (0.04 for "
                                   "4 %)", hi_open=True))
        s(self, "bc_um", V.in_range(o, "bc_um", self.bc_um, 1e-3, 1e4, "um",
                                    "bc is in micrometres (metres given?)",
                                    "bc is in micrometres", lo_open=False))
        _choice(o, "backlash_kind", self.backlash_kind, BACKLASH_KINDS)
        s(self, "application_factor", V.in_range(o, "application_factor",
                                                 self.application_factor, 0.0, 10.0, "",
                                                 lo_open=True))

    @property
    def speeds(self) -> np.ndarray:
        """The speed(s) as an array [rpm]."""
        return np.atleast_1d(np.asarray(self.speed_rpm, dtype=float))

    def replace(self, **changes) -> OperatingPoint:
        import dataclasses

        return dataclasses.replace(self, **changes)

    def scaling(self, pair: HelicalPair, conventions: Conventions | None = None) -> Scaling:
        """The dimensional constants of this pair at this torque (see ``Scaling``)."""
        return Scaling(pair, self.torque_Nm, self.bc_um, conventions or Conventions(),
                       self.application_factor)

    def to_model(self, pair: HelicalPair, conventions: Conventions | None = None, *,
                 rpm: float | None = None, chi: float | None = None) -> GearModel:
        """The ``GearModel`` of this operating point (``rpm`` picks one speed of a range)."""
        if rpm is None:
            if not np.ndim(self.speed_rpm) == 0:
                raise ValueError("OperatingPoint.speed_rpm is a range: pass rpm=... or use "
                                 "to_models()")
            rpm = self.speed_rpm
        return self.scaling(pair, conventions).model(
            rpm, self.backlash_um, self.te_amplitude_um, self.zeta,
            backlash_kind=self.backlash_kind, chi=chi)

    def to_models(self, pair: HelicalPair, conventions: Conventions | None = None, *,
                  chi: float | None = None) -> list[GearModel]:
        """One ``GearModel`` per speed of ``speed_rpm``."""
        sc = self.scaling(pair, conventions)
        return [sc.model(r, self.backlash_um, self.te_amplitude_um, self.zeta,
                         backlash_kind=self.backlash_kind, chi=chi) for r in self.speeds]

    def models_at(self, pair: HelicalPair, points, conventions: Conventions | None = None, *,
                  chi: float | None = None) -> list[GearModel]:
        """``GearModel`` for each ``(rpm, backlash_um)`` of ``points`` (a design map's input)."""
        sc = self.scaling(pair, conventions)
        return [sc.model(r, bl, self.te_amplitude_um, self.zeta,
                         backlash_kind=self.backlash_kind, chi=chi) for r, bl in points]


@dataclass(frozen=True)
class Scaling:
    """Dimensional constants of one pair at one torque, and the linear unit maps.

    Attributes (computed): ``cos`` (projection cosine), ``beta_model_deg``, ``line_load``
    [N/mm], ``load_factor``, ``k`` [N/m] (the mesh stiffness in ISO's normal convention),
    ``Km`` [N/m], ``me`` [kg], ``omega_n`` [rad/s], ``Fm`` [N] (the model's right-hand side
    load), ``F_model`` [N] (the model's static mesh force ``Km f(x)`` at rest, ``Fm / cos``, the
    reference of ``Kv``: with the seed's conventions ``T1 / (rb1 cos^2 beta)``, 14.7 % above
    the transverse force and 8.0 % above the normal force for beta = 21 deg, not a physical
    force), ``F_transverse`` [N] (``F_bt = T1 / rb1``, along the transverse line of action),
    ``F_normal`` [N] (``F_bn = T1 / (rb1 cos(beta_b))``, normal to the flanks), ``Wm``, ``chi``.

    ``model_stiffness_N_per_m`` (optional, > 0) gives the model's ``Km`` directly in place of
    the conventions' map of the ISO 6336-1 mesh stiffness ``k = c_gamma b`` (with its low-load
    correction), e.g. the loaded thin-slice contact's (``geardyn.gears.te.geometric_scaling``);
    ``k`` is then the stiffness that map would turn into it (``Km``, or ``Km cos`` with
    ``stiffness="projected"``).
    """

    pair: HelicalPair
    torque_Nm: float
    bc_um: float
    conventions: Conventions = field(default_factory=Conventions)
    application_factor: float = 1.0
    model_stiffness_N_per_m: float | None = None

    def __post_init__(self):
        if not isinstance(self.pair, HelicalPair):
            raise TypeError(f"Scaling.pair must be a HelicalPair, got {type(self.pair).__name__}")
        if not isinstance(self.conventions, Conventions):
            raise TypeError("Scaling.conventions must be a Conventions")
        c = self.conventions
        p = self.pair
        s = object.__setattr__
        s(self, "torque_Nm", V.real("Scaling", "torque_Nm", self.torque_Nm))
        s(self, "bc_um", V.in_range("Scaling", "bc_um", self.bc_um, 0.0, 1e4, "um",
                                    lo_open=True))
        w = p.line_load(self.torque_Nm, self.application_factor)
        if c.check_ranges and abs(w) > MAX_LINE_LOAD:
            raise ValueError(f"torque_Nm = {self.torque_Nm:g} N m gives a line load "
                             f"{abs(w):.4g} N/mm > {MAX_LINE_LOAD:g} N/mm, beyond any tooth "
                             f"strength: the torque is in N m (N mm given?)")
        if c.check_ranges and 0.0 < abs(w) < MIN_LINE_LOAD:
            raise ValueError(f"torque_Nm = {self.torque_Nm:g} N m gives a line load "
                             f"{abs(w):.4g} N/mm < {MIN_LINE_LOAD:g} N/mm: the torque is in "
                             f"N m (kN m given?); pass Conventions(check_ranges=False) to "
                             f"allow it")
        s(self, "line_load", w)
        g = p.load_factor(w, c.min_line_load) if c.line_load_correction else 1.0
        s(self, "load_factor", g)
        beta_m = c.projection_deg(p)
        s(self, "beta_model_deg", beta_m)
        cs = math.cos(math.radians(beta_m))
        s(self, "cos", cs)
        if self.model_stiffness_N_per_m is None:
            k = p.mesh_stiffness * g
            km = k if c.stiffness == "mesh" else k / cs
        else:
            km = V.in_range("Scaling", "model_stiffness_N_per_m", self.model_stiffness_N_per_m,
                            0.0, 1e12, "N/m", lo_open=True)
            s(self, "model_stiffness_N_per_m", km)
            k = km if c.stiffness == "mesh" else km * cs
        s(self, "k", k)
        s(self, "Km", km)
        s(self, "me", p.equivalent_mass)
        s(self, "omega_n", math.sqrt(km / self.me))
        rb1 = p.db1 / 2000.0
        fm = self.torque_Nm / rb1 / (cs if c.load == "seed" else 1.0)
        s(self, "Fm", fm)
        s(self, "F_model", fm / cs)
        s(self, "F_transverse", self.torque_Nm / rb1)
        s(self, "F_normal", self.torque_Nm / rb1 / math.cos(p.beta_b_rad))
        s(self, "chi", p.fluctuation(c.chi))
        s(self, "bc", self.bc_um * 1e-6)
        s(self, "Wm", fm / (km * self.bc))

    # -- speed ------------------------------------------------------------------------------------
    def mesh_frequency_hz(self, rpm):
        """Mesh frequency ``fm = z1 n1 / 60`` [Hz]."""
        return self.pair.z1 * np.asarray(rpm, dtype=float) / 60.0 + 0.0

    def omega_of_rpm(self, rpm):
        """``Omega = 2 pi fm / omega_n`` (vectorised)."""
        return 2.0 * math.pi * self.mesh_frequency_hz(rpm) / self.omega_n

    def rpm_of_omega(self, omega):
        """Inverse of ``omega_of_rpm`` [rpm]."""
        return np.asarray(omega, dtype=float) * self.omega_n * 60.0 / (
            2.0 * math.pi * self.pair.z1) + 0.0

    @property
    def rpm_resonance(self) -> float:
        """Pinion speed at ``Omega = 1`` [rpm]: mesh frequency = ``omega_n = sqrt(Km / me)``.

        This is the speed scale of the nondimensionalisation, not the resonance: the model's
        contact stiffness is ``Km cos``, so its linear resonance is at ``Omega = sqrt(cos)``
        (``rpm_linear_resonance``, 3.4 % lower for beta = 21 deg).  It depends on the torque
        through ISO's low-load correction of ``Km`` (for Table 2: 12110 rpm only at line loads
        >= 100 N/mm, i.e. torques above 120.5 N m; 9481 rpm at 17 N m)."""
        return float(self.rpm_of_omega(1.0))

    @property
    def omega_linear_resonance(self) -> float:
        """``Omega`` of the primary linear resonance (undamped, mean stiffness, in contact):
        ``sqrt(cos)`` (the contact region's eigenvalues are ``+-i sqrt(cos)``)."""
        return math.sqrt(self.cos)

    @property
    def rpm_linear_resonance(self) -> float:
        """Pinion speed [rpm] of the primary linear mesh resonance, ``Omega = sqrt(cos)``."""
        return float(self.rpm_of_omega(self.omega_linear_resonance))

    def _check_rpm(self, rpm: float, omega: float):
        if not self.conventions.check_ranges:
            return
        v = self.pair.pitch_line_velocity(rpm)
        if v > MAX_PITCH_LINE_VELOCITY:
            raise ValueError(f"speed_rpm = {rpm:g} rpm gives a pitch-line velocity {v:.4g} m/s "
                             f"> {MAX_PITCH_LINE_VELOCITY:g} m/s: the speed is the pinion speed "
                             f"in rpm (mesh frequency or rad/min given?)")
        if omega < MIN_OMEGA:
            raise ValueError(f"speed_rpm = {rpm:g} rpm gives Omega = {omega:.3g} < {MIN_OMEGA:g} "
                             f"(quasi-static; Omega = 1 at {self.rpm_resonance:.5g} rpm): the "
                             f"speed is in rpm (rad/s or rev/s given?); pass "
                             f"Conventions(check_ranges=False) to allow it")
        if omega > MAX_OMEGA:
            raise ValueError(f"speed_rpm = {rpm:g} rpm gives Omega = {omega:.3g} > {MAX_OMEGA:g}")

    # -- lengths ----------------------------------------------------------------------------------
    def transverse_backlash_um(self, backlash_um, kind: str = "normal"):
        """Total backlash along the transverse line of action ``B`` [um] from ``kind``."""
        _choice("Scaling", "backlash_kind", kind, BACKLASH_KINDS)
        bl = np.asarray(backlash_um, dtype=float)
        if kind == "normal":
            return bl / math.cos(self.pair.beta_b_rad) + 0.0
        if kind == "circumferential":
            return bl * math.cos(self.pair.alpha_t_rad) + 0.0
        return bl + 0.0

    def backlash_um_of_transverse(self, transverse_um, kind: str = "normal"):
        """Inverse of ``transverse_backlash_um``."""
        _choice("Scaling", "backlash_kind", kind, BACKLASH_KINDS)
        bt = np.asarray(transverse_um, dtype=float)
        if kind == "normal":
            return bt * math.cos(self.pair.beta_b_rad) + 0.0
        if kind == "circumferential":
            return bt / math.cos(self.pair.alpha_t_rad) + 0.0
        return bt + 0.0

    def b_of_backlash(self, backlash_um, kind: str = "normal"):
        """Dimensionless half backlash ``b = B / (2 bc)``."""
        return self.transverse_backlash_um(backlash_um, kind) / (2.0 * self.bc_um)

    def backlash_of_b(self, b, kind: str = "normal"):
        """Backlash [um] of ``kind`` from the dimensionless half backlash."""
        return self.backlash_um_of_transverse(2.0 * self.bc_um * np.asarray(b, dtype=float),
                                              kind)

    def We_of_te(self, te_um):
        """``We = E / bc``."""
        return np.asarray(te_um, dtype=float) / self.bc_um + 0.0

    def te_of_We(self, we):
        return np.asarray(we, dtype=float) * self.bc_um + 0.0

    def damping(self, zeta: float) -> float:
        """Mesh damping ``Cm = 2 zeta me omega_n`` [N s/m] (seed: ``zeta = Cm / (2 me wn)``)."""
        return 2.0 * zeta * self.me * self.omega_n

    # -- to the model -----------------------------------------------------------------------------
    def model(self, rpm: float, backlash_um: float, te_amplitude_um: float = 0.0,
              zeta: float = 0.04, *, backlash_kind: str = "normal",
              chi: float | None = None) -> GearModel:
        """The ``GearModel`` at pinion speed ``rpm`` with this backlash, error and damping."""
        rpm = V.in_range("Scaling", "rpm", rpm, 0.0, 1e7, "rpm", lo_open=True)
        omega = float(self.omega_of_rpm(rpm))
        self._check_rpm(rpm, omega)
        bt = float(self.transverse_backlash_um(backlash_um, backlash_kind))
        if self.conventions.check_ranges and bt > 1000.0 * self.pair.mn:
            raise ValueError(f"backlash_um = {backlash_um:g} um exceeds one module "
                             f"({1000 * self.pair.mn:g} um): backlash is in micrometres")
        if self.conventions.check_ranges and te_amplitude_um > 500.0 * self.pair.mn:
            raise ValueError(f"te_amplitude_um = {te_amplitude_um:g} um exceeds half a module: "
                             f"the transmission error is in micrometres")
        return GearModel(zeta=zeta, Wm=self.Wm, We=float(self.We_of_te(te_amplitude_um)),
                         chi=self.chi if chi is None else chi, beta_deg=self.beta_model_deg,
                         b=bt / (2.0 * self.bc_um), Omega=omega, phi=self.conventions.phi)

    def grid(self, rpm, backlash_um, te_amplitude_um: float = 0.0, zeta: float = 0.04, *,
             backlash_kind: str = "normal", chi: float | None = None) -> np.ndarray:
        """Object array (len(rpm), len(backlash_um)) of ``GearModel``: a design map's input."""
        rpm = np.atleast_1d(np.asarray(rpm, dtype=float))
        bl = np.atleast_1d(np.asarray(backlash_um, dtype=float))
        out = np.empty((rpm.size, bl.size), dtype=object)
        for i, r in enumerate(rpm):
            for j, v in enumerate(bl):
                out[i, j] = self.model(float(r), float(v), te_amplitude_um, zeta,
                                       backlash_kind=backlash_kind, chi=chi)
        return out

    def dimensionless(self, rpm: float, backlash_um: float, te_amplitude_um: float = 0.0,
                      backlash_kind: str = "normal") -> dict[str, float]:
        """All dimensionless groups and the scales behind them, for reports."""
        return {"b": float(self.b_of_backlash(backlash_um, backlash_kind)), "Wm": self.Wm,
                "We": float(self.We_of_te(te_amplitude_um)), "chi": self.chi,
                "Omega": float(self.omega_of_rpm(rpm)), "beta_deg": self.beta_model_deg,
                "Km": self.Km, "me": self.me, "omega_n": self.omega_n, "Fm": self.Fm,
                "line_load": self.line_load, "load_factor": self.load_factor,
                "mesh_frequency_hz": float(self.mesh_frequency_hz(rpm)),
                "rpm_resonance": self.rpm_resonance,
                "rpm_linear_resonance": self.rpm_linear_resonance}


def torque_of_Wm(pair: HelicalPair, Wm: float, bc_um: float,
                 conventions: Conventions | None = None,
                 application_factor: float = 1.0) -> float:
    """The input torque [N m] whose ``Scaling`` has this ``Wm`` (inverts the ISO low-load
    correction in closed form: ``Wm`` is strictly increasing in the torque)."""
    c = conventions or Conventions()
    k0 = pair.mesh_stiffness
    cs = math.cos(math.radians(c.projection_deg(pair)))
    rb1 = pair.db1 / 2000.0
    c_f = 1.0 / rb1 / (cs if c.load == "seed" else 1.0)  # Fm = c_f T
    if c.stiffness == "projected":
        k0 = k0 / cs
    bc = bc_um * 1e-6
    c_w = 2000.0 * application_factor / (pair.d1 * pair.width)  # w = c_w T
    if Wm == 0.0:
        return 0.0
    sign = math.copysign(1.0, Wm)
    a = abs(Wm) * bc * k0 / c_f  # |T| = a g(|T|)
    if not c.line_load_correction:
        return sign * a
    full = 100.0
    if c_w * a >= full:
        return sign * a
    t_floor = a * (c.min_line_load / full) ** 0.25
    if c_w * t_floor < c.min_line_load:
        return sign * t_floor
    return sign * (a * (c_w / full) ** 0.25) ** (1.0 / 0.75)


def from_model(pair: HelicalPair, model: GearModel, *, bc_um: float,
               conventions: Conventions | None = None, backlash_kind: str = "normal",
               application_factor: float = 1.0) -> OperatingPoint:
    """The ``OperatingPoint`` whose ``to_model(pair, conventions)`` is ``model`` (inverse map).

    ``model.beta_deg`` and ``model.phi`` must be those of the conventions (otherwise the model
    belongs to another pair or convention); ``chi`` is a property of the pair and is not
    checked (a model may override it).
    """
    c = conventions or Conventions()
    beta = c.projection_deg(pair)
    if not math.isclose(model.beta_deg, beta, rel_tol=1e-12, abs_tol=1e-12):
        raise ValueError(f"model.beta_deg = {model.beta_deg!r} is not this pair's projection "
                         f"angle {beta!r} (Conventions.projection = {c.projection!r})")
    if not math.isclose(model.phi, c.phi, rel_tol=1e-12, abs_tol=1e-12):
        raise ValueError(f"model.phi = {model.phi!r} differs from Conventions.phi = {c.phi!r}")
    torque = torque_of_Wm(pair, model.Wm, bc_um, c, application_factor)
    sc = Scaling(pair, torque, bc_um, c, application_factor)
    rpm = float(sc.rpm_of_omega(model.Omega))
    return OperatingPoint(torque_Nm=torque, speed_rpm=rpm,
                          backlash_um=float(sc.backlash_of_b(model.b, backlash_kind)),
                          te_amplitude_um=float(sc.te_of_We(model.We)), zeta=model.zeta,
                          bc_um=bc_um, backlash_kind=backlash_kind,
                          application_factor=application_factor)

"""A real helical gear pair: ISO 21771 geometry, ISO 6336-1 (method B) stiffness, inertias.

Units: lengths of the gear geometry in millimetres, angles in degrees for the fields and in
both degrees (``*_deg``) and radians (``*_rad``) for derived angles, stiffness per unit face
width in N/(mm um) (ISO's unit), the mean mesh stiffness in N/m, inertias in kg m^2, masses in
kg, frequencies in rad/s (``omega_*``) or Hz (``*_hz``).  Subscript 1 is the pinion (driver),
2 the gear.

Geometry (ISO 21771; external pair; basic rack ``ha* = 1``, ``hf* = 1.25`` unless given; no
tip shortening):

* transverse module ``mt = mn / cos(beta)``; transverse pressure angle
  ``alpha_t = atan(tan(alpha_n) / cos(beta))``; base helix angle
  ``beta_b = asin(sin(beta) cos(alpha_n))``;
* reference (pitch) diameters ``d = z mt``; base diameters ``db = d cos(alpha_t)``; tip
  ``da = d + 2 mn (ha* + x)``; root ``df = d - 2 mn (hf* - x)``;
* working transverse pressure angle from
  ``inv(alpha_wt) = inv(alpha_t) + 2 tan(alpha_n) (x1 + x2) / (z1 + z2)``, ``inv a = tan a - a``;
  centre distance ``a = (d1 + d2) cos(alpha_t) / (2 cos(alpha_wt))`` (``(d1 + d2) / 2`` without
  profile shift);
* transverse base pitch ``p_bt = pi mt cos(alpha_t)``;
* length of path of contact
  ``g_alpha = sqrt(ra1^2 - rb1^2) + sqrt(ra2^2 - rb2^2) - a sin(alpha_wt)``;
* contact ratios ``eps_alpha = g_alpha / p_bt``, ``eps_beta = b sin(beta) / (pi mn)``,
  ``eps_gamma = eps_alpha + eps_beta``.

Stiffness (ISO 6336-1, method B):

* virtual numbers of teeth ``zn = z / (cos^2(beta_b) cos(beta))`` (the formula of ISO
  6336-1 method B and ISO 6336-3; the cruder ``z / cos^3(beta)`` is not used);
* flexibility ``q' = C1 + C2/zn1 + C3/zn2 + C4 x1 + C5 x1/zn1 + C6 x2 + C7 x2/zn2 + C8 x1^2
  + C9 x2^2`` (mm um / N), theoretical single stiffness ``c'th = 1 / q'``;
* single stiffness ``c' = c'th CM CR CB ER cos(beta)``, ``CM = 0.8``;
  ``CR = 1`` (solid blank) or ``1 + ln(bs/b) / (5 exp(sR / (5 mn)))`` (web blank, ``bs/b``
  clipped to [0.2, 1.2], ``sR/mn`` to >= 1); ``CB = [1 + 0.5 (1.2 - hfP/mn)][1 - 0.02 (20 deg
  - alpha_n)]``; ``ER = E / 206000 MPa``; for a line load ``w = Ft KA / b < 100 N/mm`` times
  ``(w / 100)^0.25`` (``c_prime_at``);
* mesh stiffness ``c_gamma_alpha = c' (0.75 eps_alpha + 0.25)`` (times 0.9 for
  ``eps_alpha < 1.2``, ISO's reduction of up to 10 %),
  ``c_gamma_beta = 0.85 c_gamma_alpha``; mean mesh stiffness ``k = c_gamma_alpha b``.

The stiffness (``IsoStiffness``, ``geardyn.gears.stiffness``) and the dynamics
(``PairDynamics``, ``geardyn.gears.inertia``) are mixed into ``HelicalPair`` from their own
modules; this module holds the geometry and the validation.

Dynamics: solid-disk inertias ``I = rho pi r^4 b / 2`` on the reference radius (or given
values), equivalent mass ``me = I1 I2 / (I1 rb2^2 + I2 rb1^2)`` (seed, section 1.1), natural
frequency ``omega_n = sqrt(k / me)``.  The mesh-stiffness fluctuation ``chi`` comes from the
contact-line length (``geardyn.gears.fluctuation``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from . import _validate as V
from .inertia import PairDynamics
from .stiffness import E_STEEL, IsoStiffness

__all__ = ["HelicalPair", "involute", "inverse_involute"]

_OWNER = "HelicalPair"


def involute(alpha: float) -> float:
    """``inv(alpha) = tan(alpha) - alpha`` (radians)."""
    return math.tan(alpha) - alpha


def inverse_involute(value: float) -> float:
    """The angle whose involute is ``value`` (Newton from Cheng's start; ``value >= 0``)."""
    if value < 0.0:
        raise ValueError(f"inverse_involute needs a value >= 0, got {value!r}")
    if value == 0.0:
        return 0.0
    a = math.atan(1.440 * value ** (1.0 / 3.0))  # close start for value < ~1
    for _ in range(60):
        t = math.tan(a)
        step = (t - a - value) / (t * t)
        a -= step
        a = min(max(a, 1e-12), math.pi / 2 - 1e-9)
        if abs(step) < 1e-16:
            break
    return a


@dataclass(frozen=True)
class HelicalPair(IsoStiffness, PairDynamics):
    """An external helical (or spur, ``beta_deg = 0``) gear pair.

    Parameters
    ----------
    z1, z2 : numbers of teeth of pinion and gear (whole numbers >= 5).
    mn : normal module [mm].
    alpha_n_deg : normal pressure angle [deg].
    beta_deg : helix angle at the reference circle [deg], ``0 <= beta < 90``.
    width : common face width b [mm].
    x1, x2 : profile shift coefficients.
    E : Young's modulus [MPa] (both gears of the same material).
    nu : Poisson's ratio (kept for reference: method B's constants assume nu = 0.3).
    density : mass density [kg/m^3].
    blank : ``"solid"`` (CR = 1) or ``"web"`` (then ``web_width`` bs and ``rim_thickness`` sR
        [mm] are required).
    ha_star, hf_star : addendum and dedendum of the basic rack in modules (``hfP/mn``).
    inertias : optional ``(I1, I2)`` [kg m^2] replacing the solid-disk estimate.

    Impossible or out-of-scope geometry raises ``ValueError`` naming the value and the rule:
    contact ratios below 1, undercut, pointed teeth, involute interference, no tip clearance.
    """

    z1: int
    z2: int
    mn: float
    alpha_n_deg: float
    beta_deg: float
    width: float
    x1: float = 0.0
    x2: float = 0.0
    E: float = E_STEEL
    nu: float = 0.3
    density: float = 7850.0
    blank: str = "solid"
    web_width: float | None = None
    rim_thickness: float | None = None
    ha_star: float = 1.0
    hf_star: float = 1.25
    inertias: tuple[float, float] | None = None

    # -- construction and validation -----------------------------------------------------------
    def __post_init__(self):
        s = object.__setattr__
        s(self, "z1", V.whole(_OWNER, "z1", self.z1, 5))
        s(self, "z2", V.whole(_OWNER, "z2", self.z2, 5))
        s(self, "mn", V.in_range(_OWNER, "mn", self.mn, 0.05, 100.0, "mm",
                                 "the module is in millimetres (did you pass metres?)",
                                 "the module is in millimetres (did you pass micrometres?)"))
        s(self, "alpha_n_deg", V.in_range(_OWNER, "alpha_n_deg", self.alpha_n_deg, 5.0, 45.0,
                                          "deg", "angles are in degrees",
                                          "angles are in degrees, not radians or gradians"))
        beta = V.real(_OWNER, "beta_deg", self.beta_deg)
        if not 0.0 <= beta < 90.0:
            raise ValueError(f"HelicalPair.beta_deg = {beta!r} violates the rule "
                             f"0 <= beta_deg < 90 (a helix angle >= 90 deg has no teeth across "
                             f"the face; give the left/right hand as a sign elsewhere)")
        s(self, "beta_deg", beta)
        s(self, "width", V.in_range(_OWNER, "width", self.width, 0.1, 5000.0, "mm",
                                    "the face width is in millimetres (did you pass metres?)",
                                    "the face width is in millimetres"))
        for name in ("x1", "x2"):
            s(self, name, V.in_range(_OWNER, name, getattr(self, name), -2.0, 2.0, "",
                                     "profile shift is a coefficient (in modules)",
                                     "profile shift is a coefficient (in modules), not mm"))
        s(self, "E", V.in_range(_OWNER, "E", self.E, 1000.0, 2.0e6, "MPa",
                                "E is in MPa (steel: 206000); did you pass GPa?",
                                "E is in MPa (steel: 206000); did you pass Pa?"))
        s(self, "nu", V.in_range(_OWNER, "nu", self.nu, 0.0, 0.5, "", hi_open=True))
        s(self, "density", V.in_range(_OWNER, "density", self.density, 500.0, 25000.0,
                                      "kg/m^3", "density is in kg/m^3 (steel: 7850); "
                                      "did you pass g/cm^3?", "density is in kg/m^3"))
        if self.blank not in ("solid", "web"):
            raise ValueError(f"HelicalPair.blank = {self.blank!r} violates the rule "
                             f"blank in ('solid', 'web')")
        if self.blank == "web":
            if self.web_width is None or self.rim_thickness is None:
                raise ValueError("HelicalPair.blank = 'web' needs web_width (bs, mm) and "
                                 "rim_thickness (sR, mm)")
            s(self, "web_width", V.in_range(_OWNER, "web_width", self.web_width, 0.0,
                                            self.width, "mm", lo_open=True))
            s(self, "rim_thickness", V.in_range(_OWNER, "rim_thickness", self.rim_thickness,
                                                0.0, 1.0e4, "mm", lo_open=True))
        elif self.web_width is not None or self.rim_thickness is not None:
            raise ValueError("HelicalPair.web_width / rim_thickness are only meaningful with "
                             "blank = 'web'")
        s(self, "ha_star", V.in_range(_OWNER, "ha_star", self.ha_star, 0.5, 1.5))
        s(self, "hf_star", V.in_range(_OWNER, "hf_star", self.hf_star, self.ha_star, 2.0,
                                      lo_open=True))
        if self.inertias is not None:
            try:
                i1, i2 = self.inertias
            except (TypeError, ValueError) as exc:
                raise ValueError(f"HelicalPair.inertias must be a pair (I1, I2) in kg m^2, got "
                                 f"{self.inertias!r}") from exc
            s(self, "inertias", (V.in_range(_OWNER, "inertias[0]", i1, 0.0, 1e6, "kg m^2",
                                            lo_open=True),
                                 V.in_range(_OWNER, "inertias[1]", i2, 0.0, 1e6, "kg m^2",
                                            lo_open=True)))
        self._check_geometry()

    def _check_geometry(self):
        """Rules that make a pair impossible (or outside ISO method B)."""
        for i, (z, x) in enumerate(((self.z1, self.x1), (self.z2, self.x2)), start=1):
            xmin = self.undercut_limit(i)
            if x < xmin - 1e-12:
                raise ValueError(f"HelicalPair.x{i} = {x:g} violates the rule x{i} >= "
                                 f"{xmin:.4f} (no undercut: x >= ha* - z sin^2(alpha_t) / "
                                 f"(2 cos beta) for z{i} = {z}); increase the profile shift or "
                                 f"the number of teeth")
            sat = self.tip_thickness(i)
            if sat <= 0.0:
                raise ValueError(f"HelicalPair: the teeth of gear {i} are pointed (transverse "
                                 f"tip thickness {sat:.4f} mm <= 0); reduce x{i} = {x:g}")
            if self._root_diameter(i) <= 0.0:
                raise ValueError(f"HelicalPair: root diameter of gear {i} is <= 0")
        if self.tip_clearance < 0.0:
            raise ValueError(f"HelicalPair: tip clearance {self.tip_clearance:.4f} mm < 0 "
                             f"(x1 + x2 = {self.x1 + self.x2:g} needs tip shortening, which is "
                             f"not modelled)")
        # involute interference: each tip must end before the mate's tangent point T
        lim = self.a * math.sin(self.alpha_wt_rad)
        for i in (1, 2):
            ra, rb = self._radii(i)
            if math.sqrt(ra * ra - rb * rb) > lim * (1.0 + 1e-12):
                other = 3 - i
                raise ValueError(f"HelicalPair: involute interference: the tip of gear {i} "
                                 f"reaches below the base circle of gear {other} "
                                 f"(sqrt(ra{i}^2 - rb{i}^2) > a sin(alpha_wt))")
        if self.eps_alpha < 1.0:
            raise ValueError(f"HelicalPair: transverse contact ratio eps_alpha = "
                             f"{self.eps_alpha:.4f} violates the rule eps_alpha >= 1 (ISO "
                             f"6336-1 method B stiffness and this model need it)")
        if self.eps_gamma < 1.0:  # pragma: no cover - implied by eps_alpha >= 1
            raise ValueError(f"HelicalPair: total contact ratio {self.eps_gamma:.4f} < 1")

    @classmethod
    def seed_table2(cls, **changes) -> HelicalPair:
        """The pair of the seed's Table 2: 25/46 teeth, mn = 3 mm, alpha_n = 20 deg, beta = 21
        deg, b = 30 mm; steel E = 206000 MPa, nu = 0.3, rho = 7850 kg/m^3, solid blanks."""
        base = dict(z1=25, z2=46, mn=3.0, alpha_n_deg=20.0, beta_deg=21.0, width=30.0,
                    E=206000.0, nu=0.3, density=7850.0, blank="solid")
        base.update(changes)
        return cls(**base)

    def replace(self, **changes) -> HelicalPair:
        """A validated copy with some fields changed."""
        names = {f.name for f in fields(self)}
        unknown = set(changes) - names
        if unknown:
            raise TypeError(f"unknown HelicalPair field(s) {sorted(unknown)}")
        return HelicalPair(**{**{n: getattr(self, n) for n in names}, **changes})

    # -- angles ----------------------------------------------------------------------------------
    @property
    def alpha_n_rad(self) -> float:
        return math.radians(self.alpha_n_deg)

    @property
    def beta_rad(self) -> float:
        return math.radians(self.beta_deg)

    @property
    def mt(self) -> float:
        """Transverse module ``mn / cos(beta)`` [mm] (ISO 21771)."""
        return self.mn / math.cos(self.beta_rad)

    @property
    def alpha_t_rad(self) -> float:
        """Transverse pressure angle ``atan(tan(alpha_n) / cos(beta))`` (ISO 21771)."""
        return math.atan(math.tan(self.alpha_n_rad) / math.cos(self.beta_rad))

    @property
    def alpha_t_deg(self) -> float:
        return math.degrees(self.alpha_t_rad)

    @property
    def beta_b_rad(self) -> float:
        """Base helix angle ``asin(sin(beta) cos(alpha_n))`` (ISO 21771)."""
        return math.asin(math.sin(self.beta_rad) * math.cos(self.alpha_n_rad))

    @property
    def beta_b_deg(self) -> float:
        return math.degrees(self.beta_b_rad)

    @property
    def alpha_wt_rad(self) -> float:
        """Working transverse pressure angle: ``inv(alpha_wt) = inv(alpha_t) + 2 tan(alpha_n)
        (x1 + x2) / (z1 + z2)`` (equals ``alpha_t`` without profile shift)."""
        xs = self.x1 + self.x2
        if xs == 0.0:
            return self.alpha_t_rad
        inv = involute(self.alpha_t_rad) + 2.0 * math.tan(self.alpha_n_rad) * xs / (
            self.z1 + self.z2)
        return inverse_involute(inv)

    @property
    def alpha_wt_deg(self) -> float:
        return math.degrees(self.alpha_wt_rad)

    # -- diameters and distances (mm) ------------------------------------------------------------
    @property
    def d1(self) -> float:
        """Reference (pitch) diameter of the pinion ``z1 mt`` [mm]."""
        return self.z1 * self.mt

    @property
    def d2(self) -> float:
        """Reference (pitch) diameter of the gear ``z2 mt`` [mm]."""
        return self.z2 * self.mt

    @property
    def db1(self) -> float:
        """Base diameter ``d1 cos(alpha_t)`` [mm]."""
        return self.d1 * math.cos(self.alpha_t_rad)

    @property
    def db2(self) -> float:
        """Base diameter ``d2 cos(alpha_t)`` [mm]."""
        return self.d2 * math.cos(self.alpha_t_rad)

    @property
    def da1(self) -> float:
        """Tip diameter ``d1 + 2 mn (ha* + x1)`` [mm] (no tip shortening)."""
        return self.d1 + 2.0 * self.mn * (self.ha_star + self.x1)

    @property
    def da2(self) -> float:
        """Tip diameter ``d2 + 2 mn (ha* + x2)`` [mm] (no tip shortening)."""
        return self.d2 + 2.0 * self.mn * (self.ha_star + self.x2)

    @property
    def df1(self) -> float:
        """Root diameter ``d1 - 2 mn (hf* - x1)`` [mm]."""
        return self._root_diameter(1)

    @property
    def df2(self) -> float:
        """Root diameter ``d2 - 2 mn (hf* - x2)`` [mm]."""
        return self._root_diameter(2)

    def _root_diameter(self, i: int) -> float:
        d, x = (self.d1, self.x1) if i == 1 else (self.d2, self.x2)
        return d - 2.0 * self.mn * (self.hf_star - x)

    def _radii(self, i: int) -> tuple[float, float]:
        """(tip radius, base radius) of gear i [mm]."""
        return (self.da1 / 2, self.db1 / 2) if i == 1 else (self.da2 / 2, self.db2 / 2)

    @property
    def a0(self) -> float:
        """Reference centre distance ``(d1 + d2) / 2`` [mm]."""
        return 0.5 * (self.d1 + self.d2)

    @property
    def a(self) -> float:
        """(Working) centre distance ``a0 cos(alpha_t) / cos(alpha_wt)`` [mm]."""
        if self.x1 + self.x2 == 0.0:
            return self.a0
        return self.a0 * math.cos(self.alpha_t_rad) / math.cos(self.alpha_wt_rad)

    @property
    def tip_clearance(self) -> float:
        """Smallest radial tip clearance ``a - (da_i + df_j) / 2`` [mm]."""
        return min(self.a - 0.5 * (self.da1 + self.df2), self.a - 0.5 * (self.da2 + self.df1))

    def undercut_limit(self, i: int) -> float:
        """Smallest profile shift without undercut, ``ha* - z sin^2(alpha_t) / (2 cos beta)``
        (rack-type cutter whose straight flank ends ``ha* mn`` above the reference line)."""
        z = self.z1 if i == 1 else self.z2
        return self.ha_star - z * math.sin(self.alpha_t_rad) ** 2 / (2.0 * math.cos(self.beta_rad))

    def tip_thickness(self, i: int) -> float:
        """Transverse tooth thickness on the tip circle [mm]:
        ``s_at = da (s_t / d + inv(alpha_t) - inv(alpha_at))``, ``s_t = mt (pi/2 + 2 x tan
        alpha_n)``, ``cos(alpha_at) = db / da``."""
        d, db, da, x = ((self.d1, self.db1, self.da1, self.x1) if i == 1
                        else (self.d2, self.db2, self.da2, self.x2))
        st = self.mt * (0.5 * math.pi + 2.0 * x * math.tan(self.alpha_n_rad))
        alpha_at = math.acos(db / da)
        return da * (st / d + involute(self.alpha_t_rad) - involute(alpha_at))

    @property
    def p_bt(self) -> float:
        """Transverse base pitch ``pi mt cos(alpha_t)`` [mm]."""
        return math.pi * self.mt * math.cos(self.alpha_t_rad)

    @property
    def g_alpha(self) -> float:
        """Length of path of contact
        ``sqrt(ra1^2 - rb1^2) + sqrt(ra2^2 - rb2^2) - a sin(alpha_wt)`` [mm]."""
        ra1, rb1 = self._radii(1)
        ra2, rb2 = self._radii(2)
        return (math.sqrt(ra1 * ra1 - rb1 * rb1) + math.sqrt(ra2 * ra2 - rb2 * rb2)
                - self.a * math.sin(self.alpha_wt_rad))

    # -- contact ratios --------------------------------------------------------------------------
    @property
    def eps_alpha(self) -> float:
        """Transverse contact ratio ``g_alpha / p_bt``."""
        return self.g_alpha / self.p_bt

    @property
    def eps_beta(self) -> float:
        """Overlap ratio ``b sin(beta) / (pi mn)``."""
        return self.width * math.sin(self.beta_rad) / (math.pi * self.mn)

    @property
    def eps_gamma(self) -> float:
        """Total contact ratio ``eps_alpha + eps_beta``."""
        return self.eps_alpha + self.eps_beta

    @property
    def back_flank_offset(self) -> float:
        """Roll offset ``C`` [mm] of the back flank: its contact-line length is ``L(C - s)`` at
        drive roll position ``s``.  ``C = 2 AP + s_wt1 cos(alpha_wt)``: ``AP = sqrt(ra2^2 -
        rb2^2) - rb2 tan(alpha_wt)`` (start of contact to pitch point), ``s_wt1`` the pinion's
        transverse tooth thickness on the working pitch circle (zero backlash: the backlash
        shifts it by ``jbt``, neglected), reduced mod ``p_bt``."""
        ra2, rb2 = self._radii(2)
        aw = self.alpha_wt_rad
        ap = math.sqrt(ra2 * ra2 - rb2 * rb2) - rb2 * math.tan(aw)
        st1 = self.mt * (0.5 * math.pi + 2.0 * self.x1 * math.tan(self.alpha_n_rad))
        dw1 = self.db1 / math.cos(aw)
        sw1 = dw1 * (st1 / self.d1 + involute(self.alpha_t_rad) - involute(aw))
        return math.fmod(2.0 * ap + sw1 * math.cos(aw), self.p_bt)

    @property
    def min_backlash_um(self) -> float:
        """Recommended minimum normal backlash [um], ISO/TR 10064-2:1996:
        ``jbn,min = (2/3) (0.06 + 0.0005 a + 0.03 mn)`` mm (``a`` centre distance, ``mn``
        module, in mm; industrial drives, steel gears and housings, pitch-line velocities below
        15 m/s).  138 um for the Table 2 pair."""
        return 2.0 / 3.0 * (0.06 + 0.0005 * abs(self.a) + 0.03 * self.mn) * 1000.0

    def pitch_line_velocity(self, rpm: float) -> float:
        """Pitch-line velocity ``pi d1 n1 / 60000`` [m/s] at pinion speed ``rpm``."""
        return math.pi * self.d1 * rpm / 60000.0

    def summary(self) -> dict[str, float]:
        """Every derived quantity by name (units as in the property docstrings)."""
        names = ["mt", "alpha_t_deg", "beta_b_deg", "alpha_wt_deg", "d1", "d2", "db1", "db2",
                 "da1", "da2", "df1", "df2", "a", "p_bt", "g_alpha", "eps_alpha", "eps_beta",
                 "eps_gamma", "zn1", "zn2", "q_prime", "c_th", "C_R", "C_B", "E_R", "c_prime",
                 "c_gamma_alpha", "c_gamma_beta", "mesh_stiffness", "mean_contact_line_length",
                 "chi", "inertia1", "inertia2", "equivalent_mass", "omega_n",
                 "scale_frequency_hz", "linear_resonance_hz"]
        out = {n: float(getattr(self, n)) for n in names}
        out["chi_peak"] = self.fluctuation("peak")
        return out

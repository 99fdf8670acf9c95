"""ISO 6336-1 (method B) mesh stiffness of a helical pair and its fluctuation along the path of
contact, mixed into ``geardyn.gears.HelicalPair`` (see ``geardyn.gears.geometry`` for the
equations: virtual numbers of teeth, flexibility ``q'``, single stiffness ``c' = c'th CM CR CB
ER cos(beta)`` with the low-load factor ``(w / 100)^0.25``, mesh stiffness ``c_gamma_alpha =
c' (0.75 eps_alpha + 0.25)``, and the contact-line length ``L(s)`` of
``geardyn.gears.fluctuation`` with its harmonics).

``IsoStiffness`` reads the pair's fields and geometry (``z1``, ``x1``, ``beta_b_rad``,
``eps_alpha``, ``g_alpha``, ``p_bt``, ``back_flank_offset``, ...) from ``HelicalPair``.
"""

from __future__ import annotations

import math

import numpy as np

from . import fluctuation as _fl

__all__ = ["IsoStiffness"]

#: ISO 6336-1 method B flexibility constants C1..C9 (mm um / N)
ISO_Q_CONSTANTS = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188,
                   0.00529, 0.00182)
#: ISO 6336-1 correction factor between theoretical and measured stiffness
C_M = 0.8
#: reference Young's modulus of steel in ISO 6336-1 (MPa)
E_STEEL = 206000.0
#: ISO 6336-1 reduction of c_gamma_alpha for eps_alpha < 1.2 ("up to 10 %"; the full 10 % used)
C_GAMMA_REDUCTION = 0.9
#: line load (N/mm) above which ISO 6336-1 applies no load correction to c'
FULL_STIFFNESS_LINE_LOAD = 100.0


class IsoStiffness:
    """The ISO 6336-1 method B stiffness and the stiffness fluctuation of a ``HelicalPair``."""

    # -- ISO 6336-1 method B stiffness -------------------------------------------------------
    @property
    def zn1(self) -> float:
        """Virtual number of teeth ``z1 / (cos^2(beta_b) cos(beta))``."""
        return self.z1 / (math.cos(self.beta_b_rad) ** 2 * math.cos(self.beta_rad))

    @property
    def zn2(self) -> float:
        """Virtual number of teeth ``z2 / (cos^2(beta_b) cos(beta))``."""
        return self.z2 / (math.cos(self.beta_b_rad) ** 2 * math.cos(self.beta_rad))

    def _check_method_b(self):
        if self.beta_deg > 45.0:
            raise ValueError(f"HelicalPair.beta_deg = {self.beta_deg:g} is outside the rule "
                             f"beta <= 45 deg of ISO 6336-1 method B stiffness")

    @property
    def q_prime(self) -> float:
        """Minimum flexibility of a tooth pair ``q'`` [mm um / N] (ISO 6336-1 method B)."""
        self._check_method_b()
        c1, c2, c3, c4, c5, c6, c7, c8, c9 = ISO_Q_CONSTANTS
        x1, x2, zn1, zn2 = self.x1, self.x2, self.zn1, self.zn2
        return (c1 + c2 / zn1 + c3 / zn2 + c4 * x1 + c5 * x1 / zn1 + c6 * x2 + c7 * x2 / zn2
                + c8 * x1 * x1 + c9 * x2 * x2)

    @property
    def c_th(self) -> float:
        """Theoretical single stiffness ``c'th = 1 / q'`` [N / (mm um)]."""
        return 1.0 / self.q_prime

    @property
    def C_R(self) -> float:
        """Gear blank factor: 1 for solid blanks, ``1 + ln(bs/b) / (5 exp(sR / (5 mn)))`` for
        web blanks (``bs/b`` clipped to [0.2, 1.2], ``sR/mn`` to >= 1)."""
        if self.blank == "solid":
            return 1.0
        ratio = min(max(self.web_width / self.width, 0.2), 1.2)
        sr = max(self.rim_thickness / self.mn, 1.0)
        return 1.0 + math.log(ratio) / (5.0 * math.exp(sr / 5.0))

    @property
    def C_B(self) -> float:
        """Basic rack factor ``[1 + 0.5 (1.2 - hfP/mn)] [1 - 0.02 (20 deg - alpha_n)]``."""
        return (1.0 + 0.5 * (1.2 - self.hf_star)) * (1.0 - 0.02 * (20.0 - self.alpha_n_deg))

    @property
    def E_R(self) -> float:
        """Material factor ``E / 206000 MPa``."""
        return self.E / E_STEEL

    @property
    def c_prime(self) -> float:
        """Single stiffness ``c' = c'th CM CR CB ER cos(beta)`` [N / (mm um)] for line loads
        ``>= 100 N/mm`` (``c_prime_at`` applies the low-load correction)."""
        return self.c_th * C_M * self.C_R * self.C_B * self.E_R * math.cos(self.beta_rad)

    def line_load(self, torque_Nm: float, application_factor: float = 1.0) -> float:
        """Line load ``w = Ft KA / b`` [N/mm], ``Ft = 2000 T1 / d1`` (T1 in N m, d1 in mm)."""
        ft = 2000.0 * torque_Nm / self.d1
        return ft * application_factor / self.width

    @staticmethod
    def load_factor(line_load: float, min_line_load: float = 1.0) -> float:
        """ISO 6336-1 low-load correction ``(w / 100)^0.25`` for ``|w| < 100 N/mm`` (1 above).

        ``|w|`` is floored at ``min_line_load`` (the ISO factor tends to 0 with the load, an
        extrapolation this floor keeps finite for rattle studies near zero torque).
        """
        w = max(abs(line_load), min_line_load)
        if w >= FULL_STIFFNESS_LINE_LOAD:
            return 1.0
        return (w / FULL_STIFFNESS_LINE_LOAD) ** 0.25

    def c_prime_at(self, line_load: float, min_line_load: float = 1.0) -> float:
        """Single stiffness at line load ``w`` [N/mm]: ``c' * load_factor(w)``."""
        return self.c_prime * self.load_factor(line_load, min_line_load)

    @property
    def c_gamma_alpha(self) -> float:
        """Mean mesh stiffness per unit width ``c' (0.75 eps_alpha + 0.25)`` [N / (mm um)];
        for ``eps_alpha < 1.2`` ISO 6336-1 (9.3) allows a reduction of up to 10 %: the full
        reduction, ``0.9 c' (0.75 eps_alpha + 0.25)``, is applied (``C_GAMMA_REDUCTION``)."""
        c = self.c_prime * (0.75 * self.eps_alpha + 0.25)
        return c * C_GAMMA_REDUCTION if self.eps_alpha < 1.2 else c

    @property
    def c_gamma_beta(self) -> float:
        """Mesh stiffness for the face load factor ``0.85 c_gamma_alpha`` [N / (mm um)]."""
        return 0.85 * self.c_gamma_alpha

    @property
    def mesh_stiffness(self) -> float:
        """Mean mesh stiffness ``k = c_gamma_alpha b`` [N/m] (line load >= 100 N/mm)."""
        return self.c_gamma_alpha * self.width * 1e6

    def mesh_stiffness_at(self, line_load: float, min_line_load: float = 1.0) -> float:
        """Mean mesh stiffness [N/m] at line load ``w`` [N/mm] (ISO low-load correction)."""
        return self.mesh_stiffness * self.load_factor(line_load, min_line_load)

    # -- stiffness fluctuation -------------------------------------------------------------------
    def contact_line_length(self, s) -> np.ndarray:
        """Total contact-line length ``L(s)`` [mm] at roll positions ``s`` [mm] along the path
        of contact (exact; period ``p_bt``).  See ``geardyn.gears.fluctuation``."""
        return _fl.contact_line_length(s, self.g_alpha, self.p_bt, self.width, self.beta_b_rad)

    @property
    def mean_contact_line_length(self) -> float:
        """Mean total contact-line length ``b eps_alpha / cos(beta_b)`` [mm]."""
        return self.width * self.eps_alpha / math.cos(self.beta_b_rad)

    def fluctuation(self, method: str = "harmonic") -> float:
        """Mesh-stiffness fluctuation ``chi`` from the contact-line length.

        ``"harmonic"`` (default): relative first harmonic,
        ``2 |sin(pi eps_alpha) sin(pi eps_beta)| / (pi^2 eps_alpha eps_beta)``;
        ``"peak"``: half peak-to-peak over the mean.  Both vanish for integer ``eps_alpha`` or
        ``eps_beta``.
        """
        if method == "harmonic":
            return _fl.fluctuation_harmonic(self.eps_alpha,
                                            self.eps_beta if self.beta_deg > 0 else 0.0)
        if method == "peak":
            return _fl.fluctuation_peak(self.g_alpha, self.p_bt, self.width, self.beta_b_rad)
        raise ValueError(f"fluctuation method must be 'harmonic' or 'peak', got {method!r}")

    @property
    def chi(self) -> float:
        """``fluctuation("harmonic")``."""
        return self.fluctuation("harmonic")

    @property
    def chi_phase(self) -> float:
        """Phase [rad] of the first harmonic of ``L(s)`` (``stiffness_harmonics(1)[0][1]``)."""
        return self.stiffness_harmonics(1)[0][1]

    def stiffness_harmonics(self, order: int, flank: str = "drive"
                            ) -> tuple[tuple[float, float], ...]:
        """``((chi_1, psi_1), ..., (chi_order, psi_order))`` of the contact-line length:
        ``L / L0 = 1 + sum chi_k cos(k theta + psi_k)`` with the mesh angle ``theta = 2 pi s /
        p_bt`` (closed form, ``fluctuation.contact_line_harmonics``).  ``flank="back"``: the
        back flank, ``L(C - s)`` (``back_flank_offset``), same amplitudes, phases ``-theta_k -
        2 pi k C / p_bt``.  These are ``MultiHarmonicGear(stiffness=...)`` for the
        stiffness proportional to ``L`` with mesh angle ``Omega tau``."""
        if flank not in ("drive", "back"):
            raise ValueError(f"flank = {flank!r} violates the rule flank in ('drive', 'back')")
        h = _fl.contact_line_harmonics(self.eps_alpha,
                                       self.eps_beta if self.beta_deg > 0 else 0.0, order)
        if flank == "drive":
            return h
        c = self.back_flank_offset / self.p_bt
        return tuple((a, math.remainder(-t - 2.0 * math.pi * k * c, 2.0 * math.pi) if a else 0.0)
                     for k, (a, t) in enumerate(h, start=1))

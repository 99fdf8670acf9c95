"""Inertias, equivalent mass and natural frequency of a helical pair, mixed into
``geardyn.gears.HelicalPair``: solid-disk inertias ``I = rho pi r^4 b / 2`` on the reference
radius (or given values), equivalent mass ``me = I1 I2 / (I1 rb2^2 + I2 rb1^2)`` (seed, section
1.1), natural frequency ``omega_n = sqrt(k / me)``.
"""

from __future__ import annotations

import math

__all__ = ["PairDynamics"]


class PairDynamics:
    """Inertias, equivalent mass and the frequency scales of a ``HelicalPair``."""

    # -- inertias, equivalent mass, natural frequency ----------------------------------------
    def _disk_inertia(self, d_mm: float) -> float:
        r = d_mm / 2000.0
        return 0.5 * self.density * math.pi * r**4 * (self.width / 1000.0)

    @property
    def inertia1(self) -> float:
        """Pinion inertia [kg m^2]: solid disk ``rho pi r1^4 b / 2`` on the reference radius
        (or ``inertias[0]``)."""
        return self.inertias[0] if self.inertias is not None else self._disk_inertia(self.d1)

    @property
    def inertia2(self) -> float:
        """Gear inertia [kg m^2]: solid disk on the reference radius (or ``inertias[1]``)."""
        return self.inertias[1] if self.inertias is not None else self._disk_inertia(self.d2)

    @property
    def equivalent_mass(self) -> float:
        """``me = I1 I2 / (I1 rb2^2 + I2 rb1^2)`` [kg] (base radii in m; seed, section 1.1)."""
        i1, i2 = self.inertia1, self.inertia2
        rb1, rb2 = self.db1 / 2000.0, self.db2 / 2000.0
        return i1 * i2 / (i1 * rb2 * rb2 + i2 * rb1 * rb1)

    @property
    def omega_n(self) -> float:
        """The seed's ``omega_n = sqrt(k / me)`` [rad/s] at full load (``Km = k``, line loads
        >= 100 N/mm): the time scale of the nondimensionalisation, ``Omega = 1`` where the mesh
        frequency equals it.  Not a resonance: the model's linear mesh resonance is at ``Omega =
        sqrt(cos beta)`` (``linear_resonance_hz``), and ISO 6336-1's resonance speed ``n_E1``
        (``geardyn.gears.iso``) uses another mass model.  The operating point's value, with its
        conventions and low-load correction, is ``Scaling.omega_n``."""
        return math.sqrt(self.mesh_stiffness / self.equivalent_mass)

    @property
    def scale_frequency_hz(self) -> float:
        """``omega_n / (2 pi)`` [Hz]: the mesh frequency at ``Omega = 1`` (full load, seed
        conventions; 5046.0 Hz for Table 2), the speed scale, not a resonance."""
        return self.omega_n / (2.0 * math.pi)

    @property
    def linear_resonance_hz(self) -> float:
        """Mesh frequency [Hz] of the seed model's primary linear resonance at full load (seed
        conventions: contact stiffness ``k cos(beta)``): ``sqrt(cos beta) omega_n / (2 pi)``
        (4875.5 Hz for Table 2; ``Scaling.rpm_linear_resonance`` at an operating point)."""
        return math.sqrt(math.cos(self.beta_rad)) * self.scale_frequency_hz

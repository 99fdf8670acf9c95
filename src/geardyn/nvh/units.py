"""Engineering units of the NVH views: speed, time and frequency of a model with or without a
``geardyn.gears.Scaling``.

With a scaling (one gear pair at one torque) the seed's nondimensionalisation maps

    t = tau / omega_n,      f [Hz] = nu omega_n      (nu: cycles per unit tau),
    rpm = Omega omega_n 60 / (2 pi z1),      f_k = k z1 rpm / 60   (mesh order k),

(``Scaling.omega_of_rpm`` / ``rpm_of_omega``); without one the views stay dimensionless:
speed ``Omega``, time ``tau``, frequency in cycles per unit ``tau`` (order k at
``k Omega / (2 pi)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Units", "as_orders", "as_speeds"]


@dataclass(frozen=True)
class Units:
    """The unit maps of one view: ``omega_n`` [rad/s] and ``rpm_per_Omega`` (``rpm = Omega
    rpm_per_Omega``) of a gear pair at one torque, or None for the dimensionless views.
    ``Units.of(scaling)`` takes them from a ``geardyn.gears.Scaling``; ``Units.from_attrs`` from
    a view's Dataset attrs (``attrs()``)."""

    omega_n: float | None = None
    rpm_per_Omega: float | None = None

    @classmethod
    def of(cls, scaling) -> Units:
        if scaling is None:
            return cls()
        if not all(hasattr(scaling, a) for a in ("omega_n", "rpm_of_omega")):
            raise TypeError(f"scaling must be a geardyn.gears.Scaling (e.g. "
                            f"OperatingPoint.scaling(pair)), got {type(scaling).__name__}")
        return cls(float(scaling.omega_n), float(scaling.rpm_of_omega(1.0)))

    @classmethod
    def from_attrs(cls, attrs) -> Units:
        if int(attrs.get("physical", 0)):
            return cls(float(attrs["omega_n"]), float(attrs["rpm_per_Omega"]))
        return cls()

    def attrs(self) -> dict:
        """The maps as Dataset attrs (``from_attrs`` reads them back)."""
        if not self.physical:
            return {"physical": 0, "speed_name": self.speed_name}
        return {"physical": 1, "speed_name": self.speed_name, "omega_n": self.omega_n,
                "rpm_per_Omega": self.rpm_per_Omega}

    @property
    def physical(self) -> bool:
        return self.omega_n is not None

    # -- speed ----------------------------------------------------------------------------------
    @property
    def speed_name(self) -> str:
        return "rpm" if self.physical else "Omega"

    @property
    def speed_attrs(self) -> dict:
        if self.physical:
            return {"units": "rpm", "long_name": "pinion speed"}
        return {"units": "1", "long_name": "mesh frequency ratio Omega"}

    def speed(self, Omega):
        """The speed axis value of ``Omega``: rpm with a scaling, else ``Omega`` itself."""
        om = np.asarray(Omega, dtype=float)
        return om * self.rpm_per_Omega if self.physical else om + 0.0

    def omega(self, speed):
        """``Omega`` of a speed axis value (inverse of ``speed``)."""
        s = np.asarray(speed, dtype=float)
        return s / self.rpm_per_Omega if self.physical else s + 0.0

    # -- time and frequency ---------------------------------------------------------------------
    @property
    def time_attrs(self) -> dict:
        if self.physical:
            return {"units": "s", "long_name": "time"}
        return {"units": "1", "long_name": "dimensionless time tau"}

    @property
    def time_unit(self) -> str:
        """The time unit as message text: ``"s"`` or ``"(tau)"``."""
        return "s" if self.physical else "(tau)"

    def time(self, tau):
        """Time of ``tau``: seconds (``tau / omega_n``) with a scaling, else ``tau``."""
        t = np.asarray(tau, dtype=float)
        return t / self.omega_n if self.physical else t + 0.0

    def tau(self, time):
        """Inverse of ``time``."""
        t = np.asarray(time, dtype=float)
        return t * self.omega_n if self.physical else t + 0.0

    @property
    def frequency_attrs(self) -> dict:
        if self.physical:
            return {"units": "Hz", "long_name": "frequency"}
        return {"units": "1/tau", "long_name": "frequency (cycles per unit tau)"}

    def frequency(self, nu):
        """Frequency of ``nu`` cycles per unit tau: Hz (``nu omega_n``) or ``nu`` itself."""
        f = np.asarray(nu, dtype=float)
        return f * self.omega_n if self.physical else f + 0.0

    def mesh_frequency(self, Omega):
        """The mesh frequency (order 1) at ``Omega``: ``Omega / (2 pi)`` per tau; in Hz,
        ``z1 rpm / 60`` with a scaling."""
        return self.frequency(np.asarray(Omega, dtype=float) / (2.0 * math.pi))


def as_speeds(values, units: Units, name: str | None = None) -> np.ndarray:
    """Speeds (rpm with a scaling, else Omega) as a 1-D float array, each finite and > 0."""
    name = name or units.speed_name
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be one value or a 1-D sequence, got shape {arr.shape}")
    for v in arr:
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"{name} = {float(v)!r} violates the rule {name} > 0 (finite)")
    return arr


def as_orders(orders, name: str = "orders") -> np.ndarray:
    """Mesh orders (multiples of the mesh frequency; 0.5 is a subharmonic), each finite > 0."""
    arr = np.atleast_1d(np.asarray(orders, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be one value or a 1-D sequence, got shape {arr.shape}")
    for v in arr:
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"order {float(v)!r} violates the rule order > 0 (a mesh order k "
                             "is the frequency k z1 rpm / 60)")
    return arr

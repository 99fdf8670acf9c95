import math

import numpy as np
import pytest

from geardyn import GearModel


@pytest.fixture(scope="session")
def interval_a():
    """The seed's interval A point (b = 0.6, Omega = 0.61, phi = pi preset)."""
    return GearModel.seed_study(Omega=0.61)


def linear_contact_orbit(model: GearModel):
    """Closed-form periodic orbit of the chi = 0 system in permanent contact.

    y = b + Wm / cb + Re[We Omega^2 exp(i(Omega tau + phi)) / (cb - Omega^2 + 2 i zeta cb Omega)]
    """
    cb = model.cos_beta
    om = model.Omega
    amp = model.We * om**2 / (cb - om**2 + 2j * model.zeta * cb * om)
    z0 = amp * np.exp(1j * model.phi)
    y1 = model.b + model.Wm / cb + z0.real
    y2 = (1j * om * z0).real
    return np.array([y1, y2]), abs(amp)


def linear_contact_multipliers(model: GearModel):
    from scipy.linalg import expm

    cb = model.cos_beta
    a = np.array([[0.0, 1.0], [-cb, -2 * model.zeta * cb]])
    return np.linalg.eigvals(expm(a * model.period))


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


__all__ = ["linear_contact_orbit", "linear_contact_multipliers", "math"]

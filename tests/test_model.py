import math

import numpy as np
import pytest

from geardyn import GearModel
from geardyn.models.gear import PARAMETERS


def test_defaults_are_table_1():
    m = GearModel()
    assert (m.zeta, m.Wm, m.We, m.chi, m.beta_deg, m.b, m.Omega, m.phi) == (
        0.04, 0.15, 0.15, 0.1, 21.0, 0.6, 1.2, 0.0)
    assert GearModel.seed_study().phi == pytest.approx(math.pi)
    assert GearModel.seed_study(b=0.2).b == 0.2


def test_replace_validates_and_is_frozen():
    m = GearModel()
    m2 = m.replace(Omega=0.5)
    assert m2.Omega == 0.5 and m.Omega == 1.2
    with pytest.raises(ValueError, match="Omega"):
        m.replace(Omega=-1.0)
    with pytest.raises(TypeError, match="unknown"):
        m.replace(omega=1.0)
    with pytest.raises(AttributeError):
        m.b = 0.3  # frozen


@pytest.mark.parametrize("field,value,rule", [
    ("zeta", -0.1, "zeta >= 0"),
    ("chi", 1.0, "0 <= chi < 1"),
    ("chi", -0.1, "0 <= chi < 1"),
    ("beta_deg", 90.0, "beta_deg < 90"),
    ("beta_deg", -1.0, "0 <= beta_deg"),
    ("b", -0.01, "b >= 0"),
    ("Omega", 0.0, "Omega > 0"),
])
def test_out_of_range_fields_name_field_value_rule(field, value, rule):
    with pytest.raises(ValueError) as exc:
        GearModel(**{field: value})
    msg = str(exc.value)
    assert field in msg and repr(float(value)) in msg and rule in msg


@pytest.mark.parametrize("field", PARAMETERS)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_fields_rejected(field, value):
    with pytest.raises(ValueError, match=f"{field} must be finite"):
        GearModel(**{field: value})


@pytest.mark.parametrize("value", ["0.3", None, True, [0.3], 1 + 2j])
def test_non_numbers_rejected(value):
    with pytest.raises(TypeError, match="b must be a real number"):
        GearModel(b=value)


def test_numpy_scalars_accepted_and_hashable():
    m = GearModel(b=np.float32(0.25), Omega=np.int64(1))
    assert isinstance(m.b, float) and m.Omega == 1.0
    assert hash(m) == hash(GearModel(b=0.25, Omega=1.0))


def test_derived_quantities():
    m = GearModel(beta_deg=21.0, zeta=0.04, Omega=1.2)
    cb = math.cos(math.radians(21.0))
    assert m.cos_beta == pytest.approx(cb)
    assert m.period == pytest.approx(2 * math.pi / 1.2)
    assert m.liouville_det(3) == pytest.approx(math.exp(-2 * 0.04 * cb * 3 * m.period))
    np.testing.assert_allclose(m.force([1.0, 0.0, -1.0, 0.6]), [0.4, 0.0, -0.4, 0.0])

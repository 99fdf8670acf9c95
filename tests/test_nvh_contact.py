"""Contact loss against speed (geardyn.nvh.contact_loss) against an independent count on the
dense exact samples of geardyn.simulate: period-1 and period-2 rattling of the Table 2 pair and
a double-sided (back-flank) period-1 orbit."""

from __future__ import annotations

import numpy as np
import pytest

import geardyn
from geardyn import nvh
from geardyn.gears import HelicalPair, OperatingPoint

DENSE = 2048  # samples per period of the independent count


@pytest.fixture(scope="module")
def table2():
    pair = HelicalPair.seed_table2()
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=8.0,
                        te_amplitude_um=1.5, zeta=0.04, bc_um=10.0)
    return op.scaling(pair), op.to_model(pair)


def _count(model, y0, periods, transient):
    """Fractions and impact counts from the dense samples alone (no event log)."""
    tr = geardyn.simulate(model, y0, periods, samples_per_period=DENSE, transient=transient)
    y1 = tr.y[:-1, 0]
    b = model.b
    up = np.count_nonzero((tr.y[:-1, 0] <= b) & (tr.y[1:, 0] > b))
    down_back = np.count_nonzero((tr.y[:-1, 0] >= -b) & (tr.y[1:, 0] < -b))
    return (np.mean(np.abs(y1) <= b), np.mean(y1 < -b), up / periods, down_back / periods,
            geardyn.diagram.classify.detect_period(tr.poincare, 8, 1e-7))


@pytest.mark.parametrize("rpm, y0, period", [(9000.0, None, 1), (12000.0, None, 2),
                                            (6000.0, (1.0, 0.0), 1)])
def test_fractions_match_a_count_on_the_dense_samples(table2, rpm, y0, period):
    sc, model = table2
    periods, transient = 8, 300
    ds = nvh.contact_loss(model, rpm=[rpm], scaling=sc, periods=periods, transient=transient,
                          y0=y0)
    m = model.replace(Omega=float(sc.omega_of_rpm(rpm)))
    start = m.static_equilibrium if y0 is None else y0
    sep, back, imp, back_imp, per = _count(m, start, periods, transient)
    assert per == period == int(ds["period"].values[0])
    # a sample count resolves a fraction to about (crossings per period) / DENSE
    tol = 4.0 / DENSE
    assert ds["separation_fraction"].values[0] == pytest.approx(sep, abs=tol)
    assert ds["back_contact_fraction"].values[0] == pytest.approx(back, abs=tol)
    assert ds["impacts_per_period"].values[0] == imp
    assert ds["back_impacts_per_period"].values[0] == back_imp
    total = sum(float(ds[k].values[0]) for k in ("separation_fraction", "back_contact_fraction",
                                                  "contact_fraction"))
    assert total == pytest.approx(1.0, abs=1e-12)
    assert sep > 0.1  # every case rattles
    if period == 2:
        assert imp == 0.5  # one impact every two mesh periods
    if y0 is not None:
        assert back > 0.1 and back_imp == 1.0


def test_sweep_dataset_in_engineering_units(table2):
    sc, model = table2
    rpm = [4000.0, 9000.0, 12000.0]
    ds = nvh.contact_loss(model, rpm=rpm, scaling=sc, periods=8, transient=300)
    np.testing.assert_allclose(ds["rpm"].values, rpm)
    np.testing.assert_allclose(ds["mesh_frequency"].values, 25 * np.asarray(rpm) / 60.0)
    assert ds["separation_fraction"].values[0] == 0.0  # permanent contact at 4000 rpm
    assert ds["separation_fraction"].attrs["units"] == "1"
    assert "contact-loss" in ds["separation_fraction"].attrs["long_name"]
    assert list(ds["period"].values) == [1, 1, 2]


def test_a_model_on_the_generic_flow_gives_the_same_fractions(table2):
    """The seed's model as a MultiHarmonicGear runs on the generic flow (its own event rows):
    the same fractions as the GearModel's fast path."""
    sc, model = table2
    m = model.replace(Omega=float(sc.omega_of_rpm(9000.0)))
    mh = geardyn.models.MultiHarmonicGear(zeta=m.zeta, Wm=m.Wm, beta_deg=m.beta_deg, b=m.b,
                                          Omega=m.Omega, stiffness=((m.chi, 0.0),),
                                          error=((m.We, m.phi),))
    a = nvh.contact_loss(m, Omega=[m.Omega], periods=4, transient=200)
    g = nvh.contact_loss(mh, Omega=[m.Omega], periods=4, transient=200)
    for k in ("separation_fraction", "back_contact_fraction", "impacts_per_period"):
        assert g[k].values[0] == pytest.approx(a[k].values[0], abs=1e-9)

"""OperatingPoint <-> GearModel: exact round trips, conventions, unit-mistake hints."""

import math

import numpy as np
import pytest

from geardyn import GearModel
from geardyn.gears import Conventions, HelicalPair, OperatingPoint, Scaling, from_model

PAIR = HelicalPair.seed_table2()
OP = OperatingPoint(torque_Nm=28.0, speed_rpm=9000.0, backlash_um=12.0, te_amplitude_um=1.5,
                    zeta=0.04, bc_um=10.0)
ALL_CONVENTIONS = [Conventions(projection=p, stiffness=s, load=ld, chi=c)
                   for p in ("beta", "base") for s in ("mesh", "projected")
                   for ld in ("seed", "transverse") for c in ("harmonic", "peak")]


def test_seed_conventions_by_hand():
    """Default conventions, worked out from the formulas of the seed's section 1."""
    m = OP.to_model(PAIR)
    cb = math.cos(math.radians(21.0))
    rb1 = PAIR.db1 / 2000.0
    w = 2000 * 28.0 / PAIR.d1 / 30.0  # line load N/mm, < 100: ISO low-load correction
    km = PAIR.mesh_stiffness * (w / 100.0) ** 0.25
    me = PAIR.equivalent_mass
    wn = math.sqrt(km / me)
    fm = 28.0 / (rb1 * cb)
    assert m.beta_deg == 21.0
    assert m.phi == math.pi
    assert m.chi == PAIR.chi
    assert m.zeta == 0.04
    assert m.Wm == pytest.approx(fm / (me * wn**2 * 10e-6), rel=1e-13)
    assert m.We == pytest.approx(0.15, rel=1e-14)
    assert m.b == pytest.approx(12.0 / math.cos(PAIR.beta_b_rad) / 20.0, rel=1e-14)
    assert m.Omega == pytest.approx(2 * math.pi * 25 * 9000 / 60 / wn, rel=1e-13)
    sc = OP.scaling(PAIR)
    assert sc.damping(0.04) == pytest.approx(2 * 0.04 * math.sqrt(km * me), rel=1e-13)
    assert float(sc.mesh_frequency_hz(9000.0)) == 3750.0
    assert sc.rpm_resonance == pytest.approx(wn * 60 / (2 * math.pi * 25), rel=1e-13)
    d = sc.dimensionless(9000.0, 12.0, 1.5)
    assert d["Omega"] == m.Omega and d["b"] == m.b and d["Wm"] == m.Wm


def test_conventions_change_what_they_say():
    base = OP.scaling(PAIR)
    proj = OP.scaling(PAIR, Conventions(projection="base"))
    assert proj.beta_model_deg == pytest.approx(PAIR.beta_b_deg)
    assert OP.to_model(PAIR, Conventions(projection="base")).beta_deg == pytest.approx(19.6793376,
                                                                                       abs=1e-7)
    stiff = OP.scaling(PAIR, Conventions(stiffness="projected"))
    assert stiff.Km * stiff.cos == pytest.approx(base.Km, rel=1e-14)
    assert stiff.omega_n == pytest.approx(base.omega_n / math.sqrt(base.cos), rel=1e-14)
    load = OP.scaling(PAIR, Conventions(load="transverse"))
    assert load.Fm == pytest.approx(28.0 / (PAIR.db1 / 2000), rel=1e-14)
    assert load.Wm == pytest.approx(base.Wm * base.cos, rel=1e-14)
    nocorr = OP.scaling(PAIR, Conventions(line_load_correction=False))
    assert nocorr.Km == PAIR.mesh_stiffness and nocorr.load_factor == 1.0
    assert OP.scaling(PAIR, Conventions(chi="peak")).chi == PAIR.fluctuation("peak")
    assert OP.to_model(PAIR, chi=0.1).chi == 0.1
    assert OP.to_model(PAIR, Conventions(phi=0.0)).phi == 0.0


@pytest.mark.parametrize("conv", ALL_CONVENTIONS)
@pytest.mark.parametrize("torque", [0.5, 28.0, 250.0, -40.0])
@pytest.mark.parametrize("kind", ["normal", "transverse", "circumferential"])
def test_round_trip_physical_dimensionless_physical(conv, torque, kind):
    op = OperatingPoint(torque_Nm=torque, speed_rpm=7321.5, backlash_um=37.0,
                        te_amplitude_um=2.5, zeta=0.07, bc_um=4.0, backlash_kind=kind)
    model = op.to_model(PAIR, conv)
    back = from_model(PAIR, model, bc_um=4.0, conventions=conv, backlash_kind=kind)
    for name in ("torque_Nm", "speed_rpm", "backlash_um", "te_amplitude_um", "zeta", "bc_um"):
        assert getattr(back, name) == pytest.approx(getattr(op, name), rel=1e-13, abs=1e-15), name
    assert back.backlash_kind == kind
    again = back.to_model(PAIR, conv)
    for name in ("zeta", "Wm", "We", "chi", "beta_deg", "b", "Omega", "phi"):
        assert getattr(again, name) == pytest.approx(getattr(model, name), rel=1e-13), name


@pytest.mark.parametrize("Wm", [5e-3, 0.05, 0.15, 0.9, 30.0])
def test_round_trip_dimensionless_physical_dimensionless(Wm):
    """Table 1 groups -> a physical operating point -> the same groups (all load branches)."""
    model = GearModel.seed_study(Wm=Wm, b=0.4, Omega=0.9, chi=PAIR.chi)
    op = from_model(PAIR, model, bc_um=10.0)
    again = op.to_model(PAIR)
    for name in ("zeta", "Wm", "We", "chi", "beta_deg", "b", "Omega", "phi"):
        assert getattr(again, name) == pytest.approx(getattr(model, name), rel=1e-13), name


def test_vector_maps_invert():
    sc = OP.scaling(PAIR)
    rpm = np.linspace(1000.0, 20000.0, 7)
    assert np.allclose(sc.rpm_of_omega(sc.omega_of_rpm(rpm)), rpm, rtol=1e-15, atol=0)
    for kind in ("normal", "transverse", "circumferential"):
        bl = np.array([0.0, 5.0, 60.0])
        assert np.allclose(sc.backlash_of_b(sc.b_of_backlash(bl, kind), kind), bl, rtol=1e-15)
    # 2 b_h = jn / cos(beta_b) and jbt = jt cos(alpha_t)
    assert float(sc.b_of_backlash(10.0, "normal")) * 2 * 10.0 == pytest.approx(
        10.0 / math.cos(PAIR.beta_b_rad))
    assert float(sc.transverse_backlash_um(10.0, "circumferential")) == pytest.approx(
        10.0 * math.cos(PAIR.alpha_t_rad))
    assert float(sc.te_of_We(sc.We_of_te(3.0))) == pytest.approx(3.0)


def test_design_map_api():
    """A design map is just (rpm, backlash) -> GearModels -> a 2-D sweep."""
    op = OP.replace(speed_rpm=(3000.0, 6000.0, 9000.0))
    grid = op.scaling(PAIR).grid([3000.0, 6000.0], [10.0, 20.0, 40.0], 1.5, 0.04)
    assert grid.shape == (2, 3)
    assert all(isinstance(m, GearModel) for m in grid.ravel())
    assert grid[1, 0].Omega == pytest.approx(2 * grid[0, 0].Omega)
    assert grid[0, 2].b == pytest.approx(4 * grid[0, 0].b)
    assert len({m.Wm for m in grid.ravel()}) == 1
    pts = op.models_at(PAIR, [(3000.0, 10.0), (6000.0, 40.0)])
    assert pts[0] == grid[0, 0] and pts[1] == grid[1, 2]
    models = op.to_models(PAIR)
    assert [m.Omega for m in models] == pytest.approx(
        list(op.scaling(PAIR).omega_of_rpm(op.speeds)))
    with pytest.raises(ValueError, match="is a range"):
        op.to_model(PAIR)
    assert op.to_model(PAIR, rpm=6000.0) == models[1]


@pytest.mark.parametrize("kwargs, match", [
    (dict(backlash_um=12e-6), r"backlash is in micrometres.*1e-4 m = 0\.1 mm = 100 um"),
    (dict(backlash_um=2e6), r"nanometres"),
    (dict(backlash_um=-3.0), r"admissible range"),
    (dict(te_amplitude_um=1.5e-6), r"metres given\? 5e-6 m = 5 um"),
    (dict(zeta=4.0), r"damping ratio, a fraction \(0\.04 for 4 %\)"),
    (dict(bc_um=1e-5), r"bc is in micrometres \(metres given\?\)"),
    (dict(speed_rpm=-100.0), r"speed_rpm"),
    (dict(speed_rpm=(1000.0, 0.0)), r"speed_rpm"),
    (dict(backlash_kind="radial"), r"backlash_kind in \('normal', 'transverse'"),
    (dict(torque_Nm=float("nan")), r"finite"),
])
def test_operating_point_unit_hints(kwargs, match):
    base = dict(torque_Nm=28.0, speed_rpm=9000.0, backlash_um=12.0)
    with pytest.raises(ValueError, match=match):
        OperatingPoint(**{**base, **kwargs})


@pytest.mark.parametrize("kwargs, match", [
    (dict(torque_Nm=28000.0), r"N m \(N mm given\?\)"),
    (dict(torque_Nm=0.028), r"N m \(kN m given\?\)"),
    (dict(speed_rpm=5.0), r"rad/s or rev/s given\?"),
    (dict(speed_rpm=60000.0), r"pitch-line velocity .* > 200 m/s"),
    (dict(backlash_um=5000.0), r"exceeds one module"),
])
def test_unit_mistakes_against_the_pair(kwargs, match):
    op = OP.replace(**kwargs)
    with pytest.raises(ValueError, match=match):
        op.to_model(PAIR)
    # and the checks can be switched off deliberately
    op.to_model(PAIR, Conventions(check_ranges=False))


def test_inverse_refuses_foreign_models_and_bad_conventions():
    with pytest.raises(ValueError, match="projection angle"):
        from_model(PAIR, GearModel.seed_study(beta_deg=15.0), bc_um=1.0)
    with pytest.raises(ValueError, match="Conventions.phi"):
        from_model(PAIR, GearModel(), bc_um=1.0)
    with pytest.raises(ValueError, match=r"projection in \('beta', 'base'\)"):
        Conventions(projection="normal")
    with pytest.raises(ValueError, match="load in"):
        Conventions(load="normal")
    with pytest.raises(TypeError):
        Scaling("pair", 1.0, 1.0)

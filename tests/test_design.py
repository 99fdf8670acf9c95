"""Design maps: classification confirmed by shooting, physical/dimensionless coordinates,
danger zones, continuation curves against the seed study, basin robustness, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

import geardyn
from geardyn.gears import HelicalPair, OperatingPoint, torque_of_Wm
from geardyn.gears import design as D

PAIR = HelicalPair.seed_table2()
OP = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=8.0, te_amplitude_um=1.5,
                    zeta=0.04, bc_um=10.0)
FAST = {"transient": 200, "record": 32, "lle_periods": 100, "max_period": 16}


@pytest.fixture(scope="module")
def small_map():
    return D.design_map(PAIR, OP, rpm=np.linspace(3000, 16000, 14), backlash_um=[4.0, 12.0],
                        scheduler="serial", **FAST)


def test_map_layout_and_coordinates(small_map):
    dm = small_map
    assert dict(dm.sizes) == {"b": 2, "Omega": 14, "run": 11}
    sc = OP.scaling(PAIR)
    np.testing.assert_allclose(dm["Omega"].values, sc.omega_of_rpm(dm["rpm"].values),
                               rtol=1e-14)
    np.testing.assert_allclose(dm["b"].values, sc.b_of_backlash(dm["backlash_um"].values),
                               rtol=1e-14)
    np.testing.assert_allclose(dm["mesh_frequency_hz"].values, 25 * dm["rpm"].values / 60)
    assert list(dm["kind"].values) == ["grid"] * 9 + ["up", "down"]
    assert dm.attrs["Wm"] == pytest.approx(sc.Wm) and dm.attrs["torque_Nm"] == 17.0
    # DTE extrema without the backlash offset: bc (y1 - b), b per row (issue 22)
    np.testing.assert_allclose(dm["dte_max_um"].values,
                               (dm["y1_max"] - dm["b"]).values * OP.bc_um, rtol=1e-14)
    np.testing.assert_allclose(dm["dte_min_um"].values,
                               (dm["y1_min"] - dm["b"]).values * OP.bc_um, rtol=1e-14)
    # the point reductions agree with the runs
    for j in range(2):
        for i in range(14):
            pt = dm.isel(b=j, Omega=i)
            att = pt["attractor"].values
            assert int(pt["n_attractors"]) == np.unique(att[att >= 0]).size
            assert bool(pt["chaos"]) == bool(np.any(pt["motion_name"].values == "chaotic"))
            assert bool(pt["double_sided"]) == bool(np.any((pt["q"].values > 0)
                                                           & (att >= 0)))
            assert int(pt["worst_response"]) == int(pt["response_run"].max())
            assert float(pt["max_lle"]) == pytest.approx(float(np.nanmax(pt["lle"].values)))
    # same dimensionless map when the axes are given as Omega and b
    dm2 = D.design_map(PAIR, OP, omega=dm["Omega"].values[:4], b=dm["b"].values[:1],
                       scheduler="serial", **FAST)
    np.testing.assert_allclose(dm2["rpm"].values, dm["rpm"].values[:4], rtol=1e-12)
    np.testing.assert_array_equal(dm2["label"].values, dm["label"].values[:1, :4])


def test_classification_confirmed_by_shooting(small_map):
    dm = small_map
    checked = 0
    for j in range(dm.sizes["b"]):
        base = OP.scaling(PAIR).model(float(dm["rpm"][0]), float(dm["backlash_um"][j]),
                                      OP.te_amplitude_um, OP.zeta)
        for i in range(0, dm.sizes["Omega"], 2):
            pt = dm.isel(b=j, Omega=i)
            r = int(pt["dominant_run"])
            n = int(pt["period"].values[r])
            if n == 0 or pt["kind"].values[r] != "grid":
                continue
            m = base.replace(Omega=float(pt["Omega"]))
            y0 = [float(pt["y1_start"].values[r]), float(pt["y2_start"].values[r])]
            y_end = geardyn.strobe(m, y0, FAST["transient"] + FAST["record"]).y
            orbit = geardyn.shoot(m, np.ravel(y_end), period=n)
            assert orbit.converged and orbit.stable
            assert orbit.label == str(pt["dominant_label"].values)
            code = D.response_class(n, orbit.p, orbit.q, 0)
            assert int(code) == int(pt["response"])
            checked += 1
    assert checked >= 6


def test_chi0_heavy_load_is_period1_without_impacts():
    op = OP.replace(torque_Nm=300.0, te_amplitude_um=0.5)
    dm = D.design_map(PAIR, op, rpm=np.linspace(3000, 16000, 6), backlash_um=[8.0], chi=0.0,
                      scheduler="serial", ics=2, **FAST)
    assert set(dm["dominant_label"].values.ravel()) == {"1-0-0"}
    assert np.all(dm["response_name"].values == "no impact")
    assert np.all(dm["n_attractors"].values == 1)
    assert np.all(dm["max_lle"].values < 0)
    assert D.danger_zones(dm) == []
    # shooting: a stable non-impacting period-1 orbit at every speed
    for om in dm["Omega"].values:
        m = op.scaling(PAIR).model(5000.0, 8.0, 0.5, 0.04, chi=0.0).replace(Omega=float(om))
        orbit = geardyn.shoot(m, [m.b + m.Wm / m.cos_beta, 0.0])
        assert orbit.stable and orbit.label == "1-0-0" and orbit.y1_min > m.b


def _flag_ds(rpm, **flags):
    n = len(rpm)
    data = {k: (("b", "Omega"), np.zeros((1, n), dtype=bool)) for k in
            ("chaos", "coexistence", "double_sided", "divergent")}
    for k, idx in flags.items():
        data[k][1][0, idx] = True
    return xr.Dataset(data, coords={"b": [0.4], "Omega": np.asarray(rpm) / 10000.0,
                                    "rpm": ("Omega", np.asarray(rpm, float)),
                                    "backlash_um": ("b", [8.0])})


def test_danger_zones_merge_reasons_and_bands():
    rpm = np.arange(1000.0, 2100.0, 100.0)  # 11 speeds
    ds = _flag_ds(rpm, chaos=[3, 4], coexistence=[2, 3], double_sided=[8], divergent=[10])
    zones = D.danger_zones(ds)
    assert [(z.rpm_lo, z.rpm_hi) for z in zones] == [(1200, 1400), (1800, 1800), (2000, 2000)]
    z = zones[0]
    assert (z.band_lo, z.band_hi) == (1150, 1450)
    assert z.reasons == ("chaos", "coexistence")
    assert z.parts == {"chaos": [(1300.0, 1400.0)], "coexistence": [(1200.0, 1300.0)]}
    assert z.n_points == 3
    assert zones[1].reasons == ("double-sided",) and zones[2].band_hi == 2000  # axis end
    merged = D.danger_zones(ds, merge_rpm=250)
    assert [(z.rpm_lo, z.rpm_hi) for z in merged] == [(1200, 1400), (1800, 2000)]
    only = D.danger_zones(ds, reasons=("chaos",))
    assert [(z.rpm_lo, z.rpm_hi) for z in only] == [(1300, 1400)]
    assert D.danger_zones(_flag_ds(rpm)) == []
    text = D.format_danger_zones(zones)
    assert "1200 -     1400 rpm" in text and "chaos, coexistence" in text
    with pytest.raises(ValueError, match="unknown danger reason"):
        D.danger_zones(ds, reasons=("noise",))


def test_danger_zones_of_a_computed_line(small_map):
    zones = D.danger_zones(small_map, backlash_um=12.0)
    row = small_map.sel(b=small_map["b"].values[1])
    flagged = (row["chaos"] | row["coexistence"] | row["double_sided"] | row["divergent"])
    rpm = row["rpm"].values
    covered = np.zeros(rpm.size, bool)
    for z in zones:
        covered |= (rpm >= z.rpm_lo) & (rpm <= z.rpm_hi)
    np.testing.assert_array_equal(covered, flagged.values)
    assert zones, "b = 12 um crosses the resonance region: expected danger zones"


def test_bifurcation_curves_reproduce_the_seed_study():
    bc = 10.0
    op = OP.replace(torque_Nm=torque_of_Wm(PAIR, 0.15, bc), te_amplitude_um=1.5, bc_um=bc)
    cv = D.bifurcation_curves(PAIR, op, omega=[0.2, 2.0], b=[0.6], chi=0.1)
    m = op.scaling(PAIR).model(9000.0, 1.0, 1.5, 0.04, chi=0.1)
    ref = geardyn.GearModel.seed_study(b=0.6)
    assert m.Wm == pytest.approx(ref.Wm, rel=1e-12) and m.We == pytest.approx(ref.We)
    ev = {str(n): float(o) for n, o in zip(cv["name"].values, cv["Omega"].values,
                                           strict=True)}
    assert ev["PD1"] == pytest.approx(1.123618, abs=1e-5)
    assert ev["GR1"] == pytest.approx(0.657794, abs=1e-5)
    assert ev["GR2-SN2"] == pytest.approx(0.511990, abs=1e-4)
    np.testing.assert_allclose(cv["rpm"].values, op.scaling(PAIR).rpm_of_omega(
        cv["Omega"].values))
    assert set(cv["kind"].values) >= {"SN", "PD", "GR", "GR-SN"}


def test_basin_robustness_heavy_load():
    op = OP.replace(torque_Nm=300.0, te_amplitude_um=0.5)
    rob, res = D.basin_robustness(PAIR, op, rpm=[5000.0], resolution=(30, 30), chi=0.0)
    assert str(rob["desired"].values[0]) == "1-0-0"
    assert float(rob["basin_fraction"][0]) == pytest.approx(1.0)
    assert np.all(rob["fraction"].values == 1.0)
    assert float(rob["robust_radius"][0]) == float(rob["radius"].values[-1])
    np.testing.assert_allclose(rob["radius_um"].values, rob["radius"].values * 10.0)
    assert 5000.0 in res


def test_basin_robustness_coexistence_shrinks_with_radius():
    rob, _ = D.basin_robustness(PAIR, OP, rpm=[6000.0], resolution=(40, 40),
                                desired="1-0-0", radii=[0.1, 0.5, 1.0])
    f = rob["fraction"].values[0]
    assert f[0] == 1.0 and f[-1] < 0.6 and np.all(np.diff(f) <= 0)
    assert 0.0 < float(rob["basin_fraction"][0]) < 0.5


@pytest.mark.parametrize("kw, match", [
    ({"rpm": [3000, 4000], "omega": [0.3, 0.4], "backlash_um": [8.0]}, "exactly one"),
    ({"backlash_um": [8.0]}, "exactly one"),
    ({"rpm": [4000, 3000], "backlash_um": [8.0]}, "strictly increasing"),
    ({"rpm": [3000, 4000], "backlash_um": [8e-6]}, "micrometres"),
    ({"rpm": [3000, 4000], "backlash_um": [8000.0]}, "exceeds one module"),
    ({"rpm": [5.0, 9.0], "backlash_um": [8.0]}, "rad/s or rev/s"),
    ({"rpm": [3000, 4000], "backlash_um": [8.0], "ics": 0}, "ics"),
])
def test_bad_map_input(kw, match):
    with pytest.raises(ValueError, match=match):
        D.design_map(PAIR, OP, scheduler="serial", **kw)


def test_report_section(small_map):
    zones = D.danger_zones(small_map, backlash_um=12.0)
    text = D.report_section(small_map, zones, figures=["design_map.png"])
    assert text.startswith("## Design map and danger zones")
    assert "| from [rpm] |" in text and "![design_map.png](design_map.png)" in text
    assert "Model: the seed's one-harmonic gear-pair model" in text
    assert "Omega = 1 at" in text and "the speed scale" in text


def test_response_classes_say_unresolved_not_quasi_periodic():
    """An aperiodic run without a positive exponent is "unresolved" in geardyn (no invariant
    torus exists in this model): the design map's classes, its response names and the module's
    description say so, with the reason, and never "quasi-periodic"."""
    from geardyn.diagram.classify import UNRESOLVED, UNRESOLVED_REASON

    assert "quasi-periodic" not in D.RESPONSES and "unresolved" in D.RESPONSES
    code = int(D.response_class([0], [0], [0], [UNRESOLVED])[0])
    assert D.RESPONSES[code] == "unresolved"
    assert "quasi" not in D.__doc__.lower()
    assert UNRESOLVED_REASON.split(":")[0] in " ".join(D.__doc__.split())


def _one_harmonic_multi(op, rpm0):
    from geardyn.models import MultiHarmonicGear

    m = op.to_model(PAIR, rpm=rpm0)
    return MultiHarmonicGear(zeta=m.zeta, Wm=m.Wm, beta_deg=m.beta_deg, b=m.b, Omega=m.Omega,
                             stiffness=((m.chi, 0.0),), error=((m.We, m.phi),))


def test_generic_model_map_equals_the_seed_fast_path():
    """A map computed with a MultiHarmonicGear equal to the seed's one-harmonic model (generic
    flow, gear_row_dataset's census) classifies every point and run as the seed's fast path
    does: responses, labels, danger flags, attractor counts (periodic speeds; next to the
    chaotic band above 14000 rpm chaotic transients make the two engines' runs differ)."""
    rpm = np.linspace(3000, 13000, 11)
    kw = dict(rpm=rpm, backlash_um=[4.0, 12.0], scheduler="serial", ics=(2, 2), **FAST)
    seed = D.design_map(PAIR, OP, **kw)
    gen = D.design_map(PAIR, OP, model=_one_harmonic_multi(OP, 3000.0), **kw)
    assert seed.attrs["model"] == "seed" and gen.attrs["model"] == "geometric"
    for k in ("response", "label", "dominant_label", "chaos", "coexistence", "double_sided",
              "divergent", "n_attractors", "hysteresis"):
        np.testing.assert_array_equal(gen[k].values, seed[k].values, err_msg=k)
    assert np.isnan(gen["dte_max_um"].values).all()  # not recorded on the generic flow
    assert D.danger_zones(gen) == D.danger_zones(seed)


def test_geometric_map_zones_equal_the_comparison():
    """design_map(model='geometric') on the design line gives the danger zones that
    compare_with_seed reports for the geometric model with the same runs, and they differ from
    the seed's (the stiffness and TE from the geometry move them)."""
    from geardyn.gears.compare import compare_with_seed
    from geardyn.gears.te import Deviations

    rpm = np.linspace(5000.0, 8000.0, 11)
    dev = Deviations.from_grade(PAIR, 5)
    geo = D.design_map(PAIR, OP, rpm=rpm, backlash_um=[8.0], scheduler="serial", ics=(2, 2),
                       model="geometric", geometry={"order": 3, "deviations": dev,
                                                    "n_roll": 64, "n_slices": 20}, **FAST)
    assert geo.attrs["model_class"] == "GeometricGear"
    assert len(json.loads(geo.attrs["stiffness"])) == 3
    r = compare_with_seed(PAIR, OP, rpm, order=3, deviations=dev, n_roll=64, n_slices=20,
                          diagram={"grid": (2, 2), **FAST})
    assert D.danger_zones(geo) == r["danger_zones"]["geometric"]
    seed = D.design_map(PAIR, OP, rpm=rpm, backlash_um=[8.0], scheduler="serial", ics=(2, 2),
                        **FAST)
    assert D.danger_zones(seed) == r["danger_zones"]["seed"]
    assert r["danger_zones"]["seed"] != r["danger_zones"]["geometric"]
    from geardyn.plots.design import plot_danger_zones

    title = plot_danger_zones(geo, D.danger_zones(geo)).axes[0].get_title()
    assert "stiffness and TE from the geometry (3 harmonics)" in title


@pytest.mark.parametrize(("kw", "match"), [
    ({"model": "iso"}, "model = 'iso' violates the rule model in"),
    ({"model": 3}, "model must be 'seed', 'geometric' or a MultiHarmonicGear, got int"),
    ({"model": "geometric", "geometry": {"harmonics": 3}}, "geometry has an unknown key"),
    ({"geometry": {"order": 3}}, "geometry= applies to model='geometric' only"),
    ({"model": "geometric", "chi": 0.1}, "chi= overrides the seed model"),
])
def test_bad_map_model(kw, match):
    err = TypeError if match.startswith("model must") else ValueError
    with pytest.raises(err, match=match):
        D.design_map(PAIR, OP, rpm=[5000.0, 6000.0], backlash_um=[8.0], check_only=True, **kw)


def test_map_model_of_another_operating_point_is_refused():
    other = OP.replace(torque_Nm=40.0)
    with pytest.raises(ValueError, match="model.Wm = .* is not this operating point's Wm"):
        D.design_map(PAIR, OP, rpm=[5000.0, 6000.0], backlash_um=[8.0], check_only=True,
                     model=_one_harmonic_multi(other, 5000.0))


def test_contact_damping_next_to_the_seed_convention():
    """Mesh damping only while the teeth are in contact (MultiHarmonicGear(contact_damping=True))
    next to the seed's convention (damping in every region), both through design_map: where the
    teeth never separate (1-0-0 at every run) the two are the same map, exponents included; where
    they separate, less dissipation raises the largest exponent at every point, and the maps say
    which convention they used."""
    rpm = np.linspace(4000, 8000, 11)
    kw = dict(rpm=rpm, backlash_um=[8.0], scheduler="serial", ics=(2, 2), **FAST)
    g = _one_harmonic_multi(OP, 4000.0)
    seed = D.design_map(PAIR, OP, model=g, **kw)
    contact = D.design_map(PAIR, OP, model=g.replace(contact_damping=True), **kw)
    assert seed.attrs["contact_damping"] == 0 and contact.attrs["contact_damping"] == 1
    lab_s, lab_c = seed["label"].values[0], contact["label"].values[0]
    calm = np.all(lab_s == "1-0-0", axis=1) & np.all(lab_c == "1-0-0", axis=1)
    sep = (seed["p"].values[0] > 0).any(axis=1) & (contact["p"].values[0] > 0).any(axis=1)
    assert calm.sum() >= 3 and sep.sum() >= 5
    ls, lc = seed["max_lle"].values[0], contact["max_lle"].values[0]
    np.testing.assert_array_equal(ls[calm], lc[calm])
    assert np.all(lc[sep] > ls[sep] + 1e-3)

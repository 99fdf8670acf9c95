"""Two-parameter continuation of SN / PD / GR curves and their codimension-2 points (issue 13).

The seed's b = 0.6 branch (GearModel.seed_study, Omega from 0.2) provides the start events:
GR2-SN2 (fold 0.511990, grazing of y1 = -b at 0.512030), GR3 (0.566938, y1 = -b), SN1, PD1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import geardyn
from geardyn.continuation import Curve, CurveOptions, GearProblem, load_curve

pytestmark = pytest.mark.filterwarnings("ignore::RuntimeWarning")

BOX = {"Omega": (0.2, 2.0), "b": (0.05, 1.0)}


def _branch(b, stop, chi=None):
    kw = {} if chi is None else {"chi": chi}
    m = geardyn.GearModel.seed_study(Omega=0.2, b=b, **kw)
    return geardyn.continuation(m, "Omega", [m.b + m.Wm / m.cos_beta, 0.0], stop)


def _sp(branch, name):
    return next(s for s in branch.special_points if s.name == name)


@pytest.fixture(scope="module")
def b06():
    return _branch(0.6, 1.2)


@pytest.fixture(scope="module")
def sn_curve(b06):
    """The SN curve through the seed's GR2-SN2 fold, b in [0.55, 0.72]."""
    return geardyn.continuation.curve(b06.problem.model, ("Omega", "b"), _sp(b06, "GR2-SN2"),
                                bounds={"Omega": (0.2, 2.0), "b": (0.55, 0.72)})


@pytest.fixture(scope="module")
def gr_curve(b06):
    """The grazing curve of y1 = -b through GR3 (it also carries the GR2 grazing)."""
    return geardyn.continuation.curve(b06.problem.model, ("Omega", "b"), _sp(b06, "GR3"),
                                bounds={"Omega": (0.45, 0.65), "b": (0.55, 0.72)})


@pytest.fixture(scope="module")
def pd_curve(b06):
    return geardyn.continuation.curve(b06.problem.model, ("Omega", "b"), _sp(b06, "PD1"),
                                bounds={"Omega": (0.2, 2.0), "b": (0.05, 0.65)})


def _check_point(model, y0, omega, b):
    """Independent evaluation of a curve point: fixed-point residual, multipliers, the
    smallest distance of a velocity turning point to y1 = -b and to y1 = +b."""
    pr = GearProblem(model.replace(b=b), "Omega")
    ev = pr.evaluate(np.asarray(y0), omega)
    gz = pr.grazing_distances(ev, omega)
    lam = np.linalg.eigvals(ev.jac)
    return (float(np.max(np.abs(ev.y_end - y0))), lam,
            float(np.min(np.abs(gz))) if gz.size else math.inf)


# -- defining conditions on every point ----------------------------------------------------------
def test_sn_curve_every_point_has_a_multiplier_at_plus_one(sn_curve, b06):
    assert isinstance(sn_curve, Curve) and sn_curve.kind == "SN" and len(sn_curve) > 5
    for i in range(len(sn_curve)):
        res, lam, _ = _check_point(b06.problem.model, sn_curve.y0[i],
                                   sn_curve.values["Omega"][i], sn_curve.values["b"][i])
        assert res < 1e-9
        assert np.min(np.abs(lam - 1.0)) < 1e-8, (i, lam)
    # the curve is a true two-parameter curve (both parameters vary)
    assert np.ptp(sn_curve.values["b"]) > 0.1 and np.ptp(sn_curve.values["Omega"]) > 1e-3


def test_pd_curve_every_point_has_a_multiplier_at_minus_one(pd_curve, b06):
    assert pd_curve.kind == "PD"
    for i in range(len(pd_curve)):
        res, lam, _ = _check_point(b06.problem.model, pd_curve.y0[i],
                                   pd_curve.values["Omega"][i], pd_curve.values["b"][i])
        assert res < 1e-9
        assert np.min(np.abs(lam + 1.0)) < 1e-8, (i, lam)


def test_gr_curve_every_point_grazes(gr_curve, b06):
    assert gr_curve.kind == "GR"
    for i in range(len(gr_curve)):
        res, _, g = _check_point(b06.problem.model, gr_curve.y0[i],
                                 gr_curve.values["Omega"][i], gr_curve.values["b"][i])
        assert res < 1e-9
        assert g < 1e-9, (i, g)
    assert np.all(np.abs(gr_curve.test) < 1e-9)


# -- through the one-parameter events ------------------------------------------------------------
def test_curves_pass_through_the_events_they_started_from(sn_curve, gr_curve, pd_curve, b06):
    for curve, sp_value in ((sn_curve, _sp(b06, "GR2-SN2").value),
                            (gr_curve, _sp(b06, "GR3").value),
                            (pd_curve, _sp(b06, "PD1").value)):
        i = curve.start_index
        assert abs(curve.values["Omega"][i] - sp_value) < 1e-8
        assert abs(curve.values["b"][i] - 0.6) < 1e-8
        hits = [p["values"]["Omega"] for p in curve.solve_at("b", 0.6)]
        assert min(abs(h - sp_value) for h in hits) < 1e-8
    # the GR curve through GR3 also carries the grazing of GR2-SN2 (located at 0.512030)
    grazing = float(_sp(b06, "GR2-SN2").note.split("grazing located at ")[1].split(";")[0])
    hits = [p["values"]["Omega"] for p in gr_curve.solve_at("b", 0.6)]
    assert min(abs(h - grazing) for h in hits) < 1e-8


def test_curves_pass_through_independent_one_parameter_events_at_other_b(sn_curve, gr_curve):
    br = _branch(0.66, 0.8)
    grsn = _sp(br, "GR2-SN2")
    fold = grsn.value
    grazing = float(grsn.note.split("grazing located at ")[1].split(";")[0])
    sn_hits = [p["values"]["Omega"] for p in sn_curve.solve_at("b", 0.66)]
    assert min(abs(h - fold) for h in sn_hits) < 1e-7
    gr_hits = [p["values"]["Omega"] for p in gr_curve.solve_at("b", 0.66)]
    assert min(abs(h - grazing) for h in gr_hits) < 1e-7
    assert min(abs(h - _sp(br, "GR3").value) for h in gr_hits) < 1e-7


# -- the GR-SN point -----------------------------------------------------------------------------
def test_grsn_point_satisfies_both_conditions(sn_curve, gr_curve, b06):
    ends = sn_curve.special("GR-SN")
    assert len(ends) == 1, sn_curve.summary()
    p = ends[0]
    res, lam, g = _check_point(b06.problem.model, p.y0, p.values["Omega"], p.values["b"])
    assert res < 1e-9
    assert np.min(np.abs(lam - 1.0)) < 1e-8
    assert g < 1e-8
    # the same point is found as a sign change of det(M - I) along the GR curve
    on_gr = gr_curve.special("GR-SN")
    assert len(on_gr) == 1
    assert abs(on_gr[0].values["b"] - p.values["b"]) < 1e-7
    assert abs(on_gr[0].values["Omega"] - p.values["Omega"]) < 1e-7


def test_unfolding_order_on_either_side_of_grsn(sn_curve):
    """The SN curve runs through the GR-SN point (b*, Omega*): below b* the fold orbit dips
    below y1 = -b and the branch folds just before it grazes, with a gap that closes
    quadratically (the SN curve touches the GR curve); above b* the fold orbit is free of the
    back flank, the fold sits at Omega* for every b, and the grazing follows it at a gap that
    grows linearly."""
    p = sn_curve.special("GR-SN")[0]
    b_star, om_star = p.values["b"], p.values["Omega"]
    k = p.index
    assert sn_curve.values["b"][k] < b_star < sn_curve.values["b"][k + 1] or \
        sn_curve.values["b"][k + 1] < b_star < sn_curve.values["b"][k]
    # the fold orbit's grazing distance changes sign along the SN curve there
    assert sn_curve.grazing[k] * sn_curve.grazing[k + 1] < 0
    gaps, folds = {}, {}
    for b in (0.62, 0.66, 0.69):
        br = _branch(b, 0.8)
        fold = min((s for s in br.special_points if s.kind in ("SN", "GR-SN")),
                   key=lambda s: abs(s.value - om_star))
        gr_values = [float(s.note.split("grazing located at ")[1].split(";")[0])
                     for s in br.special_points if s.kind == "GR-SN" and s is fold]
        gr_values += [s.value for s in br.special_points if s.kind == "GR"
                      and abs(s.boundary + b) < 1e-12 and abs(s.value - om_star) < 5e-3]
        grazing = min(gr_values, key=lambda v: abs(v - fold.value))
        assert np.min(np.abs(fold.multipliers - 1.0)) < 1e-8
        assert fold.value < grazing           # SN first, then GR, along increasing Omega
        hit = min((q["values"]["Omega"] for q in sn_curve.solve_at("b", b)),
                  key=lambda v: abs(v - fold.value))
        assert abs(hit - fold.value) < 1e-7
        gaps[b] = grazing - fold.value
        folds[b] = fold.value
    assert gaps[0.66] < gaps[0.62]
    r = (gaps[0.62] / (b_star - 0.62) ** 2) / (gaps[0.66] / (b_star - 0.66) ** 2)
    assert 0.2 < r < 5.0
    assert gaps[0.69] > 10 * gaps[0.66]
    assert abs(folds[0.69] - om_star) < 1e-7     # above b* the fold does not move with b


# -- closed form ---------------------------------------------------------------------------------
def test_chi0_permanent_contact_grazing_curve_matches_closed_form():
    br = _branch(0.6, 0.75, chi=0.0)
    m = br.problem.model
    gr = _sp(br, "GR1")
    assert gr.boundary == pytest.approx(m.b)
    curve = geardyn.continuation.curve(m, ("Omega", "b"), gr,
                                 bounds={"Omega": (0.2, 2.0), "b": (0.3, 0.9)})
    cb, z = m.cos_beta, m.zeta

    def amp(om):
        return m.We * om**2 / math.sqrt((cb - om**2) ** 2 + (2 * z * cb * om) ** 2)

    om_g = brentq(lambda om: amp(om) - m.Wm / cb, 0.3, 0.95)
    assert np.all(np.abs(curve.values["Omega"] - om_g) < 1e-8)
    assert curve.values["b"].min() == pytest.approx(0.3) and \
        curve.values["b"].max() == pytest.approx(0.9)
    assert [s.kind for s in curve.special_points] == ["EP", "EP"]
    # permanent contact: the mean is b + Wm / cos(beta) at every point
    for i in (0, len(curve) - 1):
        orb = GearProblem(m.replace(b=curve.values["b"][i]), "Omega").orbit(
            curve.y0[i], curve.values["Omega"][i])
        mean = 0.5 * (orb.y1_max + orb.y1_min) if hasattr(orb, "y1_max") else None
        if mean is not None:
            assert mean == pytest.approx(curve.values["b"][i] + m.Wm / cb, abs=1e-6)


# -- codimension-2 points on the PD curve, ends, storage ---------------------------------------
def test_pd_curve_ends_at_pd_grazing_point(pd_curve, b06):
    pg = pd_curve.special("PD-GR")
    assert len(pg) == 1
    p = pg[0]
    res, lam, g = _check_point(b06.problem.model, p.y0, p.values["Omega"], p.values["b"])
    assert res < 1e-9 and g < 1e-8 and np.min(np.abs(lam + 1.0)) < 1e-7
    ep = pd_curve.special("EP")
    assert len(ep) == 1 and ep[0].values["b"] == pytest.approx(0.65, abs=1e-12)


def test_save_load_restart_roundtrip(sn_curve, tmp_path):
    path = sn_curve.save(tmp_path / "sn.zarr")
    back = load_curve(path)
    assert back.kind == "SN" and back.params == ("Omega", "b")
    np.testing.assert_array_equal(back.values["b"], sn_curve.values["b"])
    assert [s.name for s in back.special_points] == [s.name for s in sn_curve.special_points]
    assert back.special_points[0].values == sn_curve.special_points[0].values
    again = back.restart(back.start_index, bounds={"Omega": (0.2, 2.0), "b": (0.58, 0.62)})
    assert again.values["b"].min() == pytest.approx(0.58)
    assert again.values["b"].max() == pytest.approx(0.62)
    hit = again.solve_at("b", 0.6)[0]["values"]["Omega"]
    assert hit == pytest.approx(sn_curve.values["Omega"][sn_curve.start_index], abs=1e-9)


# -- bad input -----------------------------------------------------------------------------------
def test_identical_parameters_are_refused(b06):
    with pytest.raises(ValueError, match="must differ"):
        geardyn.continuation.curve(b06.problem.model, ("Omega", "Omega"), _sp(b06, "SN1"),
                             bounds=BOX)


def test_start_must_be_a_located_special_point_of_the_kind(b06):
    m = b06.problem.model
    with pytest.raises(TypeError, match="SpecialPoint"):
        geardyn.continuation.curve(m, ("Omega", "b"), b06.point(3), bounds=BOX)
    with pytest.raises(ValueError, match="not a special point of the requested kind 'PD'"):
        geardyn.continuation.curve(m, ("Omega", "b"), _sp(b06, "SN1"), bounds=BOX, kind="PD")
    sp = _sp(b06, "SN1")
    import dataclasses

    unlocated = dataclasses.replace(sp, located=False, note="location stopped")
    with pytest.raises(ValueError, match="not located"):
        geardyn.continuation.curve(m, ("Omega", "b"), unlocated, bounds=BOX)
    with pytest.raises(ValueError, match="bounds must name exactly"):
        geardyn.continuation.curve(m, ("Omega", "b"), sp, bounds={"Omega": (0.2, 2.0)})
    with pytest.raises(ValueError, match="outside bounds"):
        geardyn.continuation.curve(m, ("Omega", "b"), sp, bounds={"Omega": (0.2, 2.0),
                                                            "b": (0.7, 1.0)})
    with pytest.raises(TypeError, match="CurveOptions"):
        geardyn.continuation.curve(m, ("Omega", "b"), sp, bounds=BOX, options={"step": 0.1})
    with pytest.raises(ValueError, match="CurveOptions.step"):
        CurveOptions(step=1.0)


@pytest.fixture(scope="module")
def cusp_curve():
    """The closed SN curve of the seed's SN3 at b = 0.2 (two cusps)."""
    br = _branch(0.2, 1.0)
    return geardyn.continuation.curve(br.problem.model, ("Omega", "b"), _sp(br, "SN3"),
                                      bounds=BOX)


def test_cusp_on_the_closed_sn_curve(cusp_curve):
    """The SN3/SN4 pair of the seed (0.915 / 0.876 at b = 0.2) merges at a cusp: just above
    its b two folds lie next to it, separated by the cusp's semicubic law (gap ~ db^1.5),
    just below none is left near it."""
    c = cusp_curve
    assert c.end_reasons[0].startswith("closed") or c.end_reasons[1].startswith("closed")
    cps = c.special("CP")
    assert len(cps) == 2
    cp = min(cps, key=lambda s: s.values["b"])
    om, b = cp.values["Omega"], cp.values["b"]
    gaps = []
    for db in (2e-3, 5e-4):
        above = [q["values"]["Omega"] for q in c.solve_at("b", b + db)]
        near = sorted(v for v in above if abs(v - om) < 0.02)
        assert len(near) == 2
        gaps.append(near[1] - near[0])
    assert 5.0 < gaps[0] / gaps[1] < 12.0      # (2e-3 / 5e-4)^1.5 = 8
    below = [q["values"]["Omega"] for q in c.solve_at("b", b - 2e-3)]
    assert not [v for v in below if abs(v - om) < 0.02]
    assert np.min(np.abs(cp.multipliers - 1.0)) < 1e-8


def test_generic_model_problem_gives_the_same_curve(b06):
    from geardyn.continuation import ModelProblem

    m = b06.problem.model
    sp = _sp(b06, "SN1")
    box = {"Omega": (0.2, 2.0), "b": (0.5, 0.7)}
    fast = geardyn.continuation.curve(m, ("Omega", "b"), sp, bounds=box)
    generic = geardyn.continuation.curve(ModelProblem(m, "Omega"), ("Omega", "b"), sp, bounds=box)
    assert type(generic.problem).__name__ == "ModelProblem"
    for b in (0.52, 0.68):
        a = fast.solve_at("b", b)[0]["values"]["Omega"]
        g = generic.solve_at("b", b)[0]["values"]["Omega"]
        assert abs(a - g) < 1e-8


def test_plot_curves_draws_curves_and_codim2_markers(sn_curve, gr_curve, tmp_path):
    from geardyn.continuation.curves import merge_codim2
    from geardyn.plots import save_figure
    from geardyn.plots.curves import CODIM2_MARKERS, plot_curves

    fig = plot_curves([sn_curve, gr_curve])
    ax = fig.axes[0]
    assert len(ax.lines) >= 3          # two curves and at least the GR-SN marker
    # a codimension-2 point on both curves is drawn (and named) once, not once per curve
    merged = [q for q in merge_codim2([sn_curve, gr_curve]) if q.kind in CODIM2_MARKERS]
    assert any(len(q.curves) == 2 for q in merged)
    assert len([ln for ln in ax.lines if ln.get_marker() != "None"]) == len(merged)
    assert len(ax.texts) == len(merged)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "SN curve, period 1" in labels and "GR curve, period 1" in labels
    assert "grazing-saddle-node" in labels
    paths = save_figure(fig, tmp_path / "set", formats=("png",), dpi=60)
    assert paths[0].stat().st_size > 0
    with pytest.raises(ValueError, match="at least one curve"):
        plot_curves([])


class _CuspFlip:
    """A smooth test map with exact answers: ``y1 -> y1 + a + b y1 - y1^3`` (fixed points
    ``a + b y - y^3 = 0``; SN curve ``b = 3 y^2, a = -2 y^3``, cusp at a = b = 0) and
    ``y2 -> -(0.7 + b) y2`` (multiplier -1 at b = 0.3): SN-PD at b = 0.3, a = +-2 0.1^1.5."""

    @staticmethod
    def make(a=0.0, b=0.6, param="a", field="cusp"):
        """``field`` "gpd": ``y1 -> -(1 + a) y1 + y1^2 + b y1^3 + y1 y2``, ``y2 -> y2 / 2 +
        y1^2``: the fixed point 0 flips on a = 0; its centre manifold ``y2 = 2 y1^2 + ...``
        gives ``y1 -> -y1 + y1^2 + (b + 2) y1^3``, cubic coefficient ``c = (b + 2) + 1^2``,
        so the generalised flip lies at (a, b) = (0, -3) exactly."""
        from geardyn.continuation import FixedPoint, MapEvaluation, MapProblem

        class Toy(MapProblem):
            boundaries = ()

            def __init__(self, a, b, param):
                self.a, self.b, self.param, self.period, self.dim = a, b, param, 1, 2

            @property
            def value(self):
                return getattr(self, self.param)

            def check_value(self, mu):
                return None if math.isfinite(mu) else "finite"

            def _ab(self, mu):
                return (mu, self.b) if self.param == "a" else (self.a, mu)

            def evaluate(self, y, mu, *, jacobian=True, details=True):
                a, b = self._ab(mu)
                y = np.asarray(y, dtype=float)
                if field == "gpd":
                    u, v = y
                    ye = np.array([-(1 + a) * u + u**2 + b * u**3 + u * v, 0.5 * v + u**2])
                    jac = np.array([[-(1 + a) + 2 * u + 3 * b * u**2 + v, u], [2 * u, 0.5]])
                    return MapEvaluation(ye, jac, True, "", (0, 0), np.array([[u, u]]),
                                         y[None, :].copy())
                ye = np.array([y[0] + a + b * y[0] - y[0] ** 3, -(0.7 + b) * y[1]])
                jac = np.diag([1 + b - 3 * y[0] ** 2, -(0.7 + b)])
                return MapEvaluation(ye, jac, True, "", (0, 0), np.array([[y[0], y[0]]]),
                                     y[None, :].copy())

            def label(self, ev, stable):
                return "1" if stable else "U1"

            def with_period(self, period):
                return self

            def at(self, mu):
                a, b = self._ab(mu)
                return Toy(a, b, self.param)

            def with_parameter(self, name, value):
                if name not in ("a", "b"):
                    raise ValueError(f"unknown parameter {name!r}")
                kw = {"a": self.a, "b": self.b, name: float(value)}
                return Toy(kw["a"], kw["b"], self.param)

            def parameter_value(self, name):
                if name not in ("a", "b"):
                    raise ValueError(f"unknown parameter {name!r}")
                return getattr(self, name)

            def orbit(self, y, mu):
                ev = self.evaluate(y, mu)
                lam = np.linalg.eigvals(ev.jac)
                return FixedPoint(np.asarray(y), 1, mu, ev.jac, lam, False, "U1")

            def attrs(self):
                return {"problem": "Toy"}

        return Toy(a, b, param)


def test_cusp_and_sn_pd_points_of_a_smooth_map_are_exact():
    toy = _CuspFlip.make(a=-0.5, b=0.6)
    y_start = brentq(lambda y: -0.5 + 0.6 * y - y**3, -2.0, 2.0)
    br = geardyn.continuation(toy, "a", [y_start, 0.0], 0.5)
    folds = br.special("SN")
    assert len(folds) == 2
    assert sorted(s.value for s in folds) == pytest.approx([-2 * 0.2**1.5, 2 * 0.2**1.5],
                                                           abs=1e-9)
    c = geardyn.continuation.curve(toy, ("a", "b"), folds[0],
                             bounds={"a": (-1.0, 1.0), "b": (-0.2, 0.8)})
    y = c.y0[:, 0]
    np.testing.assert_allclose(c.values["b"], 3 * y**2, atol=1e-9)
    np.testing.assert_allclose(c.values["a"], -2 * y**3, atol=1e-9)
    cp = c.special("CP")
    assert len(cp) == 1
    # refined by Newton on [fixed point, det(M - I), the fold's quadratic coefficient]: exact
    # to rounding (bisected along the curve before: b only to 1e-8)
    assert abs(cp[0].values["a"]) < 1e-12 and abs(cp[0].values["b"]) < 1e-12, cp[0]
    assert "not refined" not in cp[0].note and abs(cp[0].tests["normal_form"]) < 1e-12
    snpd = c.special("SN-PD")
    assert len(snpd) == 2
    for s in snpd:
        assert s.values["b"] == pytest.approx(0.3, abs=1e-10)
        assert abs(s.values["a"]) == pytest.approx(2 * 0.1**1.5, abs=1e-9)
        assert np.min(np.abs(s.multipliers - 1.0)) < 1e-9
        assert np.min(np.abs(s.multipliers + 1.0)) < 1e-9
    assert [s.kind for s in c.special_points].count("EP") == 2


def test_generalised_flip_of_a_smooth_map_is_exact():
    """A PD curve (a = 0) through the generalised flip (0, -3) of ``_CuspFlip`` "gpd": found
    by the sign change of the flip's cubic coefficient, refined to rounding."""
    toy = _CuspFlip.make(a=-0.5, b=-2.0, field="gpd")
    br = geardyn.continuation(toy, "a", [0.0, 0.0], 0.5)
    pd = br.special("PD")
    assert len(pd) == 1 and pd[0].value == pytest.approx(0.0, abs=1e-12)
    c = geardyn.continuation.curve(toy, ("a", "b"), pd[0],
                                   bounds={"a": (-1.0, 1.0), "b": (-5.0, -1.0)})
    np.testing.assert_allclose(c.values["a"], 0.0, atol=1e-11)
    gpd = c.special("GPD")
    assert len(gpd) == 1, c.summary()
    assert abs(gpd[0].values["a"]) < 1e-12 and abs(gpd[0].values["b"] + 3.0) < 1e-10, gpd[0]
    assert "not refined" not in gpd[0].note
    assert np.min(np.abs(gpd[0].multipliers + 1.0)) < 1e-12
    assert [s.kind for s in c.special_points].count("EP") == 2


# -- period-2 curves (the branches born at the period-1 PD points) ----------------------------
def _p2(b):
    m = geardyn.GearModel.seed_study(Omega=1.0, b=b)
    br = geardyn.continuation(m, "Omega", [m.b + m.Wm / m.cos_beta, 0.0], 1.3)
    pd1 = br.special("PD")[0]
    return geardyn.continuation(br.problem, "Omega", pd1, 1.4, bounds=(1.0, 1.4))


@pytest.fixture(scope="module")
def p2_other_b():
    """An independent period-2 branch at b = 0.56."""
    return _p2(0.56)


@pytest.fixture(scope="module")
def p2_branch():
    """The period-2 branch born at PD1 (Omega = 1.1236) of the b = 0.6 period-1 branch, in
    Omega [1.0, 1.4]: GR1 1.2167, SN1 1.307906, GR2 1.059239, SN2 1.058153, PD1 1.075782
    (period 4 born), PD2 1.106475, SN3 1.287366, SN4 1.099226, GR3 1.100340, PD3 1.164903."""
    return _p2(0.6)


def _p2_check(y0, omega, b):
    pr = GearProblem(geardyn.GearModel.seed_study(b=b), "Omega", 2)
    ev = pr.evaluate(np.asarray(y0), omega)
    gz = pr.grazing_distances(ev, omega)
    lam = np.linalg.eigvals(ev.jac)
    return (float(np.max(np.abs(ev.y_end - y0))), lam,
            float(np.min(np.abs(gz))) if gz.size else math.inf)


P2_BOX = {"Omega": (0.9, 1.4), "b": (0.5, 0.7)}


@pytest.mark.parametrize("kind, plus", [("SN", 1.0), ("PD", -1.0), ("GR", None)])
def test_period2_curves_hold_their_condition_and_pass_through_their_event(p2_branch, p2_other_b,
                                                                        kind, plus):
    assert p2_branch.problem.period == 2
    sp = next(s for s in p2_branch.special_points if s.kind == kind and s.located and
              "non-smooth" not in s.note)
    c = geardyn.continuation.curve(p2_branch.problem.model, ("Omega", "b"), sp, bounds=P2_BOX)
    assert c.kind == kind and c.n == 2 and len(c) > 5, c.summary()
    assert np.ptp(c.values["b"]) > 0.05
    for i in range(len(c)):
        res, lam, g = _p2_check(c.y0[i], c.values["Omega"][i], c.values["b"][i])
        assert res < 1e-9, (i, res)
        if plus is not None:
            assert np.min(np.abs(lam - plus)) < 1e-8, (i, lam)
        else:
            assert g < 1e-9, (i, g)
    i = c.start_index
    assert abs(c.values["Omega"][i] - sp.value) < 1e-8
    assert abs(c.values["b"][i] - 0.6) < 1e-8
    hits = [q["values"]["Omega"] for q in c.solve_at("b", 0.6)]
    assert min(abs(h - sp.value) for h in hits) < 1e-8
    # and through an event of the same kind of an independent period-2 branch at b = 0.56
    other = [s.value for s in p2_other_b.special_points if s.kind == kind and s.located]
    hits = [q["values"]["Omega"] for q in c.solve_at("b", 0.56)]
    assert hits and min(abs(h - v) for h in hits for v in other) < 1e-7


def test_period2_pd_curve_is_the_birth_of_period_4(p2_branch):
    """Across the period-2 PD curve the period-4 branch is born: switching at the PD point of
    the period-2 branch gives a branch of period 4 that starts on the curve."""
    sp = next(s for s in p2_branch.special_points if s.kind == "PD" and s.located)
    c = geardyn.continuation.curve(p2_branch.problem.model, ("Omega", "b"), sp, bounds=P2_BOX)
    b4 = geardyn.continuation(p2_branch.problem, "Omega", sp, sp.value + 0.02,
                              bounds=(sp.value - 0.02, sp.value + 0.02), max_points=8)
    assert b4.problem.period == 4
    hit = min((q["values"]["Omega"] for q in c.solve_at("b", 0.6)),
              key=lambda v: abs(v - sp.value))
    assert abs(float(b4.param[0]) - hit) < 1e-8


def test_bifurcation_set_with_period_2(p2_branch):
    from geardyn.continuation.curves import bifurcation_set

    m = geardyn.GearModel.seed_study(Omega=1.0, b=0.6)
    box = {"Omega": (1.0, 1.4), "b": (0.58, 0.62)}
    curves = bifurcation_set(m, ("Omega", "b"), box, [0.6],
                             lambda mm: [mm.b + mm.Wm / mm.cos_beta, 0.0], periods=(1, 2))
    two = [c for c in curves if c.n == 2]
    assert {c.kind for c in two} == {"SN", "PD", "GR"}
    assert [c for c in curves if c.n == 1 and c.kind == "PD"]
    # every located smooth event of the period-2 branch in the box lies on a period-2 curve
    for sp in p2_branch.special_points:
        if not sp.located or "non-smooth" in sp.note or sp.kind not in ("SN", "PD", "GR"):
            continue
        hits = [q["values"]["Omega"] for c in two if c.kind == sp.kind
                for q in c.solve_at("b", 0.6)]
        assert hits and min(abs(h - sp.value) for h in hits) < 1e-7, sp.name
    with pytest.raises(ValueError, match="powers of two"):
        bifurcation_set(m, ("Omega", "b"), box, [0.6], lambda mm: [0.0, 0.0], periods=(3,))


# -- the curves on the brute-force parameter plane ----------------------------------------------
SET_SEEDS = (0.2, 0.6, 0.95)


@pytest.fixture(scope="module")
def full_set():
    """The seed's bifurcation set of the period-1 and period-2 orbits (benchmarks/
    bench_curves.py)."""
    from geardyn.continuation.curves import bifurcation_set

    m = geardyn.GearModel.seed_study(Omega=0.2, b=0.6)
    return bifurcation_set(m, ("Omega", "b"), BOX, SET_SEEDS,
                           lambda mm: [mm.b + mm.Wm / mm.cos_beta, 0.0], periods=(1, 2))


def _coarse_plane():
    from geardyn.diagram.plane import parameter_plane

    m = geardyn.GearModel.seed_study(Omega=0.2, b=0.6)
    return parameter_plane(m, "Omega", np.round(np.arange(0.2, 2.0001, 0.05), 4), "b",
                           np.round(np.arange(0.1, 0.95, 0.1), 4), grid=(1, 1), transient=300,
                           record=32, lle_periods=50, max_period=16)


def test_curves_lie_on_the_region_boundaries_of_the_brute_force_plane(full_set):
    """On a coarse plane (dOmega = 0.05, db = 0.1, up and down sweeps in Omega) every change of
    the swept attractor between periodic attractors of periods 1 and 2 (and 2 -> 4) has a curve
    of one of the two periods within one cell; without the period-2 curves, or with the plane
    shifted by four cells, some are not explained (the check can fail)."""
    from geardyn.continuation.curves import plane_boundaries

    plane = _coarse_plane()
    rep = plane_boundaries(full_set, plane)
    assert rep["checked"] >= 60, rep
    assert rep["unexplained"] == [], rep["unexplained"]
    assert {c.n for c in full_set} == {1, 2}
    only1 = plane_boundaries([c for c in full_set if c.n == 1], plane)
    assert len(only1["unexplained"]) >= 5
    shifted = plane.assign_coords(Omega=plane["Omega"] + 4 * 0.05)
    assert len(plane_boundaries(full_set, shifted)["unexplained"]) >= 10


def test_bifurcation_set_figure_in_physical_units_over_the_plane(full_set, tmp_path):
    from geardyn.gears import HelicalPair, OperatingPoint
    from geardyn.gears.operating import torque_of_Wm
    from geardyn.plots import save_figure
    from geardyn.plots.curves import plot_curves, plot_curves_physical

    plane = _coarse_plane()
    pair = HelicalPair.seed_table2()
    sc = OperatingPoint(torque_Nm=torque_of_Wm(pair, 0.15, 10.0), speed_rpm=9000.0,
                        backlash_um=12.0, bc_um=10.0).scaling(pair)
    assert sc.Wm == pytest.approx(0.15, rel=1e-9)
    fig = plot_curves_physical(full_set, sc, plane=plane)
    ax = fig.axes[0]
    x0, x1 = ax.get_xlim()
    assert x0 == pytest.approx(float(sc.rpm_of_omega(0.2))) and \
        x1 == pytest.approx(float(sc.rpm_of_omega(2.0)))
    assert ax.get_ylim()[1] == pytest.approx(float(sc.backlash_of_b(1.0)))
    # the GR-SN point drawn where the scaling puts it
    grsn = next(s for c in full_set if c.n == 1 for s in c.special_points if s.kind == "GR-SN")
    pts = {(round(float(ln.get_xdata()[0]), 6), round(float(ln.get_ydata()[0]), 6))
           for ln in ax.lines if len(ln.get_xdata()) == 1}
    assert (round(float(sc.rpm_of_omega(grsn.values["Omega"])), 6),
            round(float(sc.backlash_of_b(grsn.values["b"])), 6)) in pts
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "SN curve, period 2" in labels and "plane: chaotic" in labels
    assert "rpm" in ax.get_xlabel() and "µm" in ax.get_ylabel()
    paths = save_figure(fig, tmp_path / "phys", formats=("png",), dpi=50)
    assert paths[0].stat().st_size > 0
    assert len(plot_curves(full_set, plane=plane).axes[0].images) == 1
    with pytest.raises(TypeError, match="Scaling"):
        plot_curves_physical(full_set, object())


class _Line:
    """A straight vertical 'curve' at Omega = x0 (only what plane_boundaries reads)."""

    def __init__(self, x0, n=1):
        self.params, self.n = ("Omega", "b"), n
        self.values = {"Omega": np.array([x0, x0]), "b": np.array([0.0, 1.0])}


def test_plane_boundaries_on_a_synthetic_plane():
    import xarray as xr

    from geardyn.continuation.curves import plane_boundaries

    x = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    lab = np.array([["1-0-0", "1-0-0", "1-1-0", "1-1-0", "chaotic"]] * 2)
    ds = xr.Dataset({"label_up": (("b", "Omega"), lab), "label_down": (("b", "Omega"), lab)},
                    coords={"b": [0.4, 0.5], "Omega": x},
                    attrs={"x_param": "Omega", "y_param": "b"})
    ok = plane_boundaries([_Line(0.15)], ds)
    assert ok["checked"] == 4 and ok["explained"] == 4 and ok["skipped"] == 4
    # within tol_cells of the segment counts, farther does not; a curve of another period neither
    assert plane_boundaries([_Line(0.02)], ds)["explained"] == 4
    assert len(plane_boundaries([_Line(0.35)], ds, tol_cells=0.4)["unexplained"]) == 4
    assert len(plane_boundaries([_Line(0.15, n=4)], ds)["unexplained"]) == 4
    with pytest.raises(ValueError, match="parameter plane is in"):
        plane_boundaries([_Line(0.15)], ds.assign_attrs(x_param="b", y_param="Omega"))


# -- codimension-2 points against an independent solution; each point once -----------------------
def _ivp_orbit(model, y0, n):
    """``(P^n(y0), M, turning points [(tau, y1)])`` by solve_ivp (DOP853, rtol 1e-13), region by
    region with terminal events on y1 = +-b, the variational equations with the region's
    Jacobian (the force is continuous: identity saltation) and turning points as events of y2:
    independent of geardyn's Taylor tables, kernels and reference module."""
    b, cb, om = model.b, model.cos_beta, model.Omega
    t_end = n * 2 * math.pi / om
    z = np.concatenate((np.asarray(y0, dtype=float), np.eye(2).ravel()))
    region = 2 if z[0] > b else (0 if z[0] < -b else 1)
    tau, turning = 0.0, []
    while tau < t_end:
        s = 0.0 if region == 1 else 1.0
        e = b if region == 2 else (-b if region == 0 else 0.0)

        def rhs(t, z, s=s, e=e):
            k = -s * (1 + model.chi * math.cos(om * t)) * cb
            a = -2 * model.zeta * cb
            return [z[1], model.Wm + model.We * om**2 * math.cos(om * t + model.phi)
                    + a * z[1] + k * (z[0] - e), z[4], z[5], k * z[2] + a * z[4],
                    k * z[3] + a * z[5]]

        events = []
        for bnd, out in ((b, 1 if region == 1 else -1), (-b, -1 if region == 1 else 1)):
            if (bnd > 0 and region in (1, 2)) or (bnd < 0 and region in (0, 1)):
                def hit(t, z, c=bnd):
                    return z[0] - c

                hit.terminal, hit.direction = True, out
                events.append(hit)

        def turn(t, z):
            return z[1]

        events.append(turn)
        sol = solve_ivp(rhs, (tau, t_end), z, method="DOP853", rtol=1e-13, atol=1e-15,
                        events=events, max_step=0.05)
        turning += [(t, zz[0]) for t, zz in zip(sol.t_events[-1], sol.y_events[-1],
                                                strict=True)]
        z, tau = sol.y[:, -1].copy(), sol.t[-1]
        if sol.status == 1:
            bnd = b if z[0] > 0 else -b
            z[0] = bnd
            region = 1 if region != 1 else (2 if bnd > 0 else 0)
    return z[:2], z[2:].reshape(2, 2), turning


def _independent_codim2(model, n, u0, second, surface):
    """Newton (forward differences) on ``[P^n(y) - y, g, det(M -+ I)]`` in
    ``(y1, y2, Omega, b)`` with the solve_ivp orbit: ``g`` the signed distance of the turning
    point nearest the surface ``y1 = surface * b``; ``second`` "fold" or "flip"."""
    u = np.array(u0, dtype=float)
    sign = -1.0 if second == "fold" else 1.0

    def F(u):
        y, M, tps = _ivp_orbit(model.replace(Omega=u[2], b=u[3]), u[:2], n)
        g = min((y1 - surface * u[3] for _, y1 in tps), key=abs)
        return np.array([y[0] - u[0], y[1] - u[1], g, np.linalg.det(M + sign * np.eye(2))])

    u = _newton_fd(F, u, 1e-13)
    return u, float(np.max(np.abs(F(u))))


def _newton_fd(F, u, tol):
    """Newton with a forward-difference Jacobian (step 1e-7) until ``|du| < tol``."""
    for _ in range(8):
        r = F(u)
        jac = np.column_stack([(F(u + 1e-7 * e) - r) / 1e-7 for e in np.eye(len(u))])
        du = np.linalg.solve(jac, -r)
        u = u + du
        if np.max(np.abs(du)) < tol:
            break
    return u


def _assert_independent(model, n, sp, second):
    u, res = _independent_codim2(model, n, [*sp.y0, sp.values["Omega"], sp.values["b"]],
                                 second, math.copysign(1.0, sp.boundary))
    assert res < 1e-12
    assert abs(u[2] - sp.values["Omega"]) <= 1e-9 and abs(u[3] - sp.values["b"]) <= 1e-9, \
        (sp.name, sp.values, u[2:])


def test_codim2_points_match_an_independent_solution(sn_curve, gr_curve, pd_curve, b06):
    """GR-SN on its SN and its GR curve, PD-GR on the PD1 curve: each within 1e-9 of an
    independent solve_ivp solution of its defining system (before: 1.2-2.7e-7 for PD-GR)."""
    m = b06.problem.model
    for curve, kind, second in ((sn_curve, "GR-SN", "fold"), (gr_curve, "GR-SN", "fold"),
                                (pd_curve, "PD-GR", "flip")):
        pts = curve.special(kind)
        assert len(pts) == 1, curve.summary()
        _assert_independent(m, 1, pts[0], second)
        assert "not refined" not in pts[0].note


def _independent_cusp(model, u0, h=1e-3):
    """Newton (forward differences) on ``[P(y) - y, det(M - I), a]`` in ``(y1, y2, Omega, b)``
    with the solve_ivp orbit: ``a = p . B(q, q) / (2 p . q)``, ``q`` / ``p`` the right / left
    null vectors of ``M - I`` (SVD), ``B(q, q) = d/ds M(y + s q) q`` by the four-point central
    difference of the solve_ivp monodromy (``q`` oriented along the first one)."""
    u = np.array(u0, dtype=float)
    ref = []

    def F(u):
        m = model.replace(Omega=u[2], b=u[3])
        y, M, _ = _ivp_orbit(m, u[:2], 1)
        w, _, vt = np.linalg.svd(M - np.eye(2))
        q, p = vt[-1], w[:, -1]
        if not ref:
            ref.append(q)
        q = q if q @ ref[0] > 0 else -q
        Ms = [_ivp_orbit(m, u[:2] + k * h * q, 1)[1] for k in (2, 1, -1, -2)]
        B = (8 * (Ms[1] - Ms[2]) - (Ms[0] - Ms[3])) / (12 * h) @ q
        return np.array([y[0] - u[0], y[1] - u[1], np.linalg.det(M - np.eye(2)),
                         0.5 * (p @ B) / (p @ q)])

    u = _newton_fd(F, u, 1e-12)
    return u, float(np.max(np.abs(F(u)[:3])))


@pytest.mark.slow
def test_cusps_match_an_independent_solution(cusp_curve):
    """Both cusps of the closed SN curve, refined by Newton on the fold's quadratic normal-form
    coefficient, within 1e-9 in both parameters of an independent solve_ivp solution of the
    same defining system (bisected along the curve before)."""
    cps = cusp_curve.special("CP")
    assert len(cps) == 2
    m = cusp_curve.problem.model
    for cp in cps:
        assert "not refined" not in cp.note, cp.note
        u, res = _independent_cusp(m, [*cp.y0, cp.values["Omega"], cp.values["b"]])
        assert res < 1e-11
        assert abs(u[2] - cp.values["Omega"]) <= 1e-9 and abs(u[3] - cp.values["b"]) <= 1e-9, \
            (cp.name, cp.values, u[2:])


def test_period2_pd_grazing_point_matches_an_independent_solution(p2_branch):
    """The period-2 PD-GR (1.1649030, 0.5057958) of the issue, on the PD curve of PD3."""
    sp = [s for s in p2_branch.special_points if s.kind == "PD" and s.located][-1]
    c = geardyn.continuation.curve(p2_branch.problem.model, ("Omega", "b"), sp, bounds=P2_BOX)
    pg = c.special("PD-GR")
    assert len(pg) == 1, c.summary()
    assert pg[0].values["Omega"] == pytest.approx(1.1649030, abs=1e-7)
    _assert_independent(p2_branch.problem.model, 2, pg[0], "flip")


def test_bifurcation_set_numbers_curves_by_rule_and_lists_each_codim2_point_once(full_set):
    from geardyn.continuation.curves import BifurcationSet, curve_key

    keys = [curve_key(c) for c in full_set]
    assert keys == sorted(keys)
    again = BifurcationSet(list(full_set)[::-1])   # whatever order the curves were found in
    assert [id(c) for c in again] == [id(c) for c in full_set]
    assert [(q.name, q.curves) for q in again.codim2] == \
        [(q.name, q.curves) for q in full_set.codim2]
    pts = full_set.codim2
    assert len({q.name for q in pts}) == len(pts)
    for i, a in enumerate(pts):     # no point twice
        for q in pts[i + 1:]:
            assert not (a.kind == q.kind and a.period == q.period and
                        abs(a.values["Omega"] - q.values["Omega"]) < 1e-6 and
                        abs(a.values["b"] - q.values["b"]) < 1e-6), (a, q)
    grsn = [q for q in pts if q.kind == "GR-SN" and q.period == 1]
    assert len(grsn) == 1 and {k for _, k, _ in grsn[0].curves} == {"SN", "GR"}
    pdgr = [q for q in pts if q.kind == "PD-GR" and q.period == 2 and
            abs(q.values["Omega"] - 1.1649030) < 1e-6]
    assert len(pdgr) == 1 and {k for _, k, _ in pdgr[0].curves} == {"PD", "GR"}
    # the same point from its two curves: located to rounding on both
    assert grsn[0].spread < 1e-10 and pdgr[0].spread < 1e-10
    # every end says what happened
    assert not any(r.startswith("step below") for c in full_set for r in c.end_reasons)


def test_gr_curve_labels_do_not_flip_with_the_side_of_the_tracked_grazing(gr_curve):
    """A point of the GR3 curve with its tracked turning point moved 3e-11 to either side of
    y1 = -b (b moved by -+3e-11): beyond the map's own tangency tolerance, so the map counts
    the dip on one side as a back-flank impact; the curve's label rule counts it on neither."""
    from geardyn.continuation.curves import grazing_label_ev

    i = gr_curve.start_index
    om, b = gr_curve.values["Omega"][i], gr_curve.values["b"][i]
    counts, labels = set(), set()
    for db in (-3e-11, 3e-11):
        pr = GearProblem(gr_curve.problem.model.replace(b=b + db), "Omega")
        ev = pr.evaluate(gr_curve.y0[i], om)
        gz = pr.grazing_distances(ev, om)[:, 1]
        k = int(np.argmin(np.abs(gz)))
        counts.add((ev.p, ev.q))
        lab = grazing_label_ev(ev, float(gz[k]), float(ev.turning[k, 0]), 1, -(b + db))
        labels.add((lab.p, lab.q))
    assert len(counts) == 2      # the map's counts differ with the side ...
    assert len(labels) == 1      # ... the label's do not
    assert labels == {min(counts)}


def test_stop_reasons_say_what_happened():
    from geardyn.continuation.curves import stop_reason

    class P:
        min_grazing = 0.5

    opts = CurveOptions()
    r = stop_reason("tangent turned by 0.3 rad", P(), opts)
    assert r.startswith("the curve turns back sharply") and "(step below min_step 1e-06" in r
    assert stop_reason("(Omega, b) = (1, 2) is not admissible: b > 1", P(), opts).startswith(
        "the curve leaves the admissible parameter domain")
    near = P()
    near.min_grazing = 1e-6
    assert "next to a grazing" in stop_reason("Newton did not converge in 12 iterations", near,
                                              opts)

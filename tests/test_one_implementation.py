"""One implementation of each piece that used to exist in several copies (issue 10): the static
equilibrium, the mesh stiffness, period detection, n-p-q labels, the dominant attractor and
save_figure.  Each test pins the shared function and that every former copy now gives its
result."""

from __future__ import annotations

import math

import numpy as np
import pytest

from geardyn import GearModel


# -- static equilibrium ---------------------------------------------------------------------------
@pytest.mark.parametrize("Wm", [0.15, 0.6, 0.0, -0.3])
def test_static_equilibrium_is_the_closed_form_and_a_rest_point(Wm):
    m = GearModel.seed_study(Wm=Wm, b=0.4, beta_deg=21.0)
    w = Wm / math.cos(math.radians(21.0))
    expect = (0.4 + w, 0.0) if Wm >= 0 else (-0.4 + w, 0.0)
    assert m.static_equilibrium == pytest.approx(expect, abs=1e-15)
    # a rest point of the field without excitation (We = 0, constant stiffness chi = 0)
    rest = m.replace(We=0.0, chi=0.0)
    for tau in (0.0, 0.7, 2.0):
        assert np.abs(rest.rhs(tau, np.array(m.static_equilibrium))).max() < 1e-15


@pytest.mark.parametrize("Wm", [0.3, -0.3])
def test_every_start_state_is_the_static_equilibrium(Wm):
    from geardyn.cli.common import default_state
    from geardyn.continuation.study import period_one_start
    from geardyn.gears.outputs import static_state

    m = GearModel.seed_study(Wm=Wm, b=0.2)
    eq = m.static_equilibrium
    assert tuple(default_state(m)) == eq
    assert tuple(period_one_start(m)) == eq
    assert tuple(static_state(m)) == eq


def test_sweeps_start_from_the_static_equilibrium():
    from geardyn.diagram.settings import make_settings

    m = GearModel.seed_study(Wm=-0.2, b=0.3)
    s = make_settings(m, "Omega", np.linspace(1.0, 1.2, 3), ics=np.empty((0, 2)),
                      sweeps=("up", "down"), transient=4, record=4, max_period=2)
    assert s.sweep_start[0] == pytest.approx(m.replace(Omega=1.0).static_equilibrium)
    assert s.sweep_start[1] == pytest.approx(m.replace(Omega=1.2).static_equilibrium)


# -- mesh stiffness -------------------------------------------------------------------------------
def test_mesh_stiffness_is_one_plus_chi_cos_and_the_field_uses_it():
    m = GearModel.seed_study(chi=0.3, Omega=1.7, We=0.0, zeta=0.0, Wm=0.0, b=0.1)
    tau = np.linspace(0.0, 5.0, 11)
    assert m.mesh_stiffness(tau) == pytest.approx(1.0 + 0.3 * np.cos(1.7 * tau), abs=1e-15)
    assert m.mesh_stiffness(0.25) == pytest.approx(1.0 + 0.3 * math.cos(1.7 * 0.25))
    y = np.array([0.6, 0.0])  # in contact: y2' = -kappa cos(beta) (y1 - b)
    for t in tau:
        assert m.rhs(t, y)[1] == pytest.approx(-m.mesh_stiffness(t) * m.cos_beta * 0.5)


# -- period detection -----------------------------------------------------------------------------
def _cycle(n, m, seed=0):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1.0, 1.0, (n, 2))
    return np.vstack([pts[j % n] for j in range(m)])


def test_detect_period_finds_the_smallest_period():
    from geardyn.diagram.classify import PERIOD_TOL, detect_period

    assert PERIOD_TOL == 1e-6
    for n in (1, 2, 3, 5):
        assert detect_period(_cycle(n, 24), max_period=8) == n
    assert detect_period(_cycle(9, 24), max_period=8) == 0
    assert detect_period(np.random.default_rng(3).uniform(size=(30, 2)), max_period=8) == 0


def test_detect_period_at_the_tolerance_boundary():
    from geardyn.diagram.classify import PERIOD_TOL, detect_period

    pts = _cycle(2, 20, seed=1)
    scale = 1.0 + np.abs(pts).max()
    inside = pts.copy()
    inside[7, 0] += 0.9 * PERIOD_TOL * scale
    outside = pts.copy()
    outside[7, 0] += 1.1 * PERIOD_TOL * scale
    assert detect_period(inside, max_period=4) == 2
    assert detect_period(outside, max_period=4) == 0
    # a caller's own tolerance
    assert detect_period(outside, max_period=4, tol=2 * PERIOD_TOL) == 2


def test_detect_period_needs_two_cycles_and_finite_points():
    from geardyn.diagram.classify import detect_period

    assert detect_period(_cycle(3, 5), max_period=8) == 0   # fewer than 2 n points
    assert detect_period(_cycle(3, 6), max_period=8) == 3
    assert detect_period(_cycle(1, 3), max_period=8) == 0   # fewer than 4 points
    bad = _cycle(1, 10)
    bad[4, 1] = np.nan
    assert detect_period(bad, max_period=8) == 0
    with pytest.raises(ValueError, match="max_period"):
        detect_period(_cycle(1, 10), max_period=0)
    with pytest.raises(ValueError, match="points"):
        detect_period(np.zeros(5), max_period=2)


def test_response_and_cli_use_the_shared_period_detection():
    from geardyn.cli.simulate import _period
    from geardyn.gears import response
    from geardyn.gears.outputs import simulate

    pts = _cycle(3, 12)
    assert _period(pts) == 3
    assert _period(_cycle(7, 30) + 0.0) == 7
    for omega, n in ((0.8, 1), (1.2, 4), (1.5, 0)):  # 1.5: chaotic
        r = response(simulate(GearModel.seed_study(Omega=omega), transient=300, periods=24))
        assert r.period == n


# -- labels ---------------------------------------------------------------------------------------
def test_labels_come_from_orbit_label():
    from geardyn.diagram.classify import CHAOTIC, PERIODIC, run_labels
    from geardyn.shooting import model_label, orbit_label

    assert orbit_label(2, 1, 0, True) == "2-1-0"
    assert orbit_label(2, 1, 0, False) == "U2-1-0"
    out = run_labels([2, 0], [1, 0], [3, 0], [PERIODIC, CHAOTIC])
    assert list(out) == [orbit_label(2, 1, 3, True), "chaotic"]

    class Stats:
        def label_counts(self, events):
            return [4, 5]

        def named_counts(self):  # no chatter sequence, no sliding phase
            return (("ch", 0), ("sl", 0))

    assert model_label(GearModel(), 3, Stats(), False) == orbit_label(3, 4, 5, False)


# -- dominant attractor ---------------------------------------------------------------------------
def test_dominant_run_is_the_attractor_of_most_pool_runs():
    from geardyn.diagram.plane import dominant_runs

    kind = np.array(["up", "down", "grid", "grid", "grid", "grid"])
    att = np.array([[0, 0, 1, 1, 0, -1],     # grid: 1 twice, 0 once -> attractor 1, first run 2
                    [2, 2, -1, -1, -1, -1],  # no grid run reached an attractor
                    [0, 1, 0, 1, 1, 0]])     # a tie 0/1 -> the lower index, first run 0
    run, frac = dominant_runs(att, kind)
    assert list(run) == [2, -1, 0]
    assert frac[0] == 2 / 4 and math.isnan(frac[1]) and frac[2] == 2 / 4
    # no grid runs: the sweeps are the pool
    run, frac = dominant_runs(att[:, :2], kind[:2])
    assert list(run) == [0, 0, 0] and list(frac) == [1.0, 1.0, 0.5]


# -- save_figure ----------------------------------------------------------------------------------
class _FailingFigure:
    """Writes a partial file, then fails (as savefig does on a full disk)."""

    def savefig(self, path, **kw):
        with open(path, "wb") as fh:
            fh.write(b"partial")
        raise OSError("disk full")


def test_save_figure_is_one_atomic_function(tmp_path):
    import geardyn.plots.basins as pb
    import geardyn.plots.diagram as pd
    from geardyn.plots import save_figure

    assert pd.save_figure is save_figure
    target = tmp_path / "basins_Omega_0.61.png"
    target.write_bytes(b"old")
    for saver in (pb.save_figure, save_figure):
        with pytest.raises(OSError, match="disk full"):
            saver(_FailingFigure(), tmp_path / "basins_Omega_0.61", formats=("png",))
        assert target.read_bytes() == b"old"
        assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]


def test_save_figure_names_and_formats(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from geardyn.plots import save_figure

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    paths = save_figure(fig, tmp_path / "sub" / "fig_b0.6.png", formats=("png", "svg"), dpi=50)
    plt.close(fig)
    assert [p.name for p in paths] == ["fig_b0.6.png", "fig_b0.6.svg"]
    assert all(p.stat().st_size > 0 for p in paths)

"""Figures a researcher can read: Figure 1 names its chaos shading, the exponent's unit and the
grid runs; Figure 2 places its special-point labels without overlaps and carries a marker key."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402

from geardyn import GearModel, bifurcation_diagram  # noqa: E402
from geardyn.plots.branch import MARKER_KEY, plot_branches  # noqa: E402
from geardyn.plots.diagram import plot_diagram  # noqa: E402


@pytest.fixture(scope="module")
def chaotic_diagram():
    """A small diagram across the onset of chaos of the preset (b = 0.6, phi = pi)."""
    m = GearModel.seed_study()
    return bifurcation_diagram(m, "Omega", np.linspace(1.2, 1.6, 9), grid=(2, 2),
                               transient=60, record=32, lle_periods=80, max_period=16)


def _legend_texts(fig) -> list[str]:
    out = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is not None:
            out += [t.get_text() for t in leg.get_texts()]
    out += [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    return out


def test_figure1_legend_names_shading_grid_runs_and_sweeps(chaotic_diagram):
    assert (chaotic_diagram["motion"].values == "chaotic").any()
    fig = plot_diagram(chaotic_diagram)
    texts = _legend_texts(fig)
    assert any("grid" in t for t in texts), texts
    assert any("up sweep" in t for t in texts) and any("down sweep" in t for t in texts)
    # the shading entry says which runs count (the sweeps, as in the claims)
    shade = [t for t in texts if "chaotic" in t]
    assert shade and all(("sweep" in t) or ("grid" in t) for t in shade), shade


def test_figure1_shades_grid_only_chaos_apart(chaotic_diagram):
    """Chaos found only by grid runs is shaded differently and named so: the claims count
    the sweeps, and the figure must not claim more."""
    ds = chaotic_diagram.copy(deep=True)
    mot = ds["motion"].values.copy()
    kind = ds["kind"].values
    sweep = (kind == "up") | (kind == "down")
    mot[:, sweep] = "periodic"
    mot[:, ~sweep] = "chaotic"
    ds["motion"] = (ds["motion"].dims, mot)
    texts = _legend_texts(plot_diagram(ds))
    assert "chaotic on grid runs only" in texts, texts
    assert not any("chaotic on a sweep" in t for t in texts), texts


def test_figure1_exponent_axis_has_its_unit(chaotic_diagram):
    fig = plot_diagram(chaotic_diagram)
    ylabels = [ax.get_ylabel() for ax in fig.axes]
    le = next(y for y in ylabels if "Lyapunov" in y or "LE" in y)
    assert "per" in le and "tau" in le, le


def test_figure1_grid_runs_are_visible(chaotic_diagram):
    """The grid runs' Poincare points are drawn opaque enough and large enough to be seen:
    in the rendered top panel, at the values where only grid runs are plotted (sweeps removed),
    a visible share of pixels is grey."""
    ds = chaotic_diagram.copy(deep=True)
    kind = ds["kind"].values
    y1 = ds["y1"].values.copy()
    y1[:, kind != "grid", :] = np.nan  # grid runs only
    ds["y1"] = (ds["y1"].dims, y1)
    for raster in (False, True):
        fig = plot_diagram(ds, raster=raster, shade_chaos=False)
        FigureCanvasAgg(fig).draw()
        img = np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(float) / 255
        ax = fig.axes[0]
        x0, y0, x1, y1_ = ax.get_window_extent().extents.astype(int)
        h = img.shape[0]
        panel = img[h - y1_ + 2:h - y0 - 2, x0 + 2:x1 - 2]
        grey = (panel.max(axis=2) < 0.75) & (np.ptp(panel, axis=2) < 0.08)
        assert grey.mean() > 0.004, (raster, grey.mean())


# -- Figure 2 -------------------------------------------------------------------------------------
def _fake_branch(n, x, y, points, labels):
    """A branch as plot_branch reads it: parameter, amplitude, stability, labels, special
    points (value, kind, name, orbit.y1_max)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    labels = np.asarray(labels)
    sps = [SimpleNamespace(value=v, kind=k, name=nm, orbit=SimpleNamespace(y1_max=yy),
                           y0=np.array([yy, 0.0]), index=0) for v, yy, k, nm in points]
    return SimpleNamespace(
        n=n, param=x, param_name="Omega", label=labels,
        stable=np.array([not str(lab).startswith("U") for lab in labels]),
        special_points=sps, amplitude=lambda measure="y1_max": y,
        segments=lambda: [(i0, i1, str(labels[i0])) for i0, i1 in _runs(labels)])


def _runs(labels):
    out, s = [], 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[s]:
            out.append((s, i - 1))
            s = i
    return out


def _crowded_branches():
    """A period-1 branch and a period-2 branch with twelve special points within 0.02 in
    Omega and 0.05 in y (like the PD cascade near Omega = 1.1 and 1.85 of Figure 2)."""
    x = np.linspace(1.0, 1.4, 81)
    y = 1.2 + 0.1 * np.sin(6 * x)
    lab1 = np.where(x < 1.1, "1-1-0", np.where(x < 1.2, "U1-1-0", "1-1-1"))
    kinds = ["SN", "PD", "GR", "GR-SN", "SN", "PD"]
    p1 = [(1.10 + 0.003 * k, 1.2 + 0.008 * k, kinds[k], f"{kinds[k]}{k + 1}")
          for k in range(6)]
    lab2 = np.where(x < 1.15, "2-1-0", "U2-1-1")
    p2 = [(1.105 + 0.003 * k, 1.21 + 0.008 * k, kinds[k], f"{kinds[k]}{k + 1}")
          for k in range(6)]
    return [_fake_branch(1, x, y, p1, lab1), _fake_branch(2, x, y + 0.01, p2, lab2)]


def _label_boxes(fig, ax=None):
    ax = fig.axes[0] if ax is None else ax
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return [(t.get_text(), t.get_window_extent(r)) for t in ax.texts if t.get_visible()
            and t.get_text()]


def _overlaps(boxes):
    bad = []
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i][1], boxes[j][1]
            if a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1:
                bad.append((boxes[i][0], boxes[j][0]))
    return bad


def test_figure2_special_point_labels_do_not_overlap():
    brs = _crowded_branches()
    fig = plot_branches(brs, title="crowded")
    boxes = _label_boxes(fig)
    insets = fig.axes[0].child_axes
    inner = [b for inset in insets for b in _label_boxes(fig, inset)]
    names = [t for t, _ in boxes + inner]
    # every special point is named, on the plot, in its magnified inset or in the side table
    side = "\n".join(t.get_text() for t in fig.texts)
    for k, br in enumerate(brs):
        for sp in br.special_points:
            name = sp.name if k == 0 else f"P{br.n}:{sp.name}"
            assert any(name in t for t in names) or name in side, name
    assert _overlaps(boxes) == []
    assert _overlaps(inner) == []
    r = fig.canvas.get_renderer()
    for inset in insets:  # no label of the main axes under an inset
        assert _overlaps(boxes + [("inset", inset.get_tightbbox(r))]) == []


def test_figure2_magnifies_a_crowded_cluster():
    """Twelve special points within 0.02 x 0.05 (the PD cascade near Omega 1.85 of Figure 2):
    an inset draws them again over their own box, and names them there."""
    brs = _crowded_branches()
    fig = plot_branches(brs)
    (inset,) = fig.axes[0].child_axes
    (x0, x1), (y0, y1) = inset.get_xlim(), inset.get_ylim()
    main = fig.axes[0]
    assert (x1 - x0) < 0.5 * np.ptp(main.get_xlim())  # magnified
    named = {t.get_text() for t in inset.texts}
    for k, br in enumerate(brs):
        for sp in br.special_points:
            name = sp.name if k == 0 else f"P{br.n}:{sp.name}"
            if name in named:
                assert x0 <= sp.value <= x1 and y0 <= sp.orbit.y1_max <= y1, name
    assert len(named) >= 5
    assert not named & {t.get_text() for t in main.texts}  # each name once


def test_figure2_without_a_crowd_has_no_inset():
    x = np.linspace(0.5, 2.0, 61)
    br = _fake_branch(1, x, 1.0 + 0.2 * x, [(0.8, 1.16, "SN", "SN1"), (1.6, 1.32, "PD", "PD1")],
                      np.full(len(x), "1-1-0"))
    assert plot_branches([br]).axes[0].child_axes == []


def test_figure2_labels_of_a_real_branch_do_not_overlap(tmp_path_factory):
    """The tiny study's continuation (b = 0.6, periods <= 2): SN4 and GR1 once overlapped."""
    from geardyn.continuation import Branch
    from support.studies import reference_run

    run = reference_run(tmp_path_factory)
    d = run / "parts" / "continuation_b0.6"
    brs = [Branch.load(p) for p in sorted(d.glob("branch_*.zarr"))]
    fig = plot_branches(brs)
    assert _overlaps(_label_boxes(fig)) == []


def test_figure2_has_the_marker_key():
    fig = plot_branches(_crowded_branches())
    texts = _legend_texts(fig)
    for kind, symbol in (("SN", "\u25cb"), ("PD", "\u25a1"), ("GR", "\u25b3"),
                         ("GR-SN", "\u2605")):
        assert MARKER_KEY[kind][1] == symbol
        assert any(t.startswith(f"{kind} ") for t in texts), (kind, texts)

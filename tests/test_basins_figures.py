"""Basin figures a reader can use: distinct colours, labelled attractors, tracked names (#11)."""

import itertools

import numpy as np

import geardyn.basins as gb
from geardyn import GearModel
from geardyn.plots.basins import basin_figure, evolution_figure, label_colour, tracked_name


def test_seed_labels_have_distinguishable_colours():
    labels = ["1-0-0", "1-1-1", "1-1-0", "2-1-0", "2-2-0", "2-1-1", "2-2-1", "4-2-0", "4-3-0",
              "4-4-0", "chaos"]
    for a, b in itertools.combinations(labels, 2):
        d = np.linalg.norm(np.subtract(label_colour(a), label_colour(b)))
        assert d > 0.25, (a, b, d)


def test_evolution_b_names_the_labels_the_tracked_attractor_has():
    m = GearModel.seed_study(b=0.6)
    cont = gb.basin_continuation(m, "Omega", [1.20, 1.22, 1.24], resolution=(40, 40))
    fig, _ = evolution_figure(cont.results, None, continuation=cont, manifolds=False)
    legend = [t.get_text() for t in fig.axes[-1].get_legend().get_texts()]
    for j in range(len(cont.names)):
        if not np.any(cont.fractions[:, j] > 0):
            continue
        name = tracked_name(cont, j)
        assert name in legend
        for row in cont.labels:  # every label the attractor has is in its name
            if row[j]:
                assert row[j] in name, (row[j], name)


def test_basin_figure_labels_every_attractor_and_saddle():
    m = GearModel.seed_study(b=0.6, Omega=0.61)
    r = gb.basins(m, gb.DEFAULT_WINDOW, (40, 40), manifolds=False)
    fig, _ = basin_figure(r)
    texts = {t.get_text() for t in fig.axes[0].texts}
    for a in r.attractors:
        if a.n_cells:
            assert a.label in texts
    for s in r.saddles:
        assert s.label in texts


def test_basin_figure_labels_do_not_overlap_and_the_markers_have_a_legend():
    """Interval A at Omega = 0.61: the saddle U1-1-1 lies beside the attractor 1-1-0, whose
    labels once overlapped; the legend names the markers after the basins."""
    m = GearModel.seed_study(b=0.6, Omega=0.61)
    r = gb.basins(m, gb.DEFAULT_WINDOW, (40, 40), manifolds=False)
    fig, _ = basin_figure(r)
    ax = fig.axes[0]
    fig.canvas.draw()
    rend = fig.canvas.get_renderer()
    boxes = [(t.get_text(), t.get_window_extent(rend)) for t in ax.texts if t.get_text()]
    assert len(boxes) >= len(r.saddles) + 1
    for (na, a), (nb, b) in itertools.combinations(boxes, 2):
        assert not (a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1), (na, nb)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "saddle orbit" in legend and "periodic attractor (section points)" in legend
    assert "stable manifold" not in legend  # none drawn

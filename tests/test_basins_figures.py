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

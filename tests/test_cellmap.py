"""``geardyn.kernels.cellmap.cell_images``: the cell of another grid that each cell centre's image
lies in, against the full map (``strobe``) followed period by period in Python."""

import numpy as np

import geardyn
from geardyn.basins.grid import Grid
from geardyn.basins.maps import cell_images
from geardyn.kernels.cellmap import cell_images as cell_images_kernel


def _reference(model, source, grid, bound, exterior):
    """Each source centre mapped with ``geardyn.strobe`` one period, then up to ``exterior``
    more while it lies outside ``grid``: its cell, ``N`` outside, ``N + 1`` diverged."""
    n = grid.n_cells
    out = np.full(source.n_cells, n, dtype=np.int64)
    x = source.centres()
    todo = np.arange(source.n_cells)
    for _ in range(exterior + 1):
        res = geardyn.strobe(model, x[todo], periods=1, bound=bound)
        x[todo] = res.y
        div = res.status != 0
        out[todo[div]] = n + 1
        c = grid.locate(res.y)
        hit = (c >= 0) & ~div
        out[todo[hit]] = c[hit]
        todo = todo[~hit & ~div]
        if not len(todo):
            break
    return out


def test_cell_images_of_a_window_in_a_larger_grid():
    model = geardyn.GearModel(b=0.6, Omega=1.22, phi=np.pi)
    source = Grid.make(((-2.0, 3.0), (-3.0, 3.0)), (23, 19))
    # a smaller, shifted target grid: many images fall outside and re-enter or stay out
    grid = Grid.make(((-1.3, 2.1), (-2.2, 1.7)), (31, 29))
    for exterior in (0, 3):
        got = cell_images(model, source, grid, 1e6, exterior)
        ref = _reference(model, source, grid, 1e6, exterior)
        np.testing.assert_array_equal(got, ref)
        assert np.any(got == grid.n_cells) and np.any(got < grid.n_cells)
    # a small bound: trajectories that leave it are diverged (N + 1)
    got = cell_images_kernel(*geardyn.stroboscopic.propagators(model).args, *source.kernel_args,
                             *grid.kernel_args, 2.0, 0)
    ref = _reference(model, source, grid, 2.0, 0)
    np.testing.assert_array_equal(got, ref)
    assert np.any(got == grid.n_cells + 1)

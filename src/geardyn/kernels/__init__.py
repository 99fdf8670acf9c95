"""Numba-compiled kernels: plain arrays and scalars in, plain arrays out.

Nothing in this package knows about dataclasses, xarray or files; the orchestration layers
(``geardyn.stroboscopic``, ``geardyn.shooting``, continuation, diagrams, basins) call these.
"""

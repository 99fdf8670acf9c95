"""Compiled kernels of the generic piecewise-linear flow (any state dimension d, any number of
switching surfaces, impact laws with sticking).

Plain arrays in, plain arrays out; the model's description (``geardyn.models.Description``)
is turned into the kernel tuple by ``geardyn.flow``.  These kernels call helpers of the parent
``geardyn.kernels`` package, so the stale-cache guard below digests both folders and drops this
folder's cached machine code when either changed.
"""

from pathlib import Path

from .. import _drop_stale_numba_cache

_drop_stale_numba_cache(Path(__file__).parent, extra=(Path(__file__).parent.parent,))

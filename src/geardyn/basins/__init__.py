"""Basins of attraction by cell mapping and recurrence, with the saddles that shape them.

``geardyn.basins(model, window, resolution, method="scm" | "recurrence")`` (this package is
callable: it forwards to ``geardyn.basins.basins``) returns a ``BasinResult``.  The building
blocks:

* ``mappers``: ``AttractorMapper`` (initial condition -> attractor label) with the
  ``SCMMapper`` and ``RecurrenceMapper`` implementations;
* ``attractors``: ``AttractorRegistry`` (identification with the true map and shooting);
* ``saddles`` / ``manifolds``: saddle orbits and their stable manifolds (inverse-map Newton);
* ``measures``: fractions with binomial errors, basin entropy, uncertainty exponent;
* ``continuation``: basin fractions along a parameter with attractor matching;
* ``study``: the seed-study basin census (``run_basin_study``).
"""

import sys
import types

from .attractors import DIVERGED, SINK, UNRESOLVED, Attractor, AttractorRegistry
from .continuation import BasinContinuation, basin_continuation
from .core import DEFAULT_WINDOW, basins
from .grid import Grid, check_resolution, check_window
from .manifolds import stable_branch, stable_manifold, stable_manifolds
from .mappers import AttractorMapper, RecurrenceMapper, SCMMapper, make_mapper
from .measures import UncertaintyResult, basin_entropy, fractions, uncertainty_exponent
from .result import BasinResult
from .saddles import Saddle, find_saddles
from .slice import SliceBasins, slice_basins

__all__ = [
    "SliceBasins",
    "slice_basins",
    "DEFAULT_WINDOW",
    "DIVERGED",
    "SINK",
    "UNRESOLVED",
    "Attractor",
    "AttractorMapper",
    "AttractorRegistry",
    "BasinContinuation",
    "BasinResult",
    "Grid",
    "RecurrenceMapper",
    "SCMMapper",
    "Saddle",
    "UncertaintyResult",
    "basin_continuation",
    "basin_entropy",
    "basins",
    "check_resolution",
    "check_window",
    "find_saddles",
    "fractions",
    "make_mapper",
    "stable_branch",
    "stable_manifold",
    "stable_manifolds",
    "uncertainty_exponent",
]


class _CallableModule(types.ModuleType):
    """Lets ``geardyn.basins(...)`` call the function while ``geardyn.basins.study`` etc.
    stay importable submodules (a plain function would be replaced by the package object
    as soon as any submodule is imported)."""

    def __call__(self, *args, **kwargs):
        return basins(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

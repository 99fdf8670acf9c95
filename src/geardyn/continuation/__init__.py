"""Continuation of periodic orbits through SN, PD, NS, grazing and grazing-saddle-node points.

``geardyn.continuation(model, param, start, stop, ...)`` (this module is callable) follows the
n-periodic orbits of any model (or any ``MapProblem``) in one parameter and returns a
``Branch``; ``follow_cascade(branch)`` follows the branches born at its period doublings;
``restart(branch, index, stop)`` continues again from a point.
``geardyn.continuation.curve(model, (p1, p2), special_point, bounds)`` follows the
codimension-1 curve of a special point in two parameters and returns a ``Curve``.

Modules: ``problem`` (the maps), ``options`` (``ContinuationOptions``, ``CurveOptions``),
``steps`` (the step control), ``points`` (corrected points, Newton corrector), ``events``
(detection and location), ``algorithm`` (the predictor-corrector loop), ``front`` (the
one-parameter front end), ``switching`` (PD branch switching, cascades), ``branch`` (the
``Branch`` data), ``stored`` (save/load frame), ``table`` (bifurcation tables),
``sensitivity`` (d value / d p of located events), ``curves`` (two-parameter curves,
bifurcation sets), ``study`` (the seed's Figure-2 study).
"""

from __future__ import annotations

import sys
import types

from . import study as study
from .algorithm import restart
from .branch import Branch, BranchPoint, SpecialPoint
from .curves import (
    BifurcationSet,
    Curve,
    CurveSpecialPoint,
    bifurcation_set,
    curve,
    load_curve,
    plane_boundaries,
)
from .front import continuation, load_branch
from .options import ContinuationOptions, CurveOptions
from .problem import (
    FixedPoint,
    GearProblem,
    LinearForcedProblem,
    MapEvaluation,
    MapProblem,
    ModelProblem,
    problem_for,
)
from .sensitivity import EventSensitivity, sensitivities
from .switching import CascadeResult, follow_cascade, switch_at_pd
from .table import bifurcation_table, format_table, save_table

__all__ = [
    "BifurcationSet",
    "Branch",
    "BranchPoint",
    "CascadeResult",
    "Curve",
    "CurveOptions",
    "CurveSpecialPoint",
    "ContinuationOptions",
    "EventSensitivity",
    "FixedPoint",
    "GearProblem",
    "ModelProblem",
    "problem_for",
    "LinearForcedProblem",
    "MapEvaluation",
    "MapProblem",
    "SpecialPoint",
    "bifurcation_set",
    "bifurcation_table",
    "continuation",
    "curve",
    "follow_cascade",
    "format_table",
    "load_branch",
    "load_curve",
    "plane_boundaries",
    "restart",
    "save_table",
    "sensitivities",
    "switch_at_pd",
]


class _CallableModule(types.ModuleType):
    """Lets ``geardyn.continuation(...)`` call ``continuation`` while the package stays a module
    (``geardyn.continuation.study``, ``.problem``, ... remain importable attributes)."""

    def __call__(self, *args, **kwargs):
        return continuation(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

"""Continuation of periodic orbits through SN, PD, NS, grazing and grazing-saddle-node points.

``geardyn.continuation(model, param, start, stop, ...)`` (this module is callable) follows the
n-periodic orbits of any model (or any ``MapProblem``) in one parameter and returns a
``Branch``; ``follow_cascade(branch)`` follows the branches born at its period doublings.

Modules: ``problem`` (the maps), ``options`` (``ContinuationOptions``), ``points`` (corrected
points, Newton corrector), ``events`` (detection and location), ``algorithm`` (the
predictor-corrector loop), ``switching`` (PD branch switching, cascades), ``branch`` (the
``Branch`` data, save/load), ``table`` (bifurcation tables), ``sensitivity`` (d value / d p of
located events), ``study`` (the seed's Figure-2 study).
"""

from __future__ import annotations

import math
import numbers
import sys
import types

import numpy as np

from .. import _checks, limits
from ..models.base import PiecewiseLinearModel
from ..shooting import ModelOrbit, PeriodicOrbit, shoot
from . import study as study
from .algorithm import continue_problem
from .branch import Branch, BranchPoint, SpecialPoint
from .curves import Curve, CurveOptions, CurveSpecialPoint, load_curve
from .options import ContinuationOptions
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
    "bifurcation_table",
    "continuation",
    "follow_cascade",
    "format_table",
    "load_branch",
    "load_curve",
    "save_table",
    "sensitivities",
    "switch_at_pd",
]


def continuation(model, param, start, stop=None, *, period: int | None = None,
                 direction: int | None = None, bounds=None, options=None, kind=None,
                 **overrides):
    """Follow a branch of n-periodic orbits in the parameter ``param`` from ``start`` to ``stop``.

    With ``param`` a pair ``(p1, p2)`` (``start`` a located SN / PD / GR / GR-SN
    ``SpecialPoint`` of a branch in ``p1``; ``bounds`` a dict of both parameters' intervals;
    ``kind`` picks "SN" or "GR" at a GR-SN start; ``options`` a ``CurveOptions``) it follows the
    codimension-1 curve of ``start.kind`` in both directions and returns a ``Curve``
    (``geardyn.continuation.curves``).

    Parameters
    ----------
    model : a ``GearModel`` or any ``geardyn.models.PiecewiseLinearModel`` (its parameter
        ``param`` is continued; grazing is located per switching surface) or a ``MapProblem``
        (then ``param`` may be None or must equal ``problem.param``).
    param : the parameter name ("Omega", "b", "Wm", "We", "zeta", "chi", "phi", "beta_deg").
    start : a converged ``PeriodicOrbit`` (its model sets the start value); a state guess (shot
        at ``model``); a ``BranchPoint`` (``branch.point(i)``, restart); or a PD
        ``SpecialPoint`` (branch switching: the period-2n branch born there).
    stop : the final parameter value.  The branch ends there, at ``bounds`` (default: the
        interval between the start value and ``stop``), when it merges into a lower-period
        branch, closes, or cannot go on (reason in ``branch.end_reason``).
    period : n (default: the start orbit's period, or 1 for a guess).
    direction : +1 / -1 (default: towards ``stop``; an inconsistent one is an error).
    options : ``ContinuationOptions``; keywords override single fields (``step=1e-3``, ...).
    """
    if isinstance(param, tuple | list):
        return _curve(model, param, start, stop, period, direction, bounds, options, kind,
                      overrides)
    if kind is not None:
        raise ValueError("kind is only for a two-parameter continuation (param a pair)")
    if stop is None:
        raise TypeError("continuation in one parameter needs stop (the final parameter value)")
    if isinstance(model, MapProblem):
        problem = model
        if param is not None and param != problem.param:
            raise ValueError(f"param {param!r} differs from the problem's parameter "
                             f"{problem.param!r}")
        if period is not None and int(period) != problem.period:
            problem = problem.with_period(int(period))
    elif isinstance(model, PiecewiseLinearModel):
        problem = None
    else:
        raise TypeError(f"model must be a geardyn.models.PiecewiseLinearModel (GearModel or any "
                        f"other model) or a MapProblem, got {type(model).__name__}")

    if isinstance(start, SpecialPoint):
        if problem is None:
            problem = problem_for(model, param, start.period)
        if start.param != problem.param:
            raise ValueError(f"the special point belongs to a branch in {start.param!r}, "
                             f"not {problem.param!r}")
        if start.kind == "PD":
            if direction is not None:
                raise ValueError("direction cannot be set when switching at a PD point: the "
                                 "period-2n branch leaves it in the direction it has")
            _check_resources(problem, start.value, stop)
            return switch_at_pd(problem.at(start.value), start, stop, bounds=bounds,
                                options=options, **overrides)
        start = BranchPoint(start.value, start.y0, start.period,
                            np.full(problem.dim + 1, np.nan), start.param, problem)
    if isinstance(start, PeriodicOrbit | ModelOrbit):
        if not start.converged:
            raise ValueError(f"the start orbit is not converged ({start.message!r}, residual "
                             f"{start.residual:.3g}); shoot it again or pass a guess")
        if period is not None and int(period) != start.period:
            raise ValueError(f"period = {period} contradicts the start orbit's period "
                             f"{start.period}")
        if problem is None:
            diff = [f for f in type(model).__dataclass_fields__
                    if f != param and getattr(model, f) != getattr(start.model, f)]
            if diff:
                raise ValueError(f"the start orbit's model differs from model in {diff}; only "
                                 f"the continued parameter {param!r} may differ")
            problem = problem_for(start.model, param, start.period)
        start = BranchPoint(float(getattr(start.model, problem.param)), start.y0, start.period,
                            np.full(problem.dim + 1, np.nan), problem.param, problem)
    elif isinstance(start, BranchPoint):
        if problem is None:
            problem = problem_for(model, param, start.period)
        if start.param != problem.param:
            raise ValueError(f"the branch point belongs to a branch in {start.param!r}, "
                             f"not {problem.param!r}")
    else:
        if isinstance(start, str | bytes) or start is None:
            raise TypeError(f"start must be a PeriodicOrbit, a state, a BranchPoint or a PD "
                            f"SpecialPoint, got {start!r}")
        arr = _checks.as_float_array(start, "start", "a PeriodicOrbit, a state, a BranchPoint "
                                                     "or a PD SpecialPoint")
        if problem is None:
            problem = problem_for(model, param, 1 if period is None else period)
        if arr.shape != (problem.dim,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"a start state must be {problem.dim} finite numbers, got "
                             f"{start!r}")
        start = _shoot_start(problem, arr)
    _check_resources(problem, start.value, stop)
    return continue_problem(problem.at(start.value) if isinstance(start, BranchPoint) else
                            problem, start, stop, direction=direction, bounds=bounds,
                            options=options, **overrides)


def _curve(model, params, start, stop, period, direction, bounds, options, kind, overrides):
    """The two-parameter front end (see ``continuation``)."""
    from .curves import curve_from_special_point

    params = tuple(params)
    if len(params) != 2 or not all(isinstance(p, str) for p in params):
        raise ValueError(f"param must be one name or a pair of two parameter names, got "
                         f"{params!r}")
    if params[0] == params[1]:
        raise ValueError(f"the two parameters of a curve must differ, got {params!r}")
    for name, v in (("stop", stop), ("period", period), ("direction", direction)):
        if v is not None:
            raise ValueError(f"{name} does not apply to a two-parameter continuation (the curve "
                             f"is followed both ways to the edge of bounds)")
    if overrides:
        raise TypeError(f"unknown keyword(s) {sorted(overrides)} for a two-parameter "
                        f"continuation; pass options=CurveOptions(...)")
    if not isinstance(model, MapProblem | PiecewiseLinearModel):
        raise TypeError(f"model must be a geardyn.models.PiecewiseLinearModel or a "
                        f"MapProblem, got {type(model).__name__}")
    if not isinstance(start, SpecialPoint):
        raise TypeError(f"start of a two-parameter continuation must be a located "
                        f"SpecialPoint of a one-parameter branch, got {type(start).__name__}")
    if isinstance(model, MapProblem):
        problem = model
    elif isinstance(start.problem, MapProblem) and getattr(start.problem, "model", None) \
            is not None and type(start.problem.model) is type(model):
        problem = start.problem      # the branch's own problem (its model at the start)
    else:
        problem = problem_for(model, params[0], start.period)
    return curve_from_special_point(problem, params, start, bounds, kind=kind, options=options)


def _check_resources(problem, value, stop) -> None:
    """Refuse, before the branch starts, a range whose propagators exceed ``geardyn.limits``
    (the lowest Omega of the range has the most steps per period)."""
    if isinstance(problem, GearProblem) and problem.param == "Omega" and \
            isinstance(stop, numbers.Real) and math.isfinite(float(stop)) and float(stop) > 0:
        limits.check_range(problem.model, problem.param, [float(value), float(stop)],
                           f"the continuation in {problem.param} to {float(stop):g}")


def _shoot_start(problem: MapProblem, guess: np.ndarray) -> BranchPoint:
    """Converge a guess at the problem's parameter (damped shooting for the gear model)."""
    if isinstance(problem, GearProblem | ModelProblem):
        orb = shoot(problem.model, guess, period=problem.period)
        if not orb.converged:
            raise ValueError(f"the start guess {guess.tolist()} did not converge to a "
                             f"{problem.period}-periodic orbit at {problem.param} = "
                             f"{problem.value!r}: {orb.message}")
        y0 = orb.y0
    else:
        y0 = guess
    return BranchPoint(problem.value, y0, problem.period, np.full(problem.dim + 1, np.nan),
                       problem.param, problem)


def load_branch(path) -> Branch:
    """Read a branch saved by ``Branch.save``."""
    return Branch.load(path)


class _CallableModule(types.ModuleType):
    """Lets ``geardyn.continuation(...)`` call ``continuation`` while the package stays a module
    (``geardyn.continuation.study``, ``.problem``, ... remain importable attributes)."""

    def __call__(self, *args, **kwargs):
        return continuation(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

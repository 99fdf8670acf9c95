"""The front end of one-parameter continuation: ``continuation(model, param, start, stop)``."""

from __future__ import annotations

import math
import numbers

import numpy as np

from .. import _checks, limits
from ..models.base import PiecewiseLinearModel
from ..shooting import ModelOrbit, PeriodicOrbit, shoot
from .algorithm import continue_problem
from .branch import Branch, BranchPoint, SpecialPoint
from .problem import GearProblem, MapProblem, ModelProblem, problem_for
from .switching import switch_at_pd


def continuation(model, param, start, stop=None, *, period: int | None = None,
                 direction: int | None = None, bounds=None, options=None,
                 **overrides) -> Branch:
    """Follow a branch of n-periodic orbits in the parameter ``param`` from ``start`` to ``stop``.

    The fixed points of ``P^n(y; mu) = y`` are followed by pseudo-arclength
    (``geardyn.continuation.algorithm``); the two-parameter curves of its special points are
    ``geardyn.continuation.curve``.

    Parameters
    ----------
    model : PiecewiseLinearModel or MapProblem
        A ``GearModel`` or any model of ``geardyn.models`` (its parameter ``param`` is
        continued; grazing is located per switching surface), or a ``MapProblem`` (then
        ``param`` may be None or must equal ``problem.param``).
    param : str
        The parameter name ("Omega", "b", "Wm", ... or any float field of the model).
    start : PeriodicOrbit, array_like, BranchPoint or SpecialPoint
        A converged orbit (its model sets the start value); a state guess (shot at
        ``model``); a ``BranchPoint`` (``branch.point(i)``, restart); or a PD ``SpecialPoint``
        (branch switching: the period-2n branch born there).
    stop : float
        The final parameter value.  The branch ends there, at ``bounds``, when it merges into
        a lower-period branch, closes, or cannot go on (reason in ``branch.end_reason``).
    period : int, optional
        n (default: the start orbit's period, or 1 for a guess).
    direction : int, optional
        +1 / -1 (default: towards ``stop``; an inconsistent one is an error).
    bounds : tuple of float, optional
        The parameter interval (default: between the start value and ``stop``).
    options : ContinuationOptions, optional
        The algorithm's options.
    **overrides
        Single fields of the options (``step=1e-3``, ``detect=("SN", "PD")``, ...).

    Returns
    -------
    Branch

    Raises
    ------
    TypeError, ValueError
        A bad model, parameter, start, stop, direction or option (the message names the rule);
        a pair of parameters (two-parameter curves are ``geardyn.continuation.curve``).

    Examples
    --------
    >>> import geardyn
    >>> m = geardyn.GearModel.seed_study(Omega=0.5)
    >>> br = geardyn.continuation(m, "Omega", m.static_equilibrium, 0.75)
    >>> br.end_reason, sum(sp.kind in ("SN", "GR-SN") for sp in br.special_points)
    ('reached stop (Omega = 0.75)', 4)
    """
    if isinstance(param, tuple | list):
        raise TypeError(f"param {tuple(param)!r} is a pair: two-parameter curves are "
                        f"geardyn.continuation.curve(model, params, special_point, bounds)")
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
        problem = _problem_of(problem, model, param, start, "special point")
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
        problem = _problem_of(problem, model, param, start, "branch point")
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


def _problem_of(problem, model, param, start, what: str) -> MapProblem:
    """The problem of a start point of a branch (its period; ``problem`` when given), which
    must be in the branch's parameter."""
    if problem is None:
        problem = problem_for(model, param, start.period)
    if start.param != problem.param:
        raise ValueError(f"the {what} belongs to a branch in {start.param!r}, "
                         f"not {problem.param!r}")
    return problem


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

"""The front end of two-parameter continuation: the curve through a located special point."""

from __future__ import annotations

import math

import numpy as np

from ...models.base import PiecewiseLinearModel
from ..branch import SpecialPoint
from ..options import CurveOptions
from ..problem import MapProblem, problem_for
from .result import Curve, check_bounds, follow_curve
from .system import CURVE_KINDS, TwoParameterMap


def curve_from_special_point(problem: MapProblem, params, start: SpecialPoint, bounds, *,
                             kind: str | None = None, options=None) -> Curve:
    """Front end: the codimension-1 curve through the located special point ``start``."""
    if not isinstance(start, SpecialPoint):
        raise TypeError(f"start of a two-parameter continuation must be a located "
                        f"SpecialPoint of a one-parameter branch, got {type(start).__name__}")
    if kind is None:
        kind = "SN" if start.kind == "GR-SN" else start.kind
    if kind not in CURVE_KINDS:
        raise ValueError(f"kind {kind!r} cannot be continued in two parameters; curve kinds "
                         f"are {list(CURVE_KINDS)}")
    allowed = {"SN": ("SN", "GR-SN"), "PD": ("PD",), "GR": ("GR", "GR-SN")}[kind]
    if start.kind not in allowed:
        raise ValueError(f"the start point {start.name or start.kind} is a {start.kind} point, "
                         f"not a special point of the requested kind {kind!r}")
    if not start.located:
        raise ValueError(f"the start point {start.name or start.kind} was not located "
                         f"({start.note}); a curve starts only from a located special point")
    p1, p2 = params
    if start.param not in params:
        raise ValueError(f"the start point belongs to a branch in {start.param!r}, which is "
                         f"not one of the parameters {list(params)}")
    if start.param != p1:
        raise ValueError(f"the first parameter must be the start branch's parameter "
                         f"{start.param!r}; got params {list(params)}")
    opts = CurveOptions() if options is None else options
    if not isinstance(opts, CurveOptions):
        raise TypeError(f"options of a curve must be a CurveOptions, got {type(opts).__name__}")
    base = problem.with_period(start.period).at(start.value)
    tp = TwoParameterMap(base, p2)
    b = check_bounds(bounds, params, tp)
    v2 = tp.value2()
    for k, v in ((p1, start.value), (p2, v2)):
        if not b[k][0] <= v <= b[k][1]:
            raise ValueError(f"the start point's {k} = {v!r} lies outside bounds {b[k]}")
    u0 = np.concatenate((np.asarray(start.y0, dtype=float), [start.value, v2]))
    boundary, phase = None, math.nan
    if kind == "GR":
        bvals = np.array(tp.problem(v2).boundaries_at(start.value), dtype=float)
        if not len(bvals):
            raise ValueError("the problem has no switching surfaces: no grazing curve")
        ev = tp.evaluate(u0[:-2], start.value, v2, details=True)
        gz = tp.grazing(ev, start.value, v2)
        if math.isfinite(start.boundary):
            boundary = int(np.argmin(np.abs(bvals - start.boundary)))
        else:
            boundary = int(np.argmin(np.nanmin(np.abs(np.where(np.isfinite(gz), gz, np.inf)),
                                               axis=0)))
        col = np.abs(np.where(np.isfinite(gz[:, boundary]), gz[:, boundary], np.inf))
        phase = float(ev.turning[int(np.argmin(col)), 0])
    return follow_curve(tp, kind, u0, b, opts, boundary=boundary, phase=phase)



def curve(model, params, start: SpecialPoint, bounds, *, kind: str | None = None,
          options: CurveOptions | None = None) -> Curve:
    """Follow the codimension-1 curve through a located special point in two parameters.

    The curve of ``start.kind`` (SN: ``det(M - I) = 0``, PD: ``det(M + I) = 0``, GR: a turning
    point on its switching surface, each with the fixed point ``P^n(y; p1, p2) = y``) is
    followed by pseudo-arclength in both directions to the edges of ``bounds``, through its
    codimension-2 points (GR-SN, SN-PD, PD-GR, CP, GPD).

    Parameters
    ----------
    model : GearModel, PiecewiseLinearModel or MapProblem
        The model (or the one-parameter problem in ``params[0]``).
    params : tuple of two str
        ``(p1, p2)``: ``p1`` the parameter of the branch ``start`` was located on.
    start : SpecialPoint
        A located SN, PD, GR or GR-SN point of a one-parameter branch in ``p1``.
    bounds : dict
        ``{p1: (lo, hi), p2: (lo, hi)}``, the parameter box; it must contain the start.
    kind : {"SN", "GR"}, optional
        Which curve leaves a GR-SN start (default SN).
    options : CurveOptions, optional

    Returns
    -------
    Curve

    Raises
    ------
    TypeError, ValueError
        A bad model, start, parameter pair, bounds or options (the message names the rule).

    Examples
    --------
    >>> import geardyn  # doctest: +SKIP
    >>> m = geardyn.GearModel.seed_study(b=0.6, Omega=0.2)  # doctest: +SKIP
    >>> br = geardyn.continuation(m, "Omega", [0.9, 0.0], 2.0)  # doctest: +SKIP
    >>> c = geardyn.continuation.curve(m, ("Omega", "b"), br.special("SN")[0],
    ...                                {"Omega": (0.2, 2.0), "b": (0.4, 0.8)})  # doctest: +SKIP
    """
    params = tuple(params) if isinstance(params, tuple | list) else (params,)
    if len(params) != 2 or not all(isinstance(p, str) for p in params):
        raise ValueError(f"params must be a pair of two parameter names, got {params!r}")
    if params[0] == params[1]:
        raise ValueError(f"the two parameters of a curve must differ, got {params!r}")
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

"""Frequency-response curves by harmonic balance: continuation of ``HBProblem`` solutions.

``frc`` starts from a harmonic-balance solution at the model's parameter value and follows it
with ``geardyn.continuation``'s pseudo-arclength algorithm (the same options, events and
``Branch``); ``frc_dataset`` turns the branch into an xarray Dataset of amplitudes.
"""

from __future__ import annotations

import numpy as np

from ..continuation.algorithm import continue_problem
from ..continuation.options import ContinuationOptions
from . import basis
from .problem import HB_INVALID, HBProblem
from .residual import evaluate
from .solution import HBSolution, observable, solve

#: the default validity tolerance of ``frc`` (relative truncation estimate)
DEFAULT_MAX_ERROR = 0.05
#: ``frc``'s continuation options where none are given: Newton on the coefficients converges
#: in about 4 steps from the tangent predictor, so a step counts as easy up to 4 of them
DEFAULT_OPTIONS = {"easy_iterations": 4, "max_step": 0.2}


def frc(model, stop: float, *, param: str = "Omega", H: int = 20, start=None, period: int = 1,
        max_error: float | None = DEFAULT_MAX_ERROR, options=None, **overrides):
    """The harmonic-balance branch of ``model`` from its value of ``param`` to ``stop``.

    Parameters
    ----------
    model : PiecewiseLinearModel without resets (GearModel included).
    stop : the final parameter value.
    param : the continued parameter (any of ``model.parameters``).
    H : harmonics of ``Omega / period`` (>= 1).
    start : None (``geardyn.hb.solve`` from the static equilibrium), an ``HBSolution`` or a
        coefficient vector (a guess, corrected by Newton).
    max_error : the validity tolerance: a point whose truncation estimate exceeds
        ``max_error (1 + max |x|)`` ends the branch (``end_reason`` starts with
        ``"left harmonic-balance validity"``); None: no check.
    options, overrides : ``ContinuationOptions`` (e.g. ``max_step``, ``detect``); default
        ``DEFAULT_OPTIONS`` (``easy_iterations = 4``, ``max_step = 0.2``).

    Returns
    -------
    geardyn.continuation.Branch whose ``y0`` rows are Fourier coefficient vectors, with Hill
    multipliers, stability, folds (SN), period doublings (PD), Neimark-Sacker points (NS) and
    grazings (GR; GR-SN where a fold coincides with one).

    Raises
    ------
    ValueError / TypeError
        a bad H, period, stop or parameter; a model with resets; a start that does not converge.

    Examples
    --------
    >>> from geardyn.models import OneSidedStop
    >>> m = OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1.0,
    ...                  amplitude=0.1, Omega=0.8)
    >>> br = frc(m, 1.6, H=10)
    >>> [sp.kind for sp in br.special_points]
    ['GR', 'SN', 'GR-SN']
    """
    problem = HBProblem(model, param, H, period, max_error=max_error)
    if isinstance(start, HBSolution) or start is None:
        sol = solve(model, H, start, period=period)
        if not sol.converged:
            raise ValueError(f"harmonic balance found no start solution at {param} = "
                             f"{getattr(model, param)!r}: {sol.message}")
        z0 = sol.z
    else:
        z0 = np.asarray(start, dtype=float)
    if options is None:
        options = ContinuationOptions(**DEFAULT_OPTIONS)
    fields = {k: v for k, v in overrides.items() if k not in ("direction", "bounds", "parent")}
    opts = options.replace(**fields) if fields else options
    problem.details_tol = max(opts.tol, 1e-12)
    return report_validity(continue_problem(problem, z0, stop, options=options, **overrides))


def report_validity(branch):
    """``branch`` with an end at a point refused for its truncation estimate stated as
    ``"left harmonic-balance validity: ..."``."""
    if HB_INVALID in branch.end_reason:
        branch.end_reason = ("left harmonic-balance validity: "
                             + branch.end_reason.split(HB_INVALID + ": ", 1)[-1])
    return branch


def frc_dataset(branch, observables=(0,), measures=("max", "min", "rms"), harmonics=(1,),
                estimate: bool = True):
    """An xarray Dataset of a harmonic-balance branch: per point the parameter, stability,
    label, and for each state index in ``observables`` the ``measures``
    (``geardyn.hb.observable``) and the amplitudes of ``harmonics``; with ``estimate`` the
    truncation estimate of every point."""
    import xarray as xr

    problem = branch.problem
    if not isinstance(problem, HBProblem):
        raise TypeError(f"frc_dataset takes a harmonic-balance branch (HBProblem), got "
                        f"{type(problem).__name__}")
    H, d = problem.H, problem.model.dimension
    data = {"param": ("point", branch.param), "stable": ("point", branch.stable),
            "label": ("point", np.array(branch.label, dtype=object))}
    for i in observables:
        for m in measures:
            data[f"x{i}_{m}"] = ("point", np.array([observable(z, H, d, i, m)
                                                    for z in branch.y0]))
        for k in harmonics:
            data[f"x{i}_h{k}"] = ("point", np.array([observable(z, H, d, i, "harmonic", k)
                                                     for z in branch.y0]))
    if estimate:
        est = [evaluate(problem.system_at(float(mu)), z, jacobian=False, estimate=True).estimate
               for mu, z in zip(branch.param, branch.y0, strict=True)]
        data["estimate"] = ("point", np.array(est))
    x0 = np.array([basis.evaluate(z, H, d, [0.0])[0] for z in branch.y0]).reshape(-1, d)
    data["y0_state"] = (("point", "state"), x0)
    return xr.Dataset(data, attrs={"param_name": branch.param_name, "H": H,
                                   "period": problem.period, "end_reason": branch.end_reason})


def sweep(model, values, *, param: str = "Omega", index: int = 0, transient: int = 200,
          samples: int = 256, start=None):
    """Brute-force up and down sweeps: at each value of ``param`` (ascending for the up sweep,
    descending for the down sweep, each starting from the previous value's end state) the exact
    flow runs ``transient`` periods and one more sampled period (``geardyn.simulate``); the
    maximum and minimum of state ``index`` over that period are recorded.

    Returns
    -------
    xarray.Dataset with ``up_max``, ``up_min``, ``down_max``, ``down_min`` over ``param``
    (NaN where a run diverged).
    """
    import xarray as xr

    from .. import _checks
    from ..trajectory import simulate

    vals = np.sort(_checks.as_float_array(values, "values"))
    if vals.ndim != 1 or vals.size < 1:
        raise ValueError("values must be a non-empty 1-d array of parameter values")
    x0 = np.asarray(start if start is not None else
                    getattr(model, "static_equilibrium", np.zeros(model.dimension)), float)
    out = {}
    for name, order in (("up", vals), ("down", vals[::-1])):
        x = x0.copy()
        hi, lo = np.full(vals.size, np.nan), np.full(vals.size, np.nan)
        for v in order:
            traj = simulate(model.replace(**{param: float(v)}), x, periods=1,
                            samples_per_period=samples, transient=transient)
            j = int(np.searchsorted(vals, v))
            if traj.status == 0:
                hi[j], lo[j] = traj.y[:, index].max(), traj.y[:, index].min()
                x = traj.y[-1]
            else:
                x = x0.copy()
        out[f"{name}_max"], out[f"{name}_min"] = (param, hi), (param, lo)
    return xr.Dataset(out, coords={param: vals}, attrs={"index": index,
                                                        "transient": transient})

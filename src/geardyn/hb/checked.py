"""A harmonic-balance FRC with its exact shooting check, as one xarray Dataset.

``checked_frc`` is the front end a study part or a report calls: it continues the HB branch
(``geardyn.hb.frc``), tabulates it (``frc_dataset``), shoots the exact periodic orbit from a few
of its points (``geardyn.hb.check``: state and multiplier errors, stability agreement) and,
on request, follows the exact shooting branch over the same range (``geardyn.continuation``),
all in one Dataset with a ``status`` attribute.  Non-convergence is that status, never an
exception: a start that harmonic balance cannot solve gives an empty Dataset with status
``"no_start"``.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _checks
from .check import check
from .frc import DEFAULT_MAX_ERROR, frc, frc_dataset
from .solution import solve

#: ``checked_frc`` statuses
STATUSES = ("complete", "left_validity", "ended", "no_start")


def _status(branch) -> str:
    if branch.end_reason.startswith("reached stop"):
        return "complete"
    if branch.end_reason.startswith("left harmonic-balance validity"):
        return "left_validity"
    return "ended"


def _special_vars(branch) -> dict:
    sps = branch.special_points
    return {"special_kind": ("special", np.array([sp.kind for sp in sps], dtype=object)),
            "special_name": ("special", np.array([sp.name for sp in sps], dtype=object)),
            "special_value": ("special", np.array([sp.value for sp in sps], dtype=float)),
            "special_label_before": ("special", np.array([sp.label_before for sp in sps],
                                                         dtype=object)),
            "special_label_after": ("special", np.array([sp.label_after for sp in sps],
                                                        dtype=object))}


def _check_vars(branch, checks: int) -> dict:
    idx = np.unique(np.linspace(0, len(branch) - 1, checks).round().astype(int)) if checks \
        else np.empty(0, dtype=int)
    rows = [check(branch.orbit(int(i))) for i in idx]
    return {"check_point": ("check", idx),
            "check_param": ("check", branch.param[idx]),
            "check_converged": ("check", np.array([c.converged for c in rows], dtype=bool)),
            "check_state_error": ("check", np.array([c.state_error for c in rows])),
            "check_y0_error": ("check", np.array([c.y0_error for c in rows])),
            "check_multiplier_error": ("check", np.array([c.multiplier_error for c in rows])),
            "check_stable_agrees": ("check", np.array([c.stable_agrees for c in rows],
                                                      dtype=bool))}


def _exact_vars(branch, stop: float) -> tuple[dict, str]:
    from ..continuation import continuation

    first = check(branch.orbit(0))
    if not first.converged:
        return {}, "shooting did not converge at the first HB point"
    problem = branch.problem
    ex = continuation(problem.model_at(float(branch.param[0])), problem.param,
                      list(first.orbit.y0), stop, period=problem.period)
    return {"exact_param": ("exact_point", ex.param),
            "exact_y1_max": ("exact_point", ex.y1_max),
            "exact_y1_min": ("exact_point", ex.y1_min),
            "exact_stable": ("exact_point", np.asarray(ex.stable, dtype=bool))}, ex.end_reason


def checked_frc(model, stop: float, *, param: str = "Omega", H: int = 20, checks: int = 8,
                exact: bool = False, start=None, period: int = 1, observable: int = 0,
                max_error: float | None = DEFAULT_MAX_ERROR, max_iter: int = 50,
                options=None, **overrides):
    """The harmonic-balance FRC of ``model`` from its value of ``param`` to ``stop``, with the
    exact shooting check of ``checks`` of its points, as one Dataset.

    Parameters
    ----------
    model : PiecewiseLinearModel
        Without impact resets (``GearModel`` included).
    stop : float
        The final value of ``param``.
    param : str
        The continued parameter (any of ``model.parameters``).
    H : int
        Harmonics of ``Omega / period`` (>= 1).
    checks : int
        Points (evenly spaced along the branch, first and last included) shot exactly from
        their HB state (``geardyn.hb.check``); 0 for none.
    exact : bool
        Also follow the exact shooting branch from the first point's exact orbit to ``stop``
        (``geardyn.continuation``; its max / min of the first surface coordinate).
    start, period, max_error, options, overrides
        As for ``geardyn.hb.frc`` (``start``: None or a guess, an ``HBSolution`` or a
        coefficient vector, corrected by ``geardyn.hb.solve`` with ``max_iter`` Newton steps).
    observable : int
        The state index whose max, min, RMS and first harmonic are tabulated.

    Returns
    -------
    xarray.Dataset
        Over ``point``: ``param``, ``stable``, ``label``, ``x{i}_max`` / ``_min`` / ``_rms`` /
        ``_h1``, ``estimate`` (the truncation estimate), ``y0_state``; over ``special``: the
        kind, name, value and labels of the special points (folds, PD, NS, grazing); over
        ``check``: ``check_param``, ``check_converged``, ``check_state_error``,
        ``check_y0_error``, ``check_multiplier_error``, ``check_stable_agrees``; with
        ``exact`` over ``exact_point``: ``exact_param``, ``exact_y1_max``, ``exact_y1_min``,
        ``exact_stable``.  Attributes: ``status`` (one of ``STATUSES``: ``"complete"``,
        ``"left_validity"``, ``"ended"``, ``"no_start"``), ``message``, ``end_reason``, ``H``,
        ``period``, ``param_name``, ``exact_end_reason``.

    Raises
    ------
    TypeError, ValueError
        A bad H, period, stop, parameter, observable or ``checks``; a model with resets
        (harmonic balance cannot represent an impact's velocity jump).  Non-convergence is
        the status, not an exception.

    Examples
    --------
    >>> from geardyn.models import OneSidedStop
    >>> m = OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1.0,
    ...                  amplitude=0.1, Omega=0.8)
    >>> ds = checked_frc(m, 1.6, H=10, checks=3)
    >>> ds.attrs["status"], list(ds.special_kind.values)
    ('complete', ['GR', 'SN', 'GR-SN'])
    >>> bool(ds.check_converged.all()), bool(ds.check_state_error.max() < 0.05)
    (True, True)
    """
    import xarray as xr

    checks = _checks.as_count(checks, "checks", 0)
    if isinstance(observable, bool) or not isinstance(observable, int | np.integer) \
            or not 0 <= observable < model.dimension:
        raise ValueError(f"observable = {observable!r} must be a state index "
                         f"0..{model.dimension - 1}")
    sol = solve(model, H, start, period=period, max_iter=max_iter)
    if not sol.converged:
        return xr.Dataset(attrs={"status": "no_start", "H": H, "period": period,
                                 "param_name": param, "end_reason": "",
                                 "message": f"harmonic balance found no start solution at "
                                            f"{param} = {getattr(model, param)!r}: "
                                            f"{sol.message}"})
    branch = frc(model, stop, param=param, H=H, start=sol, period=period, max_error=max_error,
                 options=options, **overrides)
    ds = frc_dataset(branch, observables=(observable,))
    extra = {**_special_vars(branch), **_check_vars(branch, checks)}
    ds.attrs.update(status=_status(branch), message=branch.end_reason,
                    exact_end_reason="")
    if exact:
        ex_vars, ds.attrs["exact_end_reason"] = _exact_vars(branch, stop)
        extra.update(ex_vars)
    out = ds.assign(**extra)
    if checks and not bool(np.all(out.check_converged.values)):
        out.attrs["message"] += "; shooting did not converge at some checked points"
    out.attrs["worst_state_error"] = float(np.max(out.check_state_error.values)) if checks \
        else math.nan
    return out

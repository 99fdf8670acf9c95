"""``identify``: parameters of a ``GearModel`` from measured jump speeds and run-up amplitudes
(the orchestration: checks, forward model, fit, assessment, intervals)."""

from __future__ import annotations

import math

import numpy as np

from ..continuation.sensitivity import _check_params
from ..models.gear import GearModel
from . import fit as _fit
from . import intervals as _iv
from .assess import alternatives_message, assess, result
from .data import measurements, parse_range
from .forward import Forward, jump_events, reference_branch
from .result import Identification

#: admissible intervals of the identified parameters (the fit is bounded to them)
BOUNDS = {"b": (1e-3, math.inf), "chi": (0.0, 0.95), "zeta": (1e-4, 1.0), "Wm": (1e-4, math.inf),
          "We": (0.0, math.inf)}
#: interval methods of ``identify``
INTERVALS = ("profile", "linear")
#: the reference continuation stops at REACH x the highest measured jump (or omega_range's end)
REACH = 1.25
#: work cap of the fit: Newton solves of the fold systems per fold of the reference branch
#: (a fit that converges needs about a tenth; one driven off by a measurement no fold can
#: reach would otherwise follow the folds across the parameter space for minutes)
WORK_PER_FOLD = 150


def identify(model, jumps=None, *, amplitude=None, params=("b", "chi"), sigma=None,
             rel_sigma=None, amplitude_sigma=None, units: str = "Omega", scaling=None,
             omega_range=(0.2, 2.0), max_nfev: int = 50,
             intervals: str = "profile", rematch: bool = True) -> Identification:
    """Estimate ``params`` of ``model`` from measured jump speeds of up and down sweeps.

    Parameters
    ----------
    model : the ``GearModel`` with every parameter known except ``params``, whose values are
        the initial guess.
    jumps : ``{"up": [...], "down": [...]}`` or a sequence of ``(direction, speed)`` pairs: the
        speeds where the response jumps in an up (run-up) or down (run-down) sweep.  Each is
        matched to the nearest fold of its direction of the period-1 branch at the guess.
    amplitude : a measured run-up amplitude curve, ``(Omega, amplitude)`` pairs with Omega
        strictly increasing; amplitude = half the peak-to-peak of y1 over one period (the
        model's quasi-static run-up, ``geardyn.identify.forward.RunUp``).  Jumps and amplitudes
        may be given together (one residual vector).
    params : the names to estimate (of ``b``, ``chi``, ``zeta``, ``Wm``, ``We``).
    sigma : float or sequence of float, optional
        Measurement standard deviation(s) in Omega (scalar or one per jump).  With none of
        ``sigma``, ``rel_sigma``, ``amplitude_sigma``: one common sigma estimated from the
        residuals (and no goodness-of-fit test).
    rel_sigma : float, optional
        The standard deviation relative to each measurement (jumps and amplitudes).
    amplitude_sigma : float, optional
        The amplitudes' standard deviation (absolute; default ``rel_sigma x amplitude``).
    units : str
        ``"Omega"`` (dimensionless) or ``"rpm"`` (pinion speed).
    scaling : geardyn.gears.Scaling, optional
        With ``units="rpm"``: the speed scale, e.g. ``OperatingPoint(...).scaling(pair)``.
    omega_range : the admissible Omega interval: measurements outside it are an error; the
        reference branch is continued from its lower end (static equilibrium, permanent
        contact) to ``REACH`` times the highest jump (at most its upper end).
    max_nfev : most residual evaluations of one least-squares fit.
    intervals : ``"profile"`` (default): profile-likelihood 95 % intervals; ``"linear"``:
        ``estimate +- quantile x stderr`` from the covariance at the estimate.
    rematch : with profile intervals, also fit the other matchings of the jumps to the folds
        that the data do not exclude; the estimate is the best of them and the intervals cover
        all within the threshold (``alternatives``).  False: the nearest matching only.

    Returns
    -------
    Identification
        The estimates, their 95 % intervals and a status: with known errors (``sigma`` /
        ``rel_sigma``) the weighted SSR ``sum ((model_i - measured_i) / sigma_i)^2`` is tested
        against ``chi^2_dof`` (``dof = m - n``, at least 1): above its ``1 - MISFIT_ALPHA``
        quantile the status is "misfit" and ``misfits`` names the measurements by their
        standardized residuals ``r_i / sqrt(1 - h_ii)``; where the data support no estimate
        ("misfit", "not_converged", "forward_failed"; the undetermined parameters of
        "not_separable") the estimate is NaN.

    Raises
    ------
    ValueError, TypeError
        Bad input, naming the value and the rule.

    Examples
    --------
    >>> import geardyn
    >>> guess = geardyn.GearModel.seed_study().replace(b=0.57, chi=0.115)
    >>> res = geardyn.identify(guess, {"up": [0.689, 0.719], "down": [0.566]},
    ...                        rel_sigma=0.01, intervals="linear")
    >>> res.status, round(res.estimate["b"], 2), round(res.estimate["chi"], 2)
    ('ok', 0.6, 0.1)
    """
    names = _check_call(model, jumps, amplitude, params, intervals)
    lo, hi = parse_range(omega_range)
    meas = measurements(jumps, amplitude, sigma, rel_sigma, amplitude_sigma, units, scaling,
                        (lo, hi))
    theta0 = np.array([float(getattr(model, p)) for p in names])
    forward = _forward_model(model, names, theta0, meas, lo, hi)
    lb = np.array([BOUNDS[p][0] for p in names])
    ub = np.array([BOUNDS[p][1] for p in names])
    cap = WORK_PER_FOLD * max(len(forward.cands), 1)
    index, sol, nfev = _fit.fit_matched(forward, np.clip(theta0, lb, ub), meas, lb, ub,
                                        max_nfev, cap)
    others, screen_capped = [], False
    if intervals == "profile" and rematch and meas.n_jumps and not sol.capped:
        forward.folds.set_cap(cap)      # the screening of the other matchings has its own
        index, sol, others, more, screen_capped = _best_matching(
            forward, index, sol, meas, lb, ub, max_nfev, len(names))
        nfev += more
    forward.folds.set_cap(None)
    a = assess(forward, meas, names, index, sol, lb, ub)
    res = result(a, forward, meas, names, index, sol, nfev, theta0, lb, ub)
    if intervals == "profile" and res.status in ("ok", "ill_conditioned") and \
            math.isfinite(a["scale"]) and all(math.isfinite(v) for v in res.stderr.values()):
        se = np.array([res.stderr[p] for p in names])
        res.ci95, res.ci95_joint, res.alternatives = _iv.profile_union(
            forward, meas, names, sol.x, se, lb, ub, index, others, a["scale"], a["quant"],
            a["qj"], res.ci95, res.ci95_joint)
        res.interval_method = "profile"
        if res.alternatives and res.status == "ok":
            res.message = alternatives_message(res.alternatives, a["ssr"], forward, index)
    if screen_capped and res.status in ("ok", "ill_conditioned"):
        res.message += ("; " if res.message else "") + (
            "the screening of other matchings of the jumps to the folds stopped at the work "
            "cap: the intervals may miss one")
    return res


def _check_call(model, jumps, amplitude, params, intervals) -> tuple:
    if not isinstance(model, GearModel):
        raise TypeError(f"model must be a geardyn.GearModel (the initial guess), got "
                        f"{type(model).__name__}")
    if jumps is None and amplitude is None:
        raise ValueError("give the measurements: jumps (the jump speeds of up and down sweeps) "
                         "or amplitude (a run-up amplitude curve)")
    names = _check_params(params, model, "Omega")
    if intervals not in INTERVALS:
        raise ValueError(f"intervals {intervals!r} unknown: give one of {list(INTERVALS)}")
    for p in names:
        if p not in BOUNDS:
            raise ValueError(f"parameter {p!r} cannot be identified from jumps; identifiable "
                             f"parameters are {sorted(BOUNDS)}")
    return names


def _forward_model(model, names, theta0, meas, lo, hi) -> Forward:
    """The folds of the reference branch (continued just beyond the highest jump: its folds
    lie below) that the jumps can be matched to, and the run-up."""
    events = (jump_events(reference_branch(model, (lo, min(hi, REACH * float(np.max(
        meas.omega)))))) if meas.n_jumps else {"up": [], "down": []})
    for d, w in zip(meas.directions, meas.omega, strict=True):
        if not events[d]:
            raise ValueError(f"the model at the initial guess has no {d!r} jump (no fold with a "
                             f"stable side {'below' if d == 'up' else 'above'} it) in Omega "
                             f"[{lo:g}, {hi:g}]; the {d} jump at Omega = {w:g} cannot be matched")
    cands = [(d, sp) for d in ("up", "down") if d in meas.directions for sp in events[d]]
    return Forward(model, names, theta0, cands, meas.runup_omegas)


def _best_matching(forward, index, sol, meas, lb, ub, max_nfev, n):
    """The best of the nearest matching and every other one whose linearised refit comes
    within twice the joint threshold (a discrete nuisance parameter of the likelihood)."""
    qj2 = _iv.quantiles(True, 0, n)[1] ** 2
    m = len(meas.obs)
    threshold = sol.ssr + 2.0 * qj2 * max(sol.ssr / max(m - n, 1), 1.0)
    if meas.known:      # beyond twice the misfit limit a matching can change no verdict
        threshold = min(threshold, 2.0 * _fit.misfit_limit(m - n))
    others, nfev, capped = _fit.other_matchings(forward, index, sol, meas, lb, ub, max_nfev,
                                                threshold)
    main = (sol.ssr, index, sol)
    best = min([main] + others, key=lambda x: x[0])
    if best is not main:
        others = [o for o in others if o is not best] + [main]
        _, index, sol = best
    return index, sol, others, nfev, capped

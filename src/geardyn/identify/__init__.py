"""Fault fingerprints (seed §4.4): backlash, stiffness fluctuation and damping from measured jumps.

``geardyn.identify(model, jumps)`` estimates parameters of a ``GearModel`` (default ``b`` and
``chi``; ``zeta`` optionally) from the speeds at which the response jumps in up and down sweeps.
A jump of a sweep is a saddle-node (SN, or the fold of a GR-SN) of the period-1 branch, where the
stable orbit the sweep follows disappears: an *up* jump at a fold whose stable side lies below it
in ``Omega``, a *down* jump at one whose stable side lies above.

Forward model: the one-parameter continuation of the period-1 branch at the initial guess
(``model``) gives the folds; each measurement is matched to the nearest fold of its direction.
At other parameter values each matched fold is the solution of its defining system
(``P(y) = y``, ``det(DP - I) = 0``) found by Newton from the nearest solved one
(``geardyn.continuation.sensitivity.EventSystem``), and its parameter derivatives, the
Jacobian of the fit, come from the implicit function theorem on the same system
(``geardyn.continuation.sensitivities``).  ``scipy.optimize.least_squares`` minimises the
weighted residuals ``(Omega_model - Omega_measured) / sigma``.

Uncertainty: with ``sigma`` (absolute) or ``rel_sigma`` (relative to each measurement) given,
the covariance is ``(J^T J)^-1`` of the weighted Jacobian at the solution and the 95 % intervals
use the normal quantile; without, the residual variance ``SSR / (m - n)`` scales it and the
intervals use Student's t with ``m - n`` degrees of freedom.  When the Jacobian is rank
deficient (fewer measurements than parameters, or measurements that do not depend on some
combination of the parameters, e.g. jumps of the low branch only, which never touches the back
flank and so does not see ``b``) or ill conditioned, the result says so (``status``,
``identifiable``, ``message``): the undetermined parameters have no estimate (NaN) and their
intervals are the admissible range.

Intervals (``intervals="profile"``, the default): profile likelihood.  For each parameter the
95 % interval is where the weighted SSR, minimised over the other parameters with this one
fixed, stays within ``q^2 x scale`` of its minimum (``q`` the normal quantile, or Student's t
with the variance estimated; ``scale`` 1 or ``SSR / (m - n)``); ``ci95_joint`` uses the joint
threshold (``chi2_n(0.95)``, or ``n F(n, m - n)``): the projections of the joint 95 % region,
inside which all parameters lie together with 95 % confidence (two marginal 95 % intervals
cover both parameters only about 90 % of the time).  The matching of jumps to folds is a
discrete unknown too (with one sweep per jump, SN1 and SN3 of the seed lie 4 % apart and can
trade places under 1 % noise, or both jumps can be explained by one fold): every other matching
whose linearised refit comes within the joint threshold is fitted, the best one gives the
estimate and the intervals are the union over the matchings within the thresholds
(``alternatives``; ``rematch=False`` keeps the nearest matching only).  ``intervals="linear"``
gives ``estimate +- q x stderr``.

Lack of fit: with known errors (``sigma`` / ``rel_sigma``) the weighted SSR of a correct model
at its least-squares estimate is ``chi^2_dof`` (``dof = m - n``); above the
``1 - MISFIT_ALPHA`` (99.9 %) quantile the status is ``"misfit"``, ``p_value`` says how unlikely
the misfit is, and ``misfits`` names the measurements by their standardized residuals
``r_i / sqrt(1 - h_ii)`` (a jump that no fold of its direction reached over the parameters the
fit explored is said to be so).  The fit's work is capped (``WORK_PER_FOLD`` Newton solves of
the fold systems per fold): a measurement that no fold can produce drags the fit across the
parameter space, and the fit then ends at the best point it reached, where the test decides.
Where the data support no estimate (``"misfit"``, ``"not_converged"``, ``"forward_failed"``,
and the undetermined parameters of ``"not_separable"``) the estimate is NaN; ``best_fit`` keeps
the point where the fit ended.

Modules: ``data`` (measurements and their errors), ``forward`` (the reference branch, the folds
and the run-up as functions of the parameters), ``fit`` (matching, least squares, the
goodness-of-fit test), ``assess`` (status, message, estimates), ``intervals`` (linearised and
profile intervals, the union over matchings), ``core`` (``identify``), ``result``.
"""

from __future__ import annotations

from .assess import COND_LIMIT
from .core import BOUNDS, INTERVALS, REACH, WORK_PER_FOLD, identify
from .fit import MAX_ASSIGNMENTS, MISFIT_ALPHA, RANK_TOL
from .forward import RUNUP_TRANSIENT, jump_events
from .intervals import MAX_PROFILED, PROFILE_RTOL, PROFILE_STEPS
from .result import Identification, Match

__all__ = ["BOUNDS", "COND_LIMIT", "INTERVALS", "MAX_ASSIGNMENTS", "MAX_PROFILED",
           "MISFIT_ALPHA", "PROFILE_RTOL", "PROFILE_STEPS", "RANK_TOL", "REACH",
           "RUNUP_TRANSIENT", "WORK_PER_FOLD", "Identification", "Match", "identify",
           "jump_events"]

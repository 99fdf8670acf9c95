"""The result of ``geardyn.identify``: per-measurement matches and the ``Identification``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

#: the statuses of an identification, and which of them carry estimates and intervals
STATUSES = ("ok", "ill_conditioned", "no_variance", "not_separable", "misfit", "not_converged",
            "forward_failed")
#: statuses without any supported estimate (``estimate``, ``ci95`` are NaN; ``best_fit`` holds
#: the point where the fit stopped)
NO_ESTIMATE = ("misfit", "not_converged", "forward_failed")


@dataclass(frozen=True)
class Match:
    """One measurement and the model event it is matched to.

    direction : "up" or "down"; measured : Omega (dimensionless, after unit conversion); event :
    the fold's name on the reference branch ("SN1", "GR2-SN2", ...); predicted : the model value
    at the point the fit ended; sigma : its standard deviation; standardized : the standardized
    residual ``r_i / sqrt(1 - h_ii)`` (``h`` the hat matrix of the weighted Jacobian; NaN where
    the measurement alone determines a parameter combination, ``h_ii = 1``).
    """

    direction: str
    measured: float
    event: str
    predicted: float
    sigma: float
    standardized: float = math.nan


@dataclass
class Identification:
    """Result of ``geardyn.identify``.

    params : the identified names; estimate / stderr : ``{p: value}`` (NaN where the data do not
    support an estimate: every parameter when status is "misfit", "not_converged" or
    "forward_failed", the undetermined ones when "not_separable"); ci95 : ``{p: (lo, hi)}``,
    each parameter's own (marginal) 95 % interval (the admissible range where the data do not
    determine ``p``; NaN where there is no estimate); ci95_joint : simultaneous 95 % intervals,
    the projections of the joint 95 % confidence region onto each axis (all parameters lie
    inside their ``ci95_joint`` together with 95 % confidence; with two parameters the marginal
    intervals jointly cover only about 90 %); covariance, correlation : n x n; status : "ok",
    "ill_conditioned", "no_variance" (no sigma given and no degree of freedom to estimate it),
    "not_separable" (rank-deficient Jacobian), "misfit" (with known errors, the weighted SSR
    fails the chi^2 goodness-of-fit test: the model explains the data at no parameter values;
    ``misfits`` names the measurements), "not_converged" or "forward_failed"; identifiable :
    status is "ok" or "no_variance"; message : what went wrong, in words; matches : per
    measurement, the matched event, its prediction and standardized residual; residuals :
    weighted; ssr : their sum of squares; dof : m - n; p_value : the goodness-of-fit p-value
    ``P(chi^2_dof > ssr)`` with known errors (``dof`` at least 1; NaN with the error estimated
    from the residuals); standardized : the standardized residuals of all measurements (jumps,
    then amplitudes); misfits : indices into ``residuals`` (jumps first, then amplitudes) of the
    measurements that do not fit; sigma_source : "given" or "residuals"; singular_values : of
    the weighted Jacobian; condition; nfev; initial : the initial guess; best_fit : the point
    where the fit ended (the estimate where there is one); amplitude_predicted : the model's
    run-up amplitudes at the measured speeds; interval_method : "profile" or "linear" (how
    ``ci95`` was computed; "linear" where the profile does not apply); alternatives : the other
    matchings of the jumps to the folds that the data do not exclude (each ``{"events", "ssr",
    "estimate"}``; the intervals cover them).
    """

    params: tuple
    estimate: dict
    stderr: dict
    ci95: dict
    covariance: np.ndarray
    correlation: np.ndarray
    status: str
    identifiable: bool
    message: str
    matches: list
    residuals: np.ndarray
    dof: int
    sigma_source: str
    singular_values: np.ndarray
    condition: float
    nfev: int
    initial: dict = field(default_factory=dict)
    amplitude_predicted: np.ndarray = field(default_factory=lambda: np.empty(0))
    interval_method: str = "linear"
    ci95_joint: dict = field(default_factory=dict)
    alternatives: list = field(default_factory=list)
    p_value: float = math.nan
    misfits: list = field(default_factory=list)
    best_fit: dict = field(default_factory=dict)
    standardized: np.ndarray = field(default_factory=lambda: np.empty(0))

    @property
    def ssr(self) -> float:
        """The weighted sum of squared residuals at ``best_fit``."""
        r = np.asarray(self.residuals, dtype=float)
        return float(r @ r)

    def summary(self) -> str:
        lines = [f"identification: {self.status} ({self.message})" if self.message
                 else f"identification: {self.status}"]
        if math.isfinite(self.p_value):
            lines.append(f"  weighted SSR {self.ssr:.4g} on {max(self.dof, 1)} degree(s) of "
                         f"freedom, goodness-of-fit p = {self.p_value:.3g}")
        for p in self.params:
            if not math.isfinite(self.estimate[p]):
                lines.append(f"  {p:>5s} not estimated (the fit ended at "
                             f"{self.best_fit.get(p, math.nan):.6g})")
                continue
            lo, hi = self.ci95[p]
            line = f"  {p:>5s} = {self.estimate[p]:.6g}  95 % [{lo:.6g}, {hi:.6g}]"
            if p in self.ci95_joint and len(self.params) > 1:
                jl, jh = self.ci95_joint[p]
                line += f"  (joint [{jl:.6g}, {jh:.6g}])"
            lines.append(line)
        for i, m in enumerate(self.matches):
            flag = "  <- does not fit" if i in self.misfits else ""
            lines.append(f"  {m.direction:>4s} jump {m.measured:.6g} -> {m.event} "
                         f"{m.predicted:.6g} (standardized residual {m.standardized:+.2f}){flag}")
        amps = [i for i in self.misfits if i >= len(self.matches)]
        if amps:
            lines.append(f"  amplitudes that do not fit: {[i - len(self.matches) for i in amps]}")
        return "\n".join(lines)

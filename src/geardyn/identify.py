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
``identifiable``, ``message``) and the intervals of the inseparable parameters are infinite.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import scipy.stats

from . import continuation as _continuation
from .continuation.problem import GearProblem
from .continuation.sensitivity import EventSolveError, _check_params, event_system
from .model import GearModel
from .shooting import shoot
from .stroboscopic import strobe

__all__ = ["Identification", "Match", "identify"]

#: admissible intervals of the identified parameters (the fit is bounded to them)
BOUNDS = {"b": (1e-3, math.inf), "chi": (0.0, 0.95), "zeta": (1e-4, 1.0), "Wm": (1e-4, math.inf),
          "We": (0.0, math.inf)}
#: relative singular value below which a parameter combination is not determined by the data
RANK_TOL = 1e-8
#: condition number of the weighted Jacobian above which the estimates are flagged
COND_LIMIT = 1e6
UNITS = ("Omega", "rpm")
#: the reference continuation stops at REACH x the highest measured jump (or omega_range's end)
REACH = 1.25

_BRANCH_CACHE: dict = {}


@dataclass(frozen=True)
class Match:
    """One measurement and the model event it is matched to."""

    direction: str
    measured: float          # Omega (dimensionless), after unit conversion
    event: str               # the fold's name on the reference branch ("SN1", "GR2-SN2", ...)
    predicted: float         # the event's Omega at the estimate
    sigma: float


@dataclass
class Identification:
    """Result of ``geardyn.identify``.

    params : the identified names; estimate / stderr : ``{p: value}``; ci95 : ``{p: (lo, hi)}``
    (infinite where the data do not determine ``p``); covariance, correlation : n x n;
    status : "ok", "not_separable" (rank-deficient Jacobian), "ill_conditioned", "no_variance"
    (no sigma given and no degree of freedom left to estimate it), "not_converged" or
    "forward_failed"; identifiable : status is "ok" or "no_variance" with a regular Jacobian;
    message : what went wrong, in words; matches : per measurement, the matched event and its
    prediction; residuals : weighted; dof : m - n; sigma_source : "given" or "residuals";
    singular_values : of the weighted Jacobian; condition; nfev; initial : the initial guess;
    amplitude_predicted : the model's run-up amplitudes at the measured speeds (at the estimate).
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

    def summary(self) -> str:
        lines = [f"identification: {self.status} ({self.message})" if self.message
                 else f"identification: {self.status}"]
        for p in self.params:
            lo, hi = self.ci95[p]
            lines.append(f"  {p:>5s} = {self.estimate[p]:.6g}  95 % [{lo:.6g}, {hi:.6g}]")
        for m in self.matches:
            lines.append(f"  {m.direction:>4s} jump {m.measured:.6g} -> {m.event} "
                         f"{m.predicted:.6g}")
        return "\n".join(lines)


# ------------------------------------------------------------------------------------------------
def _parse_jumps(jumps) -> list[tuple[str, float]]:
    if isinstance(jumps, dict):
        unknown = set(jumps) - {"up", "down"}
        if unknown:
            raise ValueError(f"jump direction(s) {sorted(unknown)} unknown: the keys of jumps "
                             f"are 'up' or 'down'")
        items = []
        for d in ("up", "down"):
            vals = jumps.get(d, ())
            if isinstance(vals, numbers.Real):
                vals = (vals,)
            items.extend((d, v) for v in vals)
    else:
        if isinstance(jumps, str | bytes):
            raise TypeError(f"jumps must be a dict {{'up': [...], 'down': [...]}} or a sequence "
                            f"of (direction, speed) pairs, got {jumps!r}")
        items = []
        for item in jumps:
            if (isinstance(item, str | bytes) or not hasattr(item, "__len__")
                    or len(item) != 2):
                raise ValueError(f"a jump must be a (direction, speed) pair, got {item!r}")
            items.append((item[0], item[1]))
    out = []
    for d, v in items:
        if d not in ("up", "down"):
            raise ValueError(f"jump direction {d!r} unknown: a jump is 'up' or 'down'")
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise TypeError(f"a jump speed must be a real number, got {v!r}")
        if not math.isfinite(float(v)):
            raise ValueError(f"jump speed {v!r} is not finite")
        out.append((d, float(v)))
    if not out:
        raise ValueError("the measurement list is empty: give at least one jump speed")
    return out


def _to_omega(values, units, scaling, omega_range) -> np.ndarray:
    if units not in UNITS:
        raise ValueError(f"units {units!r} unknown: give speeds as 'Omega' (dimensionless) or "
                         f"'rpm' (with scaling=, a geardyn.gears Scaling)")
    v = np.asarray(values, dtype=float)
    if units == "rpm":
        if scaling is None or not hasattr(scaling, "omega_of_rpm"):
            raise ValueError("units='rpm' needs scaling= (a geardyn.gears Scaling, e.g. "
                             "OperatingPoint(...).scaling(pair)) to convert rpm to Omega")
        if np.any(v <= 0):
            raise ValueError(f"speed {float(v[v <= 0][0]):g} rpm must be > 0")
        v = np.asarray(scaling.omega_of_rpm(v), dtype=float)
    lo, hi = omega_range
    for x in v:
        if not lo <= x <= hi:
            hint = (" (speeds in rpm? pass units='rpm' and scaling=)" if units == "Omega"
                    and x > 10 * hi else "")
            raise ValueError(f"Omega = {x:g} lies outside the model's range [{lo:g}, {hi:g}] "
                             f"(omega_range){hint}")
    return v


def _parse_amplitude(amplitude, units, scaling, omega_range):
    if isinstance(amplitude, str | bytes):
        raise TypeError(f"amplitude must be a sequence of (Omega, amplitude) pairs, got "
                        f"{amplitude!r}")
    pairs = list(amplitude)
    if not pairs:
        raise ValueError("the amplitude curve is empty: give (Omega, amplitude) pairs")
    for item in pairs:
        if isinstance(item, str | bytes) or not hasattr(item, "__len__") or len(item) != 2:
            raise ValueError(f"an amplitude measurement must be an (Omega, amplitude) pair, got "
                             f"{item!r}")
    arr = np.asarray(pairs, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"the amplitude curve has a non-finite value: {pairs!r}")
    bad = np.flatnonzero(np.diff(arr[:, 0]) <= 0)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"a run-up amplitude curve must be strictly increasing in speed: "
                         f"{arr[i + 1, 0]:g} follows {arr[i, 0]:g}")
    if np.any(arr[:, 1] <= 0):
        raise ValueError(f"amplitude {float(arr[arr[:, 1] <= 0][0, 1]):g} must be > 0 (half the "
                         f"peak-to-peak of y1)")
    return _to_omega(arr[:, 0], units, scaling, omega_range), arr[:, 1].copy()


#: periods of transient at each speed of a model run-up
RUNUP_TRANSIENT = 150


class _RunUp:
    """Half peak-to-peak of y1 of the quasi-static run-up at the measured speeds."""

    def __init__(self, model, names, omegas):
        self.model, self.names, self.omegas = model, names, np.asarray(omegas, dtype=float)
        self.cache: dict = {}

    @staticmethod
    def _amp(model, y, w) -> float:
        ev = GearProblem(model, "Omega").evaluate(y, w, jacobian=False, details=True)
        if not ev.ok:
            raise EventSolveError(f"the map failed at Omega = {w:g}: {ev.message}")
        return 0.5 * (ev.y1_max - ev.y1_min)

    def __call__(self, theta):
        key = tuple(np.asarray(theta, dtype=float).tolist())
        hit = self.cache.get(key)
        if hit is not None:
            return hit
        values = dict(zip(self.names, key, strict=True))
        model = self.model.replace(**values)
        y = np.array(model.replace(Omega=float(self.omegas[0])).static_equilibrium)
        vals, rows = [], []
        for w in self.omegas:
            mw = model.replace(Omega=float(w))
            y = strobe(mw, y, periods=RUNUP_TRANSIENT).y
            orb = shoot(mw, y)
            if not (orb.converged and orb.stable):
                raise EventSolveError(f"the run-up at {values} has no stable period-1 orbit at "
                                      f"Omega = {w:g} ({orb.message or 'unstable'})")
            y = orb.y0
            jac = GearProblem(mw, "Omega").evaluate(y, float(w), details=False).jac
            row = []
            for p in self.names:
                v = float(values[p])
                dy = -np.linalg.solve(jac - np.eye(2), GearProblem(mw, p).dG_dmu(y, v))
                h = 1e-6 * max(1.0, abs(v))
                up = self._amp(mw.replace(**{p: v + h}), y + h * dy, float(w))
                dn = self._amp(mw.replace(**{p: v - h}), y - h * dy, float(w))
                row.append((up - dn) / (2 * h))
            vals.append(self._amp(mw, y, float(w)))
            rows.append(row)
        out = (np.array(vals), np.array(rows).reshape(len(self.omegas), len(self.names)))
        if len(self.cache) > 64:
            self.cache.clear()
        self.cache[key] = out
        return out


def _reference_branch(model: GearModel, omega_range):
    key = (model, omega_range)
    br = _BRANCH_CACHE.get(key)
    if br is None:
        m = model.replace(Omega=omega_range[0])
        br = _continuation(m, "Omega", list(m.static_equilibrium), omega_range[1])
        if len(_BRANCH_CACHE) > 16:
            _BRANCH_CACHE.clear()
        _BRANCH_CACHE[key] = br
    return br


def jump_events(branch) -> dict:
    """The folds of a period-1 branch where a sweep jumps: ``{"up": [...], "down": [...]}``
    (SN and GR-SN special points whose one side is stable; up: the stable side below)."""
    out = {"up": [], "down": []}
    for sp in branch.special_points:
        if sp.kind not in ("SN", "GR-SN") or not sp.located or "non-smooth" in sp.note:
            continue
        before_stable = not sp.label_before.startswith("U")
        after_stable = not sp.label_after.startswith("U")
        if before_stable == after_stable:
            continue
        i = sp.index if before_stable else min(sp.index + 1, len(branch) - 1)
        side = float(branch.param[i])
        if side == sp.value:
            continue
        out["up" if side < sp.value else "down"].append(sp)
    return out


class _Forward:
    """The matched events as functions of the parameters (solved and differentiated)."""

    def __init__(self, sps, names, base_values):
        self.names = names
        self.systems = [event_system(sp) for sp in sps]
        self.labels = [sp.name or sp.kind for sp in sps]
        base = dict(zip(names, np.asarray(base_values, dtype=float).tolist(), strict=True))
        self.counts = [sy.evaluate(np.append(sp.y0, sp.value), base)[2]
                       for sy, sp in zip(self.systems, sps, strict=True)]
        self.solved = [[(np.array(base_values), np.append(sp.y0, sp.value))] for sp in sps]
        self.cache: dict = {}
        self.nsolve = 0

    def _solve(self, k, theta):
        sys_, hist = self.systems[k], self.solved[k]
        th0, u0 = min(hist, key=lambda h: float(np.max(np.abs(h[0] - theta))))
        values = dict(zip(self.names, theta.tolist(), strict=True))
        # homotopy from the nearest solved point, the sensitivities as predictor
        cur_th, cur_u, frac, u = th0, u0, 1.0, None
        for _ in range(12):
            target = theta if frac == 1.0 else cur_th + frac * (theta - cur_th)
            tv = dict(zip(self.names, target.tolist(), strict=True))
            cv = dict(zip(self.names, cur_th.tolist(), strict=True))
            try:
                du, _ = sys_.derivatives(cur_u, cv, self.names)
                u_pred = cur_u + du @ (target - cur_th)
                u_new = sys_.solve(u_pred, tv)
                # the same fold: Newton stays near the predictor and the orbit keeps its
                # impacts (a fold that crossed a grazing is no longer this event)
                near = np.max(np.abs(u_new - u_pred)) <= \
                    0.5 * np.max(np.abs(u_pred - cur_u)) + 1e-6
                same = sys_.evaluate(u_new, tv)[2] == self.counts[k]
                if not (near and same):
                    raise EventSolveError("Newton left the fold")
            except (EventSolveError, np.linalg.LinAlgError):
                frac *= 0.5
                continue
            hist.append((np.array(target), u_new))
            if frac == 1.0:
                u = u_new
                break
            cur_th, cur_u, frac = np.array(target), u_new, 1.0
        if u is None:
            raise EventSolveError(f"the fold {self.labels[k]} could not be followed to "
                                  f"{values}")
        if len(hist) > 32:
            del hist[1:-16]
        du, cond = sys_.derivatives(u, values, self.names)
        return float(u[-1]), du[-1], cond

    def __call__(self, theta, ks):
        """Values and parameter derivatives of the events ``ks`` at ``theta``."""
        theta = np.asarray(theta, dtype=float)
        key = tuple(theta.tolist())
        vals, rows = [], []
        for k in ks:
            hit = self.cache.get((key, k))
            if hit is None:
                v, d, _ = self._solve(k, theta)
                hit = (v, d)
                if len(self.cache) > 512:
                    self.cache.clear()
                self.cache[(key, k)] = hit
            vals.append(hit[0])
            rows.append(hit[1])
        self.nsolve += 1
        return np.array(vals), np.array(rows).reshape(len(ks), len(self.names))

    def value(self, theta, k) -> float:
        """The event ``k`` at ``theta``, NaN where it cannot be followed there."""
        try:
            return float(self(theta, (k,))[0][0])
        except EventSolveError:
            return math.nan


def identify(model, jumps=None, *, amplitude=None, params=("b", "chi"), sigma=None,
             rel_sigma=None, amplitude_sigma=None, units: str = "Omega", scaling=None,
             omega_range=(0.2, 2.0), max_nfev: int = 50) -> Identification:
    """Estimate ``params`` of ``model`` from measured jump speeds of up and down sweeps.

    model : the ``GearModel`` with every parameter known except ``params``, whose values are
        the initial guess.
    jumps : ``{"up": [...], "down": [...]}`` or a sequence of ``(direction, speed)`` pairs: the
        speeds where the response jumps in an up (run-up) or down (run-down) sweep.  Each is
        matched to the nearest fold of its direction of the period-1 branch at the guess.
    amplitude : a measured run-up amplitude curve, ``(Omega, amplitude)`` pairs with Omega
        strictly increasing; amplitude = half the peak-to-peak of y1 over one period.  The model
        response is a quasi-static run-up: from the static equilibrium at the first speed, at
        each speed a transient of ``RUNUP_TRANSIENT`` periods from the previous state, then the
        period-1 orbit by shooting (it must be a stable period-1 orbit); its parameter
        derivatives by the implicit function theorem on ``P(y) = y``.  Jumps and amplitudes
        may be given together (one residual vector).
    params : the names to estimate (of ``b``, ``chi``, ``zeta``, ``Wm``, ``We``, ...).
    sigma : measurement standard deviation(s) in Omega (scalar or one per jump); rel_sigma :
        the same relative to each measurement (jumps and amplitudes); amplitude_sigma : of the
        amplitudes (absolute; default rel_sigma x amplitude); none: one common sigma estimated
        from the residuals.
    units : ``"Omega"`` (dimensionless) or ``"rpm"`` (pinion speed; ``scaling`` is then a
        ``geardyn.gears.Scaling``, e.g. ``OperatingPoint(...).scaling(pair)``).
    omega_range : the admissible Omega interval: measurements outside it are an error; the
        reference branch is continued from its lower end (static equilibrium, permanent
        contact) to ``REACH`` times the highest jump (at most its upper end).

    Returns an ``Identification`` (estimates, 95 % intervals, a status saying whether the data
    separate the parameters).
    """
    if not isinstance(model, GearModel):
        raise TypeError(f"model must be a geardyn.GearModel (the initial guess), got "
                        f"{type(model).__name__}")
    if jumps is None and amplitude is None:
        raise ValueError("give the measurements: jumps (the jump speeds of up and down sweeps) "
                         "or amplitude (a run-up amplitude curve)")
    names = _check_params(params, model, "Omega")
    for p in names:
        if p not in BOUNDS:
            raise ValueError(f"parameter {p!r} cannot be identified from jumps; identifiable "
                             f"parameters are {sorted(BOUNDS)}")
    try:
        lo, hi = (float(x) for x in omega_range)
    except (TypeError, ValueError):
        raise ValueError(f"omega_range must be two numbers (lo, hi), got {omega_range!r}") \
            from None
    if not 0 < lo < hi:
        raise ValueError(f"omega_range must satisfy 0 < lo < hi, got {omega_range!r}")
    items = _parse_jumps(jumps) if jumps is not None else []
    omega = _to_omega([v for _, v in items], units, scaling, (lo, hi))
    directions = [d for d, _ in items]
    curve = _parse_amplitude(amplitude, units, scaling, (lo, hi)) if amplitude is not None \
        else None
    m, n = len(items), len(names)

    if sigma is not None and rel_sigma is not None:
        raise ValueError("give sigma or rel_sigma, not both")
    if sigma is not None and not items:
        raise ValueError("sigma is the jumps' measurement error; for amplitudes give "
                         "amplitude_sigma (or rel_sigma)")
    if sigma is not None:
        s = np.broadcast_to(np.asarray(sigma, dtype=float), (m,)).copy() if np.ndim(sigma) == 0 \
            else np.asarray(sigma, dtype=float)
        if s.shape != (m,):
            raise ValueError(f"sigma must be one number or one per measurement ({m}), got "
                             f"shape {s.shape}")
        if units == "rpm":
            s = s * (omega / np.asarray([v for _, v in items]))
    elif rel_sigma is not None:
        s = float(rel_sigma) * omega
    else:
        s = np.ones(m)
    if not np.all(np.isfinite(s) & (s > 0)):
        given = sigma if sigma is not None else rel_sigma
        raise ValueError(f"sigma must be finite and > 0, got {given!r}")
    known = sigma is not None or rel_sigma is not None
    if curve is not None:
        ma = len(curve[0])
        if amplitude_sigma is not None:
            sa = np.asarray(amplitude_sigma, dtype=float)
            sa = np.full(ma, float(sa)) if sa.ndim == 0 else sa
            if sa.shape != (ma,):
                raise ValueError(f"amplitude_sigma must be one number or one per amplitude "
                                 f"({ma}), got shape {sa.shape}")
        elif rel_sigma is not None:
            sa = float(rel_sigma) * curve[1]
        else:
            sa = np.ones(ma)
        if not np.all(np.isfinite(sa) & (sa > 0)):
            raise ValueError(f"amplitude_sigma must be finite and > 0, got {amplitude_sigma!r}")
        amp_known = amplitude_sigma is not None or rel_sigma is not None
        if items and amp_known != known:
            raise ValueError("give the errors of both jumps and amplitudes (sigma or rel_sigma, "
                             "and amplitude_sigma), or of neither")
        known = known or amp_known
        s = np.concatenate([s, sa])
        obs = np.concatenate([omega, curve[1]])
    else:
        obs = omega

    theta0 = np.array([float(getattr(model, p)) for p in names])
    runup = _RunUp(model, names, curve[0]) if curve is not None else None
    # the reference branch needs to reach just beyond the highest jump (its folds lie below)
    events = (jump_events(_reference_branch(model, (lo, min(hi, REACH * float(np.max(omega))))))
              if items else {"up": [], "down": []})
    for d, w in zip(directions, omega, strict=True):
        if not events[d]:
            raise ValueError(f"the model at the initial guess has no {d!r} jump (no fold with a "
                             f"stable side {'below' if d == 'up' else 'above'} it) in Omega "
                             f"[{lo:g}, {hi:g}]; the {d} jump at Omega = {w:g} cannot be matched")
    cands = [(d, sp) for d in ("up", "down") if d in directions for sp in events[d]]
    fwd = _Forward([sp for _, sp in cands], names, theta0)

    def match(theta) -> tuple:
        """Each measurement's nearest fold of its direction at ``theta``."""
        pred = [fwd.value(theta, k) for k in range(len(cands))]
        out = []
        for d, w in zip(directions, omega, strict=True):
            ks = [k for k, (dk, _) in enumerate(cands) if dk == d and math.isfinite(pred[k])]
            if not ks:
                raise ValueError(f"no {d!r} fold of the model can be followed to "
                                 f"{dict(zip(names, theta.tolist(), strict=True))}")
            out.append(min(ks, key=lambda k, w=w: abs(pred[k] - w)))
        return tuple(out)

    def forward(th, index):
        """Model values and derivatives of all measurements (jumps, then amplitudes)."""
        vals, rows = fwd(th, index) if index else (np.empty(0), np.empty((0, n)))
        if runup is not None:
            va, ra = runup(th)
            vals, rows = np.concatenate([vals, va]), np.vstack([rows, ra])
        return vals, rows

    m = len(obs)
    lb = np.array([BOUNDS[p][0] for p in names])
    ub = np.array([BOUNDS[p][1] for p in names])
    theta = np.clip(theta0, lb, ub)
    index = match(theta)
    nfev = 0
    # fit, re-match the measurements to the folds at the estimate, refit until stable
    for _ in range(5):
        def fun(th, index=index):
            try:
                vals, _ = forward(th, index)
            except EventSolveError:
                return np.full(m, 1e3)
            return (vals - obs) / s

        def jac(th, index=index):
            try:
                _, rows = forward(th, index)
            except EventSolveError:
                return np.zeros((m, n))
            return rows / s[:, None]

        sol = scipy.optimize.least_squares(fun, theta, jac=jac, bounds=(lb, ub), method="trf",
                                           x_scale="jac", max_nfev=max_nfev, xtol=1e-12,
                                           ftol=1e-12, gtol=1e-12)
        nfev += int(sol.nfev)
        theta = sol.x
        new = match(theta)
        if new == index:
            break
        index = new
    status, message = "ok", ""
    try:
        vals, rows = forward(theta, index)
    except EventSolveError as exc:
        vals, rows = np.full(m, math.nan), np.full((m, n), math.nan)
        status, message = "forward_failed", f"the model events could not be solved: {exc}"
    r = (vals - obs) / s
    jw = rows / s[:, None]
    n_events = len(set(index)) + (0 if curve is None else len(curve[0]))
    dof = m - n
    sv = np.linalg.svd(jw, compute_uv=False) if np.all(np.isfinite(jw)) else np.full(n, np.nan)
    full_sv = np.concatenate([sv, np.zeros(max(0, n - len(sv)))])
    cond = float(full_sv[0] / full_sv[-1]) if full_sv[-1] > 0 else math.inf
    inf_params: set = set()
    if status == "ok":
        if not sol.success:
            status, message = "not_converged", f"least squares did not converge: {sol.message}"
        rank_def = m < n or not full_sv[-1] > RANK_TOL * full_sv[0]
        if rank_def:
            _, _, vt = np.linalg.svd(jw, full_matrices=True)
            null = vt[int(np.sum(full_sv > RANK_TOL * full_sv[0])):]
            inf_params = {p for k, p in enumerate(names) if np.any(np.abs(null[:, k]) > 1e-6)}
            combo = ", ".join(sorted(inf_params))
            status = "not_separable"
            message = (f"the data cannot separate the parameters: {m} measurement"
                       f"{'s' if m != 1 else ''} of {n_events} distinct quantit"
                       f"{'ies' if n_events != 1 else 'y'} for {n} parameters "
                       f"({', '.join(names)}); not determined: {combo} (rank "
                       f"{int(np.sum(full_sv > RANK_TOL * full_sv[0]))} < {n})")
        elif cond > COND_LIMIT:
            status = "ill_conditioned"
            message = (f"the weighted Jacobian is ill conditioned (condition {cond:.3g} > "
                       f"{COND_LIMIT:g}): the parameters are barely separable by these data")
    sigma_source = "given" if known else "residuals"
    scale, quant = 1.0, float(scipy.stats.norm.ppf(0.975))
    if not known:
        if dof > 0:
            scale = float(r @ r) / dof
            quant = float(scipy.stats.t.ppf(0.975, dof))
        elif status == "ok":
            status = "no_variance"
            message = (f"{m} measurements for {n} parameters leave no degree of freedom to "
                       f"estimate the measurement error: pass sigma or rel_sigma")
            scale = math.nan
    if status in ("not_separable", "forward_failed") or not np.all(np.isfinite(jw)):
        cov = np.full((n, n), math.nan)
        cov_ok = np.linalg.pinv(jw.T @ jw) * scale if np.all(np.isfinite(jw)) else cov
        se = np.sqrt(np.abs(np.diag(cov_ok)))
        se = np.array([math.inf if p in inf_params or status == "forward_failed" else se[k]
                       for k, p in enumerate(names)])
    else:
        cov = np.linalg.inv(jw.T @ jw) * scale
        se = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(np.sqrt(np.diag(cov)), np.sqrt(np.diag(cov)))
    est = {p: float(theta[k]) for k, p in enumerate(names)}
    ci = {p: (float(theta[k] - quant * se[k]), float(theta[k] + quant * se[k]))
          for k, p in enumerate(names)}
    matches = [Match(d, float(w), cands[index[i]][1].name, float(vals[i]), float(s[i]))
               for i, (d, w) in enumerate(zip(directions, omega, strict=True))]
    amp_pred = vals[len(items):] if curve is not None else np.empty(0)
    identifiable = status in ("ok", "no_variance")
    return Identification(names, est, {p: float(se[k]) for k, p in enumerate(names)}, ci, cov,
                          corr, status, identifiable, message, matches, r, dof, sigma_source,
                          full_sv, cond, nfev,
                          {p: float(theta0[k]) for k, p in enumerate(names)},
                          np.asarray(amp_pred, dtype=float))

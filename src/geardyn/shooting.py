"""Periodic orbits by shooting: Newton's method on ``G(y0) = P^n(y0) - y0``.

The Jacobian is ``DG = M - I`` with the exact monodromy ``M = D P^n`` of the non-smooth flow
(product of the regions' state-transition matrices between located crossings).  Steps are
damped by backtracking on ``|G|``; failure is a reported status, never an exception from the
kernel or an endless loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _checks
from .floquet import is_stable, multipliers
from .flow import STATUS_TEXT, as_model_states, orbit_flow, require_pwl_model
from .kernels import layout as L
from .models.gear import GearModel
from .stroboscopic import DEFAULT_BOUND, map_orbit


@dataclass(frozen=True)
class PeriodicOrbit:
    """A fixed point of ``P^n`` and what characterises it.

    Attributes
    ----------
    model, y0, period : the model, the state on the section tau = 0 and the multiplicity n.
    monodromy, multipliers, stable : ``D P^n`` at ``y0``, its eigenvalues (by decreasing
        modulus) and whether all lie inside the unit circle.
    label : ``"n-p-q"`` (impacts with y = b and y = -b over the n periods), prefixed with "U"
        when unstable, as in the seed.
    p, q : impact counts over the n periods.
    grazing_plus, grazing_minus : signed distance ``y1 - b`` (``y1 + b``) at the velocity turning
        point nearest to ``y1 = b`` (``-b``); continuous through grazing, zero at grazing.
    turning_points : (k, 2) array of (tau, y1) of every velocity turning point over n periods.
    y1_min, y1_max : extrema of y1 over the orbit.
    converged, iterations, residual, message : the Newton status.
    status : the map's status along the orbit: 0 ok, 1 diverged, 2 chattering.  An orbit whose
        trajectory did not complete its n periods is no orbit: its label is ``"diverged"`` or
        ``"chattering"``, it is not stable and not converged, and its monodromy and
        multipliers are NaN.
    """

    model: GearModel
    y0: np.ndarray
    period: int
    monodromy: np.ndarray
    multipliers: np.ndarray
    stable: bool
    label: str
    p: int
    q: int
    grazing_plus: float
    grazing_minus: float
    turning_points: np.ndarray = field(repr=False)
    y1_min: float
    y1_max: float
    converged: bool
    iterations: int
    residual: float
    message: str
    status: int = L.STATUS_OK

    @property
    def poincare_points(self) -> np.ndarray:
        """The n points of the orbit on the section (y0 first)."""
        _, _, _, _, pts = map_orbit(self.model, self.y0, self.period, monodromy=False)
        return np.vstack((self.y0, pts[:-1]))


def orbit_label(period: int, p: int, q: int, stable: bool) -> str:
    """The gear pair's label ``"n-p-q"``: period n, p entries into contact and q into back
    contact over the n periods, prefix ``U`` when unstable (``counts_label`` of ``(p, q)``)."""
    return counts_label(period, (p, q), stable)


def counts_label(period: int, counts, stable: bool, named=()) -> str:
    """``"n-c1-c2-..."`` from the period and a model's label counts, ``U`` prefix when unstable
    (the one label rule: ``orbit_label``, ``model_label``, the diagrams' run labels); ``named``
    ``(name, count)`` pairs follow as ``-<name><count>`` where the count is not zero (e.g.
    ``"1-2-0-ch1"``: one chatter sequence, ``"-sl2"``: two sliding phases)."""
    parts = [str(int(c)) for c in (period, *counts)]
    parts += [f"{name}{int(c)}" for name, c in named if int(c)]
    return ("" if stable else "U") + "-".join(parts)


#: the label of a trajectory that did not complete its periods, by kernel status
FAILED_LABELS = {L.STATUS_DIVERGENT: "diverged", L.STATUS_EVENT_OVERFLOW: "chattering"}


def characterise(model: GearModel, y0, period: int, *, converged=True, iterations=0,
                 residual=0.0, message="", n_steps=None) -> PeriodicOrbit:
    """Evaluate multipliers, label and grazing data of the (assumed periodic) orbit from y0."""
    y0 = np.asarray(y0, dtype=float)
    _, jac, st, log, _ = map_orbit(model, y0, period, monodromy=True, n_steps=n_steps)
    status = int(st[L.ST_STATUS])
    if status != L.STATUS_OK:  # no orbit: never labelled or classified
        text = _status_text(status)
        return PeriodicOrbit(model=model, y0=y0.copy(), period=period,
                             monodromy=np.full((2, 2), np.nan),
                             multipliers=np.full(2, complex(np.nan, np.nan)), stable=False,
                             label=FAILED_LABELS.get(status, text), p=int(st[L.ST_P]),
                             q=int(st[L.ST_Q]), grazing_plus=float(st[L.ST_GPLUS]),
                             grazing_minus=float(st[L.ST_GMINUS]),
                             turning_points=np.empty((0, 2)), y1_min=float(st[L.ST_YMIN]),
                             y1_max=float(st[L.ST_YMAX]), converged=False,
                             iterations=iterations, residual=float("inf"),
                             message=message if text in message else
                             (f"{message}; {text}" if message else text), status=status)
    mults = multipliers(jac)
    stable = is_stable(mults)
    p, q = int(st[L.ST_P]), int(st[L.ST_Q])
    tps = log[log[:, 3] == L.EV_TURNING][:, :2]
    return PeriodicOrbit(model=model, y0=y0.copy(), period=period, monodromy=jac,
                         multipliers=mults, stable=stable, label=orbit_label(period, p, q, stable),
                         p=p, q=q, grazing_plus=float(st[L.ST_GPLUS]),
                         grazing_minus=float(st[L.ST_GMINUS]), turning_points=tps,
                         y1_min=float(st[L.ST_YMIN]), y1_max=float(st[L.ST_YMAX]),
                         converged=converged, iterations=iterations, residual=residual,
                         message=message)


def shoot(model: GearModel, guess, period: int = 1, *, tol: float = 1e-11,
          max_iter: int = 60, bound: float = DEFAULT_BOUND,
          n_steps: int | None = None) -> PeriodicOrbit:
    """Find an n-periodic orbit near ``guess``, with its Floquet multipliers.

    Damped Newton on ``G(y) = P^n(y) - y = 0`` with the exact Jacobian ``M - I`` (``M`` the
    monodromy matrix of the n-periodic orbit, saltation matrices of crossings, impacts and
    sliding included).  Converged when ``|G|_inf <= tol (1 + |y|_inf)``.

    Parameters
    ----------
    model : PiecewiseLinearModel
        ``GearModel`` or any model of ``geardyn.models``.
    guess : array_like, shape (d,)
        A state on the section ``tau = 0`` near the orbit.
    period : int
        The orbit's period n in forcing periods (>= 1).
    tol : float
        Relative residual tolerance (> 0).
    max_iter : int
        Newton iterations at most (>= 1).
    bound : float
        A trajectory leaving ``|y_i| <= bound`` is divergent.
    n_steps : int, optional
        Grid steps per period (default: ``geardyn.limits.default_steps``).

    Returns
    -------
    PeriodicOrbit or ModelOrbit
        The orbit (fixed point, monodromy, multipliers, stability, label ``n-p-q``) with its
        status (``converged``, ``iterations``, ``residual``, ``message``); when not converged
        its other fields describe the last iterate.  The gear pair gives a ``PeriodicOrbit``,
        other models a ``ModelOrbit`` with per-surface counts and extrema.

    Raises
    ------
    ValueError
        ``guess`` of the wrong shape or not finite; ``period``, ``tol`` or ``max_iter`` out of
        range.

    Examples
    --------
    >>> import geardyn
    >>> orb = geardyn.shoot(geardyn.GearModel.seed_study(Omega=0.61), [0.8, 0.0])
    >>> orb.converged, orb.stable, orb.label, bool(orb.residual < 1e-10)
    (True, True, '1-0-0', True)
    """
    if not _checks.has_fast_path(model):
        return shoot_model(model, guess, period, tol=tol, max_iter=max_iter, bound=bound,
                           n_steps=n_steps)
    y, single = _checks.as_states(guess, "guess")
    if not single:
        raise ValueError(f"guess must be one state of shape (2,), got shape {np.shape(guess)}")
    y = y[0]
    period, tol, max_iter = _newton_settings(period, tol, max_iter)

    def residual_of(state):
        x, jac, st, _, _ = map_orbit(model, state, period, monodromy=True, bound=bound,
                                     log_capacity=0, n_steps=n_steps)
        return x - state, jac, int(st[L.ST_STATUS])

    g, jac, status = residual_of(y)
    if status != L.STATUS_OK:
        return characterise(model, y, period, converged=False, iterations=0,
                            residual=float("inf"), message=_status_text(status), n_steps=n_steps)
    y, norm, converged, message, it = newton_fixed_point(residual_of, y, g, jac, tol, max_iter)
    return characterise(model, y, period, converged=converged, iterations=it, residual=norm,
                        message=message, n_steps=n_steps)


def _newton_settings(period, tol, max_iter) -> tuple[int, float, int]:
    """``period``, ``tol``, ``max_iter`` of ``shoot`` / ``shoot_model``, validated."""
    return (_checks.as_count(period, "period", 1), _checks.as_positive(tol, "tol"),
            _checks.as_count(max_iter, "max_iter", 1))


def newton_fixed_point(residual_of, y, g, jac, tol, max_iter):
    """Damped Newton on ``G(y) = P^n(y) - y`` with Jacobian ``M - I`` (any dimension).

    ``residual_of(y) -> (G, M, status)`` (status 0 when the map completed); ``g``, ``jac`` are
    its values at the start ``y``.  Steps are halved until ``|G|_inf`` decreases.  Returns
    ``(y, |G|_inf, converged, message, iterations)``; converged when
    ``|G|_inf <= tol (1 + |y|_inf)``.
    """
    d = len(y)
    norm = float(np.max(np.abs(g)))
    message = f"no convergence in {max_iter} iterations"
    converged = False
    it = 0
    for it in range(1, max_iter + 1):
        if norm <= tol * (1.0 + float(np.max(np.abs(y)))):
            converged, message, it = True, "converged", it - 1
            break
        a = jac - np.eye(d)
        if abs(np.linalg.det(a)) < 1e-14 * max(1.0, np.abs(a).max() ** d):
            message = "singular Jacobian M - I (multiplier at +1)"
            break
        dy = np.linalg.solve(a, -g)
        lam = 1.0
        while True:
            y_try = y + lam * dy
            g_try, jac_try, status = residual_of(y_try)
            n_try = float(np.max(np.abs(g_try))) if status == 0 else float("inf")
            if n_try < (1.0 - 0.25 * lam) * norm or (n_try < norm and lam < 1.0 / 64):
                break
            lam *= 0.5
            if lam < 1.0 / 1024:
                break
        if not n_try < norm:
            if norm <= 1e3 * tol * (1.0 + float(np.max(np.abs(y)))):
                converged, message = True, "converged (at rounding level)"
            else:
                message = "line search failed: no decrease of |P^n(y) - y|"
            break
        y, g, jac, norm = y_try, g_try, jac_try, n_try
    else:
        if norm <= tol * (1.0 + float(np.max(np.abs(y)))):
            converged, message = True, "converged"
    return y, norm, converged, message, it


def _status_text(status: int) -> str:
    if status == L.STATUS_DIVERGENT:
        return "trajectory diverged"
    if status == L.STATUS_EVENT_OVERFLOW:
        return "chattering: too many crossings in one step"
    return f"kernel status {status}"


# -- any PiecewiseLinearModel ---------------------------------------------------------------------
@dataclass(frozen=True)
class ModelOrbit:
    """A fixed point of ``P^n`` of any model and what characterises it.

    label : ``"n-c1-c2-..."`` with the counts of the model's ``label_events`` over the n
        periods, prefixed with "U" when unstable; "diverged" etc. when the map failed.
    crossings (m, 2) : crossings of every surface in direction -1 / +1 (impacts included).
    grazing (m,) : ``n_i . x - c_i`` at the turning point nearest to each surface (continuous
        through grazing, zero at grazing; 1e300 when the surface function has none).
    s_min, s_max (m,) : extrema of the surface functions; sticking, chatter_cut : sticking
        phases entered and chatter sequences accumulated over the n periods; sliding : sliding
        phases entered.
    """

    model: object
    y0: np.ndarray
    period: int
    monodromy: np.ndarray
    multipliers: np.ndarray
    stable: bool
    label: str
    crossings: np.ndarray
    grazing: np.ndarray
    s_min: np.ndarray
    s_max: np.ndarray
    sticking: int
    chatter_cut: int
    converged: bool
    iterations: int
    residual: float
    message: str
    status: int = 0
    sliding: int = 0


def model_label(model, period: int, stats, stable: bool) -> str:
    """``"n-c1-c2-..."`` (``U`` prefix when unstable) from the model's label events, impacts of
    chatter sequences not counted, then the chatter sequences and sliding phases by name
    (``FlowStats.named_counts``)."""
    return counts_label(period, stats.label_counts(model.description.label_events), stable,
                        stats.named_counts())


def characterise_model(model, y0, period: int, *, converged=True, iterations=0, residual=0.0,
                       message="", n_steps=None) -> ModelOrbit:
    """Multipliers, label, crossings and grazing data of the (assumed periodic) orbit from y0."""
    y0 = np.asarray(y0, dtype=float)
    _, jac, stats, _, _ = orbit_flow(model, y0, period, monodromy=True, log_capacity=0,
                                     n_steps=n_steps)
    status = int(stats.status)
    ok = status == 0
    mults = multipliers(jac) if ok else np.full(len(y0), complex(np.nan, np.nan))
    stable = bool(ok and is_stable(mults))
    if not ok:
        text = STATUS_TEXT.get(status, f"kernel status {status}")
        message = f"{message}; {text}" if message and text not in message else (message or text)
    return ModelOrbit(model=model, y0=y0.copy(), period=period,
                      monodromy=jac if ok else np.full_like(jac, np.nan), multipliers=mults,
                      stable=stable,
                      label=model_label(model, period, stats, stable) if ok else "failed",
                      crossings=stats.crossings, grazing=stats.grazing, s_min=stats.s_min,
                      s_max=stats.s_max, sticking=int(stats.sticking),
                      chatter_cut=int(stats.chatter_cut), converged=converged and ok,
                      iterations=iterations, residual=residual if ok else float("inf"),
                      message=message, status=status, sliding=int(stats.sliding))


def shoot_model(model, guess, period: int = 1, *, tol: float = 1e-11, max_iter: int = 60,
                bound: float = DEFAULT_BOUND, n_steps: int | None = None) -> ModelOrbit:
    """``shoot`` for any ``PiecewiseLinearModel``: damped Newton on ``P^n(y) - y`` with the exact
    monodromy (saltation matrices of crossings and impacts included)."""
    require_pwl_model(model)
    y, single = as_model_states(model, guess, "guess")
    if not single:
        raise ValueError(f"guess must be one state of shape ({model.dimension},), got shape "
                         f"{np.shape(guess)}")
    y = y[0]
    period, tol, max_iter = _newton_settings(period, tol, max_iter)

    def residual_of(state):
        x, jac, stats, _, _ = orbit_flow(model, state, period, monodromy=True, bound=bound,
                                         log_capacity=0, n_steps=n_steps)
        return x - state, jac, int(stats.status)

    g, jac, status = residual_of(y)
    if status != 0:
        return characterise_model(model, y, period, converged=False, residual=float("inf"),
                                  message=STATUS_TEXT.get(status, ""), n_steps=n_steps)
    y, norm, converged, message, it = newton_fixed_point(residual_of, y, g, jac, tol, max_iter)
    return characterise_model(model, y, period, converged=converged, iterations=it,
                              residual=norm, message=message, n_steps=n_steps)

"""Sensitivities of located events to the model parameters (fault fingerprints, seed §4.4).

A located special point of a branch in ``mu`` (usually ``Omega``) is a regular solution
``u = (y, mu)`` of its *defining system* ``F(u, p) = 0``:

* SN (and the fold of a GR-SN):  ``P^n(y; mu, p) - y = 0``,  ``det(D P^n - I) = 0``;
* PD:                            ``P^n(y; mu, p) - y = 0``,  ``det(D P^n + I) = 0``;
* GR:                            ``P^n(y; mu, p) - y = 0``,  ``y1(t*) - c = 0`` with ``t*`` the
  tracked velocity turning point (the one that grazes the surface ``y1 = c``).

By the implicit function theorem ``du/dp = -F_u^{-1} F_p``, so ``dmu_event/dp`` is the last
component.  ``D P^n`` is the exact monodromy of the map; the other partial derivatives
(of ``P^n`` in ``mu`` and ``p``, of the test function in ``y``, ``mu`` and ``p``) are central
finite differences of the exact map at the point (relative step ``step``).  Nothing is obtained
by re-running continuations.  ``EventSystem`` also solves the defining system at other parameter
values (Newton, with the sensitivities as predictor), which is the forward model of
``geardyn.identify``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .branch import SpecialPoint
from .problem import GearProblem, ModelProblem, problem_for

__all__ = ["DEFAULT_PARAMS", "EventSensitivity", "EventSystem", "sensitivities"]

DEFAULT_PARAMS = ("b", "chi", "zeta", "Wm")
#: the located point must satisfy its defining system to this (inf norm) before Newton refines it
ACCEPT_RESIDUAL = 1e-5


class EventSolveError(RuntimeError):
    """Newton on the defining system of an event did not converge."""


@dataclass
class EventSensitivity:
    """``d value / d p`` of one event (``sens["b"]`` = ``sens.derivatives["b"]``).

    name, kind, param : the event and the parameter it is located in; value, y0 : the event
    refined by Newton on its defining system (``residual`` after refinement);
    derivatives : ``{p: d value / d p}``; state_derivatives : ``{p: d y0 / d p}``;
    condition : the condition number of ``F_u`` (large: the system is nearly singular and the
    derivatives unreliable); note : remarks (what defining system was used).
    """

    name: str
    kind: str
    param: str
    value: float
    y0: np.ndarray
    derivatives: dict
    state_derivatives: dict
    residual: float
    condition: float
    note: str = ""
    system: EventSystem | None = field(default=None, repr=False)

    def __getitem__(self, p: str) -> float:
        return self.derivatives[p]


class EventSystem:
    """The defining system ``F(y, mu; p) = 0`` of one event kind of one model.

    model : the model at the point (its ``param`` field is overwritten by ``mu``); param : the
    continued parameter; period : n; kind : "SN", "PD" or "GR" (a "GR-SN" is solved as its
    fold); boundary : the grazed surface value (GR); phase : the phase in [0, 1) of the grazing
    turning point (GR); step : relative finite-difference step.
    """

    def __init__(self, model, param: str, period: int, kind: str, *, boundary: float = math.nan,
                 phase: float = math.nan, step: float = 1e-6):
        self.model = model
        self.param = param
        self.period = int(period)
        self.kind = "SN" if kind == "GR-SN" else kind
        if self.kind not in ("SN", "PD", "GR"):
            raise ValueError(f"sensitivities exist for SN, PD, GR and GR-SN events, not {kind!r}")
        self.boundary = float(boundary)
        self.phase = float(phase)
        self.step = float(step)
        self._problems: dict = {}
        self.dim = problem_for(model, param, self.period).dim

    # -- evaluation ----------------------------------------------------------------------------
    def problem(self, values: dict):
        key = tuple(sorted(values.items()))
        prob = self._problems.get(key)
        if prob is None:
            model = self.model.replace(**values) if values else self.model
            prob = problem_for(model, self.param, self.period)
            if len(self._problems) > 64:
                self._problems.clear()
            self._problems[key] = prob
        return prob

    def _surface(self, prob, mu) -> int:
        bounds = np.asarray(prob.boundaries_at(mu), dtype=float)
        if self.boundary > 0 and isinstance(prob, GearProblem):
            return 0
        if self.boundary < 0 and isinstance(prob, GearProblem):
            return 1
        return int(np.argmin(np.abs(bounds - self.boundary)))

    def evaluate(self, u, values: dict) -> tuple[np.ndarray, np.ndarray, int]:
        """``F(u; p)`` (length dim + 1), ``D P^n`` at ``u`` and the number of surface crossings
        of the orbit (the sum of its impact signature)."""
        u = np.asarray(u, dtype=float)
        y, mu = u[:-1], float(u[-1])
        prob = self.problem(values)
        rule = prob.check_value(mu)
        if rule is not None:
            raise EventSolveError(f"{self.param} = {mu!r} is not admissible: {rule}")
        ev = prob.evaluate(y, mu, jacobian=True, details=True)
        if not ev.ok:
            raise EventSolveError(f"the map failed at {self.param} = {mu:.10g}: {ev.message}")
        eye = np.eye(self.dim)
        if self.kind == "SN":
            tau = float(np.linalg.det(ev.jac - eye))
        elif self.kind == "PD":
            tau = float(np.linalg.det(ev.jac + eye))
        else:
            tau = self._grazing(prob, ev, mu)
        return np.append(ev.y_end - y, tau), ev.jac, int(sum(ev.signature))

    def residual(self, u, values: dict) -> np.ndarray:
        """``F(u; p)``: ``P^n(y) - y`` and the test function."""
        return self.evaluate(u, values)[0]

    @staticmethod
    def _difference(fun, h: float, side: float = 0.0) -> np.ndarray:
        """``d fun(s) / d s`` at 0: central, unless the two probes differ in their number of
        surface crossings (the point grazes: the map is only C^1 there, the central difference
        would be O(h^1/2) wrong); then second-order one-sided on the side with fewer crossings,
        where the map is the smooth flow of the point's own regions.  ``side`` = +1 / -1 forces
        the one-sided difference on that side (a parameter at the edge of its admissible
        range, e.g. chi = 0)."""
        if side:
            return side * (-3.0 * fun(0.0)[0] + 4.0 * fun(side * h)[0]
                           - fun(2 * side * h)[0]) / (2 * h)
        fp, _, cp = fun(h)
        fm, _, cm = fun(-h)
        if cp == cm:
            return (fp - fm) / (2 * h)
        s = 1.0 if cp < cm else -1.0
        f0 = fun(0.0)[0]
        f1 = fp if s > 0 else fm
        f2 = fun(2 * s * h)[0]
        return s * (-3.0 * f0 + 4.0 * f1 - f2) / (2 * h)

    def _grazing(self, prob, ev, mu) -> float:
        d = prob.grazing_distances(ev, mu)
        if d.shape[0] == 0:
            raise EventSolveError(f"no velocity turning point at {self.param} = {mu:.10g}: "
                                  f"the grazing cannot be tracked")
        j = self._surface(prob, mu)
        gap = np.abs((ev.turning[:, 0] - self.phase + 0.5) % 1.0 - 0.5)
        return float(d[int(np.argmin(gap)), j])

    def _h(self, x: float) -> float:
        return self.step * max(1.0, abs(x))

    def jac_u(self, u, values: dict) -> np.ndarray:
        """``F_u`` ((dim + 1) x (dim + 1)): ``D P^n - I`` exact, the rest by differences."""
        u = np.asarray(u, dtype=float)
        n = self.dim
        out = np.empty((n + 1, n + 1))
        jac = self.evaluate(u, values)[1]
        out[:n, :n] = jac - np.eye(n)
        for k in range(n + 1):
            e = np.zeros(n + 1)
            e[k] = 1.0
            col = self._difference(lambda s, e=e: self.evaluate(u + s * e, values),
                                   self._h(u[k]))
            if k == n:
                out[:, n] = col
            else:
                out[n, k] = col[n]
        return out

    def jac_p(self, u, values: dict, names) -> np.ndarray:
        """``F_p`` ((dim + 1) x len(names)) by differences in each parameter."""
        out = np.empty((self.dim + 1, len(names)))
        for k, p in enumerate(names):
            v = float(values[p]) if p in values else float(getattr(self.model, p))
            h = self._h(v)
            side = 0.0
            for sgn in (-1.0, 1.0):     # a probe outside the model's rules: the other side
                try:
                    self.model.replace(**{**values, p: v + 2 * sgn * h})
                except ValueError:
                    side = -sgn
            out[:, k] = self._difference(
                lambda s, p=p, v=v: self.evaluate(u, {**values, p: v + s}), h, side)
        return out

    # -- solve and differentiate ---------------------------------------------------------------
    def solve(self, u0, values: dict, *, tol: float = 1e-12, max_iter: int = 12) -> np.ndarray:
        """Newton on ``F(u; p) = 0`` from ``u0``; raises ``EventSolveError`` if it fails."""
        u = np.asarray(u0, dtype=float).copy()
        for _ in range(max_iter):
            f = self.residual(u, values)
            if np.max(np.abs(f)) <= tol:
                return u
            du = np.linalg.solve(self.jac_u(u, values), -f)
            u = u + du
            if np.max(np.abs(du)) <= tol * (1 + np.max(np.abs(u))):
                if np.max(np.abs(self.residual(u, values))) <= 1e3 * tol:
                    return u
        f = self.residual(u, values)
        if np.max(np.abs(f)) <= 1e3 * tol:
            return u
        raise EventSolveError(f"Newton on the {self.kind} system did not converge (residual "
                              f"{np.max(np.abs(f)):.3g} after {max_iter} iterations)")

    def derivatives(self, u, values: dict, names) -> tuple[np.ndarray, float]:
        """``du/dp`` ((dim + 1) x len(names)) and the condition number of ``F_u``."""
        fu = self.jac_u(u, values)
        return -np.linalg.solve(fu, self.jac_p(u, values, names)), float(np.linalg.cond(fu))


def _check_params(params, model, event_param) -> tuple[str, ...]:
    if isinstance(params, str):
        params = (params,)
    try:
        names = tuple(params)
    except TypeError:
        raise TypeError(f"params must be a sequence of parameter names, got {params!r}") from None
    if not names:
        raise ValueError("params is empty: name at least one parameter, e.g. ('b', 'chi')")
    known = (tuple(model.parameters) if hasattr(model, "parameters")
             else tuple(f for f in type(model).__dataclass_fields__))
    seen = set()
    for p in names:
        if not isinstance(p, str):
            raise TypeError(f"parameter names must be str, got {p!r}")
        if p == event_param:
            raise ValueError(f"{p!r} is the event's own parameter (the special point is located "
                             f"in {event_param!r}); name other parameters")
        if p not in known:
            raise ValueError(f"unknown parameter {p!r}; the model's parameters are {list(known)}")
        if p in seen:
            raise ValueError(f"parameter {p!r} is named twice in params")
        seen.add(p)
    return names


def event_system(sp: SpecialPoint, step: float = 1e-6) -> EventSystem:
    """The defining system of the special point ``sp`` (its model, parameter, kind, surface)."""
    prob = sp.problem
    phase = math.nan
    kind = sp.kind
    if kind == "GR":
        ev = prob.with_period(sp.period).evaluate(sp.y0, sp.value, jacobian=False, details=True)
        d = prob.grazing_distances(ev, sp.value)
        if not ev.ok or d.shape[0] == 0:
            raise ValueError(f"{sp.name or sp.kind} at {sp.param} = {sp.value:.10g}: its orbit "
                             f"has no velocity turning point, the grazing cannot be tracked")
        j = EventSystem(prob.model, sp.param, sp.period, "GR", boundary=sp.boundary)._surface(
            prob, sp.value)
        phase = float(ev.turning[int(np.argmin(np.abs(d[:, j]))), 0])
    return EventSystem(prob.model, sp.param, sp.period, kind, boundary=sp.boundary, phase=phase,
                       step=step)


def sensitivities(special_point, params=DEFAULT_PARAMS, *, step: float = 1e-6
                  ) -> EventSensitivity:
    """``d value / d p`` of a located SN, PD, GR or GR-SN point for each parameter in ``params``.

    The point is first refined by Newton on its defining system (see the module docstring: fold
    ``det(D P^n - I) = 0``, flip ``det(D P^n + I) = 0`` or grazing distance of the tracked
    turning point ``= 0``, together with ``P^n(y) = y``); then ``du/dp = -F_u^{-1} F_p`` by the
    implicit function theorem.  ``D P^n`` is the exact monodromy; the partial derivatives of
    ``P^n`` in ``mu`` and ``p`` and of the test function are central finite differences of the
    exact map at the point (relative step ``step``), one-sided (second order) on the side that
    does not cross the grazed surface where the probes differ in their crossings (at a grazing
    the map is only C^1 and a central difference would be O(step^1/2) wrong).  A GR-SN point
    is differentiated as its fold (the nearby grazing moves with its own, different,
    derivative).  A non-smooth fold
    (a parameter extremum at a grazing without a multiplier at +1) has no smooth defining system
    and is refused.
    """
    if not isinstance(special_point, SpecialPoint):
        raise TypeError(f"special_point must be a geardyn.continuation.SpecialPoint of a "
                        f"branch, got {type(special_point).__name__}")
    sp = special_point
    if sp.problem is None or not isinstance(sp.problem, GearProblem | ModelProblem):
        raise ValueError(f"{sp.name or sp.kind}: the special point has no model problem (only "
                         f"points of branches of a model have parameter sensitivities)")
    names = _check_params(params, sp.problem.model, sp.param)
    if "non-smooth fold" in sp.note:
        raise ValueError(f"{sp.name or sp.kind} at {sp.param} = {sp.value:.10g} is a non-smooth "
                         f"fold (no multiplier at +1): it has no smooth defining system")
    system = event_system(sp, step)
    label = sp.name or sp.kind
    u0 = np.append(np.asarray(sp.y0, dtype=float), sp.value)
    try:
        r0 = float(np.max(np.abs(system.residual(u0, {}))))
    except EventSolveError as exc:
        raise ValueError(f"{label}: {exc}") from None
    if not r0 <= ACCEPT_RESIDUAL:
        raise ValueError(f"{label} at {sp.param} = {sp.value:.10g} is not a located {system.kind} "
                         f"point: its defining system has residual {r0:.3g} > "
                         f"{ACCEPT_RESIDUAL:g}")
    try:
        u = system.solve(u0, {})
    except EventSolveError as exc:
        raise ValueError(f"{label}: refining the located point failed: {exc}") from None
    du, cond = system.derivatives(u, {}, names)
    note = {"SN": "fold: det(DP^n - I) = 0", "PD": "flip: det(DP^n + I) = 0",
            "GR": "grazing distance of the tracked turning point = 0"}[system.kind]
    if sp.kind == "GR-SN":
        note = "GR-SN differentiated as its fold: det(DP^n - I) = 0"
    return EventSensitivity(label, sp.kind, sp.param, float(u[-1]), u[:-1].copy(),
                            {p: float(du[-1, k]) for k, p in enumerate(names)},
                            {p: du[:-1, k].copy() for k, p in enumerate(names)},
                            float(np.max(np.abs(system.residual(u, {})))), cond, note, system)

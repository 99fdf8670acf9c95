"""The *problem* a continuation follows: a parameter-dependent map whose fixed points are sought.

A ``MapProblem`` knows how to evaluate ``P^n(y; mu)`` with its Jacobian (the monodromy) and what
characterises an orbit (impact counts, grazing distances, amplitude measures, label); it knows
nothing about predictors, correctors or step control.

* ``GearProblem``: the stroboscopic map of a ``geardyn.GearModel`` in one of its fields.
* ``ModelProblem``: the same for any ``geardyn.models.PiecewiseLinearModel`` (generic flow),
  with grazing detected per switching surface.
* ``LinearForcedProblem``: ``x' = A x + (cos t, 0)``, ``A = [[a, -w], [w, a]]``, period 2 pi, in
  closed form (``scipy.linalg.expm``); its stroboscopic map has a Neimark-Sacker point exactly at
  ``a = 0`` (multipliers ``exp(2 pi (a +- i w))``).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from .. import _checks
from ..floquet import is_stable, multipliers
from ..flow import STATUS_TEXT, orbit_flow, require_pwl_model
from ..kernels import layout as L
from ..kernels.pwl import flow as K
from ..models.gear import PARAMETERS, GearModel
from ..shooting import PeriodicOrbit, characterise, characterise_model, counts_label
from ..stroboscopic import DEFAULT_BOUND, map_orbit

_EMPTY_TP = np.empty((0, 2))


@dataclass
class MapEvaluation:
    """``P^n`` at one state and parameter, and what the orbit from there looks like.

    y_end : ``P^n(y)``; jac : ``D P^n(y)``; ok / message : the map's status.
    counts : the orbit's event counts per kind its model labels (per switching surface: the
    entries into each surface's contact), the impact signature compared between steps.
    extrema : (surfaces, 2) array of the min / max over the n periods of each surface's
    coordinate ``n_i . x`` (empty for a smooth problem).  poincare : the n section states (``y``
    first).  turning : (k, 2) array of (phase in [0, 1), ``n_0 . x``) of the turning points of
    the surface functions over the n periods.  graze : (k, surfaces) signed distances ``s_j``
    of the turning points to the surfaces, where the problem sets them.  crossings : (k, 2)
    (phase, event kind ``layout.EV_*``) of the surface crossings, where the problem sets them.

    ``p``, ``q``, ``y1_min`` and ``y1_max`` are the gear pair's names, views of the first two
    counts and of the first surface's extrema (``y1 = +b``: contact, ``y1 = -b``: back side).
    """

    y_end: np.ndarray
    jac: np.ndarray
    ok: bool = True
    message: str = ""
    counts: tuple = ()
    extrema: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    poincare: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    turning: np.ndarray = field(default_factory=lambda: _EMPTY_TP)
    graze: np.ndarray | None = None
    crossings: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    #: ``(name, count)`` of the named event kinds (chatter sequences, sliding phases) that a
    #: model's label names after its counts (``FlowStats.named_counts``)
    named: tuple = ()

    @property
    def signature(self) -> tuple:
        """The impact signature compared between continuation steps: the label counts."""
        return self.counts

    @property
    def p(self) -> int:
        """The first count (the gear pair's entries into contact)."""
        return int(self.counts[0]) if self.counts else 0

    @property
    def q(self) -> int:
        """The second count (the gear pair's entries into back contact)."""
        return int(self.counts[1]) if len(self.counts) > 1 else 0

    @property
    def y1_min(self) -> float:
        """The first surface coordinate's minimum (the gear pair's y1)."""
        return float(self.extrema[0, 0]) if self.extrema.size else math.nan

    @property
    def y1_max(self) -> float:
        """The first surface coordinate's maximum (the gear pair's y1)."""
        return float(self.extrema[0, 1]) if self.extrema.size else math.nan


def with_full_log(run, cap: int, holds_all):
    """``run(cap)`` with an event log of capacity ``cap`` (0: no log), the capacity grown 8x
    until ``holds_all(out, cap)`` says the log kept every event (at most ``2^16``)."""
    while True:
        out = run(cap)
        if not cap or holds_all(out, cap) or cap >= 1 << 16:
            return out
        cap *= 8


@dataclass(frozen=True)
class FixedPoint:
    """A located fixed point of a generic ``MapProblem`` (the ``orbit`` of a special point)."""

    y0: np.ndarray
    period: int
    value: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    stable: bool
    label: str
    converged: bool = True
    residual: float = 0.0


class MapProblem(ABC):
    """Fixed points of ``P^n(.; mu)``: the interface the continuation algorithm uses.

    Subclasses set ``param`` (the name of the continued parameter), ``period`` (n) and ``dim``,
    and implement ``value``, ``evaluate``, ``check_value``, ``with_period``, ``orbit`` and
    ``attrs``.  ``boundaries`` lists the offsets ``c_i`` of the switching surfaces whose grazing
    is detected (empty for smooth problems); a problem with surfaces sets the evaluation's
    ``graze`` (or overrides ``grazing_distances``).
    """

    param: str
    period: int
    dim: int = 2
    boundaries: tuple = ()

    @property
    @abstractmethod
    def value(self) -> float:
        """The parameter value of the problem as constructed (the continuation start)."""

    @abstractmethod
    def check_value(self, mu: float) -> str | None:
        """None if ``mu`` is an admissible parameter value, else the violated rule (text)."""

    @abstractmethod
    def evaluate(self, y: np.ndarray, mu: float, *, jacobian: bool = True,
                 details: bool = True) -> MapEvaluation:
        """``P^n(y; mu)``, its Jacobian and (with ``details``) the orbit's characteristics."""

    @abstractmethod
    def with_period(self, period: int) -> MapProblem:
        """The same map and parameter, fixed points of ``P^period``."""

    @abstractmethod
    def at(self, mu: float) -> MapProblem:
        """The same problem with its parameter set to ``mu`` (the start value)."""

    @abstractmethod
    def orbit(self, y: np.ndarray, mu: float):
        """A full description of the orbit through ``y`` at ``mu`` (PeriodicOrbit or FixedPoint)."""

    @abstractmethod
    def attrs(self) -> dict:
        """Plain (str/float/int) attributes from which ``problem_from_attrs`` rebuilds it."""

    # -- generic parts --------------------------------------------------------------------------
    def boundaries_at(self, mu: float) -> tuple:
        """The switching surfaces at parameter ``mu`` (they may move with it)."""
        return tuple(self.boundaries)

    def label(self, ev: MapEvaluation, stable: bool) -> str:
        """``"n-c1-c2-..."`` from the period and the evaluation's counts (``U``: unstable)."""
        return counts_label(self.period, ev.counts, stable)

    def floquet_matrix(self, ev: MapEvaluation) -> np.ndarray:
        """The matrix whose eigenvalues are the orbit's Floquet multipliers (stability and the
        fold, flip and Neimark-Sacker tests): the map's Jacobian ``D P^n``.  A problem whose
        unknown is not the section state (harmonic balance) returns its own d x d matrix."""
        return ev.jac

    def dG_dmu(self, y: np.ndarray, mu: float, rel: float = 1e-6) -> np.ndarray:
        """``d(P^n(y; mu) - y)/d mu`` by central differences (one-sided at a domain edge)."""
        eps = rel * max(1.0, abs(mu))
        up_ok = self.check_value(mu + eps) is None
        dn_ok = self.check_value(mu - eps) is None
        if up_ok and dn_ok:
            a = self.evaluate(y, mu + eps, jacobian=False, details=False)
            b = self.evaluate(y, mu - eps, jacobian=False, details=False)
            return (a.y_end - b.y_end) / (2.0 * eps)
        if up_ok or dn_ok:
            s = 1.0 if up_ok else -1.0
            a = self.evaluate(y, mu + s * eps, jacobian=False, details=False)
            b = self.evaluate(y, mu + 2 * s * eps, jacobian=False, details=False)
            c = self.evaluate(y, mu, jacobian=False, details=False)
            return s * (-3.0 * c.y_end + 4.0 * a.y_end - b.y_end) / (2.0 * eps)
        raise ValueError(f"{self.param} = {mu!r}: no admissible neighbour for a difference")

    def grazing_distances(self, ev: MapEvaluation, mu: float | None = None) -> np.ndarray:
        """(k, len(boundaries)) signed distances ``s_j`` of every turning point to every
        switching surface (at parameter ``mu`` when the surfaces move with it): the
        evaluation's ``graze``, none where the problem sets none."""
        if ev.graze is None:
            return np.empty((ev.turning.shape[0], len(self.boundaries)))
        return ev.graze


# ------------------------------------------------------------------------------------------------
class ModelParameterProblem(MapProblem):
    """A problem continuing the parameter ``param`` of ``self.model`` (the model's own rules
    decide admissibility); the model at a parameter value is cached for the last value."""

    model: object
    _cache: tuple = (None, None)

    @property
    def value(self) -> float:
        return float(getattr(self.model, self.param))

    def model_at(self, mu: float):
        if self._cache[0] == mu:
            return self._cache[1]
        m = self.model.replace(**{self.param: float(mu)})
        self._cache = (mu, m)
        return m

    def check_value(self, mu: float) -> str | None:
        try:
            self.model.replace(**{self.param: float(mu)})
        except (ValueError, TypeError) as exc:
            return str(exc)
        return None


# ------------------------------------------------------------------------------------------------
class GearProblem(ModelParameterProblem):
    """Fixed points of the stroboscopic map ``P^n`` of a ``GearModel`` in the field ``param``.

    The parameter ``mu`` replaces ``model.<param>``; admissibility follows the model's own rules
    (``Omega > 0``, ``b >= 0``, ``0 <= chi < 1``, ...).  Switching surfaces are ``y1 = +b`` and
    ``y1 = -b`` (``b`` itself moves with the parameter when ``param == "b"``).
    """

    def __init__(self, model: GearModel, param: str, period: int = 1, *,
                 n_steps: int | None = None, bound: float = DEFAULT_BOUND):
        _checks.require_model(model)
        if not isinstance(param, str):
            raise TypeError(f"param must be the name of a GearModel field (str), got {param!r}")
        if param not in PARAMETERS:
            raise ValueError(f"unknown parameter name {param!r}; continuation parameters are the "
                             f"GearModel fields {list(PARAMETERS)}")
        self.model = model
        self.param = param
        self.period = _checks.as_count(period, "period", 1)
        self.n_steps = n_steps
        self.bound = bound

    def __repr__(self):
        return f"GearProblem({self.model!r}, param={self.param!r}, period={self.period})"

    @property
    def boundaries(self) -> tuple:  # type: ignore[override]
        return (self.model.b, -self.model.b)

    def evaluate(self, y, mu, *, jacobian=True, details=True) -> MapEvaluation:
        model = self.model_at(mu)
        y = np.ascontiguousarray(y, dtype=float)
        y_end, jac, st, log, poin = with_full_log(
            lambda cap: map_orbit(model, y, self.period, monodromy=jacobian, bound=self.bound,
                                  log_capacity=cap, n_steps=self.n_steps),
            256 if details else 0, lambda out, cap: out[2][L.ST_NLOG] <= cap)
        status = int(st[L.ST_STATUS])
        ok = status == L.STATUS_OK
        if not ok:
            msg = ("trajectory diverged" if status == L.STATUS_DIVERGENT
                   else "chattering: too many crossings in one step")
            return MapEvaluation(y_end, jac, False, msg)
        if not details:
            return MapEvaluation(y_end, jac, counts=(0, 0))
        span = self.period * model.period
        tp = log[log[:, 3] == L.EV_TURNING]
        turning = np.column_stack(((tp[:, 0] / span) % 1.0, tp[:, 1]))
        cr = log[:int(st[L.ST_NLOG])]
        cr = cr[cr[:, 3] != L.EV_TURNING]
        poincare = np.vstack((y[None, :], poin[:-1])) if self.period > 1 else y[None, :].copy()
        ext = [float(st[L.ST_YMIN]), float(st[L.ST_YMAX])]
        return MapEvaluation(y_end, jac, True, "", (int(st[L.ST_P]), int(st[L.ST_Q])),
                             np.array([ext, ext]), poincare, turning,
                             crossings=np.column_stack(((cr[:, 0] / span) % 1.0, cr[:, 3])))

    def boundaries_at(self, mu: float) -> tuple:
        b = float(mu) if self.param == "b" else self.model.b
        return (b, -b)

    def grazing_distances(self, ev: MapEvaluation, mu: float | None = None) -> np.ndarray:
        b = self.model.b if (mu is None or self.param != "b") else float(mu)
        if ev.turning.shape[0] == 0:
            return np.empty((0, 2))
        return ev.turning[:, 1:2] - np.array([b, -b])[None, :]

    def with_period(self, period: int) -> GearProblem:
        return GearProblem(self.model, self.param, period, n_steps=self.n_steps, bound=self.bound)

    def at(self, mu: float) -> GearProblem:
        return GearProblem(self.model_at(mu), self.param, self.period, n_steps=self.n_steps,
                           bound=self.bound)

    def orbit(self, y, mu) -> PeriodicOrbit:
        model = self.model_at(mu)
        g = self.evaluate(y, mu, jacobian=False, details=False)
        res = float(np.max(np.abs(g.y_end - y))) if g.ok else math.inf
        return characterise(model, np.asarray(y, dtype=float), self.period, converged=True,
                            residual=res, message="continuation point", n_steps=self.n_steps)

    def attrs(self) -> dict:
        out = {"problem": "GearProblem", "param": self.param, "period": self.period}
        for name in PARAMETERS:
            out[f"model_{name}"] = float(getattr(self.model, name))
        return out


# ------------------------------------------------------------------------------------------------
class LinearForcedProblem(MapProblem):
    """``x' = A x + (cos t, 0)`` with ``A = [[a, -omega], [omega, a]]``; section period 2 pi.

    ``P(y) = E y + c`` with ``E = exp(2 pi A)`` and ``c`` the forced response over one period,
    both from one exponential of the augmented 4x4 system (forcing state ``(cos t, sin t)``).
    The multipliers are ``exp(2 pi (a +- i omega))``: a Neimark-Sacker point at ``a = 0`` (for
    ``omega`` not an integer, where ``E - I`` is regular).  Parameters: ``"a"`` or ``"omega"``.
    """

    boundaries = ()

    def __init__(self, a: float = -0.1, omega: float = 0.7, param: str = "a", period: int = 1):
        if param not in ("a", "omega"):
            raise ValueError(f"unknown parameter name {param!r}; LinearForcedProblem parameters "
                             f"are ['a', 'omega']")
        for name, v in (("a", a), ("omega", omega)):
            if isinstance(v, bool) or not isinstance(v, int | float | np.floating):
                raise TypeError(f"LinearForcedProblem.{name} must be a real number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"LinearForcedProblem.{name} must be finite, got {v!r}")
        self.a, self.omega = float(a), float(omega)
        self.param = param
        self.period = _checks.as_count(period, "period", 1)

    def __repr__(self):
        return (f"LinearForcedProblem(a={self.a}, omega={self.omega}, param={self.param!r}, "
                f"period={self.period})")

    @property
    def value(self) -> float:
        return getattr(self, self.param)

    def check_value(self, mu):
        return None if math.isfinite(mu) else f"{self.param} must be finite"

    def _ab(self, mu):
        return (mu, self.omega) if self.param == "a" else (self.a, mu)

    def affine_map(self, mu):
        """``(E, c)`` with ``P^n(y) = E y + c`` in closed form."""
        a, w = self._ab(mu)
        big = np.zeros((4, 4))
        big[:2, :2] = [[a, -w], [w, a]]
        big[0, 2] = 1.0                      # x1' gets cos t
        big[2:, 2:] = [[0.0, -1.0], [1.0, 0.0]]  # (cos, sin)' = (-sin, cos)
        ex = scipy.linalg.expm(2.0 * math.pi * self.period * big)
        return ex[:2, :2], ex[:2, 2]         # forcing state (cos 0, sin 0) = (1, 0)

    def evaluate(self, y, mu, *, jacobian=True, details=True):
        e, c = self.affine_map(mu)
        y = np.asarray(y, dtype=float)
        y_end = e @ y + c
        return MapEvaluation(y_end, e.copy(), True, "", (), np.array([[y[0], y[0]]]),
                             y[None, :].copy(), _EMPTY_TP)

    def label(self, ev, stable):
        return f"{'' if stable else 'U'}{self.period}"

    def exact_fixed_point(self, mu):
        e, c = self.affine_map(mu)
        return np.linalg.solve(np.eye(2) - e, c)

    def with_period(self, period):
        return LinearForcedProblem(self.a, self.omega, self.param, period)

    def at(self, mu):
        a, w = self._ab(mu)
        return LinearForcedProblem(a, w, self.param, self.period)

    def orbit(self, y, mu):
        ev = self.evaluate(y, mu)
        mults = multipliers(ev.jac)
        st = is_stable(mults)
        return FixedPoint(np.asarray(y, dtype=float).copy(), self.period, float(mu), ev.jac,
                          mults, st, self.label(ev, st), True,
                          float(np.max(np.abs(ev.y_end - y))))

    def attrs(self):
        return {"problem": "LinearForcedProblem", "param": self.param, "period": self.period,
                "a": self.a, "omega": self.omega}


# ------------------------------------------------------------------------------------------------
class ModelProblem(ModelParameterProblem):
    """Fixed points of ``P^n`` of any ``PiecewiseLinearModel`` in its parameter ``param``.

    Grazing is detected per switching surface: ``turning`` holds the distinct turning points of
    the surface functions ``s_i = n_i . x - c_i`` (phase, ``n_0 . x``) and ``grazing_distances``
    gives ``s_j`` at each turning point of ``s_j`` (``inf`` where the point is not one of
    ``s_j``'s, so it never signals a grazing of that surface).  The label and the impact
    signature are the model's label counts.
    """

    def __init__(self, model, param: str, period: int = 1, *, n_steps: int | None = None,
                 bound: float = DEFAULT_BOUND):
        require_pwl_model(model)
        if not isinstance(param, str):
            raise TypeError(f"param must be the name of a parameter of {type(model).__name__} "
                            f"(str), got {param!r}")
        if param not in model.parameters:
            raise ValueError(f"unknown parameter name {param!r}; the parameters of "
                             f"{type(model).__name__} are {list(model.parameters)}")
        self.model = model
        self.param = param
        self.period = _checks.as_count(period, "period", 1)
        self.dim = model.dimension
        self.n_steps = n_steps
        self.bound = bound

    def __repr__(self):
        return f"ModelProblem({self.model!r}, param={self.param!r}, period={self.period})"

    @property
    def boundaries(self) -> tuple:  # type: ignore[override]
        return tuple(self.model.description.offsets)

    def boundaries_at(self, mu: float) -> tuple:
        return tuple(self.model_at(mu).description.offsets)

    def evaluate(self, y, mu, *, jacobian=True, details=True) -> MapEvaluation:
        model = self.model_at(mu)
        desc = model.description
        y = np.ascontiguousarray(y, dtype=float)
        y_end, jac, stats, log, poin = with_full_log(
            lambda cap: orbit_flow(model, y, self.period, monodromy=jacobian, bound=self.bound,
                                   log_capacity=cap, n_steps=self.n_steps),
            512 if details else 0, lambda out, cap: out[3].shape[0] < cap)
        if int(stats.status) != 0:
            return MapEvaluation(y_end, jac, False, STATUS_TEXT.get(int(stats.status), "failed"))
        counts = tuple(int(c) for c in stats.label_counts(desc.label_events))
        counts = counts if counts else (0,)
        if not details:
            return MapEvaluation(y_end, jac, counts=counts)
        span = self.period * model.period
        tp = log[log[:, 1] == K.EV_TURNING]
        times, rows, graze = [], [], []
        for t, i, x in zip(tp[:, 0], tp[:, 2].astype(int), tp[:, 4:], strict=True):
            if times and abs(t - times[-1]) <= 1e-12 * span:  # the same point, another surface
                graze[-1][i] = desc.normals[i] @ x - desc.offsets[i]
                continue
            times.append(t)
            rows.append((t / span) % 1.0)
            g = np.full(desc.n_surfaces, np.inf)
            g[i] = desc.normals[i] @ x - desc.offsets[i]
            graze.append(g)
        x_tp = tp[:, 4:]
        first = desc.normals[0] @ x_tp.T if len(tp) else np.empty(0)
        keep = [int(np.flatnonzero(tp[:, 0] == t)[0]) for t in times]
        turning = np.column_stack((rows, first[keep])) if times else _EMPTY_TP
        poincare = np.vstack((y[None, :], poin[:-1])) if self.period > 1 else y[None, :].copy()
        extrema = np.column_stack((np.asarray(stats.s_min, dtype=float) + desc.offsets,
                                   np.asarray(stats.s_max, dtype=float) + desc.offsets))
        ev = MapEvaluation(y_end, jac, True, "", counts, extrema, poincare, turning,
                           np.array(graze) if graze else np.empty((0, desc.n_surfaces)))
        ev.named = tuple((name, int(c)) for name, c in stats.named_counts())
        return ev

    def label(self, ev: MapEvaluation, stable: bool) -> str:
        return counts_label(self.period, ev.counts, stable, ev.named)

    def with_period(self, period: int) -> ModelProblem:
        return ModelProblem(self.model, self.param, period, n_steps=self.n_steps,
                            bound=self.bound)

    def at(self, mu: float) -> ModelProblem:
        return ModelProblem(self.model_at(mu), self.param, self.period, n_steps=self.n_steps,
                            bound=self.bound)

    def orbit(self, y, mu):
        g = self.evaluate(y, mu, jacobian=False, details=False)
        res = float(np.max(np.abs(g.y_end - y))) if g.ok else math.inf
        return characterise_model(self.model_at(mu), np.asarray(y, dtype=float), self.period,
                                  residual=res, message="continuation point",
                                  n_steps=self.n_steps)

    def attrs(self) -> dict:
        cls = type(self.model)
        fields = {f.name: getattr(self.model, f.name) for f in dataclasses.fields(self.model)}
        return {"problem": "ModelProblem", "param": self.param, "period": self.period,
                "model_class": f"{cls.__module__}:{cls.__qualname__}",
                "model_fields": json.dumps(fields)}


def problem_for(model, param: str, period: int = 1) -> MapProblem:
    """The continuation problem of ``model`` in ``param``: the gear pair's fast ``GearProblem``
    for ``GearModel``, the generic ``ModelProblem`` for any other model."""
    if isinstance(model, GearModel):
        return GearProblem(model, param, period)
    return ModelProblem(model, param, period)


#: saved problem kinds whose classes live in packages that build on this one (``module:name``,
#: imported when a saved result is read, as a ``ModelProblem``'s model class is)
PROBLEM_CLASSES = {"HBProblem": "geardyn.hb.problem:HBProblem"}


def problem_from_attrs(attrs: dict) -> MapProblem:
    """Rebuild a problem from ``MapProblem.attrs()`` (used when loading a saved branch)."""
    kind = attrs.get("problem")
    if kind == "ModelProblem":
        module, _, name = str(attrs["model_class"]).partition(":")
        cls = getattr(importlib.import_module(module), name)
        fields = json.loads(str(attrs["model_fields"]))
        return ModelProblem(cls(**fields), str(attrs["param"]), int(attrs["period"]))
    if kind == "GearProblem":
        model = GearModel(**{n: float(attrs[f"model_{n}"]) for n in PARAMETERS})
        return GearProblem(model, str(attrs["param"]), int(attrs["period"]))
    if kind in PROBLEM_CLASSES:    # problems defined above this package, found by name
        module, _, name = PROBLEM_CLASSES[kind].partition(":")
        return getattr(importlib.import_module(module), name).from_attrs(attrs)
    if kind == "LinearForcedProblem":
        return LinearForcedProblem(float(attrs["a"]), float(attrs["omega"]), str(attrs["param"]),
                                   int(attrs["period"]))
    raise ValueError(f"unknown problem kind {kind!r} in the saved attributes")

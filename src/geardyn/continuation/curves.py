"""Two-parameter continuation of codimension-1 curves (SN, PD, GR) with codimension-2 points.

``geardyn.continuation(model, ("Omega", "b"), start=special_point, bounds={...})`` follows the
curve of ``special_point.kind`` through the plane of two parameters ``(p1, p2)`` in both
directions and returns a ``Curve``.

Extended system (unknown ``u = (y, p1, p2)``, ``d + 2`` numbers, ``d + 1`` equations):

* ``P^n(y; p1, p2) - y = 0`` (the fixed point) and one defining condition:
* SN: ``det(M - I) = 0``; PD: ``det(M + I) = 0`` (``M = D P^n``, the exact monodromy);
* GR: ``g(y; p1, p2) = 0``, the signed distance ``s_j`` of one tracked turning point of the
  orbit (tracked by phase from point to point) to the switching surface ``j``.

Jacobian: the fixed-point rows use the exact monodromy ``M - I``; their parameter columns and
the whole row of the defining condition are forward differences of the exact map / monodromy /
turning points (no analytic second derivatives are available).  The residual itself is always
evaluated exactly, so only the Newton rate, not the accuracy of the points, depends on them.
Pseudo-arclength predictor-corrector with step control as for one-parameter branches.

Codimension-2 points located on a curve (Brent's method along the arclength, a corrector solve
at every trial point):

* ``GR-SN``: on an SN curve a tracked grazing distance changes sign; on a GR curve
  ``det(M - I)`` changes sign (the same point, seen from either curve);
* ``SN-PD``: on an SN curve ``det(M + I)``, on a PD curve ``det(M - I)`` changes sign;
* ``PD-GR``: on a PD curve a grazing distance, on a GR curve ``det(M + I)`` changes sign;
* ``CP`` (cusp) on an SN curve and ``GPD`` on a PD curve: the projection of the curve's tangent
  onto the parameter plane reverses (``e . (t_p1, t_p2)`` changes sign, ``e`` the projected
  tangent at the segment start): the curve folds back on itself in the parameter plane, the
  fold of the fold curve.  (For the PD curve this is the degeneracy the brief calls a
  generalised flip; the cubic normal-form coefficient is not computed.)
* ``EP``: the end of the curve on the edge of the parameter domain (``bounds``).

GR-SN, PD-GR and SN-PD points, once bracketed, are refined by Newton on their square defining
system (the fixed point and both test functions, ``refine_codim2``).  ``bifurcation_set``
numbers its curves by ``curve_key`` and lists each codimension-2 point once
(``merge_codim2``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ..floquet import flip_test, fold_test, is_stable, multipliers
from ..kernels import layout as L
from ..storage import load_dataset, save_dataset
from .branch import SpecialPoint
from .events import grazing_crossings
from .problem import LinearForcedProblem, MapEvaluation, MapProblem, problem_from_attrs

CURVE_KINDS = ("SN", "PD", "GR")
CODIM2_KINDS = ("GR-SN", "SN-PD", "PD-GR", "CP", "GPD", "EP")


class CurveFailure(Exception):
    """The corrector on the extended system did not converge."""


@dataclass(frozen=True)
class CurveOptions:
    """Step control and tolerances of a curve (arclength in ``(y, p1, p2)``)."""

    step: float = 0.01
    min_step: float = 1e-6
    max_step: float = 0.04
    grow: float = 1.5
    max_angle: float = 0.2
    tol: float = 1e-11
    test_tol: float = 1e-10
    grazing_tol: float = 1e-11
    max_iter: int = 12
    fd_rel: float = 1e-7
    grazing_zone: float = 0.03
    grazing_step: float = 2e-3
    grazing_ratio: float = 1.5
    locate_tol: float = 1e-11
    end_grazing: float = 1e-4
    max_points: int = 2000

    def __post_init__(self):
        for k, v in self.as_dict().items():
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"CurveOptions.{k} must be a finite number > 0, got {v!r}")
        if not self.min_step <= self.step <= self.max_step:
            raise ValueError(f"CurveOptions.step ({self.step}) must lie in [min_step, max_step]"
                             f" = [{self.min_step}, {self.max_step}]")

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


# ------------------------------------------------------------------------------------------------
class TwoParameterMap:
    """``P^n(y; p1, p2)`` of a one-parameter ``MapProblem`` (in ``p1``) with a second parameter
    ``p2`` that rebuilds the problem (the model's field for ``GearProblem`` / ``ModelProblem``,
    the other coefficient for ``LinearForcedProblem``)."""

    def __init__(self, problem: MapProblem, p2: str):
        self.base = problem
        self.p1, self.p2 = problem.param, p2
        self.period = problem.period
        self.dim = problem.dim
        self._cache: dict[float, MapProblem] = {}
        if hasattr(problem, "model"):
            model = problem.model
            if p2 not in getattr(model, "parameters", ()) and p2 not in type(
                    model).__dataclass_fields__:
                raise ValueError(f"unknown parameter name {p2!r} of {type(model).__name__}")
        elif isinstance(problem, LinearForcedProblem):
            if p2 not in ("a", "omega"):
                raise ValueError(f"unknown parameter name {p2!r}; LinearForcedProblem "
                                 f"parameters are ['a', 'omega']")
        elif hasattr(problem, "with_parameter") and hasattr(problem, "parameter_value"):
            problem.parameter_value(p2)   # a custom MapProblem validates the name itself
        else:
            raise TypeError(f"two-parameter continuation needs a problem whose second "
                            f"parameter can be set (GearProblem, ModelProblem, "
                            f"LinearForcedProblem, or a MapProblem with with_parameter(name, "
                            f"value) and parameter_value(name)), got {type(problem).__name__}")

    def value2(self) -> float:
        if hasattr(self.base, "parameter_value") and not hasattr(self.base, "model"):
            return float(self.base.parameter_value(self.p2))
        obj = self.base.model if hasattr(self.base, "model") else self.base
        return float(getattr(obj, self.p2))

    def problem(self, v2: float) -> MapProblem:
        """The one-parameter problem (in ``p1``) at ``p2 = v2``."""
        v2 = float(v2)
        pr = self._cache.get(v2)
        if pr is None:
            b = self.base
            if hasattr(b, "model"):
                pr = type(b)(b.model.replace(**{self.p2: v2}), self.p1, self.period,
                             n_steps=b.n_steps, bound=b.bound)
            elif hasattr(b, "with_parameter"):
                pr = b.with_parameter(self.p2, v2)
            else:
                kw = {"a": b.a, "omega": b.omega, self.p2: v2}
                pr = LinearForcedProblem(kw["a"], kw["omega"], self.p1, self.period)
            if len(self._cache) > 16:
                self._cache.pop(next(iter(self._cache)))
            self._cache[v2] = pr
        return pr

    def check(self, v1: float, v2: float) -> str | None:
        try:
            pr = self.problem(v2)
        except (ValueError, TypeError) as exc:
            return str(exc)
        return pr.check_value(v1)

    def evaluate(self, y, v1, v2, *, details=False) -> MapEvaluation:
        return self.problem(v2).evaluate(y, v1, jacobian=True, details=details)

    def grazing(self, ev, v1, v2) -> np.ndarray:
        pr = self.problem(v2)
        if not hasattr(pr, "grazing_distances"):
            return np.empty((0, len(pr.boundaries)))
        return pr.grazing_distances(ev, v1)


@dataclass
class _Pt:
    """A corrected point of a curve."""

    u: np.ndarray
    ev: MapEvaluation
    graze: np.ndarray
    test: float
    iterations: int = 0
    residual: float = 0.0
    tangent: np.ndarray | None = None
    jac: np.ndarray | None = None
    phase: float = math.nan
    others: np.ndarray | None = None

    @property
    def y(self):
        return self.u[:-2]

    @property
    def fold(self):
        return fold_test(self.ev.jac)

    @property
    def flip(self):
        return flip_test(self.ev.jac)

    @property
    def min_grazing(self) -> float:
        g = self.others[np.isfinite(self.others)] if self.others.size else self.others
        return float(np.min(np.abs(g))) if g.size else math.inf


class ExtendedSystem:
    """The defining system of one codimension-1 curve and its Newton corrector."""

    def __init__(self, tp: TwoParameterMap, kind: str, opts: CurveOptions, *,
                 boundary: int | None = None, phase: float = math.nan):
        self.tp, self.kind, self.opt = tp, kind, opts
        self.d = tp.dim
        self.boundary = boundary
        self.phase = phase          # reference phase of the tracked turning point (GR)
        self.n_evals = 0

    # -- residual ------------------------------------------------------------------------------
    def _tracked(self, ev, gz, phase):
        if ev.turning.shape[0] == 0:
            return math.nan, math.nan
        col = gz[:, self.boundary]
        ok = np.isfinite(col)
        if not ok.any():
            return math.nan, math.nan
        gap = np.abs((ev.turning[:, 0] - phase + 0.5) % 1.0 - 0.5)
        gap[~ok] = np.inf
        i = int(np.argmin(gap))
        return float(col[i]), float(ev.turning[i, 0])

    def residual(self, u, phase=None, details=True):
        d = self.d
        v1, v2 = float(u[d]), float(u[d + 1])
        rule = self.tp.check(v1, v2)
        if rule is not None:
            raise CurveFailure(f"({self.tp.p1}, {self.tp.p2}) = ({v1:.8g}, {v2:.8g}) is not "
                               f"admissible: {rule}")
        self.n_evals += 1
        details = details or self.kind == "GR"
        ev = self.tp.evaluate(u[:d], v1, v2, details=details)
        if not ev.ok:
            raise CurveFailure(ev.message)
        gz = self.tp.grazing(ev, v1, v2) if details else None
        ph = math.nan
        if self.kind == "SN":
            test = fold_test(ev.jac)
        elif self.kind == "PD":
            test = flip_test(ev.jac)
        else:
            test, ph = self._tracked(ev, gz, self.phase if phase is None else phase)
            if not math.isfinite(test):
                raise CurveFailure("the tracked turning point was lost")
        return np.concatenate((ev.y_end - u[:d], [test])), ev, gz, ph

    def jacobian(self, u, r0, ev0, phase=None) -> np.ndarray:
        """``(d + 1) x (d + 2)``: exact ``M - I`` in the state columns of the fixed-point rows,
        forward differences elsewhere."""
        d = self.d
        jac = np.empty((d + 1, d + 2))
        for k in range(d + 2):
            h = self.opt.fd_rel * max(1.0, abs(u[k]))
            e = np.zeros(d + 2)
            e[k] = h
            try:
                r1 = self.residual(u + e, phase, details=False)[0]
            except CurveFailure:   # e.g. chattering at a grazing orbit: the other side
                r1 = 2.0 * r0 - self.residual(u - e, phase, details=False)[0]
            jac[:, k] = (r1 - r0) / h
        jac[:d, :d] = ev0.jac - np.eye(d)
        return jac

    def point(self, u, ev, gz, test, ph, it, res, jac=None) -> _Pt:
        """A corrected point; on a GR curve the tracked distance is masked (nan) in
        ``others``, the grazing distances of the other turning points."""
        others = gz
        if self.kind == "GR" and gz.size:
            others = gz.copy()
            gap = np.abs((ev.turning[:, 0] - ph + 0.5) % 1.0 - 0.5)
            others[int(np.argmin(gap)), self.boundary] = np.nan
        return _Pt(u.copy(), ev, gz, test, it, res, jac=jac, phase=ph, others=others)

    def test_ok(self, value) -> bool:
        return abs(value) <= (self.opt.grazing_tol if self.kind == "GR" else self.opt.test_tol)

    def solve(self, u, *, tangent=None, u_pred=None, fix: tuple[int, float] | None = None
              ) -> _Pt:
        """Newton on ``[F(u); t . (u - u_pred)] = 0``, or with ``u[k] = value`` (``fix``), or
        (neither given) the Moore-Penrose Newton step (least-norm update of the underdetermined
        ``F(u) = 0``: the curve point nearest the guess)."""
        d = self.d
        u = np.asarray(u, dtype=float).copy()
        if fix is not None:
            u[fix[0]] = fix[1]
        tol = self.opt.tol
        last_du = math.inf
        jac = None
        for it in range(self.opt.max_iter + 1):
            r, ev, gz, ph = self.residual(u)
            res = float(np.max(np.abs(r[:d])))
            conv = (res <= tol * (1.0 + float(np.max(np.abs(u[:d])))) and
                    self.test_ok(r[d]))
            if conv and last_du <= 1e-8:
                return self.point(u, ev, gz, float(r[d]), ph, it, res, jac)
            if it == self.opt.max_iter:
                break
            jac = self.jacobian(u, r, ev)
            if fix is None and tangent is None:
                du = np.linalg.lstsq(jac, -r, rcond=None)[0]
            else:
                if fix is not None:
                    row = np.zeros(d + 2)
                    row[fix[0]] = 1.0
                    rhs = 0.0
                else:
                    row, rhs = tangent, float(tangent @ (u - u_pred))
                a = np.vstack((jac, row[None, :]))
                try:
                    du = np.linalg.solve(a, -np.concatenate((r, [rhs])))
                except np.linalg.LinAlgError as exc:
                    raise CurveFailure("singular extended system") from exc
            if not np.all(np.isfinite(du)):
                raise CurveFailure("non-finite Newton step")
            u = u + du
            last_du = float(np.max(np.abs(du)))
            if conv and last_du <= 1e-7:
                r, ev, gz, ph = self.residual(u)
                if (float(np.max(np.abs(r[:d]))) <= tol * (1.0 + float(np.max(np.abs(u[:d]))))
                        and self.test_ok(r[d])):
                    return self.point(u, ev, gz, float(r[d]), ph, it + 1,
                                      float(np.max(np.abs(r[:d]))), jac)
        raise CurveFailure(f"Newton did not converge in {self.opt.max_iter} iterations "
                           f"(residual {res:.3g}, test {r[d]:.3g})")

    def tangent(self, pt: _Pt, orient=None) -> np.ndarray:
        """Unit null vector of the extended Jacobian (the last Newton iterate's, a
        difference ``|du| <= 1e-7`` away, or a fresh one)."""
        jac = pt.jac
        if jac is None:
            r, ev, _, _ = self.residual(pt.u)
            jac = self.jacobian(pt.u, r, ev)
            pt.jac = jac
        _, _, vt = np.linalg.svd(jac)
        t = vt[-1] / np.linalg.norm(vt[-1])
        if orient is not None and float(t @ orient) < 0:
            t = -t
        pt.tangent = t
        return t


# ------------------------------------------------------------------------------------------------
@dataclass
class CurveSpecialPoint:
    """A codimension-2 point (or the curve's end on the domain edge) located on a curve.

    kind : one of ``CODIM2_KINDS``; name : "GR-SN1", "CP1", ...; values : ``{p1: .., p2: ..}``;
    y0, period, multipliers : the orbit there; index : the curve point just before it; tests :
    the defining condition and the codimension-2 test at the located point (``fold``,
    ``flip``, ``grazing``, ``defining``); boundary : the grazed surface value (grazing kinds);
    located / note : as for ``SpecialPoint``.
    """

    kind: str
    values: dict
    y0: np.ndarray
    period: int
    multipliers: np.ndarray
    index: int
    tests: dict = field(default_factory=dict)
    boundary: float = math.nan
    located: bool = True
    note: str = ""
    name: str = ""

    def summary(self) -> str:
        vals = ", ".join(f"{k} = {v:.10f}" for k, v in self.values.items())
        return f"{self.name or self.kind:>8s}  {vals}  {self.note}".rstrip()


class Curve:
    """A codimension-1 curve in the plane of two parameters (``kind`` SN, PD or GR).

    Point arrays (length ``len(curve)``): ``values`` (dict ``{p1: array, p2: array}``), ``y0``
    (N, d), ``multipliers`` (N, d), ``stable``, ``label``, ``test`` (the defining condition,
    ``det(M -+ I)`` or the tracked grazing distance), ``fold``, ``flip``, ``grazing`` (the
    grazing distance of smallest modulus), ``tracked_phase`` (GR: the phase of the tracked
    turning point, else nan), ``tangent`` (N, d + 2), ``arclength``,
    ``iterations``, ``residual``.  ``start_index`` is the index of the start point;
    ``special_points`` the codimension-2 points in curve order; ``end_reasons`` why each end
    stopped (backward end first).
    """

    _ARRAYS = ("y0", "multipliers", "stable", "label", "test", "fold", "flip", "grazing",
               "tracked_phase", "tangent", "arclength", "iterations", "residual")

    def __init__(self, problem: MapProblem, p2: str, kind: str, arrays: dict, special_points,
                 end_reasons, *, start_index: int = 0, boundary: int | None = None,
                 phase: float = math.nan, bounds: dict | None = None,
                 options: dict | None = None, stats: dict | None = None):
        self.problem = problem
        self.params = (problem.param, p2)
        self.kind = kind
        self.values = {problem.param: np.asarray(arrays["p1"], dtype=float),
                       p2: np.asarray(arrays["p2"], dtype=float)}
        for k in self._ARRAYS:
            setattr(self, k, arrays[k])
        self.special_points = list(special_points)
        self.end_reasons = tuple(end_reasons)
        self.start_index = int(start_index)
        self.boundary = boundary
        self.phase = phase
        self.bounds = dict(bounds or {})
        self.options = dict(options or {})
        self.stats = dict(stats or {})

    @property
    def n(self) -> int:
        return int(self.problem.period)

    def __len__(self):
        return len(self.y0)

    def __repr__(self):
        p1, p2 = self.params
        return (f"Curve(kind={self.kind!r}, params={self.params}, period={self.n}, points="
                f"{len(self)}, {p1}=[{self.values[p1].min():.6g}, {self.values[p1].max():.6g}],"
                f" {p2}=[{self.values[p2].min():.6g}, {self.values[p2].max():.6g}], special="
                f"{[sp.name for sp in self.special_points]})")

    def special(self, kind: str | None = None) -> list[CurveSpecialPoint]:
        if kind is not None and kind not in CODIM2_KINDS:
            raise ValueError(f"unknown codimension-2 kind {kind!r}; kinds are "
                             f"{list(CODIM2_KINDS)}")
        return [s for s in self.special_points if kind is None or s.kind == kind]

    def point(self, index: int) -> dict:
        """The point ``index``: ``values``, ``y0`` and ``tangent`` (a restart point)."""
        if isinstance(index, bool) or not isinstance(index, int | np.integer):
            raise TypeError(f"point index must be an integer, got {index!r}")
        if not -len(self) <= index < len(self):
            raise ValueError(f"point index {index} out of range for a curve of {len(self)} "
                             f"points")
        i = int(index) % len(self)
        return {"values": {k: float(v[i]) for k, v in self.values.items()},
                "y0": self.y0[i].copy(), "tangent": self.tangent[i].copy(), "index": i}

    def solve_at(self, name: str, value: float) -> list[dict]:
        """The curve's points with parameter ``name`` exactly at ``value``: every crossing of
        the stored curve, corrected by Newton on the extended system with ``name`` fixed.
        Each is a dict of ``values`` (both parameters), ``y0`` and ``multipliers``."""
        if name not in self.params:
            raise ValueError(f"{name!r} is not a parameter of this curve {list(self.params)}")
        value = float(value)
        k = self.params.index(name)
        tp = TwoParameterMap(self.problem, self.params[1])
        opts = CurveOptions(**self.options)
        sys_ = ExtendedSystem(tp, self.kind, opts, boundary=self.boundary, phase=self.phase)
        d = self.problem.dim
        v = self.values[name] - value
        out = []
        for i in range(len(self) - 1):
            if v[i] == 0.0 or (v[i] < 0.0) != (v[i + 1] < 0.0):
                w = 0.0 if v[i] == v[i + 1] else v[i] / (v[i] - v[i + 1])
                ui = np.concatenate((self.y0[i], [self.values[self.params[0]][i],
                                                  self.values[self.params[1]][i]]))
                uj = np.concatenate((self.y0[i + 1], [self.values[self.params[0]][i + 1],
                                                      self.values[self.params[1]][i + 1]]))
                u = (1 - w) * ui + w * uj
                if self.kind == "GR":
                    sys_.phase = float(self.tracked_phase[i])
                try:
                    pt = sys_.solve(u, fix=(d + k, value))
                except CurveFailure:
                    continue
                out.append({"values": {self.params[0]: float(pt.u[d]),
                                       self.params[1]: float(pt.u[d + 1])},
                            "y0": pt.y.copy(), "multipliers": multipliers(pt.ev.jac),
                            "test": float(pt.test)})
        return out

    def restart(self, index: int, *, bounds=None, options=None) -> Curve:
        """Follow the curve again from point ``index`` (both directions)."""
        pt = self.point(index)
        opts = CurveOptions(**self.options) if options is None else options
        tp = TwoParameterMap(self.problem, self.params[1])
        u0 = np.concatenate((pt["y0"], [pt["values"][self.params[0]],
                                        pt["values"][self.params[1]]]))
        b = self.bounds if bounds is None else _check_bounds(bounds, self.params, tp)
        return follow_curve(tp, self.kind, u0, b, opts, boundary=self.boundary,
                            phase=self.phase)

    def plot(self, ax=None, **kwargs):
        from ..plots.curves import plot_curves

        return plot_curves([self], ax=ax, **kwargs)

    def summary(self) -> str:
        lines = [repr(self), f"  ends: {self.end_reasons[0]} | {self.end_reasons[1]}"]
        lines += ["  " + sp.summary() for sp in self.special_points]
        return "\n".join(lines)

    # -- storage --------------------------------------------------------------------------------
    def to_dataset(self):
        import xarray as xr

        p1, p2 = self.params
        sp = self.special_points
        d = self.problem.dim
        n = len(sp)

        def col(fn, dtype=float):
            return np.array([fn(s) for s in sp], dtype=dtype) if n else np.array([], dtype)

        sp_mult = (np.array([s.multipliers for s in sp], dtype=complex) if n
                   else np.empty((0, d), complex))
        data = {
            "p1": ("point", self.values[p1]), "p2": ("point", self.values[p2]),
            "y0": (("point", "state"), self.y0),
            "multipliers_re": (("point", "mult"), self.multipliers.real),
            "multipliers_im": (("point", "mult"), self.multipliers.imag),
            "stable": ("point", self.stable.astype(bool)),
            "label": ("point", np.array(self.label, dtype=object)),
            "tangent": (("point", "tcomp"), self.tangent),
            "sp_kind": ("special", col(lambda s: s.kind, object)),
            "sp_name": ("special", col(lambda s: s.name, object)),
            "sp_p1": ("special", col(lambda s: s.values[p1])),
            "sp_p2": ("special", col(lambda s: s.values[p2])),
            "sp_y0": (("special", "state"), np.array([s.y0 for s in sp]) if n
                      else np.empty((0, d))),
            "sp_multipliers_re": (("special", "mult"), sp_mult.real),
            "sp_multipliers_im": (("special", "mult"), sp_mult.imag),
            "sp_index": ("special", col(lambda s: s.index, np.int64)),
            "sp_tests": ("special", col(lambda s: json.dumps(s.tests), object)),
            "sp_boundary": ("special", col(lambda s: s.boundary)),
            "sp_located": ("special", col(lambda s: s.located, bool)),
            "sp_note": ("special", col(lambda s: s.note, object)),
        }
        for k in ("test", "fold", "flip", "grazing", "tracked_phase", "arclength",
                  "iterations", "residual"):
            data[k] = ("point", getattr(self, k))
        attrs = {f"problem_{k}": v for k, v in self.problem.attrs().items()}
        attrs.update({"p2": p2, "kind": self.kind, "end_reasons": json.dumps(self.end_reasons),
                      "start_index": self.start_index,
                      "boundary": -1 if self.boundary is None else int(self.boundary),
                      "phase": float(self.phase), "bounds": json.dumps(self.bounds),
                      "options": json.dumps(self.options), "stats": json.dumps(self.stats),
                      "format": "geardyn.Curve/1"})
        return xr.Dataset(data, attrs=attrs)

    def save(self, path) -> str:
        """Write the curve to a ``.zarr`` directory or a ``.nc`` file."""
        return save_dataset(self.to_dataset(), path, "curve")

    @classmethod
    def load(cls, path) -> Curve:
        ds = load_dataset(path, "curve")
        attrs = dict(ds.attrs)
        if attrs.get("format") != "geardyn.Curve/1":
            raise ValueError(f"not a geardyn curve dataset (format {attrs.get('format')!r})")
        problem = problem_from_attrs({k[len("problem_"):]: v for k, v in attrs.items()
                                      if k.startswith("problem_")})
        v = {k: ds[k].values for k in ds.data_vars}
        p1, p2 = problem.param, str(attrs["p2"])
        arrays = {k: v[k] for k in cls._ARRAYS if k in v}
        arrays.update(p1=v["p1"], p2=v["p2"],
                      multipliers=v["multipliers_re"] + 1j * v["multipliers_im"],
                      label=np.array([str(s) for s in v["label"]], dtype=object),
                      stable=v["stable"].astype(bool))
        sps = [CurveSpecialPoint(
            kind=str(v["sp_kind"][i]), values={p1: float(v["sp_p1"][i]),
                                               p2: float(v["sp_p2"][i])},
            y0=v["sp_y0"][i], period=problem.period,
            multipliers=v["sp_multipliers_re"][i] + 1j * v["sp_multipliers_im"][i],
            index=int(v["sp_index"][i]), tests=json.loads(str(v["sp_tests"][i])),
            boundary=float(v["sp_boundary"][i]), located=bool(v["sp_located"][i]),
            note=str(v["sp_note"][i]), name=str(v["sp_name"][i]))
            for i in range(ds.sizes.get("special", 0))]
        bnd = int(attrs["boundary"])
        return cls(problem, p2, str(attrs["kind"]), arrays, sps,
                   tuple(json.loads(attrs["end_reasons"])),
                   start_index=int(attrs["start_index"]), boundary=None if bnd < 0 else bnd,
                   phase=float(attrs["phase"]),
                   bounds={k: tuple(x) for k, x in json.loads(attrs["bounds"]).items()},
                   options=json.loads(attrs["options"]), stats=json.loads(attrs["stats"]))


def load_curve(path) -> Curve:
    """Read a curve saved by ``Curve.save``."""
    return Curve.load(path)


# ------------------------------------------------------------------------------------------------
def _check_bounds(bounds, params, tp: TwoParameterMap) -> dict:
    if bounds is None:
        raise ValueError(f"bounds are required for a curve: a dict {{{params[0]!r}: (lo, hi), "
                         f"{params[1]!r}: (lo, hi)}}")
    if not isinstance(bounds, dict):
        raise TypeError(f"bounds must be a dict of both parameters' (lo, hi), got {bounds!r}")
    if set(bounds) != set(params):
        raise ValueError(f"bounds must name exactly the parameters {list(params)}, got "
                         f"{sorted(bounds)}")
    out = {}
    for k in params:
        try:
            lo, hi = (float(x) for x in bounds[k])
        except (TypeError, ValueError) as exc:
            raise ValueError(f"bounds[{k!r}] must be two numbers (lo, hi), got "
                             f"{bounds[k]!r}") from exc
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"bounds[{k!r}] = {bounds[k]!r} must be finite with lo < hi")
        out[k] = (lo, hi)
    return out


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
    b = _check_bounds(bounds, params, tp)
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


def follow_curve(tp: TwoParameterMap, kind: str, u0, bounds: dict, opts: CurveOptions, *,
                 boundary=None, phase=math.nan) -> Curve:
    """Correct ``u0`` onto the curve and follow it in both directions within ``bounds``."""
    t_start = time.perf_counter()
    sys_ = ExtendedSystem(tp, kind, opts, boundary=boundary, phase=phase)
    try:
        p0 = sys_.solve(u0)
    except CurveFailure as exc:
        raise ValueError(f"the start point is not on a {kind} curve: Newton on the extended "
                         f"system at {tp.p1} = {u0[tp.dim]!r} failed ({exc})") from exc
    if kind == "GR":
        sys_.phase = p0.phase
    t0 = sys_.tangent(p0)
    halves, ends, events = [], [], []
    for sgn in (1.0, -1.0):
        if ends and ends[0].startswith("closed"):
            halves.append([p0])
            ends.append("closed curve")
            events.append([])
            break
        sys_.phase = p0.phase
        pts, reason, evs = _march(sys_, p0, sgn * t0, bounds)
        for _ in range(4):   # at most 4 codimension-2 grazing junctions crossed per direction
            if kind not in ("SN", "PD") or reason.startswith(("reached", "closed")):
                break
            end = _end_on_grazing(tp, kind, pts[-1], bounds, opts)
            if end is None:
                break
            if any(abs(end.values[tp.p1] - e.values[tp.p1]) + abs(end.values[tp.p2] -
                                                               e.values[tp.p2]) < 1e-5
                   for _, e in evs if e.kind == end.kind):
                # back at the junction just crossed: the curve runs alongside the grazing
                # curve on this side, too close to it for Newton on a C^1 map
                reason = (f"runs alongside the GR curve after the {end.kind} point (grazing "
                          f"distance below end_grazing); stopped: {reason}")
                break
            evs.append((len(pts) - 1, end))
            reason = (f"ends on the grazing curve at the {end.kind} point (the map is only "
                      f"C^1 at grazing); stopped: {reason}")
            nxt = _cross(sys_, end, pts[-1])
            if nxt is None:
                break
            end.note = end.note.replace(" ends here on ", " meets ") + (
                "; followed on through it, with the orbit on the other side of the surface")
            more, reason, evs2 = _march(sys_, nxt[0], nxt[1], bounds)
            evs += [(len(pts) + i, e) for i, e in evs2]
            pts = pts + more
        halves.append(pts)
        ends.append(reason)
        events.append(evs)
    fwd, back = halves
    pts = back[::-1] + fwd[1:]
    nb = len(back) - 1
    sps = []
    for idx, ev in events[1][::-1]:
        ev.index = nb - idx - 1
        sps.append(ev)
    for idx, ev in events[0]:
        ev.index = nb + idx
        sps.append(ev)
    ends = ends[::-1]
    _name(sps)
    arrays = _arrays(tp, pts, kind, boundary)
    stats = {"points": len(pts), "map_evaluations": sys_.n_evals,
             "seconds": time.perf_counter() - t_start}
    return Curve(tp.base, tp.p2, kind, arrays, sps, ends, start_index=nb, boundary=boundary,
                 phase=p0.phase, bounds=bounds, options=opts.as_dict(), stats=stats)


def _march(sys_: ExtendedSystem, p0: _Pt, t: np.ndarray, bounds: dict):
    """Pseudo-arclength from ``p0`` along ``t``; returns (points, end reason, events)."""
    opts, tp, d = sys_.opt, sys_.tp, sys_.d
    lo = np.array([bounds[tp.p1][0], bounds[tp.p2][0]])
    hi = np.array([bounds[tp.p1][1], bounds[tp.p2][1]])
    pts = [p0]
    p0.tangent = t
    events: list[tuple[int, CurveSpecialPoint]] = []
    h = opts.step
    while True:
        if len(pts) >= opts.max_points:
            return pts, f"max_points ({opts.max_points}) reached", events
        cur = pts[-1]
        dmin = cur.min_grazing
        cap = opts.max_step
        if dmin < opts.grazing_zone:
            # the arclength at which the nearest grazing distance would reach zero at its
            # present rate of change (the whole zone's width when it does not move)
            rate = opts.grazing_zone
            if len(pts) > 1:
                ds = float(np.linalg.norm(cur.u - pts[-2].u))
                rate = max(abs(dmin - pts[-2].min_grazing) / ds if ds > 0 else rate, 1e-2)
            cap = min(cap, max(opts.grazing_step, opts.grazing_ratio * dmin / rate))
        h = min(h, cap)
        u_pred = cur.u + h * cur.tangent
        new, reason = None, None
        try:
            new = sys_.solve(u_pred, tangent=cur.tangent, u_pred=u_pred)
            tn = sys_.tangent(new, orient=cur.tangent)
            ang = math.acos(min(1.0, abs(float(tn @ cur.tangent))))
            n_gr = len(grazing_crossings(_Others(cur), _Others(new),
                                         range(cur.graze.shape[1])))
            if ang > opts.max_angle:
                reason = f"tangent turned by {ang:.3g} rad"
            elif n_gr > 1 and h > 16 * opts.min_step:
                reason = f"{n_gr} grazing crossings in one step"
        except CurveFailure as exc:
            reason = str(exc)
        near_end = sys_.kind != "GR" and dmin < opts.end_grazing
        if near_end and (reason is not None or new.iterations > 6):
            # an SN / PD curve running into a grazing: the map is only C^1 there and the
            # curve meets the GR curve (tangentially for a fold); stop and let the caller
            # locate the meeting point on the GR curve
            return pts, (f"grazing distance {dmin:.2g} < end_grazing {opts.end_grazing:g}: "
                         f"{reason or 'Newton slows down'}"), events
        if reason is not None:
            if h <= opts.min_step * (1 + 1e-12):
                return pts, stop_reason(reason, cur, opts, events, len(pts) - 1), events
            h = max(0.5 * h, opts.min_step)
            continue
        if sys_.kind == "GR":
            sys_.phase = new.phase
        # the edge of the domain: land on it
        pv = new.u[d:]
        out = (pv < lo) | (pv > hi)
        if out.any():
            cv = cur.u[d:]
            fr = []
            for k in range(2):
                if out[k]:
                    edge = lo[k] if pv[k] < lo[k] else hi[k]
                    fr.append(((edge - cv[k]) / (pv[k] - cv[k]), k, edge))
            frac, k, edge = min(fr)
            guess = cur.u + frac * (new.u - cur.u)
            try:
                end = sys_.solve(guess, fix=(d + k, float(edge)))
                sys_.tangent(end, orient=cur.tangent)
            except CurveFailure as exc:
                return pts, f"could not land on the edge {(tp.p1, tp.p2)[k]} = {edge:g}: " \
                            f"{exc}", events
            for ev in _detect(sys_, cur, end):
                events.append((len(pts) - 1, ev))
            pts.append(end)
            name = (tp.p1, tp.p2)[k]
            events.append((len(pts) - 1, _special(sys_, end, "EP", note=f"edge {name} = "
                                                  f"{edge:g}")))
            return pts, f"reached the edge {name} = {edge:g}", events
        for ev in _detect(sys_, cur, new):
            events.append((len(pts) - 1, ev))
        pts.append(new)
        if new.iterations <= 3:
            h = min(h * opts.grow, opts.max_step)
        if len(pts) > 10 and _passes_near(p0.u, cur.u, new.u, 1e-6) and \
                float(new.tangent @ p0.tangent) > 0.9:
            pts[-1] = p0
            return pts, "closed curve: back at the start point", events


def stop_reason(failure: str, cur: _Pt, opts: CurveOptions, events=(), index: int = -1) -> str:
    """Why a curve stops when its step falls below ``min_step``: what happened, in words,
    then the step and the last failure (``failure``) of the corrector.

    * the tangent turned by more than ``max_angle`` over the smallest step: the curve turns
      back sharply (a corner of a non-smooth curve, or a cusp);
    * the last point is a codimension-2 point located on this curve (``events``, at curve
      point ``index``): the curve ends there;
    * a parameter left the model's admissible domain; the orbit diverged or chattered; the
      tracked turning point of a GR curve disappeared;
    * Newton does not converge next to a grazing of another turning point (``grazing_zone``):
      the map is only C^1 there;
    * several grazings in one step; else the corrector does not converge on the curve.
    """
    tail = f" (step below min_step {opts.min_step:g}; last failure: {failure})"
    at_point = [e for i, e in events if i >= index - 1 and e.kind != "EP"]
    if "tangent turned" in failure:
        what = "the curve turns back sharply (a corner or a cusp of the curve)"
    elif at_point:
        what = f"the curve ends at the codimension-2 point {at_point[-1].kind} located here"
    elif "not admissible" in failure:
        what = "the curve leaves the admissible parameter domain"
    elif "diverged" in failure:
        what = "the orbit diverges"
    elif "chattering" in failure:
        what = "the orbit chatters (too many crossings in one step)"
    elif "turning point was lost" in failure:
        what = "the tracked turning point disappears (the grazing orbit ends)"
    elif "grazing crossings in one step" in failure:
        what = "several turning points graze their surfaces at once"
    elif cur.min_grazing < opts.grazing_zone:
        what = (f"the corrector fails next to a grazing of another turning point (distance "
                f"{cur.min_grazing:.2g}: the map is only C^1 there)")
    else:
        what = "the corrector does not converge on the curve"
    return what + tail


def _end_on_grazing(tp: TwoParameterMap, kind: str, last: _Pt, bounds: dict,
                    opts: CurveOptions, near: float = 1e-3, box: float = 0.02):
    """An SN / PD curve that stops next to a grazing (a tracked distance below ``near``):
    the codimension-2 point where it meets the GR curve, located on that GR curve (on a GR
    curve the fold / flip test is smooth, on the SN / PD curve the multipliers move like the
    square root of the contact depth).  Returns the ``CurveSpecialPoint`` or None."""
    g = np.where(np.isfinite(last.graze), np.abs(last.graze), np.inf) if last.graze.size \
        else last.graze
    if not g.size or float(np.min(g)) > near:
        return None
    i, j = np.unravel_index(int(np.argmin(g)), g.shape)
    d = tp.dim
    small = {}
    for k, name in enumerate((tp.p1, tp.p2)):
        v = float(last.u[d + k])
        small[name] = (max(bounds[name][0], v - box), min(bounds[name][1], v + box))
    want = "GR-SN" if kind == "SN" else "PD-GR"
    try:
        gr = follow_curve(tp, "GR", last.u, small, CurveOptions(
            max_points=200, max_step=min(opts.max_step, 0.2 * box),
            step=min(opts.step, 0.1 * box)), boundary=int(j),
            phase=float(last.ev.turning[i, 0]))
    except (ValueError, CurveFailure):
        return None
    cands = [s for s in gr.special_points if s.kind == want and s.located]
    if not cands:
        return None
    best = min(cands, key=lambda s: abs(s.values[tp.p1] - last.u[d]) +
               abs(s.values[tp.p2] - last.u[d + 1]))
    best.note = (f"the {kind} curve ends here on the GR curve (located on the GR curve; the "
                 f"last {kind} point is {abs(best.values[tp.p2] - last.u[d + 1]):.2g} away in "
                 f"{tp.p2})")
    ustar = np.concatenate((best.y0, [best.values[tp.p1], best.values[tp.p2]]))
    u_gr = np.column_stack((gr.y0, gr.values[tp.p1], gr.values[tp.p2]))
    best._gr_tangent = gr.tangent[int(np.argmin(np.linalg.norm(u_gr - ustar, axis=1)))]
    return best


def _cross(sys_: ExtendedSystem, junction, last: _Pt, steps=(2e-4, 5e-4, 1e-3, 3e-3)):
    """Continue an SN / PD curve through the grazing junction ``junction`` (reached from
    ``last``): the curve goes on with the orbit on the other side of the switching surface.
    Predict straight through (``u* + delta (u* - u_last) / |.|``), correct by the
    Moore-Penrose Newton and accept a point whose grazing distance nearest the junction's
    has the other sign.  Returns ``(point, tangent)`` or None."""
    tp = sys_.tp
    ustar = np.concatenate((junction.y0, [junction.values[tp.p1], junction.values[tp.p2]]))
    direc = ustar - last.u
    if not np.linalg.norm(direc) > 0:
        return None
    direc = direc / np.linalg.norm(direc)
    g_last = _nearest(last.graze)
    d = sys_.d
    k = int(np.argmax(np.abs(direc[d:])))
    # predictors: straight through (a tangential junction, e.g. the fold at GR-SN) and along
    # the GR curve (a corner: the curve turns to run alongside the grazing curve)
    dirs = [direc]
    t_gr = getattr(junction, "_gr_tangent", None)
    if t_gr is not None and np.all(np.isfinite(t_gr)):
        dirs.append(t_gr if float(t_gr @ direc) >= 0 else -t_gr)
    tries = [(delta, None, v) for v in dirs for delta in steps] + \
        [(delta, k, v) for v in dirs for delta in steps]
    for delta, fixed, v in tries:
        guess = ustar + delta * v
        try:
            if fixed is None:
                pt = sys_.solve(guess)
            else:   # step on in the parameter the curve moved in most
                pt = sys_.solve(guess, fix=(d + fixed, float(guess[d + fixed])))
        except CurveFailure:
            continue
        g = _nearest(pt.graze)
        if not (math.isfinite(g) and _sgn(g) * _sgn(g_last) < 0):
            continue
        if float((pt.u - ustar) @ direc) <= 0 or np.linalg.norm(pt.u - ustar) > (
                4 * delta if fixed is None else 0.05):
            continue
        t = sys_.tangent(pt, orient=v)
        return pt, t
    return None


class _Others:
    """A view of a point whose ``graze`` is the distances of its untracked turning points."""

    def __init__(self, pt: _Pt):
        self.ev, self.graze = pt.ev, pt.others


def _passes_near(x, a, b, tol) -> bool:
    """Whether the segment ``a -> b`` passes within ``tol + 0.1 |b - a|`` of ``x`` (the
    chord of a curve through ``x`` misses it by about ``|b - a|^2`` times the curvature)."""
    ab = b - a
    n2 = float(ab @ ab)
    w = 0.0 if n2 == 0 else min(1.0, max(0.0, float((x - a) @ ab) / n2))
    return 0.0 < w < 1.0 and float(np.linalg.norm(a + w * ab - x)) <= tol + 0.1 * math.sqrt(n2)


def _special(sys_, pt: _Pt, kind, note="", boundary=math.nan, located=True):
    tp, d = sys_.tp, sys_.d
    tests = {"defining": float(pt.test), "fold": pt.fold, "flip": pt.flip,
             "grazing": _nearest(pt.graze)}
    return CurveSpecialPoint(kind, {tp.p1: float(pt.u[d]), tp.p2: float(pt.u[d + 1])},
                             pt.y.copy(), tp.period, multipliers(pt.ev.jac), -1, tests,
                             boundary, located, note)


def _nearest(g) -> float:
    g = g[np.isfinite(g)] if g.size else g
    return float(g.ravel()[np.argmin(np.abs(g.ravel()))]) if g.size else math.nan


def _sgn(x):
    return 1 if x > 0 else (-1 if x < 0 else 0)


def _detect(sys_: ExtendedSystem, a: _Pt, b: _Pt) -> list[CurveSpecialPoint]:
    """Codimension-2 points on the segment ``a -> b``, located and ordered along it."""
    kind = sys_.kind
    ta = a.tangent
    sb = float(ta @ (b.u - a.u))
    if not sb > 0:
        return []
    cache = {0.0: a, sb: b}

    def at(s):
        if s not in cache:
            frac = s / sb
            guess = a.u + frac * (b.u - a.u)
            try:
                pt = sys_.solve(guess, tangent=ta, u_pred=a.u + s * ta)
            except CurveFailure:   # retry from the nearest point already corrected
                near = min(cache, key=lambda c: abs(c - s))
                pt = sys_.solve(cache[near].u + (s - near) * ta, tangent=ta,
                                u_pred=a.u + s * ta)
            cache[s] = pt
        return cache[s]

    found = []

    def locate(fn, kind2, note="", boundary=math.nan, j=None):
        try:
            s = brentq(lambda s: fn(at(s)), 0.0, sb, xtol=sys_.opt.locate_tol, rtol=1e-15,
                       maxiter=100)
            pt, ok, nt = at(s), True, note
        except (CurveFailure, RuntimeError, ValueError) as exc:
            s, pt, ok, nt = sb, b, False, f"{note}; location stopped: {exc}".strip("; ")
        if ok and kind2 in REFINED_KINDS:
            pt, why = refine_codim2(sys_, pt, kind2, j)
            if why:
                nt = f"{nt}; {why}".strip("; ")
        sp = _special(sys_, pt, kind2, nt, boundary, ok)
        found.append((s, sp))
        return pt

    if kind in ("SN", "PD"):
        for cr in grazing_crossings(a, b, range(a.graze.shape[1])):
            j = cr["j"]
            if cr["mode"] == "track":
                ph0, ph1 = cr["phase_a"], cr["phase_b"]

                def fn(p, j=j, ph0=ph0, ph1=ph1):
                    frac = _frac(p, a, ta, sb)
                    ph = ph0 + frac * (((ph1 - ph0) + 0.5) % 1.0 - 0.5)
                    col = np.where(np.isfinite(p.graze[:, j]), p.graze[:, j], np.nan)
                    gap = np.abs((p.ev.turning[:, 0] - ph + 0.5) % 1.0 - 0.5)
                    gap[np.isnan(col)] = np.inf
                    return float(col[int(np.argmin(gap))])
            else:
                def fn(p, j=j):
                    col = p.graze[:, j]
                    return float(col[np.argmin(np.abs(col))])
            bval = float(sys_.tp.problem(a.u[-1]).boundaries_at(a.u[-2])[j])
            pt = locate(fn, "GR-SN" if kind == "SN" else "PD-GR", boundary=bval, j=j)
            if abs(fn(pt)) > 1e-8:   # a jump between turning points, not a grazing
                found.pop()
    if kind == "SN" and _sgn(a.flip) * _sgn(b.flip) < 0:
        locate(lambda p: p.flip, "SN-PD")
    if kind == "PD" and _sgn(a.fold) * _sgn(b.fold) < 0:
        locate(lambda p: p.fold, "SN-PD")
    if kind == "GR":
        if _sgn(a.fold) * _sgn(b.fold) < 0:
            locate(lambda p: p.fold, "GR-SN", boundary=_bval(sys_, a))
        if _sgn(a.flip) * _sgn(b.flip) < 0:
            locate(lambda p: p.flip, "PD-GR", boundary=_bval(sys_, a))
    if kind in ("SN", "PD"):
        d = sys_.d
        ea = a.tangent[d:]
        if b.tangent is not None and float(ea @ b.tangent[d:]) < 0 and \
                np.linalg.norm(ea) > 0:
            e = ea / np.linalg.norm(ea)

            def fn(p):
                t = p.tangent if p.tangent is not None else sys_.tangent(p, orient=ta)
                return float(e @ t[d:])

            locate(fn, "CP" if kind == "SN" else "GPD",
                   note="the curve folds back in the parameter plane")
    found.sort(key=lambda x: x[0])
    return [sp for _, sp in found]


#: codimension-2 points refined by Newton on their square defining system (``refine_codim2``)
REFINED_KINDS = ("GR-SN", "PD-GR", "SN-PD")

#: the two test functions of each refined kind (besides the fixed-point equations)
_CODIM2_TESTS = {"GR-SN": ("grazing", "fold"), "PD-GR": ("grazing", "flip"),
                 "SN-PD": ("fold", "flip")}


def refine_codim2(sys_: ExtendedSystem, pt: _Pt, kind2: str, boundary: int | None = None,
                  *, max_iter: int = 10, radius: float = 1e-5) -> tuple[_Pt, str]:
    """Newton on the square defining system of a codimension-2 point located on a curve.

    Unknown ``u = (y, p1, p2)`` (``d + 2`` numbers) and ``d + 2`` equations:
    ``P^n(y; p1, p2) - y = 0`` and the two test functions of ``kind2`` (``_CODIM2_TESTS``):
    ``GR-SN``: ``g(u) = 0`` and ``det(M - I) = 0``; ``PD-GR``: ``g(u) = 0`` and
    ``det(M + I) = 0``; ``SN-PD``: ``det(M - I) = 0`` and ``det(M + I) = 0``, with ``g`` the
    signed distance of the tracked turning point (the one of ``pt`` nearest the surface
    ``boundary``, followed by phase) to its surface.  Bisection along one curve (``_detect``)
    stops where that curve's own corrector stops (its defining condition to ``test_tol`` /
    ``grazing_tol``, its Jacobian by differences); solving both conditions at once by Newton
    converges quadratically to the point itself, so the same point seen from either curve
    through it is the same to rounding (2e-14 for the seed's period-2 PD-GR point).

    Jacobian: the exact ``M - I`` in the state columns of the fixed-point rows, forward
    differences elsewhere (as ``ExtendedSystem.jacobian``).  Returns ``(point, "")``, or the
    unrefined ``pt`` and the reason when Newton does not converge within ``max_iter``
    iterations to ``|du| <= 1e-13 (1 + |u|)`` inside ``radius`` of ``pt`` (the point then
    keeps its bisection value, and says so).
    """
    if kind2 not in _CODIM2_TESTS:
        raise ValueError(f"no square defining system for {kind2!r}; refined kinds are "
                         f"{list(REFINED_KINDS)}")
    tp, d, opts = sys_.tp, sys_.d, sys_.opt
    tests = _CODIM2_TESTS[kind2]
    phase = math.nan
    if "grazing" in tests:
        if boundary is None:
            boundary = sys_.boundary if sys_.kind == "GR" else None
        if sys_.kind == "GR" and boundary == sys_.boundary:
            phase = pt.phase
        if boundary is None or not pt.graze.size:
            return pt, "not refined: no tracked grazing"
        if not math.isfinite(phase):
            col = np.where(np.isfinite(pt.graze[:, boundary]), np.abs(pt.graze[:, boundary]),
                           np.inf)
            phase = float(pt.ev.turning[int(np.argmin(col)), 0])
    gsys = ExtendedSystem(tp, "GR", opts, boundary=boundary, phase=phase)

    def resid(u):
        if "grazing" in tests:
            r, ev, _, _ = gsys.residual(u)
            second = fold_test(ev.jac) if tests[1] == "fold" else flip_test(ev.jac)
            return np.concatenate((r, [second])), ev
        ev = tp.evaluate(u[:d], float(u[d]), float(u[d + 1]))
        if not ev.ok:
            raise CurveFailure(ev.message)
        return np.concatenate((ev.y_end - u[:d], [fold_test(ev.jac), flip_test(ev.jac)])), ev

    u = pt.u.copy()
    try:
        for _ in range(max_iter):
            r, ev = resid(u)
            jac = np.empty((d + 2, d + 2))
            for k in range(d + 2):
                h = opts.fd_rel * max(1.0, abs(u[k]))
                e = np.zeros(d + 2)
                e[k] = h
                jac[:, k] = (resid(u + e)[0] - r) / h
            jac[:d, :d] = ev.jac - np.eye(d)
            du = np.linalg.solve(jac, -r)
            if not np.all(np.isfinite(du)):
                raise CurveFailure("non-finite Newton step")
            u = u + du
            if float(np.max(np.abs(u - pt.u))) > radius:
                return pt, (f"not refined: Newton on the {kind2} system left the "
                            f"{radius:g} neighbourhood of the bisection point")
            if float(np.max(np.abs(du))) <= 1e-13 * (1.0 + float(np.max(np.abs(u)))):
                r, ev, gz, ph = sys_.residual(u, phase=pt.phase if sys_.kind == "GR" else None)
                res = float(np.max(np.abs(r[:d])))
                if res > opts.tol * (1.0 + float(np.max(np.abs(u[:d])))):
                    break
                return sys_.point(u, ev, gz, float(r[d]), ph, pt.iterations, res), ""
    except (CurveFailure, np.linalg.LinAlgError) as exc:
        return pt, f"not refined: {exc}"
    return pt, f"not refined: Newton on the {kind2} system did not converge"


def _frac(p: _Pt, a: _Pt, ta, sb) -> float:
    """Fraction of the segment's arclength at which ``p`` lies."""
    return float(ta @ (p.u - a.u)) / sb if sb else 0.0


def _bval(sys_, a: _Pt) -> float:
    return float(sys_.tp.problem(a.u[-1]).boundaries_at(a.u[-2])[sys_.boundary])


def _name(sps) -> None:
    count: dict[str, int] = {}
    for sp in sps:
        count[sp.kind] = count.get(sp.kind, 0) + 1
        sp.name = f"{sp.kind}{count[sp.kind]}"


#: relative tolerance of the tracked grazing contact in the labels of a GR curve
#: (``grazing_label_ev``): far above the corrector's ``grazing_tol``
LABEL_GRAZING_RTOL = 1e-9

#: phase window around the tracked turning point in which a crossing pair belongs to it (a
#: dip of depth g is crossed at sqrt(2 g / |y1''|) from the turning point, below 1e-4 here)
_GRAZING_WINDOW = 1e-4


def grazing_label_ev(ev: MapEvaluation, g: float, phase: float, boundary: int | None,
                     bval: float) -> MapEvaluation:
    """The evaluation whose impact counts label a point of a GR curve: the tracked grazing
    contact counted as a grazing, not an impact.

    On the curve the tracked turning point lies on its surface ``y1 = bval`` to the
    corrector's tolerance, on either side of it; when it lies beyond the surface (a dip of
    depth ``|g|`` above the map's own tangency tolerance) the map counts the entry of that
    dip, and the label would flip with the sign of ``g``.  Entries (``EV_ENTER_CONTACT`` for
    surface 0, ``EV_ENTER_BACK`` for surface 1) within ``_GRAZING_WINDOW`` in phase of the
    tracked turning point are taken off ``p`` or ``q`` when
    ``|g| <= LABEL_GRAZING_RTOL * (1 + |bval|)``.  Returns ``ev`` itself otherwise.
    """
    if boundary is None or not math.isfinite(g) or not ev.crossings.size or \
            abs(g) > LABEL_GRAZING_RTOL * (1.0 + abs(bval)):
        return ev
    kind = L.EV_ENTER_CONTACT if boundary == 0 else L.EV_ENTER_BACK
    near = np.abs((ev.crossings[:, 0] - phase + 0.5) % 1.0 - 0.5) <= _GRAZING_WINDOW
    n = int(np.sum(near & (ev.crossings[:, 1] == kind)))
    if not n:
        return ev
    return dataclasses.replace(ev, p=ev.p - n) if boundary == 0 else \
        dataclasses.replace(ev, q=ev.q - n)


def _arrays(tp: TwoParameterMap, pts: list[_Pt], kind: str = "",
            boundary: int | None = None) -> dict:
    d = tp.dim
    u = np.array([p.u for p in pts])
    mults = np.array([multipliers(p.ev.jac) for p in pts], dtype=complex)
    labels = []
    stable = []
    for p, m in zip(pts, mults, strict=True):
        st = bool(is_stable(m))
        stable.append(st)
        pr = tp.problem(p.u[d + 1])
        ev = p.ev
        if kind == "GR" and boundary is not None and hasattr(pr, "boundaries_at"):
            ev = grazing_label_ev(ev, float(p.test), float(p.phase), boundary,
                                  float(pr.boundaries_at(p.u[d])[boundary]))
        labels.append(pr.label(ev, st))
    du = np.diff(u, axis=0)
    return {
        "p1": u[:, d], "p2": u[:, d + 1], "y0": u[:, :d], "multipliers": mults,
        "stable": np.array(stable, dtype=bool), "label": np.array(labels, dtype=object),
        "test": np.array([p.test for p in pts]), "fold": np.array([p.fold for p in pts]),
        "flip": np.array([p.flip for p in pts]),
        "grazing": np.array([_nearest(p.graze) for p in pts]),
        "tracked_phase": np.array([p.phase for p in pts]),
        "tangent": np.array([p.tangent for p in pts]),
        "arclength": np.concatenate(([0.0], np.cumsum(np.linalg.norm(du, axis=1)))),
        "iterations": np.array([p.iterations for p in pts], dtype=np.int64),
        "residual": np.array([p.residual for p in pts]),
    }


def bifurcation_set(model, params, bounds: dict, seeds, start_state, *, periods=(1,),
                    kinds=CURVE_KINDS, options: CurveOptions | None = None,
                    tol: float = 1e-6, skip_nonsmooth: bool = True) -> list[Curve]:
    """The codimension-1 curves of the periodic orbits of the periods ``periods`` in the plane
    ``params``.

    At each value ``params[1] = seed`` the period-1 branch in ``params[0]`` (over its whole
    bound) is computed from ``start_state(model_at_seed)`` (a state guess at the lower bound);
    for each period ``2n`` in ``periods`` the period-``2n`` branches are switched at the PD
    points of the period-``n`` branches of that seed (``switch_at_pd``; a branch that rejoins
    its parent at another PD point makes the switch there redundant, as in
    ``follow_cascade``).  Every located SN / PD / GR / GR-SN point of a branch whose period is
    in ``periods`` that no curve of its kind and period computed so far passes through (within
    ``tol`` in ``params[0]`` at that seed) starts a new curve (non-smooth folds, parameter
    extrema without a multiplier at +1, are skipped with ``skip_nonsmooth``).  A PD curve of
    period n is the birth of period 2n.  Returns the curves in the order found (``curve.n``
    is the period); each knows its codimension-2 points.  ``periods`` is an int or a set of
    1, 2, 4, ... (an int p stands for ``(p,)``; periods above 1 need their halves' branches,
    which are computed whether listed or not).

    Returns a ``BifurcationSet``: the list of curves numbered by ``curve_key`` (period, kind,
    then the start point: an order no rounding can change, unlike the order found), and its
    ``codim2``, every codimension-2 point once with the curves that meet there
    (``merge_codim2``).
    """
    from . import continuation as _cont
    from .switching import switch_at_pd

    if isinstance(periods, numbers.Integral) and not isinstance(periods, bool):
        periods = (int(periods),)
    try:
        wanted = sorted({int(p) for p in periods})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"periods must be an int or a sequence of 1, 2, 4, ..., got "
                         f"{periods!r}") from exc
    if not wanted or any(p < 1 or p & (p - 1) for p in wanted):
        raise ValueError(f"periods must be powers of two (1, 2, 4, ...: the period-doubling "
                         f"cascade of the period-1 branch), got {periods!r}")
    p1, p2 = params
    lo1, hi1 = bounds[p1]
    curves: list[Curve] = []
    for seed in seeds:
        m = model.replace(**{p2: float(seed), p1: float(lo1)})
        level = [_cont(m, p1, start_state(m), float(hi1))]
        n = 1
        while True:
            if n in wanted:
                for br in level:
                    _seed_curves(_cont, m, params, bounds, float(seed), br, n, kinds,
                                 options, tol, skip_nonsmooth, curves)
            if 2 * n > wanted[-1]:
                break
            nxt = []
            for br in level:
                pds = br.special("PD")
                covered: set[int] = set()
                for k, sp in enumerate(pds):
                    if k in covered or not sp.located:
                        continue
                    try:
                        child = switch_at_pd(br.problem, sp, bounds=(float(lo1), float(hi1)))
                    except ValueError:
                        continue
                    nxt.append(child)
                    if child.end_reason.startswith("merged into"):
                        end = float(child.param[-1])
                        for i, q in enumerate(pds):
                            if i != k and abs(q.value - end) <= 1e-6 * max(1.0, abs(end)):
                                covered.add(i)
            level, n = nxt, 2 * n
            if not level:
                break
    return BifurcationSet(curves)


def curve_key(curve: Curve) -> tuple:
    """Sort key of a curve in a set: ``(period, kind in CURVE_KINDS order, p2, p1)`` of its
    start point (distinct curves of one kind and period start at distinct points, so the key
    does not hinge on the last bits of any value)."""
    i = curve.start_index
    return (curve.n, CURVE_KINDS.index(curve.kind), float(curve.values[curve.params[1]][i]),
            float(curve.values[curve.params[0]][i]))


@dataclass
class Codim2Point:
    """A codimension-2 point of a bifurcation set, listed once.

    kind, period, values ``{p1: .., p2: ..}``, y0, multipliers: the point (from the curve
    through it whose location is best: located, refined by ``refine_codim2``, first in curve
    order); curves: ``[(index, kind, name on that curve), ...]`` of every curve that meets
    there, in curve order; name: ``kind`` + its number in the set (points of a kind numbered
    by ``(period, p2, p1)``); located / note: as for ``CurveSpecialPoint`` (the note of the
    chosen point); spread: the largest distance in either parameter between the locations of
    the point on its curves (0 for a point on one curve).
    """

    kind: str
    period: int
    values: dict
    y0: np.ndarray
    multipliers: np.ndarray
    curves: list = field(default_factory=list)
    name: str = ""
    located: bool = True
    note: str = ""
    spread: float = 0.0


def _quality(sp: CurveSpecialPoint) -> int:
    return 2 * bool(sp.located) + ("not refined" not in sp.note)


def merge_codim2(curves, tol: float = 1e-6) -> list[Codim2Point]:
    """The codimension-2 points of ``curves`` (ends on the parameter box, EP, left out), each
    point once: points of one kind and period on several curves within ``tol * (1 + |v|)``
    in both parameters are one point (a GR-SN point lies on its SN and its GR curve, a
    PD-GR point on its PD and its GR curve).  Sorted by kind (``CODIM2_KINDS`` order),
    period, p2, p1 and named per kind."""
    curves = list(curves)
    out: list[list] = []   # [point, the special point it was taken from]
    for k, c in enumerate(curves):
        p1, p2 = c.params
        for sp in c.special_points:
            if sp.kind == "EP":
                continue
            v = (float(sp.values[p1]), float(sp.values[p2]))
            same = None
            for entry in out:
                pt, best = entry
                if pt.kind == sp.kind and pt.period == c.n and all(
                        abs(x - float(best.values[q])) <= tol * (1.0 + abs(x))
                        for x, q in zip(v, (p1, p2), strict=True)):
                    same = entry
                    break
            if same is None:
                pt = Codim2Point(sp.kind, c.n, dict(sp.values), sp.y0.copy(),
                                 np.asarray(sp.multipliers).copy(), [(k, c.kind, sp.name)],
                                 located=sp.located, note=sp.note)
                out.append([pt, sp])
                continue
            pt, best = same
            pt.curves.append((k, c.kind, sp.name))
            pt.spread = max(pt.spread, *(abs(x - float(best.values[q]))
                                         for x, q in zip(v, (p1, p2), strict=True)))
            if _quality(sp) > _quality(best):
                pt.values, pt.y0 = dict(sp.values), sp.y0.copy()
                pt.multipliers = np.asarray(sp.multipliers).copy()
                pt.located, pt.note = sp.located, sp.note
                same[1] = sp
    pts = [pt for pt, _ in out]
    if pts:
        p1, p2 = curves[0].params
        pts.sort(key=lambda q: (CODIM2_KINDS.index(q.kind), q.period, q.values[p2],
                                q.values[p1]))
    count: dict[str, int] = {}
    for q in pts:
        count[q.kind] = count.get(q.kind, 0) + 1
        q.name = f"{q.kind}{count[q.kind]}"
    return pts


class BifurcationSet(list):
    """The curves of ``bifurcation_set``, numbered by ``curve_key`` (a list of ``Curve``),
    with ``codim2``: the codimension-2 points of the set, each once (``merge_codim2``)."""

    def __init__(self, curves=()):
        super().__init__(sorted(curves, key=curve_key))
        self.codim2 = merge_codim2(self)


def _seed_curves(_cont, m, params, bounds, seed, br, n, kinds, options, tol, skip_nonsmooth,
                 curves) -> None:
    """Start a curve at every located event of ``br`` (period ``n``) not yet on a curve."""
    p1, p2 = params
    for sp in br.special_points:
        if not sp.located or (skip_nonsmooth and "non-smooth" in sp.note):
            continue
        for kind in (("SN", "GR") if sp.kind == "GR-SN" else (sp.kind,)):
            if kind not in kinds:
                continue
            # a GR-SN point's value is its fold's; its grazing lies `separation` away
            near = tol + (2.0 * sp.separation if math.isfinite(sp.separation) else 0.0)
            if any(c.kind == kind and c.n == n and
                   any(abs(q["values"][p1] - sp.value) < near for q in c.solve_at(p2, seed))
                   for c in curves):
                continue
            try:
                curves.append(_cont(br.problem.model if hasattr(br.problem, "model") else m,
                                    params, sp, bounds=bounds, kind=kind, options=options))
            except ValueError:
                continue


def _label_period(label) -> int | None:
    """The period n of an ``n-p-q`` attractor label (None for chaotic / unresolved / ...)."""
    head = str(label).split("-", 1)[0]
    return int(head) if "-" in str(label) and head.isdigit() else None


def _crossings(x, y, level) -> np.ndarray:
    """Values of ``x`` where the polyline ``(x, y)`` crosses ``y = level`` (linear
    interpolation between stored points)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    d = y - level
    out = list(x[d == 0.0])
    k = np.flatnonzero(d[:-1] * d[1:] < 0)
    w = d[k] / (d[k] - d[k + 1])
    out += list(x[k] + w * (x[k + 1] - x[k]))
    return np.array(out)


def plane_boundaries(curves, plane, *, periods=(1, 2), tol_cells: float = 1.0,
                     variables=("label_up", "label_down")) -> dict:
    """Check that the curves lie on the region boundaries of a brute-force parameter plane.

    ``plane`` is a ``geardyn.parameter_plane`` dataset over the curves' two parameters (x the
    curves' first parameter).  A *boundary* is a pair of neighbouring grid points (along x in
    a row, or along y in a column) where the attractor a sweep follows (``variables``: the up
    and down sweeps' labels ``n-p-q``) changes between two periodic attractors whose periods
    ``p``, ``q`` are explained by the curves: the same period ``n`` in ``periods`` (a fold or
    a grazing of that orbit) or ``n`` and ``2n`` (its period doubling, or a jump between the
    two).  Changes to or from chaotic, unresolved or longer-period motion are not boundaries of
    these curves and are skipped.  A boundary is *explained* when a curve of period ``p`` or
    ``q`` crosses the segment between the two points extended by ``tol_cells`` grid spacings
    at both ends (crossings of the stored polylines, linearly interpolated).

    Returns ``{"checked": int, "explained": int, "unexplained": [dict], "skipped": int,
    "cells": (dx, dy)}``; each unexplained entry names the variable, both points and labels.
    """
    curves = list(curves)
    if not curves:
        raise ValueError("plane_boundaries needs at least one curve")
    p1, p2 = curves[0].params
    if plane.attrs.get("x_param") != p1 or plane.attrs.get("y_param") != p2:
        raise ValueError(f"the parameter plane is in ({plane.attrs.get('x_param')!r}, "
                         f"{plane.attrs.get('y_param')!r}), the curves in ({p1!r}, {p2!r})")
    if not (isinstance(tol_cells, numbers.Real) and tol_cells >= 0):
        raise ValueError(f"tol_cells must be a number >= 0, got {tol_cells!r}")
    ok_periods = set()
    for n in periods:
        ok_periods |= {(n, n), (n, 2 * n), (2 * n, n)}
    x = np.asarray(plane[p1].values, dtype=float)
    y = np.asarray(plane[p2].values, dtype=float)
    dx = float(np.min(np.diff(x))) if x.size > 1 else 0.0
    dy = float(np.min(np.diff(y))) if y.size > 1 else 0.0
    h_cache: dict = {}
    v_cache: dict = {}

    def cross(cache, k, level, along):
        key = (k, level)
        if key not in cache:
            c = curves[k]
            a, b = (c.values[p1], c.values[p2]) if along == "x" else (c.values[p2],
                                                                      c.values[p1])
            cache[key] = _crossings(a, b, level)
        return cache[key]

    checked = explained = skipped = 0
    unexplained = []
    for var in variables:
        lab = np.asarray(plane[var].values).astype(str)
        pairs = [((j, i), (j, i + 1)) for j in range(lab.shape[0])
                 for i in range(lab.shape[1] - 1)]
        pairs += [((j, i), (j + 1, i)) for j in range(lab.shape[0] - 1)
                  for i in range(lab.shape[1])]
        for a, b in pairs:
            la, lb = lab[a], lab[b]
            if la == lb:
                continue
            pa, pb = _label_period(la), _label_period(lb)
            if pa is None or pb is None or (pa, pb) not in ok_periods:
                skipped += 1
                continue
            checked += 1
            cands = [k for k, c in enumerate(curves) if c.n in (pa, pb)]
            if a[0] == b[0]:      # along x, in the row y[a[0]]
                lo, hi = x[a[1]] - tol_cells * dx, x[b[1]] + tol_cells * dx
                hit = any(np.any((v >= lo) & (v <= hi)) for k in cands
                          for v in [cross(h_cache, k, float(y[a[0]]), "x")])
            else:                 # along y, in the column x[a[1]]
                lo, hi = y[a[0]] - tol_cells * dy, y[b[0]] + tol_cells * dy
                hit = any(np.any((v >= lo) & (v <= hi)) for k in cands
                          for v in [cross(v_cache, k, float(x[a[1]]), "y")])
            if hit:
                explained += 1
            else:
                unexplained.append({"variable": var, p1: (float(x[a[1]]), float(x[b[1]])),
                                    p2: (float(y[a[0]]), float(y[b[0]])),
                                    "labels": (str(la), str(lb))})
    return {"checked": checked, "explained": explained, "unexplained": unexplained,
            "skipped": skipped, "cells": (dx, dy)}

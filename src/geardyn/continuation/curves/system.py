"""The extended system of a codimension-1 curve in two parameters and its Newton corrector.

Unknown ``u = (y, p1, p2)`` (``d + 2`` numbers), ``d + 1`` equations:

* ``P^n(y; p1, p2) - y = 0`` (the fixed point) and one defining condition:
* SN: ``det(M - I) = 0``; PD: ``det(M + I) = 0`` (``M = D P^n``, the exact monodromy);
* GR: ``g(y; p1, p2) = 0``, the signed distance ``s_j`` of one tracked turning point of the
  orbit (tracked by phase from point to point) to the switching surface ``j``.

Jacobian: the fixed-point rows use the exact monodromy ``M - I``; their parameter columns and
the whole row of the defining condition are forward differences of the exact map / monodromy /
turning points (no analytic second derivatives are available).  The residual itself is always
evaluated exactly, so only the Newton rate, not the accuracy of the points, depends on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...floquet import flip_test, fold_test
from ..options import CurveOptions
from ..problem import LinearForcedProblem, MapEvaluation, MapProblem

CURVE_KINDS = ("SN", "PD", "GR")


class CurveFailure(Exception):
    """The corrector on the extended system did not converge."""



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
class CurvePoint:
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
    #: the flip's cubic normal-form coefficient (PD curves, computed on demand)
    flip_cubic: float | None = None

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

    def point(self, u, ev, gz, test, ph, it, res, jac=None) -> CurvePoint:
        """A corrected point; on a GR curve the tracked distance is masked (nan) in
        ``others``, the grazing distances of the other turning points."""
        others = gz
        if self.kind == "GR" and gz.size:
            others = gz.copy()
            gap = np.abs((ev.turning[:, 0] - ph + 0.5) % 1.0 - 0.5)
            others[int(np.argmin(gap)), self.boundary] = np.nan
        return CurvePoint(u.copy(), ev, gz, test, it, res, jac=jac, phase=ph, others=others)

    def test_ok(self, value) -> bool:
        return abs(value) <= (self.opt.grazing_tol if self.kind == "GR" else self.opt.test_tol)

    def solve(self, u, *, tangent=None, u_pred=None, fix: tuple[int, float] | None = None
              ) -> CurvePoint:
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
        for it in range(self.opt.max_corrector_iter + 1):
            r, ev, gz, ph = self.residual(u)
            res = float(np.max(np.abs(r[:d])))
            conv = (res <= tol * (1.0 + float(np.max(np.abs(u[:d])))) and
                    self.test_ok(r[d]))
            if conv and last_du <= 1e-8:
                return self.point(u, ev, gz, float(r[d]), ph, it, res, jac)
            if it == self.opt.max_corrector_iter:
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
        raise CurveFailure(f"Newton did not converge in {self.opt.max_corrector_iter} iterations "
                           f"(residual {res:.3g}, test {r[d]:.3g})")

    def tangent(self, pt: CurvePoint, orient=None) -> np.ndarray:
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



def square_newton_step(resid, u: np.ndarray, r: np.ndarray, monodromy: np.ndarray,
                       fd_rel: float) -> np.ndarray:
    """The Newton update ``du`` of a square defining system ``resid(u) = (r, ...)`` of a
    codimension-2 point in ``u = (y, p1, p2)``: the exact ``M - I`` in the state columns of the
    ``d`` fixed-point rows, forward differences (relative step ``fd_rel``) elsewhere."""
    n = len(u)
    d = monodromy.shape[0]
    jac = np.empty((n, n))
    for k in range(n):
        h = fd_rel * max(1.0, abs(u[k]))
        e = np.zeros(n)
        e[k] = h
        jac[:, k] = (resid(u + e)[0] - r) / h
    jac[:d, :d] = monodromy - np.eye(d)
    du = np.linalg.solve(jac, -r)
    if not np.all(np.isfinite(du)):
        raise CurveFailure("non-finite Newton step")
    return du


def solve_square(sys_: ExtendedSystem, resid, pt: CurvePoint, kind2: str, converged, *,
                 max_iter: int, radius: float) -> tuple[CurvePoint, str]:
    """Newton (``square_newton_step``) on the square system ``resid`` of a codimension-2 point
    of kind ``kind2`` from the located curve point ``pt``, until ``converged(step, scale, it,
    last)`` (``step = |du|_inf``, ``scale = 1 + |u|_inf``, ``last`` the previous step) and the
    curve's own fixed-point residual is below ``tol``.  Returns ``(point, "")``, or ``pt`` and
    the reason ("not refined: ...") when Newton fails, leaves ``radius`` of ``pt`` or does not
    converge in ``max_iter`` iterations."""
    d, opts = sys_.d, sys_.opt
    u = pt.u.copy()
    last = math.inf
    try:
        for it in range(max_iter):
            r, ev = resid(u)
            du = square_newton_step(resid, u, r, ev.jac, opts.fd_rel)
            u = u + du
            if float(np.max(np.abs(u - pt.u))) > radius:
                return pt, (f"not refined: Newton on the {kind2} system left the {radius:g} "
                            f"neighbourhood of the located point")
            step, scale = float(np.max(np.abs(du))), 1.0 + float(np.max(np.abs(u)))
            if converged(step, scale, it, last):
                r, ev, gz, ph = sys_.residual(u, phase=pt.phase if sys_.kind == "GR" else None)
                res = float(np.max(np.abs(r[:d])))
                if res > opts.tol * (1.0 + float(np.max(np.abs(u[:d])))):
                    break
                return sys_.point(u, ev, gz, float(r[d]), ph, pt.iterations, res), ""
            last = step
    except (CurveFailure, np.linalg.LinAlgError) as exc:
        return pt, f"not refined: {exc}"
    return pt, f"not refined: Newton on the {kind2} system did not converge"

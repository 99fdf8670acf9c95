"""Corrected points of a branch and the Newton corrector that produces them.

A ``ContPoint`` is one converged fixed point ``(y, mu)`` of ``P^n`` with everything the event
tests need: monodromy, multipliers, test functions (fold ``det(M - I)``, flip ``det(M + I)``,
Neimark-Sacker ``prod(l_i l_j - 1)``), the per-turning-point grazing distances and the tangent.
Internally the unknown is ``u = (y, mu / scale)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..floquet import flip_test, fold_test, has_complex_pair, is_stable, multipliers, ns_test
from .problem import MapEvaluation, MapProblem


@dataclass
class ContPoint:
    u: np.ndarray            # (y, mu / scale)
    mu: float
    ev: MapEvaluation
    gmu: np.ndarray          # dG/d(mu/scale) at the point
    mults: np.ndarray
    stable: bool
    label: str
    fold: float
    flip: float
    ns: float
    complex_pair: bool
    graze: np.ndarray        # (k, n_boundaries) signed distances at the turning points
    iterations: int
    residual: float
    tangent: np.ndarray | None = None

    @property
    def y(self) -> np.ndarray:
        return self.u[:-1]

    @property
    def signature(self) -> tuple[int, int]:
        return self.ev.signature

    @property
    def min_grazing(self) -> float:
        """Smallest |distance| of a turning point to a switching surface (inf if none)."""
        return float(np.min(np.abs(self.graze))) if self.graze.size else math.inf

    def nearest_grazing(self) -> float:
        """The signed distance of smallest modulus (nan if none)."""
        if not self.graze.size:
            return math.nan
        flat = self.graze.ravel()
        return float(flat[np.argmin(np.abs(flat))])


class CorrectorFailure(Exception):
    """The Newton corrector did not converge (message says why)."""


class Corrector:
    """Newton's method on ``[P^n(y; mu) - y ; constraint] = 0`` for one problem.

    The constraint is the pseudo-arclength condition ``t . (u - u_pred) = 0`` or, for a point
    at a fixed parameter value, ``mu = value``.  ``dG/dmu`` is evaluated once per solve (chord)
    unless given; the state Jacobian ``M - I`` is exact at every iterate.
    """

    def __init__(self, problem: MapProblem, scale: float, options):
        self.problem = problem
        self.scale = scale
        self.opt = options
        self.n_solves = 0
        self.n_iterations = 0

    def mu_of(self, u) -> float:
        return float(u[-1] * self.scale)

    def gmu(self, y, mu) -> np.ndarray:
        return self.problem.dG_dmu(y, mu, self.opt.fd_rel) * self.scale

    def solve(self, u_init, *, tangent=None, u_pred=None, fixed_mu=None, gmu=None) -> ContPoint:
        d = self.problem.dim
        u = np.array(u_init, dtype=float)
        if fixed_mu is not None:
            u[-1] = fixed_mu / self.scale
        self.n_solves += 1
        eye = np.eye(d)
        last = math.inf
        growth = 0
        for it in range(self.opt.max_corrector_iter + 1):
            y, mu = u[:d], self.mu_of(u)
            rule = self.problem.check_value(mu)
            if rule is not None:
                raise CorrectorFailure(f"parameter left its domain: {rule}")
            ev = self.problem.evaluate(y, mu)
            if not ev.ok:
                raise CorrectorFailure(ev.message)
            g = ev.y_end - y
            if fixed_mu is not None:
                c = 0.0
            else:
                c = float(tangent @ (u - u_pred))
            res = max(float(np.max(np.abs(g))), abs(c))
            if not math.isfinite(res):
                raise CorrectorFailure("non-finite residual")
            if res <= self.opt.tol * (1.0 + float(np.max(np.abs(y)))):
                return self._point(u, mu, ev, it, res, gmu)
            if it == self.opt.max_corrector_iter:
                break
            if res > last:
                growth += 1
                if growth >= 3:
                    raise CorrectorFailure(f"corrector diverging (residual {res:.3g})")
            if gmu is None or (res > 0.1 * last and it > 0):
                # chord derivative first; refreshed (Newton) when convergence is slow
                gmu = self.gmu(y, mu)
            last = res
            self.n_iterations += 1
            jac = np.empty((d + 1, d + 1))
            jac[:d, :d] = ev.jac - eye
            jac[:d, d] = gmu
            if fixed_mu is not None:
                jac[d, :] = 0.0
                jac[d, d] = 1.0
            else:
                jac[d, :] = tangent
            rhs = np.concatenate((-g, [-c]))
            try:
                du = np.linalg.solve(jac, rhs)
            except np.linalg.LinAlgError as exc:
                raise CorrectorFailure("singular extended Jacobian") from exc
            if not np.all(np.isfinite(du)):
                raise CorrectorFailure("singular extended Jacobian")
            u = u + du
        raise CorrectorFailure(f"no convergence in {self.opt.max_corrector_iter} Newton "
                               f"iterations (residual {res:.3g})")

    def solve_flip(self, y, mu, *, max_iter: int = 30) -> ContPoint:
        """The period-doubling point near ``(y, mu)``: Newton on the augmented system
        ``[P^n(y) - y ; det(D P^n + I)] = 0`` (the flip test's derivatives by central
        differences).  Used where a period-2n branch rejoins this period-n branch."""
        d = self.problem.dim
        u = np.concatenate((np.asarray(y, dtype=float), [mu / self.scale]))

        def f(uu):
            ev = self.problem.evaluate(uu[:d], self.mu_of(uu), details=False)
            if not ev.ok:
                raise CorrectorFailure(ev.message)
            return np.concatenate((ev.y_end - uu[:d], [flip_test(ev.jac)])), ev

        for _ in range(max_iter):
            r, ev = f(u)
            if np.max(np.abs(r)) <= self.opt.tol * (1.0 + np.max(np.abs(u[:d]))):
                return self.point_at(u[:d], self.mu_of(u))
            jac = np.empty((d + 1, d + 1))
            for k in range(d + 1):
                h = 1e-6 * max(1.0, abs(u[k]))
                e = np.zeros(d + 1)
                e[k] = h
                jac[:, k] = (f(u + e)[0] - f(u - e)[0]) / (2 * h)
            try:
                du = np.linalg.solve(jac, -r)
            except np.linalg.LinAlgError as exc:
                raise CorrectorFailure("singular PD system") from exc
            u = u + du
        raise CorrectorFailure("PD refinement did not converge")

    def point_at(self, y, mu) -> ContPoint:
        """The ``ContPoint`` at ``(y, mu)`` as given (no Newton; for known fixed points)."""
        ev = self.problem.evaluate(np.asarray(y, dtype=float), mu)
        if not ev.ok:
            raise CorrectorFailure(ev.message)
        u = np.concatenate((np.asarray(y, dtype=float), [mu / self.scale]))
        res = float(np.max(np.abs(ev.y_end - u[:-1])))
        return self._point(u, float(mu), ev, 0, res, None)

    def _point(self, u, mu, ev, it, res, gmu_hint) -> ContPoint:
        mono = self.problem.floquet_matrix(ev)
        mults = multipliers(mono)
        st = is_stable(mults)
        return ContPoint(u=u.copy(), mu=mu, ev=ev, gmu=gmu_hint, mults=mults, stable=st,
                         label=self.problem.label(ev, st), fold=fold_test(mono),
                         flip=flip_test(mono), ns=ns_test(mono),
                         complex_pair=has_complex_pair(mults),
                         graze=self.problem.grazing_distances(ev, mu), iterations=it,
                         residual=res)

    def tangent(self, pt: ContPoint, orient=None, direction: float = 0.0) -> np.ndarray:
        """Unit null vector of ``[M - I | dG/dmu]`` at ``pt`` (fresh ``dG/dmu``), oriented along
        ``orient`` (a previous tangent) or so that its parameter component has the sign of
        ``direction``."""
        d = self.problem.dim
        pt.gmu = self.gmu(pt.y, pt.mu)
        a = np.empty((d, d + 1))
        a[:, :d] = pt.ev.jac - np.eye(d)
        a[:, d] = pt.gmu
        _, _, vt = np.linalg.svd(a)
        t = vt[-1]
        t = t / np.linalg.norm(t)
        if orient is not None:
            if float(t @ orient) < 0.0:
                t = -t
        elif direction != 0.0 and t[-1] * direction < 0.0:
            t = -t
        pt.tangent = t
        return t

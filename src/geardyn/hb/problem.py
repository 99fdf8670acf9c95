"""The harmonic-balance residual as a continuation problem (``HBProblem``).

The continuation algorithm (``geardyn.continuation.algorithm``) follows zeros of
``G(y; mu) = y_end - y``.  Here ``y = z`` is the Fourier coefficient vector and
``y_end = z - R(z; mu)``, so ``G = -R`` and the map Jacobian handed over is ``I - dR/dz``: the
corrector's ``D G = -dR/dz`` is the exact harmonic-balance Jacobian.  Stability and the fold,
flip and Neimark-Sacker tests use the Hill monodromy (``floquet_matrix``,
``geardyn.hb.hill``), so the algorithm's events, options and ``Branch`` are those of shooting.

Validity: with ``max_error`` set, a converged point (``max |R| <= details_tol
(1 + max |z|)``) whose truncation estimate (``geardyn.hb.residual``) exceeds
``max_error (1 + max_theta |x|_inf)`` is refused (``ok = False`` with a message starting
``HB_INVALID``); the corrector fails there and the branch ends at its last valid point with that
reason (``geardyn.hb.frc`` reports it).
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math

import numpy as np

from .. import _checks
from ..continuation.problem import MapEvaluation, ModelProblem
from . import basis
from .grazing import surface_extrema
from .hill import hill
from .residual import evaluate
from .solution import HBSolution, extrema, finish
from .system import build_system, check_harmonics, operators, require_no_resets

#: the first word of the message of a point refused for its truncation estimate
HB_INVALID = "HB_INVALID"
#: the orbit details (label counts, extrema, section states, validity) are computed only for
#: an iterate with ``max |R| <= details_tol (1 + max |z|)`` (default ``DETAILS_RESIDUAL``;
#: ``frc`` sets the corrector's ``tol``, whose acceptance test has the same scale, so every
#: accepted point has them): the corrector keeps only the evaluation at convergence, so the
#: earlier Newton iterates need none
DETAILS_RESIDUAL = 1e-9


def period_mask(H: int, d: int, step: int) -> np.ndarray | None:
    """The 0/1 mask of the coefficients of the harmonics ``k`` with ``k % step == 0`` (those of
    a period-n orbit in a series of ``Omega / (step n)``); None for ``step = 1`` (all)."""
    if step == 1:
        return None
    k = np.concatenate(([0], np.repeat(np.arange(1, H + 1), 2)))
    return np.repeat((k % step == 0).astype(float), d)


def _omega_free(model) -> bool:
    """Whether ``model``'s field harmonics and surfaces are the same at another Omega."""
    other = model.replace(Omega=float(model.Omega) * 1.375 + 0.125)
    a, b = model.description, other.description
    return bool(a.harmonics.shape == b.harmonics.shape and np.array_equal(a.harmonics, b.harmonics)
                and np.array_equal(a.normals, b.normals) and np.array_equal(a.offsets, b.offsets))


class HBProblem(ModelProblem):
    """Harmonic-balance solutions of ``model`` with ``H`` harmonics of ``Omega / period`` in the
    parameter ``param`` (module docstring).  ``max_error``: the validity tolerance (None: no
    validity check).  Labels are ``ModelProblem``'s (the model's label counts, here from the
    switching phases); grazing is detected on every switching surface (``boundaries``: the
    model's offsets) from the extrema of the surface functions of the series
    (``geardyn.hb.grazing``).  ``layout``: the unknowns are ``H`` harmonics of
    ``Omega / layout`` (default: the period); a layout that is a multiple ``m n`` of the period
    ``n`` makes the problem the period-n view of that series, ``y_end = Pi (z - R(z))`` with
    ``Pi`` keeping the harmonics ``k % m == 0`` (``period_mask``), so that the period-2n
    problem's ``with_period(n)`` tests period-n-ness of its own unknowns
    (``geardyn.hb.switching``)."""

    def __init__(self, model, param: str, H: int, period: int = 1, *,
                 max_error: float | None = None, layout: int | None = None):
        super().__init__(model, param, period)   # the model and parameter checks of shooting
        require_no_resets(model)
        self.H = check_harmonics(H)
        self.layout = self.period if layout is None else _checks.as_count(layout, "layout", 1)
        if self.layout % self.period:
            raise ValueError(f"layout = {self.layout} violates the rule: a multiple of the "
                             f"period {self.period} (harmonics of Omega / layout)")
        self._keep = period_mask(self.H, model.dimension, self.layout // self.period)
        self.max_error = None if max_error is None else _checks.as_positive(max_error,
                                                                             "max_error")
        self.dim = basis.n_coefficients(self.H, model.dimension)
        self.details_tol = DETAILS_RESIDUAL
        self._sys = (None, None)
        base = build_system(model, self.H, self.layout)  # validates H against the memory limit
        self._omega_free = base if param == "Omega" and _omega_free(model) else None

    def __repr__(self):
        return (f"HBProblem({self.model!r}, param={self.param!r}, H={self.H}, "
                f"period={self.period}, layout={self.layout})")

    def boundaries_at(self, mu: float) -> tuple:
        """The offsets of the switching surfaces at ``param = mu`` (not rebuilt for Omega on a
        model whose surfaces do not depend on it)."""
        if self._omega_free is not None:
            return self.boundaries
        return super().boundaries_at(mu)

    def system_at(self, mu: float):
        """The ``HBSystem`` at ``param = mu``.  For ``param = "Omega"`` on a model whose
        fields and surfaces do not depend on Omega (checked once, at construction) only
        ``w = Omega / n`` changes and the model is not rebuilt (its ``model`` is then the
        constructed one: use :meth:`orbit` for a solution)."""
        if self._sys[0] != mu:
            if self._omega_free is not None:
                sys_mu = dataclasses.replace(self._omega_free, w=float(mu) / self.layout)
            else:
                sys_mu = build_system(self.model_at(mu), self.H, self.layout)
            self._sys = (mu, sys_mu)
        return self._sys[1]

    def check_value(self, mu: float) -> str | None:
        if self._omega_free is not None and "Omega" not in self.model.rules:
            # the model is not rebuilt for Omega (system_at): its one rule on Omega is Omega > 0
            if math.isfinite(mu) and mu > 0.0:
                return None
            return (f"{type(self.model).__name__}.Omega = {mu!r} violates the rule Omega > 0")
        return super().check_value(mu)

    def evaluate(self, y, mu, *, jacobian=True, details=True) -> MapEvaluation:
        y = np.asarray(y, dtype=float)
        if y.shape != (self.dim,):
            return MapEvaluation(y, None, False, f"not a {self.dim}-coefficient vector")
        system = self.system_at(mu)
        ev = evaluate(system, y, jacobian=jacobian)
        if not ev.ok:
            return MapEvaluation(y.copy(), None, False, ev.message)
        jac = np.eye(self.dim) - ev.jac if jacobian else None
        y_end = y - ev.residual
        if self._keep is not None:        # a period-n view of a series of Omega / layout
            y_end *= self._keep
            jac = self._keep[:, None] * jac if jacobian else None
        out = MapEvaluation(y_end, jac)
        out.hb = (system.w, ev.crossings, ev.jac)   # ev.jac: dR/dz (None without jacobian)
        scale = 1.0 + float(np.max(np.abs(y)))
        if not details or np.max(np.abs(ev.residual)) > self.details_tol * scale:
            return out
        d, H = system.d, self.H
        desc = system.model.description
        cr = ev.crossings
        counts = tuple(int(np.sum((cr[:, 1] == i) & (cr[:, 2] == s)))
                       for i, s in desc.label_events) or (0,)
        Z = y.reshape(2 * H + 1, d)
        out.turning, out.graze = surface_extrema(system, y)
        first = out.graze[:, 0][np.isfinite(out.graze[:, 0])] if desc.n_surfaces else ()
        if len(first):   # the extrema of n_0 . x are those of s_0, found rigorously
            lo, hi = float(first.min() + desc.offsets[0]), float(first.max() + desc.offsets[0])
        else:
            lo, hi = extrema(Z @ desc.normals[0] if desc.n_surfaces else Z[:, 0], H)
        if self.layout == 1:
            out.poincare = (Z[0] + Z[1::2].sum(axis=0))[None, :]
        else:
            out.poincare = basis.evaluate(y, H, d, 2.0 * math.pi * np.arange(self.period)
                                          / self.layout)
        out.counts, out.extrema = counts, np.array([[lo, hi]])
        if self.max_error is not None:
            est = evaluate(system, y, jacobian=False, estimate=True).estimate
            grid = np.linspace(0.0, 2.0 * np.pi, 4 * H + 4, endpoint=False)
            size = 1.0 + float(np.max(np.abs(basis.evaluate(y, H, d, grid))))
            if est > self.max_error * size:
                out.ok = False
                out.message = (f"{HB_INVALID}: truncation estimate {est:.3g} above max_error "
                               f"{self.max_error:g} x (1 + max |x|) = {self.max_error * size:.3g}"
                               f" at {self.param} = {mu:.10g}")
        return out

    def dG_dmu(self, y: np.ndarray, mu: float, rel: float = 1e-6) -> np.ndarray:
        """``dG/dmu = -dR/dmu``: for Omega on a model whose fields do not depend on it only
        ``w = Omega / n`` moves, ``dR/dOmega = D z / n`` exactly; else central differences."""
        if self._omega_free is not None:
            out = -(operators(self.H, self.model.dimension)[1] @ np.asarray(y, float)) \
                / self.layout
            return out if self._keep is None else out * self._keep
        return super().dG_dmu(y, mu, rel)

    def floquet_matrix(self, ev: MapEvaluation) -> np.ndarray:
        """The Hill monodromy of the point (``geardyn.hb.hill``), cached on the evaluation."""
        cached = getattr(ev, "hill", None)
        if cached is None:
            w, _, jac = ev.hb
            cached = hill(jac, self.H, self.model.dimension, w)
            ev.hill = cached
        return cached.monodromy

    def with_period(self, period: int) -> HBProblem:
        """The period-``period`` problem on the same unknowns where ``period`` divides the
        layout (a view: the harmonics of other periods are projected out), else a new
        layout of ``H`` harmonics of ``Omega / period``."""
        layout = self.layout if self.layout % period == 0 else None
        return HBProblem(self.model, self.param, self.H, period, max_error=self.max_error,
                         layout=layout)

    def at(self, mu: float) -> HBProblem:
        return HBProblem(self.model_at(mu), self.param, self.H, self.period,
                         max_error=self.max_error, layout=self.layout)

    def orbit(self, y, mu) -> HBSolution:
        system = build_system(self.model_at(mu), self.H, self.layout)
        ev = evaluate(system, np.asarray(y, dtype=float))
        res = float(np.max(np.abs(ev.residual))) if ev.ok else math.inf
        return finish(system, y, ev, 0, ev.ok and res <= 1e-8 * (1 + np.max(np.abs(y))),
                      "continuation point")

    def attrs(self) -> dict:
        cls = type(self.model)
        fields = {f.name: getattr(self.model, f.name) for f in dataclasses.fields(self.model)}
        return {"problem": "HBProblem", "param": self.param, "period": self.period,
                "layout": self.layout, "H": self.H,
                "max_error": math.nan if self.max_error is None else self.max_error,
                "model_class": f"{cls.__module__}:{cls.__qualname__}",
                "model_fields": json.dumps(fields)}

    @classmethod
    def from_attrs(cls, attrs: dict) -> HBProblem:
        module, _, name = str(attrs["model_class"]).partition(":")
        model_cls = getattr(importlib.import_module(module), name)
        model = model_cls(**json.loads(str(attrs["model_fields"])))
        err = float(attrs.get("max_error", math.nan))
        return cls(model, str(attrs["param"]), int(attrs["H"]), int(attrs["period"]),
                   max_error=None if math.isnan(err) else err,
                   layout=int(attrs.get("layout", attrs["period"])))

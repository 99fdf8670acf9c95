"""One harmonic-balance periodic solution (``HBSolution``), Newton's method that finds it
(``solve``) and the observables read from its Fourier series."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .. import _checks
from . import basis
from .hill import HillResult, hill
from .residual import HBEvaluation, evaluate
from .system import HBSystem, build_system

MEASURES = ("max", "min", "rms", "amplitude", "mean", "harmonic")


@dataclass
class HBSolution:
    """A periodic solution ``x(theta) = a_0 + sum_k a_k cos k theta + b_k sin k theta`` of
    ``model`` (``theta = Omega tau / period``), with its Hill stability.

    z: the real coefficients (``geardyn.hb.basis`` layout); converged / iterations / residual
    (``max |R|``) / message: Newton's outcome; estimate: the truncation estimate
    (``geardyn.hb.residual``); hill: the Hill exponents, multipliers and monodromy;
    crossings: (q, 3) switching phases (theta, surface, direction) of the solution.
    """

    model: object
    H: int
    period: int
    z: np.ndarray
    converged: bool
    iterations: int
    residual: float
    estimate: float
    hill: HillResult | None
    crossings: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    message: str = ""

    @property
    def d(self) -> int:
        return self.model.dimension

    @property
    def multipliers(self) -> np.ndarray:
        return self.hill.multipliers

    @property
    def stable(self) -> bool:
        return self.hill.stable

    @property
    def y0(self) -> np.ndarray:
        """The state at ``tau = 0`` (the Poincaré section): ``a_0 + sum_k a_k``."""
        return basis.evaluate(self.z, self.H, self.d, [0.0])[0]

    def state(self, tau) -> np.ndarray:
        """``x(tau)``, shape (len(tau), d)."""
        w = self.model.Omega / self.period
        return basis.evaluate(self.z, self.H, self.d, w * np.atleast_1d(np.asarray(tau, float)))

    def observable(self, index: int = 0, measure: str = "max", harmonic: int = 1) -> float:
        """One amplitude of state component ``index`` (see :func:`observable`)."""
        return observable(self.z, self.H, self.d, index, measure, harmonic)


def observable(z, H: int, d: int, index: int = 0, measure: str = "max",
               harmonic: int = 1) -> float:
    """An amplitude of the component ``x_index(theta)`` of the series ``z``.

    measure: ``"max"`` / ``"min"`` (the extrema over the period: a fine grid of ``16 (2 H + 1)``
    phases polished by Newton on ``x'``), ``"amplitude"`` ((max - min) / 2), ``"rms"``
    (``sqrt(a_0^2 + sum_k (a_k^2 + b_k^2) / 2)``, Parseval, exact), ``"mean"`` (``a_0``) or
    ``"harmonic"`` (``sqrt(a_k^2 + b_k^2)`` of harmonic ``k = harmonic`` of the base
    frequency, ``0 <= k <= H``).

    Raises
    ------
    ValueError
        an unknown measure, an index outside ``0..d-1``, a harmonic outside ``0..H``.
    """
    if measure not in MEASURES:
        raise ValueError(f"unknown measure {measure!r}; measures are {list(MEASURES)}")
    if isinstance(index, bool) or not isinstance(index, int | np.integer) or not 0 <= index < d:
        raise ValueError(f"observable index = {index!r} must be a state index 0..{d - 1}")
    c = np.asarray(z, dtype=float).reshape(2 * H + 1, d)[:, index]
    if measure == "mean":
        return float(c[0])
    if measure == "rms":
        return float(math.sqrt(c[0] ** 2 + 0.5 * float(np.sum(c[1:] ** 2))))
    if measure == "harmonic":
        if isinstance(harmonic, bool) or not isinstance(harmonic, int | np.integer) \
                or not 0 <= harmonic <= H:
            raise ValueError(f"harmonic = {harmonic!r} must be an integer in 0..H = 0..{H}")
        return float(abs(c[0])) if harmonic == 0 else float(np.hypot(c[2 * harmonic - 1],
                                                                     c[2 * harmonic]))
    lo, hi = extrema(c, H)
    return {"max": hi, "min": lo, "amplitude": 0.5 * (hi - lo)}[measure]


def extrema(c: np.ndarray, H: int) -> tuple[float, float]:
    """(min, max) of the scalar series ``c`` (real layout of one component) over a period: the
    extreme samples of a grid of ``8 (2 H + 1)`` phases, each polished by Newton's method on
    ``x'(theta) = 0`` (steps within one grid spacing, else the sample stands)."""
    th, phi = _grid(H)
    v = phi @ c
    k = np.arange(1, H + 1)
    out = []
    for j, pick in ((int(np.argmin(v)), min), (int(np.argmax(v)), max)):
        t = th[j]
        for _ in range(6):
            s, cc = np.sin(k * t), np.cos(k * t)
            d1 = float(k @ (c[2::2] * cc - c[1::2] * s))
            d2 = -float((k * k) @ (c[1::2] * cc + c[2::2] * s))
            if d2 == 0.0 or abs(d1 / d2) > th[1]:
                break
            t -= d1 / d2
            if abs(d1 / d2) < 1e-14:
                break
        kt = k * t
        out.append(pick(float(c[0] + c[1::2] @ np.cos(kt) + c[2::2] @ np.sin(kt)), float(v[j])))
    return out[0], out[1]


@lru_cache(maxsize=32)
def _grid(H: int):
    th = np.linspace(0.0, 2.0 * np.pi, 8 * (2 * H + 1), endpoint=False)
    return th, basis.basis_values(th, H)


def newton(system: HBSystem, z0, *, tol: float = 1e-10, max_iter: int = 50
           ) -> tuple[np.ndarray, HBEvaluation, int, bool, str]:
    """Damped Newton on ``R(z) = 0`` from ``z0`` (backtracking on ``max |R|``, at most 8 halvings
    per step).  Converged when ``max |R| <= tol (1 + max |z|)``.  Returns ``(z, evaluation,
    iterations, converged, message)``."""
    z = np.array(z0, dtype=float)
    ev = evaluate(system, z)
    if not ev.ok:
        return z, ev, 0, False, ev.message
    for it in range(max_iter + 1):
        r = float(np.max(np.abs(ev.residual)))
        if r <= tol * (1.0 + float(np.max(np.abs(z)))):
            return z, ev, it, True, "converged"
        if it == max_iter:
            break
        try:
            dz = np.linalg.solve(ev.jac, -ev.residual)
        except np.linalg.LinAlgError:
            return z, ev, it, False, "singular harmonic-balance Jacobian"
        lam = 1.0
        for _ in range(9):
            trial = evaluate(system, z + lam * dz)
            if trial.ok and float(np.max(np.abs(trial.residual))) < r * (1.0 - 1e-4 * lam):
                break
            lam *= 0.5
        else:
            if not trial.ok:
                return z, ev, it, False, trial.message
        z, ev = z + lam * dz, trial
    return z, ev, max_iter, False, (f"no convergence in {max_iter} Newton iterations "
                                    f"(residual {float(np.max(np.abs(ev.residual))):.3g})")


def solve(model, H: int = 20, guess=None, *, period: int = 1, tol: float = 1e-10,
          max_iter: int = 50) -> HBSolution:
    """The harmonic-balance periodic solution of ``model`` with ``H`` harmonics of
    ``Omega / period``, by damped Newton with the exact (event-driven) residual and Jacobian.

    Parameters
    ----------
    model : PiecewiseLinearModel (GearModel included), without impact resets.
    H : harmonics (>= 1).
    guess : None (start from the constant series at the model's static equilibrium, zero for a
        model without one), an ``HBSolution`` (embedded into H harmonics; a
        period-1 solution as a period-``period`` start) or a coefficient vector of the layout.
    period : n of a period-n orbit (harmonics of ``Omega / n``).
    tol : Newton tolerance on ``max |R| / (1 + max |z|)``.

    Returns
    -------
    HBSolution (``converged`` False with a ``message`` when Newton fails; never raises for that).

    Raises
    ------
    TypeError / ValueError
        H < 1 or not an integer, a model with resets, H above the memory limit, a guess of the
        wrong size.

    Examples
    --------
    >>> import geardyn
    >>> from geardyn.models import OneSidedStop
    >>> m = OneSidedStop(damping=0.03, stiffness=1.0, stop_stiffness=10.0, gap=1.0,
    ...                  amplitude=0.1, Omega=1.0)
    >>> sol = solve(m, H=20)
    >>> sol.converged, round(sol.observable(0, "max"), 4)
    (True, 1.0747)
    """
    system = build_system(model, H, period)
    tol = _checks.as_positive(tol, "tol")
    z0 = initial_guess(system, guess)
    z, ev, it, ok, msg = newton(system, z0, tol=tol, max_iter=_checks.as_count(max_iter,
                                                                                 "max_iter"))
    return finish(system, z, ev, it, ok, msg)


def finish(system: HBSystem, z, ev: HBEvaluation, it: int, ok: bool, msg: str) -> HBSolution:
    """The ``HBSolution`` at ``z`` (Hill stability and truncation estimate where it converged)."""
    est = evaluate(system, z, jacobian=False, estimate=True).estimate if ev.ok else math.nan
    hr = hill(ev.jac, system.H, system.d, system.w) if (ev.ok and ev.jac is not None) else None
    res = float(np.max(np.abs(ev.residual))) if ev.ok else math.inf
    return HBSolution(system.model, system.H, system.n, np.asarray(z, float).copy(), ok, it, res,
                      est, hr, ev.crossings, msg)


def initial_guess(system: HBSystem, guess) -> np.ndarray:
    """The start vector of :func:`solve` (see its ``guess``)."""
    H, d = system.H, system.d
    if guess is None:
        z = np.zeros(system.size)
        rest = getattr(system.model, "static_equilibrium", None)
        if rest is not None:
            z[:d] = rest
        return z
    if isinstance(guess, HBSolution):
        if guess.d != d:
            raise ValueError(f"the guess HBSolution has {guess.d} states, the model {d}")
        if system.n % guess.period:
            raise ValueError(f"a period-{guess.period} guess cannot start a period-{system.n} "
                             "solution (the period must be a multiple of it)")
        return basis.embed(guess.z, guess.H, H, d, system.n // guess.period)
    z = _checks.as_float_array(guess, "guess")
    if z.shape != (system.size,):
        raise ValueError(f"guess must be an HBSolution or {system.size} coefficients "
                         f"((2 H + 1) d with H = {H}, d = {d}), got shape {z.shape}")
    return z

"""The cusp (CP) and the generalised flip (GPD): normal-form coefficients and their refinement.

At a fixed point ``x = P^n(x)`` with ``M = D P^n(x)`` and a simple multiplier ``mu`` (``+1``
fold, ``-1`` flip), ``q`` the unit right eigenvector (``M q = mu q``) and ``p`` the left one
(``p^T M = mu p^T``) scaled to ``p . q = 1``, the map restricted to its centre manifold is
(Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd ed., sections 4.4-4.5, 8.7)::

    fold:  xi -> xi + a xi^2 + ...,    a = 1/2 p . B(q, q)
    flip:  xi -> -xi + c xi^3 + ...,   c = 1/6 p . C(q, q, q) - 1/2 p . B(q, (M - I)^-1 B(q, q))

``B`` and ``C`` the second and third derivatives of ``P^n``.  A cusp is a fold with ``a = 0``,
a generalised flip a flip with ``c = 0``.  Both derivatives are taken from the exact
monodromy along a direction ``v``: ``B(q, v) = d/ds M(x + s v) q`` and ``C(q, q, q) =
d^2/ds^2 M(x + s q) q`` at ``s = 0``, by five-point central differences (errors ``O(h^4)``)
with the step ``NF_STEP (1 + |x|)``.  The sign of ``a`` follows the orientation of ``q``
(``q_ref``); ``c`` does not depend on it.

``refine_normal_form`` solves the square system ``[P^n(y) - y, det(M -+ I), a or c] = 0`` in
``u = (y, p1, p2)`` by Newton (exact ``M - I`` block, forward differences elsewhere).
"""

from __future__ import annotations

import math

import numpy as np

from ...floquet import flip_test, fold_test
from .system import CurveFailure, CurvePoint, ExtendedSystem, solve_square

#: relative step of the central differences of the monodromy
NF_STEP = 2e-3

#: the defining multiplier of each kind
_MU = {"CP": 1.0, "GPD": -1.0}


def _eigenvectors(m: np.ndarray, mu: float, q_ref=None) -> tuple[np.ndarray, np.ndarray]:
    """``(q, p)``: the singular vectors of ``M - mu I`` of its smallest singular value (the
    eigenvectors at an exact fold / flip), ``|q| = 1`` oriented along ``q_ref``,
    ``p . q = 1``."""
    u, _, vt = np.linalg.svd(m - mu * np.eye(m.shape[0]))
    q, p = vt[-1], u[:, -1]
    if q_ref is not None and float(q @ q_ref) < 0:
        q = -q
    pq = float(p @ q)
    if pq == 0.0:
        raise CurveFailure("the critical multiplier is not simple (p . q = 0)")
    return q, p / pq


def _along(monodromy, x: np.ndarray, m0: np.ndarray, v: np.ndarray, h: float, second: bool):
    """``d/ds M(x + s v)`` and, with ``second``, ``d^2/ds^2 M(x + s v)`` at ``s = 0``."""
    m1, m_1 = monodromy(x + h * v), monodromy(x - h * v)
    m2, m_2 = monodromy(x + 2 * h * v), monodromy(x - 2 * h * v)
    d1 = (8.0 * (m1 - m_1) - (m2 - m_2)) / (12.0 * h)
    d2 = (-m2 + 16.0 * m1 - 30.0 * m0 + 16.0 * m_1 - m_2) / (12.0 * h * h) if second else None
    return d1, d2


def normal_form_coefficient(monodromy, x, m0, kind: str, q_ref=None) -> tuple[float, np.ndarray]:
    """``(a, q)`` for ``kind`` "CP" (the fold's quadratic coefficient) or ``(c, q)`` for "GPD"
    (the flip's cubic coefficient) at the fixed point ``x`` with monodromy ``m0``;
    ``monodromy(x)`` evaluates ``D P^n`` at the same parameters."""
    x = np.asarray(x, dtype=float)
    h = NF_STEP * (1.0 + float(np.max(np.abs(x))))
    q, p = _eigenvectors(m0, _MU[kind], q_ref)
    d1, d2 = _along(monodromy, x, m0, q, h, kind == "GPD")
    bqq = d1 @ q
    if kind == "CP":
        return 0.5 * float(p @ bqq), q
    try:
        v = np.linalg.solve(m0 - np.eye(len(x)), bqq)
    except np.linalg.LinAlgError as exc:
        raise CurveFailure("M - I is singular (a fold meets the flip)") from exc
    nv = float(np.linalg.norm(v))
    bqv = np.zeros_like(x)
    if nv > 0:
        bqv = nv * (_along(monodromy, x, m0, v / nv, h, False)[0] @ q)
    return float(p @ (d2 @ q)) / 6.0 - 0.5 * float(p @ bqv), q


def _monodromy(tp, v1, v2):
    """``y -> D P^n(y)`` of the two-parameter map at ``(p1, p2) = (v1, v2)``."""
    v1, v2 = float(v1), float(v2)

    def monodromy(y):
        ev = tp.evaluate(y, v1, v2)
        if not ev.ok:
            raise CurveFailure(ev.message)
        return ev.jac

    return monodromy


def coefficient_at(sys_: ExtendedSystem, pt: CurvePoint, kind: str, q_ref=None):
    """``normal_form_coefficient`` at a corrected curve point (NaN where the map fails)."""
    d = sys_.d
    try:
        return normal_form_coefficient(_monodromy(sys_.tp, pt.u[d], pt.u[d + 1]), pt.y,
                                       pt.ev.jac, kind, q_ref)
    except CurveFailure:
        return math.nan, None


def refine_normal_form(sys_: ExtendedSystem, pt: CurvePoint, kind2: str, *, max_iter: int = 12,
                       radius: float = 1e-4) -> tuple[CurvePoint, str, float]:
    """Newton on ``[P^n(y) - y, det(M -+ I), a or c] = 0`` from the located point ``pt``.

    Converged when ``|du|_inf <= 1e-12 (1 + |u|_inf)``, or when the update stops shrinking
    below ``1e-10 (1 + |u|)`` (the noise of the differenced coefficient).  Returns ``(point,
    note, coefficient)``: the unrefined ``pt`` and the reason (``"not refined: ..."``) when
    Newton fails, leaves ``radius`` or does not converge (``solve_square``).
    """
    tp, d = sys_.tp, sys_.d
    test = fold_test if kind2 == "CP" else flip_test
    q_ref = None

    def resid(u):
        nonlocal q_ref
        ev = tp.evaluate(u[:d], float(u[d]), float(u[d + 1]))
        if not ev.ok:
            raise CurveFailure(ev.message)
        coef, q = normal_form_coefficient(_monodromy(tp, u[d], u[d + 1]), u[:d], ev.jac, kind2,
                                          q_ref)
        if q_ref is None:
            q_ref = q
        return np.concatenate((ev.y_end - u[:d], [test(ev.jac), coef])), ev

    def converged(step, scale, it, last):
        return step <= 1e-12 * scale or (it >= 2 and step <= 1e-10 * scale and
                                         step >= 0.5 * last)

    out, why = solve_square(sys_, resid, pt, kind2, converged, max_iter=max_iter,
                            radius=radius)
    if why:
        return pt, why, math.nan
    return out, "", float(resid(out.u)[0][-1])

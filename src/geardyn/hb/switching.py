"""Switching from a period-n harmonic-balance branch onto the period-2n branch at a period
doubling.

At a PD point ``(z*, mu*)`` of an HB branch of ``H`` harmonics of ``w = Omega / n`` the period-2n
branch crosses it.  In the series of ``w / 2`` (``2 H`` harmonics: the same resolution of the
harmonics of ``w``) the period-n solution is ``z2* = embed(z*)`` (its harmonics ``2 k``), and the
harmonic-balance Jacobian there splits into the even harmonics (the period-n problem) and the odd
ones (harmonics of ``w / 2``: a period-2n perturbation), which do not couple (the field along a
period-n orbit has only harmonics of ``w``).  The Hill multiplier ``-1`` of the period-n orbit is
the exponent ``i w / 2`` of its family, i.e. a null vector ``v`` of the odd block: the tangent of
the period-2n branch.  The switch itself is the continuation machinery's
(``geardyn.continuation.switching.switch_at_pd``), run on the period-n problem *in the layout of
w / 2* (``HBProblem(..., layout=2 n)``: the odd harmonics projected out, so that "converged back
to the period-n orbit" and "merged into the period-n branch" are tested as for shooting).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..continuation.branch import SpecialPoint
from ..continuation.options import ContinuationOptions
from ..continuation.switching import switch_at_pd as _switch
from . import basis
from .frc import DEFAULT_OPTIONS, report_validity
from .problem import HBProblem, period_mask
from .residual import evaluate


def pd_direction(view: HBProblem, z2: np.ndarray, mu: float) -> tuple[np.ndarray, float]:
    """The unit null vector of the odd-harmonic block of the period-2n HB Jacobian at the
    embedded PD orbit ``z2`` (module docstring) and its singular value relative to the block's
    largest (small at a PD point)."""
    full = view.with_period(view.layout)
    ev = evaluate(full.system_at(mu), z2)
    if not ev.ok:
        raise ValueError(f"cannot evaluate the period-{view.layout} series at the PD point: "
                         f"{ev.message}")
    odd = period_mask(view.H, view.model.dimension, 2) == 0.0
    block = ev.jac[np.ix_(odd, odd)]
    _, sing, vt = np.linalg.svd(block)
    v = np.zeros(view.dim)
    v[odd] = vt[-1]
    return v, float(sing[-1] / sing[0])


def switch_at_pd(branch, sp: SpecialPoint, stop=None, *, H: int | None = None, bounds=None,
                 options=None, **overrides):
    """The period-2n harmonic-balance branch born at the PD point ``sp`` of the HB ``branch``.

    Parameters
    ----------
    branch : geardyn.continuation.Branch
        A harmonic-balance branch (``geardyn.hb.frc``) of period n.
    sp : SpecialPoint
        One of its located PD points (``branch.special("PD")``).
    stop : float, optional
        The final parameter value of the new branch (default: the bounds of ``branch``).
    H : int, optional
        Harmonics of ``Omega / 2n`` of the new branch (default ``2 H`` of ``branch``: the same
        harmonics of ``Omega / n``).
    bounds, options, overrides
        As for ``geardyn.continuation.switching.switch_at_pd`` (default options those of
        ``geardyn.hb.frc``).

    Returns
    -------
    geardyn.continuation.Branch
        The period-2n HB branch (its first point the PD orbit), with Hill stability and its own
        special points; ``end_reason`` says why it ended (also "left harmonic-balance
        validity: ..." or a merge back into the period-n branch).

    Raises
    ------
    TypeError
        ``branch`` is not a harmonic-balance branch or ``sp`` not a ``SpecialPoint``.
    ValueError
        ``sp`` is not a located PD point of a period-n series, or the switch fails (the
        reason named).

    Examples
    --------
    >>> import geardyn
    >>> from geardyn import hb
    >>> br = hb.frc(geardyn.GearModel.seed_study(Omega=1.0), 1.3, H=10)  # doctest: +SKIP
    >>> br2 = hb.switch_at_pd(br, br.special("PD")[0], 1.3)               # doctest: +SKIP
    >>> br2.problem.period                                                # doctest: +SKIP
    2
    """
    problem = branch.problem
    if not isinstance(problem, HBProblem):
        raise TypeError(f"switch_at_pd takes a harmonic-balance branch (HBProblem), got "
                        f"{type(problem).__name__}")
    if not isinstance(sp, SpecialPoint):
        raise TypeError(f"sp must be a SpecialPoint, got {type(sp).__name__}")
    if sp.kind != "PD":
        raise ValueError(f"branch switching needs a PD special point, got kind {sp.kind!r}")
    if problem.layout != problem.period:
        raise ValueError(f"the branch is a period-{problem.period} view of a series of Omega / "
                         f"{problem.layout}; switch on a branch of its own layout")
    n, d = problem.period, problem.model.dimension
    H2 = 2 * problem.H if H is None else H
    view = HBProblem(problem.model, problem.param, H2, n, max_error=problem.max_error,
                     layout=2 * n)
    z2 = basis.embed(sp.y0, problem.H, H2, d, 2)
    v, _ = pd_direction(view, z2, sp.value)
    start = dataclasses.replace(sp, y0=z2, eigenvector=v)
    if options is None:
        options = ContinuationOptions(**DEFAULT_OPTIONS)
    br = _switch(view, start, stop, bounds=bounds if bounds is not None else branch.bounds,
                 options=options, **overrides)
    return report_validity(br)

"""The step control of the pseudo-arclength continuation, shared by branches and curves.

A step ``h`` (an arclength) is predicted along the unit tangent, ``u_pred = u + h t``, and
corrected.  Its size follows three rules, each stated on a ``ContinuationOptions``:

* near a grazing the map is only C^1: while the smallest grazing distance ``d`` of the current
  point is below ``grazing_zone`` the step is capped at
  ``max(grazing_step, grazing_ratio * d / rate)``, ``rate`` the distance's change per unit
  arclength (1 for a branch: the cap is then ``grazing_ratio * d``);
* after an accepted step it grows by ``grow`` when the corrector was easy (``<=
  easy_iterations`` Newton steps) and shrinks by ``shrink`` when it was hard (``>=
  max_corrector_iter - 2``), within ``[min_step, max_step]``;
* a rejected step is halved; a rejection at ``min_step`` ends the march.
"""

from __future__ import annotations

import numpy as np


def predictor(u: np.ndarray, tangent: np.ndarray, h: float) -> np.ndarray:
    """The tangent predictor ``u + h t``."""
    return u + h * tangent


def step_cap(opts, dmin: float, rate: float = 1.0) -> float:
    """The largest step from a point whose smallest grazing distance is ``dmin``."""
    cap = opts.max_step
    if dmin < opts.grazing_zone:
        cap = min(cap, max(opts.grazing_step, opts.grazing_ratio * dmin / rate))
    return cap


def after_accept(opts, h: float, iterations: int) -> float:
    """The next step after an accepted one whose corrector took ``iterations`` Newton steps."""
    if iterations <= opts.easy_iterations:
        return min(h * opts.grow, opts.max_step)
    if iterations >= opts.max_corrector_iter - 2:
        return max(h * opts.shrink, opts.min_step)
    return h


def after_reject(opts, h: float) -> float | None:
    """The step to retry after a rejected one, or None when ``h`` was already ``min_step``."""
    if h <= opts.min_step * (1.0 + 1e-12):
        return None
    return max(0.5 * h, opts.min_step)

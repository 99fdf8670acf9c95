"""Options of the pseudo-arclength continuation (a frozen, validated dataclass)."""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass


def _positive(name, v):
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise TypeError(f"ContinuationOptions.{name} must be a real number, got {v!r}")
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"ContinuationOptions.{name} must be finite and > 0, got {v!r}")


def _count(name, v, minimum=1):
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise TypeError(f"ContinuationOptions.{name} must be an integer, got {v!r}")
    if v < minimum:
        raise ValueError(f"ContinuationOptions.{name} must be >= {minimum}, got {v!r}")


@dataclass(frozen=True)
class ContinuationOptions:
    """How a branch is followed.  Steps are arclengths in the space ``(y, mu / param_scale)``.

    Step control
        step : first step; min_step / max_step : bounds.  The step grows by ``grow`` after an easy
        corrector (<= ``easy_iterations`` Newton steps), shrinks by ``shrink`` after a hard one and
        is halved on every rejection; below ``min_step`` the branch ends with a recorded reason.
        max_angle : largest angle (rad) between successive tangents of an accepted step.
    Corrector
        tol : Newton converges when ``|P^n(y) - y|_inf <= tol (1 + |y|_inf)`` and the update is
        below ``tol`` as well; max_corrector_iter bounds it.  fd_rel : relative step of the
        central difference ``dG/dmu``.
    Grazing
        The map is only C^1 at grazing: when the smallest grazing distance ``d`` of the current
        point is below ``grazing_zone`` the step is capped at ``max(grazing_step,
        grazing_ratio * d)``.  A step that changes the impact signature (p, q) by more than one
        impact, or crosses more than one grazing, is rejected.
    Location
        locate_tol : special points are located by bracketing and Brent's method (bisection
        safeguard) along the branch to this arclength; locate_max_iter bounds it.
        coincidence_tol : a fold and a grazing closer than this in the parameter are one GR-SN
        event; grsn_distance : a fold whose orbit has a grazing distance below this is a GR-SN
        even without a located sign change of that distance.
    Limits
        max_points : points per branch; param_scale : scale of the parameter in the arclength.
    detect : the kinds of special points to detect and locate.
    """

    step: float = 0.01
    min_step: float = 1e-7
    max_step: float = 0.05
    grow: float = 1.6
    shrink: float = 0.6
    easy_iterations: int = 3
    max_angle: float = 0.25
    tol: float = 1e-11
    max_corrector_iter: int = 10
    fd_rel: float = 1e-6
    grazing_zone: float = 0.05
    grazing_step: float = 2e-3
    grazing_ratio: float = 1.5
    locate_tol: float = 1e-12
    locate_max_iter: int = 100
    coincidence_tol: float = 1e-4
    grsn_distance: float = 1e-6
    max_points: int = 20000
    param_scale: float = 1.0
    detect: tuple = ("SN", "PD", "NS", "GR")

    def __post_init__(self):
        for name in ("step", "min_step", "max_step", "grow", "shrink", "max_angle", "tol",
                     "fd_rel", "grazing_zone", "grazing_step", "grazing_ratio", "locate_tol",
                     "coincidence_tol", "grsn_distance", "param_scale"):
            _positive(name, getattr(self, name))
        for name in ("easy_iterations", "max_corrector_iter", "locate_max_iter", "max_points"):
            _count(name, getattr(self, name))
        if self.min_step > self.max_step:
            raise ValueError(f"ContinuationOptions.min_step ({self.min_step}) must be <= max_step "
                             f"({self.max_step})")
        if not self.min_step <= self.step <= self.max_step:
            raise ValueError(f"ContinuationOptions.step ({self.step}) must lie in "
                             f"[min_step, max_step] = [{self.min_step}, {self.max_step}]")
        if self.grow <= 1.0:
            raise ValueError(f"ContinuationOptions.grow must be > 1, got {self.grow}")
        if self.shrink >= 1.0:
            raise ValueError(f"ContinuationOptions.shrink must be < 1, got {self.shrink}")
        if self.max_angle >= math.pi / 2:
            raise ValueError(f"ContinuationOptions.max_angle must be < pi/2, got {self.max_angle}")
        detect = self.detect
        if isinstance(detect, str):
            detect = (detect,)
        detect = tuple(detect)
        bad = [k for k in detect if k not in ("SN", "PD", "NS", "GR")]
        if bad:
            raise ValueError(f"ContinuationOptions.detect has unknown kind(s) {bad}; "
                             f"kinds are SN, PD, NS, GR (GR-SN follows from SN and GR)")
        object.__setattr__(self, "detect", detect)

    def replace(self, **changes) -> ContinuationOptions:
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise TypeError(f"unknown ContinuationOptions field(s) {sorted(unknown)}; fields are "
                            f"{[f.name for f in dataclasses.fields(self)]}")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

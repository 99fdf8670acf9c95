"""Options of the pseudo-arclength continuation (frozen, validated dataclasses).

``ContinuationOptions`` (branches in one parameter) is the one options base; ``CurveOptions``
(codimension-1 curves in two parameters) extends it with the defining conditions' tolerances
and its own defaults.  Both are validated by the same rules and step through the same step
control (``geardyn.continuation.steps``).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass


def _positive(cls, name, v):
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise TypeError(f"{cls}.{name} must be a real number, got {v!r}")
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{cls}.{name} must be finite and > 0, got {v!r}")


def _count(cls, name, v, minimum=1):
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise TypeError(f"{cls}.{name} must be an integer, got {v!r}")
    if v < minimum:
        raise ValueError(f"{cls}.{name} must be >= {minimum}, got {v!r}")


@dataclass(frozen=True)
class ContinuationOptions:
    """How a branch is followed.  Steps are arclengths in the space ``(y, mu / param_scale)``.

    Step control
        step : first step; min_step / max_step : bounds.  The step grows by ``grow`` after an easy
        corrector (<= ``easy_iterations`` Newton steps), shrinks by ``shrink`` after a hard one and
        is halved on every rejection (``shrink = 1`` keeps it); below ``min_step`` the branch
        ends with a recorded reason.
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
        cls = type(self).__name__
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "detect":
                continue
            if isinstance(f.default, int) and not isinstance(f.default, bool):
                _count(cls, f.name, v)
            else:
                _positive(cls, f.name, v)
        if self.min_step > self.max_step:
            raise ValueError(f"{cls}.min_step ({self.min_step}) must be <= max_step "
                             f"({self.max_step})")
        if not self.min_step <= self.step <= self.max_step:
            raise ValueError(f"{cls}.step ({self.step}) must lie in "
                             f"[min_step, max_step] = [{self.min_step}, {self.max_step}]")
        if self.grow <= 1.0:
            raise ValueError(f"{cls}.grow must be > 1, got {self.grow}")
        if self.shrink > 1.0:
            raise ValueError(f"{cls}.shrink must be <= 1, got {self.shrink}")
        if self.max_angle >= math.pi / 2:
            raise ValueError(f"{cls}.max_angle must be < pi/2, got {self.max_angle}")
        detect = self.detect
        if isinstance(detect, str):
            detect = (detect,)
        detect = tuple(detect)
        bad = [k for k in detect if k not in ("SN", "PD", "NS", "GR")]
        if bad:
            raise ValueError(f"{type(self).__name__}.detect has unknown kind(s) {bad}; "
                             f"kinds are SN, PD, NS, GR (GR-SN follows from SN and GR)")
        object.__setattr__(self, "detect", detect)

    def replace(self, **changes) -> ContinuationOptions:
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise TypeError(f"unknown {type(self).__name__} field(s) {sorted(unknown)}; fields are "
                            f"{[f.name for f in dataclasses.fields(self)]}")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class CurveOptions(ContinuationOptions):
    """How a codimension-1 curve is followed (arclength in ``(y, p1, p2)``): the fields and
    rules of ``ContinuationOptions`` with the curve's defaults, and

    test_tol : the SN / PD defining condition ``det(M -+ I)`` converges to this; grazing_tol :
        the GR condition (the tracked grazing distance) to this; end_grazing : an SN / PD curve
        whose grazing distance falls below this while Newton slows down ends on the GR curve.

    ``max_corrector_iter`` bounds Newton on the extended system; ``shrink = 1``: a hard
    corrector does not shrink the step.  ``detect``, ``coincidence_tol``, ``grsn_distance`` and
    ``param_scale`` are a branch's (a curve detects every codimension-2 kind).
    """

    min_step: float = 1e-6
    max_step: float = 0.04
    grow: float = 1.5
    shrink: float = 1.0
    max_angle: float = 0.2
    max_corrector_iter: int = 12
    fd_rel: float = 1e-7
    grazing_zone: float = 0.03
    locate_tol: float = 1e-11
    max_points: int = 2000
    test_tol: float = 1e-10
    grazing_tol: float = 1e-11
    end_grazing: float = 1e-4

    @classmethod
    def from_dict(cls, d: dict) -> CurveOptions:
        """Rebuild from ``as_dict`` (also of a curve saved before the options were one base,
        whose Newton bound was called ``max_iter``)."""
        d = dict(d)
        if "max_iter" in d:
            d["max_corrector_iter"] = d.pop("max_iter")
        if "detect" in d:
            d["detect"] = tuple(d["detect"])
        return cls(**d)

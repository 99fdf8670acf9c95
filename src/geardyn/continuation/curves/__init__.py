"""Two-parameter continuation of codimension-1 curves (SN, PD, GR) with codimension-2 points.

``geardyn.continuation.curve(model, ("Omega", "b"), special_point, bounds={...})`` follows the
curve of ``special_point.kind`` through the plane of two parameters ``(p1, p2)`` in both
directions and returns a ``Curve``.

Modules, by job:

* ``system``: the two-parameter map ``P^n(y; p1, p2)`` and the extended system of a curve
  (the fixed point and one defining condition) with its Newton corrector;
* ``codim2``: detection, location and Newton refinement of the codimension-2 points on a
  curve (GR-SN, SN-PD, PD-GR, CP and GPD by their square systems);
* ``march``: the pseudo-arclength march (the step control of ``geardyn.continuation.steps``)
  in both directions, through grazing junctions, to the edges of the box;
* ``result``: ``Curve`` (save, load, restart, ``solve_at``);
* ``start``: the front end ``curve`` from a located special point of a branch;
* ``sets``: ``bifurcation_set`` (each codimension-2 point once, ``merge_codim2``) and
  ``plane_boundaries`` (curves against a brute-force parameter plane).
"""

from __future__ import annotations

from ..options import CurveOptions
from .codim2 import CODIM2_KINDS, REFINED_KINDS, CurveSpecialPoint, refine_codim2
from .march import stop_reason, trace
from .merge import Codim2Point, merge_codim2
from .result import LABEL_GRAZING_RTOL, Curve, follow_curve, grazing_label_ev, load_curve
from .sets import BifurcationSet, bifurcation_set, curve_key, plane_boundaries
from .start import curve, curve_from_special_point
from .system import CURVE_KINDS, CurveFailure, CurvePoint, ExtendedSystem, TwoParameterMap

__all__ = [
    "CODIM2_KINDS",
    "CURVE_KINDS",
    "LABEL_GRAZING_RTOL",
    "REFINED_KINDS",
    "BifurcationSet",
    "Codim2Point",
    "Curve",
    "CurveFailure",
    "CurveOptions",
    "CurvePoint",
    "CurveSpecialPoint",
    "ExtendedSystem",
    "TwoParameterMap",
    "bifurcation_set",
    "curve",
    "curve_from_special_point",
    "curve_key",
    "follow_curve",
    "grazing_label_ev",
    "load_curve",
    "merge_codim2",
    "plane_boundaries",
    "refine_codim2",
    "stop_reason",
    "trace",
]

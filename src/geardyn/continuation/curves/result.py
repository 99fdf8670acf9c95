"""The result of a two-parameter continuation: ``Curve`` (its points, codimension-2 points and
end reasons; save, load, restart, solve at a parameter value)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from ...floquet import is_stable, multipliers
from ...kernels import layout as L
from ...storage import save_dataset
from ..options import CurveOptions
from ..problem import MapEvaluation, MapProblem
from ..stored import open_result, problem_attrs
from .codim2 import CODIM2_KINDS, CurveSpecialPoint, nearest_grazing
from .march import trace
from .system import CurveFailure, CurvePoint, ExtendedSystem, TwoParameterMap


class Curve:
    """A codimension-1 curve in the plane of two parameters (``kind`` SN, PD or GR).

    Point arrays (length ``len(curve)``): ``values`` (dict ``{p1: array, p2: array}``), ``y0``
    (N, d), ``multipliers`` (N, d), ``stable``, ``label``, ``test`` (the defining condition,
    ``det(M -+ I)`` or the tracked grazing distance), ``fold``, ``flip``, ``grazing`` (the
    grazing distance of smallest modulus), ``tracked_phase`` (GR: the phase of the tracked
    turning point, else nan), ``tangent`` (N, d + 2), ``arclength``,
    ``iterations``, ``residual``.  ``start_index`` is the index of the start point;
    ``special_points`` the codimension-2 points in curve order; ``end_reasons`` why each end
    stopped (backward end first).
    """

    _ARRAYS = ("y0", "multipliers", "stable", "label", "test", "fold", "flip", "grazing",
               "tracked_phase", "tangent", "arclength", "iterations", "residual")

    def __init__(self, problem: MapProblem, p2: str, kind: str, arrays: dict, special_points,
                 end_reasons, *, start_index: int = 0, boundary: int | None = None,
                 phase: float = math.nan, bounds: dict | None = None,
                 options: dict | None = None, stats: dict | None = None):
        self.problem = problem
        self.params = (problem.param, p2)
        self.kind = kind
        self.values = {problem.param: np.asarray(arrays["p1"], dtype=float),
                       p2: np.asarray(arrays["p2"], dtype=float)}
        for k in self._ARRAYS:
            setattr(self, k, arrays[k])
        self.special_points = list(special_points)
        self.end_reasons = tuple(end_reasons)
        self.start_index = int(start_index)
        self.boundary = boundary
        self.phase = phase
        self.bounds = dict(bounds or {})
        self.options = dict(options or {})
        self.stats = dict(stats or {})

    @property
    def n(self) -> int:
        return int(self.problem.period)

    def __len__(self):
        return len(self.y0)

    def __repr__(self):
        p1, p2 = self.params
        return (f"Curve(kind={self.kind!r}, params={self.params}, period={self.n}, points="
                f"{len(self)}, {p1}=[{self.values[p1].min():.6g}, {self.values[p1].max():.6g}],"
                f" {p2}=[{self.values[p2].min():.6g}, {self.values[p2].max():.6g}], special="
                f"{[sp.name for sp in self.special_points]})")

    def special(self, kind: str | None = None) -> list[CurveSpecialPoint]:
        if kind is not None and kind not in CODIM2_KINDS:
            raise ValueError(f"unknown codimension-2 kind {kind!r}; kinds are "
                             f"{list(CODIM2_KINDS)}")
        return [s for s in self.special_points if kind is None or s.kind == kind]

    def point(self, index: int) -> dict:
        """The point ``index``: ``values``, ``y0`` and ``tangent`` (a restart point)."""
        if isinstance(index, bool) or not isinstance(index, int | np.integer):
            raise TypeError(f"point index must be an integer, got {index!r}")
        if not -len(self) <= index < len(self):
            raise ValueError(f"point index {index} out of range for a curve of {len(self)} "
                             f"points")
        i = int(index) % len(self)
        return {"values": {k: float(v[i]) for k, v in self.values.items()},
                "y0": self.y0[i].copy(), "tangent": self.tangent[i].copy(), "index": i}

    def solve_at(self, name: str, value: float) -> list[dict]:
        """The curve's points with parameter ``name`` exactly at ``value``: every crossing of
        the stored curve, corrected by Newton on the extended system with ``name`` fixed.
        Each is a dict of ``values`` (both parameters), ``y0`` and ``multipliers``."""
        if name not in self.params:
            raise ValueError(f"{name!r} is not a parameter of this curve {list(self.params)}")
        value = float(value)
        k = self.params.index(name)
        tp = TwoParameterMap(self.problem, self.params[1])
        opts = CurveOptions.from_dict(self.options)
        sys_ = ExtendedSystem(tp, self.kind, opts, boundary=self.boundary, phase=self.phase)
        d = self.problem.dim
        v = self.values[name] - value
        out = []
        for i in range(len(self) - 1):
            if v[i] == 0.0 or (v[i] < 0.0) != (v[i + 1] < 0.0):
                w = 0.0 if v[i] == v[i + 1] else v[i] / (v[i] - v[i + 1])
                ui = np.concatenate((self.y0[i], [self.values[self.params[0]][i],
                                                  self.values[self.params[1]][i]]))
                uj = np.concatenate((self.y0[i + 1], [self.values[self.params[0]][i + 1],
                                                      self.values[self.params[1]][i + 1]]))
                u = (1 - w) * ui + w * uj
                if self.kind == "GR":
                    sys_.phase = float(self.tracked_phase[i])
                try:
                    pt = sys_.solve(u, fix=(d + k, value))
                except CurveFailure:
                    continue
                out.append({"values": {self.params[0]: float(pt.u[d]),
                                       self.params[1]: float(pt.u[d + 1])},
                            "y0": pt.y.copy(), "multipliers": multipliers(pt.ev.jac),
                            "test": float(pt.test)})
        return out

    def restart(self, index: int, *, bounds=None, options=None) -> Curve:
        """Follow the curve again from point ``index`` (both directions)."""
        pt = self.point(index)
        opts = CurveOptions.from_dict(self.options) if options is None else options
        tp = TwoParameterMap(self.problem, self.params[1])
        u0 = np.concatenate((pt["y0"], [pt["values"][self.params[0]],
                                        pt["values"][self.params[1]]]))
        b = self.bounds if bounds is None else check_bounds(bounds, self.params, tp)
        return follow_curve(tp, self.kind, u0, b, opts, boundary=self.boundary,
                            phase=self.phase)

    def plot(self, ax=None, **kwargs):
        from ...plots.curves import plot_curves

        return plot_curves([self], ax=ax, **kwargs)

    def summary(self) -> str:
        lines = [repr(self), f"  ends: {self.end_reasons[0]} | {self.end_reasons[1]}"]
        lines += ["  " + sp.summary() for sp in self.special_points]
        return "\n".join(lines)

    # -- storage --------------------------------------------------------------------------------
    def to_dataset(self):
        import xarray as xr

        p1, p2 = self.params
        sp = self.special_points
        d = self.problem.dim
        n = len(sp)

        def col(fn, dtype=float):
            return np.array([fn(s) for s in sp], dtype=dtype) if n else np.array([], dtype)

        sp_mult = (np.array([s.multipliers for s in sp], dtype=complex) if n
                   else np.empty((0, d), complex))
        data = {
            "p1": ("point", self.values[p1]), "p2": ("point", self.values[p2]),
            "y0": (("point", "state"), self.y0),
            "multipliers_re": (("point", "mult"), self.multipliers.real),
            "multipliers_im": (("point", "mult"), self.multipliers.imag),
            "stable": ("point", self.stable.astype(bool)),
            "label": ("point", np.array(self.label, dtype=object)),
            "tangent": (("point", "tcomp"), self.tangent),
            "sp_kind": ("special", col(lambda s: s.kind, object)),
            "sp_name": ("special", col(lambda s: s.name, object)),
            "sp_p1": ("special", col(lambda s: s.values[p1])),
            "sp_p2": ("special", col(lambda s: s.values[p2])),
            "sp_y0": (("special", "state"), np.array([s.y0 for s in sp]) if n
                      else np.empty((0, d))),
            "sp_multipliers_re": (("special", "mult"), sp_mult.real),
            "sp_multipliers_im": (("special", "mult"), sp_mult.imag),
            "sp_index": ("special", col(lambda s: s.index, np.int64)),
            "sp_tests": ("special", col(lambda s: json.dumps(s.tests), object)),
            "sp_boundary": ("special", col(lambda s: s.boundary)),
            "sp_located": ("special", col(lambda s: s.located, bool)),
            "sp_note": ("special", col(lambda s: s.note, object)),
        }
        for k in ("test", "fold", "flip", "grazing", "tracked_phase", "arclength",
                  "iterations", "residual"):
            data[k] = ("point", getattr(self, k))
        attrs = problem_attrs(self.problem)
        attrs.update({"p2": p2, "kind": self.kind, "end_reasons": json.dumps(self.end_reasons),
                      "start_index": self.start_index,
                      "boundary": -1 if self.boundary is None else int(self.boundary),
                      "phase": float(self.phase), "bounds": json.dumps(self.bounds),
                      "options": json.dumps(self.options), "stats": json.dumps(self.stats),
                      "format": "geardyn.Curve/1"})
        return xr.Dataset(data, attrs=attrs)

    def save(self, path) -> str:
        """Write the curve to a ``.zarr`` directory or a ``.nc`` file."""
        return save_dataset(self.to_dataset(), path, "curve")

    @classmethod
    def load(cls, path) -> Curve:
        ds, attrs, problem, v = open_result(path, "curve", "geardyn.Curve/1")
        p1, p2 = problem.param, str(attrs["p2"])
        arrays = {k: v[k] for k in cls._ARRAYS if k in v}
        arrays.update(p1=v["p1"], p2=v["p2"],
                      multipliers=v["multipliers_re"] + 1j * v["multipliers_im"],
                      label=np.array([str(s) for s in v["label"]], dtype=object),
                      stable=v["stable"].astype(bool))
        sps = [CurveSpecialPoint(
            kind=str(v["sp_kind"][i]), values={p1: float(v["sp_p1"][i]),
                                               p2: float(v["sp_p2"][i])},
            y0=v["sp_y0"][i], period=problem.period,
            multipliers=v["sp_multipliers_re"][i] + 1j * v["sp_multipliers_im"][i],
            index=int(v["sp_index"][i]), tests=json.loads(str(v["sp_tests"][i])),
            boundary=float(v["sp_boundary"][i]), located=bool(v["sp_located"][i]),
            note=str(v["sp_note"][i]), name=str(v["sp_name"][i]))
            for i in range(ds.sizes.get("special", 0))]
        bnd = int(attrs["boundary"])
        return cls(problem, p2, str(attrs["kind"]), arrays, sps,
                   tuple(json.loads(attrs["end_reasons"])),
                   start_index=int(attrs["start_index"]), boundary=None if bnd < 0 else bnd,
                   phase=float(attrs["phase"]),
                   bounds={k: tuple(x) for k, x in json.loads(attrs["bounds"]).items()},
                   options=json.loads(attrs["options"]), stats=json.loads(attrs["stats"]))


def load_curve(path) -> Curve:
    """Read a curve saved by ``Curve.save``."""
    return Curve.load(path)



def check_bounds(bounds, params, tp: TwoParameterMap) -> dict:
    if bounds is None:
        raise ValueError(f"bounds are required for a curve: a dict {{{params[0]!r}: (lo, hi), "
                         f"{params[1]!r}: (lo, hi)}}")
    if not isinstance(bounds, dict):
        raise TypeError(f"bounds must be a dict of both parameters' (lo, hi), got {bounds!r}")
    if set(bounds) != set(params):
        raise ValueError(f"bounds must name exactly the parameters {list(params)}, got "
                         f"{sorted(bounds)}")
    out = {}
    for k in params:
        try:
            lo, hi = (float(x) for x in bounds[k])
        except (TypeError, ValueError) as exc:
            raise ValueError(f"bounds[{k!r}] must be two numbers (lo, hi), got "
                             f"{bounds[k]!r}") from exc
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"bounds[{k!r}] = {bounds[k]!r} must be finite with lo < hi")
        out[k] = (lo, hi)
    return out



#: relative tolerance of the tracked grazing contact in the labels of a GR curve
#: (``grazing_label_ev``): far above the corrector's ``grazing_tol``
LABEL_GRAZING_RTOL = 1e-9

#: phase window around the tracked turning point in which a crossing pair belongs to it (a
#: dip of depth g is crossed at sqrt(2 g / |y1''|) from the turning point, below 1e-4 here)
_GRAZING_WINDOW = 1e-4


def grazing_label_ev(ev: MapEvaluation, g: float, phase: float, boundary: int | None,
                     bval: float) -> MapEvaluation:
    """The evaluation whose impact counts label a point of a GR curve: the tracked grazing
    contact counted as a grazing, not an impact.

    On the curve the tracked turning point lies on its surface ``y1 = bval`` to the
    corrector's tolerance, on either side of it; when it lies beyond the surface (a dip of
    depth ``|g|`` above the map's own tangency tolerance) the map counts the entry of that
    dip, and the label would flip with the sign of ``g``.  Entries (``EV_ENTER_CONTACT`` for
    surface 0, ``EV_ENTER_BACK`` for surface 1) within ``_GRAZING_WINDOW`` in phase of the
    tracked turning point are taken off ``p`` or ``q`` when
    ``|g| <= LABEL_GRAZING_RTOL * (1 + |bval|)``.  Returns ``ev`` itself otherwise.
    """
    if boundary is None or not math.isfinite(g) or not ev.crossings.size or \
            abs(g) > LABEL_GRAZING_RTOL * (1.0 + abs(bval)):
        return ev
    kind = L.EV_ENTER_CONTACT if boundary == 0 else L.EV_ENTER_BACK
    near = np.abs((ev.crossings[:, 0] - phase + 0.5) % 1.0 - 0.5) <= _GRAZING_WINDOW
    n = int(np.sum(near & (ev.crossings[:, 1] == kind)))
    if not n:
        return ev
    counts = list(ev.counts)
    counts[boundary] -= n
    return dataclasses.replace(ev, counts=tuple(counts))


def _arrays(tp: TwoParameterMap, pts: list[CurvePoint], kind: str = "",
            boundary: int | None = None) -> dict:
    d = tp.dim
    u = np.array([p.u for p in pts])
    mults = np.array([multipliers(p.ev.jac) for p in pts], dtype=complex)
    labels = []
    stable = []
    for p, m in zip(pts, mults, strict=True):
        st = bool(is_stable(m))
        stable.append(st)
        pr = tp.problem(p.u[d + 1])
        ev = p.ev
        if kind == "GR" and boundary is not None and hasattr(pr, "boundaries_at"):
            ev = grazing_label_ev(ev, float(p.test), float(p.phase), boundary,
                                  float(pr.boundaries_at(p.u[d])[boundary]))
        labels.append(pr.label(ev, st))
    du = np.diff(u, axis=0)
    return {
        "p1": u[:, d], "p2": u[:, d + 1], "y0": u[:, :d], "multipliers": mults,
        "stable": np.array(stable, dtype=bool), "label": np.array(labels, dtype=object),
        "test": np.array([p.test for p in pts]), "fold": np.array([p.fold for p in pts]),
        "flip": np.array([p.flip for p in pts]),
        "grazing": np.array([nearest_grazing(p.graze) for p in pts]),
        "tracked_phase": np.array([p.phase for p in pts]),
        "tangent": np.array([p.tangent for p in pts]),
        "arclength": np.concatenate(([0.0], np.cumsum(np.linalg.norm(du, axis=1)))),
        "iterations": np.array([p.iterations for p in pts], dtype=np.int64),
        "residual": np.array([p.residual for p in pts]),
    }



def follow_curve(tp: TwoParameterMap, kind: str, u0, bounds: dict, opts: CurveOptions, *,
                 boundary=None, phase=math.nan) -> Curve:
    """Correct ``u0`` onto the curve of ``kind`` and follow it in both directions within
    ``bounds`` (``trace``); the ``Curve`` of its points."""
    tr = trace(tp, kind, u0, bounds, opts, boundary=boundary, phase=phase)
    return Curve(tp.base, tp.p2, kind, _arrays(tp, tr.points, kind, boundary),
                 tr.special_points, tr.end_reasons, start_index=tr.start_index,
                 boundary=boundary, phase=tr.phase, bounds=bounds, options=opts.as_dict(),
                 stats=tr.stats)

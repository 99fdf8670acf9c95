"""A computed branch as data: its points, special points and end reason; save, load, restart.

``Branch`` holds arrays over its points (parameter, y0, multipliers, stability, label, period,
signed grazing distances, max/min/Poincaré y1, test functions, tangents) and the list of
``SpecialPoint`` s found on it.  It saves to and loads from zarr (``*.zarr``) or netCDF
(``*.nc``, h5netcdf engine) through ``xarray`` and plots (``geardyn.plots.branch``);
``geardyn.continuation.restart`` continues again from any of its points.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from ..storage import save_dataset
from .options import ContinuationOptions
from .points import Corrector, CorrectorFailure
from .problem import MapProblem
from .stored import open_result, problem_attrs, read_result
from .table import format_table, special_point_rows

KINDS = ("SN", "PD", "NS", "GR", "GR-SN", "SLC", "SLG", "SL")


@dataclass
class SpecialPoint:
    """A located bifurcation on a branch.

    kind : "SN", "PD", "NS", "GR", "GR-SN", "SLC" (crossing-sliding), "SLG" (grazing-sliding,
    ``continuation.sliding``) or "SL" (the sliding phases changed otherwise, not located);
    name : "SN1", "GR2-SN2", ...;
    value : the parameter there; y0, period, multipliers : the orbit there (``orbit`` gives the
    full ``PeriodicOrbit`` for the gear model); label_before / label_after : the orbit labels on
    either side along the branch; index : the branch point just before it; test_value : the
    test function at the located point (``det(M-I)``, ``det(M+I)``, NS product or the grazing
    distance); grazing : the signed grazing distance of smallest modulus there; boundary : the
    grazed surface (GR, GR-SN); eigenvector : of the multiplier at -1 (PD); separation : for a
    GR-SN, the parameter distance between the located fold and the located grazing (nan when
    the fold's own orbit grazes); located : whether the location converged; note : remarks.
    """

    kind: str
    value: float
    y0: np.ndarray
    period: int
    multipliers: np.ndarray
    label_before: str
    label_after: str
    index: int
    param: str
    test_value: float = math.nan
    grazing: float = math.nan
    boundary: float = math.nan
    eigenvector: np.ndarray | None = None
    tangent: np.ndarray | None = None
    separation: float = math.nan
    located: bool = True
    note: str = ""
    name: str = ""
    bounds: tuple = (-math.inf, math.inf)
    problem: MapProblem | None = field(default=None, repr=False)
    _orbit: object = field(default=None, repr=False)

    @property
    def orbit(self):
        """The orbit at the special point (``PeriodicOrbit`` for the gear model)."""
        if self._orbit is None and self.problem is not None:
            self._orbit = self.problem.with_period(self.period).orbit(self.y0, self.value)
        return self._orbit

    def summary(self) -> str:
        m = ", ".join(_fmt_complex(x) for x in self.multipliers)
        return (f"{self.name or self.kind:>10s}  {self.param} = {self.value:.10f}  "
                f"{self.label_before} -> {self.label_after}  multipliers [{m}]")


def _fmt_complex(z) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-12 * max(1.0, abs(z)):
        return f"{z.real:+.8f}"
    return f"{z.real:+.6f}{z.imag:+.6f}j"


@dataclass(frozen=True)
class BranchPoint:
    """One point of a branch, enough to restart continuation from it."""

    value: float
    y0: np.ndarray
    period: int
    tangent: np.ndarray
    param: str
    problem: MapProblem = field(repr=False)
    index: int = -1


class Branch:
    """A branch of n-periodic orbits (fixed points of ``P^n``) in one parameter.

    Point arrays (length ``len(branch)``): ``param`` (alias ``values``), ``y0`` (N, d),
    ``multipliers`` (N, d) complex, ``stable``, ``label``, ``period``, ``p``, ``q``,
    ``grazing_plus`` / ``grazing_minus`` (signed distance to the first / second switching
    surface at the turning point nearest to it), ``y1_max``, ``y1_min``, ``poincare_y1`` (N, n),
    ``turning_phase`` / ``turning_y1`` (N, K, NaN-padded: every velocity turning point),
    ``fold``, ``flip``, ``ns`` (test functions), ``tangent`` (N, d + 1), ``arclength``,
    ``iterations``, ``residual``.  ``special_points`` lists the located bifurcations in branch
    order; ``end_reason`` says why the branch ended.
    """

    _ARRAYS = ("param", "y0", "multipliers", "stable", "label", "period", "p", "q",
               "grazing_plus", "grazing_minus", "y1_max", "y1_min", "poincare_y1",
               "turning_phase", "turning_y1", "fold", "flip", "ns", "tangent", "arclength",
               "iterations", "residual")

    def __init__(self, problem: MapProblem, arrays: dict, special_points: list[SpecialPoint],
                 end_reason: str, *, options: dict | None = None, bounds=(-math.inf, math.inf),
                 direction: int = 1, stats: dict | None = None, parent: str = ""):
        self.problem = problem
        self.param_name = problem.param
        for k in self._ARRAYS:
            setattr(self, k, arrays[k])
        self.special_points = list(special_points)
        self.end_reason = end_reason
        self.options = dict(options or {})
        self.bounds = (float(bounds[0]), float(bounds[1]))
        self.direction = int(direction)
        self.stats = dict(stats or {})
        self.parent = parent
        for sp in self.special_points:
            sp.problem = problem
            sp.bounds = self.bounds

    # -- access --------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.param)

    def __repr__(self) -> str:
        return (f"Branch(param={self.param_name!r}, period={self.n}, points={len(self)}, "
                f"range=[{np.min(self.param):.6g}, {np.max(self.param):.6g}], special="
                f"{[sp.name for sp in self.special_points]}, end={self.end_reason!r})")

    @property
    def values(self) -> np.ndarray:
        return self.param

    @property
    def n(self) -> int:
        """The period multiplicity of the branch."""
        return int(self.problem.period)

    def point(self, index: int) -> BranchPoint:
        i = self._index(index)
        return BranchPoint(float(self.param[i]), self.y0[i].copy(), int(self.period[i]),
                           self.tangent[i].copy(), self.param_name, self.problem, i)

    def orbit(self, index: int):
        """The full orbit description at point ``index``."""
        i = self._index(index)
        return self.problem.orbit(self.y0[i], float(self.param[i]))

    def _index(self, index) -> int:
        if isinstance(index, bool) or not isinstance(index, int | np.integer):
            raise TypeError(f"point index must be an integer, got {index!r}")
        i = int(index)
        if not -len(self) <= i < len(self):
            raise ValueError(f"point index {i} out of range for a branch of {len(self)} points")
        return i % len(self)

    def special(self, kind: str | None = None) -> list[SpecialPoint]:
        if kind is not None and kind not in KINDS:
            raise ValueError(f"unknown special point kind {kind!r}; kinds are {list(KINDS)}")
        return [sp for sp in self.special_points if kind is None or sp.kind == kind]

    def segments(self) -> list[tuple[int, int, str]]:
        """Maximal runs of points with the same label: ``(first, last, label)``."""
        out, start = [], 0
        for i in range(1, len(self) + 1):
            if i == len(self) or self.label[i] != self.label[start]:
                out.append((start, i - 1, str(self.label[start])))
                start = i
        return out

    def amplitude(self, measure: str = "y1_max") -> np.ndarray:
        """An amplitude measure per point: y1_max, y1_min, amplitude ((max - min)/2),
        poincare (the first section point's y1)."""
        if measure == "y1_max":
            return self.y1_max
        if measure == "y1_min":
            return self.y1_min
        if measure == "amplitude":
            return 0.5 * (self.y1_max - self.y1_min)
        if measure == "poincare":
            return self.poincare_y1[:, 0]
        raise ValueError(f"unknown amplitude measure {measure!r}; use y1_max, y1_min, "
                         f"amplitude or poincare")

    # -- derived computations -------------------------------------------------------------------
    def solutions_at(self, value: float, *, tol: float = 1e-11) -> list:
        """Every orbit of the branch at parameter ``value`` (each crossing of the branch with
        ``param = value``, corrected by Newton at exactly that value)."""
        value = float(value)
        opt = ContinuationOptions(tol=tol)
        corr = Corrector(self.problem, 1.0, opt)
        out = []
        mu = self.param
        for i in range(len(self) - 1):
            lo, hi = mu[i] - value, mu[i + 1] - value
            if lo == 0.0 or (lo < 0.0) != (hi < 0.0) and hi != 0.0:
                w = 0.0 if lo == hi else lo / (lo - hi)
                y = (1 - w) * self.y0[i] + w * self.y0[i + 1]
                u = np.concatenate((y, [value]))
                try:
                    pt = corr.solve(u, fixed_mu=value)
                except CorrectorFailure:
                    continue
                out.append(self.problem.orbit(pt.y, value))
        if mu[-1] == value:
            out.append(self.problem.orbit(self.y0[-1], value))
        return out

    # -- tables and plots ----------------------------------------------------------------------
    def table(self) -> list[dict]:
        return special_point_rows([self])

    def print_table(self, fmt: str = "text") -> str:
        s = format_table(self.table(), fmt)
        print(s)
        return s

    def plot(self, ax=None, **kwargs):
        from ..plots.branch import plot_branch

        return plot_branch(self, ax=ax, **kwargs)

    def summary(self) -> str:
        lines = [repr(self)]
        lines += [f"  {a:>5d}..{b:<5d} {lab}" for a, b, lab in self.segments()]
        lines += ["  " + sp.summary() for sp in self.special_points]
        return "\n".join(lines)

    # -- storage --------------------------------------------------------------------------------
    def to_dataset(self):
        import xarray as xr

        n_sp = len(self.special_points)
        d = self.problem.dim
        sp = self.special_points

        def col(fn, dtype=float):
            return np.array([fn(s) for s in sp], dtype=dtype) if n_sp else np.array([], dtype)

        def col2(fn):
            return (np.array([fn(s) for s in sp], dtype=float) if n_sp
                    else np.empty((0, d)))

        mult_sp = (np.array([s.multipliers for s in sp], dtype=complex) if n_sp
                   else np.empty((0, self.multipliers.shape[1]), complex))
        data = {
            "param": ("point", self.param),
            "y0": (("point", "state"), self.y0),
            "multipliers_re": (("point", "mult"), self.multipliers.real),
            "multipliers_im": (("point", "mult"), self.multipliers.imag),
            "stable": ("point", self.stable.astype(bool)),
            "label": ("point", np.array(self.label, dtype=object)),
            "period": ("point", self.period),
            "p": ("point", self.p),
            "q": ("point", self.q),
            "grazing_plus": ("point", self.grazing_plus),
            "grazing_minus": ("point", self.grazing_minus),
            "y1_max": ("point", self.y1_max),
            "y1_min": ("point", self.y1_min),
            "poincare_y1": (("point", "section"), self.poincare_y1),
            "turning_phase": (("point", "turning"), self.turning_phase),
            "turning_y1": (("point", "turning"), self.turning_y1),
            "fold": ("point", self.fold),
            "flip": ("point", self.flip),
            "ns": ("point", self.ns),
            "tangent": (("point", "tcomp"), self.tangent),
            "arclength": ("point", self.arclength),
            "iterations": ("point", self.iterations),
            "residual": ("point", self.residual),
            "sp_kind": ("special", col(lambda s: s.kind, object)),
            "sp_name": ("special", col(lambda s: s.name, object)),
            "sp_value": ("special", col(lambda s: s.value)),
            "sp_y0": (("special", "state"), col2(lambda s: s.y0)),
            "sp_period": ("special", col(lambda s: s.period, np.int64)),
            "sp_multipliers_re": (("special", "mult"), mult_sp.real),
            "sp_multipliers_im": (("special", "mult"), mult_sp.imag),
            "sp_label_before": ("special", col(lambda s: s.label_before, object)),
            "sp_label_after": ("special", col(lambda s: s.label_after, object)),
            "sp_index": ("special", col(lambda s: s.index, np.int64)),
            "sp_test_value": ("special", col(lambda s: s.test_value)),
            "sp_grazing": ("special", col(lambda s: s.grazing)),
            "sp_boundary": ("special", col(lambda s: s.boundary)),
            "sp_eigenvector": (("special", "state"), col2(
                lambda s: s.eigenvector if s.eigenvector is not None else np.full(d, np.nan))),
            "sp_separation": ("special", col(lambda s: s.separation)),
            "sp_located": ("special", col(lambda s: s.located, bool)),
            "sp_note": ("special", col(lambda s: s.note, object)),
        }
        attrs = problem_attrs(self.problem)
        attrs.update({"end_reason": self.end_reason, "options": json.dumps(self.options),
                      "bounds_lo": self.bounds[0], "bounds_hi": self.bounds[1],
                      "direction": self.direction, "stats": json.dumps(self.stats),
                      "parent": self.parent, "format": "geardyn.Branch/1"})
        return xr.Dataset(data, attrs=attrs)

    def save(self, path) -> str:
        """Write the branch to ``path``: a ``.zarr`` directory or a ``.nc`` file (h5netcdf)."""
        return save_dataset(self.to_dataset(), path, "branch")

    @classmethod
    def load(cls, path) -> Branch:
        """Read a branch written by ``Branch.save``."""
        return cls.from_dataset(open_result(path, "branch", "geardyn.Branch/1")[0])

    @classmethod
    def from_dataset(cls, ds) -> Branch:
        attrs, problem, v = read_result(ds, "geardyn.Branch/1")
        arrays = {k: v[k] for k in cls._ARRAYS if k in v}
        arrays["multipliers"] = v["multipliers_re"] + 1j * v["multipliers_im"]
        arrays["label"] = np.array([str(s) for s in v["label"]], dtype=object)
        arrays["stable"] = v["stable"].astype(bool)
        sps = []
        for i in range(ds.sizes.get("special", 0)):
            ev = v["sp_eigenvector"][i]
            sps.append(SpecialPoint(
                kind=str(v["sp_kind"][i]), value=float(v["sp_value"][i]), y0=v["sp_y0"][i],
                period=int(v["sp_period"][i]),
                multipliers=v["sp_multipliers_re"][i] + 1j * v["sp_multipliers_im"][i],
                label_before=str(v["sp_label_before"][i]),
                label_after=str(v["sp_label_after"][i]), index=int(v["sp_index"][i]),
                param=problem.param, test_value=float(v["sp_test_value"][i]),
                grazing=float(v["sp_grazing"][i]), boundary=float(v["sp_boundary"][i]),
                eigenvector=None if np.all(np.isnan(ev)) else ev,
                separation=float(v["sp_separation"][i]), located=bool(v["sp_located"][i]),
                note=str(v["sp_note"][i]), name=str(v["sp_name"][i])))
        return cls(problem, arrays, sps, str(attrs["end_reason"]),
                   options=json.loads(attrs["options"]),
                   bounds=(float(attrs["bounds_lo"]), float(attrs["bounds_hi"])),
                   direction=int(attrs["direction"]), stats=json.loads(attrs["stats"]),
                   parent=str(attrs.get("parent", "")))

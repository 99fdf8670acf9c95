"""``BasinResult``: labels grid, attractor table, saddles and manifolds; xarray and disk I/O."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from ..models import model_class
from ..models.gear import PARAMETERS, GearModel
from ..storage import netcdf_engine, write_netcdf, write_zarr
from .attractors import DIVERGED, OUTCOME_NAMES, SINK, UNRESOLVED, Attractor
from .grid import Grid
from .saddles import Saddle

#: file types of basin results: netCDF (netCDF-4 via h5netcdf, or netCDF-3 via scipy where h5py
#: is missing) and zarr
NETCDF_SUFFIXES = (".nc", ".h5", ".nc4")


def _basin_file(path) -> Path:
    path = Path(path)
    if path.suffix != ".zarr" and path.suffix not in NETCDF_SUFFIXES:
        raise ValueError(f"unknown file type {path.suffix!r} for {path}: use .nc or .zarr")
    return path


def write_basin_file(ds, path) -> Path:
    """Write the Dataset of a basin result to ``path`` (``.zarr``: ``write_zarr``; ``.nc``:
    ``write_netcdf``), atomically; returns the path."""
    path = _basin_file(path)
    return write_zarr(ds, path) if path.suffix == ".zarr" else write_netcdf(ds, path)


def read_basin_file(path):
    """The Dataset of a basin result written by ``write_basin_file``, loaded into memory."""
    path = _basin_file(path)
    if path.suffix == ".zarr":
        return xr.open_zarr(path, consolidated=False).load()
    with xr.open_dataset(path, engine=netcdf_engine()) as f:
        return f.load()

@dataclass
class BasinResult:
    """Basins of attraction of a model in a window.

    Attributes
    ----------
    model, grid, method : what was computed (the ``GearModel`` or any 2-state model), where
        and how.
    labels : (n1, n2) int32, ``labels[i1, i2]`` is the attractor index of the cell with centre
        ``(grid.y1[i1], grid.y2[i2])``, or ``SINK`` (-1, left the window: cell mapping),
        ``DIVERGED`` (-2), ``UNRESOLVED`` (-3).
    attractors : the attractors (``Attractor``, with ``label``, ``fraction`` and its binomial
        standard error ``fraction_se``, ``point``, ``multipliers``); indices match ``labels``.
    saddles : the saddle orbits found in the window (``Saddle``), with their stable manifolds
        (``saddle.manifold``: polylines) when computed.
    outcomes : ``{name: (fraction, se, count)}`` for sink / diverged / unresolved.
    entropy : ``(Sb, Sbb)`` basin entropy and boundary basin entropy.
    timings : seconds per stage; ``stats``: counters (cells, periodic groups, period maps,
        the SCM dynamics window and its sample agreement with the exact recurrence).
    warnings : what a reader of the census must know (a large sink or diverged share, a low
        SCM-vs-recurrence agreement on the sample, attractors the cell graph lost).
    """

    model: GearModel
    grid: Grid
    method: str
    labels: np.ndarray = field(repr=False)
    attractors: list[Attractor]
    saddles: list[Saddle] = field(default_factory=list)
    outcomes: dict = field(default_factory=dict)
    entropy: tuple = (float("nan"), float("nan"))
    timings: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    # -- views ----------------------------------------------------------------------------
    @property
    def window(self):
        return self.grid.window

    @property
    def resolution(self):
        return self.grid.shape

    def attractor(self, label: str) -> Attractor | None:
        """The attractor with this label (None if absent)."""
        for a in self.attractors:
            if a.label == label:
                return a
        return None

    def fraction(self, label: str) -> float:
        """Basin fraction of the attractor labelled ``label`` (0 when it is absent)."""
        a = self.attractor(label)
        return 0.0 if a is None else a.fraction

    def census(self) -> list[tuple[str, float, float]]:
        """``[(label, fraction, se), ...]`` by decreasing fraction (attractors only)."""
        rows = [(a.label, a.fraction, a.fraction_se) for a in self.attractors]
        return sorted(rows, key=lambda r: -r[1])

    def label_names(self) -> dict[int, str]:
        names = {a.index: a.label for a in self.attractors}
        names.update(OUTCOME_NAMES)
        return names

    def label_grid(self) -> np.ndarray:
        """The labels grid as strings (attractor labels and outcome names)."""
        names = self.label_names()
        keys = np.array(sorted(names))
        vals = np.array([names[k] for k in keys], dtype=object)
        return vals[np.searchsorted(keys, self.labels)]

    # -- xarray ---------------------------------------------------------------------------
    def to_dataset(self):
        """An ``xarray.Dataset``: ``labels (y1, y2)``, the attractor table (dim ``attractor``),
        saddles (dim ``saddle``) and manifold polylines (dim ``mpoint``, NaN-separated)."""
        g = self.grid
        na = len(self.attractors)
        npt = max([len(a.points) for a in self.attractors] + [1])
        apts = np.full((na, npt, 2), np.nan)
        mu = np.full((na, 2), np.nan, dtype=complex)
        for k, a in enumerate(self.attractors):
            apts[k, : len(a.points)] = a.points
            if a.multipliers is not None:
                mu[k, : len(a.multipliers)] = a.multipliers
        ns = len(self.saddles)
        nsp = max([s.period for s in self.saddles] + [1])
        spts = np.full((ns, nsp, 2), np.nan)
        mani, mani_s = [], []
        for k, s in enumerate(self.saddles):
            spts[k, : s.period] = s.points
            for pl in s.manifold:
                mani.append(np.vstack((pl, [np.nan, np.nan])))
                mani_s.append(np.full(len(pl) + 1, k))
        mani = np.vstack(mani) if mani else np.empty((0, 2))
        mani_s = np.concatenate(mani_s) if mani_s else np.empty(0, dtype=int)
        targets = np.array([list(s.unstable_targets) + [-9] * (2 - len(s.unstable_targets))
                            for s in self.saddles], dtype=np.int32).reshape(ns, 2)
        attrs = _model_attrs(self.model)
        attrs.update(method=self.method, window=json.dumps(self.window),
                     resolution=json.dumps(list(self.resolution)),
                     basin_entropy=self.entropy[0], boundary_basin_entropy=self.entropy[1],
                     outcomes=json.dumps({k: list(v) for k, v in self.outcomes.items()}),
                     timings=json.dumps(self.timings), stats=json.dumps(self.stats),
                     warnings=json.dumps(list(self.warnings)),
                     label_codes=json.dumps({str(k): v for k, v in OUTCOME_NAMES.items()}))
        ds = xr.Dataset(
            {
                "labels": (("y1", "y2"), self.labels.astype(np.int32),
                           {"description": "attractor index per cell; -1 sink, -2 diverged, "
                                           "-3 unresolved"}),
                "attractor_label": ("attractor", np.array([a.label for a in self.attractors],
                                                          dtype=str)),
                "attractor_kind": ("attractor", np.array([a.kind for a in self.attractors],
                                                         dtype=str)),
                "attractor_period": ("attractor", np.array([a.period for a in self.attractors],
                                                           dtype=np.int32)),
                "fraction": ("attractor", np.array([a.fraction for a in self.attractors])),
                "fraction_se": ("attractor", np.array([a.fraction_se for a in self.attractors])),
                "n_cells": ("attractor", np.array([a.n_cells for a in self.attractors],
                                                  dtype=np.int32)),
                "point": (("attractor", "xy"), np.array([a.point for a in self.attractors]
                                                        ).reshape(na, 2)),
                "multiplier_re": (("attractor", "k"), mu.real),
                "multiplier_im": (("attractor", "k"), mu.imag),
                "lyapunov": ("attractor", np.array([a.lyapunov for a in self.attractors])),
                "p_mean": ("attractor", np.array([a.p_mean for a in self.attractors])),
                "q_mean": ("attractor", np.array([a.q_mean for a in self.attractors])),
                "attractor_points": (("attractor", "apoint", "xy"), apts),
                "saddle_label": ("saddle", np.array([s.label for s in self.saddles], dtype=str)),
                "saddle_period": ("saddle", np.array([s.period for s in self.saddles],
                                                     dtype=np.int32)),
                "saddle_points": (("saddle", "spoint", "xy"), spts),
                "saddle_mu_s": ("saddle", np.array([s.mu_s for s in self.saddles])),
                "saddle_mu_u": ("saddle", np.array([s.mu_u for s in self.saddles])),
                "saddle_stable_vectors": (("saddle", "spoint", "xy"),
                                          _pad_vectors(self.saddles, nsp, "stable_vectors")),
                "saddle_unstable_vectors": (("saddle", "spoint", "xy"),
                                            _pad_vectors(self.saddles, nsp, "unstable_vectors")),
                "saddle_boundary_fraction": ("saddle", np.array([s.boundary_fraction
                                                                 for s in self.saddles])),
                "saddle_unstable_targets": (("saddle", "branch"), targets),
                "manifold": (("mpoint", "xy"), mani),
                "manifold_saddle": ("mpoint", mani_s.astype(np.int32)),
            },
            coords={"y1": g.y1, "y2": g.y2, "xy": ["y1", "y2"]},
            attrs=attrs,
        )
        return ds

    @classmethod
    def from_dataset(cls, ds) -> BasinResult:
        """Rebuild a result from ``to_dataset`` output (orbits are not stored: ``orbit`` is
        None; ``geardyn.shoot`` from ``point`` recovers them)."""
        model = _model_from_attrs(ds.attrs)
        window = tuple(tuple(w) for w in json.loads(ds.attrs["window"]))
        res = tuple(json.loads(ds.attrs["resolution"]))
        grid = Grid.make(window, res)
        atts = []
        for k in range(ds.sizes.get("attractor", 0)):
            pts = ds["attractor_points"].values[k]
            pts = pts[np.all(np.isfinite(pts), axis=1)]
            mu = ds["multiplier_re"].values[k] + 1j * ds["multiplier_im"].values[k]
            kind = str(ds["attractor_kind"].values[k])
            atts.append(Attractor(
                index=k, label=str(ds["attractor_label"].values[k]), kind=kind,
                period=int(ds["attractor_period"].values[k]), points=pts,
                point=ds["point"].values[k].copy(),
                multipliers=None if kind != "periodic" else mu, lyapunov=float(
                    ds["lyapunov"].values[k]), orbit=None,
                p_mean=float(ds["p_mean"].values[k]), q_mean=float(ds["q_mean"].values[k]),
                fraction=float(ds["fraction"].values[k]),
                fraction_se=float(ds["fraction_se"].values[k]),
                n_cells=int(ds["n_cells"].values[k])))
        saddles = []
        mani = ds["manifold"].values
        mani_s = ds["manifold_saddle"].values
        for k in range(ds.sizes.get("saddle", 0)):
            n = int(ds["saddle_period"].values[k])
            pl = mani[mani_s == k]
            polylines = _split_nan(pl)
            tg = tuple(int(t) for t in ds["saddle_unstable_targets"].values[k] if t != -9)
            s_mu, u_mu = float(ds["saddle_mu_s"].values[k]), float(ds["saddle_mu_u"].values[k])
            saddles.append(Saddle(
                orbit=None, label=str(ds["saddle_label"].values[k]), period=n,
                points=ds["saddle_points"].values[k, :n].copy(),
                multipliers=np.array([u_mu, s_mu]), mu_s=s_mu, mu_u=u_mu,
                stable_vectors=ds["saddle_stable_vectors"].values[k, :n].copy(),
                unstable_vectors=ds["saddle_unstable_vectors"].values[k, :n].copy(),
                unstable_targets=tg,
                boundary_fraction=float(ds["saddle_boundary_fraction"].values[k]),
                manifold=polylines))
        outcomes = {k: tuple(v) for k, v in json.loads(ds.attrs["outcomes"]).items()}
        return cls(model=model, grid=grid, method=str(ds.attrs["method"]),
                   labels=ds["labels"].values.astype(np.int32), attractors=atts,
                   saddles=saddles, outcomes=outcomes,
                   entropy=(float(ds.attrs["basin_entropy"]),
                            float(ds.attrs["boundary_basin_entropy"])),
                   timings=json.loads(ds.attrs["timings"]), stats=json.loads(ds.attrs["stats"]),
                   warnings=json.loads(ds.attrs.get("warnings", "[]")))

    # -- disk -----------------------------------------------------------------------------
    def save(self, path) -> Path:
        """Write to netCDF (``.nc``: netCDF-4 via h5netcdf, or netCDF-3 via scipy where h5py
        is missing) or zarr (``.zarr``)."""
        return write_basin_file(self.to_dataset(), path)

    @classmethod
    def load(cls, path) -> BasinResult:
        return cls.from_dataset(read_basin_file(path))

    def copy_attractors(self):
        return [dataclasses.replace(a) for a in self.attractors]


def _model_attrs(model) -> dict:
    """The model's parameters as ``model_<name>`` attributes; a model other than the seed's
    ``GearModel`` also gets its class (``model``, ``model_class``) and its other fields (e.g.
    harmonics) as JSON in ``model_fields``."""
    if isinstance(model, GearModel):
        return {f"model_{p}": getattr(model, p) for p in PARAMETERS}
    cls = type(model)
    attrs = {"model": cls.__name__, "model_class": f"{cls.__module__}:{cls.__qualname__}"}
    attrs.update({f"model_{p}": float(getattr(model, p)) for p in model.parameters})
    other = {f.name: getattr(model, f.name) for f in dataclasses.fields(model)
             if f.name not in model.parameters}
    attrs["model_fields"] = json.dumps(other)
    return attrs


def _model_from_attrs(attrs):
    """The model ``_model_attrs`` described."""
    if "model_class" not in attrs:
        return GearModel(**{p: float(attrs[f"model_{p}"]) for p in PARAMETERS})
    cls = model_class(str(attrs["model_class"]))
    fields = json.loads(attrs.get("model_fields", "{}"))
    fields = {k: tuple(tuple(x) if isinstance(x, list) else x for x in v)
              if isinstance(v, list) else v for k, v in fields.items()}
    params = {f.name: float(attrs[f"model_{f.name}"]) for f in dataclasses.fields(cls)
              if f"model_{f.name}" in attrs}
    return cls(**params, **fields)


def _pad_vectors(saddles, n, name):
    out = np.full((len(saddles), n, 2), np.nan)
    for k, s in enumerate(saddles):
        v = getattr(s, name)
        out[k, : len(v)] = v
    return out


def _split_nan(pl):
    out, cur = [], []
    for row in pl:
        if np.all(np.isnan(row)):
            if cur:
                out.append(np.array(cur))
            cur = []
        else:
            cur.append(row)
    if cur:
        out.append(np.array(cur))
    return out


__all__ = ["BasinResult", "SINK", "DIVERGED", "UNRESOLVED"]

"""The attractors met on a slice of initial conditions: stable periodic orbits and chaotic sets.

``SliceAttractors`` (``geardyn.basins.slice``'s registry) adds a periodic orbit when shooting
from a record converges to a stable, new orbit, and a ``ChaoticAttractor`` when a run with no
period, followed ``CHAOS_PERIODS`` more periods, leaves a stationary record of
``CHAOS_RECORD`` points that lies on no known set (steps 2 and 3 of ``geardyn.basins.slice``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..diagram.model_diagram import run_period
from ..flow import lyapunov_flow, strobe_flow
from ..shooting import shoot_model
from .attractors import CHAOS_LLE, CLOUD_MATCH, chaotic_label, unique_label
from .finecells import FineCells
from .maps import orbit_poincare

#: periods a candidate run for a chaotic attractor is followed before its record
CHAOS_PERIODS = 2000
#: Poincaré points recorded of a candidate chaotic attractor (its cloud)
CHAOS_RECORD = 10000
#: periods of the largest Lyapunov exponent of a chaotic attractor (the gear basins' 2000)
CHAOS_LYAPUNOV = 2000
#: candidate runs followed per call (one per batch at most)
CHAOS_TRIALS = 8


@dataclass
class ChaoticAttractor:
    """An attractor without a period <= ``max_period`` on a slice (module docstring, step 3).

    label : ``"chaos"`` (largest exponent > ``CHAOS_LLE``) or ``"P>N"``, ``#2``, ... for a
        second one with the same label; lyapunov : its largest Lyapunov exponent per unit tau;
    points : the recorded cloud (CHAOS_RECORD, d) of Poincaré points; y0 : a state on it (the
    last recorded point); cells : its ``FineCells`` in the full state space.  ``period`` is 0
    and ``multipliers`` is None (as for the gear basins' chaotic attractors)."""

    label: str
    points: np.ndarray = field(repr=False)
    cells: FineCells = field(repr=False)
    lyapunov: float
    y0: np.ndarray
    kind: str = "chaotic"
    period: int = 0
    multipliers: None = None
    stable: bool = True


class SliceAttractors:
    """The attractors met on a slice, in the order found: stable periodic orbits (their points
    in ``orbit_points``) and chaotic sets (``chaotic``: their indices into ``attractors``)."""

    def __init__(self, model, max_period: int, tol: float):
        self.model = model
        self.max_period = max_period
        self.tol = tol
        self.attractors: list = []
        self.orbit_points: list[np.ndarray] = []
        self.periodic: list[int] = []
        self.chaotic: list[int] = []

    def unique_label(self, label: str) -> str:
        """``label``, or ``label#2``, ... when an attractor found before has it."""
        return unique_label(label, {a.label for a in self.attractors})

    def index_periodic(self, k) -> np.ndarray:
        return np.asarray(self.periodic, dtype=np.int64)[k]

    def index_chaotic(self, c) -> np.ndarray:
        return np.asarray(self.chaotic, dtype=np.int64)[c]

    def add_periodic(self, guess, n: int) -> bool:
        """Shoot the n-periodic orbit from ``guess``; keep it when it converges, is stable and
        is new (then its points are excluded from every chaotic set's cells)."""
        orb = shoot_model(self.model, guess, n)
        if not (orb.converged and orb.stable):
            return False
        pts = orbit_poincare(self.model, orb.y0, n)
        if any(_nearest([p], orb.y0, 1e3 * self.tol) >= 0 for p in self.orbit_points):
            return False
        self.periodic.append(len(self.attractors))
        self.attractors.append(dataclasses.replace(orb, label=self.unique_label(orb.label)))
        self.orbit_points.append(pts)
        for c in self.chaotic:
            a = self.attractors[c]
            a.cells = a.cells.excluding(pts)
        return True

    def cloud_of(self, y):
        """``(index, any)``: index (into ``chaotic``) of the one chaotic set whose cells hold
        each state (k, d), -1 where none or more than one does; whether any set's do."""
        inn = np.array([self.attractors[c].cells.contains(y) for c in self.chaotic])
        one = inn.sum(axis=0) == 1
        return np.where(one, np.argmax(inn, axis=0), -1), inn.any(axis=0)

    def on_known_set(self, rec) -> bool:
        """Whether the record (k, d) lies on a known chaotic set (share >= ``CLOUD_MATCH``)."""
        return any(self.attractors[c].cells.share(rec) >= CLOUD_MATCH for c in self.chaotic)

    def try_chaotic(self, y) -> None:
        """Follow a copy of the run at ``y`` for a new attractor (module docstring, step 3)."""
        m = self.model
        res = strobe_flow(m, y, CHAOS_PERIODS + CHAOS_RECORD, record=CHAOS_RECORD)
        if res.status != 0:
            return
        rec = res.poincare
        if _nearest(self.orbit_points, rec[-1], 1e3 * self.tol) >= 0:
            return  # a long transient to a known orbit
        n = run_period(rec[-64:], self.max_period, 1e-6)
        if n:
            self.add_periodic(rec[-1], n)
            return
        if self.on_known_set(rec):
            return
        cells = FineCells.of_cloud(rec)
        if cells is None:
            return  # not stationary: a transient
        for pts in self.orbit_points:
            cells = cells.excluding(pts)
        ex, status = lyapunov_flow(m, rec[-1], CHAOS_LYAPUNOV, 0)
        lle = float(ex[0]) if status == 0 else float("nan")
        if not np.isfinite(lle):
            return
        if lle < -CHAOS_LLE:
            # contracting: an orbit not yet converged (to 1e-6), not a chaotic set
            for n in range(1, self.max_period + 1):
                if self.add_periodic(rec[-1], n):
                    break
            return
        name = self.unique_label(chaotic_label(lle, self.max_period))
        self.chaotic.append(len(self.attractors))
        self.attractors.append(ChaoticAttractor(name, rec, cells, lle, rec[-1].copy()))


def _nearest(orbit_points, y, tol) -> int:
    """Index of the attractor one of whose orbit points lies within ``tol`` (max norm, relative
    to 1 + |y|) of ``y``, or -1."""
    scale = tol * (1.0 + float(np.max(np.abs(y))))
    for k, pts in enumerate(orbit_points):
        if np.min(np.max(np.abs(pts - y), axis=1)) <= scale:
            return k
    return -1

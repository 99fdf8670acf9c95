"""Attractors of the stroboscopic map: identification with the true map and shooting.

An ``AttractorRegistry`` turns initial conditions into attractor indices and grows its list of
``Attractor`` objects as it meets new ones:

1. the states are iterated with the exact batched map in chunks; a state that comes within
   ``match_tol`` of a known periodic attractor's Poincaré point is assigned to it;
2. what is left after ``transient`` periods is recorded for ``record`` periods; the period
   of the record by the diagrams' rule (``geardyn.diagram.classify.detect_period``: the
   smallest ``n <= max_period`` with ``|P^n(y) - y|`` below ``period_tol`` along the record,
   or its smallest divisor whose residual decays) gives a candidate period, and
   ``geardyn.shoot`` (Newton on ``P^n(y) = y`` with the exact monodromy) must converge to a
   *stable* orbit through the record for a new periodic attractor (label ``n-p-q``, or the
   model's ``n-c1-c2-...``, multipliers, Poincaré points) to be accepted;
3. states that still show no period after ``chaos_periods`` more periods are sets without a
   short period (chaotic when the largest Lyapunov exponent is positive): their cloud of
   ``chaos_record`` Poincaré points is the attractor, and later records are matched to it by
   occupancy of a fine grid around the cloud.

Period-n orbits and chaotic sets are therefore single attractors however many cells or cell
cycles they cover.  The map is the seed ``GearModel``'s compiled fast path or the exact generic
flow of any other 2-state model (``geardyn.basins.maps``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_discrete_lyapunov

from ..diagram.classify import detect_period
from ..models.gear import GearModel
from ..shooting import PeriodicOrbit, shoot
from ..stroboscopic import DEFAULT_BOUND, strobe
from .maps import largest_lyapunov, monodromy, orbit_counts, orbit_points

DIVERGED = -2
UNRESOLVED = -3
SINK = -1

#: outcome codes that are not attractors, and their names
OUTCOME_NAMES = {SINK: "sink", DIVERGED: "diverged", UNRESOLVED: "unresolved"}

#: a set without a short period is "chaos" when its largest exponent (per unit tau) exceeds this
CHAOS_LLE = 1e-3
#: consecutive periods in the fine occupied cells of a chaotic set that decide convergence to it
CHAOS_HITS = 100
#: share of a record in a chaotic set's occupied cells that identifies the record with the set
CLOUD_MATCH = 0.9


def chaotic_label(lle: float, max_period: int) -> str:
    """The label of an attractor without a period <= ``max_period``: ``"chaos"`` when its
    largest Lyapunov exponent exceeds ``CHAOS_LLE``, else ``"P>max_period"``."""
    return "chaos" if lle > CHAOS_LLE else f"P>{max_period}"


def unique_label(label: str, taken) -> str:
    """``label``, or ``label#2``, ``label#3``, ... (the first not in ``taken``): the name of a
    distinct attractor whose label another one already has."""
    if label not in taken:
        return label
    k = 2
    while f"{label}#{k}" in taken:
        k += 1
    return f"{label}#{k}"


@dataclass
class Attractor:
    """One attractor of the period map.

    Attributes
    ----------
    index : position in the registry (the value in label grids).
    label : ``"n-p-q"`` for a stable n-periodic orbit (impacts on y = b and y = -b over the n
        periods, the seed's notation), ``"chaos"`` for a set with positive largest Lyapunov
        exponent, ``"P>N"`` for a set with no period <= N and no positive exponent.  A second
        distinct attractor with the same label gets a ``#2`` suffix.
    kind : ``"periodic"`` or ``"chaotic"`` (no period found).
    period : n, or 0 for a chaotic set.
    points : Poincaré points (n, 2) of the orbit, or the cloud of a chaotic set.
    point : a representative Poincaré point (the orbit point with the smallest y1).
    multipliers : Floquet multipliers (periodic) or None.
    lyapunov : largest Lyapunov exponent per unit tau (``ln|mu_max| / (n T)`` if periodic).
    orbit : the converged ``PeriodicOrbit`` from shooting, or None.
    p_mean, q_mean : impacts per excitation period.
    fraction, fraction_se, n_cells : basin share of the window, binomial standard error
        ``sqrt(f (1 - f) / N)``, number of cells (filled by ``basins``).
    trap_radius : radius of the verified trapping discs around the Poincaré points of a
        periodic attractor (``trapping_radius``; NaN until computed).
    trap_regions : ``(Q (n, 2, 2), R (n,), base (n,))``: the verified ellipses
        ``e^T Q_j e < R_j^2`` around the Poincaré points (``trapping_regions``; None until
        computed).
    """

    index: int
    label: str
    kind: str
    period: int
    points: np.ndarray = field(repr=False)
    point: np.ndarray
    multipliers: np.ndarray | None
    lyapunov: float
    orbit: PeriodicOrbit | None = field(default=None, repr=False)
    p_mean: float = float("nan")
    q_mean: float = float("nan")
    fraction: float = float("nan")
    fraction_se: float = float("nan")
    n_cells: int = 0
    trap_radius: float = float("nan")
    trap_regions: tuple | None = field(default=None, repr=False)
    _occ: tuple | None = field(default=None, repr=False)

    @property
    def stable(self) -> bool:
        if self.multipliers is None:
            return True
        return bool(np.all(np.abs(self.multipliers) < 1.0))

    @property
    def base_label(self) -> str:
        return self.label.split("#")[0]

    def distance(self, y) -> np.ndarray:
        """Distance of each state (m, 2) to the nearest of this attractor's points."""
        y = np.atleast_2d(y)
        d = np.linalg.norm(y[:, None, :] - self.points[None, :, :], axis=2)
        return d.min(axis=1)

    # -- occupancy of chaotic clouds ------------------------------------------------------
    def _occupancy(self):
        if self._occ is None:
            pts = self.points
            lo = pts.min(axis=0)
            hi = pts.max(axis=0)
            pad = 0.05 * (hi - lo) + 1e-9
            lo, hi = lo - pad, hi + pad
            n = 256
            occ = np.zeros((n, n), dtype=bool)
            idx = np.clip(((pts - lo) / (hi - lo) * n).astype(int), 0, n - 1)
            occ[idx[:, 0], idx[:, 1]] = True
            dil = occ.copy()
            for s1 in (-1, 0, 1):
                for s2 in (-1, 0, 1):
                    dil |= np.roll(np.roll(occ, s1, 0), s2, 1)
            self._occ = (lo, hi, n, dil)
        return self._occ

    def occupancy_share(self, y) -> float:
        """Share of the states (m, 2) that fall in the (dilated) occupied cells of the cloud."""
        lo, hi, n, occ = self._occupancy()
        y = np.atleast_2d(y)
        y = y[np.all(np.isfinite(y), axis=1)]
        if len(y) == 0:
            return 0.0
        inside = np.all((y >= lo) & (y < hi), axis=1)
        idx = np.clip(((y[inside] - lo) / (hi - lo) * n).astype(int), 0, n - 1)
        return float(occ[idx[:, 0], idx[:, 1]].sum()) / len(y)


#: largest trapping-disc radius tried, relative to ``1 + max |point|``
TRAP_MAX = 0.05
#: share of the distance to the nearest other attractor point (or own orbit point) allowed
TRAP_SHARE = 0.3
#: points on the circle of each trapping disc that are mapped to verify it
TRAP_CIRCLE = 32


def trapping_radius(model: GearModel, a: Attractor, *, bound: float = DEFAULT_BOUND) -> float:
    """Radius ``r`` of discs around the Poincaré points of the periodic attractor ``a`` that are
    verified to be trapped: ``TRAP_CIRCLE`` points on the circle of radius ``r`` around every
    orbit point, mapped ``k n`` periods with the exact map (``k`` the smallest with
    ``||M_j^k|| <= 1/4`` for the monodromies ``M_j`` of ``P^n`` at all orbit points), must all
    land within ``r / 2`` of their orbit point; ``r`` starts at ``TRAP_MAX (1 + max|y|)``
    (at most ``TRAP_SHARE`` of the distance between the orbit's own points) and is halved
    until the test passes (0 if it never does within 30 halvings).  P is a homeomorphism, so
    the image of the disc is the region bounded by the image of its circle: a passed test means
    the disc is mapped into itself (up to the sampling of the circle), and a trajectory that
    enters it has converged to the attractor.  Cached in ``a.trap_radius``."""
    if a.kind != "periodic":
        return 0.0
    if np.isfinite(a.trap_radius):
        return a.trap_radius
    n = a.period
    pts = a.points
    r = TRAP_MAX * (1.0 + float(np.abs(pts).max()))
    if n > 1:
        d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=2)
        r = min(r, TRAP_SHARE * float(d[d > 0].min()))
    monos = [monodromy(model, p, n) for p in pts]
    k = 1
    while k * n < 400 and max(np.linalg.norm(np.linalg.matrix_power(mm, k), 2)
                              for mm in monos) > 0.25:
        k += 1
    th = 2.0 * np.pi * np.arange(TRAP_CIRCLE) / TRAP_CIRCLE
    circ = np.column_stack((np.cos(th), np.sin(th)))
    target = np.repeat(pts, TRAP_CIRCLE, axis=0)
    for _ in range(30):
        starts = (pts[:, None, :] + r * circ[None, :, :]).reshape(-1, 2)
        res = strobe(model, starts, periods=k * n, bound=bound)
        if np.all(res.status == 0) and np.all(np.linalg.norm(res.y - target, axis=1) < 0.5 * r):
            break
        r *= 0.5
    else:
        r = 0.0
    a.trap_radius = float(r)
    return a.trap_radius


#: growth factor of the radius from one nested verified ellipse to the next
REGION_GROWTH = 1.2
#: nested ellipses tried around each Poincaré point
REGION_LEVELS = 40
#: periods of P^n within which a level's boundary must map into the level inside it
REGION_PERIODS = 30
#: boundary samples of a level (the number is raised while only the arc bound fails)
REGION_SAMPLES = (64, 256, 1024)
#: candidate levels mapped together in one call
REGION_BATCH = 8


def _lyapunov_form(mono) -> np.ndarray:
    """``Q`` with ``M^T Q M - Q = -I`` for the monodromy ``M`` of ``P^n`` (a quadratic
    Lyapunov function of the linearisation), scaled so that its smallest eigenvalue is 1:
    ``e^T Q e >= |e|^2``, so ``e^T Q e < r^2`` lies in the disc of radius ``r``."""
    q = solve_discrete_lyapunov(np.asarray(mono).T, np.eye(2))
    q = 0.5 * (q + q.T)
    w = np.linalg.eigvalsh(q)
    if not (np.all(np.isfinite(w)) and w[0] > 0):
        return np.eye(2)
    return q / w[0]


def _qnorm(q, e) -> np.ndarray:
    return np.sqrt(np.maximum(np.einsum("...i,ij,...j->...", e, q, e), 0.0))


def _boundary_images(model, p, half_inv, radii, samples, n, span, bound):
    """Images after n, 2n, ..., span n periods of ``samples`` points on the boundary of each
    ellipse ``E(R)``, ``R`` in ``radii``, as offsets from ``p``: ``(len(radii), samples, span,
    2)``, and whether any sample of each ellipse diverged."""
    th = 2.0 * np.pi * np.arange(samples) / samples
    circ = np.column_stack((np.cos(th), np.sin(th))) @ half_inv.T
    starts = (p + radii[:, None, None] * circ[None, :, :]).reshape(-1, 2)
    res = strobe(model, starts, periods=span * n, record=span * n, bound=bound)
    img = res.poincare[:, n - 1::n, :] - p
    bad = (res.status != 0).reshape(len(radii), samples).any(axis=1)
    return img.reshape(len(radii), samples, span, 2), bad


def _level_test(q, img, r_prev):
    """``(accepted, inside)`` for the boundary images ``img`` (samples, span, 2) of a level:
    accepted when at some period every sample and chord satisfies the arc bound in
    ``E(r_prev)``; inside when at some period every sample lies in it."""
    qi = _qnorm(q, img)
    arc = _qnorm(q, np.roll(img, -1, axis=0) - img)
    inside = np.all(qi <= r_prev, axis=0)
    good = np.all(np.maximum(qi, np.roll(qi, -1, axis=0)) + arc <= r_prev, axis=0)
    return bool(good.any()), bool(inside.any())


def trapping_regions(model: GearModel, a: Attractor, base: float, *, others=None,
                     bound: float = DEFAULT_BOUND) -> tuple:
    """Nested verified ellipses around the Poincaré points of the periodic attractor ``a``.

    Around each point ``p_j`` the ellipses are ``E_j(R) = {p_j + e : e^T Q_j e < R^2}``, ``Q_j``
    the quadratic Lyapunov form of the linearisation (``_lyapunov_form``; ``E_j(R)`` lies in
    the disc of radius ``R``).  ``E_j(base)`` lies in the verified trapping disc of radius
    ``base`` (``trapping_radius``).  A level ``R_i = REGION_GROWTH R_(i-1)`` is accepted when
    the boundary of ``E_j(R_i)``, sampled at ``s`` points and mapped ``m n`` periods with the
    exact map (the first ``m <= REGION_PERIODS`` that works), lies in ``E_j(R_(i-1))``: every
    image sample ``z_k`` and the chord to its neighbour must satisfy
    ``max(|z_k|_Q, |z_(k+1)|_Q) + |z_(k+1) - z_k|_Q <= R_(i-1)`` (the image arc between two
    samples is no longer than its chord to first order, so it stays inside), ``s`` raised from
    64 to 1024 while only this arc bound fails.  P is a homeomorphism and ``E_j(R_(i-1))`` is
    convex, so the image of ``E_j(R_i)`` (the region bounded by the image of its boundary) lies
    in ``E_j(R_(i-1))``: by induction every point of the outermost accepted level reaches the
    trapping disc, i.e. converges to ``a``.  Levels stop at the first failure, after
    ``REGION_LEVELS``, or before an ellipse would come within 1.25 R (in its own norm) of a
    point of ``others`` (other attractors' points) or of the orbit's other points.

    Returns ``(Q (n, 2, 2), R (n,), base (n,))`` (``R = base`` where no level was accepted).
    Cached in ``a.trap_regions``."""
    if a.trap_regions is not None:
        return a.trap_regions
    n = a.period
    pts = a.points
    qs = np.empty((len(pts), 2, 2))
    rs = np.full(len(pts), float(base))
    span = min(REGION_PERIODS, max(1, 400 // n))
    for j, p in enumerate(pts):
        q = _lyapunov_form(monodromy(model, p, n))
        qs[j] = q
        if not base > 0:
            continue
        w, v = np.linalg.eigh(q)
        half_inv = v @ np.diag(w ** -0.5) @ v.T  # Q^(-1/2): unit circle -> boundary of E(1)
        near = [pts[np.arange(len(pts)) != j]]
        if others is not None and len(others):
            near.append(np.asarray(others))
        near = np.vstack(near)
        cap = 0.8 * float(_qnorm(q, near - p).min()) if len(near) else np.inf
        r_prev = float(base)
        level = 0
        while level < REGION_LEVELS:
            # the next REGION_BATCH candidate levels are mapped in one call
            radii = r_prev * REGION_GROWTH ** np.arange(1, REGION_BATCH + 1)
            radii = radii[radii <= cap][:REGION_LEVELS - level]
            if not len(radii):
                break
            imgs, bad = _boundary_images(model, p, half_inv, radii, REGION_SAMPLES[0], n, span,
                                         bound)
            stop = False
            for r, img, diverged in zip(radii, imgs, bad, strict=True):
                ok, inside = (False, False) if diverged else _level_test(q, img, r_prev)
                for smp in REGION_SAMPLES[1:]:
                    if ok or not inside:
                        break  # accepted, or the samples themselves leave
                    im2, b2 = _boundary_images(model, p, half_inv, np.array([r]), smp, n,
                                               span, bound)
                    ok, inside = (False, False) if b2[0] else _level_test(q, im2[0], r_prev)
                if not ok:
                    stop = True
                    break
                r_prev = float(r)
                level += 1
            if stop:
                break
        rs[j] = r_prev
    a.trap_regions = (qs, rs, np.full(len(pts), float(base)))
    return a.trap_regions


class AttractorRegistry:
    """Identifies attractors with the true map and shooting (see the module docstring)."""

    def __init__(self, model: GearModel, *, transient: int = 400, chunk: int = 40,
                 record: int = 64, max_period: int = 32, match_tol: float = 1e-5,
                 period_tol: float = 1e-6, chaos_periods: int = 3000, chaos_record: int = 3000,
                 bound: float = DEFAULT_BOUND):
        if max_period > record // 2:
            raise ValueError(f"max_period ({max_period}) must be <= record // 2 ({record // 2})")
        self.model = model
        self.transient = int(transient)
        self.chunk = int(chunk)
        self.record = int(record)
        self.max_period = int(max_period)
        self.match_tol = float(match_tol)
        self.period_tol = float(period_tol)
        self.chaos_periods = int(chaos_periods)
        self.chaos_record = int(chaos_record)
        self.bound = float(bound)
        self.attractors: list[Attractor] = []
        self.map_periods = 0  # periods mapped (number of states x periods), for statistics
        self._targets = None  # (the attractors they were built from, recurrence_targets)

    def __len__(self):
        return len(self.attractors)

    def __iter__(self):
        return iter(self.attractors)

    def __getitem__(self, i) -> Attractor:
        return self.attractors[i]

    # -- matching ------------------------------------------------------------------------
    def match_periodic(self, y) -> np.ndarray:
        """Index of the periodic attractor within ``match_tol`` of each state, else -1."""
        y = np.atleast_2d(y)
        out = np.full(len(y), -1, dtype=np.int64)
        for a in self.attractors:
            if a.kind != "periodic":
                continue
            d = a.distance(y)
            tol = self.match_tol * (1.0 + np.abs(a.points).max())
            out[(out < 0) & (d < tol)] = a.index
        return out

    def match_record(self, rec) -> int:
        """Attractor index whose points or cloud the record (k, 2) lies on, else -1."""
        j = self.match_periodic(rec[-1:])[0]
        if j >= 0:
            return int(j)
        for a in self.attractors:
            if a.kind == "chaotic" and a.occupancy_share(rec) >= CLOUD_MATCH:
                return a.index
        return -1

    # -- adding --------------------------------------------------------------------------
    def _unique_label(self, label: str) -> str:
        return unique_label(label, {a.label for a in self.attractors})

    def add_periodic(self, orbit: PeriodicOrbit) -> int:
        pts = orbit_points(self.model, orbit)
        j = self.match_periodic(pts[:1])[0]
        if j >= 0:
            return int(j)
        k = int(np.argmin(pts[:, 0]))
        mu = np.asarray(orbit.multipliers)
        lle = float(np.log(np.max(np.abs(mu))) / (orbit.period * self.model.period))
        p, q = orbit_counts(self.model, orbit)
        a = Attractor(index=len(self.attractors), label=self._unique_label(orbit.label),
                      kind="periodic", period=orbit.period, points=pts, point=pts[k].copy(),
                      multipliers=mu, lyapunov=lle, orbit=orbit,
                      p_mean=p / orbit.period, q_mean=q / orbit.period)
        self.attractors.append(a)
        return a.index

    def add_chaotic(self, cloud: np.ndarray) -> int:
        lle, pm, qm = largest_lyapunov(self.model, cloud[-1], 2000, self.bound)
        label = chaotic_label(lle, self.max_period)
        k = int(np.argmin(cloud[:, 0]))
        a = Attractor(index=len(self.attractors), label=self._unique_label(label),
                      kind="chaotic", period=0, points=np.array(cloud), point=cloud[k].copy(),
                      multipliers=None, lyapunov=lle, orbit=None, p_mean=pm, q_mean=qm)
        self.attractors.append(a)
        return a.index

    def seed_orbit(self, guess, period: int = 1) -> int:
        """Add the stable orbit that shooting finds from ``guess`` (or -1 if none)."""
        orb = shoot(self.model, guess, period=period)
        if orb.converged and orb.stable:
            return self.add_periodic(orb)
        return -1

    # -- convergence targets of the recurrence kernel -------------------------------------
    def recurrence_targets(self):
        """Arrays for ``geardyn.kernels.recurrence.recurrence_map``: the verified regions of
        the periodic attractors and the dilated fine occupancy grids of the chaotic clouds.
        Around each Poincaré point two regions: the verified trapping disc (``trapping_radius``,
        at most ``TRAP_SHARE`` of the distance to any other attractor's points) and the
        outermost nested verified ellipse (``trapping_regions``), each as a centre, the
        attractor index and the quadratic form ``(q11, q12, q22)`` of ``e^T Q e < 1``.
        Returns ``(pts (K, 2), pt_att (K,), pt_q (K, 3), occ (C, M, M), occ_box (C, 4),
        occ_att (C,))``.  Built once per set of attractors (every mapper of the registry
        shares them)."""
        key = tuple(id(a) for a in self.attractors)
        if self._targets is not None and self._targets[0] == key:
            return self._targets[1]
        per = [a for a in self.attractors if a.kind == "periodic"]
        pts, att, qf = [np.empty((0, 2))], [], [np.empty((0, 3))]
        for a in per:
            r = trapping_radius(self.model, a, bound=self.bound)
            others = [b.points for b in self.attractors if b.index != a.index]
            o = np.vstack(others) if others else np.empty((0, 2))
            if len(o):
                d = np.linalg.norm(a.points[:, None, :] - o[None, :, :], axis=2).min()
                r = min(r, TRAP_SHARE * float(d))
            if not r > 0:
                continue
            qs, rs, _ = trapping_regions(self.model, a, r, others=o, bound=self.bound)
            disc = np.tile([1.0 / (r * r), 0.0, 1.0 / (r * r)], (len(a.points), 1))
            ell = np.column_stack((qs[:, 0, 0], qs[:, 0, 1], qs[:, 1, 1])) / (rs * rs)[:, None]
            pts += [a.points, a.points]
            att += [a.index] * (2 * len(a.points))
            qf += [disc, ell]
        chaos = [a for a in self.attractors if a.kind == "chaotic"]
        m = chaos[0]._occupancy()[2] if chaos else 1
        occ = np.zeros((len(chaos), m, m), dtype=np.bool_)
        box = np.zeros((len(chaos), 4))
        for c, a in enumerate(chaos):
            lo, hi, _n, dil = a._occupancy()
            occ[c] = dil
            box[c] = (lo[0], hi[0], lo[1], hi[1])
        out = (np.ascontiguousarray(np.vstack(pts)), np.array(att, dtype=np.int32),
               np.ascontiguousarray(np.vstack(qf)), occ, box,
               np.array([a.index for a in chaos], dtype=np.int32))
        self._targets = (key, out)
        return out

    # -- identification ------------------------------------------------------------------
    def period_of(self, rec) -> int:
        """The period of the record (k, 2), 0 if none: the diagrams' rule
        (``geardyn.diagram.classify.detect_period`` with ``max_period`` and ``period_tol``),
        so a record still spiralling into a period-d orbit gets d, not a multiple of it."""
        return detect_period(rec, self.max_period, self.period_tol)

    def _try_periodic(self, rec) -> int:
        n = self.period_of(rec)
        if n == 0:
            return -1
        orb = shoot(self.model, rec[-1], period=n)
        if not (orb.converged and orb.stable):
            return -1
        if np.min(np.linalg.norm(orbit_points(self.model, orb) - rec[-1], axis=1)) > 1e-4 * (
                1.0 + np.abs(rec).max()):
            return -1
        return self.add_periodic(orb)

    def identify(self, states) -> np.ndarray:
        """Attractor index of each state (m, 2) (``DIVERGED`` where the map diverged)."""
        y = np.ascontiguousarray(np.atleast_2d(np.asarray(states, dtype=float)))
        m = len(y)
        out = np.full(m, UNRESOLVED, dtype=np.int64)
        if m == 0:
            return out
        todo = np.arange(m)
        x = y.copy()
        # 1. chunks of the transient with matching against the known periodic attractors
        done = 0
        while len(todo) and done < self.transient:
            if len(self.attractors):
                j = self.match_periodic(x[todo])
                hit = j >= 0
                out[todo[hit]] = j[hit]
                todo = todo[~hit]
                if not len(todo):
                    break
            res = strobe(self.model, x[todo], periods=self.chunk, bound=self.bound)
            self.map_periods += len(todo) * self.chunk
            done += self.chunk
            x[todo] = res.y
            div = res.status != 0
            out[todo[div]] = DIVERGED
            todo = todo[~div]
        # 2. records: period detection and shooting; 3. chaotic sets
        for stage in (0, 1):
            if not len(todo):
                break
            if stage == 0:
                res = strobe(self.model, x[todo], periods=self.record, record=self.record,
                             bound=self.bound)
                self.map_periods += len(todo) * self.record
            else:
                periods = self.chaos_periods + self.chaos_record
                res = strobe(self.model, x[todo], periods=periods, record=self.chaos_record,
                             bound=self.bound)
                self.map_periods += len(todo) * periods
            x[todo] = res.y
            keep = []
            for k, i in enumerate(todo):
                if res.status[k] != 0:
                    out[i] = DIVERGED
                    continue
                rec = res.poincare[k]
                j = self.match_record(rec)
                if j < 0:
                    j = self._try_periodic(rec[-self.record:])
                if j < 0 and stage == 1:
                    j = self.add_chaotic(rec)
                if j >= 0:
                    out[i] = j
                else:
                    keep.append(i)
            todo = np.asarray(keep, dtype=np.int64)
        return out

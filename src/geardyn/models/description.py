"""The plain description of a model, the input of every compiled kernel: switching surfaces
(``Surface``), impact laws (``Reset``), the linear time-periodic field of each region
(``LinearField``), and ``describe(model)``, which turns a model of the contract of
``geardyn.models.base`` into the arrays of a ``Description`` (regions, harmonics, resets,
sticking and Filippov sliding regions), validated."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .._checks import as_real


@dataclass(frozen=True)
class Surface:
    """A switching surface ``normal . x = offset``."""

    normal: tuple
    offset: float
    name: str = ""


@dataclass(frozen=True)
class Reset:
    """Impact law on ``surface`` reached from the side ``side`` (+1 or -1 of ``n.x - c``).

    The normal velocity (the state coordinate ``n.x'`` equals) is reversed and multiplied by
    ``restitution`` (0 <= r <= 1): ``x+ = R x-`` with ``R = I - (1 + r) e_v e_v^T``.  When
    ``sticking`` is true, impacts accumulating towards a finite time (complete chatter, or
    ``r = 0``) end in sticking on the stop while the applied force presses into it.
    """

    surface: int
    side: int
    restitution: float
    sticking: bool = True


class LinearField:
    """``x' = A(tau) x + g(tau)``, ``A = sum_k Ac_k cos(k Omega tau) + As_k sin(k Omega tau)``.

    ``A`` and ``g`` are lists indexed by the harmonic k: entry 0 is the constant term (an array),
    entry k >= 1 is ``(cos_coefficient, sin_coefficient)`` or a single array (cosine only);
    ``None`` entries are zero.  Shapes (d, d) for ``A`` and (d,) for ``g``.
    """

    def __init__(self, A, g=None):
        self.A = list(A)
        self.g = [] if g is None else list(g)

    def harmonics(self, d: int, where: str) -> np.ndarray:
        """Augmented coefficients, shape (K + 1, 2, d + 1, d + 1): ``[k, 0]`` cosine, ``[k, 1]``
        sine, last column the inhomogeneous term, last row zero."""
        K = max(len(self.A), len(self.g), 1) - 1
        out = np.zeros((K + 1, 2, d + 1, d + 1))
        for part, terms, shape in (("A", self.A, (d, d)), ("g", self.g, (d,))):
            for k, term in enumerate(terms):
                if term is None:
                    continue
                pair = term if (k > 0 and isinstance(term, tuple)) else (term, None)
                if k > 0 and isinstance(term, tuple) and len(term) != 2:
                    raise ValueError(f"{where}: {part}[{k}] must be (cos, sin), got {len(term)} "
                                     "entries")
                for j, c in enumerate(pair):
                    if c is None:
                        continue
                    arr = np.asarray(c, dtype=float)
                    if arr.shape != shape:
                        raise ValueError(f"{where}: {part}[{k}] must have shape {shape}, got "
                                         f"{arr.shape}")
                    if not np.all(np.isfinite(arr)):
                        raise ValueError(f"{where}: {part}[{k}] must be finite, got {arr.tolist()}")
                    if part == "A":
                        out[k, j, :d, :d] = arr
                    else:
                        out[k, j, :d, d] = arr
        return out


@dataclass(frozen=True, eq=False)
class Description:
    """A model's plain-array description, the input of every compiled kernel.

    normals (m, d), offsets (m,): surfaces; signs (R, m): the reachable regions;
    lookup (2^m,): region index of a sign code (``sum_i [s_i > 0] 2^i``), -1 if unreachable;
    harmonics (R_all, K + 1, 2, d + 1, d + 1): augmented fields of the free regions followed by
    one constrained (sticking) region per reset that allows sticking;
    resets (m, 2): restitution of the reset on (surface, side index 0: from -1, 1: from +1),
    -1 where none; reset_velocity (m,): the coordinate equal to ``n_i . x'``;
    sticking (m, 2, R): the sticking region entered on that stop from each free region (-1:
    none); stick_of (R_all, 4): (surface, kind, base region, other region) of each constrained
    region, surface -1 for a free region; kind 0 / 1: sticking on a stop reached from side
    -1 / +1 (other -1), kind 2: Filippov sliding on the surface between the base region (side
    -1) and the other (side +1); sliding (m, R): the sliding region entered on surface i from
    free region r (-1: the normal component of the field does not jump there, so the surface
    never attracts; -2: it jumps in a way sliding is not supported for, reported as a status
    if the flow ever needs it); slide_projection (n_sliding, d, d): the projection ``P`` of
    each sliding region (in the order of the regions); label_events: the ``(surface,
    direction)`` label counts.

    Constrained regions (sticking and sliding) follow the free ones; each has the field
    ``f_s = P f_base`` of a constant projection ``P``: sticking on ``x[p] = c`` (velocity
    ``x[v]``) zeroes rows p and v; sliding on ``n . x = c`` between regions whose fields jump by
    ``f+ - f- = u phi(x, tau)`` along a constant direction ``u`` with ``n . u != 0`` has
    ``P = I - u n^T / (n . u)``, which is Filippov's convex combination
    ``(1 - alpha) f- + alpha f+``, ``alpha = n.f- / n.(f- - f+)``: ``alpha (f+ - f-) =
    -u (n . f-) / (n . u)``.  ``P u = 0``, so ``P f- = P f+`` and ``n^T P = 0`` (the motion
    stays on the surface).
    """

    d: int
    Omega: float
    normals: np.ndarray
    offsets: np.ndarray
    signs: np.ndarray
    lookup: np.ndarray
    harmonics: np.ndarray
    resets: np.ndarray
    reset_velocity: np.ndarray
    sticking: np.ndarray
    stick_of: np.ndarray
    label_events: tuple
    sliding: np.ndarray | None = None
    slide_projection: np.ndarray | None = None

    @property
    def n_surfaces(self) -> int:
        return self.normals.shape[0]

    @property
    def n_regions(self) -> int:
        return self.signs.shape[0]

    def region_of(self, x) -> int:
        """Region index of state ``x`` (-1 where the model declares none).  A state on a surface
        belongs to its -1 side, or to its +1 side where the model declares no region on the -1
        side (the flow's rule, ``kernels.pwl.flow.region_of``)."""
        s = self.normals @ np.asarray(x, dtype=float) - self.offsets
        code = int(sum(1 << i for i in range(len(s)) if s[i] > 0.0))
        on = [i for i in range(len(s)) if s[i] == 0.0]
        r = int(self.lookup[code])
        if r < 0 and on:
            flips = [code + (1 << i) for i in on] + [code + sum(1 << i for i in on)]
            r = next((int(self.lookup[c]) for c in flips if self.lookup[c] >= 0), -1)
        return r

    def field_at(self, region: int, tau: float) -> np.ndarray:
        """The augmented matrix ``[[A, g], [0, 0]]`` of ``region`` at time ``tau``."""
        h = self.harmonics[region]
        k = np.arange(h.shape[0])[:, None, None]
        return (h[:, 0] * np.cos(k * self.Omega * tau)
                + h[:, 1] * np.sin(k * self.Omega * tau)).sum(axis=0)

    def mean_trace(self, region: int) -> float:
        """The time average of ``tr A`` in ``region`` (the constant harmonic's trace)."""
        return float(np.trace(self.harmonics[region, 0, 0, : self.d, : self.d]))

    def common_trace(self) -> float | None:
        """The mean trace of ``A`` shared by every region of a model without resets and without
        constrained (sticking or sliding) regions, else None.  Then Liouville holds as
        ``det M = exp(tr nT)`` for every n-periodic orbit and the Lyapunov exponents sum to it.
        (An impact multiplies the volume by ``r``; entering a sliding or sticking phase
        projects the state onto the surface, so ``det M = 0`` for an orbit that slides.)"""
        if np.any(self.resets >= 0.0) or np.any(self.stick_of[:, 0] >= 0):
            return None
        tr = {round(self.mean_trace(r), 14) for r in range(self.harmonics.shape[0])}
        return float(tr.pop()) if len(tr) == 1 else None


def _sign_code(signs) -> int:
    return int(sum(1 << i for i, s in enumerate(signs) if s > 0))


def describe(model) -> Description:
    """Validate the surfaces, fields and resets of ``model`` (a ``PiecewiseLinearModel``) and
    return its :class:`Description`."""
    name = type(model).__name__
    d = model.dimension
    surfaces = list(model.surfaces())
    m = len(surfaces)
    if m > 12:
        raise ValueError(f"{name}: at most 12 switching surfaces are supported, got {m}")
    normals = np.zeros((m, d))
    offsets = np.zeros(m)
    for i, s in enumerate(surfaces):
        if not isinstance(s, Surface):
            raise TypeError(f"{name}.surfaces()[{i}] must be a geardyn.models.Surface, got "
                            f"{type(s).__name__}")
        n = np.asarray(s.normal, dtype=float)
        if n.shape != (d,):
            raise ValueError(f"{name}: surface {i} ({s.name!r}) normal must have {d} entries "
                             f"(the state dimension), got shape {n.shape}")
        if not (np.all(np.isfinite(n)) and np.any(n != 0.0)):
            raise ValueError(f"{name}: surface {i} ({s.name!r}) normal must be finite and "
                             f"nonzero, got {n.tolist()}")
        normals[i] = n
        offsets[i] = as_real(s.offset, f"{name}: surface {i} offset")
    signs, fields = [], []
    for sv in itertools.product((-1, 1), repeat=m):
        f = model.field(tuple(sv))
        if f is None:
            continue
        if not isinstance(f, LinearField):
            raise TypeError(f"{name}.field({sv}) must return a LinearField or None, got "
                            f"{type(f).__name__}")
        signs.append(sv)
        fields.append(f.harmonics(d, f"{name}.field({sv})"))
    if not fields:
        raise ValueError(f"{name}: field() returns None for every region; at least one region "
                         "must be reachable")
    lookup = np.full(1 << m, -1, dtype=np.int64)
    for r, sv in enumerate(signs):
        lookup[_sign_code(sv)] = r
    resets = np.full((m, 2), -1.0)
    reset_velocity = np.full(m, -1, dtype=np.int64)
    stick_fields = []
    for j, rs in enumerate(model.resets()):
        if not isinstance(rs, Reset):
            raise TypeError(f"{name}.resets()[{j}] must be a geardyn.models.Reset, got "
                            f"{type(rs).__name__}")
        if not (isinstance(rs.surface, int) and 0 <= rs.surface < m):
            raise ValueError(f"{name}: reset {j} names surface {rs.surface!r}; surfaces are "
                             f"0..{m - 1}")
        if rs.side not in (-1, 1):
            raise ValueError(f"{name}: reset {j} side must be -1 or +1, got {rs.side!r}")
        e = as_real(rs.restitution, f"{name}: reset {j} restitution")
        if not 0.0 <= e <= 1.0:
            raise ValueError(f"{name}: reset {j} restitution = {e!r} violates 0 <= r <= 1 "
                             "(r < 0 or r > 1 does not map the surface into the allowed side)")
        i = rs.surface
        col = 0 if rs.side < 0 else 1
        if resets[i, col] >= 0.0:
            raise ValueError(f"{name}: two resets on surface {i} from side {rs.side}")
        # the surface must be a position coordinate and its rate n.x' one state coordinate (a
        # velocity) in every region
        pos = np.flatnonzero(normals[i])
        if len(pos) != 1 or normals[i, pos[0]] != 1.0:
            raise ValueError(f"{name}: reset {j} on surface {i}: an impact surface must be "
                             f"x[k] = c for one coordinate k (unit normal), got normal "
                             f"{normals[i].tolist()}")
        v = _velocity_index(fields, normals[i], d)
        if v < 0:
            raise ValueError(f"{name}: reset {j} on surface {i}: the surface rate n.x' must equal "
                             "one state coordinate (a velocity) with no time dependence in every "
                             "region, so that the impact law can reverse it")
        resets[i, col] = e
        reset_velocity[i] = v
        if rs.sticking:
            # constrained field: the stop's position and normal velocity stay fixed
            base_regions = [r for r, sv in enumerate(signs) if sv[i] == rs.side]
            if not base_regions:
                raise ValueError(f"{name}: reset {j} on surface {i} from side {rs.side}: no "
                                 "region on that side")
            for r in base_regions:
                hc = fields[r].copy()
                hc[:, :, pos[0], :] = 0.0
                hc[:, :, v, :] = 0.0
                stick_fields.append((i, col, r, hc))
    # constrained regions follow the free ones: sticking (index R + position in stick_fields),
    # then sliding
    R = len(fields)
    K = max(f.shape[0] for f in fields)
    slide_fields, slide_map = _sliding_regions(name, normals, resets, signs, fields, lookup)
    allf = fields + [sf[3] for sf in stick_fields] + [sf[3] for sf in slide_fields]
    harm = np.zeros((len(allf), K, 2, d + 1, d + 1))
    for r, f in enumerate(allf):
        harm[r, : f.shape[0]] = f
    stick_map = np.full((m, 2, R), -1, dtype=np.int64)
    stick_of = np.full((len(allf), 4), -1, dtype=np.int64)
    stick_of[:R, 2] = np.arange(R)
    for q, (i, col, r, _) in enumerate(stick_fields):
        stick_map[i, col, r] = R + q
        stick_of[R + q, :3] = (i, col, r)
    base = R + len(stick_fields)
    projections = np.zeros((len(slide_fields), d, d))
    for q, (i, rm, rp, _, proj) in enumerate(slide_fields):
        slide_map[i, rm] = slide_map[i, rp] = base + q
        stick_of[base + q] = (i, 2, rm, rp)
        projections[q] = proj
    if model.label_events is None:
        label = tuple((i, -1 if resets[i, 1] >= 0 else 1) if resets[i].max() >= 0 else (i, 1)
                      for i in range(m))
    else:
        label = tuple(model.label_events)
    return Description(d=d, Omega=float(model.Omega), normals=normals, offsets=offsets,
                       signs=np.array(signs, dtype=np.int64).reshape(R, m), lookup=lookup,
                       harmonics=harm, resets=resets, reset_velocity=reset_velocity,
                       sticking=stick_map, stick_of=stick_of, label_events=label,
                       sliding=slide_map, slide_projection=projections)


#: relative tolerance of the rank-one test of a field jump (``_sliding_regions``)
JUMP_RANK_TOL = 1e-12


def _sliding_regions(name, normals, resets, signs, fields, lookup):
    """The Filippov sliding regions of a model: ``(slide_fields, slide_map)``, each entry of
    ``slide_fields`` ``(surface, r-, r+, harmonics, P)``.

    For every surface i without an impact law and every pair of declared regions ``r-``,
    ``r+`` that differ only in the sign of i, the jump of the augmented fields
    ``D = H+ - H-`` (every harmonic, cosine and sine, matrix and inhomogeneous columns) is
    examined.  When ``n_i . D = 0`` the normal component of the field does not jump: on the
    surface both sides have the same normal rate, the surface never attracts, and no sliding
    region is built (``slide_map`` -1).  When the columns of ``D`` all lie along one direction
    ``u`` (rank one, singular values beyond the first below ``JUMP_RANK_TOL`` of the first) with
    ``n_i . u != 0``, the sliding field is ``P f-`` with ``P = I - u n_i^T / (n_i . u)`` (see
    :class:`Description`) and the region is built; dry friction, friction clutches and
    dampers have such jumps (the friction force jumps by ``2 mu N`` along a fixed direction).
    Otherwise sliding is not supported on that surface: ``slide_map`` is -2 and the flow
    reports a status if a trajectory ever needs to slide there."""
    m, d = normals.shape
    R = len(fields)
    slide_map = np.full((m, R), -1, dtype=np.int64)
    out = []
    for i in range(m):
        if resets[i].max() >= 0.0:
            continue
        for rm, sv in enumerate(signs):
            if sv[i] > 0:
                continue
            code = _sign_code(sv) + (1 << i)
            rp = int(lookup[code])
            if rp < 0:
                continue
            hm, hp = fields[rm], fields[rp]
            K = max(hm.shape[0], hp.shape[0])
            jump = np.zeros((K, 2, d + 1, d + 1))
            jump[: hp.shape[0]] += hp
            jump[: hm.shape[0]] -= hm
            cols = jump[:, :, :d, :].transpose(2, 0, 1, 3).reshape(d, -1)
            n = normals[i]
            if not np.any(n @ cols != 0.0):
                continue
            left, sv_, _ = np.linalg.svd(cols, full_matrices=False)
            u = left[:, 0]
            if sv_.size > 1 and sv_[1] > JUMP_RANK_TOL * sv_[0] or abs(n @ u) <= \
                    JUMP_RANK_TOL * np.linalg.norm(n):
                slide_map[i, rm] = slide_map[i, rp] = -2
                continue
            proj = np.eye(d) - np.outer(u, n) / (n @ u)
            # exact where the jump is along a coordinate axis and the normal is that axis
            axis = np.flatnonzero(np.abs(u) > JUMP_RANK_TOL * np.abs(u).max())
            if len(axis) == 1 and np.count_nonzero(n) == 1 and n[axis[0]] != 0.0:
                proj = np.eye(d)
                proj[axis[0], axis[0]] = 0.0
            hs = hm.copy()
            hs[:, :, :d, :] = np.einsum("ab,kcbj->kcaj", proj, hm[:, :, :d, :])
            out.append((i, rm, rp, hs, proj))
    return out, slide_map


def _velocity_index(fields, normal, d) -> int:
    """The coordinate j with ``n.A(tau) = e_j^T`` and ``n.g = 0`` in every region, or -1."""
    j_found = -1
    for h in fields:
        row = np.einsum("i,kcij->kcj", normal, h[:, :, :d, :])  # (K+1, 2, d+1)
        if np.any(row[1:] != 0.0) or np.any(row[0, 1] != 0.0) or row[0, 0, d] != 0.0:
            return -1
        r0 = row[0, 0, :d]
        nz = np.flatnonzero(r0)
        if len(nz) != 1 or r0[nz[0]] != 1.0:
            return -1
        if j_found >= 0 and nz[0] != j_found:
            return -1
        j_found = int(nz[0])
    return j_found

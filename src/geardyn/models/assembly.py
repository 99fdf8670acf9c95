"""The numeric assembly of a mechanical system: parts, validation, surfaces, regions, fields.

With n coordinates ``q`` and velocities ``v = q'`` (state ``x = (q_1..q_n, v_1..v_n)``, dimension
2n), :func:`assemble` turns

    M q'' + C q' + K(tau) q + sum_e f_e(q, q', tau) = F(tau),
    K(tau) = K + sum_h a_h K_h cos(j_h Omega tau + phi_h)         (``Modulation`` terms),
    F(tau) = sum_f a_f d_f cos(j_f Omega tau + phi_f)              (``Force`` terms),

into the parts of a :class:`~geardyn.models.base.PiecewiseLinearModel` (an :class:`Assembly`):
its switching surfaces, the field ``x' = A_r(tau) x + g_r(tau)`` of every region
(``A = [[0, I], [-M^-1 K_r, -M^-1 C_r]]``, ``g = [0, M^-1 F_r]``, the phased harmonics expanded
exactly into cosine and sine terms: ``a cos(j Omega tau + phi) = a cos(phi) cos(j Omega tau) -
a sin(phi) sin(j Omega tau)``), ``None`` for the regions no motion can reach, and the impact
laws.  The elements act on a linear
combination ``s = c . q`` of the coordinates (``c`` the element's *direction*) with the
generalised force ``f_e = c F_e``:

``Clearance(direction, gap, stiffness, damping=0, modulation=())``
    a dead zone (backlash) of half-width ``gap >= 0``: ``F_e = k(tau) (s - gap)`` for
    ``s > gap``, ``k(tau) (s + gap)`` for ``s <= -gap``, 0 between, ``k(tau) = stiffness (1 +
    sum_j chi_j cos(j Omega tau + psi_j))`` with ``modulation = ((chi_1, psi_1), ...)``
    (``sum |chi_j| < 1``), plus ``damping c . q'`` in contact; surfaces ``c . q = +-gap``.
``Spring(direction, position, stiffness, side=+1, damping=0)``
    a one-sided spring (soft stop): ``F_e = stiffness (s - position) + damping c . q'`` while
    ``side (s - position) > 0``; surface ``c . q = position``.
``Stop(direction, position, restitution, side=+1)``
    a rigid stop that keeps ``side (s - position) <= 0``: reaching it, the rate ``s'`` is
    reversed and multiplied by ``0 <= restitution <= 1`` (a :class:`Reset`; accumulating impacts
    end in sticking on the stop); ``direction`` must be one coordinate (``c = a e_k``) whose
    inertia is decoupled (``M[k, j] = 0`` for ``j != k``), so that the impact changes that
    velocity only.  The regions beyond it are unreachable (``None``).
``Friction(direction, mu, normal=1)`` and ``Clutch(direction, capacity)``
    Coulomb friction on the rate ``s' = c . q'``: ``F_e = L sign(s')`` with the friction level
    ``L = mu * normal`` (``mu, normal >= 0``) or ``L = capacity >= 0`` (a friction clutch or
    damper); surface ``c . q' = 0`` (a state on it belongs to the side ``s' <= 0``: the field
    jumps by ``2 L M^-1 c`` across it).  Motion that sticks or slides along the surface is
    Filippov sliding, handled by the generic flow where it supports it.

Forcing and parametric stiffness terms: ``Force(direction, amplitude, order=1, phase=0)``
(order 0: the constant force ``amplitude d``, no phase) and ``Modulation(matrix, amplitude=1,
order=1, phase=0)`` (``order >= 1``).

The model classes and the parameter naming are in :mod:`geardyn.models.mechanical`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._checks import as_real
from .assembly_checks import (
    as_direction,
    as_int,
    as_matrix,
    as_sequence,
    check_mass,
    force_order,
    modulation_pairs,
    state_names,
)
from .base import LinearField, Reset, Surface

__all__ = ["ELEMENTS", "KINDS", "Assembly", "Clearance", "Clutch", "Force", "Friction",
           "Modulation", "Spring", "Stop", "assemble"]


# -- the parts ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Force:
    """Forcing ``amplitude * direction * cos(order Omega tau + phase)`` (order 0: constant)."""

    direction: object
    amplitude: object
    order: int = 1
    phase: object = 0.0

    scalars = ("amplitude", "phase")


@dataclass(frozen=True)
class Modulation:
    """Parametric stiffness ``amplitude * matrix * cos(order Omega tau + phase)`` added to K."""

    matrix: object
    amplitude: object = 1.0
    order: int = 1
    phase: object = 0.0

    scalars = ("amplitude", "phase")


@dataclass(frozen=True)
class Clearance:
    """A dead zone (backlash) on ``c . q`` (see the module docstring)."""

    direction: object
    gap: object
    stiffness: object = 1.0
    damping: object = 0.0
    modulation: tuple = ()

    scalars = ("gap", "stiffness", "damping")


@dataclass(frozen=True)
class Spring:
    """A one-sided spring (soft stop) on ``c . q``, engaged where ``side (c.q - position) > 0``."""

    direction: object
    position: object
    stiffness: object
    side: int = 1
    damping: object = 0.0

    scalars = ("position", "stiffness", "damping")


@dataclass(frozen=True)
class Stop:
    """A rigid stop with restitution keeping ``side (c.q - position) <= 0``."""

    direction: object
    position: object
    restitution: object
    side: int = 1

    scalars = ("position", "restitution")


@dataclass(frozen=True)
class Friction:
    """Coulomb friction ``mu * normal * sign(c . q')`` on the direction ``c``."""

    direction: object
    mu: object
    normal: object = 1.0

    scalars = ("mu", "normal")


@dataclass(frozen=True)
class Clutch:
    """A dry-friction clutch or damper: ``capacity * sign(c . q')`` on the direction ``c``."""

    direction: object
    capacity: object

    scalars = ("capacity",)


ELEMENTS = (Clearance, Spring, Stop, Friction, Clutch)
KINDS = {cls.__name__: cls for cls in (*ELEMENTS, Force, Modulation)}

#: the rules on the scalars: (attribute, predicate, rule text) per kind
RULES = {
    "Clearance": (("gap", lambda v: v >= 0.0, "gap >= 0"),
                  ("stiffness", lambda v: v >= 0.0, "stiffness >= 0"),
                  ("damping", lambda v: v >= 0.0, "damping >= 0")),
    "Spring": (("stiffness", lambda v: v >= 0.0, "stiffness >= 0"),
               ("damping", lambda v: v >= 0.0, "damping >= 0")),
    "Stop": (("restitution", lambda v: 0.0 <= v <= 1.0, "0 <= restitution <= 1"),),
    "Friction": (("mu", lambda v: v >= 0.0, "friction coefficient mu >= 0"),
                 ("normal", lambda v: v >= 0.0, "normal force >= 0")),
    "Clutch": (("capacity", lambda v: v >= 0.0, "capacity >= 0"),),
}


def scalar_slots(part) -> list[tuple[str, object]]:
    """``(attribute, value)`` of every scalar of ``part`` (modulation pairs as chiJ / psiJ)."""
    out = [(a, getattr(part, a)) for a in part.scalars
           if not (isinstance(part, Force) and a == "phase" and part.order == 0)]
    if isinstance(part, Clearance):
        for j, pair in enumerate(part.modulation, start=1):
            out += [(f"chi{j}", pair[0]), (f"psi{j}", pair[1])]
    return out


def _combination(c, coords) -> str:
    terms = []
    for a, name in zip(c, coords, strict=True):
        if a == 0.0:
            continue
        mag = "" if abs(a) == 1.0 else f"{abs(a):g} "
        terms.append(("- " if a < 0 else "+ ") + mag + name)
    text = " ".join(terms)
    return text[2:] if text.startswith("+ ") else "-" + text[2:]


# -- the numeric assembly -------------------------------------------------------------------------
class Assembly:
    """The surfaces, fields and impact laws of a mechanical system with numeric values.

    Built by :func:`assemble`; ``field(signs)`` is the ``LinearField`` of a region (``None``
    where it is unreachable), ``surfaces``, ``resets`` and ``label_events`` are the model
    contract's (labels count entries into contact, engagements, impacts and reversals of
    friction rates from negative to positive).
    """

    def __init__(self, n, names, M, C, K, modulations, forces, elements):
        self.n = n
        self.state_names = names
        self.dimension = 2 * n
        self.M, self.C, self.K = M, C, K
        self.modulations, self.forces, self.elements = modulations, forces, elements
        self._diagonal = bool(np.all(M == np.diag(np.diag(M))))
        self.surfaces, self.resets, self.label_events = [], [], []
        self._owner = []        # per surface: (element index, role)
        self._allowed = {}      # stop surfaces: the side the motion lives on
        coords = names[:n]
        for el in elements:
            el["c"] = np.asarray(el["c"], dtype=float)
        for e, el in enumerate(elements):
            i = len(self.surfaces)
            expr = _combination(el["c"], coords)
            kind = el["kind"]
            on_q = tuple(float(a) for a in el["c"]) + (0.0,) * n   # the normal of c . q
            if kind == "Clearance":
                g = el["gap"]
                self.surfaces += [Surface(on_q, g, f"clearance {expr} = {g:g}"),
                                  Surface(on_q, -g, f"clearance {expr} = {-g:g}")]
                self._owner += [(e, +1), (e, -1)]
                self.label_events += [(i, 1), (i + 1, -1)]
            elif kind in ("Spring", "Stop"):
                p = el["position"]
                self.surfaces.append(Surface(on_q, p, f"{kind.lower()} {expr} = {p:g}"))
                self._owner.append((e, el["side"]))
                self.label_events.append((i, el["side"]))
                if kind == "Stop":
                    self._allowed[i] = -el["side"]
                    self.resets.append(Reset(i, -el["side"], el["restitution"]))
            else:
                rate = _combination(el["c"], names[n:])
                self.surfaces.append(Surface(on_q[n:] + on_q[:n], 0.0,
                                             f"{kind.lower()} {rate} = 0"))
                self._owner.append((e, 0))
                self.label_events.append((i, 1))
        self.label_events = tuple(self.label_events)
        self._groups = _parallel_groups([np.asarray(s.normal, dtype=float)
                                         for s in self.surfaces])
        self.max_order = max([1] + [t[0] for t in modulations] + [t[0] for t in forces]
                             + [len(el.get("modulation", ())) for el in elements])

    def _solve(self, X):
        """``M^-1 X`` (a row division for a diagonal M, exact for unit masses)."""
        if self._diagonal:
            return X / np.diag(self.M).reshape((self.n,) + (1,) * (X.ndim - 1))
        return np.linalg.solve(self.M, X)

    # -- regions --------------------------------------------------------------------------------
    def reachable(self, signs) -> bool:
        """Whether the region ``signs`` meets the allowed side of every rigid stop and is not
        empty: exactly for surfaces with parallel normals (intervals of one coordinate
        combination, strict on the +1 side, closed on the -1 side); where the normal
        directions are linearly dependent, also by a linear program (None only where the
        region is empty by a margin, so a region is never refused by rounding)."""
        if any(signs[i] != side for i, side in self._allowed.items()):
            return False
        groups, independent = self._groups
        for members in groups:
            lo, lo_strict, hi, hi_strict = -math.inf, False, math.inf, False
            for i, scale in members:
                c = self.surfaces[i].offset / scale
                plus = signs[i] > 0
                if (scale > 0) == plus:   # s > c (strict) or s >= c (closed)
                    if c > lo or (c == lo and plus):
                        lo, lo_strict = c, plus
                else:                     # s <= c (closed) or s < c (strict)
                    if c < hi or (c == hi and plus):
                        hi, hi_strict = c, plus
            if not (lo < hi or (lo == hi and not (lo_strict or hi_strict))):
                return False
        return independent or _feasible(self.surfaces, signs)

    def field(self, signs, friction: bool = True) -> LinearField | None:
        """The field of the region ``signs`` (``friction=False``: without friction forces)."""
        if not self.reachable(signs):
            return None
        n, J = self.n, self.max_order
        Kc = np.zeros((J + 1, n, n))
        Ks = np.zeros((J + 1, n, n))
        Fc = np.zeros((J + 1, n))
        Fs = np.zeros((J + 1, n))
        Kc[0] = self.K
        Cr = self.C.copy()
        for j, mat, a, phi in self.modulations:
            Kc[j] += a * math.cos(phi) * mat
            Ks[j] -= a * math.sin(phi) * mat
        for j, d, a, phi in self.forces:
            Fc[j] += a * math.cos(phi) * d
            Fs[j] -= a * math.sin(phi) * d
        for i, (e, role) in enumerate(self._owner):
            el = self.elements[e]
            c = el["c"]
            cc = np.outer(c, c)
            kind = el["kind"]
            if kind == "Clearance":
                if role < 0 and signs[i - 1] > 0:
                    continue   # counted with the + surface
                contact = signs[i] > 0 if role > 0 else signs[i] < 0
                if not contact:
                    continue
                e0 = el["gap"] if role > 0 else -el["gap"]
                k = el["stiffness"]
                Kc[0] += k * cc
                Fc[0] += k * e0 * c
                for j, (chi, psi) in enumerate(el["modulation"], start=1):
                    Kc[j] += k * chi * math.cos(psi) * cc
                    Ks[j] -= k * chi * math.sin(psi) * cc
                    Fc[j] += k * e0 * chi * math.cos(psi) * c
                    Fs[j] -= k * e0 * chi * math.sin(psi) * c
                Cr += el["damping"] * cc
            elif kind == "Spring":
                if signs[i] == el["side"]:
                    Kc[0] += el["stiffness"] * cc
                    Fc[0] += el["stiffness"] * el["position"] * c
                    Cr += el["damping"] * cc
            elif kind in ("Friction", "Clutch") and friction:
                Fc[0] -= (1.0 if signs[i] > 0 else -1.0) * el["level"] * c
        zero = np.zeros((n, n))
        eye = np.eye(n)

        def block(kmat, cmat):
            return np.block([[zero, eye if cmat is not None else zero],
                             [-self._solve(kmat), -self._solve(cmat) if cmat is not None
                              else zero]])

        def vec(f):
            return np.concatenate([np.zeros(n), self._solve(f)])

        A = [block(Kc[0], Cr)] + [(block(Kc[j], None), block(Ks[j], None))
                                  for j in range(1, J + 1)]
        g = [vec(Fc[0])] + [(vec(Fc[j]), vec(Fs[j])) for j in range(1, J + 1)]
        return LinearField(A=A, g=g)


def _parallel_groups(normals):
    """Surfaces grouped by parallel normals: ``([[(i, scale), ...], ...], independent)`` with
    ``normal_i = scale * u`` for the group's direction ``u`` (its first nonzero entry 1), and
    whether the groups' directions are linearly independent."""
    groups, dirs = [], []
    for i, nrm in enumerate(normals):
        k = int(np.flatnonzero(nrm)[0])
        u = nrm / nrm[k]
        for g, dvec in zip(groups, dirs, strict=True):
            if np.array_equal(dvec, u):
                g.append((i, float(nrm[k])))
                break
        else:
            groups.append([(i, float(nrm[k]))])
            dirs.append(u)
    independent = not dirs or np.linalg.matrix_rank(np.array(dirs)) == len(dirs)
    return groups, bool(independent)


def _feasible(surfaces, signs) -> bool:
    """Whether ``{x: n_i.x > c_i (s_i = +1), n_i.x <= c_i (s_i = -1)}`` may be nonempty: the
    largest common slack ``t`` (unit normals, ``t <= 1``) is not below ``-1e-9 (1 + max|c|)``."""
    from scipy.optimize import linprog

    rows, lim = [], []
    for s, sg in zip(surfaces, signs, strict=True):
        nrm = np.asarray(s.normal, dtype=float)
        size = float(np.linalg.norm(nrm))
        u, c = nrm / size, s.offset / size
        if sg > 0:   # u.x - c >= t  ->  -u.x + t <= -c
            rows.append(np.append(-u, 1.0))
            lim.append(-c)
        else:        # u.x - c <= 0  (t free of it)
            rows.append(np.append(u, 0.0))
            lim.append(c)
    d = len(rows[0]) - 1
    obj = np.zeros(d + 1)
    obj[-1] = -1.0
    bounds = [(None, None)] * d + [(None, 1.0)]
    res = linprog(obj, A_ub=np.array(rows), b_ub=np.array(lim), bounds=bounds, method="highs")
    if res.status == 2:
        return False
    scale = 1.0 + max(abs(s.offset) / float(np.linalg.norm(s.normal)) for s in surfaces)
    return not (res.status == 0 and -res.fun < -1e-9 * scale)


def assemble(M, C, K, *, forcing=(), stiffness=(), elements=(), names=None,
             labels=None, owner: str = "mechanical model") -> Assembly:
    """Validate a mechanical system with numeric scalars and return its :class:`Assembly`.

    Parameters
    ----------
    M, C, K : (n, n) array_like
        Mass (symmetric positive definite), damping and stiffness matrices.
    forcing : sequence of Force
    stiffness : sequence of Modulation
    elements : sequence of Clearance, Spring, Stop, Friction or Clutch
    names : sequence of str, optional
        n coordinate names (velocities ``<name>_dot``) or 2n state names; default
        ``q1..qn, v1..vn``.
    labels : dict, optional
        ``{(where, attribute): parameter name}`` for the error messages.
    owner : str
        The model's name in the error messages.

    Returns
    -------
    Assembly

    Raises
    ------
    ValueError, TypeError
        Naming the matrix, element or parameter and the rule it violates.
    """
    labels = labels or {}
    M = as_matrix(M, None, f"{owner}: M")
    n = M.shape[0]
    check_mass(M, f"{owner}: M")
    C = as_matrix(C, n, f"{owner}: C")
    K = as_matrix(K, n, f"{owner}: K")
    names = state_names(names, n, owner)
    coords, vels = names[:n], names[n:]

    def value(part, where, attr, raw):
        label = labels.get((where, attr))
        text = f"{owner}: {where} {type(part).__name__}.{attr}" if not label else \
            f"{owner}.{label} ({where} {type(part).__name__}.{attr})"
        return as_real(raw, text), text

    def checked(part, where):
        vals = {}
        texts = {}
        for attr, raw in scalar_slots(part):
            vals[attr], texts[attr] = value(part, where, attr, raw)
        for attr, ok, rule in RULES.get(type(part).__name__, ()):
            if not ok(vals[attr]):
                raise ValueError(f"{texts[attr]} = {vals[attr]!r} violates the rule {rule}")
        return vals

    modulations, forces, elems = [], [], []
    for j, part in enumerate(as_sequence(stiffness, f"{owner}: stiffness")):
        where = f"stiffness[{j}]"
        if not isinstance(part, Modulation):
            raise TypeError(f"{owner}: {where} must be a geardyn.models.mechanical.Modulation, "
                            f"got {type(part).__name__} {part!r}")
        vals = checked(part, where)
        order = as_int(part.order, f"{owner}: {where} Modulation.order", minimum=1)
        modulations.append((order, as_matrix(part.matrix, n, f"{owner}: {where} matrix"),
                            vals["amplitude"], vals["phase"]))
    for j, part in enumerate(as_sequence(forcing, f"{owner}: forcing")):
        where = f"forcing[{j}]"
        if not isinstance(part, Force):
            raise TypeError(f"{owner}: {where} must be a geardyn.models.mechanical.Force, got "
                            f"{type(part).__name__} {part!r}")
        order = force_order(part, f"{owner}: {where}")
        vals = checked(part, where)
        forces.append((order, as_direction(part.direction, coords, vels,
                                         f"{owner}: {where} Force.direction"),
                       vals["amplitude"], vals.get("phase", 0.0)))
    for j, part in enumerate(as_sequence(elements, f"{owner}: elements")):
        where = f"elements[{j}]"
        if not isinstance(part, ELEMENTS):
            raise TypeError(f"{owner}: {where} has an unknown element kind "
                            f"{type(part).__name__} ({part!r}); elements are "
                            f"{', '.join(c.__name__ for c in ELEMENTS)}")
        kind = type(part).__name__
        if isinstance(part, Clearance):
            modulation_pairs(part.modulation, f"{owner}: {where} Clearance.modulation")
        vals = checked(part, where)
        c = as_direction(part.direction, coords, vels, f"{owner}: {where} {kind}.direction")
        el = _element_entry(part, vals, c, M, coords, f"{owner}: {where}")
        elems.append(el)
    m = sum(2 if el["kind"] == "Clearance" else 1 for el in elems)
    if m > 12:
        raise ValueError(f"{owner}: the elements make {m} switching surfaces; at most 12 are "
                         "supported")
    return Assembly(n, names, M, C, K, modulations, forces, elems)


def _element_entry(part, vals: dict, c: np.ndarray, M: np.ndarray, coords: tuple,
                   where: str) -> dict:
    """The numeric entry of one element: its kind, direction ``c`` and checked scalars
    ``vals``, with the Clearance's modulation pairs (``sum |chi_j| < 1``), the side of a Spring
    or Stop, a Stop's direction normalised to ``e_k`` (position and side scaled by ``a`` of
    ``c = a e_k``, the inertia of ``q_k`` decoupled) and the friction level ``L``."""
    kind = type(part).__name__
    el = {"kind": kind, "c": c, **vals}
    if kind == "Clearance":
        mod = [(vals[f"chi{k}"], vals[f"psi{k}"]) for k in range(1, len(part.modulation) + 1)]
        total = sum(abs(chi) for chi, _ in mod)
        if total >= 1.0:
            raise ValueError(f"{where} Clearance.modulation: sum of |chi_j| = {total} violates "
                             f"the rule sum |chi_j| < 1 (the stiffness must stay positive)")
        el["modulation"] = mod
    elif kind in ("Spring", "Stop"):
        el["side"] = as_int(part.side, f"{where} {kind}.side", allowed=(-1, 1))
        if kind == "Stop":
            nz = np.flatnonzero(c)
            if len(nz) != 1:
                raise ValueError(f"{where} Stop.direction = {c.tolist()} must be one "
                                 "coordinate (c = a e_k): the impact law reverses one velocity")
            k = int(nz[0])
            if np.any(np.delete(M[k], k) != 0.0):
                raise ValueError(f"{where} Stop on coordinate {coords[k]!r}: its inertia is "
                                 f"coupled (M[{k}] = {M[k].tolist()}); the impact law reverses "
                                 f"that velocity alone, which needs M[{k}, j] = 0 for j != {k}")
            a = c[k]
            el["c"] = np.zeros(len(c))
            el["c"][k] = 1.0
            el["position"] = vals["position"] / a
            if a < 0:
                el["side"] = -el["side"]
    elif kind == "Friction":
        el["level"] = vals["mu"] * vals["normal"]
    elif kind == "Clutch":
        el["level"] = vals["capacity"]
    return el

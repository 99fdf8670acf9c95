"""The model interface: forced piecewise-linear systems with switching surfaces and impact laws.

The extension contract
----------------------
A model is a frozen dataclass deriving from :class:`PiecewiseLinearModel`.  Its dataclass fields
are its named scalar parameters (one of them ``Omega``, the forcing frequency; the period is
``T = 2 pi / Omega`` and the stroboscopic section is ``tau = 0 mod T``).  It declares:

``dimension`` (class attribute)
    the state dimension d; ``state_names`` (class attribute) names the d coordinates.
``rules`` (class attribute, optional)
    ``{field: (predicate, "rule text")}``: checked at construction and by ``replace``.
``surfaces(self) -> list[Surface]``
    the switching surfaces ``n_i^T x = c_i``.  A region is a sign vector ``s`` in
    ``{-1, +1}^m`` (``+1``: ``n_i^T x > c_i``; a state exactly on a surface belongs to the
    ``-1`` side).
``field(self, signs) -> LinearField | None``
    in the region ``signs`` the linear time-periodic field ``x' = A(tau) x + g(tau)``, ``A`` and
    ``g`` trigonometric polynomials in ``Omega tau``; ``None`` for a region the model never
    reaches (reaching it is reported as a status, never integrated).
``resets(self) -> list[Reset]`` (optional)
    impact laws: on reaching surface i from the side ``side`` the normal velocity is reversed
    and multiplied by the restitution coefficient; accumulating impacts (complete chatter) end
    in sticking on the stop while the applied force presses into it.
``label_events`` (class attribute, optional)
    the ``(surface, direction)`` crossings counted in the orbit label ``n-c1-c2-...``
    (direction +1: ``n^T x`` increases); default: every reset and every crossing into a
    region of higher sign.
``static_equilibrium`` (property, optional)
    the rest state (the default start state of the command line and of ``run_up``); default:
    the rest point of the mean (zeroth-harmonic) field in the region that contains it, or the
    state sticking on a stop that the mean normal acceleration presses into, see
    :attr:`PiecewiseLinearModel.static_equilibrium`.

Nothing else is needed: tables, kernels, shooting, Lyapunov exponents and the reference solver
are built from this description (:meth:`PiecewiseLinearModel.description`).  A new model is one
small file; see ``docs/models.md`` for a model written from scratch.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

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


class PiecewiseLinearModel:
    """Base class of every geardyn model (see the module docstring for the contract).

    A model is a frozen dataclass whose ``float`` fields are its parameters (``Omega`` among
    them); it declares its switching surfaces, the linear field of each region and its resets,
    and every analysis of geardyn runs on it.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> import numpy as np
    >>> from geardyn.models import LinearField, PiecewiseLinearModel, Surface
    >>> @dataclass(frozen=True)
    ... class SoftStop(PiecewiseLinearModel):
    ...     # y'' + c y' + y + k H(y - gap) (y - gap) = cos(Omega tau)
    ...     c: float = 0.1
    ...     k: float = 20.0
    ...     gap: float = 0.63
    ...     Omega: float = 0.8
    ...     dimension = 2
    ...     state_names = ("y", "v")
    ...     def surfaces(self):
    ...         return [Surface((1.0, 0.0), self.gap, "stop y = gap")]
    ...     def field(self, signs):
    ...         k = 1.0 + (self.k if signs[0] > 0 else 0.0)
    ...         g0 = self.k * self.gap if signs[0] > 0 else 0.0
    ...         return LinearField(A=[np.array([[0.0, 1.0], [-k, -self.c]])],
    ...                            g=[np.array([0.0, g0]), (np.array([0.0, 1.0]), np.zeros(2))])
    >>> import geardyn
    >>> orb = geardyn.shoot(SoftStop(), [0.5, 0.0])
    >>> orb.converged, orb.stable
    (True, True)
    """

    dimension: ClassVar[int] = 0
    state_names: ClassVar[tuple] = ()
    rules: ClassVar[dict] = {}
    label_events: ClassVar[tuple | None] = None
    #: named parameter presets: ``name -> {parameter: value}`` applied over the defaults
    #: (e.g. the gear pair's ``"seed_study"``); see :meth:`preset`
    PRESETS: ClassVar[dict] = {}
    #: the preset a study file or the command line uses when it names the model alone
    #: (``None``: the plain defaults)
    DEFAULT_PRESET: ClassVar[str | None] = None

    # -- the contract ---------------------------------------------------------------------------
    def surfaces(self) -> list[Surface]:
        raise NotImplementedError

    def field(self, signs: tuple) -> LinearField | None:
        raise NotImplementedError

    def resets(self) -> list[Reset]:
        return []

    # -- parameters -----------------------------------------------------------------------------
    def __post_init__(self):
        name = type(self).__name__
        params = getattr(type(self), "__dataclass_params__", None)
        if not dataclasses.is_dataclass(self) or not params.frozen:
            raise TypeError(f"{name} must be a frozen dataclass (@dataclass(frozen=True)): the "
                            "analyses hash and cache models by their parameters, so a model "
                            "must be immutable; change parameters with model.replace(...)")
        if "Omega" not in self.parameters:
            raise TypeError(f"{name} must have a parameter 'Omega' (the forcing frequency)")
        for f in self.parameters:
            v = as_real(getattr(self, f), f"{name}.{f}")
            object.__setattr__(self, f, v)
        if not self.Omega > 0.0:
            raise ValueError(f"{name}.Omega = {self.Omega!r} violates the rule Omega > 0")
        for f, (ok, rule) in self.rules.items():
            v = getattr(self, f)
            if not ok(v):
                raise ValueError(f"{name}.{f} = {v!r} violates the rule {rule}")
        if self.dimension < 1 or len(self.state_names) != self.dimension:
            raise TypeError(f"{name}: dimension must be >= 1 with one state name per coordinate, "
                            f"got dimension {self.dimension} and names {self.state_names}")
        _ = self.description  # validates the surfaces, fields and resets at construction

    @property
    def parameters(self) -> tuple:
        """The model's named scalar parameters, in order: its fields annotated ``float``
        (other fields, e.g. tuples of harmonics, are structure the model validates itself)."""
        return tuple(f.name for f in dataclasses.fields(self) if f.type in (float, "float"))

    def replace(self, **changes):
        """A copy with some parameters changed (validated); unknown names raise ``TypeError``."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise TypeError(f"unknown {type(self).__name__} parameter(s) {sorted(unknown)}; "
                            f"parameters are {list(self.parameters)}")
        return dataclasses.replace(self, **changes)

    @classmethod
    def presets(cls) -> tuple[str, ...]:
        """The names of the model's parameter presets (:attr:`PRESETS`), in order.

        Examples
        --------
        >>> from geardyn import GearModel
        >>> from geardyn.models import TwoClearance
        >>> GearModel.presets(), TwoClearance.presets()
        (('seed_study',), ())
        """
        return tuple(cls.PRESETS)

    @classmethod
    def preset(cls, name: str | None = None, **changes):
        """The model of a named preset, with some parameters changed.

        Parameters
        ----------
        name : str or None
            A name of :meth:`presets`; ``None`` is the model's :attr:`DEFAULT_PRESET` (the
            plain defaults where it has none).
        **changes
            Parameter values applied over the preset (validated like the constructor's).

        Returns
        -------
        PiecewiseLinearModel
            ``cls(**{**PRESETS[name], **changes})``.

        Raises
        ------
        ValueError
            ``name`` is not one of the model's presets.

        Examples
        --------
        >>> from geardyn import GearModel
        >>> m = GearModel.preset("seed_study", Omega=0.61)
        >>> round(m.phi, 6), m.Omega, GearModel.preset() == GearModel.seed_study()
        (3.141593, 0.61, True)
        """
        if name is None:
            name = cls.DEFAULT_PRESET
            if name is None:
                return cls(**changes)
        if name not in cls.PRESETS:
            raise ValueError(f"{cls.__name__} has no preset {name!r}; its presets are "
                             f"{list(cls.PRESETS)}")
        return cls(**{**cls.PRESETS[name], **changes})

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.Omega

    # -- derived quantities (a model may override them) -----------------------------------------
    @property
    def static_equilibrium(self) -> tuple:
        """The rest state of the mean (zeroth-harmonic, i.e. period-averaged) field, over the
        free regions and the constrained (sticking) regions the model declares.

        Free: the state ``x`` with ``A0 x + g0 = 0`` (``A0``, ``g0`` the zeroth harmonics of the
        region's field) in the free region that contains it (its closure: a rest point on a
        surface counts once).

        Sticking (a reset with ``sticking=True`` on the surface ``x[p] = c`` reached from
        ``side``, normal velocity coordinate ``v``, base region ``r`` on that side): the state on
        the stop, ``x[p] = c``, ``x[v] = 0``, with the mean field of ``r`` vanishing in every
        other component and its mean normal acceleration ``a = (A0 x + g0)[v]`` pressing into the
        stop, strictly: ``side * a <= -tol`` (``tol = 1e-10 (1 + max |g0|)``, the rest-point
        tolerance); the state must lie in the closure of ``r``.  ``|a| < tol`` (zero within the
        tolerance) is the degenerate case: the state is then a rest point of the free field on
        the surface, which only the free search counts (or rejects as part of a continuum).
        The flow starts from such a state in the region beside the stop (a state on a surface
        belongs to its -1 side, or to its +1 side where the -1 side is undeclared:
        :meth:`Description.region_of`), impacts at once with zero velocity and sticks.  For the
        impact pair under a mean force ``F > 0`` this is ``(upper, 0)``, for ``F < 0``
        ``(lower, 0)``.

        Exactly one consistent rest point must exist over all these regions.  Raises
        :class:`NoStaticEquilibrium` (a ``ValueError``, and an ``AttributeError`` so that
        ``getattr(model, "static_equilibrium", default)`` falls back) when no region holds one
        (e.g. a free flight under a force without sticking), when the rest points form a
        continuum (the system singular and the set meets its region, e.g. a free flight without
        force), or when several are found (free or sticking, in any combination).  Models with
        a closed form override it (``GearModel``: ``(b + Wm / cos(beta), 0)``, the same
        value)."""
        desc = self.description
        d = self.dimension
        name = type(self).__name__
        found: list[tuple[np.ndarray, str]] = []

        def add(x, where):
            if not any(np.max(np.abs(x - y)) <= 1e-9 * (1.0 + np.max(np.abs(y)))
                       for y, _ in found):
                found.append((x, where))

        for r, sv in enumerate(desc.signs):
            h = desc.harmonics[r, 0, 0]
            x = _isolated_rest_point(self, h[:d, :d], -h[:d, d], sv, np.max(np.abs(h[:d, d])))
            if x is not None:
                add(x, "")
        surfaces = None
        for rq in range(desc.n_regions, desc.harmonics.shape[0]):
            i, col, r = (int(v) for v in desc.stick_of[rq, :3])
            if col == 2:  # sliding regions: no stop, no rest state of their own here
                continue
            side = 1 if col == 1 else -1
            p = int(np.flatnonzero(desc.normals[i])[0])
            v = int(desc.reset_velocity[i])
            h = desc.harmonics[r, 0, 0]
            a0, g0 = h[:d, :d], h[:d, d]
            # x[p] = c, x[v] = 0, (A0 x + g0)_j = 0 for the other coordinates j
            mat, rhs = a0.copy(), -g0.copy()
            mat[p], rhs[p] = 0.0, desc.offsets[i]
            mat[p, p] = 1.0
            mat[v], rhs[v] = 0.0, 0.0
            mat[v, v] = 1.0
            scale = np.max(np.abs(g0))
            tol = 1e-10 * (1.0 + scale)
            # the mean normal acceleration pressing into the stop, strictly: side a <= -tol
            press = (side * a0[v], -side * g0[v] - tol)
            x = _isolated_rest_point(self, mat, rhs, desc.signs[r], scale, press)
            if x is None:
                continue
            surfaces = self.surfaces() if surfaces is None else surfaces
            add(x, f" sticking on surface {i} ({surfaces[i].name})" if surfaces[i].name else
                f" sticking on surface {i}")
        if len(found) != 1:
            what = "no static equilibrium: no region contains the rest point of its mean field" \
                " and no stop holds a sticking one" if not found else \
                "several static equilibria: " + "; ".join(
                    "(" + ", ".join(f"{n} = {v:.12g}" for n, v in zip(self.state_names, x,
                                                                      strict=True)) + ")" + where
                    for x, where in found)
            raise NoStaticEquilibrium(f"{name} has {what}")
        return tuple(float(v) for v in found[0][0])

    # -- the compiled description ---------------------------------------------------------------
    @cached_property
    def description(self) -> Description:
        return describe(self)


class NoStaticEquilibrium(ValueError, AttributeError):
    """The model has no (unique) static equilibrium (see
    :attr:`PiecewiseLinearModel.static_equilibrium`)."""


def _isolated_rest_point(model, mat, rhs, sv, scale, press=None):
    """The solution of ``mat x = rhs`` in the closure of the region with sign vector ``sv``
    (``sv_i (n_i . x - c_i) >= -tol``) and, with ``press = (row, lim)``, with
    ``row . x <= lim``; None if there is none.  Raises :class:`NoStaticEquilibrium` when the
    solutions form a continuum that meets these constraints (``scale``: the size of the
    inhomogeneous term, for the tolerances)."""
    desc = model.description
    d = model.dimension
    rows, lim = -sv[:, None] * desc.normals, -sv * desc.offsets
    u, s, vt = np.linalg.svd(mat)
    rank = int(np.sum(s > 1e-12 * max(s[0], 1.0)))
    x = np.linalg.solve(mat, rhs) if rank == d else \
        vt[:rank].T @ ((u[:, :rank].T @ rhs) / s[:rank])
    if np.max(np.abs(mat @ x - rhs), initial=0.0) > 1e-10 * (1.0 + scale):
        return None  # no rest point
    lim = lim + 1e-10 * (1.0 + np.abs(desc.offsets) + np.max(np.abs(x), initial=0.0))
    if press is not None:
        rows, lim = np.vstack([rows, press[0]]), np.append(lim, press[1])
    if rank < d:
        if _meets(rows @ vt[rank:].T, lim - rows @ x):
            raise NoStaticEquilibrium(
                f"{type(model).__name__}: the rest points of the mean field are not isolated (a "
                f"{d - rank}-dimensional set in region {tuple(int(v) for v in sv)}"
                + (", sticking" if press is not None else "") + "); the model has no unique "
                "static equilibrium")
        return None
    return x if np.all(rows @ x <= lim) else None


def _meets(rows, lim) -> bool:
    """Whether some ``z`` satisfies ``rows @ z <= lim`` (a linear feasibility problem)."""
    if rows.shape[0] == 0:
        return True
    from scipy.optimize import linprog

    res = linprog(np.zeros(rows.shape[1]), A_ub=rows, b_ub=lim, bounds=(None, None),
                  method="highs")
    return res.status == 0


def _sign_code(signs) -> int:
    return int(sum(1 << i for i, s in enumerate(signs) if s > 0))


def describe(model: PiecewiseLinearModel) -> Description:
    """Validate ``model``'s surfaces, fields and resets and return its :class:`Description`."""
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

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
import math
from functools import cached_property
from typing import ClassVar

import numpy as np

from .._checks import as_real
from .description import Description, LinearField, Reset, Surface, describe

__all__ = ["Description", "LinearField", "NoStaticEquilibrium", "PiecewiseLinearModel", "Reset",
           "Surface", "describe"]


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

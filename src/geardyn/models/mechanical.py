"""Mechanical models from mass, damping and stiffness matrices and contact / friction elements.

:func:`mechanical` builds ``M q'' + C q' + K(tau) q + sum_e c_e F_e = F(tau)`` (state ``(q, q')``)
from the parts of :mod:`geardyn.models.assembly` (``Force``, ``Modulation``, ``Clearance``,
``Spring``, ``Stop``, ``Friction``, ``Clutch``; their laws, surfaces and conventions are stated
there) as an ordinary :class:`~geardyn.models.base.PiecewiseLinearModel`;
:class:`MechanicalModel` is the base of such models (the shipped ``CoulombOscillator`` and
``ClutchDrivetrain`` among them).

Parameters
----------
Every scalar of an element or term (gap, stiffness, damping, modulation amplitudes and phases,
position, restitution, mu, normal, capacity, force and modulation amplitudes and phases) is a
named float parameter of the built model, so that ``model.replace(mu=0.4)``,
``continuation(model, "mu", ...)`` and diagrams over it work; ``Omega`` always is one.  A scalar
given as a string names a parameter whose value is in ``mechanical(..., parameters={...})`` (one
name may serve several scalars, e.g. a common gap); a scalar given as a number is a parameter
named after its attribute (``gap``, ``mu``, ``amplitude``, ``phase``, ``chi1``, ``psi1``...),
numbered by its element's position (1, 2, ...) where two scalars would share a name:
``gap1``, ``gap2`` for the gaps of ``elements[0]`` and ``elements[1]`` (``chi1_1``, ``chi1_2``
for their first modulation amplitudes); forcing terms prefix ``force_`` (``force_amplitude2``)
and stiffness terms ``stiffness_`` when numbered.  The matrices ``M``, ``C``, ``K``, directions,
orders and sides are structure (a subclass of :class:`MechanicalModel` makes any of them a
parameter).  The built model's class,
``Mechanical[Omega,...]`` in this module, is made once per set of parameter names and is
importable by that name, so saved branches and basins reload it.
"""

from __future__ import annotations

import dataclasses
import keyword
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .._checks import as_real
from .assembly import (
    ELEMENTS,
    KINDS,
    Assembly,
    Clearance,
    Clutch,
    Force,
    Friction,
    Modulation,
    Spring,
    Stop,
    assemble,
    scalar_slots,
)
from .assembly_checks import as_sequence, force_order, modulation_pairs
from .base import PiecewiseLinearModel

__all__ = ["Assembly", "Clearance", "Clutch", "Force", "Friction", "MechanicalModel",
           "Modulation", "Spring", "Stop", "assemble", "mechanical"]


# -- the model classes ----------------------------------------------------------------------------
class MechanicalModel(PiecewiseLinearModel):
    """A model whose surfaces, fields and resets come from a mechanical :class:`Assembly`.

    A subclass is a frozen dataclass with float parameters (``Omega`` among them) and a method
    ``mechanics(self) -> Assembly`` (``return assemble(M, C, K, forcing=..., elements=...)``
    with numbers taken from its fields); the shipped ``CoulombOscillator`` and
    ``ClutchDrivetrain`` are two.  Its static equilibrium is the rest state of the model
    without friction forces: the friction-free balance, in the middle of the band of rest
    states that friction holds (dry friction makes rest states a continuum).
    """

    def mechanics(self) -> Assembly:
        raise NotImplementedError

    @cached_property
    def assembly(self) -> Assembly:
        return self.mechanics()

    @property
    def dimension(self) -> int:
        return self.assembly.dimension

    @property
    def state_names(self) -> tuple:
        return self.assembly.state_names

    @property
    def label_events(self) -> tuple:
        return self.assembly.label_events

    def surfaces(self):
        return list(self.assembly.surfaces)

    def field(self, signs):
        return self.assembly.field(signs)

    def resets(self):
        return list(self.assembly.resets)

    @property
    def static_equilibrium(self) -> tuple:
        """The rest state of the mean field without friction forces (see the class docstring
        and :attr:`PiecewiseLinearModel.static_equilibrium`, whose rules apply to it)."""
        if not any(el["kind"] in ("Friction", "Clutch") for el in self.assembly.elements):
            return PiecewiseLinearModel.static_equilibrium.fget(self)
        return _Frictionless(Omega=self.Omega, source=self).static_equilibrium


@dataclass(frozen=True, eq=False)
class _Frictionless(MechanicalModel):
    """``source`` without its friction forces (for the static equilibrium)."""

    Omega: float = 1.0
    source: object = None

    def mechanics(self):
        return self.source.assembly

    def field(self, signs):
        return self.assembly.field(signs, friction=False)

    static_equilibrium = PiecewiseLinearModel.static_equilibrium


def _tuples(value):
    """Nested lists (e.g. from JSON) as nested tuples."""
    if isinstance(value, list | tuple):
        return tuple(_tuples(v) for v in value)
    return value


class _Built(MechanicalModel):
    """Base of the classes ``mechanical`` makes: parameters are the float fields, the rest
    (matrices, directions, orders, sides, which parameter each scalar is) is ``structure``."""

    def __post_init__(self):
        object.__setattr__(self, "structure", _tuples(self.structure))
        super().__post_init__()

    def mechanics(self):
        try:
            names, M, C, K, parts = self.structure
        except (TypeError, ValueError):
            raise TypeError(f"{type(self).__qualname__}.structure must be the tuple that "
                            "geardyn.models.mechanical builds") from None
        values = {f: getattr(self, f) for f in self.parameters}
        lists = {"forcing": [], "stiffness": [], "elements": []}
        labels = {}
        for group, kind, attrs in parts:
            where = f"{group}[{len(lists[group])}]"
            spec = dict(attrs)
            for attr, field_name in spec.pop("scalars"):
                labels[(where, attr)] = field_name
            mod = spec.pop("modulation", ())
            part = KINDS[kind](**{a: (values[v] if a in KINDS[kind].scalars and isinstance(v, str)
                                      else v) for a, v in spec.items()},
                               **({"modulation": tuple((values[a], values[b]) for a, b in mod)}
                                  if kind == "Clearance" else {}))
            lists[group].append(part)
        return assemble(M, C, K, forcing=lists["forcing"], stiffness=lists["stiffness"],
                        elements=lists["elements"], names=names, labels=labels,
                        owner=type(self).__name__)


_CLASSES: dict[tuple, type] = {}


def _built_class(params: tuple) -> type:
    """The frozen dataclass with the float fields ``params`` (``Omega`` first) and
    ``structure``, made once per tuple of names and importable from this module."""
    cls = _CLASSES.get(params)
    if cls is None:
        cls = dataclasses.make_dataclass(
            "Mechanical", [(p, float) for p in params] + [("structure", tuple)],
            bases=(_Built,), frozen=True)
        cls.__module__ = __name__
        cls.__qualname__ = "Mechanical[" + ",".join(params) + "]"
        cls.__doc__ = ("A model built by geardyn.models.mechanical (see that function); "
                       f"parameters {', '.join(params)}.")
        _CLASSES[params] = cls
    return cls


def __getattr__(name: str):
    """``Mechanical[Omega,...]``: the class ``mechanical`` makes for those parameter names (so
    that saved results and pickles find it by name)."""
    if name.startswith("Mechanical[") and name.endswith("]"):
        params = tuple(name[len("Mechanical["):-1].split(","))
        if params and params[0] == "Omega" and all(p.isidentifier() for p in params):
            return _built_class(params)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _record(group: str, part, names: dict) -> tuple:
    """A part as a hashable, JSON-able record ``(group, kind, ((attr, value), ...))`` with its
    scalars replaced by their parameter names ``names[attr]``."""
    spec = []
    scalar_names = []
    for f in dataclasses.fields(part):
        a = f.name
        v = getattr(part, a)
        if a == "modulation":
            spec.append((a, tuple((names[f"chi{j}"], names[f"psi{j}"])
                                  for j in range(1, len(v) + 1))))
        elif a in part.scalars:
            if a in names:
                spec.append((a, names[a]))
                scalar_names.append((a, names[a]))
            else:
                spec.append((a, 0.0))  # a constant force's phase
        elif a in ("direction", "matrix"):   # validated by assemble before
            spec.append((a, v if isinstance(v, str) else _tuples(np.asarray(v, float).tolist())))
        else:                                # order, side: validated integers
            spec.append((a, int(v)))
    for a, v in names.items():
        if a.startswith(("chi", "psi")):
            scalar_names.append((a, v))
    spec.append(("scalars", tuple(scalar_names)))
    return (group, type(part).__name__, tuple(spec))


def _numeric(part, names: dict, values: dict):
    """``part`` with the parameters' values in place of its scalars."""
    changes = {a: values[names[a]] for a in part.scalars if a in names}
    if isinstance(part, Clearance):
        changes["modulation"] = tuple((values[names[f"chi{j}"]], values[names[f"psi{j}"]])
                                      for j in range(1, len(part.modulation) + 1))
    return dataclasses.replace(part, **changes)


def mechanical(M, C, K, *, forcing=(), stiffness=(), elements=(), Omega=1.0, parameters=None,
               names=None):
    """A piecewise-linear model from mass, damping and stiffness matrices and elements.

    Builds ``M q'' + C q' + K(tau) q + sum_e c_e F_e = F(tau)`` (state ``(q, q')``; the elements,
    forcing and parametric stiffness terms and the conventions are in the module docstring of
    ``geardyn.models.mechanical``) as a frozen dataclass model: every analysis (strobe, shoot,
    continuation, diagrams, Lyapunov exponents, basins) runs on it.

    Parameters
    ----------
    M, C, K : (n, n) array_like
        Mass (symmetric positive definite), damping and stiffness matrices.
    forcing : sequence of Force, optional
        ``Force(direction, amplitude, order=1, phase=0.0)`` terms of ``F(tau)``.
    stiffness : sequence of Modulation, optional
        ``Modulation(matrix, amplitude=1.0, order=1, phase=0.0)`` terms of ``K(tau)``.
    elements : sequence, optional
        ``Clearance``, ``Spring``, ``Stop``, ``Friction`` and ``Clutch`` elements.
    Omega : float
        The forcing frequency (period ``2 pi / Omega``), a parameter.
    parameters : dict, optional
        Values of the parameters named by strings in the parts.
    names : sequence of str, optional
        n coordinate names (velocities ``<name>_dot``) or 2n state names; default ``q1..qn,
        v1..vn``.

    Returns
    -------
    MechanicalModel
        An instance of the class ``Mechanical[Omega,...]``, whose float fields are the
        parameters (``model.parameters``) and whose ``structure`` field holds the rest.

    Raises
    ------
    ValueError, TypeError
        For a bad matrix (shape, non-finite, a mass matrix that is not symmetric positive
        definite), an unknown element kind, a direction of the wrong shape or naming no
        coordinate (a velocity), a scalar that violates its rule (negative friction
        coefficient or clutch capacity, restitution outside [0, 1], ...), a parameter name
        that is unknown, unused or not an identifier; each message names the field.

    Examples
    --------
    A forced Coulomb oscillator ``x'' + 0.1 x' + x + mu sign(x') = P cos(Omega tau)``:

    >>> from geardyn.models.mechanical import Force, Friction, mechanical
    >>> model = mechanical([[1.0]], [[0.1]], [[1.0]], forcing=[Force("x", "P")],
    ...                    elements=[Friction("x", "mu")], parameters={"P": 1.0, "mu": 0.2},
    ...                    Omega=0.7, names=("x", "v"))
    >>> model.parameters
    ('Omega', 'P', 'phase', 'mu', 'normal')
    >>> model.replace(mu=0.3).mu
    0.3
    """
    owner = "mechanical"
    params = {} if parameters is None else dict(parameters)
    for key, val in params.items():
        if not (isinstance(key, str) and key.isidentifier() and not keyword.iskeyword(key)):
            raise ValueError(f"{owner}: parameter name {key!r} must be a Python identifier")
        if key in ("Omega", "structure"):
            raise ValueError(f"{owner}: parameter name {key!r} is reserved (give Omega= "
                             "directly)" if key == "Omega" else f"{owner}: parameter name "
                             f"{key!r} is reserved")
        params[key] = as_real(val, f"{owner}: parameters[{key!r}]")
    groups = (("forcing", as_sequence(forcing, f"{owner}: forcing")),
              ("stiffness", as_sequence(stiffness, f"{owner}: stiffness")),
              ("elements", as_sequence(elements, f"{owner}: elements")))
    for group, parts in groups:
        for j, part in enumerate(parts):
            allowed = (Force,) if group == "forcing" else (Modulation,) \
                if group == "stiffness" else ELEMENTS
            if not isinstance(part, allowed):
                what = "an unknown element kind" if group == "elements" else "an unknown kind"
                raise TypeError(f"{owner}: {group}[{j}] has {what} {type(part).__name__} "
                                f"({part!r}); {group} takes "
                                f"{', '.join(c.__name__ for c in allowed)}")
            if isinstance(part, Clearance):
                modulation_pairs(part.modulation, f"{owner}: {group}[{j}] Clearance.modulation")
            if isinstance(part, Force):
                force_order(part, f"{owner}: {group}[{j}]")
    # the numbers' automatic names: the attribute, numbered where two would share it
    slots = []
    for group, parts in groups:
        for j, part in enumerate(parts):
            for attr, raw in scalar_slots(part):
                slots.append((group, j, attr, raw))
    counts = {}
    for _, _, attr, raw in slots:
        if not isinstance(raw, str):
            counts[attr] = counts.get(attr, 0) + 1
    taken = set(params) | {"Omega", "structure"}
    used, values, per_part = set(), {}, {}
    for group, j, attr, raw in slots:
        where = f"{group}[{j}] {type(dict(groups)[group][j]).__name__}.{attr}"
        if isinstance(raw, str):
            if raw not in params:
                raise ValueError(f"{owner}: {where} = {raw!r} names no parameter; parameters "
                                 f"given are {sorted(params)}")
            name = raw
            used.add(raw)
            values[name] = params[raw]
        else:
            prefix = {"forcing": "force_", "stiffness": "stiffness_"}.get(group, "")
            sep = "_" if attr[-1].isdigit() else ""     # chi1_2: chi1 of the part number 2
            name = attr if counts[attr] == 1 and attr not in taken else \
                f"{prefix}{attr}{sep}{j + 1}"
            if name in taken or name in values:
                raise ValueError(f"{owner}: {where}: its automatic parameter name {name!r} is "
                                 "taken; name it with a string and parameters={...}")
            values[name] = as_real(raw, f"{owner}: {where}")
        per_part.setdefault((group, j), {})[attr] = name
    unused = set(params) - used
    if unused:
        raise ValueError(f"{owner}: parameters {sorted(unused)} are used by no element or term")
    # validate the whole system with its numbers first (errors naming the part and parameter)
    numeric = {group: [_numeric(part, per_part.get((group, j), {}), values)
                       for j, part in enumerate(parts)] for group, parts in groups}
    labels = {(f"{group}[{j}]", attr): name for (group, j), names_ in per_part.items()
              for attr, name in names_.items()}
    system = assemble(M, C, K, forcing=numeric["forcing"], stiffness=numeric["stiffness"],
                      elements=numeric["elements"], names=names, labels=labels, owner=owner)
    field_names = ("Omega",) + tuple(dict.fromkeys(values))
    records = tuple(_record(group, part, per_part.get((group, j), {}))
                    for group, parts in groups for j, part in enumerate(parts))
    structure = (system.state_names, _tuples(system.M.tolist()), _tuples(system.C.tolist()),
                 _tuples(system.K.tolist()), records)
    cls = _built_class(field_names)
    return cls(Omega=as_real(Omega, f"{owner}: Omega"), structure=structure,
               **{k: v for k, v in values.items()})


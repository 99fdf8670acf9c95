"""Run-up and run-down transients: the response while the speed (Omega) ramps continuously.

The speed ramp is ``Omega(tau) = Omega_start + rate tau`` (``rate`` in Omega per unit tau; from
rpm/s with :meth:`SpeedRamp.from_rpm`), and the excitation phase is the integral of the
instantaneous mesh frequency, ``theta(tau) = int Omega dtau``.  The transient is computed period
by period on the exact machinery of the model interface: excitation period k starts at
``tau_k`` (``theta = 2 pi k``) and lasts ``T_k``, the time in which the ramp advances the phase
by exactly ``2 pi``,

    Omega(tau_k) T_k + rate T_k^2 / 2 = 2 pi,     T_k = 4 pi / (Omega(tau_k) + sqrt(Omega(tau_k)^2
                                                                           + 4 pi rate)),

and over it the model is integrated exactly with ``Omega`` held at the period's mean frequency
``Omega_k = 2 pi / T_k`` (``geardyn.flow.orbit_flow``, one period, from the previous period's
end state).  So the phase is continuous and exact at every period boundary (each period starts
at phase 0), and the excitation inside a period has the phase ``Omega_k (tau - tau_k)`` instead
of ``theta``: the error is at most ``|rate| T_k^2 / 8`` rad in phase (and the forcing amplitude's
``(j Omega)^2`` is the period's mean), i.e. O(rate); a period-by-period schedule is also what the
"quasi-static" limit ``rate -> 0`` reduces to the steady-state sweeps.

Per period the outputs are exact: the extrema of the first coordinate (the mesh deflection of
the gear models; from a switching surface on that coordinate, e.g. ``y1 = b``), the crossings of
every surface, the impacts (the model's label events: entries into contact on either flank for
the gear pairs), the separations (the label-event surfaces crossed the other way: contact lost),
and for the gear models the deflection factor ``(max delta - b) / (Wm / cos beta)``, the largest
elastic mesh deflection over the static one.  It is not the dynamic factor ``Kv`` of
``geardyn.gears.Response`` (``max (kappa f(y1) + 2 zeta y2) / (Wm / cos beta)``, the largest
mesh force with the stiffness fluctuation and the damping force over the static one, from a
sampled steady state): the deflection factor is the mesh force at the mean stiffness, without
damping, and is exact per period.

Ramp rates.  ``rate`` is dimensionless (dOmega/dtau, ``tau = omega_n t``); in rpm/s it is
``rate omega_n / (dOmega/drpm) = rate omega_n^2 60 / (2 pi z1)`` (``SpeedRamp.from_rpm`` and
``SpeedRamp.rpm_per_s`` convert with a ``geardyn.gears.Scaling``).  For the Table 2 pair
``rate = 1e-4`` is about 23,500 rpm/s at 17 N m (38,400 rpm/s above 120.5 N m, ISO's full
stiffness), so real run-ups (tens to a few thousand rpm/s) have rates of 3e-8 to 1e-5:
quasi-static in the sense of ``docs/runup.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _checks
from .flow import DEFAULT_BOUND, STATUS_TEXT, as_model_states, orbit_flow, require_pwl_model

__all__ = ["RunUp", "SpeedRamp", "run_up"]

#: most periods one ramp may take (a ramp needing more is refused, naming the count)
MAX_PERIODS = 2_000_000


@dataclass(frozen=True)
class SpeedRamp:
    """A linear speed ramp ``Omega(tau) = Omega_start + rate tau`` up to ``Omega_end``.

    Parameters
    ----------
    Omega_start, Omega_end : float
        The first and last excitation frequency ratios (> 0, different).
    rate : float
        ``dOmega/dtau`` (dimensionless; positive for a run-up, negative for a run-down).

    Examples
    --------
    >>> import geardyn
    >>> ramp = geardyn.SpeedRamp(0.5, 1.5, 1e-3)
    >>> round(ramp.duration, 6)
    1000.0
    """

    Omega_start: float
    Omega_end: float
    rate: float

    def __post_init__(self):
        for name in ("Omega_start", "Omega_end", "rate"):
            object.__setattr__(self, name, _checks.as_real(getattr(self, name), name))
        for name in ("Omega_start", "Omega_end"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} = {getattr(self, name)!r} violates the rule "
                                 f"{name} > 0")
        if self.Omega_end == self.Omega_start:
            raise ValueError(f"Omega_end = Omega_start = {self.Omega_start!r}: a ramp must change "
                             "the speed")
        if self.rate == 0.0:
            raise ValueError("rate = 0 violates the rule rate != 0 (a ramp must move; use "
                             "geardyn.strobe for a constant speed)")
        up = self.Omega_end > self.Omega_start
        if (self.rate > 0.0) != up:
            raise ValueError(
                f"rate = {self.rate!r} reverses the ramp's direction: from Omega_start = "
                f"{self.Omega_start!r} to Omega_end = {self.Omega_end!r} is a "
                f"{'run-up' if up else 'run-down'}, which needs rate "
                f"{'> 0' if up else '< 0'}")

    @property
    def duration(self) -> float:
        """The ramp's length in dimensionless time."""
        return (self.Omega_end - self.Omega_start) / self.rate

    @classmethod
    def from_rpm(cls, scaling, rpm_start: float, rpm_end: float, rpm_per_s: float) -> SpeedRamp:
        """The ramp of a pinion speed from ``rpm_start`` to ``rpm_end`` at ``rpm_per_s`` (rpm/s)
        for a pair at one torque (``scaling``: a ``geardyn.gears.Scaling``, e.g.
        ``OperatingPoint.scaling(pair)``): ``Omega = omega_of_rpm(rpm)`` and, with
        ``tau = omega_n t``, ``dOmega/dtau = rpm_per_s * omega_of_rpm(1) / omega_n``."""
        for name, v in (("rpm_start", rpm_start), ("rpm_end", rpm_end),
                        ("rpm_per_s", rpm_per_s)):
            _checks.as_real(v, name)
        per_rpm = float(scaling.omega_of_rpm(1.0))
        return cls(float(scaling.omega_of_rpm(rpm_start)), float(scaling.omega_of_rpm(rpm_end)),
                   float(rpm_per_s) * per_rpm / float(scaling.omega_n))

    def rpm_per_s(self, scaling) -> float:
        """The ramp's rate in rpm/s for a pair at one torque (``scaling``, as in ``from_rpm``):
        ``rate omega_n / omega_of_rpm(1)``, i.e. ``rate omega_n^2 60 / (2 pi z1)``.

        Examples
        --------
        >>> from geardyn.gears import HelicalPair, OperatingPoint
        >>> sc = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0,
        ...                     backlash_um=8.0).scaling(HelicalPair.seed_table2())
        >>> round(SpeedRamp(0.55, 0.75, 1e-4).rpm_per_s(sc), -2)
        23500.0
        """
        return self.rate * float(scaling.omega_n) / float(scaling.omega_of_rpm(1.0))

    def schedule(self) -> tuple[np.ndarray, np.ndarray]:
        """``(tau_k, Omega_k)``: the start time and the mean frequency of every excitation
        period until ``Omega(tau)`` reaches ``Omega_end`` (the last period starts before it)."""
        end = self.duration
        # estimate the count (phase advance 2 pi per period) before allocating
        n_est = abs(self.Omega_end ** 2 - self.Omega_start ** 2) / (4.0 * math.pi * abs(self.rate))
        if n_est > MAX_PERIODS:
            raise ValueError(f"the ramp takes about {n_est:.3g} excitation periods, more than "
                             f"{MAX_PERIODS}: raise |rate| = {abs(self.rate)!r} or shorten the "
                             "ramp")
        if n_est < 1.0:  # one period would sample the whole ramp at one frequency
            fastest = abs(self.Omega_end ** 2 - self.Omega_start ** 2) / (4.0 * math.pi)
            raise ValueError(f"the ramp from Omega = {self.Omega_start:g} to {self.Omega_end:g} "
                             f"at rate {self.rate!r} lasts {n_est:.3g} excitation periods, less "
                             f"than one: a run-up needs |rate| <= {fastest:.3g} (one period), "
                             "and many periods to be a run-up at all")
        taus, omegas = [], []
        tau = 0.0
        while tau < end:
            w0 = self.Omega_start + self.rate * tau
            disc = w0 * w0 + 4.0 * math.pi * self.rate
            if disc <= 0.0:
                raise ValueError(f"the run-down reaches Omega = 0 within one excitation period "
                                 f"at Omega = {w0:g} (rate {self.rate!r}): end it at a higher "
                                 "Omega_end or ramp slower")
            T = 4.0 * math.pi / (w0 + math.sqrt(disc))
            taus.append(tau)
            omegas.append(2.0 * math.pi / T)
            tau += T
        return np.asarray(taus), np.asarray(omegas)


@dataclass(frozen=True, eq=False)
class RunUp:
    """A run-up (or run-down) transient, one entry per excitation period k.

    ``tau`` (start time), ``Omega`` (the period's mean frequency), ``rpm`` (pinion speed where a
    scaling was given, else None), ``states`` (n + 1, d): the state at every period boundary
    (the stroboscopic points along the ramp), ``x_max``, ``x_min``: extrema of the first
    coordinate over the period, ``crossings`` (n, m, 2) per surface and direction,
    ``impacts``, ``separations`` (n,), ``deflection_factor`` (n,; gear models, else None: the
    largest elastic mesh deflection over the static one, ``(x_max - b) / (Wm / cos beta)``, not
    ``geardyn.gears.Response.Kv``; module docstring);
    ``status`` (0: ok) and ``message``: where a period failed the arrays end before it.
    """

    ramp: SpeedRamp
    tau: np.ndarray
    Omega: np.ndarray
    rpm: np.ndarray | None
    states: np.ndarray
    x_max: np.ndarray
    x_min: np.ndarray
    crossings: np.ndarray
    impacts: np.ndarray
    separations: np.ndarray
    deflection_factor: np.ndarray | None
    status: int
    message: str

    def __len__(self) -> int:
        return len(self.Omega)

    def to_dataset(self):
        """The per-period outputs as an ``xarray.Dataset`` over ``Omega`` (dimension ``period``)."""
        import xarray as xr

        data = {"tau": ("period", self.tau), "x_max": ("period", self.x_max),
                "x_min": ("period", self.x_min), "impacts": ("period", self.impacts),
                "separations": ("period", self.separations),
                "state": (("period", "coordinate"), self.states[:-1])}
        if self.deflection_factor is not None:
            data["deflection_factor"] = ("period", self.deflection_factor)
        if self.rpm is not None:
            data["rpm"] = ("period", self.rpm)
        return xr.Dataset(data, coords={"Omega": ("period", self.Omega)},
                          attrs={"Omega_start": self.ramp.Omega_start,
                                 "Omega_end": self.ramp.Omega_end, "rate": self.ramp.rate,
                                 "status": self.status, "message": self.message})


def _first_coordinate_surface(model) -> int:
    desc = model.description
    e0 = np.zeros(model.dimension)
    e0[0] = 1.0
    for i in range(desc.n_surfaces):
        if np.array_equal(desc.normals[i], e0):
            return i
    raise ValueError(f"run_up needs a switching surface on the first coordinate of "
                     f"{type(model).__name__} ({model.state_names[0]} = c) to report its exact "
                     "extrema; the model has none")


def run_up(model, ramp: SpeedRamp, y0=None, *, scaling=None,
           bound: float = DEFAULT_BOUND) -> RunUp:
    """The transient of ``model`` along ``ramp`` from the state ``y0`` (default: the model's
    ``static_equilibrium`` where it has one, else the origin); see the module docstring.

    Parameters
    ----------
    model : PiecewiseLinearModel
        Any model with the parameter ``Omega`` and a switching surface on its first coordinate.
    ramp : SpeedRamp
        The speed schedule (at least one excitation period long).
    y0 : array_like, shape (d,), optional
        The initial state (default: the static equilibrium, else the origin).
    scaling : geardyn.gears.Scaling, optional
        Adds the speed in rpm and engineering units.
    bound : float
        A trajectory leaving ``|y_i| <= bound`` is divergent.

    Returns
    -------
    RunUp
        The state at every period boundary, the per-period extrema of the first coordinate,
        crossings per surface, the speed, the status and message.

    Raises
    ------
    TypeError
        ``ramp`` is not a ``SpeedRamp``; ``model`` is not a model.
    ValueError
        A ramp shorter than one period; a model without a surface on its first coordinate.

    Examples
    --------
    >>> import geardyn
    >>> ru = geardyn.run_up(geardyn.GearModel.seed_study(), geardyn.SpeedRamp(0.8, 0.9, 2e-3))
    >>> ru.status, len(ru.Omega) > 5
    (0, True)
    """
    require_pwl_model(model)
    if not isinstance(ramp, SpeedRamp):
        raise TypeError(f"ramp must be a geardyn.SpeedRamp, got {type(ramp).__name__}")
    bound = _checks.as_positive(bound, "bound")
    i0 = _first_coordinate_surface(model)
    c0 = float(model.description.offsets[i0])
    if y0 is None:
        y0 = getattr(model, "static_equilibrium", np.zeros(model.dimension))
    state = as_model_states(model, y0)[0][0].copy()
    taus, omegas = ramp.schedule()
    n = len(omegas)
    d, m = model.dimension, model.description.n_surfaces
    states = np.empty((n + 1, d))
    states[0] = state
    x_max, x_min = np.empty(n), np.empty(n)
    crossings = np.zeros((n, m, 2), dtype=np.int64)
    status, message, done = 0, "ok", n
    for k in range(n):
        mk = model.replace(Omega=float(omegas[k]))
        y, _, st, _, _ = orbit_flow(mk, state, 1, monodromy=False, bound=bound, log_capacity=0)
        if int(st.status) != 0:
            status = int(st.status)
            message = (f"period {k} at Omega = {omegas[k]:.6g}: "
                       f"{STATUS_TEXT.get(status, 'failed')}")
            done = k
            break
        state = y
        states[k + 1] = state
        x_max[k] = st.s_max[i0] + c0
        x_min[k] = st.s_min[i0] + c0
        crossings[k] = st.crossings
    events = model.description.label_events
    crossings = crossings[:done]
    impacts = sum(crossings[:, i, 1 if s > 0 else 0] for i, s in events) \
        if events else np.zeros(done, dtype=np.int64)
    separations = sum(crossings[:, i, 0 if s > 0 else 1] for i, s in events) \
        if events else np.zeros(done, dtype=np.int64)
    dyn = None
    if all(hasattr(model, a) for a in ("b", "Wm", "cos_beta")) and model.Wm != 0.0:
        dyn = (x_max[:done] - model.b) / (model.Wm / model.cos_beta)
    rpm = None if scaling is None else np.asarray(scaling.rpm_of_omega(omegas[:done]))
    return RunUp(ramp=ramp, tau=taus[:done], Omega=omegas[:done], rpm=rpm,
                 states=states[: done + 1], x_max=x_max[:done], x_min=x_min[:done],
                 crossings=crossings, impacts=np.asarray(impacts, dtype=np.int64),
                 separations=np.asarray(separations, dtype=np.int64), deflection_factor=dyn,
                 status=status, message=message)

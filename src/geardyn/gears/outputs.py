"""Engineering outputs of a model trajectory, and run-up / run-down speed sweeps.

A trajectory is computed exactly with the foundation kernels: ``geardyn.strobe`` discards the
transient (whole periods, so the recorded window starts at the section ``tau = 0 mod T``),
then ``geardyn.simulate`` gives the exact state at every point ``tau = j h`` of a fine grid and
the event log (contact entries and exits with their exact
times and crossing velocities, velocity turning points).

Dimensionless outputs (``Response``), with ``f`` the dead zone and ``kappa = 1 + chi cos(Omega
tau)``:

* relative displacement ``y1`` along the transverse line of action (physically ``x = bc y1``,
  from the middle of the backlash, ``displacement_mean_um``); the dynamic transmission error
  (DTE) is the displacement from the drive-flank contact position, ``x - B/2`` (the mesh
  deflection; ``dte_mean_um``, ``dte_pp_um``, ``dte_rms_um``), and the TE an encoder measures is
  ``x - B/2 + e`` (``measured_te``);
* dynamic mesh force ``Fd / (Km bc) = kappa f(y1) + 2 zeta y2`` (physically
  ``Fd = Km kappa f(x) + Cm x'``; the seed's bracket, i.e. the force before the projection by
  ``cos``), its elastic part ``kappa f(y1)``, the static value ``Wm / cos`` (the mesh force at
  rest: ``cos Km f = Fm``);
* dynamic factor ``Kv = max Fd / (Fm / cos)`` with and without the damping part (the model's
  static mesh force is its reference, so ``Kv`` does not depend on the conventions' force
  scale); in newtons the normal mesh force ``Kv F_bn``, ``F_bn = T1 / (rb1 cos(beta_b))``
  (``force_max_N``, ``force_static_N``);
* fractions of time in separation (``|y1| <= b``) and back-side contact (``y1 < -b``), exact
  from the crossing times (``geardyn.nvh.contact_fractions``);
* impacts per mesh cycle (one excitation period is one mesh cycle) on the drive (``y1 = b``
  upwards) and back (``y1 = -b`` downwards) side, and the impact velocities ``|y2|`` there
  (physically ``bc omega_n |y2|``).

With a ``Scaling`` the same quantities are available in physical units (``*_um``, ``*_N``,
``*_m_s``, ``*_s``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _checks
from ..diagram.classify import detect_period
from ..kernels import layout as L
from ..models.gear import GearModel
from ..nvh.contact import contact_fractions
from ..stroboscopic import DEFAULT_BOUND
from ..trajectory import Trajectory
from ..trajectory import simulate as dense_trajectory
from .geometry import HelicalPair
from .operating import Conventions, OperatingPoint, Scaling

__all__ = ["Response", "SpeedSweep", "Trajectory", "measured_te", "response", "run_up_down",
           "simulate", "speed_sweep", "static_state", "sweep_models"]

DEFAULT_STEPS = 256
MAX_DETECTED_PERIOD = 8
#: relative tolerance of the period of a response (``geardyn.diagram.classify.detect_period``)
PERIOD_TOL = 1e-7


def static_state(model: GearModel) -> np.ndarray:
    """``GearModel.static_equilibrium`` as an array: ``y1 = b + Wm / cos`` (``-b + Wm / cos``
    for a negative load), ``y2 = 0``."""
    return np.array(model.static_equilibrium)


def simulate(model: GearModel, y0=None, *, transient: int = 200, periods: int = 32,
             n_steps: int = DEFAULT_STEPS, bound: float = DEFAULT_BOUND) -> Trajectory:
    """``geardyn.simulate`` with the engineering defaults: start from ``static_state`` unless
    ``y0`` is given, discard ``transient`` periods, sample ``periods`` periods exactly on
    ``n_steps`` grid points per period."""
    _checks.require_model(model)
    y = static_state(model) if y0 is None else y0
    return dense_trajectory(model, y, periods, samples_per_period=n_steps, transient=transient,
                            bound=bound)


@dataclass(frozen=True, eq=False)
class Response:
    """Engineering outputs of one trajectory (dimensionless; physical with a ``scaling``).

    ``force_*`` are ``Fd / (Km bc)``; ``impact_velocities`` and ``back_impact_velocities`` are
    the ``|y2|`` of every drive / back impact in the record.
    """

    model: GearModel
    n_periods: int
    status: int
    period: int
    y_mean: float
    y_min: float
    y_max: float
    y_rms: float
    force_max: float
    force_elastic_max: float
    force_static: float
    Kv: float
    Kv_elastic: float
    separation_fraction: float
    back_contact_fraction: float
    contact_fraction: float
    impacts_per_cycle: float
    back_impacts_per_cycle: float
    impact_velocity_max: float
    back_impact_velocity_max: float
    impact_velocities: np.ndarray = field(repr=False)
    back_impact_velocities: np.ndarray = field(repr=False)
    scaling: Scaling | None = field(default=None, repr=False)

    #: the scalar fields collected by SpeedSweep
    SCALARS = ("period", "y_mean", "y_min", "y_max", "y_rms", "force_max", "force_elastic_max",
               "Kv", "Kv_elastic", "separation_fraction", "back_contact_fraction",
               "contact_fraction", "impacts_per_cycle", "back_impacts_per_cycle",
               "impact_velocity_max", "back_impact_velocity_max")

    def _need(self) -> Scaling:
        if self.scaling is None:
            raise ValueError("physical outputs need a Scaling: response(traj, scaling)")
        return self.scaling

    @property
    def displacement_mean_um(self) -> float:
        """``bc mean(y1)`` [um]: the mean relative displacement ``x`` along the line of action,
        measured from the middle of the backlash (so it includes half the backlash ``B / 2``)."""
        return self._need().bc_um * self.y_mean

    @property
    def dte_mean_um(self) -> float:
        """Mean dynamic transmission error ``bc (mean(y1) - b)`` [um]: the mean displacement
        from the drive-flank contact position, i.e. the mean mesh (tooth) deflection on the
        drive flank, without the backlash offset (negative while the mean is in separation; the
        displacement from the middle of the backlash is ``displacement_mean_um``, the TE an
        encoder measures ``measured_te``)."""
        return self._need().bc_um * (self.y_mean - self.model.b)

    @property
    def mesh_deflection_mean_um(self) -> float:
        """Mean mesh (tooth) deflection on the drive flank [um]: ``dte_mean_um``."""
        return self.dte_mean_um

    @property
    def dte_pp_um(self) -> float:
        """Peak-to-peak dynamic transmission error [um]."""
        return self._need().bc_um * (self.y_max - self.y_min)

    @property
    def dte_rms_um(self) -> float:
        """RMS of the fluctuating part of the dynamic transmission error [um]."""
        return self._need().bc_um * self.y_rms

    @property
    def force_max_N(self) -> float:
        """Largest dynamic normal mesh force ``Kv F_bn`` [N]: the model's force ratio ``max Fd /
        F_model`` applied to the normal force ``F_bn = T1 / (rb1 cos(beta_b))``."""
        return self.Kv * self.force_static_N

    @property
    def force_static_N(self) -> float:
        """Static normal mesh force ``F_bn = T1 / (rb1 cos(beta_b))`` [N] (ISO 6336-1's ``F_bn =
        F_t / (cos alpha_n cos beta)``), the physical reference of ``Kv``."""
        return self._need().F_normal

    @property
    def normal_force_static_N(self) -> float:
        """``force_static_N``: the normal mesh force ``F_bn`` [N]."""
        return self.force_static_N

    @property
    def transverse_force_static_N(self) -> float:
        """Transverse mesh force along the line of action ``F_bt = T1 / rb1`` [N]."""
        return self._need().F_transverse

    @property
    def model_force_max_N(self) -> float:
        """Largest dynamic mesh force of the model ``Km kappa f(x) + Cm x'`` [N], in the
        conventions' force scale (``model_force_static_N`` at rest)."""
        s = self._need()
        return s.Km * s.bc * self.force_max

    @property
    def model_force_static_N(self) -> float:
        """The model's static mesh force ``Fm / cos`` [N] (``Scaling.F_model``), the reference of
        the dimensionless ``Kv``: with the seed's conventions ``T1 / (rb1 cos^2 beta)``, 14.7 %
        above the transverse and 8.0 % above the normal force for beta = 21 deg."""
        s = self._need()
        return s.Km * s.bc * self.force_static

    @property
    def impact_velocity_max_m_s(self) -> float:
        """Largest drive-side impact velocity ``bc omega_n |y2|`` [m/s]."""
        s = self._need()
        return s.bc * s.omega_n * self.impact_velocity_max

    @property
    def back_impact_velocity_max_m_s(self) -> float:
        s = self._need()
        return s.bc * s.omega_n * self.back_impact_velocity_max


def _error(model, tau):
    """The transmission error ``e(tau)`` of the model (its kinematic excitation, with the mean
    ``error_mean`` of a ``geardyn.gears.te.GeometricGear``)."""
    tau = np.asarray(tau, dtype=float)
    if hasattr(model, "error"):  # MultiHarmonicGear
        return sum(we * np.cos(j * model.Omega * tau + ph)
                   for j, (we, ph) in enumerate(model.error, start=1)) + 0.0 * tau + \
            getattr(model, "error_mean", 0.0)
    return model.We * np.cos(model.Omega * tau + model.phi)


def measured_te(traj: Trajectory, scaling: Scaling):
    """The transmission error an encoder measures [um] at the trajectory's samples:
    ``bc (y1 - b + e(tau))``, the mesh deflection plus the kinematic error ``e = e_0 + sum We_j
    cos(j Omega tau + phi_j)`` (the model's forcing ``We (j Omega)^2 cos`` is ``-e''``; ``e_0``
    the ``error_mean`` of a geometric model, else 0), zero for perfect, rigid teeth in
    drive-flank contact.  ``scaling`` is the model's (``geardyn.gears.te.model_scaling`` for a
    geometric model)."""
    m = traj.model
    return scaling.bc_um * (traj.y[:, 0] - m.b + _error(m, traj.tau))


def response(traj: Trajectory, scaling: Scaling | None = None) -> Response:
    """The engineering outputs of ``traj`` (see the module docstring)."""
    m = traj.model
    nan = float("nan")
    static = m.Wm / m.cos_beta
    if not traj.ok:
        e = np.empty(0)
        blank = {n: nan for n in Response.SCALARS}
        blank["period"] = 0
        return Response(model=m, n_periods=traj.n_periods, status=traj.status,
                        force_static=static, impact_velocities=e, back_impact_velocities=e,
                        scaling=scaling, **blank)
    y1 = traj.y[:, 0]
    y2 = traj.y[:, 1]
    kappa = m.mesh_stiffness(traj.tau)
    fel = kappa * m.force(y1)
    ftot = fel + 2.0 * m.zeta * y2
    # the last sample repeats the first phase: use the half-open window for averages
    w = slice(0, y1.size - 1)
    ev = traj.events
    kinds = ev[:, 3].astype(np.int64) if ev.size else np.empty(0, dtype=np.int64)
    turning = ev[kinds == L.EV_TURNING, 1] if ev.size else np.empty(0)
    y_min = float(min(y1.min(), turning.min() if turning.size else np.inf))
    y_max = float(max(y1.max(), turning.max() if turning.size else -np.inf))
    v_in = np.abs(ev[kinds == L.EV_ENTER_CONTACT, 2]) if ev.size else np.empty(0)
    v_back = np.abs(ev[kinds == L.EV_ENTER_BACK, 2]) if ev.size else np.empty(0)
    frac = contact_fractions(traj)
    period = detect_period(traj.poincare, MAX_DETECTED_PERIOD, PERIOD_TOL)
    kv = float(ftot.max() / static) if static > 0 else nan
    kv_el = float(fel.max() / static) if static > 0 else nan
    return Response(
        model=m, n_periods=traj.n_periods, status=traj.status, period=period,
        y_mean=float(y1[w].mean()), y_min=y_min, y_max=y_max,
        y_rms=float(np.sqrt(np.mean((y1[w] - y1[w].mean()) ** 2))),
        force_max=float(ftot.max()), force_elastic_max=float(fel.max()), force_static=static,
        Kv=kv, Kv_elastic=kv_el, separation_fraction=frac["separation_fraction"],
        back_contact_fraction=frac["back_contact_fraction"],
        contact_fraction=frac["contact_fraction"], impacts_per_cycle=v_in.size / traj.n_periods,
        back_impacts_per_cycle=v_back.size / traj.n_periods,
        impact_velocity_max=float(v_in.max()) if v_in.size else 0.0,
        back_impact_velocity_max=float(v_back.max()) if v_back.size else 0.0,
        impact_velocities=v_in, back_impact_velocities=v_back, scaling=scaling)


@dataclass(frozen=True, eq=False)
class SpeedSweep:
    """Outputs along a sequence of models (speeds), the state continued from one to the next.

    ``values[name]`` is an array over the sweep for every ``Response.SCALARS`` name;
    ``rpm`` is NaN for a sweep of bare models.  ``responses`` keeps the full ``Response``s.
    """

    Omega: np.ndarray
    rpm: np.ndarray
    values: dict[str, np.ndarray]
    responses: list[Response] = field(repr=False)
    end_state: np.ndarray = field(repr=False)

    def __getattr__(self, name):
        values = self.__dict__.get("values", {})
        if name in values:
            return values[name]
        raise AttributeError(name)

    def physical(self) -> dict[str, np.ndarray]:
        """``dte_mean_um, dte_pp_um, dte_rms_um, force_max_N, force_static_N,
        impact_velocity_max_m_s, back_impact_velocity_max_m_s`` over the sweep (needs
        scalings)."""
        names = ("dte_mean_um", "dte_pp_um", "dte_rms_um", "force_max_N", "force_static_N",
                 "impact_velocity_max_m_s", "back_impact_velocity_max_m_s")
        return {n: np.array([getattr(r, n) for r in self.responses]) for n in names}


def sweep_models(models, y0=None, *, scalings=None, rpm=None, transient: int = 200,
                 periods: int = 32, n_steps: int = DEFAULT_STEPS,
                 bound: float = DEFAULT_BOUND) -> SpeedSweep:
    """Run the models in order, each starting from the previous one's end state (run-up /
    run-down hysteresis); a divergent point restarts the next from its static state."""
    models = list(models)
    if not models:
        raise ValueError("sweep_models needs at least one model")
    scalings = [None] * len(models) if scalings is None else list(scalings)
    state = None if y0 is None else _checks.as_states(y0)[0][0]
    out = []
    for model, sc in zip(models, scalings, strict=True):
        traj = simulate(model, state, transient=transient, periods=periods, n_steps=n_steps,
                        bound=bound)
        out.append(response(traj, sc))
        state = traj.y_end if traj.ok else None
    values = {n: np.array([getattr(r, n) for r in out], dtype=float) for n in Response.SCALARS}
    rpm_arr = np.full(len(models), np.nan) if rpm is None else np.asarray(rpm, dtype=float)
    end = state if state is not None else np.full(2, np.nan)
    return SpeedSweep(np.array([m.Omega for m in models]), rpm_arr, values, out, end)


def speed_sweep(pair: HelicalPair, op: OperatingPoint, conventions: Conventions | None = None,
                *, rpm=None, y0=None, chi: float | None = None, **options) -> SpeedSweep:
    """Outputs of ``pair`` at ``op`` over the pinion speeds ``rpm`` (default ``op.speeds``), in
    the given order, continuing the state (``options``: transient, periods, n_steps, bound)."""
    sc = op.scaling(pair, conventions)
    speeds = op.speeds if rpm is None else np.atleast_1d(np.asarray(rpm, dtype=float))
    models = [sc.model(float(r), op.backlash_um, op.te_amplitude_um, op.zeta,
                       backlash_kind=op.backlash_kind, chi=chi) for r in speeds]
    return sweep_models(models, y0, scalings=[sc] * len(models), rpm=speeds, **options)


def run_up_down(pair: HelicalPair, op: OperatingPoint, conventions: Conventions | None = None,
                *, rpm=None, **options) -> tuple[SpeedSweep, SpeedSweep]:
    """Run-up over ascending speeds, then run-down over the same speeds descending, starting
    from the run-up's end state.  Returns ``(up, down)`` (``down`` in descending order)."""
    speeds = np.sort(op.speeds if rpm is None else np.atleast_1d(np.asarray(rpm, dtype=float)))
    up = speed_sweep(pair, op, conventions, rpm=speeds, **options)
    y0 = up.end_state if np.all(np.isfinite(up.end_state)) else None
    down = speed_sweep(pair, op, conventions, rpm=speeds[::-1], y0=y0, **options)
    return up, down


"""A two-inertia drivetrain: a dry-friction clutch (or clutch damper) in series with a backlash.

    y'' + 2 zeta y' + f_b(y) + spring (y - x) - capacity sign(x' - y') = 0
    J x'' + spring (x - y) + capacity sign(x' - y') = load + amplitude cos(Omega tau)

``x``: the engine (flywheel) side, inertia ``J``, driven by the mean torque ``load`` and its
fluctuation; ``y``: the gearbox input (unit inertia), meshing through a backlash of half-width
``b`` (the dead zone ``f_b``, unit mesh stiffness, mesh damping ``2 zeta``) with a rigid output
that carries the load.  Between them the clutch transmits at most ``capacity`` by dry friction
on the slip rate ``x' - y'``, in parallel with the clutch damper's torsion spring ``spring``
(``spring = 0``: a bare friction clutch, whose twist ``x - y`` is then neutral: a multiplier 1
and a continuum of rest states).  State ``(y, x, vy, vx)``; surfaces ``y = +-b`` and the slip
surface ``vx - vy = 0``.  Built with :func:`geardyn.models.assembly.assemble`.  The defaults
slip in both directions every period (a stable non-stop orbit, label ``1-0-0-1``); a larger
``capacity`` or a smaller ``amplitude`` makes the clutch stick (Filippov sliding on the slip
surface).
"""

from __future__ import annotations

from dataclasses import dataclass

from .assembly import Clearance, Clutch, Force, assemble
from .mechanical import MechanicalModel


@dataclass(frozen=True)
class ClutchDrivetrain(MechanicalModel):
    """The clutch drivetrain (see the module docstring)."""

    J: float = 4.0
    spring: float = 0.5
    capacity: float = 0.05
    b: float = 0.5
    zeta: float = 0.05
    load: float = 0.1
    amplitude: float = 1.0
    Omega: float = 2.0

    rules = {
        "J": (lambda v: v > 0.0, "J > 0 (an inertia)"),
        "spring": (lambda v: v >= 0.0, "spring >= 0"),
        "capacity": (lambda v: v >= 0.0, "capacity >= 0 (a clutch's friction torque)"),
        "b": (lambda v: v >= 0.0, "b >= 0"),
        "zeta": (lambda v: v >= 0.0, "zeta >= 0"),
    }

    def mechanics(self):
        k = self.spring
        return assemble([[1.0, 0.0], [0.0, self.J]], [[2.0 * self.zeta, 0.0], [0.0, 0.0]],
                        [[k, -k], [-k, k]],
                        forcing=[Force("x", self.load, order=0), Force("x", self.amplitude)],
                        elements=[Clearance("y", self.b), Clutch((-1.0, 1.0), self.capacity)],
                        names=("y", "x", "vy", "vx"), owner="ClutchDrivetrain")


def clutch_drivetrain(**parameters):
    """``ClutchDrivetrain`` from its parameters (see the module docstring)."""
    return ClutchDrivetrain(**parameters)

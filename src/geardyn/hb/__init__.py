"""Harmonic balance for any piecewise-linear model without resets, checked against shooting.

``solve`` finds a periodic solution as a truncated Fourier series by Newton's method on its
coefficients, the field integrated exactly between the switching phases of the current iterate
(``geardyn.hb.residual``); ``hill`` gives its stability; ``frc`` continues it in any parameter
with the continuation machinery of ``geardyn.continuation``; ``check`` compares a solution with
the exact periodic orbit from shooting.  See docs/harmonic-balance.md.
"""

from .check import HBCheck, check
from .checked import checked_frc
from .frc import frc, frc_dataset, sweep
from .hill import HillResult, hill
from .problem import HBProblem
from .solution import HBSolution, observable, solve
from .switching import switch_at_pd
from .system import HBSystem, build_system

__all__ = ["HBCheck", "HBProblem", "HBSolution", "HBSystem", "HillResult", "build_system",
           "check", "checked_frc", "frc", "frc_dataset", "hill", "observable", "solve", "sweep",
           "switch_at_pd"]

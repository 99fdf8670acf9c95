"""geardyn: nonlinear dynamics of gear transmissions with backlash.

The front door::

    import geardyn
    model = geardyn.GearModel.seed_study(Omega=0.61)     # Table 1, phi = pi preset
    orbit = geardyn.shoot(model, [0.8, 0.0])             # period-1 orbit, Floquet multipliers
    res = geardyn.strobe(model, y0_batch, periods=100)   # exact stroboscopic map, in parallel
"""

from . import basins as basins  # callable: geardyn.basins(model, window, resolution)
from . import continuation as continuation  # callable: geardyn.continuation(model, ...)
from . import diagram as diagram  # bifurcation diagrams, census, planes, Figure 1 (study)
from . import gears as gears  # physical front end: HelicalPair, OperatingPoint
from . import models as models  # the model interface and the shipped models
from .continuation import Branch, ContinuationOptions, SpecialPoint, follow_cascade
from .diagram import bifurcation_diagram, parameter_plane
from .floquet import escape_type, flip_test, fold_test, is_stable, multipliers, ns_test
from .flow import FlowResult, FlowStats
from .flow import lyapunov_flow as lyapunov_spectrum
from .identify import Identification, identify  # the function shadows the submodule name
from .lyapunov import LyapunovResult, lyapunov  # the function shadows the submodule name
from .model import PARAMETERS, GearModel
from .reference import reference_flow, reference_map
from .runup import RunUp, SpeedRamp, run_up
from .shooting import ModelOrbit, PeriodicOrbit, characterise, orbit_label, shoot
from .stroboscopic import Propagators, StrobeResult, propagators, strobe
from .trajectory import Trajectory, simulate

__version__ = "0.1.0"

__all__ = [
    "models",
    "FlowResult",
    "FlowStats",
    "ModelOrbit",
    "lyapunov_spectrum",
    "reference_flow",
    "basins",
    "Branch",
    "ContinuationOptions",
    "SpecialPoint",
    "continuation",
    "diagram",
    "bifurcation_diagram",
    "parameter_plane",
    "Identification",
    "identify",
    "LyapunovResult",
    "lyapunov",
    "follow_cascade",
    "PARAMETERS",
    "GearModel",
    "PeriodicOrbit",
    "Propagators",
    "StrobeResult",
    "characterise",
    "escape_type",
    "flip_test",
    "fold_test",
    "is_stable",
    "multipliers",
    "ns_test",
    "orbit_label",
    "propagators",
    "reference_map",
    "shoot",
    "strobe",
    "simulate",
    "Trajectory",
    "RunUp",
    "SpeedRamp",
    "run_up",
]

"""From a real helical gear pair to the dimensionless model, and back to engineering units.

::

    from geardyn.gears import HelicalPair, OperatingPoint, simulate, response

    pair = HelicalPair.seed_table2()                      # 25/46 teeth, mn 3 mm, beta 21 deg
    op = OperatingPoint(torque_Nm=28.0, speed_rpm=9000.0, backlash_um=12.0,
                        te_amplitude_um=1.5, zeta=0.04, bc_um=10.0)
    model = op.to_model(pair)                             # a geardyn.GearModel
    out = response(simulate(model), op.scaling(pair))     # Kv, DTE in um, impacts, ...

Modules: ``geometry`` (``HelicalPair``: ISO 21771 geometry, ISO 6336-1 method B stiffness,
inertias), ``fluctuation`` (contact-line length and ``chi``), ``operating`` (``OperatingPoint``,
``Conventions``, ``Scaling``, ``from_model``), ``outputs`` (trajectories, ``Response``, speed
sweeps), ``te`` (thin-slice loaded TE, tip relief, crowning, deviations; ``geometric_model``: the
``MultiHarmonicGear`` from the geometry), ``iso`` (ISO 1328-1 deviations, ISO 6336-1 method B
``iso_kv``), ``compare`` (seed model next to the geometric one, events in rpm), ``design``
(design maps over speed x backlash, danger zones in rpm, bifurcation curves,
basin robustness; ``docs/design.md``).  See ``docs/gears.md``.
"""

from . import compare as compare  # seed vs geometric model, events in rpm
from . import design as design  # design maps, danger zones, curves, basin robustness
from .design import (
    DangerZone,
    basin_robustness,
    bifurcation_curves,
    danger_zones,
    design_map,
    format_danger_zones,
)
from .fluctuation import contact_line_length, fluctuation_harmonic, fluctuation_peak
from .geometry import HelicalPair
from .iso import iso1328_deviations, iso_kv, plot_kv, resonance_speed_rpm
from .operating import Conventions, OperatingPoint, Scaling, from_model, torque_of_Wm
from .outputs import (
    Response,
    SpeedSweep,
    Trajectory,
    measured_te,
    response,
    run_up_down,
    simulate,
    speed_sweep,
    static_state,
    sweep_models,
)
from .te import Deviations, Modifications, TipRelief, geometric_model, loaded_te

__all__ = [
    "Conventions",
    "DangerZone",
    "Deviations",
    "Modifications",
    "TipRelief",
    "basin_robustness",
    "compare",
    "bifurcation_curves",
    "danger_zones",
    "design",
    "design_map",
    "format_danger_zones",
    "HelicalPair",
    "OperatingPoint",
    "Response",
    "Scaling",
    "SpeedSweep",
    "Trajectory",
    "contact_line_length",
    "fluctuation_harmonic",
    "fluctuation_peak",
    "from_model",
    "geometric_model",
    "iso1328_deviations",
    "iso_kv",
    "loaded_te",
    "measured_te",
    "plot_kv",
    "resonance_speed_rpm",
    "response",
    "run_up_down",
    "simulate",
    "speed_sweep",
    "static_state",
    "sweep_models",
    "torque_of_Wm",
]

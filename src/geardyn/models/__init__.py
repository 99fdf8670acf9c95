"""Models: forced piecewise-linear systems behind one interface (``PiecewiseLinearModel``).

The extension contract is stated in ``geardyn.models.base``; each shipped model is one small
file; the seed's gear pair ``GearModel`` (``geardyn.models.gear``) is one of them.
"""

from .base import Description, LinearField, PiecewiseLinearModel, Reset, Surface, describe
from .clutch_drivetrain import ClutchDrivetrain, clutch_drivetrain
from .coulomb_oscillator import CoulombOscillator, coulomb_oscillator
from .gear import GearModel
from .gear_pair import MultiHarmonicGear
from .impact_pair import ImpactPair, impact_pair
from .lateral_torsional import AxialLateralTorsionalGear, LateralTorsionalGear
from .mechanical import (
    Clearance,
    Clutch,
    Force,
    Friction,
    MechanicalModel,
    Modulation,
    Spring,
    Stop,
    assemble,
    mechanical,
)
from .one_sided_stop import OneSidedStop, one_sided_stop
from .two_clearance import TwoClearance

__all__ = ["AxialLateralTorsionalGear", "Clearance", "Clutch", "ClutchDrivetrain",
           "CoulombOscillator", "Description", "Force", "Friction", "GearModel", "ImpactPair",
           "LateralTorsionalGear", "LinearField", "MechanicalModel", "Modulation",
           "MultiHarmonicGear", "OneSidedStop", "PiecewiseLinearModel", "Reset", "Spring", "Stop",
           "Surface", "TwoClearance", "assemble", "clutch_drivetrain", "coulomb_oscillator",
           "describe", "impact_pair", "mechanical", "model_class", "one_sided_stop",
           "shipped_models"]


def shipped_models() -> dict:
    """The shipped models by name (the CLI's ``--model`` and a study file's ``[model] kind``):
    ``gear_pair`` is the seed's ``GearModel`` (with the seed study's phi = pi preset)."""
    return {"gear_pair": GearModel, "multi_harmonic_gear": MultiHarmonicGear,
            "one_sided_stop": OneSidedStop, "impact_pair": ImpactPair,
            "two_clearance": TwoClearance, "lateral_torsional": LateralTorsionalGear,
            "axial_lateral_torsional": AxialLateralTorsionalGear,
            "coulomb_oscillator": CoulombOscillator, "clutch_drivetrain": ClutchDrivetrain}


def model_class(name: str):
    """A shipped model by name, or a user's model class ``"package.module:ClassName"``."""
    import importlib

    if not isinstance(name, str):
        raise TypeError(f"a model name must be a string, got {name!r}")
    shipped = shipped_models()
    if name in shipped:
        return shipped[name]
    if ":" not in name:
        raise ValueError(f"unknown model {name!r}; shipped models are {sorted(shipped)}, or give "
                         f"a model class as 'package.module:ClassName'")
    module, _, attr = name.partition(":")
    try:
        cls = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"cannot import the model class {name!r}: {exc}") from None
    if not (isinstance(cls, type) and issubclass(cls, PiecewiseLinearModel)):
        raise TypeError(f"{name!r} is not a geardyn.models.PiecewiseLinearModel subclass")
    return cls

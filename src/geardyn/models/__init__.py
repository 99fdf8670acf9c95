"""Models: forced piecewise-linear systems behind one interface (``PiecewiseLinearModel``).

The extension contract is stated in ``geardyn.models.base``; each shipped model is one small
file.  The seed's gear pair is ``geardyn.GearModel`` (``geardyn.model``), which implements the
same interface.
"""

from .base import Description, LinearField, PiecewiseLinearModel, Reset, Surface, describe
from .gear_pair import MultiHarmonicGear
from .impact_pair import ImpactPair, impact_pair
from .one_sided_stop import OneSidedStop, one_sided_stop
from .two_clearance import TwoClearance

__all__ = ["Description", "ImpactPair", "LinearField", "MultiHarmonicGear", "OneSidedStop",
           "PiecewiseLinearModel", "Reset", "Surface", "TwoClearance", "describe",
           "impact_pair", "one_sided_stop"]

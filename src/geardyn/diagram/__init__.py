"""Global dynamics: multi-initial-condition bifurcation diagrams, attractor census, hysteresis,
parameter planes and the seed study's Figure 1.

* ``bifurcation_diagram(model, param, values, ...)`` -> xarray Dataset (``sweep``: the front
  end of ``settings``, ``engine``, ``distributed`` and ``assembly``)
* ``census_table``, ``hysteresis_intervals``, ``coexistence_intervals`` (``census``)
* ``parameter_plane`` (``plane``): attractor type and largest exponent over a 2-D plane, of the
  gear pair (its engine) or any model (``model_plane``); ``scheduler=`` runs the diagram and the
  plane on the dask scale-out (``geardyn.scaleout``)
* ``run_record(ds)`` (``runlog``): what one call did (wall time, scheduler, pieces computed and
  skipped), kept apart from the Dataset's attrs so that identical runs write identical files
* ``geardyn.diagram.study.run_figure1`` (imported lazily: it pulls in matplotlib)
"""

from .census import census_table, coexistence_intervals, hysteresis_intervals
from .classify import CHAOS_MARGIN, MOTIONS
from .engine import ChunkEvent
from .model_diagram import model_diagram
from .plane import model_plane, parameter_plane
from .runlog import run_record
from .settings import initial_conditions
from .sweep import bifurcation_diagram

__all__ = [
    "model_diagram",
    "model_plane",
    "CHAOS_MARGIN",
    "MOTIONS",
    "ChunkEvent",
    "bifurcation_diagram",
    "census_table",
    "coexistence_intervals",
    "hysteresis_intervals",
    "initial_conditions",
    "parameter_plane",
    "run_record",
]

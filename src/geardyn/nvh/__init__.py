"""NVH views of a gear pair in engineering units (``docs/nvh.md``).

* ``runup_signal`` + ``waterfall``: a run-up (``geardyn.run_up``) as a waterfall / Campbell map
  of the dynamic transmission error or mesh force against speed, with mesh-order lines;
* ``order_cuts`` (from the waterfall) and ``order_track`` (order tracking in the mesh angle);
* ``dte_spectrum``: the spectrum at one speed, in Hz and in mesh orders;
* ``contact_loss``: contact-loss and back-side contact fractions and impacts per mesh period
  against speed, from the exact events of ``geardyn.simulate``;
* ``runup_views``: the waterfall, order cuts and per-period contact fractions of one run-up in
  one Dataset (for a study part or a report).

Each returns an ``xarray.Dataset`` with units and long names; ``geardyn.plots.nvh`` draws them;
``geardyn nvh`` runs them from the command line.  With a ``geardyn.gears.Scaling`` the axes are
rpm, s and Hz and the DTE is in um, the force in N; without one everything is dimensionless.
"""

from .contact import contact_fractions, contact_loss
from .observable import Observable, flank_levels, observable
from .orders import order_cuts, order_track
from .signal import runup_signal
from .spectrum import dte_spectrum
from .units import Units
from .views import runup_views
from .waterfall import WINDOWS, waterfall

__all__ = ["WINDOWS", "Observable", "Units", "contact_fractions", "contact_loss", "dte_spectrum",
           "flank_levels", "observable", "order_cuts", "order_track", "runup_signal",
           "runup_views", "waterfall"]

"""Every part runner of a study by part kind (``RUNNERS``) and the kinds whose work directory
keeps resumable pieces (``RESUMABLE``): the seed study's parts (``geardyn.study.parts``), the
generic parts of a study on any model (``geardyn.study.model_parts``), the harmonic-balance
part (``geardyn.study.frf_part``, on the seed gear pair or any model) and the NVH part
(``geardyn.study.nvh_part``)."""

from __future__ import annotations

from collections import ChainMap

from . import model_parts as MP
from . import parts as P
from .frf_part import run_frf_part
from .nvh_part import run_nvh_part

#: a view of the packages' own tables (a runner replaced there is the one that runs)
RUNNERS = ChainMap({"frf": run_frf_part, "model_frf": run_frf_part, "nvh": run_nvh_part},
                   MP.RUNNERS, P.RUNNERS)
RESUMABLE = P.RESUMABLE + MP.RESUMABLE + ("frf", "model_frf", "nvh")

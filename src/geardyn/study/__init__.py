"""Studies: TOML study files, the built-in seed study, resumable runs into a run directory.

```python
from geardyn.report import build_report
from geardyn.study import load, load_profile, run_study
study = load_profile("quick")            # or load("my_study.toml")
res = run_study(study, "results/quick", report=build_report)  # parts, hashes, resume, report
```

Modules: ``spec`` (the study and its parts), ``schema`` (the tables and keys), ``convert``
(the value converters), ``resolve`` (validation), ``profiles`` (built-in ``quick`` /
``full``), ``runner`` (run directories, hashes, resume, timings; it is given the report
builder), ``registry`` (every part runner by kind), ``parts`` / ``model_parts`` /
``frf_part`` / ``nvh_part`` (the parts, wrapping the packages' drivers), ``pieces`` (resumable
pieces with file hashes), ``claims`` with ``verdicts``, ``claims_figures``, ``claims_basins``
(the seed's claims and their measurement).
"""

from .profiles import PROFILES, load_profile, profile_text
from .runner import RunDirError, RunResult, run_study, timing_table
from .spec import PartSpec, SpecError, Study, load, load_text, parse_number

__all__ = ["PROFILES", "PartSpec", "RunDirError", "RunResult", "SpecError", "Study", "load",
           "load_profile", "load_text", "parse_number", "profile_text", "run_study",
           "timing_table"]

"""Studies: TOML study files, the built-in seed study, resumable runs into a run directory.

```python
from geardyn.study import load, load_profile, run_study
study = load_profile("quick")            # or load("my_study.toml")
res = run_study(study, "results/quick")  # parts, hashes, resume, report.md / report.html
```

Modules: ``spec`` (schema and validation), ``profiles`` (built-in ``quick`` / ``full``),
``runner`` (run directories, hashes, resume, timings), ``parts`` (the parts, wrapping the
packages' study drivers), ``claims`` (the seed's claims and their measurement).
"""

from .profiles import PROFILES, load_profile, profile_text
from .runner import RunDirError, RunResult, run_study, timing_table
from .spec import PartSpec, SpecError, Study, load, load_text, parse_number

__all__ = ["PROFILES", "PartSpec", "RunDirError", "RunResult", "SpecError", "Study", "load",
           "load_profile", "load_text", "parse_number", "profile_text", "run_study",
           "timing_table"]

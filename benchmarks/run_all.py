"""Run every benchmark (``benchmarks/bench_*.py``, each exposing ``main()``) and print a summary.

Each benchmark prints its own figures as ratios against a baseline measured in the same run;
nothing is asserted.  ``python benchmarks/run_all.py map diagram`` runs a subset.
"""

from __future__ import annotations

import importlib.util
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).parent


def main(selected: list[str]) -> int:
    sys.path.insert(0, str(HERE))
    files = sorted(HERE.glob("bench_*.py"))
    if selected:
        files = [f for f in files if f.stem.removeprefix("bench_") in selected]
    failures = 0
    for path in files:
        print(f"\n=== {path.stem} ===", flush=True)
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        t0 = time.perf_counter()
        try:
            spec.loader.exec_module(mod)
            mod.main()
        except Exception:  # report and go on with the next benchmark
            failures += 1
            traceback.print_exc()
        print(f"--- {path.stem}: {time.perf_counter() - t0:.1f} s wall", flush=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

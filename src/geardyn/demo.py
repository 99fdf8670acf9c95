"""``python -m geardyn.demo --out DIR``: the quick seed study end to end (``make demo``).

Runs ``geardyn reproduce --profile quick --out DIR --update`` (Figure 1, Figure 2, the basins of
intervals A and B and the phase-convention comparison at reduced resolution, resumable) and
prints the path of the report.
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    from .cli.main import run

    parser = argparse.ArgumentParser(prog="python -m geardyn.demo", description=__doc__)
    parser.add_argument("--out", default="results/demo", help="run directory")
    parser.add_argument("--progress", default="auto", choices=("auto", "bar", "plain", "quiet"))
    args = parser.parse_args(argv)
    # --update: a results directory from an older version is brought up to date (only the
    # parts whose settings or numerics changed are recomputed) instead of refused
    code = run(["reproduce", "--profile", "quick", "--out", args.out, "--update",
                "--progress", args.progress])
    if code == 0:
        from pathlib import Path

        print(f"report: {Path(args.out).resolve() / 'report.html'}")
    return code


if __name__ == "__main__":
    sys.exit(main())

"""``geardyn report RUN_DIR``: (re)build the report of a run directory."""

from __future__ import annotations

from pathlib import Path

import click

from .common import emit, json_option
from .study import claims_line


@click.command("report", epilog="\b\nExample:\n  geardyn report results/quick")
@click.argument("run_dir", type=click.Path(path_type=Path))
@json_option
def report(run_dir, as_json):
    """Rebuild report.md, report.html and claims.{csv,md,json} of RUN_DIR from its stored
    results (no recomputation); parts that have not finished read 'not run'."""
    if not run_dir.is_dir():
        raise click.UsageError(f"{run_dir}: no such run directory")
    if not (run_dir / "run.json").is_file():
        raise click.UsageError(f"{run_dir}: not a geardyn run directory (no run.json)")

    from ..report import build_report
    from ..storage import LOCK_NAME, directory_lock

    # a study still writing this directory holds its lock: refuse rather than read half-written
    # results
    with directory_lock(run_dir, f"a geardyn process is writing {run_dir} (it holds the lock "
                        f"{run_dir / LOCK_NAME}); run 'geardyn report' when it has finished"):
        info = build_report(run_dir)
    text = "\n".join([claims_line(info),
        f"report: {info['report_html']}", f"        {info['report_md']}"]
        + ([f"parts not finished: {', '.join(info['missing_parts'])}"]
           if info["missing_parts"] else []))
    emit(as_json, info, text)
    return 0

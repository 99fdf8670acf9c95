"""``geardyn reproduce``: the built-in seed study."""

from __future__ import annotations

from pathlib import Path

import click

from .common import OutDir, emit, json_option, limit_options
from .study import execute, progress_option


@click.command("reproduce", epilog="\b\nExamples:\n"
               "  geardyn reproduce --profile quick --out results/demo\n"
               "  geardyn reproduce --profile full --out results/full\n"
               "  geardyn reproduce --profile full --print-study")
@click.option("--profile", type=click.Choice(("quick", "full")), default="quick",
              show_default=True,
              help="quick: every part at reduced resolution (<= 5 min on 2 cores); full: the "
                   "seed's resolution (<= 30 min)")
@click.option("--out", type=OutDir(file_okay=False, path_type=Path), default=None,
              help="run directory [default: results/<profile>]")
@click.option("--print-study", is_flag=True,
              help="print the profile's study file (TOML) and exit (with --json: as the "
                   "string field study_toml)")
@progress_option
@json_option
@limit_options
def reproduce(profile, out, print_study, update, no_report, progress, as_json):
    """Reproduce the seed study: Figure 1 (b = 0.2, 0.6), Figure 2 (continuation at b = 0.6
    and 0.2), the basins in intervals A and B, and the phase-convention comparison, then the
    report with the table of the seed's claims against this run."""
    from ..study import load_profile, profile_text

    if print_study:
        if as_json:
            emit(True, {"profile": profile, "study_toml": profile_text(profile)}, "")
        else:
            click.echo(profile_text(profile), nl=False)
        return 0
    st = load_profile(profile)
    out = Path("results") / profile if out is None else out
    return execute(st, out, update, no_report, progress, as_json)

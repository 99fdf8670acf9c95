"""``geardyn study FILE``: run a study file into a run directory."""

from __future__ import annotations

from pathlib import Path

import click

from .common import OutDir, emit, json_option, limit_options


def progress_option(f):
    f = click.option("--progress", type=click.Choice(("auto", "bar", "plain", "quiet")),
                     default="auto", show_default=True,
                     help="progress display on stderr (auto: bars on a terminal, lines "
                          "otherwise)")(f)
    f = click.option("--update", is_flag=True,
                     help="the run directory holds other settings: recompute only the parts "
                          "whose settings changed (and drop parts no longer in the study)")(f)
    f = click.option("--no-report", is_flag=True, help="skip report.md / report.html")(f)
    return f


def claims_line(report: dict) -> str:
    """The claims summary of a report (``geardyn.report.build_report``'s answer): the verdict
    counts of the seed study, or none for a study on ``[model] kind``."""
    if report.get("model"):
        return (f"claims: none (the seed's claims are about the seed gear pair; this study's "
                f"model is {report['model']})")
    return f"claims: {report['claims']} checked, " + ", ".join(
        f"{v} {k}" for k, v in report["counts"].items() if v)


def execute(study, out: Path, update: bool, no_report: bool, progress: str,
            as_json: bool) -> int:
    from ..report import build_report
    from ..study import run_study, timing_table

    res = run_study(study, out, update=update, progress=progress,
                    report=None if no_report else build_report)
    data = {"run_dir": str(res.path), "study": study.name, "seconds": res.seconds,
            "parts": [o.__dict__ for o in res.outcomes], "report": res.report}
    lines = [timing_table(res)]
    if res.report:
        lines.append(claims_line(res.report))
        lines.append(f"report: {res.report['report_html']}")
        lines.append(f"        {res.report['report_md']}")
    else:
        lines.append(f"results: {res.path}")
    emit(as_json, data, "\n".join(lines))
    return 0


@click.command("study", epilog="\b\nExamples:\n"
               "  geardyn study my_study.toml --out results/mine\n"
               "  geardyn reproduce --profile quick --print-study > my_study.toml  "
               "# a template")
@click.argument("file", type=click.Path(path_type=Path))
@click.option("--out", type=OutDir(file_okay=False, path_type=Path), default=None,
              help="run directory [default: results/<study name>]")
@progress_option
@json_option
@limit_options
def study(file, out, update, no_report, progress, as_json):
    """Run the study file FILE (TOML; see docs/study.md): every part whose settings are not
    already computed in the run directory, then the report.  Without [model] kind it is a
    study of the seed gear pair (claims table included); with [model] kind = "impact_pair" (any
    shipped model, or a user's "package.module:ClassName") and the model's parameters, the
    generic parts [diagram], [continuation], [lyapunov] and [basins] run on that model.  A run
    that was interrupted or killed resumes where it stopped when started again with the same
    file and --out."""
    from ..study import load

    st = load(file)
    out = Path("results") / st.name if out is None else out
    return execute(st, out, update, no_report, progress, as_json)

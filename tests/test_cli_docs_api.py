"""docs/study.md's Python API example (``geardyn.study.load``, ``run_study``,
``geardyn.report.build_report``) runs as written and prints what its comments say."""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "study.md"


def test_study_api_example_runs_as_written(capsys):
    text = DOC.read_text()
    section = text.split("## The Python API of studies and reports", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, "the section holds one python example"
    exec(compile(blocks[0], f"{DOC}:python API example", "exec"), {})
    out = capsys.readouterr().out.splitlines()
    # every '# <expected>' comment of a print line is what that line printed
    expected = [m.group(1).strip() for m in re.finditer(r"^print\(.*\)\s+# (.*)$", blocks[0],
                                                        flags=re.M)]
    assert len(expected) == len(out) == 4, (expected, out)
    assert out == expected

"""docs/harmonic-balance.md: the worked example runs and prints what the page says."""

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "harmonic-balance.md"


def test_worked_example_runs_and_prints_the_documented_output(capsys):
    text = DOC.read_text()
    code = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(code) == 1
    exec(compile(code[0], str(DOC), "exec"), {})
    out = capsys.readouterr().out.strip().splitlines()
    shown = text.split("prints\n\n```\n", 1)[1].split("```", 1)[0].strip().splitlines()
    assert out == shown

"""The worked example of docs/nvh.md runs as written and prints what the page says."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

DOC = Path(__file__).resolve().parents[1] / "docs" / "nvh.md"


def test_the_worked_example_prints_the_documented_lines(capsys):
    text = DOC.read_text()
    code = text.split("```python\n")[1].split("```")[0]
    namespace = {}
    exec(compile(code, str(DOC), "exec"), namespace)
    out = capsys.readouterr().out.splitlines()
    documented = text.split("prints (")[1].split("```\n")[1].split("```")[0].splitlines()
    assert out == documented
    assert set(namespace["figs"]) == {"waterfall", "order_cuts", "spectrum", "contact_loss"}

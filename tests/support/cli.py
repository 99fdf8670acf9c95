"""The CLI's bad-input rule, checked in process: exit code 2, one line ``geardyn: error: ...``
on stderr naming what is wrong, no traceback."""

from __future__ import annotations

from geardyn.cli.main import run


def check_usage_error(capsys, argv, *needles) -> str:
    """Run ``geardyn argv`` and assert the rule; every needle must appear in the line (case
    ignored).  Returns the line."""
    code = run(argv)
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert code == 2, (argv, code, cap.err, cap.out)
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("geardyn: error: "), lines[0]
    assert "Traceback" not in cap.err and "Traceback" not in cap.out
    for n in needles:
        assert n.lower() in lines[0].lower(), (n, lines[0])
    return lines[0]

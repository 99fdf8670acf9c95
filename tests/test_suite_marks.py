"""The ``slow`` marks of tests/conftest.py name tests that exist (a renamed test would
otherwise silently move back into ``make test-fast``)."""

from __future__ import annotations

import ast
from pathlib import Path

from conftest import SLOW_TESTS, is_slow

ROOT = Path(__file__).resolve().parent.parent


def _test_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
            and n.name.startswith("test")}


def test_every_slow_entry_names_an_existing_test():
    for entry in SLOW_TESTS:
        file, _, name = entry.partition("::")
        path = ROOT / file
        assert path.is_file(), f"SLOW_TESTS names a missing file: {entry}"
        if name:
            assert name in _test_names(path), f"SLOW_TESTS names a missing test: {entry}"


def test_is_slow_matches_whole_modules_and_parametrised_ids():
    assert is_slow("tests/test_report_browser.py::test_report_is_self_contained")
    assert is_slow("tests/test_readme.py::test_readme_example_runs[x]")
    assert not is_slow("tests/test_readme.py::test_readme_example_runs_other")
    assert not is_slow("tests/test_report_browser_extra.py::test_x")

"""The Examples of every public name in the API reference (docs/api/index.rst) run as doctests,
so the documented calls and their printed results stay true."""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest

API = Path(__file__).resolve().parents[1] / "docs" / "api" / "index.rst"
NAMES = re.findall(r"^   (geardyn\.[\w.]+)$", API.read_text(), flags=re.M)


def _resolve(dotted: str):
    """The object of a dotted public name, attribute by attribute from the package (so
    ``geardyn.lyapunov`` is the function, not its submodule)."""
    parts = dotted.split(".")
    obj = importlib.import_module(parts[0])
    for attr in parts[1:]:
        obj = getattr(obj, attr)
    return obj


def test_the_reference_lists_the_front_doors():
    assert len(NAMES) >= 10 and "geardyn.strobe" in NAMES


@pytest.mark.parametrize("name", NAMES)
def test_examples_run(name):
    obj = _resolve(name)
    tests = doctest.DocTestFinder(recurse=False).find(obj, name, globs={})
    examples = [t for t in tests if t.examples]
    assert examples, f"{name} has no Examples"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for t in examples:
        runner.run(t)
    assert runner.failures == 0, f"{name}: {runner.failures} failing example(s)"

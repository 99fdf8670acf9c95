"""The lock file: every install (make test / demo / bench, CI's .ci/run through make test) gets
the versions CI tested, and those versions satisfy pyproject.toml's ranges (issue 18)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]


def _pins() -> dict:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        name, sep, version = line.partition("==")
        assert sep and version, f"constraints.txt: {line!r} is not an exact pin name==version"
        pins[canonicalize_name(name)] = version
    return pins


def test_lock_pins_every_declared_dependency_within_its_range():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    reqs = project["dependencies"] + extras["test"] + extras["docs"]
    pins = _pins()
    for spec in reqs:
        req = Requirement(spec)
        name = canonicalize_name(req.name)
        assert name in pins, f"{req.name} (pyproject.toml) is not pinned in constraints.txt"
        assert req.specifier.contains(pins[name], prereleases=True), \
            f"constraints.txt pins {req.name}=={pins[name]}, outside pyproject's {req.specifier}"
    for core in ("numpy", "scipy", "numba", "llvmlite"):
        assert core in pins


def test_every_make_target_installs_from_the_lock():
    mk = (ROOT / "Makefile").read_text()
    stamp_rule = re.search(r"^\$\(STAMP\):(.*)$", mk, re.M)
    assert stamp_rule and "$(LOCK)" in stamp_rule.group(1)   # a new lock reinstalls .venv
    assert re.search(r"^LOCK\s*:=\s*constraints\.txt$", mk, re.M)
    installs = [ln for ln in mk.splitlines() if "pip install" in ln and "-e" in ln]
    venv = [ln for ln in installs if "$(PY)" in ln]
    assert venv and all("-c $(LOCK)" in ln for ln in venv)
    for target in ("demo", "test", "test-fast", "bench", "lint", "docs"):
        assert re.search(rf"^{target}: \$\(STAMP\)", mk, re.M), target
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci and "make docs" in ci

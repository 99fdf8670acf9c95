# geardyn: every target creates .venv and installs what it needs.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# the locked versions (the ones CI tested); pyproject.toml keeps the supported ranges
LOCK   := constraints.txt
LOCKENV := .lock-venv

.PHONY: demo test test-fast bench lint docs lock golden clean

$(STAMP): pyproject.toml $(LOCK)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c $(LOCK) -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m geardyn.demo --out results/demo

test: $(STAMP)
	$(PY) -m ruff check src tests benchmarks
	$(PY) -m pytest -q

# the suite without the long end-to-end tests (marked slow in tests/conftest.py)
test-fast: $(STAMP)
	$(PY) -m ruff check src tests benchmarks
	$(PY) -m pytest -q -m "not slow"

bench: $(STAMP)
	$(PY) benchmarks/run_all.py

# the docs pages and the API reference from the numpydoc docstrings; warnings are errors
# (numpydoc checks that every documented public name has Parameters, Returns and Examples)
docs: $(STAMP)
	$(PY) -m pip install --quiet -c $(LOCK) -e '.[docs]'
	$(PY) -m sphinx -E -W --keep-going -b html -q docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

lint: $(STAMP)
	$(PY) -m ruff check src tests benchmarks

# regenerate constraints.txt: resolve pyproject.toml's ranges afresh in a scratch venv and
# freeze what was installed (then `make test` reinstalls .venv from the new lock)
lock:
	rm -rf $(LOCKENV)
	$(PYTHON) -m venv $(LOCKENV)
	$(LOCKENV)/bin/python -m pip install --quiet --upgrade pip
	$(LOCKENV)/bin/python -m pip install --quiet -e '.[test,docs]'
	{ sed -n '/^#/p' $(LOCK); $(LOCKENV)/bin/python -m pip freeze --exclude-editable; } > $(LOCK).new
	mv $(LOCK).new $(LOCK)
	rm -rf $(LOCKENV)

# regenerate the golden claims of the quick study (tests/test_golden.py) after a deliberate change
golden: $(STAMP)
	rm -rf results/golden
	$(PY) -m geardyn.cli.main reproduce --profile quick --out results/golden --progress quiet
	mkdir -p tests/data/golden
	cp results/golden/claims.json tests/data/golden/claims_quick.json

clean:
	rm -rf $(VENV) $(LOCKENV) results .pytest_cache docs/_build docs/api/generated

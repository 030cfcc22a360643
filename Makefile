# Set-up and everyday jobs. Every target builds the project's own virtual
# environment first, so a fresh checkout needs only python3, git and make.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

VENV1  := .venv-numpy1
STAMP1 := $(VENV1)/.installed

.PHONY: demo test test-numpy1 lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The same package against numpy 1.26 (what Blender's bundled Python ships).
$(STAMP1): pyproject.toml
	$(PYTHON) -m venv $(VENV1)
	$(VENV1)/bin/python -m pip install --quiet --upgrade pip
	$(VENV1)/bin/python -m pip install --quiet 'numpy>=1.26,<2' -e '.[dev]'
	touch $(STAMP1)

demo: $(STAMP)
	$(VENV)/bin/palooza demo --out demo-output

test: $(STAMP)
	$(PY) -m pytest -q

test-numpy1: $(STAMP1)
	$(VENV1)/bin/python -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) $(VENV1) demo-output build src/*.egg-info

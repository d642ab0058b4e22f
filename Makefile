# Two entry points for a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
PYTEST_ARGS ?=

.PHONY: install demo test test-slow test-all smoke lint docs dist mutation clean

STAMP_ALL := $(VENV)/.installed-all-stamp

# The lean install: the package, MuJoCo (the maze envs), and what the fast tests need.
$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e ".[dev,mujoco]"
	touch $(STAMP)

# Everything else the tests can use: Minari (+ jax), pyarrow, rl-zoo3 + Optuna, the docs.
$(STAMP_ALL): $(STAMP)
	$(PY) -m pip install -q -c constraints.txt -e ".[all]"
	touch $(STAMP_ALL)

install: $(STAMP)

demo: $(STAMP)
	$(PY) examples/quickstart.py

# The fast set; slow end-to-end tests are run by `make test-all` or `make smoke`.
test: $(STAMP)
	$(PY) -m pytest -q -m "not slow" $(PYTEST_ARGS)

# The slow end-to-end tests alone (CI runs them after the fast set).
test-slow: $(STAMP_ALL)
	$(PY) -m pytest -q -m slow $(PYTEST_ARGS)

test-all: $(STAMP_ALL)
	$(PY) -m pytest -q $(PYTEST_ARGS)

# One short end-to-end run: the quickstart pipeline with tiny budgets (it must run through),
# then the learning check, which fails if the learned reward does not rank the expert's states
# first or a fresh learner on it does not beat random by a clear margin.
smoke: $(STAMP)
	$(PY) examples/quickstart.py --quick
	$(PY) -m pytest -q tests/test_learning.py

lint: $(STAMP)
	$(PY) -m ruff check airl_wrappers tests examples benchmarks
	$(PY) -m ruff format --check airl_wrappers tests examples benchmarks
	$(PY) -m mypy

# The docs site, warnings as errors (mkdocs.yml sets strict).
docs: $(STAMP_ALL)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

dist: $(STAMP)
	rm -rf dist
	$(PY) -m build --outdir dist .

# Mutation testing of the core modules (benchmarks/mutation_units.py: UNITS); slow,
# not part of CI. The last score and the surviving mutants: docs/mutation.md.
mutation: $(STAMP)
	$(PY) -m pip install -q -c constraints.txt "mutmut==3.10.0"
	# Each core module against its own fast tests, in copies under build/mutation-units (it sets
	# one OpenMP thread: mutmut forks its workers from a process that has run torch).
	$(PY) -m benchmarks.mutation_units --each --modules all

clean:
	rm -rf $(VENV) dist build site mutants *.egg-info .pytest_cache .mypy_cache .ruff_cache

# Two commands on a fresh machine: `make figures` and `make test`.
# Each bootstraps .venv from environment.txt when it is missing or older than environment.txt,
# then compiles the built-in laws and vessel loops into the on-disk cache (a no-op when cached).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# pytest-xdist workers (one per core); `make test WORKERS=0` runs in one process
WORKERS ?= auto

.PHONY: figures test test-fast warm notebooks venv bench clean docs

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	touch $(STAMP)

# compile once, before the workers start, what every command would otherwise compile first
warm: $(STAMP)
	$(VENV)/bin/usvlos cache warm

figures: warm
	MPLBACKEND=Agg $(PY) -m usvlos.paper.figures --out figures

# everything CI runs: unit tests, slow tests, doctests and the notebooks under nbval
test: warm
	$(PY) -m ruff check usvlos tests benchmarks
	$(PY) -m pytest -q -n $(WORKERS) --dist loadfile

# the unit tests without the slow ones (no new processes that compile, no notebooks)
test-fast: warm
	$(PY) -m pytest -q -n $(WORKERS) --dist loadfile -m "not slow" tests

notebooks: $(STAMP)
	for nb in notebooks/*.ipynb; do $(VENV)/bin/jupyter-execute --inplace $$nb || exit 1; done

docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -b html docs docs/_build/html

bench: $(STAMP)
	$(PY) benchmarks/bench_simulate.py
	$(PY) benchmarks/bench_own_law.py
	$(PY) benchmarks/bench_store.py
	$(PY) benchmarks/bench_one_run_floor.py
	$(PY) benchmarks/bench_animation.py

clean:
	rm -rf $(VENV) build *.egg-info

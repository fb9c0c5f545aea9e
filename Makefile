# Two commands on a fresh machine: `make figures` and `make test`.
# Each bootstraps .venv from environment.txt when it is missing or older than environment.txt.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: figures test notebooks venv bench clean docs

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r environment.txt
	touch $(STAMP)

figures: $(STAMP)
	MPLBACKEND=Agg $(PY) -m usvlos.paper.figures --out figures

test: $(STAMP)
	$(PY) -m ruff check usvlos tests benchmarks
	$(PY) -m pytest -q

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

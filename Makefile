VENV ?= .venv
PY := $(VENV)/bin/python
VENV_STAMP := $(VENV)/.installed

.PHONY: install demo static test bench seed clean

$(VENV_STAMP): pyproject.toml
	@echo "setting up .venv: installing phonenav and its dependencies (first run only, about a minute)"
	test -d $(VENV) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	@echo "compiling the numba kernels into their cache by measuring a simulated box (first run only)"
	$(PY) -m phonenav.cli.main demo --out $(VENV)/warmup > /dev/null
	touch $(VENV_STAMP)

install: $(VENV_STAMP)

demo: $(VENV_STAMP)
	$(VENV)/bin/phonenav demo --out demo-out

seed: $(VENV_STAMP)
	$(VENV)/bin/phonenav seed --out phonenav-seed

# The import contracts (pyproject.toml [tool.importlinter], the layers of ARCHITECTURE.md) and the
# type checker on src/. Order-only on the install, so that `make static VENV=...` with another
# checkout's venv checks this tree without reinstalling anything.
static: | $(VENV_STAMP)
	PYTHONPATH=src $(VENV)/bin/lint-imports --no-cache
	$(PY) -m mypy

test: $(VENV_STAMP) static
	$(PY) -m pytest -n 2 tests

bench: $(VENV_STAMP)
	$(PY) benchmarks/run.py

clean:
	rm -rf .venv build dist src/*.egg-info demo-out phonenav-seed

PY := .venv/bin/python
VENV_STAMP := .venv/.installed

.PHONY: install demo test bench seed clean

$(VENV_STAMP): pyproject.toml
	@echo "setting up .venv: installing phonenav and its dependencies (first run only, about a minute)"
	test -d .venv || python3 -m venv .venv
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	@echo "compiling the numba kernels into their cache by measuring a simulated box (first run only)"
	$(PY) -m phonenav.cli.main demo --out .venv/warmup > /dev/null
	touch $(VENV_STAMP)

install: $(VENV_STAMP)

demo: $(VENV_STAMP)
	.venv/bin/phonenav demo --out demo-out

seed: $(VENV_STAMP)
	.venv/bin/phonenav seed --out phonenav-seed

test: $(VENV_STAMP)
	$(PY) -m pytest -n 2 tests

bench: $(VENV_STAMP)
	$(PY) benchmarks/run.py

clean:
	rm -rf .venv build dist src/*.egg-info demo-out phonenav-seed

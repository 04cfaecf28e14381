# Two entry points on a fresh machine with python3 (with its venv module) and make: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
HASH := $(shell $(PYTHON) -c "import hashlib;print(hashlib.sha1(open('pyproject.toml','rb').read()).hexdigest()[:12])")
RUNTIME := $(VENV)/.runtime-$(HASH)
TESTING := $(VENV)/.testing-$(HASH)

.PHONY: demo test test-fast lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# The runtime dependencies only (what `screw` needs), screw itself editable.
$(RUNTIME): | $(BIN)/python
	$(BIN)/python -m pip install -q -e .
	rm -f $(VENV)/.runtime-* $(VENV)/.installed-*
	touch $@

# Plus the test extras (pytest, hypothesis, scipy, ruff, Pinocchio, setuptools for the wheel test).
$(TESTING): $(RUNTIME)
	$(BIN)/python -m pip install -q -e '.[test]'
	rm -f $(VENV)/.testing-*
	touch $@

demo: $(RUNTIME)
	$(BIN)/screw fk panda 0 -0.785 0 -2.356 0 1.571 0.785
	$(BIN)/screw jacobian panda 0 -0.785 0 -2.356 0 1.571 0.785 --frame body
	$(BIN)/screw singular ur5 0.3 -1.2 1.4 -0.5 0.8 0.2
	$(BIN)/screw singular ur5 0 -1.57 1.2 0 0 0; [ $$? -eq 1 ] && echo "-> exit 1: singular"
	@echo "screw is in $(BIN): run '. $(BIN)/activate' to put it on PATH (or 'pipx install .')"

lint: $(TESTING)
	$(BIN)/ruff check .
	$(BIN)/mypy screwcli

# The whole suite, which includes tests/test_install.py: a wheel built, installed into a fresh venv, run there.
test: lint
	$(BIN)/python -m pytest -q

# What a contributor runs while working: the suite without the slow tests and the wheel build (markers in
# pyproject.toml; docs/design.md says what they leave out), the property tests on 10 examples each instead of
# 60, and the docstring examples of the library as pytest collects them (conftest.py's namespace), in one run
# on every core (pytest-xdist: a worker per core).
test-fast: $(TESTING)
	SCREW_HYPOTHESIS_EXAMPLES=10 $(BIN)/python -m pytest -q -n auto --dist worksteal -m "not slow and not wheel" \
		--doctest-modules tests screwcli

bench: $(TESTING)
	$(BIN)/python tests/benchmarks/bench_kinematics.py
	@if [ -f tests/benchmarks/bench_startup.py ]; then $(BIN)/python tests/benchmarks/bench_startup.py; fi
	@if [ -f tests/benchmarks/bench_scan.py ]; then $(BIN)/python tests/benchmarks/bench_scan.py; fi
	$(BIN)/python tests/benchmarks/bench_input.py
	@if [ -f tests/benchmarks/bench_ik.py ]; then $(BIN)/python tests/benchmarks/bench_ik.py; fi
	$(BIN)/python tests/benchmarks/bench_loader.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache .mypy_cache .hypothesis

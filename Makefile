# Two entry points a newcomer needs: `make demo` and `make test`.
# Each installs what it needs on first use (`make install` does only that).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# The modules of numba kernels: a change to one makes the install compile them again.
KERNELS := $(shell grep -rl --include='*.py' '^@njit' src)

.PHONY: install demo test test-all lint bench clean

install: $(BIN)/.warm

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

# Part of the install: compile the kernels into numba's on-disk cache now, so the
# first plan does not spend a minute compiling them.
$(BIN)/.warm: $(BIN)/.installed $(KERNELS)
	$(BIN)/python -m furniplan.warm
	touch $@

demo: install
	$(BIN)/furniplan demo

lint: $(BIN)/.installed
	$(BIN)/ruff check src tests bench
	$(BIN)/ruff format --check src tests bench
	$(BIN)/mypy src

# The default suite; `make test-all` adds the slow cases (every IKEA model in
# every orientation, heavy end-to-end arm plans, the million-triangle part).
test: lint install
	$(BIN)/pytest -q -m "not slow" -n auto --dist loadfile

test-all: lint install
	$(BIN)/pytest -q -n auto --dist loadfile

bench: install
	$(BIN)/python bench/sequence.py
	$(BIN)/python bench/two_arm.py
	$(BIN)/python bench/batch.py
	$(BIN)/python bench/real.py

clean:
	rm -rf $(VENV) build *.egg-info

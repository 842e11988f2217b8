# Two entry points a newcomer needs: `make demo` and `make test`.
# Each creates the virtual environment it needs on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test test-all lint bench clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

demo: $(BIN)/.installed
	$(BIN)/furniplan demo

lint: $(BIN)/.installed
	$(BIN)/ruff check src tests bench
	$(BIN)/ruff format --check src tests bench
	$(BIN)/mypy src

# The default suite; `make test-all` adds the slow cases (every IKEA model in
# every orientation, heavy end-to-end arm plans, the million-triangle part).
test: lint
	$(BIN)/pytest -q -m "not slow" -n auto --dist loadfile

test-all: lint
	$(BIN)/pytest -q -n auto --dist loadfile

bench: $(BIN)/.installed
	$(BIN)/python bench/sequence.py
	$(BIN)/python bench/two_arm.py
	$(BIN)/python bench/batch.py
	$(BIN)/python bench/real.py

clean:
	rm -rf $(VENV) build *.egg-info

# Set-up on a fresh machine is two commands:
#   make up     install what is needed and start the rig (Ctrl-C stops it)
#   make test   install what is needed and run the tests
VENV ?= .venv
PYTHON ?= python3
BIN := $(VENV)/bin

.PHONY: install browser rt-tests up test unit integration bench lint format clean

$(BIN)/hil: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(BIN)/hil

install: $(BIN)/hil

up: install
	$(BIN)/hil up

# The dashboard's end-to-end test opens the page in Debian's headless chromium.
browser:
	command -v chromium >/dev/null || (apt-get update -qq && apt-get install -y -qq chromium)

test: install browser
	$(BIN)/python -m pytest -q

unit: install
	$(BIN)/python -m pytest -q -m "not integration"

integration: install browser
	$(BIN)/python -m pytest -q -m integration

# The benchmark measures the machine's own limit with Debian's cyclictest (rt-tests).
rt-tests:
	command -v cyclictest >/dev/null || (apt-get update -qq && apt-get install -y -qq rt-tests)

bench: install rt-tests
	$(BIN)/hil bench --json bench.json

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: install
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis

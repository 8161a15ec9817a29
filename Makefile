# The two commands of the README. Each creates .venv when it is missing and installs the
# project into it (editable, with the test extra), then does its job.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: test figures clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# One pytest worker per core (pytest-xdist), tests handed out one at a time and stolen by an idle
# worker: most tests, numba's compilation above all, run on one thread, and one pytest process
# kept a 2-core machine half idle (16 min on CI; the bar is 10).
# ruff first (the formatter's check and the linter, configured in pyproject.toml): seconds.
test: $(STAMP)
	$(BIN)/ruff format --check .
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n auto --dist worksteal

figures: $(STAMP)
	$(BIN)/broken-ice figures --out figures

clean:
	rm -rf $(VENV) .broken-ice-cache

# The two commands a newcomer needs: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out/demo

.PHONY: demo test lint typecheck pytest bench chromium clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The thesis scenario end to end (3-DOF and 6-DOF IRB 1600), with its report.
demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/joulepath demo --out $(OUT)

# The report test renders report.html in headless Chromium (Debian's package).
# As root it installs the system package (said first); otherwise it says how and stops.
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "make: the report test renders report.html in Chromium, which is not installed;"; \
	    echo "make: running as root, so installing the system package now: apt-get install chromium"; \
	    echo "make: (to skip: install it yourself, or run 'make lint typecheck' and pytest -k 'not report')"; \
	    apt-get update -qq && apt-get install -y -qq chromium >/dev/null; \
	  else echo "report tests need Chromium: sudo apt-get install chromium"; exit 1; fi; }

lint: $(STAMP)
	$(BIN)/ruff check .

typecheck: $(STAMP)
	$(BIN)/mypy

pytest: $(STAMP) chromium
	MPLBACKEND=Agg $(BIN)/pytest -q

test: lint typecheck pytest

# Benchmarks print tables and write bench/results/*.json (minutes; not part of test).
bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[dev,bench]'
	MPLBACKEND=Agg $(BIN)/python bench/bench_solver.py
	MPLBACKEND=Agg $(BIN)/python bench/check_growth.py
	MPLBACKEND=Agg $(BIN)/python bench/check_electrical.py
	MPLBACKEND=Agg $(BIN)/python bench/check_scenarios_fast.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_copp.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_joint_path.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_placement.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_timelaws.py

clean:
	rm -rf $(VENV) build dist src/*.egg-info

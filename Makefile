# The two commands a newcomer needs: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out/demo

.PHONY: demo test test-slow test-kernels test-lowest docs lint typecheck pytest bench chromium clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# setup.py builds the optional compiled kernels (src/**/*.c; a C compiler is needed for
# them, else the same arithmetic runs in NumPy): a changed kernel is rebuilt here.
NATIVE_SRC := $(wildcard src/joulepath/*/*/*.c)
$(STAMP): $(BIN)/python pyproject.toml setup.py $(NATIVE_SRC)
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The thesis scenario end to end (3-DOF and 6-DOF IRB 1600), with its report.
demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/joulepath demo --out $(OUT)

# The report tests render report.html in headless Chromium (Debian's package). If it is
# missing: as root, say what is installed and why, then install it (CI does this); else
# skip those tests with a line saying so. JOULEPATH_SKIP_BROWSER=1 skips them anyway.
chromium:
	@if [ -n "$${JOULEPATH_SKIP_BROWSER:-}" ] || command -v chromium >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ]; then \
	  echo "make: the report tests load report.html in a real browser, and Chromium is missing;"; \
	  echo "make: installing Debian's package now (apt-get install chromium, ~300 MB);"; \
	  echo "make: to skip instead: JOULEPATH_SKIP_BROWSER=1 make test"; \
	  apt-get update -qq && apt-get install -y -qq chromium >/dev/null; \
	else echo "make: Chromium not found (sudo apt-get install chromium): the browser tests will be skipped"; fi

lint: $(STAMP)
	$(BIN)/ruff check .

typecheck: $(STAMP)
	$(BIN)/mypy

# Two workers (pytest-xdist), one BLAS thread each (two cores: more threads only contend);
# the ten slowest tests are listed at the end. worksteal: an idle worker takes over the
# tail of the other's queue; tests/conftest.py deals the heaviest tests out first.
# The `slow` studies (whole demo scenarios, fuzzing, multi-process placement) are left to
# `make test-slow`, which CI runs after `make test`.
PYTEST := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MPLBACKEND=Agg $(BIN)/pytest -q -n 2 \
	--dist worksteal --durations=10
pytest: $(STAMP) chromium
	@skip=$${JOULEPATH_SKIP_BROWSER:-}; command -v chromium >/dev/null 2>&1 || skip=1; \
	JOULEPATH_SKIP_BROWSER=$$skip $(PYTEST) -m "not slow"

test-slow: $(STAMP)
	$(PYTEST) -m slow

# mypy runs beside pytest (it fills the cores while workers wait on subprocesses).
test: lint
	@$(MAKE) --no-print-directory -j2 --output-sync=target typecheck pytest

# The solver and numerics tests again under other OpenBLAS kernels than the one this CPU
# picks (they round differently; an assertion on the last digits fails here first).
NUMERICS := -k "fast or pareto or electrical or certificate or topp or time_optimal or tmin or jerk"
test-kernels: $(STAMP)
	@native=$$(OPENBLAS_VERBOSE=2 $(BIN)/python -c "import numpy" 2>&1 | sed -n 's/^Core: //p'); \
	for k in Haswell Sandybridge Prescott; do \
	  [ "$$k" = "$$native" ] && continue; \
	  echo "make: numerics tests under OPENBLAS_CORETYPE=$$k (this CPU's kernel: $${native:-unknown})"; \
	  OPENBLAS_CORETYPE=$$k $(PYTEST) $(NUMERICS) tests || exit 1; \
	done; \
	off=$$($(BIN)/python -c "$$NPY_LOWER"); \
	echo "make: numerics tests with numpy's SIMD kernels one level lower (NPY_DISABLE_CPU_FEATURES=$$off)"; \
	NPY_DISABLE_CPU_FEATURES="$$off" $(PYTEST) $(NUMERICS) tests || exit 1; \
	echo "make: the jerk tests on the NumPy kernels (JOULEPATH_NO_NATIVE=1: as without a C compiler)"; \
	JOULEPATH_NO_NATIVE=1 $(PYTEST) -k "jerk and not native" tests

# numpy's own SIMD kernels (sums, exp, log) round differently per CPU as well (AVX-512 vs
# AVX2: a fly-by's fast solve and a jerk-limited round stalled on one and not the other):
# the dispatched features this CPU has, all but the lowest (or that one where it is the
# only one), to be disabled, so the run uses the next level down.
export NPY_LOWER := import importlib, importlib.util as u; m = importlib.import_module(('numpy._core' if u.find_spec('numpy._core') else 'numpy.core') + '._multiarray_umath'); on = [k for k in m.__cpu_dispatch__ if m.__cpu_features__.get(k)]; print(' '.join(on[1:] if len(on) > 1 else on))

# The core install at the oldest declared versions (pyproject.toml's lower bounds): uv
# resolves every direct dependency to its lowest allowed release in .venv-lowest, with the
# test tools only ([test]: no place or tune extra, no linters), and runs every core test:
# all but `slow` and those marked needs_place / needs_tune, plus `core_install` (dask and
# cma really absent; place and tune stop with exit 2 naming the pip command). Then the
# extras at their lowest versions, and the tests that need them.
LOWEST := .venv-lowest
LOWEST_PYTEST := JOULEPATH_SKIP_BROWSER=1 OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 \
	MPLBACKEND=Agg $(LOWEST)/bin/python -m pytest -q -n 2 --dist worksteal \
	-p no:cacheprovider --durations=10
LOWEST_LIST := grep -iE '^(numpy|scipy|pin|casadi|toppra|matplotlib|typer|rich|pydantic|pyyaml|dask|cma|pytest) '
test-lowest: $(STAMP)
	@echo "make: installing the core (joulepath[test]) at its lowest declared versions into $(LOWEST) (uv, from PyPI)"
	rm -rf $(LOWEST)
	$(BIN)/uv venv -q -p $(BIN)/python $(LOWEST)
	$(BIN)/uv pip install -q -p $(LOWEST)/bin/python --resolution lowest-direct -e '.[test]'
	@$(BIN)/uv pip list -p $(LOWEST)/bin/python 2>/dev/null | $(LOWEST_LIST)
	$(LOWEST_PYTEST) -m "core_install or not (slow or needs_place or needs_tune)" tests
	@echo "make: adding joulepath[place,tune] at their lowest declared versions"
	$(BIN)/uv pip install -q -p $(LOWEST)/bin/python --resolution lowest-direct -e '.[test,place,tune]'
	@$(BIN)/uv pip list -p $(LOWEST)/bin/python 2>/dev/null | grep -iE '^(dask|distributed|cma) '
	$(LOWEST_PYTEST) -m "(needs_place or needs_tune) and not slow" tests

# The documentation site, offline, into site/ (mkdocs-material + mkdocstrings).
DOCS_STAMP := $(VENV)/.docs-installed
$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[dev,docs]'
	touch $(DOCS_STAMP)
docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --quiet
	@echo "make: the site is in site/ (open site/index.html)"

# Benchmarks print tables and write bench/results/*.json (minutes; not part of test).
bench: $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[dev,bench]'
	MPLBACKEND=Agg $(BIN)/python bench/bench_solver.py
	MPLBACKEND=Agg $(BIN)/python bench/check_growth.py
	MPLBACKEND=Agg $(BIN)/python bench/check_electrical.py
	MPLBACKEND=Agg $(BIN)/python bench/check_scenarios_fast.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_copp.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_copp3.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_joint_path.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_placement.py
	MPLBACKEND=Agg $(BIN)/python bench/bench_timelaws.py

clean:
	rm -rf $(VENV) $(LOWEST) site build dist src/*.egg-info
	rm -f src/joulepath/timelaw/solvers/_jerk_native.*.so

# ektdae: make run (main job into outputs/), make test (whole suite), make generate (kernels),
# make docs (the API reference and notes, offline, into docs/_build/html).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# the suite on every core (pytest-xdist): a file stays on one worker with its module fixtures, and the files
# go out in collection order (tests/conftest.py puts the longest first), not sorted by their number of tests
PYTEST_ARGS ?= -n auto --dist loadfile --no-loadscope-reorder
# one BLAS thread per test process: the workers already fill every core, and OpenBLAS's own threads on top of
# them spun for a quarter of the stability tests' CPU (docs/performance.md, "The test suite")
TEST_THREADS := OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1

.PHONY: run test generate check main lint bench docs clean regime

# uv (from PyPI, into the venv) installs the project and its dependencies and byte-compiles them on every core:
# the venv in 27 s on 2 cores, where pip took 53 s (docs/performance.md); the compile is needed where
# PYTHONDONTWRITEBYTECODE is set. Where uv cannot be installed, pip does the same.
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	if $(PY) -m pip install --quiet --disable-pip-version-check uv; then \
	  $(VENV)/bin/uv pip install --quiet --python $(PY) --compile-bytecode -e ".[test]"; \
	else \
	  echo "uv is not available: installing with pip" >&2; $(PY) -m pip install --quiet -e ".[test]"; \
	fi
	touch $(STAMP)

run: $(STAMP)
	$(PY) -m ektdae figures --out outputs

main: $(STAMP)
	$(PY) -m ektdae figures --main --out outputs

# make regime [SCHEDULER=tcp://host:8786]: what make run does, and the regime map's missing or stale results
# computed (outputs/data/regime_*.nc, committed; make run draws the map from them only): ~40 min on 2 cores
SCHEDULER ?=
regime: $(STAMP)
	$(PY) -m ektdae figures --out outputs --regime $(if $(SCHEDULER),--scheduler $(SCHEDULER),)

# generate --check (~30 s of one core) runs beside the suite under a fixed hash seed and records that it
# passed (hash seed, source hash, digest of what it built): tests/symbolic/test_generate.py, which runs later,
# counts a record that matches the sources and the committed kernels as its own generation under that seed
# and generates only under its other seed (without one, under both). make test fails if either fails.
GENERATE_RECORD := $(VENV)/generate-check.json

test: $(STAMP)
	$(PY) -m ruff check .
	rm -f $(GENERATE_RECORD)
	PYTHONHASHSEED=0 $(PY) -m symbolic.generate --check --record $(GENERATE_RECORD) & check=$$!; \
	$(TEST_THREADS) EKTDAE_GENERATE_RECORD=$(GENERATE_RECORD) $(PY) -m pytest -q $(PYTEST_ARGS); suite=$$?; \
	wait $$check; checked=$$?; test $$checked -eq 0 && test $$suite -eq 0

generate: $(STAMP)
	$(PY) -m symbolic.generate

check: $(STAMP)
	$(PY) -m symbolic.generate --check

lint: $(STAMP)
	$(PY) -m ruff check .

# make bench [BENCH_ARGS=--quick]: every benchmarks/bench_*.py, then benchmarks/results.json and RESULTS.md
BENCH_ARGS ?=
bench: $(STAMP)
	for f in benchmarks/bench_*.py; do $(PY) $$f $(BENCH_ARGS) || exit 1; done
	$(PY) benchmarks/report.py

docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -b html docs docs/_build/html

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info docs/_build

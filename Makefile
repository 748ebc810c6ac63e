# terrainnav: `make demo` and `make test` work from a fresh clone with Python >= 3.11 and make.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

# The kernel tests, run again as plain Python by `make test-nojit` (NUMBA_DISABLE_JIT=1):
# the numba kernels and their oracles, kept under a minute without the JIT.
KERNEL_TESTS ?= tests/kernels tests/test_shortest.py tests/test_sampling.py tests/test_utility.py tests/test_optimal.py

.PHONY: demo test test-fast test-nojit install bench clean data
.PHONY: fuzz reproduce

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,dask]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/python examples/demo.py

test: $(STAMP)
	$(BIN)/python -m pytest
	$(MAKE) --no-print-directory test-nojit

test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow"

# Without the JIT, numpy scalar arithmetic warns about inf - inf (the -inf horizons
# beside nodata in the sweep kernels), which compiled code does silently.
test-nojit: $(STAMP)
	NUMBA_DISABLE_JIT=1 $(BIN)/python -m pytest -W ignore::RuntimeWarning $(KERNEL_TESTS)

# Hostile inputs for every loader and command (tests/fuzz): >= 10^4 cases, then
# `inputs N, findings K`; each failing input is kept under tests/fuzz/regressions/.
# `make test` runs the quick profile and replays the kept inputs.
FUZZ_CASES ?= 10000
fuzz: $(STAMP)
	$(BIN)/python tests/fuzz/run.py --cases $(FUZZ_CASES)

# The full experiments of docs/reproduction.md (hours of CPU, most of it RPP on 18 chokepoints and the
# paper preset's large trees; RUNS, JOBS and ONLY=folder,... adjustable), each as its own terrainnav
# process into $(RUNS)/, then the marked tables of docs/reproduction.md rewritten from their records
# (terrainnav/experiments/reproduce.py and report.py).  `make test` runs the quick variant on a copy.
RUNS ?= runs
JOBS ?= 2
ONLY ?=
reproduce: $(STAMP)
	$(BIN)/python -m terrainnav.experiments.reproduce docs/reproduction.md --runs $(RUNS) --jobs $(JOBS) \
		$(if $(ONLY),--only $(ONLY))

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

data: $(STAMP)
	$(BIN)/python data/make_jacksboro.py

clean:
	rm -rf $(VENV) build *.egg-info

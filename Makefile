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

# The full experiments of docs/reproduction.md (hours of CPU; RUNS and JOBS adjustable), then its
# generated tables rewritten from those runs' records (terrainnav/experiments/report.py).
RUNS ?= runs
JOBS ?= 2
EXPERIMENT = $(BIN)/python -m terrainnav.cli.main experiment
reproduce: $(STAMP)
	$(EXPERIMENT) plateau --out $(RUNS)/plateau --jobs $(JOBS) --no-progress
	$(EXPERIMENT) plateau --preset code --out $(RUNS)/plateau-code --jobs $(JOBS) --no-progress
	$(EXPERIMENT) procedural --out $(RUNS)/procedural --jobs $(JOBS) --no-progress
	$(EXPERIMENT) procedural --preset code --out $(RUNS)/procedural-code --jobs $(JOBS) --no-progress
	$(EXPERIMENT) terrain --out $(RUNS)/terrain --jobs $(JOBS) --no-progress
	$(EXPERIMENT) terrain --preset code --out $(RUNS)/terrain-code --jobs $(JOBS) --no-progress
	$(EXPERIMENT) ablation --out $(RUNS)/ablation --jobs $(JOBS) --no-progress
	$(EXPERIMENT) ablation --preset code --out $(RUNS)/ablation-code --jobs $(JOBS) --no-progress
	$(EXPERIMENT) baselines --out $(RUNS)/baselines --jobs $(JOBS) --no-progress
	$(BIN)/python -m terrainnav.experiments.report docs/reproduction.md $(RUNS)

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

data: $(STAMP)
	$(BIN)/python data/make_jacksboro.py

clean:
	rm -rf $(VENV) build *.egg-info

# headneck: two-command quick start (make demo, make test). Every target sets up .venv itself.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test test-fast fuzz setup bench clean fmu

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	$(PY) -c "import headneck as h; h.simulate(h.compile_model(h.load_parameters()), lambda t: 0 * t[:, None].repeat(5, 1), 1e-3)"  # compile and cache the numba kernels once
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP) fmu
	$(VENV)/bin/crashsim run ewing-thomas-1972 --out results/ewing-thomas-1972

# HeadNeck.fmu (FMI 2.0 co-simulation): pythonfmu slave in fmu_src/, built and post-processed by
# build/build_fmus.py (needs gcc); the tests then use the built file.
fmu: $(STAMP)
	$(PY) build/build_fmus.py --out build/out/HeadNeck.fmu
	$(PY) build/build_crashsim_fmus.py --out-dir build/out

# numba's on-disk cache does not see edits to the kernels a cached function calls: clear it so
# that tests never run stale machine code (it is rebuilt in about 7 s).
# Tiers (markers in pyproject.toml): `make test` runs every test; `make test-fast` the quick tier
# without the FMU builds and the slow tests (`-m "not slow and not fmu"`, under a minute).
test: $(STAMP) fmu
	find headneck -name '*.nb[ic]' -delete
	$(PY) -m pytest -q

# The long tier of the property-based FMU tests (tests/test_fmu_fuzz.py, marker `fuzz`): random
# FMI call sequences and arguments against HeadNeck, Sled and Seat; prints the counts at the end.
# FMU_FUZZ_EXAMPLES sets the examples per property (default 300: about 40,000 fuzzed values).
fuzz: $(STAMP) fmu
	$(PY) -m pytest -q -m fuzz -p no:cacheprovider tests/test_fmu_fuzz.py

# The quick tier keeps numba's cache unless a source of headneck is newer than the oldest cache
# file (a recompilation alone takes longer than the tier under load).
test-fast: $(STAMP)
	$(PY) -c "import pathlib; h = pathlib.Path('headneck'); c = list(h.rglob('*.nb[ic]')); \
	src = max(f.stat().st_mtime for f in h.rglob('*.py')); \
	stale = bool(c) and min(g.stat().st_mtime for g in c) < src; [f.unlink() for f in c if stale]"
	$(PY) -m pytest -q -m "not slow and not fmu and not fuzz"

bench: $(STAMP) fmu
	$(PY) benchmarks/bench_kernel.py
	$(PY) benchmarks/bench_startup.py

clean:
	rm -rf $(VENV) build/out results

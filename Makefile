# Entry points: `make sim` (the paper's experiment), `make test` (every test), `make fmu`, `make bench`.
# Every target installs what it needs: Debian packages (if any), the Python venv (pinned), the Rust build.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
CARGO ?= cargo
# The airframe an FMU is built for (`make fmu AIRFRAME=quad`, or AIRFRAME=path/to/airframe.json): the motor count
# is structural in FMI 2.0, so each airframe has its own FMU; the X8's keeps its name, any other is
# FunnelMRAC-<name>.fmu. make test builds and checks the quad's too.
AIRFRAME ?= x8
AIRFRAME_NAME := $(basename $(notdir $(AIRFRAME)))
FMU := build/FunnelMRAC$(if $(filter-out x8,$(AIRFRAME_NAME)),-$(AIRFRAME_NAME)).fmu
# The FMI 3.0 Co-Simulation FMU of the same library and table (`make fmu3`): build/FunnelMRAC-fmi3.fmu for the X8.
FMU3 := $(FMU:.fmu=-fmi3.fmu)
QUAD_FMU := build/FunnelMRAC-quad.fmu
PLANT_FMU := build/MultirotorPlant.fmu
SSP := build/FunnelMRAC-X8.ssp
# Debian packages the build needs; installed only when missing (CI runs as root). Every target that compiles or
# runs anything depends on `debs` first (tests/python/test_makefile.py checks each target's dry run). libgl1: exudyn's wheel links
# libGL.so.1 (-> libGLX, libX11) even when nothing is drawn. libclang-dev: the fmi crate (the Rust importer of
# bench/c-abi and tests/fmu-import) runs bindgen on the official FMI headers. valgrind: make bench's
# instruction counts per tick (callgrind). ffmpeg: `python -m sim animate` encodes its MP4 (H.264) with it, for
# make sim's report. chromium: the browser test of the HTML reports (tests/python/test_report_browser.py) drives
# Debian's Chromium through Playwright, which is not allowed to download a browser of its own.
DEBS := libgl1 libclang-dev valgrind ffmpeg chromium
# A package counts as installed only in dpkg's state "install ok installed": `dpkg -s` also succeeds for one
# removed with its configuration files left ("deinstall ok config-files"), which is not there to run.
# Wait for another apt/dpkg (unattended-upgrades, a second make) instead of failing on its lock.
APT_LOCK := -o DPkg::Lock::Timeout=600

.PHONY: all debs venv fmu fmu3 flight-csv funnel-mrac sim test rust-test rust-lint fmu-check py-test py-lint py-typecheck bench clean

all: fmu

debs:
	@missing=""; for p in $(DEBS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q '^install ok installed$$' || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then apt-get $(APT_LOCK) update -qq && apt-get $(APT_LOCK) install -y -qq $$missing; \
	  else sudo apt-get $(APT_LOCK) update -qq && sudo apt-get $(APT_LOCK) install -y -qq $$missing; fi; \
	fi

# The pins (requirements.txt), then this checkout as an editable package (pyproject.toml): `python -m sim` and the
# console script `funnel-sim` both run the working tree. The airframe checker comes with it: sim.plant.airframe asks it
# about every airframe file, so every target that runs the venv's Python has it through `venv`.
venv: debs funnel-mrac $(VENV)/.installed
$(VENV)/.installed: sim/requirements.txt pyproject.toml | debs
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --disable-pip-version-check -q -r sim/requirements.txt -e .
	touch $@

# Release build of the cdylib, then the packager (fmu/tools/src/bin/package-fmu.rs) zips modelDescription.xml,
# binaries/linux64/FunnelMRAC.so, resources/ and documentation/ into $(FMU).
fmu: debs
	FUNNEL_MRAC_AIRFRAME=$(AIRFRAME) $(CARGO) build --release -p funnel-mrac-fmu
	FUNNEL_MRAC_AIRFRAME=$(AIRFRAME) $(CARGO) run --release -q -p funnel-mrac-fmu-tools --bin package-fmu -- --out $(FMU)

# The same release library packed as FMI 3.0 (package-fmu --fmi3): its modelDescription, binaries/x86_64-linux/.
fmu3: debs
	FUNNEL_MRAC_AIRFRAME=$(AIRFRAME) $(CARGO) build --release -p funnel-mrac-fmu
	FUNNEL_MRAC_AIRFRAME=$(AIRFRAME) $(CARGO) run --release -q -p funnel-mrac-fmu-tools --bin package-fmu -- --fmi3 --out $(FMU3)

# The master's CSV writer (sim/flight-csv): sim.run.csv_writer runs target/release/flight-csv, or falls back to numpy.
flight-csv: debs
	$(CARGO) build --release -q -p funnel-mrac-flight-csv

# The core's airframe checks as a program (cli/, `funnel-mrac check-airframe FILE --json`), which sim.plant.airframe runs.
funnel-mrac: debs
	$(CARGO) build --release -q -p funnel-mrac-cli

.PHONY: fmu-quad
fmu-quad: debs
	$(MAKE) --no-print-directory fmu AIRFRAME=quad

# The exudyn plant as an FMU (pythonfmu; sim/system/plant_fmu/), then the closed loop as an SSP with both FMUs and one
# SSD variant per paper run (sim/system/ssp.py); `python -m sim system` flies it in libcosim and fmpy.
.PHONY: plant-fmu ssp
plant-fmu: debs venv
	$(PY) -m sim.system.plant_fmu.build --out $(PLANT_FMU)
	$(VENV)/bin/fmpy validate $(PLANT_FMU)

ssp: debs venv fmu plant-fmu
	$(PY) -m sim.system.ssp --out $(SSP)

rust-lint: debs
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

# The importer tests in tests/fmu-import load $(FMU) and $(FMU3), so they are built first.
rust-test: debs fmu fmu3
	$(CARGO) test --workspace
	FUNNEL_MRAC_AIRFRAME=quad $(CARGO) test -q -p funnel-mrac-fmu --test table --test airframe
	FUNNEL_MRAC_AIRFRAME=quad $(CARGO) test -q -p funnel-mrac-fmu-tools --test generated_files

fmu-check: venv fmu fmu3 fmu-quad
	$(VENV)/bin/fmpy validate $(FMU)
	$(VENV)/bin/fmutool -input $(FMU) -check
	$(VENV)/bin/fmpy validate $(FMU3)
	$(VENV)/bin/fmutool -input $(FMU3) -check
	$(VENV)/bin/fmpy validate $(QUAD_FMU)
	$(VENV)/bin/fmutool -input $(QUAD_FMU) -check

py-lint: venv
	$(VENV)/bin/ruff check sim bench tests/python
	$(VENV)/bin/ruff format --check sim bench tests/python

# mypy's configuration (strictness, the files it checks) is in pyproject.toml.
py-typecheck: venv
	$(VENV)/bin/mypy

py-test: venv fmu fmu3 fmu-quad ssp flight-csv
	$(PY) -m pytest -q tests/python

# valgrind memcheck over the released library, driven through dlopen by fmu/examples/memcheck.rs: 200 life
# cycles (every parameter type, steps, FMU states, reset), 20 load/unload cycles, the illegal-call and
# corrupt-state cases. Any memcheck error or any definitely/indirectly lost byte fails the target.
.PHONY: memcheck
# --lib: the library in target/release must be the X8's again after `make fmu AIRFRAME=quad` built the quad's there.
memcheck: debs fmu
	$(CARGO) build --release -q -p funnel-mrac-fmu --lib --example memcheck
	valgrind -q --leak-check=full --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect \
	  --error-exitcode=1 target/release/examples/memcheck target/release/libFunnelMRAC.so 200 20

# valgrind memcheck over the FMU inside a real host: the Python FMU suites (tests/python/test_fmu_*.py, fmpy,
# fmutool and libcosim loading it), the FMI 3.0 FMU's (tests/python/test_fmi3.py) and the co-simulation suite,
# in CPython with PYTHONMALLOC=malloc (so that every Python object is a malloc block memcheck sees), every Python
# child traced. Suppressions only for CPython, numpy, exudyn and the loader (tests/python/valgrind-python.supp);
# tests/python/valgrind_report.py reads the XML reports and fails on any memory error with a frame in
# FunnelMRAC.so. Not in make test: ≈ 45 min.
.PHONY: memcheck-py
MEMCHECK_PY_DIR := build/memcheck-py
MEMCHECK_PY_TESTS := $(wildcard tests/python/test_fmu_*.py) tests/python/test_fmi3.py tests/python/test_cosim.py
memcheck-py: debs venv fmu fmu3 flight-csv
	rm -rf $(MEMCHECK_PY_DIR) && mkdir -p $(MEMCHECK_PY_DIR)
	PYTHONMALLOC=malloc MEMCHECK_PY=1 valgrind --tool=memcheck --leak-check=no --show-leak-kinds=none \
	  --num-callers=40 --child-silent-after-fork=yes \
	  --xml=yes --xml-file=$(MEMCHECK_PY_DIR)/%p.xml --log-file=$(MEMCHECK_PY_DIR)/%p.log \
	  --suppressions=tests/python/valgrind-python.supp \
	  --trace-children=yes --trace-children-skip='*/git,*/flight-csv,*/cargo,*/rustc,*/uname,*/ldconfig*,*/sh' \
	  $(PY) -m pytest -q -p no:cacheprovider $(MEMCHECK_PY_TESTS)
	$(PY) tests/python/valgrind_report.py $(MEMCHECK_PY_DIR)/*.xml

# AddressSanitizer build of the FMU (its own target dir), driven by the memcheck harness (200 life cycles, 20
# load/unload cycles, the illegal-call and corrupt-state cases, both interfaces) and by the FMI 2.0 and FMI 3.0
# fuzzers at 1600 sequences each. The stable toolchain ships the ASan runtime; -Zsanitizer is unstable, hence
# RUSTC_BOOTSTRAP=1 (this target only, never for a product build) and an explicit --target (build scripts and
# proc macros stay uninstrumented). The standard library is not rebuilt, so ASan sees the FMU's and the core's
# code and every heap block (its malloc), not std's inner accesses. The harness exports the ASan runtime it links
# (--export-dynamic), so that the instrumented library it dlopens finds it. Any ASan report (invalid access,
# double free, use after free, leak) exits non-zero.
.PHONY: asan
ASAN_TARGET := $(shell rustc -vV | sed -n 's/^host: //p')
ASAN_ENV := RUSTC_BOOTSTRAP=1 RUSTFLAGS="-Zsanitizer=address" CARGO_TARGET_DIR=target/asan
ASAN_OPTIONS_RUN := ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1
asan: debs
	$(ASAN_ENV) $(CARGO) build --release -q --target $(ASAN_TARGET) -p funnel-mrac-fmu --lib
	$(ASAN_ENV) $(CARGO) rustc --release -q --target $(ASAN_TARGET) -p funnel-mrac-fmu --example memcheck \
	  -- -C link-arg=-Wl,--export-dynamic
	$(ASAN_OPTIONS_RUN) target/asan/$(ASAN_TARGET)/release/examples/memcheck \
	  target/asan/$(ASAN_TARGET)/release/libFunnelMRAC.so 200 20
	$(ASAN_ENV) $(ASAN_OPTIONS_RUN) FUZZ_CASES=1600 $(CARGO) test --release -q --target $(ASAN_TARGET) \
	  -p funnel-mrac-fmu --test fuzz --test fuzz3 -- --nocapture

# The C-ABI state-machine fuzzers, FMI 2.0 (fmu/tests/fuzz.rs) and FMI 3.0 (fmu/tests/fuzz3.rs), at ≥ 1,000,000
# calls each (make test runs each at ≥ 10,000); they print calls/s and any failing sequence, shrunk.
.PHONY: fuzz fuzz-smoke
fuzz: debs
	FUZZ_CASES=1600 $(CARGO) test --release -q -p funnel-mrac-fmu --test fuzz --test fuzz3 -- --nocapture

fuzz-smoke: debs
	$(CARGO) test --release -q -p funnel-mrac-fmu --test fuzz --test fuzz3 -- --nocapture

test: debs rust-lint rust-test fmu-check memcheck fuzz-smoke py-lint py-typecheck py-test

sim: debs venv fmu flight-csv
	$(PY) -m sim all

# Benchmarks are not tests: bench/ (python -m bench) runs cargo bench, the C-ABI harness, the fmpy and plant
# timings and the missions, and writes build/bench.json.
bench: debs venv fmu flight-csv
	$(PY) -m bench

clean:
	rm -rf build target $(VENV)

# Entry points: `make sim` (the paper's experiment), `make test` (every test), `make fmu`, `make bench`.
# Every target installs what it needs: Debian packages (if any), the Python venv (pinned), the Rust build.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
CARGO ?= cargo
FMU := build/FunnelMRAC.fmu
# Debian packages the build needs; installed only when missing (CI runs as root). libgl1: exudyn's wheel links
# libGL.so.1 (-> libGLX, libX11) even when nothing is drawn. libclang-dev: the fmi crate (the Rust importer of
# bench/c-abi and tests/fmu-import) runs bindgen on the official FMI headers. valgrind: make bench's
# instruction counts per tick (callgrind).
DEBS := libgl1 libclang-dev valgrind

.PHONY: all debs venv fmu sim test rust-test rust-lint fmu-check py-test py-lint bench clean

all: fmu

debs:
	@missing=""; for p in $(DEBS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq $$missing; \
	  else sudo apt-get update -qq && sudo apt-get install -y -qq $$missing; fi; \
	fi

venv: debs $(VENV)/.installed
$(VENV)/.installed: sim/requirements.txt
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --disable-pip-version-check -q -r sim/requirements.txt
	touch $@

# Release build of the cdylib, then the packager (fmu/src/bin/package-fmu.rs) zips modelDescription.xml,
# binaries/linux64/FunnelMRAC.so, resources/ and documentation/ into $(FMU).
fmu:
	$(CARGO) build --release -p funnel-mrac-fmu
	$(CARGO) run --release -q -p funnel-mrac-fmu --bin package-fmu -- --out $(FMU)

rust-lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

# The importer tests in tests/fmu-import load $(FMU), so it is built first.
rust-test: fmu
	$(CARGO) test --workspace

fmu-check: venv fmu
	$(VENV)/bin/fmpy validate $(FMU)
	$(VENV)/bin/fmutool -input $(FMU) -check

py-lint: venv
	$(VENV)/bin/ruff check sim bench tests/python
	$(VENV)/bin/ruff format --check sim bench tests/python

py-test: venv fmu
	$(PY) -m pytest -q tests/python

test: rust-lint rust-test fmu-check py-lint py-test

sim: venv fmu
	$(PY) -m sim all

# Benchmarks are not tests: bench/ (python -m bench) runs cargo bench, the C-ABI harness, the fmpy and plant
# timings and the missions, and writes build/bench.json.
bench: venv fmu
	$(PY) -m bench

clean:
	rm -rf build target $(VENV)

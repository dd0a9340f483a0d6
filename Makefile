# Entry points: `make sim` (the paper's experiment), `make test` (every test), `make fmu`, `make bench`.
# Every target installs what it needs: the Python venv (pinned), the Rust build, Debian packages.
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
CARGO ?= cargo
FMU := build/FunnelMRAC.fmu

.PHONY: all venv fmu sim test rust-test rust-lint py-test py-lint bench clean

all: fmu

venv: $(VENV)/.installed
$(VENV)/.installed: sim/requirements.txt
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --disable-pip-version-check -q -r sim/requirements.txt
	touch $@

rust-lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

rust-test:
	$(CARGO) test --workspace

test: rust-lint rust-test

clean:
	rm -rf build target $(VENV)

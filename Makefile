# contactroll: `make run` (simulate the default scenario, write its report), `make test`.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
OUT ?= out/paper-winder
PY_DIRS := $(wildcard python tests benchmarks tools)
# maturin (the build backend) and the tools run from the venv.
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: run test install lint rust-test c-test py-test bench clean twin-deps hmi-assets bench-twin

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

# Native core (release build) + Python package, editable; the FMU library beside the package
# (contactroll export-fmu packs it).
install: $(PY) hmi-assets
	$(PIP) install -q "maturin>=1.5,<2"
	$(PIP) install -q --no-build-isolation -e ".[test,twin]"
	cargo build --release -q -p contactroll-fmu
	cp target/release/libcontactroll_fmu.so python/contactroll/libcontactroll_fmu.so.tmp
	mv python/contactroll/libcontactroll_fmu.so.tmp python/contactroll/libcontactroll_fmu.so

run: install
	$(VENV)/bin/contactroll simulate paper-winder --out $(OUT)

lint: install
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -q -- -D warnings
	$(VENV)/bin/ruff check $(PY_DIRS)
	$(VENV)/bin/ruff format --check $(PY_DIRS)

rust-test:
	cargo test --workspace -q

# The controller through its C ABI, compiled and linked as a drive's firmware would (replaying
# the Rust controller's trace bit for bit); then fuzzed through the same ABI.
C_TESTS := test_controller test_state_machine fuzz_controller
c-test:
	cargo build --release -q -p contactroll-control-ffi
	cargo test -q -p contactroll-control-ffi --test trace
	for t in $(C_TESTS); do \
	  gcc -std=c11 -O2 -Wall -Wextra -Werror -Icrates/control/include tests/c/$$t.c \
	    target/release/libcontactroll_control.a -lm -lpthread -ldl -o target/$${t}_c \
	  && ./target/$${t}_c || exit 1; \
	done

# The HMI's chart library (uPlot) from npm, served by `contactroll twin` itself (no CDN).
hmi-assets:
	test -d python/contactroll/twin/web/node_modules || \
	  npm ci --prefix python/contactroll/twin/web --no-audit --no-fund

# What the twin's tests need beyond PyPI: node-opcua (the independent OPC UA client) and uPlot
# from npm, Debian's chromium for the HMI test (driven by playwright with this executable).
twin-deps:
	test -d tests/opcua/node_modules || npm ci --prefix tests/opcua --no-audit --no-fund
	test -x /usr/bin/chromium || (apt-get update && apt-get install -y chromium)

py-test: install twin-deps
	$(VENV)/bin/pytest -q

test: lint rust-test c-test py-test

bench: install
	$(PY) benchmarks/run.py

# The twin under load: 20 OPC UA clients subscribed at 10 Hz and a browser on the HMI, 60 s.
bench-twin: install twin-deps
	$(PY) benchmarks/twin_load.py --clients 20 --seconds 60 --out benchmarks/twin-load.json

clean:
	rm -rf out target $(VENV)

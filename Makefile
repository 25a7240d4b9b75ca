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

.PHONY: run test install lint rust-test c-test py-test bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

# Native core (release build) + Python package, editable.
install: $(PY)
	$(PIP) install -q "maturin>=1.5,<2"
	$(PIP) install -q --no-build-isolation -e ".[test]"

run: install
	$(VENV)/bin/contactroll simulate paper-winder --out $(OUT)

lint: install
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -q -- -D warnings
	$(VENV)/bin/ruff check $(PY_DIRS)
	$(VENV)/bin/ruff format --check $(PY_DIRS)

rust-test:
	cargo test --workspace -q

# The controller through its C ABI, compiled and linked as a drive's firmware would; then
# fuzzed through the same ABI.
C_TESTS := test_controller test_state_machine fuzz_controller
c-test:
	cargo build --release -q -p contactroll-control-ffi
	for t in $(C_TESTS); do \
	  gcc -std=c11 -O2 -Wall -Wextra -Werror -Icrates/control/include tests/c/$$t.c \
	    target/release/libcontactroll_control.a -lm -lpthread -ldl -o target/$${t}_c \
	  && ./target/$${t}_c || exit 1; \
	done

py-test: install
	$(VENV)/bin/pytest -q

test: lint rust-test c-test py-test

bench: install
	$(PY) benchmarks/run.py

clean:
	rm -rf out target $(VENV)

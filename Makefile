# contactroll: `make run` (simulate the default scenario, write its report), `make test`.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
OUT ?= out/paper-winder

.PHONY: run test install lint rust-test py-test bench clean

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
	$(VENV)/bin/ruff check python tests benchmarks tools
	$(VENV)/bin/ruff format --check python tests benchmarks tools

rust-test:
	cargo test --workspace -q

py-test: install
	$(VENV)/bin/pytest -q

test: lint rust-test py-test

bench: install
	$(PY) benchmarks/run.py

clean:
	rm -rf out target $(VENV)

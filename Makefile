# swarmscout developer tasks. `make help` lists them.
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
STAMP := $(VENV)/.installed

.PHONY: help demo run test test-rust test-python test-wheel wheel docs msrv bench lint clean

help:  ## list the tasks
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | column -t -s "$$(printf '\t')"

$(PY):
	python3 -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

$(STAMP): $(PY) pyproject.toml Cargo.toml $(wildcard crates/*/Cargo.toml crates/*/src/*.rs crates/*/src/*/*.rs)
	$(PIP) install --quiet -e '.[test,ray,docs]'
	touch $(STAMP)

dev: $(STAMP)  ## create .venv and install swarmscout (editable) with the test tools

demo: $(STAMP)  ## install, then run the paper's default scenario and the quick reproduction
	$(VENV)/bin/swarmscout run
	$(VENV)/bin/swarmscout reproduce --quick --out results/quick

test: $(STAMP) test-rust test-python test-wheel docs  ## install, then run every test (Rust, Python, wheel, docs)

test-rust:  ## format check, clippy (warnings denied) and cargo tests of the engine
	cargo fmt --all --check
	cargo clippy -p swarmscout-core -p swarmscout-py --all-targets -- -D warnings
	cargo test --release -p swarmscout-core

test-python: $(STAMP)  ## import contracts, ruff, pytest (unit, property, statistical, CLI, browser)
	$(VENV)/bin/lint-imports
	$(VENV)/bin/ruff check python tests scripts
	bash scripts/ensure-chromium
	bash scripts/ensure-ns3 $(PY)
	bash scripts/ensure-planner-template $(PY)
	$(PY) -m pytest tests python/swarmscout -q

wheel: $(STAMP)  ## the abi3 wheel and the sdist into target/dist/ (reuses the release build in target/)
	CARGO_TARGET_DIR=$(CURDIR)/target $(PY) -m maturin build --release --sdist -o target/dist

test-wheel: $(STAMP)  ## build the wheel, install it in a fresh venv without cargo or a compiler, smoke-test it
	bash scripts/wheel-smoke $(PY)

docs: $(STAMP)  ## the documentation site, API reference from the docstrings (mkdocs --strict) into site/
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet --site-dir site

MSRV := $(shell sed -n 's/^rust-version = "\(.*\)"/\1/p' Cargo.toml)
msrv:  ## check that the declared minimum Rust version builds the package (installs it with rustup)
	rustup toolchain install $(MSRV) --profile minimal
	CARGO_TARGET_DIR=target/msrv cargo +$(MSRV) check --locked -p swarmscout-core -p swarmscout-py

bench: $(STAMP)  ## runs per second per planner, and criterion benches
	$(VENV)/bin/swarmscout bench

lint:  ## rustfmt and clippy with warnings denied
	cargo fmt --all --check
	cargo clippy -p swarmscout-core -p swarmscout-py --all-targets -- -D warnings

clean:  ## remove build outputs
	rm -rf target $(VENV) results site

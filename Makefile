# swarmscout developer tasks. `make help` lists them.
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
STAMP := $(VENV)/.installed
# what `make demo` needs: swarmscout and its dependencies, none of the extras
DEMO_STAMP := $(VENV)/.installed-demo
SOURCES := pyproject.toml Cargo.toml $(wildcard crates/*/Cargo.toml crates/*/src/*.rs crates/*/src/*/*.rs)

.PHONY: help demo run test test-rust test-python test-wheel wheel docs msrv bench lint clean

help:  ## list the tasks
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | column -t -s "$$(printf '\t')"

$(PY):
	python3 -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

$(STAMP): $(PY) $(SOURCES)
	$(PIP) install --quiet -e '.[test,ray,docs,train]'
	touch $(STAMP) $(DEMO_STAMP)

$(DEMO_STAMP): $(PY) $(SOURCES)
	$(PIP) install --quiet -e .
	touch $(DEMO_STAMP)

dev: $(STAMP)  ## create .venv and install swarmscout (editable) with the test tools

demo: $(DEMO_STAMP)  ## install (no extras), then run the paper's default scenario and the quick reproduction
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

# zig (the ziglang package) links against glibc 2.17's symbols, so the wheel installs on
# manylinux2014 systems (RHEL/Rocky 8 and 9, Debian 11, Ubuntu 20.04); it finds zig as
# `python3 -m ziglang`, hence the venv first on PATH. Its build has a target directory of its own,
# target/x86_64-unknown-linux-gnu/, kept between builds.
wheel: $(STAMP)  ## the manylinux2014 abi3 wheel (linked with zig) and the sdist into target/dist/
	rm -rf target/dist
	PATH="$(abspath $(VENV))/bin:$$PATH" CARGO_TARGET_DIR="$(CURDIR)/target" \
	    $(PY) -m maturin build --release --zig --compatibility manylinux2014 --sdist -o target/dist

test-wheel: wheel  ## check the wheel's platform tag, install it in a fresh venv without cargo or a compiler, smoke-test it
	bash scripts/wheel-smoke $(PY)

# not --quiet: it drops the warnings, and --strict fails only on the warnings it sees
docs: $(STAMP)  ## the documentation site, API reference from the docstrings (mkdocs --strict) into site/
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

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

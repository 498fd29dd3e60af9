# One command per task, the same locally and in CI. `make help` lists them.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
THREADS ?= 2
OUT ?= out/reproduce

.DEFAULT_GOAL := help
.PHONY: help venv build browser reproduce study test test-rust test-python test-slow lint citation docs wheel fmt bench clean

help: ## List the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 16

$(VENV)/.deps: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# One dependency list, pyproject.toml's: the build requirement (maturin) first, so the
	# package and its extras install without build isolation.
	$(PY) -c 'import tomllib; print(*tomllib.load(open("pyproject.toml", "rb"))["build-system"]["requires"], sep="\n")' > $(VENV)/build-requires.txt
	$(PY) -m pip install --quiet -r $(VENV)/build-requires.txt
	$(PY) -m pip install --quiet --no-build-isolation -e ".[dev,dask,gym,fit,docs,mcap]"
	touch $@

venv: $(VENV)/.deps ## Create the virtualenv with every Python dependency

# Cargo features of the native module: empty for users; `make test-python` builds with
# `test-hooks` (the hooks the tests need: a panic, a stream's wait), `make build
# FEATURES=test-hooks` does too.
FEATURES ?=

build: $(VENV)/.deps ## Build the native module (release) into the virtualenv (FEATURES=... adds cargo features)
	rm -f python/idiorust/_core*.so
	$(PY) -m pip install --quiet --no-build-isolation --no-deps -e . \
		$(if $(FEATURES),--config-settings=build-args="--features $(FEATURES)")

# The replay page's test (tests/test_replay_browser.py) drives a headless Chromium, which
# `make test` requires: with none on the PATH (under any name the test looks for), install
# the system's package, Debian's `chromium`, with apt-get (as root, or through sudo).
BROWSERS := chromium chromium-browser google-chrome google-chrome-stable
SUDO := $(shell [ "$$(id -u)" -eq 0 ] || echo sudo)
browser: ## Install a headless Chromium (Debian's package) unless one is on the PATH
	@for name in $(BROWSERS); do command -v $$name >/dev/null 2>&1 && exit 0; done; \
	fail() { echo "make browser: $$1; install Chromium yourself (any of: $(BROWSERS))" >&2; exit 1; }; \
	command -v apt-get >/dev/null 2>&1 || fail "no Chromium on the PATH and no apt-get to install one"; \
	echo "make browser: no Chromium on the PATH: installing Debian's chromium package"; \
	{ $(SUDO) apt-get update -qq && \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=300 \
		chromium >/dev/null; } || fail "apt-get could not install the chromium package"; \
	command -v chromium >/dev/null 2>&1 || fail "the chromium package is installed but no chromium is on the PATH"

reproduce: build ## The main job: reproduce the paper's Tables 5 and 6 into $(OUT)
	$(VENV)/bin/idiorust reproduce --out $(OUT) --threads $(THREADS)

study: build ## The studies beyond one draw into $(OUT)/study/ (docs/study.md), then the report citing them
	$(VENV)/bin/idiorust study robustness --out $(OUT) --threads $(THREADS)
	$(VENV)/bin/idiorust study mechanisms --out $(OUT) --threads $(THREADS)
	$(VENV)/bin/idiorust study mazes --out $(OUT) --threads $(THREADS)
	$(VENV)/bin/idiorust study mu --out $(OUT) --threads $(THREADS)
	$(VENV)/bin/idiorust study rm --out $(OUT) --threads $(THREADS)
	$(VENV)/bin/idiorust study sensitivity --out $(OUT) --threads $(THREADS)
	$(VENV)/bin/idiorust reproduce --out $(OUT) --threads $(THREADS)

test: test-rust test-python ## Build everything and run every test (Rust and Python)

test-rust: ## Rust tests of the core and the simulator
	cargo test --release
	# Alone, so that idio-core builds without std: the paper systems' fingerprints then pin
	# the no_std build to the std build's bits (docs/embedding.md).
	cargo test --release -p idio-core-nostd-check
	cargo test --release -p idio-sim --features count-allocations --test allocations

test-python: browser ## Python tests (slow ones excluded; optional dependencies, test hooks and Chromium required)
	$(MAKE) build FEATURES=test-hooks
	IDIORUST_REQUIRE_OPTIONAL=1 $(PY) -m pytest

test-slow: browser ## Python tests marked slow (SIGKILL resumes, the docs' Dask examples, the wheel and the sdist installed)
	$(MAKE) build FEATURES=test-hooks
	IDIORUST_REQUIRE_OPTIONAL=1 $(PY) -m pytest -m slow

lint: $(VENV)/.deps citation ## Formatting and lints: rustfmt, clippy, ruff, mypy, cargo doc, mkdocs --strict, CITATION.cff
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
	cargo clippy -p idio-sim --all-targets --features count-allocations -- -D warnings
	cargo clippy -p idio-py --all-targets --features test-hooks -- -D warnings
	@! cargo tree -p idio-core --edges normal,build | grep -E "rapier|parry|pyo3|numpy" || \
		{ echo "idio-core must not depend on physics or Python"; exit 1; }
	# idio-core without std (docs/embedding.md): the crate alone, then a `no_std` crate on it;
	# on an embedded target too when one is installed.
	cargo build -p idio-core --no-default-features
	cargo build -p idio-core-nostd-check
	# idio-core is publishable: the package builds from its own files (--allow-dirty: lint
	# runs before a commit too; the files packaged are the working tree's).
	cargo package -p idio-core --allow-dirty
	@if rustup target list --installed 2>/dev/null | grep -qx thumbv7em-none-eabihf; then \
		cargo build -p idio-core --no-default-features --target thumbv7em-none-eabihf; fi
	$(VENV)/bin/ruff check python tests benchmarks scripts
	$(VENV)/bin/ruff format --check python tests benchmarks scripts
	$(VENV)/bin/mypy
	# The Rust API docs, warnings as errors (idio-core and idio-sim deny missing docs).
	RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace
	# Not --quiet: mkdocs counts only the warnings it prints, so --strict would pass them.
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

# The site is built from the sources (python/), so the API reference needs no build of the
# native module: the stub python/idiorust/_core.pyi describes it.
docs: $(VENV)/.deps ## Build the documentation site into site/ (mkdocs-material, strict)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

# cffconvert pins a jsonschema older than the one the package's tools use: it gets a
# virtualenv of its own.
CFF_VENV ?= .venv-cff
$(CFF_VENV)/.deps:
	python3 -m venv $(CFF_VENV)
	$(CFF_VENV)/bin/python -m pip install --quiet "cffconvert==2.0.0"
	touch $@

citation: $(CFF_VENV)/.deps ## Validate CITATION.cff against the Citation File Format schema
	$(CFF_VENV)/bin/cffconvert --validate -i CITATION.cff

DIST ?= dist
# The commit goes into the sdist (crates/idio-py/COMMIT, read by build.rs where no checkout
# is); the wheel is stripped of the debug info the release profile keeps for profiling.
wheel: $(VENV)/.deps ## The abi3 wheel (CPython >= 3.11, manylinux as maturin's check finds) and the sdist, into $(DIST)/
	rm -rf $(DIST)
	if git rev-parse HEAD > crates/idio-py/COMMIT.tmp 2>/dev/null; then \
		mv crates/idio-py/COMMIT.tmp crates/idio-py/COMMIT; else rm -f crates/idio-py/COMMIT.tmp; fi
	$(PY) -m maturin build --release --strip --out $(DIST)
	$(PY) -m maturin sdist --out $(DIST)
	@ls -l $(DIST)

fmt: ## Format Rust and Python sources
	cargo fmt --all
	$(VENV)/bin/ruff format python tests benchmarks scripts

bench: build ## Benchmarks (criterion and the Python scripts under benchmarks/)
	cargo bench -p idio-core
	cargo bench -p idio-sim
	for script in benchmarks/*.py; do $(PY) $$script --threads $(THREADS) || exit 1; done

clean: ## Remove build products
	cargo clean
	rm -rf $(VENV) $(CFF_VENV) $(DIST) python/idiorust/_core*.so site

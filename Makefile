# altfuse — the two commands that matter:
#   make serve   build the release wasm and serve the dashboard on http://127.0.0.1:$(PORT)
#   make test    run every test (installs what it needs on a fresh machine)

PORT ?= 8000
SHELL := /bin/bash

.PHONY: serve dist test setup check native-test lint fmt

setup:
	scripts/setup.sh

# Until the dashboard lands, `serve` runs the paper's experiment with the CLI.
serve:
	cargo run --release -- simulate --out paper_run.csv
	@echo "wrote paper_run.csv (metrics above)"

lint:
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings

native-test:
	cargo test

test: setup lint native-test

# altfuse — the two commands that matter:
#   make serve   build the release wasm and serve the dashboard on http://127.0.0.1:$(PORT)
#   make test    run every test (installs what it needs on a fresh machine)
# and:
#   make dist    write the complete static site into dist/

PORT ?= 8000
SHELL := /bin/bash
export PATH := $(HOME)/.cargo/bin:$(PATH)
# Page tests and the site build share one target dir; wasm and native builds do not collide.
WASM_PKG := target/wasm-pkg

.PHONY: serve dist test setup setup-build lint native-test wasm-test e2e-test site bench bench-ulog bench-ulog-runs fuzz

setup:
	scripts/setup.sh all

setup-build:
	scripts/setup.sh build

WASM_OPT := tools/node_modules/.bin/wasm-opt
WASM_FEATURES := --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
	--enable-mutable-globals --enable-multivalue --enable-reference-types

# -imcbs caps the size of a function that inlining makes (default 400 KB): -O3 otherwise inlines
# every function with one caller into it, and the log reader became one 253 KB function. A browser
# compiles a wasm function with its optimising compiler only after it has run a while, and uses
# that code from its next call on, so a real log read right after the page's warm-up ran largely
# in baseline code: its read took 1.7x as long as the next one (Node). With the cap the largest
# function is LLVM's own (50 KB), and the page's file -> drawn plots took 0.75x the time
# (BENCHMARKS.md, section 8).
WASM_INLINE_CAP := -imcbs=20000

$(WASM_PKG)/altfuse_bg.wasm: $(shell find src -name '*.rs') Cargo.toml Cargo.lock
	wasm-pack --log-level warn build --release --target web --out-dir $(WASM_PKG) --no-pack -- --no-default-features
	$(WASM_OPT) -O3 $(WASM_INLINE_CAP) $(WASM_FEATURES) $@ -o $@

site: $(WASM_PKG)/altfuse_bg.wasm
	rm -rf dist && mkdir -p dist/pkg
	# Every page file by its kind, so a new module cannot be left out of the site.
	cp www/*.html www/*.js www/*.css dist/
	cp $(WASM_PKG)/altfuse.js $(WASM_PKG)/altfuse_bg.wasm dist/pkg/
	@echo "dist/ is the complete static site ($$(du -sh dist | cut -f1))"

dist: setup-build site

serve: dist
	@echo "altfuse dashboard: http://127.0.0.1:$(PORT)/  (Ctrl-C to stop)"
	cd dist && python3 -m http.server --bind 127.0.0.1 $(PORT)

lint:
	cargo fmt --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --lib --target wasm32-unknown-unknown --no-default-features -- -D warnings
	cargo clippy --lib --no-default-features -- -D warnings

native-test:
	cargo test

# The wasm boundary in a real browser (tests/web.rs), through wasm-pack and chromedriver.
wasm-test:
	wasm-pack test --headless --chrome -- --no-default-features --test web

# The real page in headless Chromium (tests/e2e/*.test.mjs, playwright-core). Needs the
# debug CLI from native-test for the CSV comparison.
e2e-test: site
	cd tests/e2e && node --test --test-concurrency=1 .

test: setup lint native-test wasm-test e2e-test

# Benchmarks (report, never fail; everything in benches/): criterion natively, filterpy and numpy baselines on the same
# streams (installed into a venv here), the page in headless Chromium; writes BENCHMARKS.md.
BENCH_VENV := target/bench-venv
bench: setup site
	cargo build --release
	mkdir -p target/bench
	for dt in 0.1 0.01 0.001; do \
	  echo "{\"scenario\": {\"dt\": $$dt}}" > target/bench/p_$$dt.json; \
	  target/release/altfuse simulate --params target/bench/p_$$dt.json --out target/bench/stream_$$dt.csv --summary /dev/null; \
	done
	test -x $(BENCH_VENV)/bin/python || python3 -m venv $(BENCH_VENV)
	$(BENCH_VENV)/bin/pip install -q numpy filterpy pandas numba threadpoolctl
	# The Python baselines run with OpenBLAS choosing its own kernel (both variables unset for
	# these two commands only; baselines.json records the kernel that ran).
	env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $(BENCH_VENV)/bin/python benches/baselines.py target/bench/stream_0.1.csv target/bench/stream_0.01.csv target/bench/stream_0.001.csv > target/bench/baselines.json
	env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $(BENCH_VENV)/bin/python benches/simulate_job.py target/release/altfuse target/bench/p_0.001.json target/bench/stream_0.001.csv target/bench > target/bench/simulate_job.json
	cargo build --release --example synth_log --example fuse_timing
	test -f target/bench/synth/synth_sensor_combined_0.csv || target/release/examples/synth_log target/bench/synth 3600
	$(BENCH_VENV)/bin/python benches/ingest_native.py "largest real log (PX4 hexa)" tests/data/px4_hexa_log376_flight_toothsmile > target/bench/ingest_native.jsonl
	$(BENCH_VENV)/bin/python benches/ingest_native.py "synthetic 1-hour PX4 log, 200 Hz IMU" target/bench/synth >> target/bench/ingest_native.jsonl
	$(BENCH_VENV)/bin/python benches/baselines_logs.py target/bench/synth > target/bench/baselines_logs.json
	cargo bench --bench filter --bench filter_step -- --warm-up-time 1 --measurement-time 3
	SYNTH_DIR=$(CURDIR)/target/bench/synth node benches/page.mjs target/bench/page.json
	$(MAKE) bench-ulog-runs
	$(BENCH_VENV)/bin/python benches/report.py

# The native-log benchmarks (issue 12) alone: the synthetic hour as a PX4 .ulg (checked with
# pyulog first), read and fused natively against pyulog + pandas, `altfuse batch` over 200
# copies of tests/data with 1 and with every core, and the .ulg dropped on the page. Like every
# make here, run it holding the build lock (`flock /tmp/cargo.lock make bench-ulog`): then no
# build runs beside the timings. `make bench` runs it too.
BATCH_COPIES ?= 200
bench-ulog: setup site
	$(MAKE) bench-ulog-runs
	$(BENCH_VENV)/bin/python benches/report.py

bench-ulog-runs:
	cargo build --release --bin altfuse --example synth_ulog --example fuse_timing --example mem_phases
	mkdir -p target/bench
	test -x $(BENCH_VENV)/bin/python || python3 -m venv $(BENCH_VENV)
	$(BENCH_VENV)/bin/pip install -q numpy pandas pyulog
	target/release/examples/synth_ulog target/bench/synth.ulg 3600
	$(BENCH_VENV)/bin/python benches/check_synth_ulog.py target/bench/synth.ulg 3600
	target/release/examples/mem_phases target/bench/synth.ulg > target/bench/ulog_memory.json
	for i in 1 2 3; do $(BENCH_VENV)/bin/python benches/ingest_native.py "synthetic 1-hour PX4 .ulg" target/bench/synth.ulg; done > target/bench/ulog_native.jsonl
	for i in 1 2 3; do $(BENCH_VENV)/bin/python benches/baselines_ulog.py target/bench/synth.ulg; done > target/bench/ulog_pyulog.jsonl
	$(BENCH_VENV)/bin/python benches/batch_cli.py $(BATCH_COPIES) > target/bench/batch.json
	node benches/page_ingest.mjs "synthetic 1-hour PX4 .ulg" target/bench/synth.ulg target/bench/page_ulog.json

# Fuzzing (not part of `make test`; the inputs it found are, in fuzz/regressions/): each
# cargo-fuzz target for FUZZ_SECONDS on nightly, seeded from the heads of the logs in tests/data
# and the malformed corpus (fuzz/make_seeds.py). A crash lands in fuzz/artifacts/<target>/.
FUZZ_SECONDS ?= 600
FUZZ_TARGETS := logs params
fuzz:
	rustup toolchain list | grep -q '^nightly' || rustup toolchain install nightly --profile minimal
	command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz
	python3 fuzz/make_seeds.py
	cargo +nightly fuzz build
	for t in $(FUZZ_TARGETS); do \
	  nice -n 10 cargo +nightly fuzz run $$t -- -max_total_time=$(FUZZ_SECONDS) \
	    -rss_limit_mb=4096 -timeout=10 -print_final_stats=1 || exit 1; \
	done

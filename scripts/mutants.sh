#!/usr/bin/env bash
# cargo-mutants on a clean snapshot of HEAD, every cargo call under the machine-wide build lock.
#   scripts/mutants.sh OUT_DIR [cargo-mutants options: -f FILE, -F REGEX, ...]
# e.g. scripts/mutants.sh /tmp/m -f src/fusion/sensors/accel.rs
# MUTANTS_TIMEOUT=S sets the test timeout (900 s; the slowest mutant here needs 160 s).
# (--shuffle runs them in a random order: what a run cut short has done is then a uniform sample)
# - Its own target dir: cargo names a path package's artifacts by its path relative to the
#   workspace, so cargo-mutants' scratch copy and a worktree sharing one target dir overwrite
#   each other's build silently.
# - A snapshot of HEAD, not the worktree: cargo-mutants copies the tree with its edits.
# - The build phase holds the lock; the test phase runs the test binaries the build made,
#   without cargo (the queue for the lock is the cost, not the 5 s of tests).
# Tests: the lib's, tests/noise_from_log.rs, tests/fusion_logs.rs, tests/sensor_edges.rs,
# tests/rangefinder.rs, tests/ground_start.rs (the rangefinder, terrain and in-air start modules'),
# tests/fit.rs (the noise fit's), tests/photos.rs (the photo heights, the innovations' whiteness warning).
set -euo pipefail
out=${1:?usage: scripts/mutants.sh OUT_DIR [cargo-mutants options]}
shift
work=$(mktemp -d /tmp/altfuse-mutants.XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/src"
git archive HEAD | tar -x -C "$work/src"
# The tests link the rlib; the native cdylib (for wasm-pack) would be linked again for every mutant.
sed -i 's/^crate-type = \["cdylib", "rlib"\]$/crate-type = ["rlib"]/' "$work/src/Cargo.toml"
grep -q '^crate-type = \["rlib"\]$' "$work/src/Cargo.toml"
cat > "$work/cargo" <<'WRAP'
#!/bin/bash
# The build phase builds the lib's tests only; the test phase runs them, and only when they
# pass builds and runs the integration tests: most mutants fail the lib's tests, and then the
# rlib's build and seven links are saved. The first failure ends a run (a caught mutant needs no
# more). Five slow lib tests are left out: they test number formatting, float widening and the
# log head scan, none of which calls src/fusion.
REAL=${REAL_CARGO:-$HOME/.cargo/bin/cargo}
SKIP="--skip logs::binary::float --skip logs::tests::the_head_scan --skip export::tests::the_simulation_csv --skip export::tests::run_sized --skip export::tests::every_finite"
bins() { sed -n -e 's/^ *Executable .*(\(.*\))$/\1/p' -e 's/^ *Executable `\(.*\)`$/\1/p' "$1"; }
case " $* " in
  *" --no-run "*)
    rm -f .lib-bin
    printf '%s\n' "$@" > .full-args
    lib=(); for a in "$@"; do case $a in --test=*) ;; *) lib+=("$a") ;; esac; done
    flock /tmp/cargo.lock "$REAL" "${lib[@]}" 2>.build.err; rc=$?; cat .build.err >&2
    [ $rc -eq 0 ] && bins .build.err > .lib-bin
    exit $rc ;;
  *" test "*)
    if [ -s .lib-bin ]; then
      "$(cat .lib-bin)" -q $SKIP || exit $?
      mapfile -t full < .full-args
      flock /tmp/cargo.lock "$REAL" "${full[@]}" 2>.build.err || { cat .build.err >&2; exit 101; }
      # Every --test binary, or the run stops (a missing one would count mutants as missed).
      want=$(grep -c -e '^--test=' .full-args); got=$(bins .build.err | grep -vc '/deps/altfuse-')
      if [ "$want" != "$got" ]; then echo "wrapper: $got test binaries, not $want" >&2; pkill -f 'cargo-mutants mutants'; exit 2; fi
      # The smaller binaries first, the noise fit's last.
      for b in $(bins .build.err | grep -v -e '/deps/altfuse-' -e '/deps/fit-') $(bins .build.err | grep '/deps/fit-'); do
        "$b" -q || exit $?
      done
      exit 0
    fi
    exec flock /tmp/cargo.lock "$REAL" "$@" ;;
  *) exec flock /tmp/cargo.lock "$REAL" "$@" ;;
esac
WRAP
chmod +x "$work/cargo"
cd "$work/src"
# No debug info: the links of the seven test binaries are most of a mutant's build.
export CARGO_PROFILE_DEV_DEBUG=0 CARGO_PROFILE_TEST_DEBUG=0
CARGO="$work/cargo" CARGO_TARGET_DIR="$work/target" cargo-mutants mutants -j 1 \
  --timeout "${MUTANTS_TIMEOUT:-900}" --build-timeout 1800 \
  -C --lib -C --test=noise_from_log -C --test=fusion_logs -C --test=sensor_edges -C --test=rangefinder -C --test=ground_start -C --test=fit -C --test=photos \
  -o "$out" "$@"

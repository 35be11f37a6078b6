#!/usr/bin/env bash
# cargo-mutants on a clean snapshot of HEAD, every cargo call under the machine-wide build lock.
#   scripts/mutants.sh OUT_DIR [cargo-mutants options: -f FILE, -F REGEX, ...]
# e.g. scripts/mutants.sh /tmp/m -f src/fusion/sensors/accel.rs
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
cat > "$work/cargo" <<'WRAP'
#!/bin/bash
REAL=${REAL_CARGO:-$HOME/.cargo/bin/cargo}
case " $* " in
  *" --no-run "*)
    rm -f .test-bins
    flock /tmp/cargo.lock "$REAL" "$@" 2>.build.err; rc=$?; cat .build.err >&2
    [ $rc -eq 0 ] && sed -n -e 's/^ *Executable .*(\(.*\))$/\1/p' -e 's/^ *Executable `\(.*\)`$/\1/p' .build.err > .test-bins
    exit $rc ;;
  *" test "*)
    if [ -s .test-bins ]; then rc=0; while read -r b; do "$b" || rc=$?; done < .test-bins; exit $rc; fi
    exec flock /tmp/cargo.lock "$REAL" "$@" ;;
  *) exec flock /tmp/cargo.lock "$REAL" "$@" ;;
esac
WRAP
chmod +x "$work/cargo"
cd "$work/src"
# No debug info: the links of the seven test binaries are most of a mutant's build.
export CARGO_PROFILE_DEV_DEBUG=0 CARGO_PROFILE_TEST_DEBUG=0
CARGO="$work/cargo" CARGO_TARGET_DIR="$work/target" cargo-mutants mutants -j 1 \
  --timeout 900 --build-timeout 1800 \
  -C --lib -C --test=noise_from_log -C --test=fusion_logs -C --test=sensor_edges -C --test=rangefinder -C --test=ground_start -C --test=fit -C --test=photos \
  -o "$out" "$@"

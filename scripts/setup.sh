#!/usr/bin/env bash
# Installs everything altfuse needs on a fresh machine of this kind, skipping what is there.
#   scripts/setup.sh          native + wasm toolchain, browser, page-test deps
#   scripts/setup.sh native   only what `cargo test` needs (nothing beyond the Rust toolchain)
# Every step uses a package registry only (crates.io, Debian, npm); see ../shared/TOOLCHAIN.md.
set -euo pipefail
cd "$(dirname "$0")/.."

log() { printf '[setup] %s\n' "$*" >&2; }
want="${1:-all}"

# The wasm-bindgen CLI must match the wasm-bindgen crate in Cargo.lock exactly.
wb_version() {
  awk '/^name = "wasm-bindgen"$/ {getline; gsub(/version = |"/, ""); print; exit}' Cargo.lock
}

if [ "$want" = native ]; then exit 0; fi

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  log "adding rust target wasm32-unknown-unknown"
  rustup target add wasm32-unknown-unknown
fi

apt_pkgs=()
command -v wasm-opt >/dev/null || apt_pkgs+=(binaryen)
[ -x /usr/bin/chromium ] || apt_pkgs+=(chromium)
[ -x /usr/bin/chromedriver ] || apt_pkgs+=(chromium-driver)
if [ ${#apt_pkgs[@]} -gt 0 ]; then
  log "apt-get install ${apt_pkgs[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${apt_pkgs[@]}" >/dev/null
fi

if ! command -v wasm-pack >/dev/null; then
  log "cargo install wasm-pack (a few minutes, once)"
  cargo install wasm-pack --locked --quiet
fi

if [ -f Cargo.lock ]; then
  v="$(wb_version)"
  if [ -n "$v" ] && ! wasm-bindgen --version 2>/dev/null | grep -qF "$v"; then
    log "cargo install wasm-bindgen-cli $v (a few minutes, once)"
    cargo install wasm-bindgen-cli --version "=$v" --locked --quiet --force
  fi
fi

if [ -f tests/e2e/package.json ] && [ ! -d tests/e2e/node_modules/playwright-core ]; then
  log "npm install playwright-core (page tests)"
  (cd tests/e2e && npm install --no-audit --no-fund --silent)
fi
log "toolchain ready"

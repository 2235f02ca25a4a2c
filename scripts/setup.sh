#!/usr/bin/env bash
# Installs what is missing: the wasm target (and clippy, rustfmt), wasm-pack, the wasm-bindgen CLI of
# the version in Cargo.lock, binaryen's wasm-opt, esbuild (scripts/dist.mjs's
# bundler), reveal.js (the lecture deck) and playwright-core from npm (package-lock.json; the release wasm
# builds run node_modules/.bin/wasm-opt, which the scripts put on PATH), and
# (with --browser) Chromium.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { echo "setup: $*"; }

# What rust-toolchain.toml names, on its channel: the wasm target (needed), clippy and rustfmt
# (for development; the suite runs without them).
if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  say "adding the wasm32-unknown-unknown target"
  rustup target add wasm32-unknown-unknown
fi
for c in clippy rustfmt; do
  rustup component list --installed | grep -q "^$c" || rustup component add "$c" || say "could not add $c; the suite does not need it"
done

install_crate() { # name version
  # --locked first; some registry mirrors lack a locked transitive version,
  # so fall back to a fresh resolution of the same crate version.
  cargo install --locked "$1" --version "$2" || cargo install "$1" --version "$2"
}

if ! command -v wasm-pack >/dev/null; then
  say "installing wasm-pack"
  install_crate wasm-pack 0.15.1
fi

want=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
have=$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)
if [ "$have" != "$want" ]; then
  say "installing wasm-bindgen-cli $want (found '${have:-none}')"
  install_crate wasm-bindgen-cli "$want"
fi

if [ "${1:-}" = "--browser" ]; then
  if [ ! -x /usr/bin/chromium ]; then
    say "installing Debian's chromium"
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -q
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium
  fi
fi

if [ ! -x node_modules/.bin/wasm-opt ] || [ ! -d node_modules/esbuild ] || [ ! -d node_modules/reveal.js ] || [ ! -d node_modules/playwright-core ]; then
  say "installing binaryen (wasm-opt), esbuild, reveal.js and playwright-core (npm ci)"
  npm ci --no-audit --no-fund
fi

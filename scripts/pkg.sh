#!/usr/bin/env bash
# Builds the wasm package the page loads: crates/wasm into pkg/eppo.js and
# pkg/eppo_bg.wasm. Extra arguments go to wasm-pack (after `--`, to cargo).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$PWD/node_modules/.bin:$PATH"
exec wasm-pack build crates/wasm --target web --release --out-dir ../../pkg --out-name eppo "$@"

#!/usr/bin/env bash
# Sets up what is missing, builds the wasm package and serves the explorer.
set -euo pipefail
cd "$(dirname "$0")/.."
# Release wasm builds run binaryen's wasm-opt from npm (Cargo.toml, scripts/setup.sh).
export PATH="$PWD/node_modules/.bin:$PATH"
scripts/setup.sh
scripts/pkg.sh
port="${PORT:-8000}"
echo "eppo explorer: http://127.0.0.1:$port/  (Ctrl-C stops)"
exec python3 -m http.server "$port" --bind 127.0.0.1

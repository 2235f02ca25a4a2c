#!/usr/bin/env bash
# Offline builds: dist/eppo/ for any static host, and dist/eppo.html, a single
# file (page and worker bundled by esbuild, wasm inlined) that works
# double-clicked from a USB stick. SKIP_BUILD=1 reuses the existing pkg/.
set -euo pipefail
cd "$(dirname "$0")/.."
# Release wasm builds run binaryen's wasm-opt from npm (Cargo.toml, scripts/setup.sh).
export PATH="$PWD/node_modules/.bin:$PATH"
if [ "${SKIP_BUILD:-0}" != 1 ]; then
  scripts/setup.sh
  scripts/pkg.sh
elif [ ! -d node_modules/esbuild ]; then
  # The bundler, even when the wasm is not rebuilt (package-lock.json).
  npm ci --no-audit --no-fund
fi
node scripts/dist.mjs

#!/usr/bin/env bash
# Offline builds: dist/eppo/ for any static host, and dist/eppo.html, a single
# file (wasm and worker inlined) that works double-clicked from a USB stick.
# SKIP_BUILD=1 reuses the existing pkg/.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${SKIP_BUILD:-0}" != 1 ]; then
  wasm-pack build --target web --release
fi
node scripts/dist.mjs

#!/usr/bin/env bash
# Runs the benchmark workloads natively and in wasm under Node in one go and
# prints a table (medians; the wasm/native ratio of one run is the figure
# that counts on a noisy machine), then the thread scaling natively and of
# the worker pool in headless Chromium, and frames while α and η are dragged.
# Benchmarks print; they never fail CI.
set -euo pipefail
cd "$(dirname "$0")/.."
# Release wasm builds run binaryen's wasm-opt from npm (Cargo.toml, scripts/setup.sh).
export PATH="$PWD/node_modules/.bin:$PATH"
scripts/setup.sh
out=$(mktemp -d)
cargo build --release --features bench --bin eppo-bench
wasm-pack build crates/wasm --target nodejs --release --out-dir ../../target/bench-pkg --out-name eppo -- --features bench >/dev/null 2>&1
scripts/pkg.sh >/dev/null 2>&1
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); single-threaded"
target/release/eppo-bench > "$out/native.json"
node scripts/bench.mjs "$out/native.json" "$PWD/target/bench-pkg" "$PWD/pkg/eppo_bg.wasm"
echo
echo "native threads (bit-identical results checked):"
target/release/eppo-bench --scaling
echo
node scripts/bench-browser.mjs || true
echo
node scripts/bench-drag.mjs || true

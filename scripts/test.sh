#!/usr/bin/env bash
# Sets up what is missing, then runs every check: formatting, clippy (native
# and wasm32), the test suite natively and under Node, and the page in
# headless Chromium. Prints the count of tests each runner ran.
set -euo pipefail
cd "$(dirname "$0")/.."
# Release wasm builds run binaryen's wasm-opt from npm (Cargo.toml, scripts/setup.sh).
export PATH="$PWD/node_modules/.bin:$PATH"
scripts/setup.sh --browser
log=$(mktemp -d)

echo "== cargo fmt --check"
cargo fmt --check
echo "== fastmath's tables are what their generator prints"
python3 src/numerics/fastmath/tables.py | cmp - src/numerics/fastmath/tables.rs
echo "== cargo clippy (native, wasm32)"
cargo clippy --workspace --all-targets -- -D warnings
cargo clippy --workspace --all-targets --target wasm32-unknown-unknown -- -D warnings
echo "== cargo doc"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --lib --no-deps --quiet

# The suite's optimised builds skip LTO and use parallel codegen units: the
# same IEEE arithmetic (Rust never contracts or reorders float operations), so
# the same numbers, in a fraction of the build time. The page keeps the full
# release profile below.
export CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16
echo "== cargo test (native)"
cargo test --workspace --release 2>&1 | tee "$log/native.txt"
echo "== wasm-pack test --node (the library, then the wasm boundary)"
{ wasm-pack test --node --release && wasm-pack test --node --release crates/wasm; } 2>&1 | tee "$log/node.txt"
echo "== the page in headless Chromium"
env -u CARGO_PROFILE_RELEASE_LTO -u CARGO_PROFILE_RELEASE_CODEGEN_UNITS scripts/pkg.sh
echo "== the page's modules under Node (the URL codec, the store, the stepped run)"
node --test tests/www/ 2>&1 | tee "$log/modules.txt"
node --test tests/browser/ 2>&1 | tee "$log/browser.txt"

count() { # sums "test result: ok. N passed" lines of the wasm-bindgen/cargo runners
  grep -Eo 'test result: ok\. [0-9]+ passed' "$1" | awk '{ s += $4 } END { print s + 0 }'
}
native=$(count "$log/native.txt")
# wasm-pack also runs the doctests natively; count only the wasm runs (no "measured").
node=$(grep -E 'test result: ok\. [0-9]+ passed; 0 failed; [0-9]+ ignored; [0-9]+ filtered out' "$log/node.txt" \
  | grep -v measured | grep -Eo 'ok\. [0-9]+' | awk '{ s += $2 } END { print s + 0 }')
modules=$(grep -Eo '^# pass [0-9]+' "$log/modules.txt" | awk '{ print $3 }')
browser=$(grep -Eo '^# pass [0-9]+' "$log/browser.txt" | awk '{ print $3 }')
echo
echo "tests run: native $native, wasm under Node $node, page modules under Node $modules, browser $browser"
if [ "$native" -eq 0 ] || [ "$node" -eq 0 ] || [ "${modules:-0}" -eq 0 ] || [ "${browser:-0}" -eq 0 ]; then
  echo "error: a runner ran no test" >&2
  exit 1
fi
echo "$((native + node + modules + browser)) passed, 0 failed"

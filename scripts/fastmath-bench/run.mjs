import { readFileSync } from 'node:fs';
const mod = new WebAssembly.Module(readFileSync(process.argv[2]));
// The eppo rlib links wasm-bindgen's imports; the bench never calls them.
const imports = {};
for (const { module, name, kind } of WebAssembly.Module.imports(mod)) {
  imports[module] ??= {};
  if (kind === 'function') imports[module][name] = () => { throw new Error(`${module}.${name}`); };
}
const instance = new WebAssembly.Instance(mod, imports);
const n = 200_000, names = ['exp', 'ln', 'ln_1p', 'exp_m1'];
const best = Array(8).fill(Infinity), chk = Array(8);
for (let round = 0; round < 60; round++) for (let w = 0; w < 8; w++) {
  const t = performance.now(); chk[w] = instance.exports.bench(w, n); best[w] = Math.min(best[w], performance.now() - t);
}
for (let w = 0; w < 8; w++) console.log(`wasm   ${w < 4 ? 'fastmath' : 'std     '} ${names[w % 4].padEnd(6)}: ${(best[w] / n * 1e6).toFixed(2)} ns/call (checksum ${chk[w].toExponential(6)})`);

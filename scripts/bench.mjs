// Wasm side of scripts/bench.sh: times the same workloads in the nodejs build
// (one warm-up call, then repeated calls for at least 0.3 s, median), reads
// the native figures from the JSON file given, and prints the table.
import fs from 'node:fs';
import zlib from 'node:zlib';
import { createRequire } from 'node:module';

const [nativeJson, pkgDir, webWasm] = process.argv.slice(2);
const wasm = createRequire(import.meta.url)(`${pkgDir}/eppo.js`);
const native = JSON.parse(fs.readFileSync(nativeJson, 'utf8')).native;
const list = wasm.benchWorkloads();

const rows = list.map((w, i) => {
  const check = wasm.benchRun(i);
  const times = [];
  const start = performance.now();
  while (times.length < 5 || (performance.now() - start < 300 && times.length < 200)) {
    const t = performance.now();
    wasm.benchRun(i);
    times.push(performance.now() - t);
  }
  times.sort((a, b) => a - b);
  return { ...w, median_ms: times[Math.floor(times.length / 2)], checksum: check };
});

const per = (r) => r.median_ms / r.ops;
const show = (ms) => (ms < 0.01 ? `${(ms * 1e3).toFixed(2)} µs` : ms < 10 ? `${ms.toFixed(3)} ms` : `${ms.toFixed(1)} ms`);
const lines = [
  '| workload | native median | wasm median | wasm/native | target (native) | native vs target |',
  '|---|---|---|---|---|---|',
];
rows.forEach((w, i) => {
  const n = native[i];
  const ratio = per(w) / per(n);
  // fastmath makes the two builds compute the same bits: checksums must be equal.
  const same = w.checksum === n.checksum ? '' : ' (checksums differ)';
  lines.push(`| ${w.name}, per ${w.unit} | ${show(per(n))} | ${show(per(w))} | ${ratio.toFixed(2)}${same} | ≤ ${show(w.target_ms)} | ${(per(n) / w.target_ms * 100).toFixed(0)}% |`);
});
const gz = zlib.gzipSync(fs.readFileSync(webWasm), { level: 9 }).length;
const js = zlib.gzipSync(fs.readFileSync(webWasm.replace(/_bg\.wasm$/, '.js')), { level: 9 }).length;
lines.push(`| release wasm package (web), gzipped | ${(gz / 1024).toFixed(1)} kB wasm + ${(js / 1024).toFixed(1)} kB js | | | ≤ 200 kB | ${((gz + js) / 2048).toFixed(0)}% |`);
const differ = rows.filter((w, i) => w.checksum !== native[i].checksum).length;
lines.push('', differ ? `checksums: ${differ} of ${rows.length} rows DIFFER native vs wasm` : `checksums: all ${rows.length} rows bit-identical native vs wasm`);
console.log(lines.join('\n'));

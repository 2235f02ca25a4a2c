// Wasm side of scripts/bench.sh: times the same workloads in the nodejs build
// (one warm-up call, then repeated calls for at least 0.3 s, median), reads
// the native figures from the JSON file given, and prints the table. Only the
// workloads in that file are timed (`eppo-bench --only 3,4` writes a subset).
import fs from 'node:fs';
import zlib from 'node:zlib';
import { createRequire } from 'node:module';

const [nativeJson, pkgDir, webWasm] = process.argv.slice(2);
const wasm = createRequire(import.meta.url)(`${pkgDir}/eppo.js`);
const native = JSON.parse(fs.readFileSync(nativeJson, 'utf8')).native;
const list = wasm.benchWorkloads();

// This thread's time on a CPU in ms (Linux; NaN elsewhere): without the
// waits for a core that other jobs on a shared machine held.
const cpuMs = () => {
  try {
    return Number(fs.readFileSync('/proc/thread-self/schedstat', 'utf8').split(' ')[0]) / 1e6;
  } catch {
    return NaN;
  }
};

const rows = native.map((n) => {
  const i = n.index;
  const w = list[i];
  const check = wasm.benchRun(i);
  const times = [];
  const start = performance.now();
  const cpu0 = cpuMs();
  while (times.length < 5 || (performance.now() - start < 300 && times.length < 200)) {
    const t = performance.now();
    wasm.benchRun(i);
    times.push(performance.now() - t);
  }
  const cpu_ms = (cpuMs() - cpu0) / times.length;
  times.sort((a, b) => a - b);
  return { ...w, median_ms: times[Math.floor(times.length / 2)], cpu_ms, checksum: check };
});

const per = (r) => r.median_ms / r.ops;
const show = (ms) => (ms < 0.01 ? `${(ms * 1e3).toFixed(2)} µs` : ms < 10 ? `${ms.toFixed(3)} ms` : `${ms.toFixed(1)} ms`);
const lines = [
  '| workload | native median | wasm median | wasm/native | target (native) | native vs target | wasm/native by CPU time |',
  '|---|---|---|---|---|---|---|',
];
rows.forEach((w, i) => {
  const n = native[i];
  const ratio = per(w) / per(n);
  // fastmath makes the two builds compute the same bits: checksums must be equal.
  const same = w.checksum === n.checksum ? '' : ' (checksums differ)';
  lines.push(`| ${w.name}, per ${w.unit} | ${show(per(n))} | ${show(per(w))} | ${ratio.toFixed(2)}${same} | ≤ ${show(w.target_ms)} | ${(per(n) / w.target_ms * 100).toFixed(0)}% | ${(w.cpu_ms / n.cpu_ms).toFixed(2)} |`);
});
// The package size row needs the web build (scripts/bench.sh makes it).
if (webWasm) {
  const gz = zlib.gzipSync(fs.readFileSync(webWasm), { level: 9 }).length;
  const js = zlib.gzipSync(fs.readFileSync(webWasm.replace(/_bg\.wasm$/, '.js')), { level: 9 }).length;
  lines.push(`| release wasm package (web), gzipped | ${(gz / 1024).toFixed(1)} kB wasm + ${(js / 1024).toFixed(1)} kB js | | | ≤ 200 kB | ${((gz + js) / 2048).toFixed(0)}% | |`);
}
const differ = rows.filter((w, i) => w.checksum !== native[i].checksum).length;
lines.push('', differ ? `checksums: ${differ} of ${rows.length} rows DIFFER native vs wasm` : `checksums: all ${rows.length} rows bit-identical native vs wasm`);
console.log(lines.join('\n'));

// The browser side of scripts/bench.sh: the regret sweep of the benchmark
// (13 α + UCB1, 400 runs each, the defaults of src/bench.rs's workload 7) on
// the page's worker pool (www/pool.js) in headless Chromium, with 1 worker,
// 2 workers and all cores, alternated and repeated; best and median wall
// time, the workers' CPU time (from /proc, so what the split costs shows even
// on a loaded machine), and whether every curve has the bits of
// the 1-worker run. Prints a table; never fails (a missing browser or pkg/
// prints why and exits 0).
//
// node scripts/bench-browser.mjs [repeats=3]   (after scripts/pkg.sh)
//
// With --link [hash] it instead opens the page at a regret link that runs on
// open (by default 12 α × 100 runs of horizon 10⁶) and waits for
// 'eppo:regret-done': wall time, the longest main-thread tasks ('longtask'
// entries), the peak of the main thread's JS heap and of the renderer
// process's memory (its VmRSS, which holds the workers and their wasm memory)
// during the run, and both again after the run and a forced GC.
//
// node scripts/bench-browser.mjs --link ['#rdone=1&runs=…']
import http from 'node:http';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const LINK = process.argv[2] === '--link';
const REPEATS = Math.max(1, Number(process.argv[2]) || 3);
const HASH = (LINK && process.argv[3]) || '#rdone=1&runs=100&horizon=1000000&every=200&ralphas=-10,-5,-2,-1,0,0.5,1,1.5,2,3,5,10&ucb=0';
const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.css': 'text/css', '.json': 'application/json' };

/** The pids of `root` and its descendants (from /proc's parent links). */
function descendants(root) {
  const parent = new Map();
  for (const pid of fs.readdirSync('/proc').filter((d) => /^\d+$/.test(d))) {
    try { parent.set(pid, fs.readFileSync(`/proc/${pid}/stat`, 'utf8').split(') ')[1].split(' ')[1]); } catch { /* it ended */ }
  }
  const out = new Set([String(root)]);
  for (let grew = true; grew;) {
    grew = false;
    for (const [pid, pp] of parent) if (!out.has(pid) && out.has(pp)) { out.add(pid); grew = true; }
  }
  return out;
}

/** MB of VmRSS of the renderer processes under `root`, and of all its processes. */
function rss(root) {
  let renderer = 0, all = 0;
  for (const pid of descendants(root)) {
    try {
      const kb = Number(/VmRSS:\s+(\d+)/.exec(fs.readFileSync(`/proc/${pid}/status`, 'utf8'))?.[1] ?? 0);
      all += kb;
      if (fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8').includes('--type=renderer')) renderer += kb;
    } catch { /* it ended */ }
  }
  return { renderer: renderer / 1024, all: all / 1024 };
}

// A flag Chromium ignores, to find this browser's processes in /proc.
const MARK = `--eppo-bench=${process.pid}`;

/** The pid of the browser process started with MARK; null without /proc. */
function browserPid() {
  try {
    for (const pid of fs.readdirSync('/proc').filter((d) => /^\d+$/.test(d))) {
      try {
        const cmd = fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8').split('\0');
        if (cmd.includes(MARK) && !cmd.some((a) => a.startsWith('--type='))) return pid;
      } catch { /* it ended */ }
    }
  } catch { /* no /proc */ }
  return null;
}

/** The page at `HASH`, measured while its regret run runs on open. */
async function link(browser, base) {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('HeapProfiler.enable');
  await page.addInitScript(() => {
    window.bench = { tasks: [], done: null, start: null };
    // The run starts when the status line says so (the page's load comes before).
    new MutationObserver(() => {
      if (window.bench.start === null && document.getElementById('status')?.textContent.startsWith('Regret: running')) window.bench.start = performance.now();
    }).observe(document, { subtree: true, childList: true, characterData: true });
    new PerformanceObserver((list) => { for (const e of list.getEntries()) window.bench.tasks.push([e.duration, e.startTime]); })
      .observe({ type: 'longtask', buffered: true });
    window.addEventListener('eppo:regret-done', () => { window.bench.done = performance.now(); });
  });
  const pid = browserPid();
  const mb = (b) => b / 2 ** 20;
  const heap = async () => mb((await cdp.send('Runtime.getHeapUsage')).usedSize);
  let peakHeap = 0, peakRenderer = 0, peakAll = 0, sampling = true;
  const cpu = new Map(); // worker thread id -> its CPU seconds, last seen (workers may end before the run does)
  const sampler = (async () => {
    while (sampling) {
      peakHeap = Math.max(peakHeap, await heap().catch(() => 0));
      if (pid) { const r = rss(pid); peakRenderer = Math.max(peakRenderer, r.renderer); peakAll = Math.max(peakAll, r.all); }
      if (pid) for (const [tid, v] of workerCpu(pid) ?? []) cpu.set(tid, v);
      await new Promise((r) => setTimeout(r, 250));
    }
  })();
  const t0 = Date.now();
  await page.goto(`${base}/index.html${HASH}`);
  await page.waitForFunction(() => window.bench.done !== null, null, { timeout: 3_600_000, polling: 1000 });
  const wall = (Date.now() - t0) / 1000;
  sampling = false;
  await sampler;
  const status = await page.$eval('#status', (el) => el.textContent);
  // Idle workers may be let go a moment after the run: settle, then collect.
  await page.waitForTimeout(3000);
  await cdp.send('HeapProfiler.collectGarbage');
  await page.waitForTimeout(1000);
  const after = { heap: await heap(), ...(pid ? rss(pid) : {}) };
  const { tasks, memory, start } = await page.evaluate(() => ({ ...window.bench, memory: performance.memory?.usedJSHeapSize ?? null }));
  const top = [...tasks].sort((a, b) => b[0] - a[0]);
  const during = top.filter(([d, t]) => t + d > start);
  const f = (v) => (v === undefined ? 'n/a' : `${v.toFixed(0)} MB`);
  const list = (l) => l.slice(0, 5).map(([d, t]) => `${d.toFixed(0)} ms at ${(t / 1000).toFixed(1)} s`).join(', ') || 'none ≥ 50 ms';
  console.log([
    `regret link in headless Chromium (${os.cpus().length} cores, load average ${os.loadavg()[0].toFixed(1)}): ${HASH}`,
    `page status: ${status}`,
    `wall time, navigation to 'eppo:regret-done': ${wall.toFixed(1)} s; the workers' CPU time ${[...cpu.values()].reduce((a, b) => a + b, 0).toFixed(1)} s (${cpu.size} worker threads)`,
    `longest main-thread tasks during the run (from ${(start / 1000).toFixed(1)} s after navigation): ${list(during)} (${during.length} tasks ≥ 50 ms); with the page's load: ${list(top)}`,
    `peak during the run: main-thread JS heap ${f(peakHeap)}, renderer VmRSS ${pid ? f(peakRenderer) : 'n/a'}, all Chromium processes ${pid ? f(peakAll) : 'n/a'}`,
    `after the run and a forced GC: main-thread JS heap ${f(after.heap)} (performance.memory ${memory === null ? 'n/a' : f(mb(memory))}), renderer VmRSS ${f(after.renderer)}, all Chromium processes ${f(after.all)}`,
  ].join('\n'));
}

/** CPU seconds (user + system) of every Web Worker thread of Chromium's
 * renderers (those under the browser process `root` if given), by thread id;
 * null where /proc is not there. */
function workerCpu(root = null) {
  const tick = 100; // USER_HZ: /proc's clock ticks per second on Linux
  try {
    const out = new Map();
    for (const pid of root ? descendants(root) : fs.readdirSync('/proc').filter((d) => /^\d+$/.test(d))) {
      let cmd;
      try { cmd = fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8'); } catch { continue; }
      if (!cmd.includes('--type=renderer')) continue;
      for (const tid of fs.readdirSync(`/proc/${pid}/task`)) {
        try {
          if (fs.readFileSync(`/proc/${pid}/task/${tid}/comm`, 'utf8').trim() !== 'DedicatedWorker') continue;
          const f = fs.readFileSync(`/proc/${pid}/task/${tid}/stat`, 'utf8').split(') ')[1].split(' ');
          out.set(tid, (Number(f[11]) + Number(f[12])) / tick);
        } catch { /* the thread ended */ }
      }
    }
    return out;
  } catch {
    return null;
  }
}

async function main() {
  if (!fs.existsSync(path.join(ROOT, 'pkg', 'eppo_bg.wasm'))) return console.log('browser pool: skipped (pkg/ missing: scripts/pkg.sh)');
  let chromium;
  try {
    ({ chromium } = await import('playwright-core'));
  } catch {
    return console.log('browser pool: skipped (playwright-core missing: npm ci)');
  }
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://x');
    if (url.pathname === '/') url.pathname = '/index.html';
    if (url.pathname === '/bench.html') return res.writeHead(200, { 'content-type': 'text/html' }).end('<!doctype html><meta charset="utf-8"><title>bench</title>');
    const file = path.join(ROOT, decodeURIComponent(url.pathname));
    if (!file.startsWith(ROOT) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) return res.writeHead(404).end();
    res.writeHead(200, { 'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
  await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update', '--no-first-run', MARK],
  });
  try {
    if (LINK) return await link(browser, `http://127.0.0.1:${server.address().port}`);
    const page = await browser.newPage();
    await page.goto(`http://127.0.0.1:${server.address().port}/bench.html`);
    const load0 = os.loadavg()[0];
    await page.evaluate(async () => {
      const { createPool, defaultSize } = await import('/www/pool.js');
      const SWEEP = [-10, -5, -3, -2, -1, -0.5, 0, 0.5, 1, 2, 3, 5, 10]; // settings::SWEEP_ALPHAS
      const config = { arms: 20, horizon: 1000, runs: 400, update_every: 20, eta0: 1, decay: 0.8, noise: 0.5, seed: 0 };
      const bits = (curves) => curves.map((c) => [...new Uint32Array(Float64Array.from([...c.mean, ...c.ci95]).buffer)].join(',')).join(';');
      window.bench = {
        sizes: [...new Set([1, 2, defaultSize()])],
        async start(size) {
          this.pool = createPool({ size });
          await this.pool.regret([{ ...config, runs: 2 * size, alpha: 1 }]); // every worker started and its wasm instantiated
        },
        async sweep() {
          const t = performance.now();
          const curves = await this.pool.regret([...SWEEP, null].map((alpha) => ({ ...config, alpha })));
          return { ms: performance.now() - t, bits: bits(curves) };
        },
        stop() { this.pool.cancel(); },
      };
    });
    const sizes = await page.evaluate(() => window.bench.sizes);
    const root = browserPid(); // this browser's workers only
    const ms = Object.fromEntries(sizes.map((s) => [s, []]));
    const cpu = Object.fromEntries(sizes.map((s) => [s, []])); // per repeat: CPU seconds of each worker
    const same = {};
    let reference = null;
    for (let r = 0; r < REPEATS; r++) {
      for (const size of sizes) {
        await page.evaluate((n) => window.bench.start(n), size);
        const before = workerCpu(root);
        const { ms: t, bits } = await page.evaluate(() => window.bench.sweep());
        const after = workerCpu(root); // before the workers end
        await page.evaluate(() => window.bench.stop());
        ms[size].push(t);
        if (before && after) cpu[size].push([...after].filter(([tid]) => before.has(tid)).map(([tid, v]) => v - before.get(tid)));
        reference ??= bits;
        same[size] = (same[size] ?? true) && bits === reference;
      }
    }
    const out = { sizes, ms, same, cpu, cores: await page.evaluate(() => navigator.hardwareConcurrency) };
    const load1 = os.loadavg()[0];
    const best = (v) => Math.min(...v);
    const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];
    const one = best(out.ms[1]);
    // From the workers' CPU time (Linux /proc), which other load on the
    // machine does not change: the total work n workers do, and the speed-up
    // it allows on n idle cores with the work evenly shared, n·CPU₁/CPUₙ (the
    // pieces' sizes bound the uneven end: a sweep is 2n pieces or more).
    const sum = (v) => v.reduce((a, b) => a + b, 0);
    const cpuOne = out.cpu[1].length ? median(out.cpu[1].map(sum)) : NaN;
    const cpuCols = (s) => (out.cpu[s].length
      ? `${(median(out.cpu[s].map(sum)) * 1e3).toFixed(0)} ms | ${((s * cpuOne) / median(out.cpu[s].map(sum))).toFixed(2)}×`
      : 'n/a | n/a');
    const lines = [
      `browser worker pool, headless Chromium (navigator.hardwareConcurrency ${out.cores}; load average ${load0.toFixed(1)} → ${load1.toFixed(1)} on ${os.cpus().length} cores; best of ${REPEATS}, alternated):`,
      '| regret sweep (13 α + UCB1, 400 runs) | wall, best | wall, median | speed-up (wall, best) | workers\' CPU time (median) | bound on idle cores, n·CPU₁/CPUₙ | bits equal to 1 worker |',
      '|---|---|---|---|---|---|---|',
      ...out.sizes.map((s) => `| ${s} worker${s === 1 ? '' : 's'} | ${best(out.ms[s]).toFixed(0)} ms | ${median(out.ms[s]).toFixed(0)} ms | ${(one / best(out.ms[s])).toFixed(2)}× | ${cpuCols(s)} | ${out.same[s] ? 'yes' : 'NO'} |`),
    ];
    if (load1 > 0.5 * os.cpus().length) lines.push(`(the machine was busy: a load of ${load1.toFixed(1)} on ${os.cpus().length} cores leaves the workers less than a core each, so the speed-up is a lower bound)`);
    console.log(lines.join('\n'));
  } finally {
    await browser.close();
    server.close();
  }
}

main().catch((e) => console.log(`browser pool: not measured (${e?.message ?? e})`));

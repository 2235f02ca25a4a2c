// The worker pool (www/pool.js) in headless Chromium: curves split over 1, 2
// and 4 workers, and over many pieces finishing out of order, have the bits of
// the single-call `regret`, progress adds up to every run, cancel() stops
// every worker, and idle workers end after a run of large pieces. The timing of the benchmark
// sweep on 1 and 2 workers is scripts/bench-browser.mjs (a benchmark, not a test).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, serve, launch } from './static-server.mjs';

// A blank page of the same origin to import the modules into.
const BLANK = '<!doctype html><meta charset="utf-8"><title>pool</title>';

let server, base, browser, page;
const problems = [];

before(async () => {
  ({ server, base } = await serve((pathname, res) => {
    if (pathname === '/favicon.ico') {
      res.writeHead(204).end();
      return true;
    }
    if (pathname === '/pool-test.html') {
      res.writeHead(200, { 'content-type': 'text/html' }).end(BLANK);
      return true;
    }
    return false;
  }));
  browser = await launch();
  page = await browser.newPage();
  page.on('console', (m) => { if (m.type() === 'error') problems.push(m.text()); });
  page.on('pageerror', (e) => problems.push(e.message));
  await page.goto(`${base}/pool-test.html`);
});

after(async () => {
  await browser?.close();
  server?.close();
});

const CONFIG = { arms: 10, horizon: 200, runs: 37, update_every: 20, eta0: 1, decay: 0.8, noise: 0.5, seed: 5 };

test('pooled curves have the bits of one regret call for 1, 2 and 4 workers', async () => {
  const out = await page.evaluate(async (config) => {
    const { createPool } = await import('/www/pool.js');
    const wasm = await import('/pkg/eppo.js');
    await wasm.default();
    const requests = [-2, 0.5, 10, null].map((alpha) => ({ ...config, alpha }));
    // Bit patterns, so that -0 and NaN could not hide a difference.
    const bits = (c) => [...new Uint32Array(Float64Array.from([...c.mean, ...c.ci95, ...c.average_reward, ...c.optimal_action]).buffer)].join(',');
    const reference = requests.map((r) => bits(wasm.regret(r, () => true)));
    const result = {};
    for (const size of [1, 2, 4]) {
      const pool = createPool({ size });
      let last = 0, calls = 0;
      const curves = await pool.regret(requests, { onProgress: (done, total) => { last = done; calls++; result.total = total; } });
      result[size] = { same: curves.map((c, i) => bits(c) === reference[i]), last, calls, running: pool.running };
      pool.cancel();
    }
    return result;
  }, CONFIG);
  for (const size of [1, 2, 4]) {
    assert.deepEqual(out[size].same, [true, true, true, true], `${size} workers`);
    assert.equal(out[size].last, 4 * CONFIG.runs, 'progress sums to every run');
    assert.ok(out[size].calls >= 4, 'progress while running');
    assert.equal(out[size].running, false);
  }
  assert.equal(out.total, 4 * CONFIG.runs);
  assert.deepEqual(problems, []);
});

test('pieces finishing out of order fold in run order into the bits of one regret call', async () => {
  const out = await page.evaluate(async (config) => {
    const { createPool } = await import('/www/pool.js');
    const wasm = await import('/pkg/eppo.js');
    await wasm.default();
    const requests = [-2, 10, null].map((alpha) => ({ ...config, alpha }));
    const bits = (c) => [...new Uint32Array(Float64Array.from([...c.mean, ...c.ci95, ...c.average_reward, ...c.optimal_action]).buffer)].join(',');
    const reference = requests.map((r) => bits(wasm.regret(r, () => true)));
    // Workers whose pieces' results arrive after a delay that varies from
    // piece to piece, so later pieces often arrive first.
    const arrived = []; // [request alpha, start] of each piece, as delivered
    let n = 0;
    const spawn = () => {
      const w = new Worker('/www/pool-worker.js', { type: 'module' });
      const runs = new Map();
      return {
        postMessage(m, t) { if (m.op === 'runs') runs.set(m.id, m); w.postMessage(m, t); },
        terminate() { w.terminate(); },
        set onerror(f) { w.onerror = f; },
        set onmessage(f) {
          w.onmessage = (e) => {
            const m = runs.get(e.data.id);
            if (!m || e.data.type !== 'result') { f(e); return; }
            setTimeout(() => { arrived.push([m.request.alpha, m.start]); f(e); }, (n++ * 17) % 29);
          };
        },
      };
    };
    // Pieces of 3 runs (3 values a step each), 13 per request.
    const pool = createPool({ size: 3, spawn, pieceValues: 3 * 3 * config.horizon });
    const curves = await pool.regret(requests);
    const late = arrived.filter(([a, s], i) => arrived.slice(i + 1).some(([b, t]) => b === a && t < s)).length;
    return { same: curves.map((c, i) => bits(c) === reference[i]), pieces: arrived.length, late, workers: pool.workers };
  }, CONFIG);
  assert.deepEqual(out.same, [true, true, true]);
  assert.equal(out.pieces, 3 * Math.ceil(CONFIG.runs / 3));
  assert.ok(out.late > 0, 'some pieces arrived before an earlier piece of their request');
  assert.equal(out.workers, 3, 'small pieces: the workers stay warm');
  assert.deepEqual(problems, []);
});

test('after a run of large pieces the idle workers end, and the next run starts new ones', async () => {
  const out = await page.evaluate(async (config) => {
    const { createPool } = await import('/www/pool.js');
    const pool = createPool({ size: 2 });
    // 4 × T = 2^20 doubles (8 MB) per accumulator: large.
    const big = { ...config, horizon: 2 ** 18, runs: 2, update_every: 1000, alpha: 1 };
    await pool.regret([big]);
    const after = pool.workers;
    const again = await pool.regret([{ ...config, alpha: 1 }]);
    const warm = pool.workers;
    pool.cancel();
    return { after, warm, again: again[0].mean.length };
  }, CONFIG);
  assert.deepEqual(out, { after: 0, warm: 2, again: CONFIG.horizon });
});

test('cancel stops every worker and the pool runs again afterwards', async () => {
  const out = await page.evaluate(async (config) => {
    const { createPool, Cancelled } = await import('/www/pool.js');
    const pool = createPool({ size: 2 });
    const big = { ...config, runs: 400, horizon: 1000, alpha: 0.5 };
    let progressed;
    const seen = new Promise((r) => { progressed = r; });
    const run = pool.regret([big, { ...big, alpha: 2 }], { onProgress: () => progressed() });
    await seen;
    pool.cancel();
    const outcome = await run.then(() => 'finished', (e) => (e instanceof Cancelled ? 'cancelled' : e.message));
    const again = await pool.regret([{ ...config, alpha: 1 }]);
    pool.cancel();
    return { outcome, running: pool.running, again: again[0].mean.length };
  }, CONFIG);
  assert.equal(out.outcome, 'cancelled');
  assert.equal(out.running, false);
  assert.equal(out.again, CONFIG.horizon);
});

test('the split covers the runs in order and the size is capped', async () => {
  const out = await page.evaluate(async () => {
    const { splitRuns, defaultSize } = await import('/www/pool.js');
    return { a: splitRuns(10, 3), b: splitRuns(2, 5), size: defaultSize(), capped: defaultSize(1) };
  });
  assert.deepEqual(out.a, [[0, 4], [4, 7], [7, 10]]);
  assert.deepEqual(out.b, [[0, 1], [1, 2]]);
  assert.ok(out.size >= 1 && out.size <= 8);
  assert.equal(out.capped, 1);
});

// The worker pool (www/pool.js) in headless Chromium: curves split over 1, 2
// and 4 workers have the bits of the single-call `regret`, progress adds up
// to every run, and cancel() stops every worker. The timing of the benchmark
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
    const bits = (c) => [...new Uint32Array(Float64Array.from([...c.mean, ...c.ci95]).buffer)].join(',');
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

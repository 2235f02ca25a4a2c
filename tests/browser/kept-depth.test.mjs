// Kept curves' settings (`s` in kc / ckc) are any JSON object: a deeply
// nested one is accepted by www/state.js, then cannot be cloned to the
// worker. A link must not stop the page from starting, nor leave a job
// that never ends.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { serve, launch } from './static-server.mjs';

let server, base, browser;
before(async () => {
  ({ server, base } = await serve());
  browser = await launch();
});
after(async () => {
  await browser?.close();
  server?.close();
});

const nested = (depth) => `{"x":${'['.repeat(depth)}${']'.repeat(depth)}}`;

for (const key of ['kc', 'ckc']) {
  for (const depth of [3000, 9000]) {
    test(`${key} whose settings nest ${depth} deep: the page starts, and the kept curve is refused or fails with a message`, async () => {
      const p = await browser.newPage();
      const errors = [];
      p.on('pageerror', (e) => errors.push(e.message));
      await p.goto(`${base}/index.html#${key}=[{"l":"a","s":${nested(depth)},"n":1,"r":1}]`);
      await p.waitForFunction(() => !/^Loading/.test(document.getElementById('status').textContent), null, { timeout: 30000 });
      // Settled: refused by the link check, or the recompute reported its error.
      await p.waitForFunction(() => !/^Recomputing/.test(document.getElementById('status').textContent), null, { timeout: 15000 }).catch(() => {});
      const r = await p.evaluate(() => ({ started: !!window.eppo, status: document.getElementById('status').textContent }));
      assert.ok(r.started, `the page did not start: ${r.status}`);
      assert.doesNotMatch(r.status, /^Recomputing/, `the kept curve job never ended: ${r.status}`);
      assert.deepEqual(errors, []);
      await p.close();
    });
  }
}

// The <eppo-view> custom element (www/eppo-view.js) on a course page, in
// headless Chromium: two elements on one page, attributes mirrored both
// ways, its events and methods.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { collectProblems, launch, serve } from './static-server.mjs';

let server, base, other, browser;
const problems = [];
/** A course page with two live figures, as a lecturer would write it. */
const COURSE = `<!doctype html><html lang="en"><head><meta charset="utf-8"><title>A course page</title><link rel="icon" href="data:,">
<script type="module" src="/www/eppo-view.js"></script></head><body>
<eppo-view id="a" view="grid" alpha="0.5" env="frozenlake" style="height: 420px"></eppo-view>
<eppo-view id="b" view="divergence" alpha="2" style="height: 360px"></eppo-view>
</body></html>`;

before(async () => {
  ({ server, base } = await serve((pathname, res) => {
    if (pathname !== '/course.html') return false;
    res.writeHead(200, { 'content-type': 'text/html' }).end(COURSE);
    return true;
  }));
  other = await serve(); // an explorer on another origin, for src=
  browser = await launch();
});
after(async () => {
  await browser?.close();
  server?.close();
  other?.server.close();
});

test('two <eppo-view> elements on one page show their views; attributes reach the view and follow it, with events, play and step', async () => {
  const p = await browser.newPage({ viewport: { width: 1000, height: 900 } });
  collectProblems(p, problems);
  await p.goto(`${base}/course.html`);
  await p.evaluate(() => Promise.all(['a', 'b'].map((id) => new Promise((ok) => {
    const e = document.getElementById(id);
    if (e.state) ok(); else e.addEventListener('eppo-ready', ok, { once: true });
  }))));
  const frame = (view) => p.frames().find((f) => new URL(f.url()).searchParams.get('embed') === view);
  const grid = frame('grid'), div = frame('divergence');
  assert.deepEqual(await grid.evaluate(() => [window.eppo.state.alpha, window.eppo.state.grid.env]), [0.5, 'frozenlake']);
  assert.equal(await div.evaluate(() => window.eppo.state.alpha), 2);
  // Attribute → view, with an eppo-change event back.
  const changed = p.evaluate(() => new Promise((ok) => document.getElementById('a').addEventListener('eppo-change', (e) => ok(e.detail.alpha), { once: true })));
  await p.evaluate(() => document.getElementById('a').setAttribute('alpha', '-3'));
  assert.equal(await changed, -3);
  assert.equal(await grid.evaluate(() => window.eppo.state.alpha), -3);
  assert.equal(await div.evaluate(() => window.eppo.state.alpha), 2, 'one element\'s α reached the other');
  // View → attribute: the view's own α box.
  await grid.evaluate(() => { const b = document.getElementById('alpha-number'); b.value = '4'; b.dispatchEvent(new Event('change', { bubbles: true })); });
  await p.waitForFunction(() => document.getElementById('a').getAttribute('alpha') === '4', null, { timeout: 10000 });
  // step() brings an eppo-iteration event.
  const stepped = p.evaluate(() => new Promise((ok) => { const a = document.getElementById('a'); a.addEventListener('eppo-iteration', (e) => ok(e.detail.iteration), { once: true }); a.step(); }));
  assert.ok((await stepped) >= 1);
  // A bad attribute is refused by the view (its message applies whole or not at all).
  await p.evaluate(() => document.getElementById('b').setAttribute('alpha', 'lots'));
  await p.waitForTimeout(300);
  assert.equal(await div.evaluate(() => window.eppo.state.alpha), 2);
  assert.deepEqual(problems, []);
  await p.close();
});

test('src= frames an explorer on another origin, which takes the element\'s attributes', async () => {
  const p = await browser.newPage({ viewport: { width: 1000, height: 600 } });
  collectProblems(p, problems);
  await p.goto(`${base}/course.html`);
  await p.evaluate((src) => new Promise((ok) => {
    const e = document.createElement('eppo-view');
    e.id = 'c';
    e.setAttribute('src', src);
    e.setAttribute('view', 'divergence');
    e.setAttribute('alpha', '-1');
    e.addEventListener('eppo-ready', ok, { once: true });
    document.body.append(e);
  }), `${other.base}/index.html`);
  const f = p.frames().find((x) => x.url().startsWith(other.base));
  assert.equal(await f.evaluate(() => window.eppo.state.alpha), -1);
  await p.evaluate(() => document.getElementById('c').setAttribute('alpha', '0.5'));
  await f.waitForFunction(() => window.eppo.state.alpha === 0.5, null, { timeout: 10000 });
  assert.deepEqual(problems, []);
  await p.close();
});

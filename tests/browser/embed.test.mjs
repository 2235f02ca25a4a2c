// Embed mode (?embed=VIEW, www/embed.js) in headless Chromium: each view in
// a frame from 320×240 to 1280×720, the controls `hide=` hides, an unknown
// view's message, and the postMessage API: driven by a parent on the page's
// own origin, ignored from another origin unless `origins=` allows it, and
// deaf to malformed messages. Screenshots go to test-output/screenshots/ (embed-*.png).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, collectProblems, launch, serve } from './static-server.mjs';

const SHOTS = path.join(ROOT, 'test-output', 'screenshots');

/** The framing page: one iframe, and every message it receives in `got` ({origin, data}). */
const PARENT = '<!doctype html><meta charset="utf-8"><link rel="icon" href="data:,"><body style="margin:0">'
  + '<script>window.got = []; addEventListener("message", (e) => got.push({ origin: e.origin, data: e.data }));</script>'
  + '<iframe id="f" width="320" height="240" style="border:0; display:block"></iframe></body>';
const parentPage = (pathname, res) => {
  if (pathname !== '/parent') return false;
  res.writeHead(200, { 'content-type': 'text/html' }).end(PARENT);
  return true;
};

/** Each view and the figure it must show. */
const VIEWS = {
  bandit: 'fig-bandit-later', fig1: 'fig-bandit-rows', regret: 'fig-regret', grid: 'fig-grid-world',
  compare: 'fig-compare', control: 'fig-cc-motion', divergence: 'fig-generator',
};
const SIZES = [[320, 240], [640, 360], [1280, 720]];

let server, base, other, browser;
const problems = [];

before(async () => {
  fs.mkdirSync(SHOTS, { recursive: true });
  ({ server, base } = await serve(parentPage));
  other = await serve(parentPage); // another port: another origin
  browser = await launch();
});

after(async () => {
  await browser?.close();
  server?.close();
  other?.server.close();
});

/** A parent page at `at` (a server's base), its frame showing `src` once the page in it has started. */
async function framed(at, src, viewport = { width: 1400, height: 900 }) {
  const p = await browser.newPage({ viewport });
  collectProblems(p, problems);
  await p.goto(`${at}/parent`);
  const f = await load(p, src);
  return { p, f };
}
/** Points the parent's frame at `src` and waits for the page in it to start. */
async function load(p, src) {
  await p.evaluate((u) => new Promise((ok) => { const f = document.getElementById('f'); f.onload = ok; f.src = u; }), src);
  const f = await (await p.$('#f')).contentFrame();
  await f.waitForFunction(() => window.eppo, null, { timeout: 20000 });
  return f;
}
const frames = (f) => f.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
/** Posts `messages` to the frame, as the parent. */
const send = (p, ...messages) => p.evaluate((ms) => { for (const m of ms) document.getElementById('f').contentWindow.postMessage(m, '*'); }, messages);
/** Waits for a message from eppo matching `match` (an object of fields) and returns it. */
async function receive(p, match, timeout = 20000) {
  const h = await p.waitForFunction((m) => window.got.find((g) => g.data?.eppo === 1
    && Object.entries(m).every(([k, v]) => (typeof v === 'object' ? Object.entries(v).every(([k2, v2]) => g.data[k]?.[k2] === v2) : g.data[k] === v))), match, { timeout });
  return h.jsonValue();
}

/** What in the frame reaches past its right edge, and where the view's figure is. */
const measure = (f, id) => f.evaluate((fig) => {
  const W = document.documentElement.clientWidth;
  const shown = (e) => e.getClientRects().length > 0;
  const past = [...document.body.querySelectorAll('*')].filter((e) => !e.closest('svg > *') && shown(e))
    .map((e) => [e, e.getBoundingClientRect()]).filter(([, r]) => r.right > W + 0.5 || r.left < -0.5)
    .map(([e, r]) => `${e.tagName.toLowerCase()}${e.id ? `#${e.id}` : ''} ${Math.round(r.left)}–${Math.round(r.right)}`);
  const svg = document.querySelector(`#${fig} svg`)?.getBoundingClientRect();
  const first = [...document.querySelectorAll('main figure svg')].find(shown)?.getBoundingClientRect();
  return {
    W, past, figure: svg && { w: svg.width, h: svg.height, right: svg.right }, firstTop: first?.top ?? Infinity, H: innerHeight,
    // (the page's heading stays for screen readers, one pixel and clipped: not shown)
    chrome: [...document.querySelectorAll('h1:not(.embed-title), footer, main > section, #presets-menu, #share')].filter(shown).map((e) => e.id || e.tagName.toLowerCase()),
  };
}, id);

test('every view fills its frame from 320×240 to 1280×720: its figure shows in the first screen, nothing reaches past the frame\'s edge, and no other part of the page shows', async () => {
  const { p } = await framed(base, `${base}/index.html?embed=divergence`);
  const sizes = [];
  try {
    for (const [view, id] of Object.entries(VIEWS)) {
      await p.$eval('#f', (f, [w, h]) => { f.width = w; f.height = h; }, SIZES[0]);
      const f = await load(p, `${base}/index.html?embed=${view}`);
      for (const [w, h] of SIZES) {
        await p.$eval('#f', (fr, [a, b]) => { fr.width = a; fr.height = b; }, [w, h]);
        // The charts redraw at the frame's new width (the control view's first one comes from its worker).
        await f.waitForFunction(([fig, width]) => {
          const r = document.querySelector(`#${fig} svg`)?.getBoundingClientRect();
          return document.documentElement.clientWidth <= width && r?.width > 0 && r.right <= document.documentElement.clientWidth + 0.5;
        }, [id, w], { timeout: 30000 }).catch(() => {});
        await frames(f);
        await frames(f);
        const m = await measure(f, id);
        const at = `${view} at ${w}×${h}`;
        assert.ok(m.figure?.w > 0 && m.figure.h > 0, `${at}: #${id} has no picture`);
        assert.ok(m.figure.right <= m.W + 0.5, `${at}: #${id} reaches ${m.figure.right} of ${m.W}`);
        assert.deepEqual(m.past, [], `${at}: past the frame's edge`);
        assert.ok(m.firstTop < m.H - 40, `${at}: the first figure starts at ${m.firstTop} of ${m.H}`);
        assert.deepEqual(m.chrome, [{ bandit: 'bandit', fig1: 'bandit', compare: 'grid', divergence: 'divergence' }[view] ?? view], `${at}: what of the page shows`);
        await (await p.$('#f')).screenshot({ path: path.join(SHOTS, `embed-${view}-${w}x${h}.png`) });
        sizes.push(`${at}: #${id} ${Math.round(m.figure.w)}×${Math.round(m.figure.h)}`);
      }
    }
  } finally {
    await p.close();
  }
  console.log(sizes.map((s) => `  ${s}`).join('\n'));
  assert.deepEqual(problems, []);
});

test('hide= hides the named controls and names a refused one; an unknown view says which views there are', async () => {
  const p = await browser.newPage({ viewport: { width: 900, height: 600 } });
  collectProblems(p, problems);
  try {
    await p.goto(`${base}/index.html?embed=grid&hide=eta,seed,play,bogus#v=2&alpha=0.5`);
    await p.waitForFunction(() => window.eppo && document.querySelector('#fig-grid-world svg'), null, { timeout: 20000 });
    const seen = await p.evaluate(() => Object.fromEntries(['eta-range', 'grid-seed', 'play', 'step', 'alpha-range', 'env'].map((id) => [id, document.getElementById(id).getClientRects().length > 0])));
    assert.deepEqual(seen, { 'eta-range': false, 'grid-seed': false, play: false, step: true, 'alpha-range': true, env: true });
    assert.match(await p.textContent('#embed-notice'), /hide: bogus is not a control \(the names: alpha, eta, /);
    assert.equal(await p.evaluate(() => window.eppo.state.alpha), 0.5, 'the hash carries the state');

    await p.goto(`${base}/index.html?embed=%3Cb%3Enope`);
    await p.waitForSelector('#embed-error');
    assert.match(await p.textContent('#embed-error'), /“<b>nope” is not a view\. embed= takes one of:/);
    const links = await p.$$eval('#embed-error a', (as) => as.map((a) => new URL(a.href).searchParams.get('embed')));
    assert.deepEqual(links, Object.keys(VIEWS));
  } finally {
    await p.close();
  }
  assert.deepEqual(problems, []);
});

test('a parent on the page\'s own origin sets α, reads the state back, hears each change, and plays and steps the grid run, hearing each iteration', async () => {
  const { p, f } = await framed(base, `${base}/index.html?embed=grid`, { width: 900, height: 700 });
  try {
    const ready = await receive(p, { type: 'ready' });
    assert.equal(ready.data.state.view, 'grid');
    await send(p, { eppo: 1, type: 'set', alpha: 0.5, seed: '7' });
    const changed = await receive(p, { type: 'changed', state: { alpha: 0.5 } });
    assert.equal(changed.data.state.seed, 7);
    await send(p, { eppo: 1, type: 'get', id: 'q1' });
    const got = await receive(p, { type: 'state', id: 'q1' });
    assert.equal(got.data.state.alpha, 0.5);
    assert.equal(await f.$eval('#alpha-number', (e) => e.value), '0.5', 'the α box follows');
    await send(p, { eppo: 1, type: 'step' });
    await receive(p, { type: 'iteration', view: 'grid', iteration: 1 });
    await send(p, { eppo: 1, type: 'play' });
    // (a frame may show two iterations at once: the event names the later)
    await p.waitForFunction(() => window.got.some((g) => g.data?.type === 'iteration' && g.data.iteration >= 3), null, { timeout: 20000 });
    await send(p, { eppo: 1, type: 'pause' }, { eppo: 1, type: 'get', id: 2 });
    const paused = await receive(p, { type: 'state', id: 2 });
    assert.equal(paused.data.state.playing, false);
    assert.ok(paused.data.state.iteration >= 3);
    assert.match(paused.data.state.hash, /alpha=0\.5/);
    assert.deepEqual([...new Set(await p.evaluate(() => window.got.map((g) => g.origin)))], [base], 'every message came from eppo');
  } finally {
    await p.close();
  }
  assert.deepEqual(problems, []);
});

test('a parent on another origin changes nothing and hears nothing unless origins= lists it; then it drives the view, and malformed messages change nothing and throw nothing', async () => {
  const { p, f } = await framed(other.base, `${base}/index.html?embed=grid`, { width: 900, height: 700 });
  try {
    // The attempt, then a marker: messages from one window arrive in order, so once the frame
    // answers the marker it has handled the attempt, and any reply would have come before the answer.
    await f.evaluate(() => addEventListener('message', (e) => { if (e.data === 'marker') parent.postMessage('answer', '*'); }));
    const alpha = await f.evaluate(() => window.eppo.state.alpha);
    await send(p, { eppo: 1, type: 'set', alpha: 0.5 }, { eppo: 1, type: 'step' }, { eppo: 1, type: 'get', id: 'x' }, 'marker');
    await p.waitForFunction(() => window.got.some((g) => g.data === 'answer'), null, { timeout: 10000 });
    await p.waitForTimeout(300);
    assert.deepEqual(await p.evaluate(() => window.got.map((g) => g.data)), ['answer'], 'the parent heard nothing from eppo');
    assert.equal(await f.evaluate(() => window.eppo.state.alpha), alpha);
    assert.equal(await f.evaluate(() => window.eppo.panels.grid.history().length), 0, 'the run did not step');

    const g = await load(p, `${base}/index.html?embed=grid&origins=https://a.example,${other.base}`);
    await g.evaluate(() => { window.errors = []; addEventListener('error', (e) => window.errors.push(e.message)); });
    await receive(p, { type: 'ready' });
    await send(p, { eppo: 1, type: 'set', alpha: 0.5 });
    const changed = await receive(p, { type: 'changed', state: { alpha: 0.5 } });
    assert.equal(changed.origin, base);

    const junk = [null, 1, 'set', [], [{ eppo: 1, type: 'set', alpha: 2 }], { eppo: 1 }, { eppo: '1', type: 'set', alpha: 2 }, { eppo: 1, type: {} },
      { eppo: 1, type: 'set', alpha: 'abc' }, { eppo: 1, type: 'set', alpha: 1e9 }, { eppo: 1, type: 'set', alpha: Infinity }, { eppo: 1, type: 'set', alpha: NaN },
      { eppo: 1, type: 'set', alpha: [2] }, { eppo: 1, type: 'set', alpha: { valueOf: 2 } }, { eppo: 1, type: 'set', alpha: '2'.repeat(1e6) },
      { eppo: 1, type: 'set', alpha: 2, eta: -1 }, { eppo: 1, type: 'set', alpha: 2, env: '__proto__' }, { eppo: 1, type: 'set', alpha: 2, seed: 1.5 },
      { eppo: 1, type: 'set', alpha: 2, seed: -1 }, { eppo: 1, type: 'set', alpha: 2, eta: null }, { eppo: 1, type: 'set', alpha: true },
      { eppo: 1, type: 'get', id: {} }, { eppo: 1, type: 'get', id: 'x'.repeat(1000) }, { eppo: 1, type: 'constructor' }, { eppo: 1, type: '__proto__' },
      { eppo: 1, type: 'toString' }, { eppo: 1, type: 'x'.repeat(1e5) }, new ArrayBuffer(8)];
    const before = await p.evaluate(() => window.got.length);
    await send(p, ...junk, { eppo: 1, type: 'get', id: 'end' });
    const end = await receive(p, { type: 'state', id: 'end' });
    assert.equal(end.data.state.alpha, 0.5, 'no malformed message set α');
    await p.waitForTimeout(300);
    assert.deepEqual((await p.evaluate((n) => window.got.slice(n).map((x) => x.data.type), before)), ['state'], 'the only answer is the one to the last get');
    assert.deepEqual(await g.evaluate(() => window.errors), []);
  } finally {
    await p.close();
  }
  assert.deepEqual(problems, []);
});

test('axe-core finds nothing in any embedded view', async () => {
  const axe = fs.readFileSync(path.join(ROOT, 'node_modules/axe-core/axe.min.js'), 'utf8');
  const p = await browser.newPage({ viewport: { width: 640, height: 360 } });
  collectProblems(p, problems);
  for (const [view, fig] of Object.entries(VIEWS)) {
    await p.goto(`${base}/index.html?embed=${view}`);
    await p.waitForFunction((id) => window.eppo && document.querySelector(`#${id} svg`), fig, { timeout: 60000 });
    // (injected through the debugger, which the page's CSP does not govern)
    await p.evaluate(axe);
    const found = await p.evaluate(async () => (await window.axe.run(document, { resultTypes: ['violations'] })).violations
      .map((v) => `${v.id} (${v.impact}, ${v.nodes.length}×: ${v.nodes.slice(0, 3).map((n) => n.target.join(' ')).join(', ')})`));
    assert.deepEqual(found, [], view);
  }
  await p.close();
  assert.deepEqual(problems, []);
});

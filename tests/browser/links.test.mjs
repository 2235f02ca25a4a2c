// Links are untrusted input: a seeded fuzzer opens crafted links on every
// slide path and checks that no script runs, nothing throws uncaught, the
// page starts, and the CSP reports no violation; links that ask for
// unbounded work stay within a memory bound.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, serve, launch, distHtml } from './static-server.mjs';
import { rng } from '../rng.mjs';

let server, base, browser;

before(async () => {
  ({ server, base } = await serve());
  browser = await launch();
});
after(async () => {
  await browser?.close();
  server?.close();
});

/** A page that records script run by a payload, uncaught errors and CSP violations. */
async function newPage() {
  const p = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const seen = { errors: [], violations: [] };
  p.on('pageerror', (e) => seen.errors.push(e.message));
  p.on('console', (m) => { if (m.type() === 'error') seen.errors.push(m.text()); });
  await p.addInitScript(() => {
    document.addEventListener('securitypolicyviolation', (e) => {
      (window.__violations ??= []).push(`${e.violatedDirective}: ${e.blockedURI}`);
    });
  });
  return { p, seen };
}

/** Waits until the page has started (or said why not). */
async function started(p) {
  await p.waitForFunction(() => !/^Loading/.test(document.getElementById('status')?.textContent ?? 'Loading'), null, { timeout: 30000 });
  return p.$eval('#status', (el) => el.textContent);
}

/** Asserts that nothing a link could do went through. */
async function unharmed(p, seen, link) {
  const r = await p.evaluate(() => ({
    pwned: window.__pwned ?? null,
    polluted: ({}).polluted ?? null,
    violations: window.__violations ?? [],
    status: document.getElementById('status').textContent,
    started: !!window.eppo,
  }));
  assert.equal(r.pwned, null, `script ran: ${link}`);
  assert.equal(r.polluted, null, `Object.prototype polluted: ${link}`);
  assert.deepEqual(r.violations, [], `CSP violations: ${link}`);
  assert.deepEqual(seen.errors, [], `uncaught errors: ${link}`);
  assert.ok(r.started, `the page did not start (${r.status}): ${link}`);
  assert.doesNotMatch(r.status, /failed to (load|start)|before initialization/, link);
}

const PWN = 'window.__pwned=1';
const PAYLOADS = [
  `<img src=x onerror=${PWN}>`, `"><svg onload=${PWN}>`, `</script><script>${PWN}</script>`, `javascript:${PWN}`,
  `<math><mtext><img src=x onerror=${PWN}></mtext></math>`,
  '__proto__', 'constructor', 'toString', 'hasOwnProperty', 'valueOf',
  '1e308', '-1e308', '-1', '2.5', 'NaN', 'Infinity', '', ' ', '0x10', '1e9',
  '\u202Eevil', '\u0007\u001b[31m', 'x'.repeat(30000),
  `[{"l":"<img src=x onerror=${PWN}>","s":{},"n":1,"r":1}]`, '[{"l":"a","s":{},"n":1e9,"r":1}]',
  '{"__proto__":{"polluted":1}}', '[{"__proto__":{"polluted":1},"l":"a","s":{"__proto__":{"polluted":1}},"n":1,"r":1}]',
  'FFF/F<H/FFG', 'SFFF/FHFH/FFFH/HFFG', '0:1e308', '1:2,x:<b>',
];
const SLIDES = ['', 'fig1', 'fig4-chain', 'fig4-cliffwalking', 'fig4-frozenlake', 'grid', 'compare', 'control', 'control-maps'];

const hashOf = (pairs) => '#' + new URLSearchParams(pairs).toString();

/** The link's keys, version 2's and version 1's, with the version key itself, and which of them are choices (from the page's own table). */
async function schema() {
  const { p } = await newPage();
  await p.goto(`${base}/index.html`);
  await started(p);
  const s = await p.evaluate(async () => {
    const { SCHEMA, V1_KEYS } = await import('./www/url.js');
    const choice = (k) => SCHEMA[k].kind === 'choice';
    const old = Object.keys(V1_KEYS);
    return { keys: ['v', ...Object.keys(SCHEMA), ...old], choices: [...Object.keys(SCHEMA).filter(choice), ...old.filter((k) => choice(V1_KEYS[k]))] };
  });
  await p.close();
  return s;
}

test('every state key has a check, and the defaults pass their own checks', async () => {
  const { p, seen } = await newPage();
  await p.goto(`${base}/index.html`);
  await started(p);
  const bad = await p.evaluate(async () => {
    const { DEFAULTS, PRESETS, withPatch } = await import('./www/store.js');
    const { SCHEMA, toUrl, fromUrl } = await import('./www/url.js');
    const paths = Object.entries(DEFAULTS).flatMap(([k, v]) => (v !== null && typeof v === 'object' ? Object.keys(v).map((n) => `${k}.${n}`) : [k]));
    const out = paths.filter((k) => !Object.hasOwn(SCHEMA, k)).map((k) => `${k}: no check`);
    // Each preset's link opens with nothing refused.
    for (const [name, preset] of Object.entries(PRESETS)) {
      const { rejected } = fromUrl(toUrl(withPatch(DEFAULTS, preset)));
      if (rejected.length) out.push(`${name}: ${rejected.join('; ')}`);
    }
    return out;
  });
  assert.deepEqual(bad, []);
  await unharmed(p, seen, 'defaults');
  await p.close();
});

test('a refused link value is named in a notice, falls back to its default, and the rest of the link applies', async () => {
  const { p, seen } = await newPage();
  await p.goto(`${base}/index.html#alpha=2&arms=1000&ctask=toString&seed=1e300&q=1e308,-1e308`);
  await started(p);
  const notice = await p.$eval('#link-notice', (el) => (el.hidden ? '' : el.textContent));
  for (const k of ['arms', 'ctask', 'seed', 'q']) assert.match(notice, new RegExp(`\\b${k} must be`), notice);
  const s = await p.evaluate(() => window.eppo.state);
  assert.equal(s.alpha, 2);
  assert.equal(s.bandit.arms, 10);
  assert.equal(s.control.task, 'pendulum');
  assert.equal(s.bandit.q, null);
  // A slide's link says so on the slide (the page's header is hidden there).
  await p.goto('about:blank');
  await p.goto(`${base}/index.html#slide=fig1&arms=1000`);
  await p.waitForFunction(() => window.eppo?.state.slide === 'fig1', null, { timeout: 30000 });
  assert.ok(await p.isVisible('#slide-notice'));
  assert.match(await p.textContent('#slide-notice'), /arms must be an integer in \[2, 50\]/);
  await unharmed(p, seen, 'refused values');
  await p.close();
});

test('kept curves whose settings nest deep are refused by name, and the page starts', async () => {
  const nested = (depth) => `{"x":${'['.repeat(depth)}${']'.repeat(depth)}}`;
  const { p, seen } = await newPage();
  for (const key of ['kc', 'ckc']) {
    for (const depth of [5, 3000, 9000]) {
      const link = `#${key}=${encodeURIComponent(`[{"l":"a","s":${nested(depth)},"n":1,"r":1}]`)}`;
      await p.goto('about:blank');
      await p.goto(`${base}/index.html${link}`);
      await started(p);
      assert.match(await p.textContent('#link-notice'), new RegExp(`\\b${key} must be`), `${key} at depth ${depth}`);
      await unharmed(p, seen, `${key} at depth ${depth}`);
    }
  }
  await p.close();
});

/** The kept curves shown, grid's and control's, as [label, iterations]. */
const keptCurves = (p) => p.evaluate(() => {
  const { grid, control } = window.eppo.panels;
  return [...grid.kept().map((k) => [k.label, k.mean.length]), ...control.kept().map((k) => [k.label, k.series.length])];
});
/** Waits until nothing computes, `n` curves are kept (if given), and the link says so. */
async function settled(p, n = null) {
  await p.evaluate(async () => { window.__toUrl = (await import('./www/url.js')).toUrl; });
  await p.waitForFunction((want) => {
    const { grid, regret, control } = window.eppo.panels;
    return !grid.busy() && !regret.running() && !control.busy() && (want === null || grid.kept().length + control.kept().length === want)
      && (location.hash || '#') === window.__toUrl(window.eppo.state);
  }, n, { timeout: 180000 });
}

test('every paper preset\'s link is at most 2 000 characters and reopens with the same kept curves', async () => {
  const { p: menu } = await newPage();
  await menu.goto(`${base}/index.html`);
  await started(menu);
  const presets = await menu.$$eval('[data-preset]', (bs) => bs.map((b) => b.dataset.preset));
  await menu.close();
  assert.ok(presets.includes('fig4-chain'), presets.join());
  for (const name of presets) {
    const { p, seen } = await newPage();
    await p.goto(`${base}/index.html`);
    await started(p);
    await p.click('#presets-menu summary');
    await p.click(`[data-preset="${name}"]`);
    await settled(p);
    const href = await p.evaluate(() => location.href);
    const kept = await keptCurves(p);
    assert.ok(href.length <= 2000, `${name}: ${href.length} characters`);
    // The Fig. 4 presets keep the paper's α set, which the link names.
    if (name.startsWith('fig4')) {
      assert.equal(kept.length, 6, name);
      assert.match(href, /[#&]grid\.kept=paper(&|$)/, name);
    }
    const { p: again, seen: seenAgain } = await newPage();
    await again.goto(href);
    await started(again);
    await settled(again, kept.length);
    assert.deepEqual(await keptCurves(again), kept, name);
    // … recomputed from the same settings and seeds.
    const specs = () => window.eppo.state.grid.kept + window.eppo.state.control.kept;
    assert.equal(await again.evaluate(specs), await p.evaluate(specs), name);
    assert.equal(await again.evaluate(() => location.href), href, `${name}: the reopened page writes the same link`);
    assert.ok(await again.$eval('#link-notice', (el) => el.hidden), name);
    await unharmed(p, seen, name);
    await unharmed(again, seenAgain, `${name} reopened`);
    await p.close();
    await again.close();
  }
});

test('a link with kept curves in version 2\'s full JSON opens them, and its next link is shorter and means the same', async () => {
  const spec = (alpha) => ({ env: { name: 'chain', map: null, rewards: [] }, alpha, mode: 'exact', samples: 1000, seed: 3, eta0: 15, decay: 0.9 });
  const json = JSON.stringify([{ l: 'α = 1', s: spec(1), n: 6, r: 1 }, { l: 'α = 2', s: spec(2), n: 6, r: 1 }]);
  const { p, seen } = await newPage();
  for (const link of [`#v=2&grid.env=chain&grid.kept=${encodeURIComponent(json)}`, `#env=chain&kc=${encodeURIComponent(json)}`]) {
    await p.goto('about:blank');
    await p.goto(`${base}/index.html${link}`);
    await started(p);
    await settled(p, 2);
    assert.deepEqual(await keptCurves(p), [['α = 1', 6], ['α = 2', 6]], link);
    assert.ok(await p.$eval('#link-notice', (el) => el.hidden), link);
    const next = await p.evaluate(async () => {
      const { fromUrl } = await import('./www/url.js');
      return { hash: location.hash, kept: fromUrl(location.hash).state.grid.kept };
    });
    assert.ok(next.hash.length < link.length, next.hash);
    assert.equal(next.kept, json, next.hash);
    await unharmed(p, seen, link);
  }
  await p.close();
});

test('a kept-curves name the link does not know is refused by name in the notice, and no curves are kept', async () => {
  const { p, seen } = await newPage();
  for (const [link, name] of [['#v=2&grid.kept=papers', 'grid.kept'], ['#kc=Paper', 'kc'], ['#v=2&control.kept=paper', 'control.kept']]) {
    await p.goto('about:blank');
    await p.goto(`${base}/index.html${link}`);
    await started(p);
    const notice = await p.textContent('#link-notice');
    const named = name === 'control.kept' ? '' : 'paper or ';
    assert.ok(notice.includes(`${name} must be ${named}a list of at most 16 kept curves`), notice);
    assert.deepEqual(await keptCurves(p), [], link);
    assert.equal(await p.evaluate(() => window.eppo.state.grid.kept + window.eppo.state.control.kept), '', link);
    await unharmed(p, seen, link);
  }
  await p.close();
});

test('seeded link fuzzer: payloads in every key on every slide path run no script and never break the page', async () => {
  const { keys, choices } = await schema();
  const random = rng(20261221);
  const pick = (list) => list[Math.floor(random() * list.length)];
  const links = [];
  // Every key carries a script payload (one link per slide path, read as
  // version 1, which takes both versions' keys), and every choice key each
  // prototype name.
  for (const slide of SLIDES) {
    links.push(hashOf([...(slide ? [['slide', slide]] : []), ...keys.filter((k) => k !== 'slide' && k !== 'v').map((k) => [k, PAYLOADS[0]])]));
  }
  for (const name of ['__proto__', 'constructor', 'toString']) links.push(hashOf(choices.map((k) => [k, name])));
  // Then seeded mixes: a slide path, up to four keys with payloads or edge values.
  for (let i = 0; i < 24; i++) {
    const pairs = [['slide', pick(SLIDES)]];
    for (let j = 0, n = 1 + Math.floor(random() * 4); j < n; j++) pairs.push([pick(keys), pick(PAYLOADS)]);
    links.push(hashOf(pairs));
  }
  const { p, seen } = await newPage();
  // Every other link is a fresh open; the rest arrive as hash changes on the open page.
  for (const [i, link] of links.entries()) {
    if (i % 2 === 0) {
      await p.goto('about:blank');
      await p.goto(`${base}/index.html${link}`);
      await started(p);
    } else {
      await p.evaluate((h) => { location.hash = h; }, link);
    }
    // Every section scrolls into view, so each draws its charts and explanation.
    await p.evaluate(async () => {
      for (const sec of document.querySelectorAll('main > section')) {
        sec.scrollIntoView();
        await new Promise((r) => setTimeout(r, 60));
      }
    });
    await unharmed(p, seen, link.slice(0, 300));
  }
  await p.close();
});

/** The page's JS heap in bytes, with the ArrayBuffers it holds (where curves live). */
async function heap(p) {
  const cdp = await p.context().newCDPSession(p);
  const { usedSize, backingStorageSize = 0 } = await cdp.send('Runtime.getHeapUsage');
  await cdp.detach();
  return usedSize + backingStorageSize;
}

test('links that ask for unbounded work keep the page responsive and its heap under 1.5 GB', async () => {
  const LINKS = [
    '#iters=1e9&gi=1e9',
    '#arms=1000',
    '#q=1e308,-1e308',
    '#alpha2=1e300&slide=compare',
    '#rdone=1&runs=100&horizon=1000000&every=200&ralphas=-10,-5,-2,-1,0,0.5,1,1.5,2,3,5,10&ucb=0',
    `#kc=${encodeURIComponent(JSON.stringify(Array.from({ length: 16 }, (_, i) => ({ l: `c${i}`, s: { env: { name: 'chain' }, alpha: 1, mode: 'exact', seed: i }, n: 10000, r: 1 }))))}`,
  ];
  for (const link of LINKS) {
    const { p, seen } = await newPage();
    await p.goto(`${base}/index.html${link}`);
    await started(p);
    let peak = 0;
    for (let i = 0; i < 8; i++) {
      await p.evaluate(() => new Promise((r) => setTimeout(r, 500)));
      peak = Math.max(peak, await heap(p));
    }
    assert.ok(peak < 1.5 * 2 ** 30, `${link}: heap ${(peak / 2 ** 20).toFixed(0)} MB`);
    await unharmed(p, seen, link.slice(0, 200));
    await p.close();
  }
});

test('Trusted Types are enforced: a string assigned to innerHTML throws', async () => {
  const { p } = await newPage();
  await p.goto(`${base}/index.html`);
  await started(p);
  const refused = await p.evaluate(() => {
    try { document.createElement('div').innerHTML = '<b>x</b>'; return false; } catch (e) { return e instanceof TypeError; }
  });
  assert.ok(refused);
  await p.close();
});

test('both builds carry a strict Content-Security-Policy', async () => {
  const dist = distHtml();
  const page = fs.readFileSync(path.join(ROOT, 'index.html'), 'utf8');
  assert.doesNotMatch(page, /<script(?![^>]*\bsrc=)[^>]*>/, 'index.html has no inline script');
  for (const [name, html] of [['index.html', page], ['dist/eppo.html', fs.readFileSync(dist, 'utf8')]]) {
    const csp = html.match(/<meta http-equiv="Content-Security-Policy" content="([^"]*)">/)?.[1];
    assert.ok(csp, `${name}: no CSP meta tag`);
    const rules = Object.fromEntries(csp.split(';').map((d) => d.trim().split(/\s+/)).map(([k, ...v]) => [k, v]));
    assert.ok(!rules['script-src'].includes("'unsafe-inline'") && !rules['script-src'].includes("'unsafe-eval'"), `${name}: ${csp}`);
    assert.ok(rules['script-src'].includes("'wasm-unsafe-eval'"), name);
    assert.deepEqual(rules['object-src'], ["'none'"], name);
    assert.deepEqual(rules['base-uri'], ["'none'"], name);
    assert.deepEqual(rules['require-trusted-types-for'], ["'script'"], name);
  }
});

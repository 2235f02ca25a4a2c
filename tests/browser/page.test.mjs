// The explorer in headless Chromium (Debian's, driven by playwright-core),
// served from a static server on loopback. Screenshots go to test-output/.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const SHOTS = path.join(ROOT, 'test-output', 'screenshots');
const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.wasm': 'application/wasm', '.json': 'application/json' };

let server, base, browser, page;
const problems = [];
const figures = [];

function serve() {
  return new Promise((ok) => {
    server = http.createServer((req, res) => {
      const url = new URL(req.url, 'http://x');
      const file = path.join(ROOT, decodeURIComponent(url.pathname === '/' ? '/index.html' : url.pathname));
      if (!file.startsWith(ROOT) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) {
        res.writeHead(404).end();
        return;
      }
      res.writeHead(200, { 'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream' });
      fs.createReadStream(file).pipe(res);
    });
    server.listen(0, '127.0.0.1', () => ok(`http://127.0.0.1:${server.address().port}`));
  });
}

async function open(url) {
  const p = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  p.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') problems.push(`${m.type()}: ${m.text()}`); });
  p.on('pageerror', (e) => problems.push(`pageerror: ${e.message}`));
  await p.goto(url);
  await p.waitForFunction(() => document.getElementById('status').textContent.startsWith('Ready'), null, { timeout: 20000 });
  return p;
}

/** Sets an input's value and fires its change event. */
async function set(p, id, value) {
  await p.$eval(`#${id}`, (el, v) => {
    if (el.type === 'checkbox') el.checked = v; else el.value = v;
    el.dispatchEvent(new Event('change', { bubbles: true }));
  }, value);
  await frames(p);
}

const frames = (p) => p.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
const later = async (p) => JSON.parse(await p.$eval('#fig-bandit-later', (el) => el.dataset.policy));
const median = (v) => { const s = [...v].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };

before(async () => {
  fs.mkdirSync(SHOTS, { recursive: true });
  base = await serve();
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'],
  });
  page = await open(`${base}/index.html`);
});

after(async () => {
  await browser?.close();
  server?.close();
  console.log('\nbrowser figures:\n' + figures.map((f) => `  ${f}`).join('\n'));
});

test('extreme alpha shows epsilon-greedy and epsilon-elimination', async () => {
  await set(page, 'alpha-number', '-50');
  assert.equal(await page.textContent('#regime'), 'ε-greedy-like');
  let p = await later(page);
  const max = Math.max(...p);
  const rest = p.filter((x) => x !== max);
  assert.ok(rest.every((x) => x < max / 5), `one arm dominates: ${p}`);
  assert.ok(Math.max(...rest) - Math.min(...rest) < 0.1 * max, `the rest nearly equal: ${p}`);

  await set(page, 'alpha-number', '50');
  assert.equal(await page.textContent('#regime'), 'ε-elimination-like');
  p = await later(page);
  assert.ok(p.some((x) => x === 0), `arms at exactly 0: ${p}`);
  const surv = p.filter((x) => x > 0).sort((a, b) => a - b).slice(1);
  assert.ok(Math.max(...surv) - Math.min(...surv) < 0.25 * Math.max(...surv), `equal survivors: ${p}`);
});

test('sliders work from the keyboard', async () => {
  await set(page, 'alpha-number', '1');
  await page.focus('#alpha-range');
  await page.keyboard.press('ArrowRight');
  await frames(page);
  assert.equal(await page.$eval('#alpha-number', (el) => Number(el.value)), 1.01);
  await page.focus('#eta-range');
  await page.keyboard.press('ArrowLeft');
  await frames(page);
  assert.ok(Math.abs((await page.$eval('#eta-number', (el) => Number(el.value))) - 1.95) < 0.01);
});

test('bandit redraw after a slider move is fast', async () => {
  const ms = await page.evaluate(async () => {
    const { state, panels } = window.eppo;
    const times = [];
    for (let i = 0; i < 60; i++) {
      state.alpha = -3 + i * 0.1;
      const t0 = performance.now();
      panels[0].render();
      times.push(performance.now() - t0);
    }
    return times;
  });
  const m = median(ms);
  figures.push(`bandit view redraw (10 arms, 6 charts, iterations to 20): median ${m.toFixed(2)} ms over ${ms.length}`);
  assert.ok(m < 5, `redraw ${m} ms`);
});

test('cliffwalking exact mode reaches the optimum in 40 iterations', async () => {
  await set(page, 'alpha-number', '0.5');
  await set(page, 'env', 'cliffwalking');
  await set(page, 'mode', 'exact');
  await page.click('#reset');
  await page.evaluate(() => { window.eppo.panels[2].stepTimes.length = 0; });
  for (let i = 0; i < 40; i++) await page.keyboard.press('ArrowRight');
  await page.waitForFunction(() => document.getElementById('grid-iteration').textContent === '40');
  const j = Number(await page.$eval('#grid-reward', (el) => el.dataset.value));
  const opt = Number(await page.$eval('#grid-optimum', (el) => el.dataset.value));
  assert.ok(Math.abs(j - opt) <= 0.01 * Math.abs(opt), `J ${j} vs optimum ${opt}`);
  const shown = Number((await page.textContent('#grid-reward')).replace('−', '-'));
  assert.ok(Math.abs(shown - opt) <= 0.01 * Math.abs(opt));
  const steps = await page.evaluate(() => window.eppo.panels[2].stepTimes);
  figures.push(`exact iteration on cliffwalking: median ${median(steps).toFixed(2)} ms, max ${Math.max(...steps).toFixed(2)} ms over ${steps.length}`);
  assert.ok(median(steps) < 5, `exact step ${median(steps)} ms`);
  await page.locator('#grid').screenshot({ path: path.join(SHOTS, 'grid-cliffwalking.png') });
  // Play in sampled mode on frozenlake for the picture and a space-bar check.
  await set(page, 'env', 'frozenlake');
  await set(page, 'mode', 'sampled');
  await page.$eval('#speed', (el) => { el.value = '60'; el.dispatchEvent(new Event('input')); });
  await page.evaluate(() => document.activeElement?.blur());
  await page.keyboard.press(' ');
  await page.waitForFunction(() => Number(document.getElementById('grid-iteration').textContent) >= 50, null, { timeout: 20000 });
  await page.locator('#grid').screenshot({ path: path.join(SHOTS, 'grid-frozenlake-sampled.png') });
  await set(page, 'env', 'chain');
  for (let i = 0; i < 30; i++) await page.keyboard.press('ArrowRight');
  await page.locator('#grid').screenshot({ path: path.join(SHOTS, 'grid-chain.png') });
});

test('the URL restores the state', async () => {
  await set(page, 'alpha-number', '0.37');
  await set(page, 'eta-number', '0.8');
  await set(page, 'arms', '7');
  await set(page, 'later', '30');
  await set(page, 'env', 'frozenlake');
  await set(page, 'regret-alphas', '0,1');
  for (let i = 0; i < 7; i++) await page.click('#step');
  await page.waitForTimeout(400);
  const url = page.url();
  assert.ok(url.includes('#'), url);
  const before = { policy: await later(page), regime: await page.textContent('#regime'), reward: await page.textContent('#grid-reward') };
  const p2 = await open(url);
  for (const [id, v] of [['alpha-number', '0.37'], ['eta-number', '0.8'], ['arms', '7'], ['later', '30'], ['env', 'frozenlake'], ['regret-alphas', '0,1']]) {
    assert.equal(await p2.$eval(`#${id}`, (el) => el.value), v, id);
  }
  assert.deepEqual(await later(p2), before.policy);
  // The grid run is replayed to the same iteration with the same result.
  await p2.waitForFunction(() => document.getElementById('grid-iteration').textContent === '7');
  assert.equal(await p2.textContent('#grid-reward'), before.reward);
  assert.equal(await p2.textContent('#regime'), before.regime);
  await p2.close();
});

test('a regret run finishes in the worker, and a run can be cancelled', async () => {
  await set(page, 'regret-alphas', '0.5');
  await set(page, 'regret-ucb', false);
  await page.click('#regret-run');
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 30000 });
  const [one] = await page.evaluate(() => window.eppo.panels[1].timings);
  figures.push(`regret run, alpha 0.5, paper defaults (20 arms, 400 runs, horizon 1000) in the worker: ${one.ms.toFixed(0)} ms`);
  assert.ok(one.ms < 1000, `${one.ms} ms`);

  await set(page, 'regret-alphas', '-10,-3,-1,0,0.5,1,2,3,10');
  await set(page, 'regret-ucb', true);
  await page.click('#regret-run');
  await page.waitForFunction(() => document.getElementById('regret-progress').value > 0.05, null, { timeout: 30000 });
  // The main thread answers while the worker runs.
  const t0 = Date.now();
  await page.evaluate(() => 1);
  const lag = Date.now() - t0;
  figures.push(`main-thread round trip during a regret run: ${lag} ms`);
  assert.ok(lag < 200);
  await page.click('#regret-cancel');
  assert.match(await page.textContent('#status'), /cancelled/);
  assert.equal(await page.$eval('#regret-run', (el) => el.disabled), false);
  await page.click('#regret-run');
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 60000 });
  await page.locator('#regret').screenshot({ path: path.join(SHOTS, 'regret.png') });
});

test('extreme and bad values give a picture or a clear message', async () => {
  for (const [a, e] of [['-100', '0.001'], ['100', '0.001'], ['100', '1000'], ['0', '1000'], ['1', '0.001']]) {
    await set(page, 'alpha-number', a);
    await set(page, 'eta-number', e);
    assert.doesNotMatch(await page.textContent('#status'), /Error/, `alpha ${a} eta ${e}`);
    const p = await later(page);
    assert.ok(p.every(Number.isFinite) && Math.abs(p.reduce((s, x) => s + x, 0) - 1) < 1e-9);
  }
  await set(page, 'q-text', '1e6, -1e6, 0, 5');
  assert.doesNotMatch(await page.textContent('#status'), /Error/);
  await set(page, 'q-text', 'a, b');
  assert.match(await page.textContent('#status'), /Q must be/);
  await set(page, 'alpha-number', '500');
  assert.match(await page.textContent('#status'), /α must be/);
  await set(page, 'eta0', '-5');
  await set(page, 'mode', 'exact');
  await set(page, 'temp', 'schedule');
  assert.match(await page.textContent('#status'), /eta0/);
  await set(page, 'eta0', '15');
  // A map edit that the MDP constructor rejects (no start) is refused.
  await set(page, 'env', 'frozenlake');
  await set(page, 'edit-tool', 'H');
  await page.locator('#fig-grid-world rect[data-cell="0"]').dispatchEvent('click');
  assert.match(await page.textContent('#status'), /start cells/);
  await set(page, 'edit-tool', 'G');
  await page.locator('#fig-grid-world rect[data-cell="6"]').dispatchEvent('click');
  assert.match(await page.textContent('#status'), /is now goal/);
  await set(page, 'edit-tool', '');
});

test('every view renders, in normal and projector mode; no console errors or warnings', async () => {
  await set(page, 'q-text', '0.3, -1.2, 1.5, 0.1, -0.4, 0.9, -2, 0.5, 1.1, -0.7');
  await set(page, 'alpha-number', '-10');
  await set(page, 'eta-number', '2');
  await page.locator('#bandit').screenshot({ path: path.join(SHOTS, 'bandit.png') });
  await page.locator('#divergence').screenshot({ path: path.join(SHOTS, 'divergence.png') });
  await page.screenshot({ path: path.join(SHOTS, 'page.png'), fullPage: true });
  await page.click('#projector');
  await frames(page);
  await page.setViewportSize({ width: 1920, height: 1080 });
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: path.join(SHOTS, 'projector-1920x1080.png') });
  await page.locator('#grid').screenshot({ path: path.join(SHOTS, 'projector-grid.png') });
  await page.click('#projector');
  for (const id of ['fig-bandit-later', 'fig-regret', 'fig-regret-alpha', 'fig-grid-world', 'fig-grid-curve', 'fig-generator', 'fig-parabola']) {
    assert.ok(await page.$(`#${id} svg`), id);
  }
  assert.deepEqual(problems, []);
});

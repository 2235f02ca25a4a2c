// The explorer in headless Chromium (Debian's, driven by playwright-core),
// served from a static server on loopback. Screenshots go to test-output/.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { ROOT, collectProblems, distHtml, launch, serve } from './static-server.mjs';
import jsQR from 'jsqr';
import { PNG } from 'pngjs';

const SHOTS = path.join(ROOT, 'test-output', 'screenshots');

let server, base, browser, page;
const problems = [];
const figures = [];

async function open(url, viewport = { width: 1400, height: 1000 }) {
  const p = await browser.newPage({ viewport });
  collectProblems(p, problems);
  await p.goto(url);
  await p.waitForFunction(() => window.eppo, null, { timeout: 20000 });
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
  ({ server, base } = await serve());
  browser = await launch();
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
  assert.equal(await page.$eval('#alpha-number', (el) => Number(el.value)), 1.1);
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
      panels.bandit.render();
      times.push(performance.now() - t0);
    }
    return times;
  });
  const m = median(ms);
  // Wall-clock bounds flake on shared machines: the figure is printed against
  // its 5 ms target, and the test fails only on a redraw slow enough to drop frames.
  figures.push(`bandit view redraw (10 arms, 6 charts, iterations to 20): median ${m.toFixed(2)} ms over ${ms.length} (target 5 ms: ${m < 5 ? 'met' : 'NOT met'}; load per core ${(os.loadavg()[0] / os.cpus().length).toFixed(1)})`);
  assert.ok(m < 50, `redraw ${m} ms`);
});

test('cliffwalking exact mode reaches the optimum in 40 iterations', async () => {
  await set(page, 'alpha-number', '0.5');
  await set(page, 'env', 'cliffwalking');
  await set(page, 'mode', 'exact');
  await page.click('#reset');
  await page.evaluate(() => document.activeElement?.blur());
  for (let i = 0; i < 40; i++) await page.keyboard.press('ArrowRight');
  await page.waitForFunction(() => document.getElementById('grid-iteration').textContent === '40', null, { timeout: 60000 });
  const j = Number(await page.$eval('#grid-reward', (el) => el.dataset.value));
  const opt = Number(await page.$eval('#grid-optimum', (el) => el.dataset.value));
  assert.ok(Math.abs(j - opt) <= 0.01 * Math.abs(opt), `J ${j} vs optimum ${opt}`);
  const shown = Number((await page.textContent('#grid-reward')).replace('−', '-'));
  assert.ok(Math.abs(shown - opt) <= 0.01 * Math.abs(opt));
  const steps = await page.evaluate(() => window.eppo.panels.grid.stepTimes);
  figures.push(`exact iteration on cliffwalking (in the worker): median ${median(steps).toFixed(2)} ms, max ${Math.max(...steps).toFixed(2)} ms over ${steps.length}`);
  assert.ok(median(steps) < 5, `exact step ${median(steps)} ms`);
  await page.locator('#grid').screenshot({ path: path.join(SHOTS, 'grid-cliffwalking.png') });
  // Play in sampled mode on frozenlake for the picture and a space-bar check.
  await set(page, 'env', 'frozenlake');
  await set(page, 'mode', 'sampled');
  await page.$eval('#speed', (el) => { el.value = '60'; el.dispatchEvent(new Event('input')); });
  await page.evaluate(() => document.activeElement?.blur());
  await page.keyboard.press(' ');
  await page.waitForFunction(() => Number(document.getElementById('grid-iteration').textContent) >= 50, null, { timeout: 60000 });
  await page.locator('#grid').screenshot({ path: path.join(SHOTS, 'grid-frozenlake-sampled.png') });
  await set(page, 'env', 'chain');
  for (let i = 0; i < 30; i++) await page.keyboard.press('ArrowRight');
  await page.waitForFunction(() => document.getElementById('grid-iteration').textContent === '30', null, { timeout: 30000 });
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
  await page.waitForFunction(() => document.getElementById('grid-iteration').textContent === '7', null, { timeout: 30000 });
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
  await p2.waitForFunction(() => document.getElementById('grid-iteration').textContent === '7', null, { timeout: 30000 });
  assert.equal(await p2.textContent('#grid-reward'), before.reward);
  assert.equal(await p2.textContent('#regime'), before.regime);
  await p2.close();
});

test('a regret run finishes in the worker, and a run can be cancelled', async () => {
  await set(page, 'regret-alphas', '0.5');
  await set(page, 'regret-ucb', false);
  await page.click('#regret-run');
  await page.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 30000 });
  const [one] = await page.evaluate(() => window.eppo.panels.regret.timings);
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

test('the page\'s regret sweep runs on the worker pool, with the bits of one call', async () => {
  const p = await open(`${base}/index.html`);
  for (const [id, v] of [['regret-alphas', '-10,0.5,10'], ['regret-ucb', true], ['regret-runs', '30'], ['regret-horizon', '200'], ['regret-at', '200']]) await set(p, id, v);
  await p.click('#regret-run');
  await p.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 60000 });
  const r = await p.evaluate(() => {
    const { api, state, panels } = window.eppo;
    const r = state.regret;
    const config = { arms: r.arms, horizon: r.horizon, runs: r.runs, update_every: r.updateEvery, eta0: r.eta0, decay: r.decay, noise: r.noise, seed: r.seed };
    const same = panels.regret.curves().map((c) => {
      const one = api.regret({ ...config, alpha: c.alpha }, null);
      return one.mean.every((v, i) => Object.is(v, c.mean[i])) && one.ci95.every((v, i) => Object.is(v, c.ci95[i]));
    });
    return { same, alphas: panels.regret.curves().map((c) => c.alpha), status: document.getElementById('status').textContent, cores: navigator.hardwareConcurrency };
  });
  assert.deepEqual(r.alphas, [-10, 0.5, 10, null]);
  assert.deepEqual(r.same, [true, true, true, true], 'pool curves differ from one call');
  assert.match(r.status, new RegExp(`on ${Math.min(8, r.cores)} worker`));
  // The CSV, built on export, has every step of every curve.
  await p.click('#fig-regret details.export summary');
  const [download] = await Promise.all([p.waitForEvent('download'), p.click('#fig-regret button[data-x=csv]')]);
  const csv = fs.readFileSync(await download.path(), 'utf8').trim().split('\n').map((line) => line.split(','));
  const last = await p.evaluate(() => window.eppo.panels.regret.curves().flatMap((c) => [c.mean[199], c.ci95[199]]));
  assert.equal(csv.length, 1 + 200);
  assert.equal(csv[0].length, 1 + 2 * 4);
  assert.deepEqual(csv[200].map(Number), [200, ...last]);
  // Cancel stops every worker of the pool.
  await set(p, 'regret-runs', '400');
  await set(p, 'regret-horizon', '4000'); // long enough that the run cannot end before the click
  await p.click('#regret-run');
  await p.waitForFunction(() => document.getElementById('regret-progress').value > 0.02, null, { timeout: 30000 });
  await p.click('#regret-cancel');
  assert.equal(await p.evaluate(() => window.eppo.panels.regret.running()), false);
  assert.match(await p.textContent('#status'), /cancelled/);
  await p.close();
});

test('the regret view runs the field\'s baselines beside the α learners, each with the bits of one call, and opens Sutton and Barto\'s testbed', async () => {
  const p = await open(`${base}/index.html`);
  // One checkbox per baseline, each with its one-line explanation.
  const listed = await p.$$eval('#regret-learners input[data-learner]', (els) => els.map((el) => [el.dataset.learner, el.closest('label').textContent]));
  assert.deepEqual(listed.map((l) => l[0]), ['thompson', 'epsilon-greedy', 'exp3', 'tsallis-inf', 'kl-ucb', 'softmax']);
  assert.ok(listed.every(([, text]) => text.length > 40), JSON.stringify(listed));
  for (const [id, v] of [['regret-alphas', '0.5'], ['regret-ucb', true], ['regret-runs', '30'], ['regret-horizon', '200'], ['regret-epsilons', '0,0.1'], ['regret-at', '200']]) await set(p, id, v);
  for (const name of ['thompson', 'epsilon-greedy', 'tsallis-inf']) await p.check(`input[data-learner=${name}]`);
  await p.click('#regret-run');
  await p.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 60000 });
  const r = await p.evaluate(() => {
    const { api, state, panels } = window.eppo;
    const s = state.regret;
    const config = { arms: s.arms, horizon: s.horizon, runs: s.runs, update_every: s.updateEvery, eta0: s.eta0, decay: s.decay, noise: s.noise, seed: s.seed };
    const one = {
      Thompson: { learner: 'thompson' }, 'ε-greedy ε = 0.1': { learner: 'epsilon-greedy', epsilon: 0.1 }, 'Tsallis-INF': { learner: 'tsallis-inf' },
    };
    const same = panels.regret.curves().filter((c) => one[c.label]).map((c) => {
      const d = api.regret({ ...config, ...one[c.label] }, null);
      return ['mean', 'ci95', 'average_reward', 'optimal_action'].every((k) => d[k].every((v, i) => Object.is(v, c[k][i])));
    });
    return { same, labels: panels.regret.curves().map((c) => c.label), link: location.hash };
  });
  assert.deepEqual(r.labels, ['α = 0.5', 'UCB1', 'Thompson', 'ε-greedy ε = 0', 'ε-greedy ε = 0.1', 'Tsallis-INF']);
  assert.deepEqual(r.same, [true, true, true], 'pool curves differ from one call');
  // The link is written after the settings change, not at once: wait for it.
  await p.waitForFunction(() => location.hash.includes('regret.learners='), null, { timeout: 10000 });
  r.link = await p.evaluate(() => location.hash);
  assert.match(r.link, /regret\.learners=thompson%2Cepsilon-greedy%2Ctsallis-inf/);
  assert.match(r.link, /regret\.epsilons=0%2C0\.1/);
  // The measure shown: % optimal action, in the chart and in its CSV.
  await set(p, 'regret-measure', 'optimal');
  assert.match(await p.textContent('#fig-regret'), /% optimal action/);
  const csv = await exportCsv(p, 'fig-regret');
  assert.equal(csv[0].length, 1 + 6);
  assert.match(csv[0][3], /% optimal action Thompson/);
  assert.ok(csv.slice(1).every((row) => row.slice(1).every((v) => Number(v) >= 0 && Number(v) <= 100)));
  // The link reopens the same choices.
  const p2 = await open(`${base}/index.html${r.link}`);
  assert.deepEqual(await p2.$$eval('#regret-learners input[data-learner]:checked', (els) => els.map((el) => el.dataset.learner)), ['thompson', 'epsilon-greedy', 'tsallis-inf']);
  await p2.close();

  // Sutton and Barto's testbed: 10 arms, noise 1, 2000 runs; ε-greedy 0.1 ends near the book's 1.4 and 80%.
  await p.click('#presets-menu summary');
  await p.click('[data-preset="sutton-barto"]');
  await p.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 120000 });
  const sb = await p.evaluate(() => {
    const { state, panels } = window.eppo;
    const last100 = (v) => v.slice(-100).reduce((a, b) => a + b, 0) / 100;
    const e01 = panels.regret.curves().find((c) => c.label === 'ε-greedy ε = 0.1');
    const s = state.regret;
    return { sizes: [s.protocol, s.arms, s.noise, s.runs, s.measure], labels: panels.regret.curves().map((c) => c.label), reward: last100(e01.average_reward), optimal: last100(e01.optimal_action) };
  });
  assert.deepEqual(sb.sizes, ['sutton-barto', 10, 1, 2000, 'optimal']);
  assert.deepEqual(sb.labels, ['UCB c = 2', 'ε-greedy ε = 0', 'ε-greedy ε = 0.01', 'ε-greedy ε = 0.1']);
  assert.ok(Math.abs(sb.reward - 1.4) < 0.1 && Math.abs(sb.optimal - 0.8) < 0.05, JSON.stringify(sb));
  figures.push(`Sutton and Barto's testbed, epsilon-greedy 0.1, last 100 steps: average reward ${sb.reward.toFixed(3)}, optimal action ${(100 * sb.optimal).toFixed(1)}%`);
  await p.locator('#regret').screenshot({ path: path.join(SHOTS, 'regret-sutton-barto.png') });
  await p.close();
});

test('the header stays on screen when the page scrolls, Fig. 1\'s CSV names its columns, and the focus ring stands out', async () => {
  const p = await open(`${base}/index.html`);
  await p.evaluate(() => window.scrollTo(0, 2000));
  await frames(p);
  const r = await p.evaluate(() => {
    const box = document.getElementById('alpha-range').getBoundingClientRect();
    return { y: window.scrollY, top: box.top, bottom: box.bottom, height: innerHeight };
  });
  assert.ok(r.y >= 1900, `the page scrolled to ${r.y}`);
  assert.ok(r.top >= 0 && r.bottom <= r.height, JSON.stringify(r));
  const csv = await exportCsv(p, 'fig-bandit-rows');
  assert.deepEqual(csv[0], ['"alpha"', '"iteration"', ...Array.from({ length: 10 }, (_, i) => `"arm ${i}"`), '"regime"']);
  // The focus ring's contrast against the white page (WCAG 1.4.11: ≥ 3:1).
  await p.focus('#play');
  await p.keyboard.press('Shift+Tab');
  await p.keyboard.press('Tab');
  const ratio = await p.evaluate(() => {
    const c = getComputedStyle(document.activeElement).outlineColor.match(/\d+(\.\d+)?/g).slice(0, 3).map(Number);
    const lum = c.map((v) => v / 255).map((v) => (v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4));
    const l = 0.2126 * lum[0] + 0.7152 * lum[1] + 0.0722 * lum[2];
    return 1.05 / (l + 0.05);
  });
  assert.ok(ratio >= 3, `focus ring contrast ${ratio.toFixed(2)}:1`);
  await p.close();
});

test('? opens the list of keys, on the page and in presenter mode, and Esc closes it before it leaves the slides', async () => {
  const p = await open(`${base}/index.html`);
  const helpOpen = () => p.$eval('#keys', (d) => d.open);
  await p.keyboard.press('?');
  assert.equal(await helpOpen(), true);
  const text = await p.textContent('#keys');
  for (const key of ['Space', 'PageDown', 'Esc', '[']) assert.ok(text.includes(key), key);
  // Keys other than Esc do nothing while it is open.
  const alpha = await p.evaluate(() => window.eppo.state.alpha);
  await p.keyboard.press(']');
  assert.equal(await p.evaluate(() => window.eppo.state.alpha), alpha);
  await p.keyboard.press('Escape');
  assert.equal(await helpOpen(), false);
  await p.screenshot({ path: path.join(SHOTS, 'page-before-help.png') });
  await p.click('#present');
  await p.waitForFunction(() => window.eppo.state.slide === 'fig1', null, { timeout: 30000 });
  await p.keyboard.press('?');
  assert.equal(await helpOpen(), true);
  await p.screenshot({ path: path.join(SHOTS, 'help-in-presenter.png') });
  await p.keyboard.press('Escape');
  assert.equal(await helpOpen(), false);
  assert.equal(await p.evaluate(() => window.eppo.state.slide), 'fig1', 'Esc closed the list, not the slides');
  await p.keyboard.press('Escape');
  assert.equal(await p.evaluate(() => window.eppo.state.slide), '');
  await p.close();
});

test('each slide shows its own settings forwards, backwards and by its link, and Esc gives the page its own state back', async () => {
  const p = await open(`${base}/index.html`);
  await set(p, 'alpha-number', '0.37');
  await set(p, 'env', 'frozenlake');
  const page0 = await p.evaluate(() => ({ alpha: window.eppo.state.alpha, env: window.eppo.state.grid.env }));
  assert.deepEqual(page0, { alpha: 0.37, env: 'frozenlake' });
  const seen = async (id) => {
    await p.waitForFunction((s) => window.eppo.state.slide === s && document.getElementById('slide-title').textContent, id, { timeout: 30000 });
    return p.evaluate(() => ({
      title: document.getElementById('slide-title').textContent, alpha: window.eppo.state.alpha,
      env: window.eppo.state.grid.env, second: window.eppo.state.compare.alpha, link: location.hash,
    }));
  };
  const step = async (d, id) => { await p.keyboard.press(d > 0 ? 'PageDown' : 'PageUp'); return seen(id); };
  await p.evaluate(() => window.eppo.panels.presenter.open('weight'));
  const forwards = { weight: await seen('weight') };
  for (const id of ['bandit', 'grid', 'compare', 'control']) forwards[id] = await step(1, id);
  // The pendulum preset sets α = 1; back again, every slide reads as it did.
  for (const id of ['compare', 'grid', 'bandit', 'weight']) {
    const back = await step(-1, id);
    const { link: _l, ...a } = back, { link: _f, ...b } = forwards[id];
    assert.deepEqual(a, b, `${id} backwards`);
  }
  // None of them is the page's α or environment.
  assert.notEqual(forwards.compare.alpha, 0.37);
  assert.notEqual(forwards.grid.env, 'frozenlake');
  // A slide's link shows what the deck shows.
  const q = await open(`${base}/index.html${forwards.compare.link}`);
  await q.waitForFunction(() => window.eppo.state.slide === 'compare' && document.getElementById('slide-title').textContent, null, { timeout: 30000 });
  assert.equal(await q.textContent('#slide-title'), forwards.compare.title);
  await q.close();
  await p.keyboard.press('Escape');
  await p.waitForFunction(() => window.eppo.state.slide === '', null, { timeout: 10000 });
  assert.deepEqual(await p.evaluate(() => ({ alpha: window.eppo.state.alpha, env: window.eppo.state.grid.env })), page0);
  assert.equal(await p.$eval('#alpha-number', (el) => el.value), '0.37');
  assert.equal(await p.$eval('#env', (el) => el.value), 'frozenlake');
  await p.close();
});

/** WCAG contrast of each selector's text against the first opaque background behind it (min over matches). */
async function contrasts(p, selectors) {
  return p.evaluate((sels) => {
    const rgb = (c) => (c.match(/[\d.]+/g) ?? []).map(Number);
    const lum = ([r, g, b]) => {
      const f = (v) => { v /= 255; return v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4; };
      return 0.2126 * f(r) + 0.7152 * f(g) + 0.0722 * f(b);
    };
    const behind = (el) => {
      for (let e = el; e; e = e.parentElement) {
        const c = rgb(getComputedStyle(e).backgroundColor);
        if (c.length === 3 || (c.length === 4 && c[3] > 0.9)) return c.slice(0, 3);
      }
      return rgb(getComputedStyle(document.documentElement).backgroundColor).slice(0, 3);
    };
    const out = {};
    for (const sel of sels) {
      let worst = Infinity;
      for (const el of document.querySelectorAll(sel)) {
        if (!el.getClientRects().length || !el.textContent.trim()) continue;
        const a = lum(rgb(getComputedStyle(el).color)), b = lum(behind(el));
        worst = Math.min(worst, (Math.max(a, b) + 0.05) / (Math.min(a, b) + 0.05));
      }
      out[sel] = worst;
    }
    return out;
  }, selectors);
}

test('the dark theme follows the system: dark chrome with readable text, light charts, and light slides', async () => {
  const p = await browser.newPage({ viewport: { width: 1400, height: 1000 }, colorScheme: 'dark' });
  collectProblems(p, problems);
  await p.goto(`${base}/index.html`);
  await p.waitForFunction(() => window.eppo && document.querySelector('#fig-bandit-later svg'), null, { timeout: 20000 });
  const bg = await p.evaluate(() => getComputedStyle(document.body).backgroundColor);
  assert.equal(bg, 'rgb(18, 18, 18)');
  const c = await contrasts(p, ['h1', 'h2', 'section label', '.hint', 'output', 'button', 'figcaption', '#status', '.explain p', 'footer']);
  for (const [sel, ratio] of Object.entries(c)) assert.ok(ratio >= 4.5, `${sel}: ${ratio.toFixed(2)}:1`);
  // Charts keep their light card, so their colours mean what they mean in print.
  assert.equal(await p.$eval('#fig-bandit-later svg rect', (r) => r.getAttribute('fill')), '#fff');
  await p.screenshot({ path: path.join(SHOTS, 'page-dark.png') });
  figures.push(`dark theme, lowest text contrast: ${Math.min(...Object.values(c)).toFixed(2)}:1`);
  await p.click('#present');
  await p.waitForFunction(() => window.eppo.state.slide === 'fig1', null, { timeout: 30000 });
  assert.equal(await p.evaluate(() => getComputedStyle(document.getElementById('stage')).backgroundColor), 'rgb(255, 255, 255)');
  const s = await contrasts(p, ['#slide-text p', '#slide-head h2', '#slide-keys']);
  for (const [sel, ratio] of Object.entries(s)) assert.ok(ratio >= 4.5, `slide ${sel}: ${ratio.toFixed(2)}:1`);
  await p.close();
});

/** Clicks the Theme button until the page's theme is `theme` ('system', 'dark' or 'light'); returns what the page shows. */
async function forceTheme(p, theme) {
  const look = () => p.evaluate(() => ({
    theme: document.documentElement.dataset.theme ?? 'system', label: document.getElementById('theme').textContent,
    bg: getComputedStyle(document.body).backgroundColor,
  }));
  for (let i = 0; i < 3 && (await look()).theme !== theme; i++) await p.click('#theme');
  return look();
}

test('the Theme button forces dark on a light system and light on a dark system, the choice survives a reload, and a page without storage still switches', async () => {
  const DARK = 'rgb(18, 18, 18)', LIGHT = 'rgb(250, 250, 250)';
  for (const [system, forced, own, bg] of [['light', 'dark', LIGHT, DARK], ['dark', 'light', DARK, LIGHT]]) {
    const p = await browser.newPage({ viewport: { width: 1400, height: 1000 }, colorScheme: system });
    collectProblems(p, problems);
    await p.goto(`${base}/index.html`);
    await p.waitForFunction(() => window.eppo && document.querySelector('#fig-bandit-later svg'), null, { timeout: 20000 });
    assert.deepEqual(await forceTheme(p, 'system'), { theme: 'system', label: 'Theme: system', bg: own }, `${system} system`);
    assert.deepEqual(await forceTheme(p, forced), { theme: forced, label: `Theme: ${forced}`, bg }, `${forced} on a ${system} system`);
    const c = await contrasts(p, ['h1', 'section label', '.hint', 'output', 'button', 'figcaption', '#status', '.explain p', 'footer']);
    for (const [sel, ratio] of Object.entries(c)) assert.ok(ratio >= 4.5, `${forced} on a ${system} system, ${sel}: ${ratio.toFixed(2)}:1`);
    // Charts stay light cards.
    assert.equal(await p.$eval('#fig-bandit-later svg rect', (r) => r.getAttribute('fill')), '#fff');
    if (forced === 'dark') await p.screenshot({ path: path.join(SHOTS, 'page-forced-dark.png') });
    await p.reload();
    await p.waitForFunction(() => window.eppo, null, { timeout: 20000 });
    assert.deepEqual(await forceTheme(p, forced), { theme: forced, label: `Theme: ${forced}`, bg }, 'after a reload');
    assert.deepEqual(await forceTheme(p, 'system'), { theme: 'system', label: 'Theme: system', bg: own }, 'back to the system\'s');
    await p.close();
  }
  // Where localStorage throws (privacy modes, some file:// pages) the button works for the visit.
  const p = await browser.newPage({ colorScheme: 'light' });
  const errs = collectProblems(p);
  await p.addInitScript(() => Object.defineProperty(window, 'localStorage', { get() { throw new DOMException('refused', 'SecurityError'); } }));
  await p.goto(`${base}/index.html`);
  await p.waitForFunction(() => window.eppo, null, { timeout: 20000 });
  assert.deepEqual(await forceTheme(p, 'dark'), { theme: 'dark', label: 'Theme: dark', bg: DARK });
  assert.deepEqual(errs, []);
  await p.close();
});

/** axe-core's violations on page `p` (injected through the debugger, which the page's CSP does not govern). */
async function axeViolations(p) {
  await p.evaluate(fs.readFileSync(path.join(ROOT, 'node_modules/axe-core/axe.min.js'), 'utf8'));
  return p.evaluate(async () => (await window.axe.run(document, { resultTypes: ['violations'] })).violations
    .map((v) => `${v.id} (${v.impact}, ${v.nodes.length}×: ${v.nodes.slice(0, 3).map((n) => n.target.join(' ')).join(', ')})`));
}

test('axe-core finds nothing on the page, in the dark theme (the system\'s and forced), in high contrast, on a slide, in the speaker notes and on a phone', async () => {
  const desk = { width: 1400, height: 1000 };
  const places = [
    ['page', { viewport: desk }, ''],
    ['dark page', { viewport: desk, colorScheme: 'dark' }, ''],
    ['forced dark page', { viewport: desk, colorScheme: 'light' }, '', async (p) => { await forceTheme(p, 'dark'); return p; }],
    ['high contrast', { viewport: desk }, '', async (p) => { await p.click('#projector'); return p; }],
    ['slide', { viewport: { width: 1920, height: 1080 } }, '#slide=fig4-chain'],
    ['speaker notes', { viewport: { width: 1920, height: 1080 } }, '#slide=fig4-chain', async (p) => {
      const [notes] = await Promise.all([p.context().waitForEvent('page'), p.keyboard.press('n')]);
      await notes.waitForFunction(() => document.body.dataset.slide === 'fig4-chain', null, { timeout: 10000 });
      return notes;
    }],
    ['phone', { viewport: { width: 390, height: 844 }, isMobile: true, hasTouch: true }, ''],
  ];
  // Each setup returns the page to check (the notes are a window of their own).
  for (const [name, options, hash, setup = async (p) => p] of places) {
    const p = await browser.newPage(options);
    collectProblems(p, problems);
    await p.goto(`${base}/index.html${hash}`);
    await p.waitForFunction(() => window.eppo && document.querySelector('#fig-bandit-later svg'), null, { timeout: 20000 });
    if (hash) await p.waitForFunction(() => document.getElementById('slide-figs').dataset.waiting === 'false', null, { timeout: 60000 });
    const q = await setup(p);
    await frames(q);
    assert.deepEqual(await axeViolations(q), [], name);
    if (q !== p) await q.close();
    await p.close();
  }
});

test('Q on a slide shows a QR code that reads back as the slide\'s link, and follows the slides', async () => {
  const p = await open(`${base}/index.html#slide=weight`, { width: 1280, height: 720 });
  await p.waitForFunction(() => document.getElementById('slide-title').textContent, null, { timeout: 30000 });
  const read = async () => {
    const png = PNG.sync.read(await p.locator('#qr-code svg').screenshot());
    return jsQR(new Uint8ClampedArray(png.data), png.width, png.height)?.data;
  };
  await p.keyboard.press('q');
  assert.equal(await p.$eval('#slide-qr', (f) => f.hidden), false);
  assert.equal(await read(), p.url());
  assert.equal(await p.textContent('#qr-link'), p.url());
  await p.screenshot({ path: path.join(SHOTS, 'slide-qr-1280x720.png') });
  await p.keyboard.press('PageDown');
  await p.waitForFunction(() => window.eppo.state.slide === 'bandit', null, { timeout: 30000 });
  await frames(p);
  assert.match(p.url(), /slide=bandit/);
  assert.equal(await read(), p.url(), 'the code follows to the next slide');
  await p.keyboard.press('Q');
  assert.equal(await p.$eval('#slide-qr', (f) => f.hidden), true);
  await p.close();
});

/** The CSV that figure `id`'s Export menu downloads, as rows of cells. */
async function exportCsv(p, id) {
  await p.click(`#${id} details.export summary`);
  const [download] = await Promise.all([p.waitForEvent('download'), p.click(`#${id} button[data-x=csv]`)]);
  assert.equal(await download.failure(), null);
  return fs.readFileSync(await download.path(), 'utf8').trim().split('\n').map((line) => line.split(','));
}

test('a long regret run exports every k-th step up to 4e6 numbers, ending at the horizon; the arm values export too', async () => {
  const p = await open(`${base}/index.html#ralphas=0,1&ucb=0&horizon=1000000&runs=1&rarms=2&every=1000000&rdone=1`);
  await p.locator('#regret').scrollIntoViewIfNeeded();
  await p.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 120000 });
  const csv = await exportCsv(p, 'fig-regret');
  const every = Math.ceil((1e6 * 5) / 4e6);
  assert.equal(csv.length, 1 + 1e6 / every);
  assert.deepEqual(csv.slice(1, 3).map((r) => Number(r[0])), [every, 2 * every]);
  const last = await p.evaluate(() => window.eppo.panels.regret.curves().flatMap((c) => [c.mean[999999], c.ci95[999999]]));
  assert.deepEqual(csv.at(-1).map(Number), [1e6, ...last]);
  await p.locator('#bandit').scrollIntoViewIfNeeded();
  const q = await exportCsv(p, 'fig-bandit-q');
  assert.deepEqual(q[0], ['"arm"', '"Q"']);
  assert.equal(q.length, 11);
  assert.ok(q.slice(1).every((r) => r.every((v) => Number.isFinite(Number(v)))), JSON.stringify(q));
  await p.close();
});

test('extreme and bad values give a picture or a clear message', async () => {
  for (const [a, e] of [['-100', '0.001'], ['100', '0.001'], ['100', '1000'], ['0', '1000'], ['1', '0.001']]) {
    await set(page, 'alpha-number', a);
    await set(page, 'eta-number', e);
    assert.notEqual(await page.$eval('#status', (el) => el.className), 'error', `alpha ${a} eta ${e}: ${await page.textContent('#status')}`);
    const p = await later(page);
    assert.ok(p.every(Number.isFinite) && Math.abs(p.reduce((s, x) => s + x, 0) - 1) < 1e-9);
  }
  await set(page, 'q-text', '1e6, -1e6, 0, 5');
  assert.notEqual(await page.$eval('#status', (el) => el.className), 'error', await page.textContent('#status'));
  await set(page, 'q-text', 'a, b');
  assert.match(await page.textContent('#status'), /Q must be/);
  await set(page, 'alpha-number', '500');
  assert.match(await page.textContent('#status'), /α must be/);
  // A box outside its range is refused at once, naming the box and its range, and keeps the last good value.
  const eta0 = await page.evaluate(() => window.eppo.state.grid.eta0);
  await set(page, 'eta0', '-5');
  assert.match(await page.textContent('#status'), /^Grid: eta0 must be finite, in \[1e-6, 1e6\]/);
  assert.equal(await page.evaluate(() => window.eppo.state.grid.eta0), eta0);
  assert.equal(await page.inputValue('#eta0'), String(eta0));
  await set(page, 'iterations', '');
  assert.match(await page.textContent('#status'), /^Grid: iterations must be an integer in \[1, 10000\]/);
  await set(page, 'iterations', '2.5');
  assert.match(await page.textContent('#status'), /^Grid: iterations must be an integer/);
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

test('every view renders, in normal and high-contrast mode; no console errors or warnings', async () => {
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
  await page.screenshot({ path: path.join(SHOTS, 'high-contrast-1920x1080.png') });
  await page.click('#projector');
  await page.setViewportSize({ width: 1400, height: 1000 });
  for (const id of ['fig-bandit-rows', 'fig-bandit-later', 'fig-weight', 'fig-regret', 'fig-regret-alpha', 'fig-grid-world', 'fig-grid-curve', 'fig-compare', 'fig-generator', 'fig-parabola']) {
    assert.ok(await page.$(`#${id} svg`), id);
  }
  assert.deepEqual(problems, []);
});

/** The smallest rendered chart text in `sel` (font size × the SVG's screen scale), in CSS px. */
const minTextPx = (p, sel) => p.$$eval(`${sel} svg text`, (els) => {
  let min = Infinity;
  for (const t of els) {
    const r = t.getBoundingClientRect();
    if (!t.textContent.trim() || r.width === 0) continue;
    const size = parseFloat(getComputedStyle(t).fontSize);
    const m = t.getScreenCTM();
    min = Math.min(min, size * Math.hypot(m.a, m.b));
  }
  return min;
});

test('the weight f*′ drawn is the one the solver uses: π₁/π₀ = f*′((Q − λ₁)/η)', async () => {
  const worst = await page.evaluate(async () => {
    const { weight } = await import('./www/explain.js');
    const { api } = window.eppo;
    const q = [0.3, -1.2, 1.5, 0.1, -0.4, 0.9, -2, 0.5];
    let worst = 0;
    for (const a of [-10, -1, 0, 0.5, 1, 2, 5, 50]) {
      const r = api.banditRun({ step: { alpha: a, eta: 0.7, q }, iterations: 1 });
      q.forEach((v, i) => {
        const y = (v - r.lambdas[0]) / 0.7;
        // Skip arms whose 1 + (α−1)y is near the float resolution (the
        // solver evaluates those in a cancellation-free form; JS cannot).
        if (a !== 1 && Math.abs(1 + (a - 1) * y) < 1e-6) return;
        const w = weight(a, y) / q.length;
        const p = r.policies[1][i];
        worst = Math.max(worst, p > 0 ? Math.abs(w - p) / p : w);
      });
    }
    return worst;
  });
  assert.ok(worst < 1e-9, `relative gap ${worst}`);
});

test('Play is reachable in at most 10 Tab presses', async () => {
  const p = await open(`${base}/index.html`);
  let presses = 0;
  for (; presses < 10; presses++) {
    await p.keyboard.press('Tab');
    if (await p.evaluate(() => document.activeElement?.id === 'play')) break;
  }
  assert.ok(presses < 10, 'Play not reached in 10 Tabs');
  figures.push(`Tab presses from load to Play: ${presses + 1}`);
  // Space plays wherever focus is (a just-clicked preset button included), except text fields.
  await p.click('#presets-menu summary');
  await p.click('[data-preset=fig1]');
  await p.keyboard.press(' ');
  await p.waitForFunction(() => Number(document.getElementById('grid-iteration').textContent) >= 1, null, { timeout: 60000 });
  assert.equal(await p.evaluate(() => window.eppo.state.alpha), -10, 'Space did not re-run the preset');
  await p.close();
});

test('the Fig. 1 and Fig. 4 presets produce the paper\'s rows and curves without further clicks', async () => {
  const p = await open(`${base}/index.html`);
  await p.click('#presets-menu summary');
  await p.click('[data-preset=fig1]');
  await frames(p);
  const rows = JSON.parse(await p.$eval('#fig-bandit-rows', (el) => el.dataset.rows));
  assert.deepEqual(rows.map((r) => r.alpha), [-50, -10, -1, 0, 0.5, 1, 2, 10, 50]);
  for (const r of rows) assert.equal(r.policies.length, 5, `α ${r.alpha}: columns π1–π4 and a later one`);
  // The solver's labels at the later iteration (10), as the paper's rows read (src/bandit/mod.rs regime()).
  assert.deepEqual(rows.map((r) => r.regime), [
    'ε-greedy-like', 'ε-greedy-like', 'value-weighted', 'value-weighted', 'value-weighted',
    'value-weighted', 'value-weighted', 'ε-elimination-like', 'ε-elimination-like']);
  const t0 = Date.now();
  await p.click('#presets-menu summary');
  await p.click('[data-preset=fig4-cliffwalking]');
  await p.waitForFunction(() => window.eppo.panels.grid.kept().length === 6 && !window.eppo.panels.grid.busy(), null, { timeout: 120000 });
  figures.push(`Fig. 4 cliffwalking preset (6 α × 10 sampled runs, worker): ${Date.now() - t0} ms`);
  const kept = await p.evaluate(() => window.eppo.panels.grid.kept().map((k) => ({ label: k.label, n: k.mean.length, band: !!k.ci95, runs: k.runs })));
  assert.deepEqual(kept.map((k) => k.label), ['α = −1', 'α = 0', 'α = 0.5', 'α = 1', 'α = 2', 'α = 10']);
  for (const k of kept) assert.ok(k.n === 40 && k.band && k.runs === 10, JSON.stringify(k));
  assert.match(await p.$eval('#fig-grid-curve svg', (el) => el.textContent), /optimum/);
  await p.close();
});

test('dragging α from 4 to 50 with a cliffwalking run at iteration 40 never freezes the page (long tasks measured against 100 ms)', async () => {
  const p = await open(`${base}/index.html#env=cliffwalking&mode=exact&alpha=4&gi=40`);
  await p.waitForFunction(() => document.getElementById('grid-iteration').textContent === '40', null, { timeout: 60000 });
  await p.evaluate(() => {
    window.longTasks = [];
    new PerformanceObserver((l) => { for (const e of l.getEntries()) window.longTasks.push(e.duration); }).observe({ type: 'longtask' });
    // Whether the status ever said the worker was computing while Cancel was offered.
    window.busySeen = false;
    const st = document.getElementById('status');
    new MutationObserver(() => {
      if (/Computing iteration/.test(st.textContent) && !document.getElementById('grid-cancel').disabled) window.busySeen = true;
    }).observe(st, { childList: true, characterData: true, subtree: true });
  });
  const box = await p.locator('#alpha-range').boundingBox();
  const [from, max] = await p.evaluate(() => {
    const el = document.getElementById('alpha-range');
    return [Number(el.value), Number(el.max)];
  });
  const stop50 = await p.evaluate(async () => (await import('./www/names.js')).ALPHA_STOPS.indexOf(50));
  const xAt = (u) => box.x + 8 + ((box.width - 16) * u) / max;
  await p.mouse.move(xAt(from), box.y + box.height / 2);
  await p.mouse.down();
  for (let i = 1; i <= 20; i++) {
    await p.mouse.move(xAt(from + ((stop50 - from) * i) / 20), box.y + box.height / 2);
    await p.waitForTimeout(40);
  }
  await p.mouse.up();
  await frames(p);
  await p.waitForTimeout(300);
  const alpha = await p.evaluate(() => window.eppo.state.alpha);
  const tasks = await p.evaluate(() => window.longTasks);
  // Long tasks are wall-clock, and wall-clock bounds flake on shared machines:
  // the test asserts only that nothing freezes (it froze for 22 s before the
  // grid moved to the worker) and prints the longest task against the 100 ms
  // target, with the load it was measured under.
  const load = os.loadavg()[0] / os.cpus().length;
  const bound = 1000;
  const longest = tasks.length ? Math.max(...tasks) : 0;
  figures.push(`long tasks while dragging α 4 → ${alpha} (cliffwalking, iteration 40): ${tasks.length}, longest ${longest.toFixed(0)} ms (target 100 ms: ${longest <= 100 ? 'met' : 'NOT met'}; load per core ${load.toFixed(1)})`);
  assert.equal(alpha, 50, 'the drag lands on 50');
  assert.ok(tasks.every((d) => d <= bound), `long tasks ${tasks}`);
  // The run replays to iteration 40 at the new α in the worker, with a busy status and a cancel.
  assert.ok(await p.evaluate(() => window.busySeen), 'no busy status with Cancel during the replay');
  if (await p.evaluate(() => window.eppo.panels.grid.busy())) {
    // (The replay may end between the check and the click: then nothing is left to cancel.)
    await p.click('#grid-cancel', { timeout: 5000 }).catch(() => {});
    assert.match(await p.textContent('#status'), /Cancelled|without converging|Iteration 40/);
  } else {
    // The replay already ended (fast since the dual solver stops at its caps at α = 50): the
    // status then names the unconverged iteration or the iteration reached.
    assert.match(await p.textContent('#status'), /without converging|Iteration 40/);
  }
  await p.close();
});

test('an iteration that did not converge is marked on the plot and in the status line', async () => {
  // Sampled cliffwalking from batches of 10 transitions at a fixed η = 1000: the
  // empirical models of the seventh and eighth batches give duals that hit the
  // solvers' caps (`eppo mdp --env cliffwalking --alpha 0.5 --mode sampled
  // --samples 10 --eta0 1000 --decay 1 --iterations 10`: applied false at
  // indices 6 and 7, so the status names the eighth). Exact mode converges at
  // every α of the slider now.
  const p = await open(`${base}/index.html#env=cliffwalking&mode=sampled&alpha=0.5&samples=10&eta0=1000&decay=1&gi=8`);
  await p.waitForFunction(() => document.getElementById('grid-iteration').textContent === '8', null, { timeout: 60000 });
  await p.locator('#grid').scrollIntoViewIfNeeded();
  await frames(p);
  await p.waitForTimeout(100);
  const bad = await p.evaluate(() => window.eppo.panels.grid.history().filter((h) => h.converged === false).length);
  assert.ok(bad > 0, 'this input converges now: find another that does not');
  assert.ok((await p.$$('#fig-grid-curve .unconverged')).length >= bad);
  assert.match(await p.textContent('#status'), /without converging/);
  assert.match(await p.textContent('#grid-newton'), /not converged|iteration cap|line search|not finite/);
  await p.locator('#grid').screenshot({ path: path.join(SHOTS, 'grid-unconverged.png') });
  await p.close();
});

/** A 16×16 frozenlake map: free cells, the start top left, the goal bottom right. */
const MAP16 = Array.from({ length: 16 }, (_, r) => Array.from({ length: 16 }, (_, c) => (r + c === 0 ? 'S' : r + c === 30 ? 'G' : 'F')).join('')).join('/');

test('playing a 16×16 map redraws the world once per iteration shown, and no chart while the grid section is off screen', async () => {
  const p = await open(`${base}/index.html#env=frozenlake&mode=exact&map=${MAP16}&iters=12&speed=30`);
  await p.locator('#grid').scrollIntoViewIfNeeded();
  await p.waitForFunction(() => document.querySelector('#fig-grid-world svg') && window.eppo.panels.compare.draws > 0, null, { timeout: 30000 });
  const draws = () => p.evaluate(() => ({ ...window.eppo.panels.grid.draws, pair: window.eppo.panels.compare.draws }));
  // The iteration in the world's title at each of its redraws.
  await p.evaluate(() => {
    window.titles = [];
    const svg = document.querySelector('#fig-grid-world svg');
    new MutationObserver(() => window.titles.push(svg.getAttribute('aria-label'))).observe(svg, { attributeFilter: ['aria-label'] });
  });
  const d0 = await draws();
  await p.keyboard.press(' '); // Play (the header's button would scroll the page to the top)
  await p.waitForFunction(() => document.getElementById('grid-iteration').textContent === '12' && !window.eppo.panels.grid.busy() && !window.eppo.panels.compare.busy(), null, { timeout: 120000 });
  await frames(p);
  await frames(p);
  const d1 = await draws();
  const shown = (await p.evaluate(() => window.titles)).map((t) => Number(t.match(/iteration (\d+)$/)[1]));
  assert.equal(shown.at(-1), 12);
  assert.ok(shown.every((n, i) => i === 0 || n > shown[i - 1]), `each redraw shows a new iteration: ${shown}`);
  assert.equal(d1.world - d0.world, shown.length);
  assert.ok(d1.curve - d0.curve <= 12, `curve redrawn ${d1.curve - d0.curve} times`);
  // The pair redraws when either run's iteration arrives: at most twice per iteration.
  assert.ok(d1.pair - d0.pair <= 24, `pair redrawn ${d1.pair - d0.pair} times`);

  // Off screen the run plays (the readout follows) and no chart is redrawn.
  await p.evaluate(() => window.scrollTo(0, 0));
  await p.waitForFunction(() => !window.eppo.ctx.shows('grid'));
  await p.evaluate(() => {
    window.readouts = 0;
    new MutationObserver(() => window.readouts++).observe(document.getElementById('grid-iteration'), { childList: true, characterData: true, subtree: true });
  });
  await p.keyboard.press(' '); // plays again from the start
  await p.waitForFunction(() => window.readouts > 0 && document.getElementById('grid-iteration').textContent === '12' && document.getElementById('play').getAttribute('aria-pressed') === 'false', null, { timeout: 30000 });
  await p.evaluate(() => window.eppo.panels.grid.reset());
  await frames(p);
  assert.deepEqual(await draws(), d1);
  // Back on screen, the world catches up with one redraw.
  await p.locator('#grid').scrollIntoViewIfNeeded();
  await p.waitForFunction(() => /iteration 0$/.test(document.querySelector('#fig-grid-world svg').getAttribute('aria-label')), null, { timeout: 10000 });
  assert.equal((await draws()).world, d1.world + 1);
  await p.close();
});

test('a failing second run shows its reason in the pair\'s right half instead of computing forever', async () => {
  // A link cannot carry α₂ = 1e300 (it is refused there); set it as a bad state would.
  const p = await open(`${base}/index.html#slide=compare`, { width: 1920, height: 1080 });
  await p.evaluate(() => window.eppo.store.update({ compare: { alpha: 1e300 } }));
  const label = await p.waitForFunction(() => document.querySelector('#slide-figs #fig-compare svg svg[aria-label^="α₂ ="]')?.getAttribute('aria-label'), null, { timeout: 60000 });
  assert.match(await label.jsonValue(), /^α₂ = 1\.00e\+300: .*alpha must be finite/);
  await p.waitForFunction(() => document.getElementById('slide-busy').hidden, null, { timeout: 60000 }); // nothing pending
  assert.deepEqual(await p.evaluate(() => window.eppo.panels.compare.progress()), { done: 0, total: 0 });
  await p.close();
});

test('the status names the side-by-side run when it fails, and keeps the grid run\'s error when both fail alike', async () => {
  // η₀ = −1 is refused by the link and the box; set it as a bad state would.
  const p = await open(`${base}/index.html`);
  await p.locator('#grid').scrollIntoViewIfNeeded();
  await p.evaluate(() => window.eppo.store.update({ grid: { eta0: -1 } }));
  // The pair's run starts at once and is refused; the grid run has not started.
  await p.waitForFunction(() => /^Side by side \(α₂ = 10\): .*eta0/.test(document.getElementById('status').textContent), null, { timeout: 30000 });
  await p.keyboard.press('ArrowRight'); // a step: the grid run is refused too
  await p.waitForFunction(() => /^Grid run: .*eta0/.test(document.getElementById('status').textContent), null, { timeout: 30000 });
  const grid = await p.textContent('#status');
  await set(p, 'alpha2', '5'); // a new second run, refused with the grid run's message
  await p.waitForFunction(() => document.querySelector('#fig-compare svg svg[aria-label^="α₂ = 5:"]'), null, { timeout: 30000 });
  assert.equal(await p.textContent('#status'), grid);
  await p.close();
});

test('Copy link round-trips the regret curves and the kept curves', async () => {
  const p = await open(`${base}/index.html#ralphas=0,2&ucb=0&runs=40&horizon=200&at=200&env=chain&mode=exact&iters=10`);
  await p.click('#regret-run');
  await p.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 30000 });
  for (let i = 0; i < 10; i++) await p.click('#step');
  await p.waitForFunction(() => document.getElementById('grid-iteration').textContent === '10', null, { timeout: 30000 });
  await p.click('#keep-curve');
  await set(p, 'alpha-number', '2');
  await p.click('#average-runs');
  await p.waitForFunction(() => window.eppo.panels.grid.kept().length === 2 && !window.eppo.panels.grid.busy(), null, { timeout: 30000 });
  await p.context().grantPermissions(['clipboard-read', 'clipboard-write']).catch(() => {});
  await p.click('#share');
  await p.waitForTimeout(300);
  const url = p.url();
  const before = await p.evaluate(() => ({
    regret: window.eppo.panels.regret.curves().map((c) => c.mean),
    kept: window.eppo.panels.grid.kept().map((k) => [k.label, k.mean]),
  }));
  const p2 = await open(url);
  await p2.waitForFunction(() => window.eppo.panels.regret.curves().length === 2 && window.eppo.panels.grid.kept().length === 2 && !window.eppo.panels.grid.busy(), null, { timeout: 60000 });
  const after = await p2.evaluate(() => ({
    regret: window.eppo.panels.regret.curves().map((c) => c.mean),
    kept: window.eppo.panels.grid.kept().map((k) => [k.label, k.mean]),
  }));
  assert.deepEqual(after, before);
  // Kept curves belong to their environment.
  await set(p2, 'env', 'frozenlake');
  assert.equal(await p2.evaluate(() => window.eppo.panels.grid.kept().length), 0);
  await p.close();
  await p2.close();
});

test('presenter mode at 1920×1080: every slide renders with chart text ≥ 24 px', async () => {
  const p = await open(`${base}/index.html#slide=fig1`, { width: 1920, height: 1080 });
  const slides = await p.evaluate(async () => (await import('./www/presenter.js')).SLIDES.map((s) => s.id));
  const sizes = [];
  for (let i = 0; i < slides.length; i++) {
    if (i > 0) await p.keyboard.press('PageDown');
    await p.waitForFunction((id) => document.getElementById('slide-figs').dataset.slide === id && document.getElementById('slide-figs').dataset.waiting === 'false'
      && !window.eppo.panels.grid.busy() && !window.eppo.panels.regret.running() && !window.eppo.panels.compare.busy(), slides[i], { timeout: 120000 });
    await frames(p);
    await frames(p);
    assert.match(p.url(), new RegExp(`#v=2&(.+&)?slide=${slides[i]}(&|$)`), `slide ${slides[i]} has its own link, in version 2`);
    const px = await minTextPx(p, '#slide-figs');
    sizes.push(`${slides[i]} ${px.toFixed(0)}`);
    assert.ok(px >= 24, `${slides[i]}: chart text ${px} px`);
    if (slides[i] === 'fig2' || slides[i] === 'fig3') {
      // The chart fills the slide: its drawing spans the stage's width and most of its height.
      const fill = await p.$eval('#slide-figs', (box) => {
        const b = box.getBoundingClientRect(), svg = box.querySelector('svg');
        const g = svg.getBoundingClientRect(), m = svg.getScreenCTM(), vb = svg.viewBox.baseVal;
        return { w: (vb.width * m.a) / b.width, h: (vb.height * m.d) / b.height, shown: g.width > 0 };
      });
      assert.ok(fill.shown && fill.w > 0.9 && fill.h > 0.8, `${slides[i]} fills ${JSON.stringify(fill)}`);
    }
    if (slides[i] === 'grid' || slides[i] === 'compare') {
      // The paper's picture on arrival: the run at its last iteration, both α of the pair.
      const it = await p.evaluate(() => ({ n: window.eppo.panels.grid.history().length, iters: window.eppo.state.grid.iterations, second: window.eppo.panels.compare.progress() }));
      assert.equal(it.n, it.iters, `${slides[i]}: iterations shown`);
      if (slides[i] === 'compare') assert.deepEqual(it.second, { done: it.iters, total: it.iters });
      await p.waitForFunction(() => document.getElementById('slide-busy').hidden, null, { timeout: 5000 }); // the progress bar goes once done
    }
    await p.screenshot({ path: path.join(SHOTS, `slide-${String(i + 1).padStart(2, '0')}-${slides[i]}.png`) });
  }
  figures.push(`presenter slides (min chart text, px): ${sizes.join(', ')}`);
  await p.keyboard.press('PageUp');
  assert.ok(p.url().includes(`slide=${slides[slides.length - 2]}`));
  await p.keyboard.press('Escape');
  assert.equal(await p.$eval('#stage', (el) => el.hidden), true);
  await p.close();
});

test('slides fit every projector from 1024×768 to 4K: the corner clear of the title and counter, nothing cut, chart text at least 2.2% of the height', async () => {
  const slides = await page.evaluate(async () => (await import('./www/presenter.js')).SLIDES.map((s) => s.id));
  const sizes = [[1024, 768], [1280, 720], [1920, 1080], [3840, 2160]];
  const smallest = [];
  for (const [width, height] of sizes) {
    const p = await open(`${base}/index.html#slide=${slides[0]}`, { width, height });
    let least = Infinity;
    for (let i = 0; i < slides.length; i++) {
      if (i > 0) await p.keyboard.press('PageDown');
      await p.waitForFunction((id) => document.getElementById('slide-figs').dataset.slide === id && document.getElementById('slide-figs').dataset.waiting === 'false'
        && !window.eppo.panels.grid.busy() && !window.eppo.panels.regret.running() && !window.eppo.panels.compare.busy() && !window.eppo.panels.control.busy(), slides[i], { timeout: 120000 });
      await frames(p);
      const g = await p.evaluate(() => {
        const box = (id) => document.getElementById(id).getBoundingClientRect();
        const meet = (a, b) => a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;
        const text = document.getElementById('slide-text');
        const stage = box('stage');
        const out = (r) => r.left < stage.left - 1 || r.right > stage.right + 1 || r.top < stage.top - 1 || r.bottom > stage.bottom + 1;
        return {
          overlap: meet(box('overlay'), box('slide-title')) || meet(box('overlay'), box('slide-count')),
          textCut: text.scrollHeight - text.clientHeight,
          formulaCut: Math.max(0, ...[...text.querySelectorAll('.rule, math')].map((m) => m.scrollWidth - m.clientWidth)),
          figureOut: [...document.querySelectorAll('#slide-figs svg')].filter((svg) => svg.getClientRects().length && out(svg.getBoundingClientRect())).length,
        };
      });
      const where = `${slides[i]} at ${width}×${height}`;
      assert.equal(g.overlap, false, `${where}: the α/η corner covers the title or counter`);
      assert.ok(g.textCut <= 1, `${where}: the explanation is cut by ${g.textCut} px`);
      assert.ok(g.formulaCut <= 1, `${where}: a formula is cut by ${g.formulaCut} px`);
      assert.equal(g.figureOut, 0, `${where}: a chart reaches past the stage`);
      const px = await minTextPx(p, '#slide-figs');
      assert.ok(px >= 0.022 * height, `${where}: chart text ${px.toFixed(1)} px, under 2.2% of the height`);
      least = Math.min(least, px);
      if (slides[i] === 'fig4-chain' || slides[i] === 'compare') await p.screenshot({ path: path.join(SHOTS, `slide-${slides[i]}-${width}x${height}.png`) });
    }
    smallest.push(`${width}×${height} ${least.toFixed(1)} px (${((100 * least) / height).toFixed(2)}% of the height)`);
    await p.close();
  }
  figures.push(`smallest chart text over the slides: ${smallest.join(', ')}`);
});

test('speaker notes: N opens a second window that follows the slides, with the next title and a clock', async () => {
  const p = await open(`${base}/index.html#slide=fig2`, { width: 1920, height: 1080 });
  await p.waitForFunction(() => document.getElementById('slide-title').textContent.startsWith('Fig. 2'), null, { timeout: 30000 });
  const [notes] = await Promise.all([p.context().waitForEvent('page'), p.keyboard.press('n')]);
  await notes.setViewportSize({ width: 960, height: 720 });
  notes.on('pageerror', (e) => problems.push(`notes pageerror: ${e.message}`));
  await notes.waitForFunction(() => document.body.dataset.slide === 'fig2', null, { timeout: 10000 });
  const read = () => notes.evaluate(() => ({
    title: document.getElementById('notes-title').textContent, next: document.getElementById('notes-next').textContent,
    lines: document.querySelectorAll('#notes-lines li').length, clock: document.getElementById('notes-time').textContent,
  }));
  let n = await read();
  assert.equal(n.title, await p.textContent('#slide-title'));
  assert.match(n.next, /^Next: Fig\. 3/);
  assert.ok(n.lines >= 3 && n.lines <= 5, `${n.lines} lines`);
  assert.match(n.clock, /^\d\d:\d\d:\d\d$/);
  // The projected slide shows no notes.
  assert.equal(await p.$('#notes-lines'), null);
  await notes.screenshot({ path: path.join(SHOTS, 'notes-window.png') });
  // The notes follow the presenter, and keys in the notes window step the presenter.
  await p.keyboard.press('PageDown');
  await notes.waitForFunction(() => document.body.dataset.slide === 'fig3', null, { timeout: 10000 });
  assert.match((await read()).next, /^Next: Fig\. 4/);
  await notes.keyboard.press('PageDown');
  await p.waitForFunction(() => window.eppo.state.slide === 'fig4-chain', null, { timeout: 10000 });
  await notes.waitForFunction(() => document.body.dataset.slide === 'fig4-chain', null, { timeout: 10000 });
  n = await read();
  assert.match(n.title, /Fig\. 4 — policy iteration on chain/);
  // Every slide has its notes, 3 to 5 lines.
  const counts = await notes.evaluate(async () => {
    const { NOTES } = await import('./www/notes.js');
    const { SLIDES } = await import('./www/presenter.js');
    return SLIDES.map((s) => [s.id, NOTES[s.id]?.length ?? 0]);
  });
  for (const [id, k] of counts) assert.ok(k >= 3 && k <= 5, `${id}: ${k} lines of notes`);
  await notes.close();
  await p.close();
});

test('after the presenting page reloads, keys in its notes window still step the slides, and N brings that window back', async () => {
  const p = await open(`${base}/index.html#slide=fig1`);
  const [notes] = await Promise.all([p.context().waitForEvent('page'), p.keyboard.press('n')]);
  await notes.waitForFunction(() => document.body.dataset.slide === 'fig1', null, { timeout: 10000 });
  await p.reload();
  await p.waitForFunction(() => window.eppo?.state.slide === 'fig1', null, { timeout: 20000 });
  // The reloaded page adopts the window it opened (its opener is this window) from its first key.
  await notes.keyboard.press('PageDown');
  await p.waitForFunction(() => window.eppo.state.slide === 'fig2', null, { timeout: 10000 });
  await notes.waitForFunction(() => document.body.dataset.slide === 'fig2', null, { timeout: 10000 });
  const pages = p.context().pages().length;
  await p.keyboard.press('n');
  await p.keyboard.press('PageDown');
  await notes.waitForFunction(() => document.body.dataset.slide === 'fig3', null, { timeout: 10000 });
  assert.equal(p.context().pages().length, pages, 'N opened no second notes window');
  await notes.close();
  await p.close();
});

/** A page on another origin (a second server): `/frame` embeds eppo at
 * `src` in an iframe; every page there records the messages it receives. */
async function otherOrigin(src) {
  const html = (body) => `<!doctype html><body><script>window.got = []; addEventListener('message', (e) => got.push(e.data));</script>${body}</body>`;
  return serve((pathname, res) => {
    res.writeHead(200, { 'content-type': 'text/html' });
    res.end(html(pathname === '/frame' ? `<iframe id="f" src="${src}" width="1400" height="900"></iframe>` : ''));
    return true;
  });
}

test('a page on another origin that frames eppo can neither step its slides nor read them, and N still opens the notes', async () => {
  const other = await otherOrigin(`${base}/index.html#slide=fig1`);
  const p = await browser.newPage({ viewport: { width: 1500, height: 1000 } });
  const errs = [];
  p.on('pageerror', (e) => errs.push(e.message));
  try {
    await p.goto(`${other.base}/frame`);
    const f = p.frames().find((x) => x.url().startsWith(base));
    await f.waitForFunction(() => document.getElementById('slide-title').textContent.startsWith('Fig. 1'), null, { timeout: 30000 });
    // The attack, then a marker: messages from one window arrive in order, so
    // once the frame has the marker it has handled the attack, and once the
    // framing page has the frame's answer any reply would have come before it.
    await f.evaluate(() => addEventListener('message', (e) => { if (e.data === 'marker') parent.postMessage('answer', '*'); }));
    await p.evaluate(() => {
      const w = document.getElementById('f').contentWindow;
      for (const m of [{ type: 'eppo-notes-key', key: 'PageDown' }, { type: 'eppo-notes-hello' }, 'marker']) w.postMessage(m, '*');
    });
    await p.waitForFunction(() => window.got.includes('answer'), null, { timeout: 10000 });
    assert.deepEqual(await p.evaluate(() => window.got), ['answer'], 'the framing page received nothing from eppo');
    assert.equal(await f.evaluate(() => window.eppo.state.slide), 'fig1');
    // N in the frame opens the real notes window, which follows the slides and steps them.
    await f.click('#slide-title');
    const [notes] = await Promise.all([p.context().waitForEvent('page'), p.keyboard.press('n')]);
    notes.on('pageerror', (e) => errs.push(`notes: ${e.message}`));
    await notes.waitForFunction(() => document.body.dataset.slide === 'fig1', null, { timeout: 10000 });
    await p.keyboard.press('PageDown');
    await notes.waitForFunction(() => document.body.dataset.slide === 'fig2', null, { timeout: 10000 });
    await notes.keyboard.press('PageDown');
    await f.waitForFunction(() => window.eppo.state.slide === 'fig3', null, { timeout: 10000 });
    await notes.waitForFunction(() => document.body.dataset.slide === 'fig3', null, { timeout: 10000 });
    assert.deepEqual(await p.evaluate(() => window.got), ['answer']);
    await notes.close();
    assert.deepEqual(errs, []);
  } finally {
    await p.close();
    other.server.close();
  }
});

test('from file://, another local file on the presenter\'s channel neither steps the slides nor hears them', async () => {
  const html = distHtml();
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'eppo-other-'));
  const other = path.join(dir, 'other.html');
  fs.writeFileSync(other, '<!doctype html><title>other</title>');
  const context = await browser.newContext(); // one context: the two pages share the channel's partition
  const p = await context.newPage();
  try {
    await p.goto(`file://${html}#slide=fig1`);
    await p.waitForFunction(() => window.eppo?.state.slide === 'fig1', null, { timeout: 30000 });
    const q = await context.newPage();
    await q.goto(`file://${other}`);
    await q.evaluate(() => {
      window.heard = [];
      const bc = new BroadcastChannel('eppo-presenter');
      bc.onmessage = ({ data }) => window.heard.push(data);
      for (let i = 0; i < 3; i++) bc.postMessage({ type: 'eppo-notes-key', key: 'PageDown' });
      bc.postMessage({ type: 'eppo-notes-hello' });
    });
    await p.keyboard.press('PageDown'); // the presenter's own key still steps, and tells its notes link
    await p.waitForFunction(() => window.eppo.state.slide === 'fig2', null, { timeout: 10000 });
    await q.evaluate(() => new Promise((r) => setTimeout(r, 300)));
    assert.equal(await p.evaluate(() => window.eppo.state.slide), 'fig2');
    assert.deepEqual(await q.evaluate(() => window.heard), []);
  } finally {
    await context.close();
    fs.rmSync(dir, { recursive: true, force: true });
  }
});

test('a notes window opened by a page on another origin neither shows its slides nor sends it keys', async () => {
  const other = await otherOrigin('');
  const p = await browser.newPage();
  const errs = [];
  try {
    await p.goto(`${other.base}/`);
    const [notes] = await Promise.all([p.context().waitForEvent('page'), p.evaluate((u) => { window.w = window.open(u, 'x', 'popup'); }, `${base}/index.html?notes`)]);
    notes.on('pageerror', (e) => errs.push(`notes: ${e.message}`));
    await notes.waitForFunction(() => document.body.className === 'notes-window', null, { timeout: 20000 });
    await notes.evaluate(() => addEventListener('message', (e) => { if (e.data === 'marker') opener.postMessage('answer', '*'); }));
    await notes.keyboard.press('PageDown');
    await p.evaluate(() => {
      for (const m of [{ type: 'eppo-slide', id: 'fig1', index: 0, count: 14, title: 'Injected', next: '' }, 'marker']) window.w.postMessage(m, '*');
    });
    await p.waitForFunction(() => window.got.includes('answer'), null, { timeout: 10000 });
    assert.deepEqual(await p.evaluate(() => window.got), ['answer'], 'no hello and no key reached the opener');
    assert.equal(await notes.textContent('#notes-title'), 'Waiting for the presenter…');
    await notes.close();
    assert.deepEqual(errs, []);
  } finally {
    await p.close();
    other.server.close();
  }
});

test('the notes window builds its page under Trusted Types (require-trusted-types-for \'script\')', async () => {
  const p = await browser.newPage();
  const errs = [];
  p.on('pageerror', (e) => errs.push(e.message));
  p.on('console', (m) => { if (m.type() === 'error') errs.push(m.text()); });
  await p.route(/\/index\.html\?notes$/, async (route) => {
    const response = await route.fetch();
    await route.fulfill({ response, headers: { ...response.headers(), 'content-security-policy': "require-trusted-types-for 'script'" } });
  });
  await p.goto(`${base}/index.html?notes`);
  await p.waitForFunction(() => document.body.className === 'notes-window', null, { timeout: 20000 });
  // A slide from another window of this origin (the channel a notes window opened by hand listens to).
  await p.evaluate(() => new BroadcastChannel('eppo-presenter').postMessage({ type: 'eppo-slide', id: 'fig1', index: 0, count: 14, title: 'Fig. 1 <b>x</b>', next: '' }));
  await p.waitForFunction(() => document.body.dataset.slide === 'fig1', null, { timeout: 10000 });
  assert.equal(await p.textContent('#notes-title'), 'Fig. 1 <b>x</b>');
  assert.equal(await p.$$eval('#notes-lines li', (li) => li.length), 5);
  assert.equal(await p.textContent('#notes-next'), 'Last slide.');
  assert.equal(await p.evaluate(() => document.querySelector('main#notes').getAttribute('aria-live')), 'polite');
  assert.deepEqual(errs, []);
  await p.close();
});

test('390 px phone: no horizontal overflow, header at most 20% of the screen, no control under 24 px', async () => {
  const p = await open(`${base}/index.html`, { width: 390, height: 844 });
  const m = await p.evaluate(() => ({ sw: document.documentElement.scrollWidth, header: document.querySelector('header').getBoundingClientRect().height }));
  figures.push(`390×844: page ${m.sw} px wide, header ${m.header.toFixed(0)} px (${((100 * m.header) / 844).toFixed(0)}%)`);
  assert.ok(m.sw <= 390, `page is ${m.sw} px wide`);
  assert.ok(m.header <= 0.2 * 844, `header ${m.header} px`);
  await p.screenshot({ path: path.join(SHOTS, 'phone-390.png') });
  // Every control a finger may need is at least 24 × 24 px (WCAG 2.5.8).
  const small = await p.evaluate(() => [...document.querySelectorAll('button, input, select, summary, a[href]')]
    .filter((e) => e.getClientRects().length && getComputedStyle(e).visibility !== 'hidden' && !e.closest('[hidden], dialog:not([open])'))
    .map((e) => [e.id || e.textContent.trim().slice(0, 20) || e.type, e.getBoundingClientRect()])
    .filter(([, r]) => r.width < 24 || r.height < 24)
    .map(([n, r]) => `${n} ${r.width.toFixed(0)}×${r.height.toFixed(0)}`));
  assert.deepEqual(small, [], 'controls under 24 px');
  await p.close();
});

test('390×844 phone: the header is a sticky bar, so 2000 px down the page the α slider and Play are on screen and uncovered', async () => {
  const p = await browser.newPage({ viewport: { width: 390, height: 844 }, isMobile: true, hasTouch: true });
  collectProblems(p, problems);
  await p.goto(`${base}/index.html`);
  await p.waitForFunction(() => window.eppo && document.querySelector('#fig-bandit-later svg'), null, { timeout: 20000 });
  await p.evaluate(() => window.scrollTo(0, 2000));
  await frames(p);
  const r = await p.evaluate(() => {
    const seen = (id) => {
      const e = document.getElementById(id), b = e.getBoundingClientRect();
      const top = document.elementFromPoint(b.left + b.width / 2, b.top + b.height / 2);
      return { left: b.left, top: b.top, right: b.right, bottom: b.bottom, hit: top === e || e.contains(top) };
    };
    return { y: scrollY, header: document.querySelector('header').getBoundingClientRect().height, sw: document.documentElement.scrollWidth, alpha: seen('alpha-range'), play: seen('play') };
  });
  assert.ok(r.y >= 1900, `the page scrolled to ${r.y}`);
  for (const id of ['alpha', 'play']) {
    const b = r[id];
    assert.ok(b.top >= 0 && b.left >= 0 && b.bottom <= 844 && b.right <= 390 && b.hit, `${id}: ${JSON.stringify(b)}`);
  }
  assert.ok(r.header <= 0.2 * 844, `header ${r.header} px`);
  assert.ok(r.sw <= 390, `page is ${r.sw} px wide`);
  figures.push(`390×844 scrolled ${r.y} px: sticky header ${r.header.toFixed(0)} px (${((100 * r.header) / 844).toFixed(0)}%)`);
  await p.screenshot({ path: path.join(SHOTS, 'phone-390-scrolled.png') });
  await p.close();
});

test('dist/eppo.html from file:// loads with no console errors and plays a grid run', async () => {
  const html = distHtml();
  const p = await browser.newPage({ viewport: { width: 1366, height: 900 } });
  const errs = collectProblems(p);
  const t0 = Date.now();
  await p.goto(`file://${html}#env=chain&mode=exact&iters=20&speed=60`);
  await p.waitForFunction(() => window.eppo, null, { timeout: 20000 });
  figures.push(`eppo.html from file:// ready in ${Date.now() - t0} ms`);
  await p.click('#play');
  await p.waitForFunction(() => document.getElementById('grid-iteration').textContent === '20', null, { timeout: 30000 });
  await p.screenshot({ path: path.join(SHOTS, 'eppo-html-file.png') });
  // A regret sweep on the pool of blob workers, from file:// too.
  for (const [id, v] of [['regret-alphas', '0,1'], ['regret-runs', '20'], ['regret-horizon', '100'], ['regret-at', '100']]) await set(p, id, v);
  await p.click('#regret-run');
  await p.waitForFunction(() => document.getElementById('status').textContent.startsWith('Regret: done'), null, { timeout: 60000 });
  assert.equal(await p.evaluate(() => window.eppo.panels.regret.curves().length), 3);
  // The speaker notes window opens and follows from file:// too (eppo.html?notes).
  await p.keyboard.press('Escape');
  await p.click('#present');
  await p.waitForFunction(() => window.eppo.state.slide === 'fig1', null, { timeout: 30000 });
  const [notes] = await Promise.all([p.context().waitForEvent('page'), p.keyboard.press('N')]);
  notes.on('pageerror', (e) => errs.push(`notes: ${e.message}`));
  await notes.waitForFunction(() => document.body.dataset.slide === 'fig1', null, { timeout: 10000 });
  await p.keyboard.press('PageDown');
  await notes.waitForFunction(() => document.body.dataset.slide === 'fig2', null, { timeout: 10000 });
  await notes.close();
  assert.deepEqual(errs, []);
  // index.html from file:// says what to do.
  const q = await browser.newPage();
  await q.goto(`file://${path.join(ROOT, 'index.html')}`);
  assert.match(await q.textContent('#status'), /needs a web server/);
  await q.close();
  await p.close();
});

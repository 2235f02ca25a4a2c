// The continuous-control view (Algorithm 1 with function approximation) in
// headless Chromium: stepping in the worker, the pendulum's animation and
// heat maps, LQR's certificates, bad input, the URL, the presenter slide.
// Screenshots go to test-output/screenshots/ (cc-*.png).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { SHOTS, collectProblems, distHtml, useBrowser } from './static-server.mjs';

const problems = [];
const figures = [];

async function open(hash = '', viewport = { width: 1366, height: 768 }) {
  const p = await web.browser.newPage({ viewport, acceptDownloads: true });
  collectProblems(p, problems);
  await p.goto(`${web.base}/index.html${hash}`);
  await p.waitForFunction(() => window.eppo?.panels?.control, null, { timeout: 20000 });
  return p;
}

async function set(p, id, value) {
  await p.$eval(`#${id}`, (el, v) => { el.value = v; el.dispatchEvent(new Event('change', { bubbles: true })); }, value);
  await frames(p);
}
const frames = (p) => p.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
/** `open`, then `show`: the page at iteration 0. */
async function shown(...args) {
  const p = await open(...args);
  await show(p);
  return p;
}
/** Scrolls the view in (its charts draw when shown) and waits for iteration 0 from the worker. */
async function show(p) {
  await p.$eval('#control', (el) => el.scrollIntoView());
  try {
    // Sections above draw their charts as they pass through view and can push this one below the
    // screen again (then it never starts: it starts on first sight), so it is scrolled back until seen.
    await p.waitForFunction(() => {
      const el = document.getElementById('control');
      const box = el.getBoundingClientRect();
      if (box.top > innerHeight || box.bottom < 0) el.scrollIntoView();
      return window.eppo.panels.control.frame() && !window.eppo.panels.control.busy();
    }, null, { timeout: 45000, polling: 100 });
  } catch (e) {
    // Say what the page was doing, so that a run that never started can be told from a slow one.
    const at = await p.evaluate(() => ({
      status: document.getElementById('status').textContent, busy: window.eppo.panels.control.busy(),
      frame: Boolean(window.eppo.panels.control.frame()), scrollY, top: document.getElementById('control').getBoundingClientRect().top,
    }));
    throw new Error(`iteration 0 of the control view did not arrive: ${JSON.stringify(at)}`, { cause: e });
  }
  await frames(p);
}
/** Clicks Step `n` times and waits for the `n` iterations, drawn. */
async function stepTimes(p, n) {
  for (let i = 0; i < n; i++) await p.click('#cc-step');
  await idle(p, n);
  await frames(p);
}
const idle = (p, n, timeout = 30000) => p.waitForFunction((k) => window.eppo.panels.control.history().length === k && !window.eppo.panels.control.busy(), n, { timeout });
/** A heat map's picture (its image) and its CSV's shape. */
const heatOf = (p, id) => p.$eval(`#${id}`, (el) => ({ href: el.querySelector('svg image.heat')?.getAttribute('href'), rows: el.rows.length, cols: el.rows[1].length }));

const web = useBrowser({ title: 'control view figures', figures });

test('pendulum: 3 iterations in the worker update the curve and heat maps; the animation draws', async () => {
  const p = await shown();
  assert.equal(await p.$eval('#fig-cc-curve', (el) => el.dataset.points), '0');
  const value0 = await heatOf(p, 'fig-cc-value');
  const action0 = await heatOf(p, 'fig-cc-action');
  assert.ok(value0.href?.startsWith('data:image/png'), 'the V^w heat map is drawn');
  assert.deepEqual([value0.rows, value0.cols], [41, 41], 'a 40 × 40 heat map of V^w (and its header)');
  assert.deepEqual([action0.rows, action0.cols], [41, 41], 'a 40 × 40 heat map of the mean action');
  assert.ok(await p.$('#fig-cc-value .colorbar') && await p.$('#fig-cc-action .colorbar'), 'both heat maps have a colour bar');
  // The animation: the rod moves between frames (hanging start θ = π, then the policy's torque).
  const a = await p.$eval('#fig-cc-motion svg', (el) => [Number(el.dataset.step), window.eppo.panels.control.framesDrawn]);
  await p.waitForTimeout(600);
  const b = await p.$eval('#fig-cc-motion svg', (el) => [Number(el.dataset.step), window.eppo.panels.control.framesDrawn]);
  assert.ok(b[0] > a[0] && b[1] > a[1], `the animation advances: ${a} → ${b}`);
  assert.equal(await p.evaluate(() => window.eppo.panels.control.frame().rollout.steps[0].state[0]), Math.PI, 'the rollout starts hanging down');
  // Long tasks on the main thread while the worker steps and the page draws each iterate.
  await p.evaluate(() => {
    window.ccLong = [];
    new PerformanceObserver((l) => { for (const e of l.getEntries()) window.ccLong.push(e.duration); }).observe({ type: 'longtask' });
  });
  const t0 = Date.now();
  await stepTimes(p, 3);
  const draws = await p.evaluate(() => {
    const t = performance.now();
    window.eppo.panels.control.redraw();
    return performance.now() - t;
  });
  const long = await p.evaluate(() => window.ccLong);
  figures.push(`pendulum view: one full redraw (2 heat maps of 40 × 40, curve, pendulum) ${draws.toFixed(1)} ms; long tasks while stepping: ${long.length ? long.map((d) => d.toFixed(0)).join(', ') + ' ms' : 'none'}`);
  // (Reported, not asserted: on 2 shared cores wall-clock bounds flake.)
  // The readout's Pendulum-v1 score: the current iterate's, over 100 episodes.
  const score = await p.evaluate(() => window.eppo.panels.control.frame().score);
  assert.equal(score.episodes, 100);
  assert.ok(Number.isFinite(score.mean) && score.mean < 0 && score.std >= 0, JSON.stringify(score));
  assert.equal(await p.$eval('#cc-score-readout', (el) => el.hidden), false, 'the score is shown on the pendulum');
  assert.match(await p.$eval('#cc-score', (el) => el.textContent), /^mean return −[\d.]+ ± [\d.]+ \(sd\) over 100 episodes \(gymnasium's protocol\)$/);
  figures.push(`pendulum: 3 iterations (N = 5000, 100 features) in ${Date.now() - t0} ms; per iteration in the worker ${(await p.evaluate(() => window.eppo.panels.control.stepTimes.map((t) => t.toFixed(0)).join(', ')))} ms`);
  await frames(p);
  assert.equal(await p.textContent('#cc-iteration'), '3');
  assert.equal(await p.$eval('#fig-cc-curve', (el) => el.dataset.points), '3');
  const curve = await p.$eval('#fig-cc-curve path.current', (el) => el.getAttribute('d'));
  assert.equal((curve.match(/[ML]/g) ?? []).length, 3, 'three points on the curve');
  assert.notEqual((await heatOf(p, 'fig-cc-value')).href, value0.href, 'V^w changed');
  assert.notEqual((await heatOf(p, 'fig-cc-action')).href, action0.href, 'the mean action changed');
  // The readout's numbers are the iteration's, and every one has a tip.
  const last = await p.evaluate(() => window.eppo.panels.control.history()[2]);
  assert.equal(last.critic_termination, 'converged');
  const tips = await p.$$eval('#control .readout .term', (els) => els.map((e) => [e.textContent, e.tabIndex, e.dataset.tip?.length ?? 0]));
  assert.ok(tips.length >= 8 && tips.every(([, ti, n]) => ti === 0 && n > 20), `tips on every number: ${JSON.stringify(tips)}`);
  // The explanation shows the live λ and η as MathML.
  await p.waitForTimeout(300); // the explanations follow once the numbers settle
  const rule = await p.$eval('#explain-control .rule', (el) => el.textContent);
  const lam = String(+last.lambda.toPrecision(3)).replace('-', '−');
  assert.ok(rule.includes(lam), `live λ = ${lam} in the rule: ${rule}`);
  assert.ok(await p.$('#explain-control math'), 'MathML');
  await p.screenshot({ path: path.join(SHOTS, 'cc-desktop-1366.png') });
  await p.$eval('#fig-cc-motion', (el) => el.scrollIntoView());
  await p.screenshot({ path: path.join(SHOTS, 'cc-desktop-1366-charts.png') });
  // The heat map's PNG export carries its picture (an image inside the SVG).
  await p.click('#fig-cc-value details.export summary');
  const [dl] = await Promise.all([p.waitForEvent('download'), p.click('#fig-cc-value button[data-x=png]')]);
  const png = fs.readFileSync(await dl.path());
  fs.writeFileSync(path.join(SHOTS, 'cc-export-value.png'), png);
  assert.equal(png.subarray(1, 4).toString(), 'PNG');
  figures.push(`V^w heat map exported as PNG: ${png.length} bytes`);
  assert.ok(png.length > 20000, `the PNG has the picture: ${png.length} bytes`);
  // Export: every plot has its menu and CSV rows.
  for (const id of ['fig-cc-motion', 'fig-cc-curve', 'fig-cc-value', 'fig-cc-action']) {
    assert.ok(await p.$(`#${id} details.export button[data-x=png]`), `${id} exports`);
    assert.ok(await p.$eval(`#${id}`, (el) => el.rows.length > 1), `${id} has CSV rows`);
  }
  await p.close();
});

test('lqr1: J* and K* are drawn, kept curves and the 10-seed band belong to their task', async () => {
  const p = await shown('#ctask=lqr1');
  assert.equal(await p.$eval('#cc-score-readout', (el) => el.hidden), true, 'no Pendulum-v1 score off the pendulum');
  await stepTimes(p, 4);
  const opt = await p.evaluate(() => window.eppo.panels.control.optimum());
  assert.equal(opt.riccati_termination, 'converged');
  assert.ok(opt.optimal_average_reward < 0 && opt.optimal_gain.length === 1);
  // J* line (at J/J* = 1) and the legend naming it; the gain chart with K* dashed.
  const curveText = await p.$eval('#fig-cc-curve svg', (el) => el.textContent);
  assert.match(curveText, /J\* = −0\.01074/);
  const kStarLines = await p.$$eval('#fig-cc-gain svg line[stroke-dasharray="6 4"]', (els) => els.length);
  assert.ok(kStarLines >= 1, 'K* drawn as a dashed line');
  assert.equal(await p.$eval('#fig-cc-gain', (el) => el.hidden), false);
  assert.match(await p.textContent('#cc-kstar'), /−0\.8233/);
  // Every iterate's exact J is no better than J*.
  const h = await p.evaluate(() => window.eppo.panels.control.history().map((it) => it.exact_average_reward_mean));
  assert.ok(h.every((j) => j <= opt.optimal_average_reward + 1e-12), `J ≤ J*: ${h}`);
  assert.equal(await p.$('#fig-cc-value:not([hidden])'), null, 'no pendulum heat maps on LQR');
  await p.click('#cc-keep');
  await set(p, 'alpha-number', '0.5');
  await p.click('#cc-runs');
  await p.waitForFunction(() => window.eppo.panels.control.kept().length === 2 && !window.eppo.panels.control.busy(), null, { timeout: 30000 });
  await frames(p);
  const kept = await p.evaluate(() => window.eppo.panels.control.kept().map((k) => [k.label, k.runs, k.exactMean?.mean.length ?? k.series.length]));
  assert.deepEqual(kept, [['α = 1', 1, 4], ['α = 0.5, 10 seeds', 10, 30]]);
  const bands = await p.$$eval('#fig-cc-curve svg path[fill-opacity]', (els) => els.length);
  assert.equal(bands, 1, 'the 10-seed band is drawn');
  await p.$eval('#fig-cc-motion', (el) => el.scrollIntoView());
  await p.screenshot({ path: path.join(SHOTS, 'cc-lqr1.png'), fullPage: false });
  await p.$eval('#fig-cc-gain', (el) => el.scrollIntoView());
  await p.screenshot({ path: path.join(SHOTS, 'cc-lqr1-gain.png'), fullPage: false });
  // Kept curves belong to their task.
  await set(p, 'cc-task', 'lqr2');
  assert.equal(await p.evaluate(() => window.eppo.panels.control.kept().length), 0);
  await set(p, 'cc-task', 'lqr1');
  assert.equal(await p.evaluate(() => window.eppo.panels.control.kept().length), 2);
  await p.close();
});

test('play and pause from the keyboard; the 10-seed runs can be cancelled', async () => {
  const p = await shown('#ctask=pendulum');
  // Space with focus in the view plays its run (not the grid's) and pauses it.
  await p.focus('#cc-step');
  await p.keyboard.press(' ');
  await p.waitForFunction(() => window.eppo.panels.control.history().length >= 2, null, { timeout: 30000 });
  await p.keyboard.press(' ');
  await p.waitForFunction(() => !window.eppo.panels.control.busy(), null, { timeout: 30000 });
  const paused = await p.evaluate(() => window.eppo.panels.control.history().length);
  assert.equal(await p.textContent('#cc-play'), 'Play');
  await p.waitForTimeout(700);
  assert.equal(await p.evaluate(() => window.eppo.panels.control.history().length), paused, 'paused: no more iterations');
  assert.equal(await p.evaluate(() => window.eppo.panels.grid.history().length), 0, 'the grid run did not move');
  await p.click('#cc-runs');
  await p.waitForFunction(() => document.getElementById('cc-progress').value > 0, null, { timeout: 30000 });
  await p.click('#cc-cancel');
  await frames(p);
  assert.equal(await p.evaluate(() => window.eppo.panels.control.busy()), false);
  assert.equal(await p.evaluate(() => window.eppo.panels.control.kept().length), 0, 'no curve from a cancelled run');
  assert.match(await p.textContent('#status'), /cancelled/);
  await p.close();
});

test('bad settings give a clear message', async () => {
  const p = await shown('#ctask=lqr1');
  await set(p, 'eta-number', '-1');
  assert.match(await p.textContent('#status'), /η must be finite, in \[1e-6, 1e6\]/);
  await set(p, 'cc-samples', '5');
  assert.match(await p.textContent('#status'), /samples N must be an integer in \[10, 1000000\] \(got 5\)/);
  assert.equal(await p.$eval('#cc-samples', (el) => el.getAttribute('aria-invalid')), 'true');
  await set(p, 'cc-epsilon', '50');
  assert.match(await p.textContent('#status'), /ε must be finite, in \[1e-6, 10\]/);
  // Within each range but over the solver's budget: the worker's error, shown in the view.
  await set(p, 'cc-task', 'pendulum');
  await set(p, 'cc-features', '1000');
  await set(p, 'cc-samples', '1000000');
  await p.waitForFunction(() => window.eppo.panels.control.error(), null, { timeout: 20000 });
  const msg = await p.textContent('#cc-error');
  assert.match(msg, /function-approximation batch/);
  assert.match(await p.textContent('#status'), /^Continuous control: /);
  assert.equal(await p.$eval('#status', (el) => el.className), 'error');
  await p.close();
});

test('an iteration whose critic did not converge is marked, says why, and keeps the policy', async () => {
  // α = 100 at η = 1e-6 on lqr2: beside the κ kinks both solvers run out of
  // Newton steps in every iteration; the policy must stay.
  const p = await shown('#ctask=lqr2&alpha=100&ctemp=fixed&eta=0.000001');
  for (let i = 0; i < 2; i++) await p.click('#cc-step');
  await idle(p, 2, 180000); // each solve runs to its caps: about 10 s an iteration natively
  await frames(p);
  const h = await p.evaluate(() => window.eppo.panels.control.history().map((it) => [it.critic_termination, it.policy_updated, it.actor.K[0], it.critic_reason]));
  const failed = h.flatMap(([t], i) => (t === 'converged' ? [] : [i + 1]));
  assert.ok(failed.includes(2), JSON.stringify(h));
  for (const i of failed) {
    assert.equal(h[i - 1][1], false, `iteration ${i} kept the policy`);
    if (i > 1) assert.equal(h[i - 1][2], h[i - 2][2], `the gain did not move at iteration ${i}`);
    assert.match(h[i - 1][3], /^the critic [A-Za-z ]+; its last weights rest on about \d+ of 5000 samples/);
  }
  assert.equal(await p.$eval('#fig-cc-curve', (el) => el.dataset.unconverged), JSON.stringify(failed));
  assert.equal(await p.$$eval('#fig-cc-curve path.unconverged', (els) => els.length), failed.length);
  assert.match(await p.textContent('#status'), /iteration 2: the critic [A-Za-z ]+; its last weights rest on about \d+ of 5000 samples \(\d+ at weight 0\)[^;]*; the policy was kept/);
  assert.equal(await p.$eval('#status', (el) => el.className), 'warn');
  assert.ok(await p.$eval('#cc-newton', (el) => el.classList.contains('bad')));
  await p.close();
});

test('the URL replays the run: task, α, η, iteration, kept curves', async () => {
  const p = await shown('#ctask=lqr1&alpha=0.5&ctemp=fixed&eta=2');
  await stepTimes(p, 3);
  await p.click('#cc-keep');
  await p.click('#share');
  await p.waitForTimeout(300);
  const url = p.url();
  assert.match(url, /#v=2&/);
  assert.match(url, /control\.task=lqr1/);
  assert.match(url, /control\.iteration=3/);
  const before = await p.evaluate(() => window.eppo.panels.control.history().map((it) => [it.eta, it.lambda, it.exact_average_reward_mean]));
  assert.ok(before.every(([eta]) => Math.abs(eta - 2) < 1e-12), `fixed η is the global slider: ${JSON.stringify(before)}`);
  const p2 = await web.browser.newPage({ viewport: { width: 1366, height: 768 } });
  p2.on('pageerror', (e) => problems.push(`pageerror: ${e.message}`));
  await p2.goto(url);
  await p2.waitForFunction(() => window.eppo?.panels?.control, null, { timeout: 20000 });
  await idle(p2, 3);
  await p2.waitForFunction(() => window.eppo.panels.control.kept().length === 1, null, { timeout: 20000 });
  const after = await p2.evaluate(() => window.eppo.panels.control.history().map((it) => [it.eta, it.lambda, it.exact_average_reward_mean]));
  assert.deepEqual(after, before);
  assert.equal(await p2.$eval('#cc-task', (el) => el.value), 'lqr1');
  assert.equal(await p2.$eval('#cc-temp', (el) => el.value), 'fixed');
  await p.close();
  await p2.close();
});

const minTextPx = (p, sel) => p.$$eval(`${sel} svg text`, (els) => {
  let min = Infinity;
  for (const t of els) {
    const r = t.getBoundingClientRect();
    if (!t.textContent.trim() || r.width === 0) continue;
    const m = t.getScreenCTM();
    min = Math.min(min, parseFloat(getComputedStyle(t).fontSize) * Math.hypot(m.a, m.b));
  }
  return min;
});

test('the pendulum slide shows its progress while the run computes, and Space at the end replays the run', async () => {
  const p = await open('#slide=control', { width: 1280, height: 720 });
  // The progress bar is on screen while the worker computes the 30 iterations.
  await p.waitForFunction(() => !document.getElementById('slide-busy').hidden && Number(document.getElementById('slide-progress').value) > 0, null, { timeout: 60000, polling: 50 });
  await p.waitForFunction(() => !window.eppo.panels.control.busy() && window.eppo.panels.control.history().length === 30, null, { timeout: 180000 });
  await p.waitForFunction(() => document.getElementById('slide-busy').hidden, null, { timeout: 5000 });
  await p.keyboard.press(' ');
  // From iteration 0 again, and on to the end.
  await p.waitForFunction(() => window.eppo.panels.control.history().length < 5, null, { timeout: 5000, polling: 20 });
  await p.waitForFunction(() => window.eppo.panels.control.history().length === 30, null, { timeout: 60000 });
  await p.close();
});

test('presenter slide at 1920×1080 and the 390 px phone', async () => {
  const p = await open('#slide=control', { width: 1920, height: 1080 });
  await p.waitForFunction(() => document.getElementById('slide-figs').dataset.slide === 'control' && document.getElementById('slide-figs').dataset.waiting === 'false', null, { timeout: 30000 });
  // The preset plays the swing-up; two iterations are enough for the picture.
  await p.waitForFunction(() => window.eppo.panels.control.history().length >= 2, null, { timeout: 30000 });
  await frames(p);
  const px = await minTextPx(p, '#slide-figs');
  figures.push(`control slide at 1920×1080: min chart text ${px.toFixed(1)} px`);
  assert.ok(px >= 24, `chart text ${px} px`);
  const ov = await p.textContent('#overlay');
  assert.match(ov, /α = 1/);
  assert.match(ov, /ε = 0\.1/);
  await p.waitForTimeout(300); // the explanation follows the numbers once they settle
  await p.screenshot({ path: path.join(SHOTS, 'cc-slide-1920.png') });
  await p.keyboard.press('Escape');
  await p.close();
  const q = await open('#ctask=pendulum', { width: 390, height: 844 });
  await show(q);
  const sw = await q.evaluate(() => document.documentElement.scrollWidth);
  assert.ok(sw <= 390, `page is ${sw} px wide`);
  await q.screenshot({ path: path.join(SHOTS, 'cc-phone-390.png') });
  await q.$eval('#fig-cc-motion', (el) => el.scrollIntoView());
  await q.screenshot({ path: path.join(SHOTS, 'cc-phone-390-charts.png') });
  await q.close();
  assert.deepEqual(problems, []);
});

test('dist/eppo.html from file:// runs the control view', async () => {
  const html = distHtml();
  const p = await web.browser.newPage({ viewport: { width: 1366, height: 768 } });
  const errs = collectProblems(p);
  await p.goto(`file://${html}#ctask=lqr2&ci=2`);
  await p.waitForFunction(() => window.eppo?.panels?.control, null, { timeout: 20000 });
  await idle(p, 2);
  await show(p);
  assert.equal(await p.textContent('#cc-iteration'), '2');
  // The charts draw in the frames after the iteration's numbers.
  await p.waitForSelector('#fig-cc-gain svg', { timeout: 20000 });
  assert.equal(await p.$eval('#fig-cc-gain', (el) => el.hidden), false);
  assert.deepEqual(errs, []);
  await p.close();
});

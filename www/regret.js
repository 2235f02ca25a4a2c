// Regret view (paper Figs. 2 and 3), computed by a pool of Web Workers
// (www/pool.js: the runs of each α split over the cores and folded in run
// order as they finish, bit-identical to one worker).
import { Chart, figure, fmt, PALETTE, stageHeight } from './plot.js';
import { createPool, Cancelled } from './pool.js';
import { newWorker } from './wasm.js';
import { check } from './url.js';

const $ = (id) => document.getElementById(id);

/** The most numbers a CSV export holds (a spreadsheet's size, and a few seconds to write). */
const CSV_CELLS = 4e6;

/** The view's boxes: its `regret` setting, element id. */
const FIELDS = [
  ['alphas', 'regret-alphas'], ['arms', 'regret-arms'], ['runs', 'regret-runs'], ['horizon', 'regret-horizon'],
  ['updateEvery', 'regret-every'], ['eta0', 'regret-eta0'], ['decay', 'regret-decay'], ['noise', 'regret-noise'],
  ['seed', 'regret-seed'], ['at', 'regret-at'],
];

export function createRegret(ctx) {
  const { state, store } = ctx;
  const pool = createPool({ spawn: newWorker });
  const box = $('regret-charts');
  const progress = $('regret-progress');
  const runBtn = $('regret-run'), cancelBtn = $('regret-cancel');
  let curves = []; // {alpha, mean, ci95, ms}
  const panel = { timings: [] };

  function sync() {
    for (const [k, id] of FIELDS) $(id).value = state.regret[k];
    $('regret-ucb').checked = state.regret.ucb;
  }
  for (const [k, id] of FIELDS) {
    $(id).addEventListener('change', () => {
      const r = check(`regret.${k}`, $(id).value);
      if (r.error) { ctx.setStatus(`Regret: ${$(id).closest('label').textContent.trim()} — ${r.error}`, 'error'); sync(); return; }
      if (k !== 'at') stale();
      store.update({ regret: { [k]: r.value } });
    });
  }
  $('regret-ucb').addEventListener('change', () => { stale(); store.update({ regret: { ucb: $('regret-ucb').checked } }); });

  /** The settings no longer match the curves: say so, and the link no longer
   * promises them. */
  function stale() {
    if (!curves.length) return;
    store.record({ regret: { done: false } });
    staleCurves = true;
    drawn = '';
    ctx.setStatus('Regret: the settings changed; the curves shown are from the previous settings (press Run).', 'warn');
  }
  let staleCurves = false;

  panel.run = () => {
    const r = check('regret.alphas', state.regret.alphas, 'α values');
    if (r.error) { ctx.setStatus(`Regret: ${r.error}`, 'error'); return; }
    const alphas = [...new Set(r.value.split(',').map(Number))].sort((a, b) => a - b);
    const config = {
      arms: state.regret.arms, horizon: state.regret.horizon, runs: state.regret.runs, update_every: state.regret.updateEvery,
      eta0: state.regret.eta0, decay: state.regret.decay, noise: state.regret.noise, seed: state.regret.seed,
    };
    if (![config.arms, config.horizon, config.runs, config.update_every, config.seed].every((v) => Number.isInteger(v) && v >= 0)) {
      ctx.setStatus('arms, runs, horizon, update every and seed must be non-negative integers', 'error');
      return;
    }
    const requests = [...alphas.map((alpha) => ({ ...config, alpha })), ...(state.regret.ucb ? [{ ...config, alpha: null }] : [])];
    curves = [];
    staleCurves = false;
    drawn = '';
    panel.timings = [];
    runBtn.disabled = true;
    cancelBtn.disabled = false;
    progress.value = 0;
    ctx.setStatus(`Regret: running ${requests.length} learners × ${config.runs} runs on ${pool.size} worker${pool.size === 1 ? '' : 's'}…`, 'busy');
    const t0 = performance.now();
    const slots = []; // curves in request order, as each is finished
    const finish = () => { runBtn.disabled = false; cancelBtn.disabled = true; };
    const run = ++runId;
    // A previous run's workers stop; idle ones are kept (warm: their wasm is
    // instantiated and compiled to optimised code already).
    if (pool.running) pool.cancel();
    pool.regret(requests, {
      onProgress: (done, total) => { if (run === runId) progress.value = done / total; },
      onCurve: (i, c) => {
        if (run !== runId) return;
        slots[i] = { alpha: requests[i].alpha, mean: c.mean, ci95: c.ci95, ms: performance.now() - t0 };
        curves = slots.filter(Boolean);
        panel.timings.push({ alpha: requests[i].alpha, ms: performance.now() - t0 });
        panel.render();
      },
    }).then(() => {
      if (run !== runId) return;
      finish();
      progress.value = 1;
      store.record({ regret: { done: true } }); // the link now reopens these curves (recomputed, same seed)
      ctx.emit?.('regret-done');
      ctx.setStatus(`Regret: done in ${((performance.now() - t0) / 1000).toFixed(1)} s on ${pool.size} worker${pool.size === 1 ? '' : 's'}.`);
    }, (e) => {
      if (run !== runId || e instanceof Cancelled) return;
      pool.cancel();
      finish();
      ctx.setStatus(`Regret: ${e?.message ?? e}`, 'error');
    });
  };
  let runId = 0;
  runBtn.addEventListener('click', () => panel.run());
  cancelBtn.addEventListener('click', () => {
    runId++;
    pool.cancel();
    runBtn.disabled = false;
    cancelBtn.disabled = true;
    progress.value = 0;
    ctx.setStatus(`Regret: cancelled (${curves.length} curve${curves.length === 1 ? '' : 's'} finished).`);
  });

  const label = (a) => (a === null ? 'UCB1' : `α = ${fmt(a)}`);

  let drawn = '';
  panel.render = () => {
    // On a presenter slide each chart takes the stage's shape (560 units
    // wide keep its text ≥ 24 px at 1920×1080); on the page, 560×320.
    const over = stageHeight('fig-regret', 560, 320);
    const against = stageHeight('fig-regret-alpha', 560, 320);
    // Redraw only when the data or what is shown of it changed.
    const key = JSON.stringify([curves.length, state.regret.at, state.regret.horizon, state.alpha, staleCurves, over, against]);
    if (key === drawn) return;
    drawn = key;
    const size = { width: 560, height: over };
    if (!curves.length) {
      const c = new Chart({ ...size, title: 'Mean pseudo-regret (press Run)', x: { min: 0, max: state.regret.horizon, label: 'step n' }, y: { min: 0, max: 1, label: 'regret Cₙ' } });
      figure(box, 'fig-regret', 'Regret over time with 95% bands').show(c.svg, []);
      return;
    }
    const T = curves[0].mean.length;
    const ymax = Math.max(...curves.map((c) => c.mean[T - 1] + c.ci95[T - 1])) * 1.05 || 1;
    const c = new Chart({ ...size, margin: { r: 96 }, title: `Mean pseudo-regret, 95% bands${staleCurves ? ' (old settings)' : ''}`, x: { min: 1, max: T, label: 'step n' }, y: { min: 0, max: ymax, label: 'regret Cₙ' } });
    // The chart shows every stride-th step and the last (~400 of the T); the CSV, built on export, every step up to CSV_CELLS numbers.
    const stride = Math.max(1, Math.floor(T / 400));
    const idx = [];
    for (let i = 0; i < T; i += stride) idx.push(i);
    if (idx[idx.length - 1] !== T - 1) idx.push(T - 1);
    const sx = idx.map((i) => i + 1);
    const colour = (c2, i) => (c2.alpha === null ? '#000' : PALETTE[i % PALETTE.length]);
    curves.forEach((cv, i) => {
      const m = idx.map((j) => cv.mean[j]), h = idx.map((j) => cv.ci95[j]);
      c.band(sx, m.map((v, j) => v - h[j]), m.map((v, j) => v + h[j]), colour(cv, i));
      c.line(sx.map((x, j) => [x, m[j]]), { color: colour(cv, i), dash: cv.alpha === null ? '6 3' : '' });
    });
    c.legend(curves.map((cv, i) => [label(cv.alpha), colour(cv, i)]));
    const shown = curves; // the curves drawn (`curves` is replaced as more arrive)
    // At most CSV_CELLS numbers: a long horizon exports every k-th step (and the last), its step in the first column.
    const rows = () => {
      const every = Math.ceil((T * (1 + 2 * shown.length)) / CSV_CELLS);
      const steps = Array.from({ length: Math.ceil(T / every) }, (_, j) => Math.min(T, (j + 1) * every));
      return [
        ['step', ...shown.flatMap((cv) => [`mean ${label(cv.alpha)}`, `ci95 ${label(cv.alpha)}`])],
        ...steps.map((n) => [n, ...shown.flatMap((cv) => [cv.mean[n - 1], cv.ci95[n - 1]])]),
      ];
    };
    figure(box, 'fig-regret', 'Regret over time with 95% bands').show(c.svg, rows);

    const at = Math.min(T, Math.max(1, Math.round(state.regret.at))) - 1;
    const pts = curves.filter((cv) => cv.alpha !== null);
    const ucb = curves.find((cv) => cv.alpha === null);
    if (pts.length) {
      const amin = Math.min(...pts.map((p) => p.alpha)), amax = Math.max(...pts.map((p) => p.alpha));
      const top = Math.max(...curves.map((cv) => cv.mean[at] + cv.ci95[at])) * 1.1 || 1;
      const pad = (amax - amin) * 0.05 || 1;
      const r = new Chart({ width: 560, height: against, title: `Regret after ${at + 1} steps against α`, x: { min: amin - pad, max: amax + pad, label: 'α' }, y: { min: 0, max: top, label: `regret C${at + 1}` } });
      r.line(pts.map((p) => [p.alpha, p.mean[at]]), { color: PALETTE[0] });
      for (const p of pts) {
        r.line([[p.alpha, p.mean[at] - p.ci95[at]], [p.alpha, p.mean[at] + p.ci95[at]]], { color: PALETTE[0], width: 1.5 });
        r.point(p.alpha, p.mean[at], { color: PALETTE[0], r: 3.5 });
      }
      if (ucb) r.hline(ucb.mean[at], { label: `UCB1 ${fmt(ucb.mean[at])}` });
      if (state.alpha >= amin - pad && state.alpha <= amax + pad) {
        r.line([[state.alpha, 0], [state.alpha, top]], { color: PALETTE[1], width: 1.5, dash: '3 3' });
        r.text(r.sx(state.alpha) + 4, r.m.t + 12, `current α`, { fill: PALETTE[1] });
      }
      figure(box, 'fig-regret-alpha', 'Regret at a fixed horizon as a function of α').show(r.svg,
        [['alpha', 'mean', 'ci95'], ...curves.map((cv) => [cv.alpha ?? 'UCB1', cv.mean[at], cv.ci95[at]])]);
    }
  };
  panel.curves = () => curves;
  panel.running = () => pool.running;
  panel.sync = sync;
  sync();
  return panel;
}

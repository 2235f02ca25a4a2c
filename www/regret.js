// Regret view (paper Figs. 2 and 3, the field's baselines beside them, and
// Sutton and Barto's testbed), computed by a pool of Web Workers (www/pool.js:
// the runs of each learner split over the cores and folded in run order as
// they finish, bit-identical to one worker).
import { Chart, chartBox, figure, fmt, PALETTE } from './plot.js';
import { createPool, Cancelled } from './pool.js';
import { newWorker } from './wasm.js';
import { check } from './url.js';
import { BASELINES, LEARNERS, PROTOCOLS } from './store.js';

const $ = (id) => document.getElementById(id);

/** The most numbers a CSV export holds (a spreadsheet's size, and a few seconds to write). */
const CSV_CELLS = 4e6;

/** The view's boxes: its `regret` setting, element id. */
const FIELDS = [
  ['alphas', 'regret-alphas'], ['arms', 'regret-arms'], ['runs', 'regret-runs'], ['horizon', 'regret-horizon'],
  ['updateEvery', 'regret-every'], ['eta0', 'regret-eta0'], ['decay', 'regret-decay'], ['noise', 'regret-noise'],
  ['seed', 'regret-seed'], ['at', 'regret-at'], ['ucbC', 'regret-ucbc'], ['epsilons', 'regret-epsilons'], ['tau', 'regret-tau'],
];

/** The learners' names as the charts print them. */
const TITLES = {
  thompson: 'Thompson', 'epsilon-greedy': 'ε-greedy', exp3: 'Exp3', 'tsallis-inf': 'Tsallis-INF', 'kl-ucb': 'KL-UCB', softmax: 'softmax',
};

/** What each measure draws: the curve's field, its scale, the axis and the chart's title. */
const MEASURE = {
  regret: { field: 'mean', scale: 1, axis: 'regret Cₙ', title: 'Mean pseudo-regret, 95% bands' },
  reward: { field: 'average_reward', scale: 1, axis: 'average reward', title: 'Average reward per step' },
  optimal: { field: 'optimal_action', scale: 100, axis: '% optimal action', title: '% of runs pulling a best arm' },
};

export function createRegret(ctx) {
  const { state, store } = ctx;
  const pool = createPool({ spawn: newWorker });
  const box = $('regret-charts');
  const progress = $('regret-progress');
  const runBtn = $('regret-run'), cancelBtn = $('regret-cancel');
  let curves = []; // {alpha (null but for the α learner), label, mean, ci95, average_reward, optimal_action, ms}
  const panel = { timings: [] };

  // One checkbox per baseline, with its one-line explanation.
  const learnerBox = $('regret-learners');
  $('regret-ucb-what').textContent = ` — ${LEARNERS.ucb.describe}`;
  for (const name of BASELINES) {
    const l = LEARNERS[name];
    const label = document.createElement('label');
    const input = document.createElement('input');
    input.type = 'checkbox';
    input.dataset.learner = name;
    const title = document.createElement('b');
    title.textContent = TITLES[name] ?? name;
    const what = document.createElement('span');
    what.textContent = ` — ${l.describe}`;
    label.append(input, ' ', title, what);
    learnerBox.append(label);
    input.addEventListener('change', () => {
      const chosen = [...learnerBox.querySelectorAll('input[data-learner]')].filter((i) => i.checked).map((i) => i.dataset.learner);
      stale();
      store.update({ regret: { learners: chosen.join(',') } });
    });
  }

  function sync() {
    for (const [k, id] of FIELDS) $(id).value = state.regret[k];
    $('regret-ucb').checked = state.regret.ucb;
    $('regret-protocol').value = state.regret.protocol;
    $('regret-measure').value = state.regret.measure;
    const chosen = state.regret.learners.split(',');
    for (const i of learnerBox.querySelectorAll('input[data-learner]')) i.checked = chosen.includes(i.dataset.learner);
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
  // A protocol sets its arms, runs and noise.
  $('regret-protocol').addEventListener('change', () => {
    const r = check('regret.protocol', $('regret-protocol').value);
    if (r.error) { ctx.setStatus(`Regret: ${r.error}`, 'error'); sync(); return; }
    const { arms, runs, noise } = PROTOCOLS[r.value];
    stale();
    store.update({ regret: { protocol: r.value, arms, runs, noise } });
    sync();
  });
  $('regret-measure').addEventListener('change', () => {
    const r = check('regret.measure', $('regret-measure').value);
    if (r.error) { sync(); return; }
    store.update({ regret: { measure: r.value } });
    panel.render();
  });

  /** The learners to run: α per value, UCB, each baseline (ε-greedy once per ε). */
  function learners(alphas) {
    const s = state.regret;
    const out = alphas.map((alpha) => ({ settings: { learner: 'alpha', alpha }, label: `α = ${fmt(alpha)}`, alpha }));
    // UCB1's c is left to its default (√2), whose bonus has UCB1's bits.
    if (s.ucb) out.push(s.ucbC === Math.SQRT2
      ? { settings: { learner: 'ucb', alpha: null }, label: 'UCB1', alpha: null }
      : { settings: { learner: 'ucb', alpha: null, ucb_c: s.ucbC }, label: `UCB c = ${fmt(s.ucbC)}`, alpha: null });
    for (const name of s.learners.split(',').filter(Boolean)) {
      const base = { learner: name, alpha: null };
      if (name === 'epsilon-greedy') {
        for (const e of s.epsilons.split(',').map(Number)) out.push({ settings: { ...base, epsilon: e }, label: `ε-greedy ε = ${fmt(e)}`, alpha: null });
      } else if (name === 'softmax') {
        out.push({ settings: { ...base, tau: s.tau }, label: `softmax τ = ${fmt(s.tau)}`, alpha: null });
      } else {
        out.push({ settings: base, label: TITLES[name] ?? name, alpha: null });
      }
    }
    return out;
  }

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
    const alphas = [...new Set(r.value.split(',').filter(Boolean).map(Number))].sort((a, b) => a - b);
    const config = {
      protocol: state.regret.protocol,
      arms: state.regret.arms, horizon: state.regret.horizon, runs: state.regret.runs, update_every: state.regret.updateEvery,
      eta0: state.regret.eta0, decay: state.regret.decay, noise: state.regret.noise, seed: state.regret.seed,
    };
    const chosen = learners(alphas);
    if (!chosen.length) { ctx.setStatus('Regret: choose a learner (α values, UCB or a baseline)', 'error'); return; }
    if (![config.arms, config.horizon, config.runs, config.update_every, config.seed].every((v) => Number.isInteger(v) && v >= 0)) {
      ctx.setStatus('arms, runs, horizon, update every and seed must be non-negative integers', 'error');
      return;
    }
    const requests = chosen.map((l) => ({ ...config, ...l.settings }));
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
        slots[i] = { alpha: chosen[i].alpha, label: chosen[i].label, ...c, ms: performance.now() - t0 };
        curves = slots.filter(Boolean);
        panel.timings.push({ alpha: chosen[i].alpha, label: chosen[i].label, ms: performance.now() - t0 });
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

  let drawn = '';
  panel.render = () => {
    // On a presenter slide each chart fills the stage; on the page, 560×320.
    const over = chartBox('fig-regret', 560, 320, box);
    const against = chartBox('fig-regret-alpha', 560, 320, box);
    // Redraw only when the data or what is shown of it changed.
    const key = JSON.stringify([curves.length, state.regret.at, state.regret.horizon, state.regret.measure, state.alpha, staleCurves, over, against]);
    if (key === drawn) return;
    drawn = key;
    const size = { width: over.w, height: over.h, scale: over.scale };
    const m = MEASURE[state.regret.measure];
    if (!curves.length) {
      const c = new Chart({ ...size, title: `${m.title} (press Run)`, x: { min: 0, max: state.regret.horizon, label: 'step n' }, y: { min: 0, max: 1, label: m.axis } });
      figure(box, 'fig-regret', 'Regret over time with 95% bands').show(c.svg, []);
      return;
    }
    const T = curves[0].mean.length;
    const values = (cv) => cv[m.field];
    // The range of the average rewards by a loop: a spread of T × curves values would overflow the stack.
    let lo = 0, hi = 1;
    for (const cv of curves) for (const v of values(cv)) { if (v < lo) lo = v; if (v > hi) hi = v; }
    const ymax = state.regret.measure === 'regret'
      ? Math.max(...curves.map((c) => c.mean[T - 1] + c.ci95[T - 1])) * 1.05 || 1
      : state.regret.measure === 'optimal' ? 100 : hi * 1.05;
    const ymin = state.regret.measure === 'reward' ? lo : 0;
    // The legend's margin fits its longest label (about 7 units a character).
    const right = Math.max(96, 24 + 7 * Math.max(...curves.map((cv) => cv.label.length)));
    const c = new Chart({ ...size, margin: { r: right }, title: `${m.title}${staleCurves ? ' (old settings)' : ''}`, x: { min: 1, max: T, label: 'step n' }, y: { min: ymin, max: ymax, label: m.axis } });
    // The chart shows every stride-th step and the last (~400 of the T); the CSV, built on export, every step up to CSV_CELLS numbers.
    const stride = Math.max(1, Math.floor(T / 400));
    const idx = [];
    for (let i = 0; i < T; i += stride) idx.push(i);
    if (idx[idx.length - 1] !== T - 1) idx.push(T - 1);
    const sx = idx.map((i) => i + 1);
    // UCB1 is black and dashed, as in the paper; the baselines are dashed.
    const colour = (c2, i) => (c2.label === 'UCB1' ? '#000' : PALETTE[i % PALETTE.length]);
    curves.forEach((cv, i) => {
      const v = idx.map((j) => values(cv)[j] * m.scale);
      if (state.regret.measure === 'regret') {
        const h = idx.map((j) => cv.ci95[j]);
        c.band(sx, v.map((x, j) => x - h[j]), v.map((x, j) => x + h[j]), colour(cv, i));
      }
      c.line(sx.map((x, j) => [x, v[j]]), { color: colour(cv, i), dash: cv.alpha === null ? '6 3' : '' });
    });
    c.legend(curves.map((cv, i) => [cv.label, colour(cv, i)]));
    const shown = curves; // the curves drawn (`curves` is replaced as more arrive)
    // At most CSV_CELLS numbers: a long horizon exports every k-th step (and the last), its step in the first column.
    const rows = () => {
      const regret = m.field === 'mean';
      const every = Math.ceil((T * (1 + (regret ? 2 : 1) * shown.length)) / CSV_CELLS);
      const steps = Array.from({ length: Math.ceil(T / every) }, (_, j) => Math.min(T, (j + 1) * every));
      const head = (cv) => (regret ? [`mean ${cv.label}`, `ci95 ${cv.label}`] : [`${m.axis} ${cv.label}`]);
      const cells = (cv, n) => (regret ? [cv.mean[n - 1], cv.ci95[n - 1]] : [values(cv)[n - 1] * m.scale]);
      return [
        ['step', ...shown.flatMap(head)],
        ...steps.map((n) => [n, ...shown.flatMap((cv) => cells(cv, n))]),
      ];
    };
    figure(box, 'fig-regret', 'Regret over time with 95% bands').show(c.svg, rows);

    const at = Math.min(T, Math.max(1, Math.round(state.regret.at))) - 1;
    const pts = curves.filter((cv) => cv.alpha !== null);
    const others = curves.map((cv, i) => [cv, i]).filter(([cv]) => cv.alpha === null);
    if (!pts.length) {
      const r = new Chart({ width: against.w, height: against.h, scale: against.scale, title: 'Regret against α: no α values chosen', x: { min: -1, max: 1, label: 'α' }, y: { min: 0, max: 1, label: 'regret' } });
      figure(box, 'fig-regret-alpha', 'Regret at a fixed horizon as a function of α').show(r.svg, []);
    } else {
      const amin = Math.min(...pts.map((p) => p.alpha)), amax = Math.max(...pts.map((p) => p.alpha));
      const top = Math.max(...curves.map((cv) => cv.mean[at] + cv.ci95[at])) * 1.1 || 1;
      const pad = (amax - amin) * 0.05 || 1;
      const r = new Chart({ width: against.w, height: against.h, scale: against.scale, title: `Regret after ${at + 1} steps against α`, x: { min: amin - pad, max: amax + pad, label: 'α' }, y: { min: 0, max: top, label: `regret C${at + 1}` } });
      r.line(pts.map((p) => [p.alpha, p.mean[at]]), { color: PALETTE[0] });
      for (const p of pts) {
        r.line([[p.alpha, p.mean[at] - p.ci95[at]], [p.alpha, p.mean[at] + p.ci95[at]]], { color: PALETTE[0], width: 1.5 });
        r.point(p.alpha, p.mean[at], { color: PALETTE[0], r: 3.5 });
      }
      for (const [cv, i] of others) r.hline(cv.mean[at], { color: colour(cv, i), label: `${cv.label} ${fmt(cv.mean[at])}` });
      if (state.alpha >= amin - pad && state.alpha <= amax + pad) {
        r.line([[state.alpha, 0], [state.alpha, top]], { color: PALETTE[1], width: 1.5, dash: '3 3' });
        r.text(r.sx(state.alpha) + 4, r.m.t + 12, `current α`, { fill: PALETTE[1] });
      }
      figure(box, 'fig-regret-alpha', 'Regret at a fixed horizon as a function of α').show(r.svg,
        [['learner', 'alpha', 'mean', 'ci95'], ...curves.map((cv) => [cv.label, cv.alpha ?? '', cv.mean[at], cv.ci95[at]])]);
    }
  };
  panel.curves = () => curves;
  panel.running = () => pool.running;
  panel.sync = sync;
  sync();
  return panel;
}

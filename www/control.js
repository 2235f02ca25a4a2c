// Continuous-control view (paper §3.3–3.6, Algorithm 1 with function
// approximation): the LQR tasks and the pendulum swing-up, with the page's α
// and (in the fixed-η mode) its η. Every iteration runs in a worker (a FaRun
// handle living there, www/worker.js's FA_* jobs, stepped by
// www/stepped-run.js): this view draws what comes back — the learning curve, for
// LQR each iterate's exact J against J* and its gain against K*, for the
// pendulum the heat maps of V^w and of the mean action over (θ, θ̇), and the
// mean policy's rollout, animated with requestAnimationFrame; on the pendulum
// the mean policy's score on gymnasium's Pendulum-v1 protocol.
import { Chart, chartBox, figure, fmt, PALETTE, svgEl, colorBar, heat, onStage } from './plot.js';
import { CC_TASKS, PENDULUM } from './store.js';
import { check } from './url.js';
import { createJobs } from './jobs.js';
import { nextFrame } from './dom.js';
import { JOB, REPLY } from './protocol.js';
import { bindButtons, createSteppedRun, playButton, runStatus } from './stepped-run.js';
import { createPendulumChart } from './pendulum.js';
import { UNCONVERGED } from './grid.js';

const $ = (id) => document.getElementById(id);
/** Cells per side of the pendulum's heat maps. */
export const GRID_N = 40;
/** Episodes of the pendulum's Pendulum-v1 score (100 × 200 steps: a few ms per iterate in the worker). */
export const SCORE_N = 100;
/** Seeds of the "Runs over 10 seeds" button. */
export const CC_RUNS = 10;
const TASK_NAME = { pendulum: 'pendulum swing-up', lqr1: 'LQR 1-D', lqr2: 'LQR 2-D' };
/** The view's number fields: its `control` setting, element id. */
const NUMBERS = [['epsilon', 'cc-epsilon'], ['samples', 'cc-samples'], ['features', 'cc-features'], ['seed', 'cc-seed'], ['iterations', 'cc-iterations']];

/** Why an iteration kept the old policy ('' when it updated it): the
 * critic's dual or the actor's fit did not converge. */
export function policyKept(it) {
  if (it.critic_termination !== 'converged') {
    return typeof it.critic_reason === 'string' ? it.critic_reason
      : `the critic's dual stopped without converging (${String(it.critic_termination).replace(/_/g, ' ')})`;
  }
  if (it.policy_updated === false) return `the policy fit did not converge (${String(it.actor_fit?.termination ?? 'no fit').replace(/_/g, ' ')})`;
  return '';
}

export function createControl(ctx) {
  const { state, store } = ctx;
  const box = $('cc-charts');
  const jobs = createJobs();
  // Kept curves: {task, label, settings, iterations, runs, series, batch?, exactMean?, unconvergedTotal}.
  let kept = [];
  let keptPending = 0;
  let pend = null; // the pendulum chart (animated)

  /** The solver's settings for the current state (α, the temperature, the task's numbers). */
  function settings(alpha = state.alpha) {
    const t = CC_TASKS[state.control.task];
    const temperature = state.control.temperature === 'fixed'
      ? { fixed: { eta: state.eta } }
      : { trust_region: { epsilon: state.control.epsilon, decay: t.decay, epsilon_min: Math.min(t.epsilonMin, state.control.epsilon) } };
    const s = { task: state.control.task, alpha, temperature, samples: state.control.samples, seed: state.control.seed, iterations: state.control.iterations, runs: 1 };
    if (state.control.task === 'pendulum') s.features = state.control.features;
    return s;
  }
  /** What the frames depend on (the iteration count only bounds them). */
  const keyOf = (s) => JSON.stringify({ ...s, iterations: 0 });
  const gridN = () => (state.control.task === 'pendulum' ? GRID_N : 0);
  const scoreN = () => (state.control.task === 'pendulum' ? SCORE_N : 0);
  const iterations = () => state.control.iterations;
  const isLqr = () => state.control.task !== 'pendulum';
  const say = runStatus(ctx.setStatus);
  // A frame is what the worker sent of an iterate ({it, rollout, grid, score}); iteration 0's is STARTED's, with the LQR optimum.
  const run = createSteppedRun({
    start: () => ({ job: JOB.FA_START, settings: settings(), gridN: gridN(), scoreN: scoreN() }),
    stepTo: (to) => ({ job: JOB.FA_TO, to, gridN: gridN(), scoreN: scoreN() }),
    limit: iterations,
    keep: ({ it, rollout, grid, score }) => ({ it, rollout, grid, score }),
    initial: true,
    onChange: () => later(),
    onPlaying: playButton($('cc-play')),
    onError: (message) => say.failed(`Continuous control: ${message}`),
    rerender: () => panel.render(),
  });
  const panel = { get stepTimes() { return run.stepTimes; }, framesDrawn: 0 };
  const done = () => run.history.length; // iterations computed
  /** The frame after `n` iterations (null before the worker sent it). */
  const frameAt = (n) => (n === 0 ? run.started : run.history[n - 1]) ?? null;
  /** LQR: {optimal_average_reward, optimal_gain}. */
  const optimum = () => run.started?.optimum ?? null;

  function sync() {
    $('cc-task').value = state.control.task;
    $('cc-temp').value = state.control.temperature;
    for (const [k, id] of NUMBERS) $(id).value = state.control[k];
    $('cc-epsilon').disabled = state.control.temperature !== 'tr';
    $('cc-features').disabled = state.control.task !== 'pendulum';
  }

  // On a slide, Space at the end replays the computed run from iteration 0,
  // one iteration per REPLAY_MS (the worker's play shows them all at once).
  const REPLAY_MS = 150;
  let replaying = 0;
  function stopReplay() {
    clearInterval(replaying);
    replaying = 0;
  }
  /** The settings changed: a new run, replayed to iteration `n`. */
  function restart(n) {
    stopReplay();
    run.restart(keyOf(settings()), n);
    draw();
  }

  panel.togglePlay = () => {
    if (replaying) {
      stopReplay();
      return;
    }
    if (run.shown() >= iterations() && ctx.presenting?.().startsWith('control')) {
      run.rewind();
      draw();
      replaying = setInterval(() => {
        if (!run.step()) stopReplay();
        draw();
      }, REPLAY_MS);
      return;
    }
    if (!run.playing && run.shown() >= iterations()) {
      ctx.setStatus(`Continuous control: at the last iteration (${iterations()}); raise the iteration count to go on, or Reset.`);
      return;
    }
    run.play(!run.playing);
    draw();
  };
  panel.stepOnce = () => {
    run.step();
    draw();
  };
  panel.playing = () => run.playing;
  /** Back to the initial policy: a fresh run (the same settings give the same iterations). */
  panel.reset = () => {
    run.play(false);
    restart(0);
  };
  panel.cancel = () => {
    if (!run.computing() && !keptPending) return;
    run.cancel();
    jobs.cancel();
    keptPending = 0;
    $('cc-progress').value = 0;
    draw();
    ctx.setStatus(`Continuous control: cancelled at iteration ${done()}.`);
  };
  panel.busy = () => run.computing() || keptPending > 0;
  /** The share of the asked-for iterations computed (the slide's progress bar). */
  panel.progress = () => Math.min(1, run.history.length / Math.max(1, iterations()));
  panel.history = () => run.history.slice(0, run.shown()).map((f) => f.it);
  panel.frame = () => frameAt(run.shown());
  panel.optimum = optimum;
  panel.kept = () => kept.filter((k) => k.task === state.control.task);
  panel.error = () => run.error;

  $('cc-task').addEventListener('change', () => {
    const task = $('cc-task').value;
    store.update({ control: { task, ...CC_TASKS[task].settings, iteration: 0 } });
    sync();
  });
  $('cc-temp').addEventListener('change', () => { store.update({ control: { temperature: $('cc-temp').value } }); sync(); });
  for (const [k, id] of NUMBERS) {
    $(id).addEventListener('change', () => {
      const r = check(`control.${k}`, $(id).value, $(id).closest('label').firstChild.textContent.trim());
      if (r.error) {
        ctx.setStatus(`Continuous control: ${r.error} (got ${$(id).value.trim().slice(0, 24) || 'nothing'}).`, 'error');
        $(id).setAttribute('aria-invalid', 'true');
        say.forget();
        return;
      }
      $(id).removeAttribute('aria-invalid');
      store.update({ control: { [k]: r.value } });
    });
  }
  bindButtons(panel, { play: $('cc-play'), step: $('cc-step'), reset: $('cc-reset'), cancel: $('cc-cancel') });
  $('cc-keep').addEventListener('click', () => {
    const h = panel.history();
    if (!h.length) return;
    const label = `α = ${fmt(state.alpha)}${state.control.temperature === 'fixed' ? `, η = ${fmt(state.eta)}` : ''}`;
    kept = kept.filter((k) => !(k.task === state.control.task && k.label === label && k.runs === 1));
    kept.push({
      task: state.control.task, label, settings: settings(), iterations: h.length, runs: 1,
      series: h.map((it) => ({ batch: it.batch_average_reward, exact: it.exact_average_reward ?? null, exactMean: it.exact_average_reward_mean ?? null, converged: !policyKept(it) })),
    });
    saveKept();
    draw();
  });
  $('cc-clear').addEventListener('click', () => { kept = kept.filter((k) => k.task !== state.control.task); saveKept(); draw(); });
  $('cc-runs').addEventListener('click', () => {
    computeCurves([{ settings: settings(), iterations: state.control.iterations, runs: CC_RUNS, label: `α = ${fmt(state.alpha)}, ${CC_RUNS} seeds` }],
      `${CC_RUNS} runs of ${TASK_NAME[state.control.task]} at α = ${fmt(state.alpha)} in a worker`);
  });

  function saveKept() {
    store.record({ control: { kept: kept.length ? JSON.stringify(kept.map((k) => ({ l: k.label, s: k.settings, n: k.iterations, r: k.runs }))) : '' } });
  }

  /** Computes curves `[{settings, iterations, runs, label}]` in a worker and keeps them. */
  function computeCurves(list, message) {
    keptPending = list.length;
    $('cc-progress').value = 0;
    ctx.setStatus(`${message}…`, 'busy');
    const t0 = performance.now();
    draw();
    jobs.start({ job: JOB.FA_CURVES, items: list.map((c, i) => ({ key: i, settings: c.settings, iterations: c.iterations, runs: c.runs })) }, (m) => {
      if (m.type === REPLY.PROGRESS) {
        $('cc-progress').value = m.done / m.total;
        ctx.setStatus(`${message}: ${m.done} of ${m.total} iterations…`, 'busy');
      } else if (m.type === REPLY.FA_CURVE) {
        const c = list[m.key];
        kept = kept.filter((k) => !(k.task === c.settings.task && k.label === c.label));
        kept.push({ task: c.settings.task, label: c.label, settings: c.settings, iterations: c.iterations, runs: c.runs, ...m.curve });
        keptPending--;
        saveKept();
        draw();
      } else if (m.type === REPLY.DONE) {
        keptPending = 0;
        panel.lastCurvesMs = performance.now() - t0;
        const bad = kept.filter((k) => k.unconvergedTotal).map((k) => `${k.label}: ${k.unconvergedTotal} iterations whose solve did not converge`);
        ctx.setStatus(`${message}: done in ${(panel.lastCurvesMs / 1000).toFixed(1)} s.${bad.length ? ` ${bad.join('; ')} (those iterations kept the old policy).` : ''}`, bad.length ? 'warn' : 'info');
        draw();
        ctx.emit?.('cc-curves-done');
      } else if (m.type === REPLY.ERROR) {
        keptPending = 0;
        ctx.setStatus(`Continuous control runs: ${m.message}`, 'error');
        draw();
      }
    });
  }
  panel.restoreKept = () => {
    if (!state.control.kept) return;
    let list;
    try { list = JSON.parse(state.control.kept); } catch { ctx.setStatus('The link\'s kept control curves are unreadable; skipped.', 'error'); return; }
    if (!Array.isArray(list) || !list.length) return;
    computeCurves(list.map((k) => ({ settings: k.s, iterations: k.n, runs: k.r, label: k.l })), `Recomputing ${list.length} kept control curve${list.length === 1 ? '' : 's'} from the link`);
  };

  // ---- drawing ----

  /** On the presenter's control slides the charts take the box of a figure
   * on the stage (two side by side, or stacked on a 4:3 screen; both the same
   * size), in units of `chartBox`'s stage scale. */
  function stageBox() {
    const id = ['fig-cc-motion', 'fig-cc-value'].find(onStage);
    if (!id) return null;
    const b = chartBox(id, 0, 0, box);
    return b.w >= 150 && b.h >= 150 ? b : null; // a stage not laid out yet: the page's sizes
  }

  /** A legend under the plot (never over data): rows of [name, colour, dash]. */
  function legendBelow(c, entries, top) {
    const g = svgEl('g', { class: 'legend' }, c.svg);
    const perRow = legendPerRow(entries, c.w);
    entries.forEach(([name, color, dash = ''], i) => {
      const x = 10 + (i % perRow) * ((c.w - 20) / perRow), y = top + 16 * Math.floor(i / perRow);
      svgEl('line', { x1: x, x2: x + 18, y1: y, y2: y, stroke: color, 'stroke-width': 3, 'stroke-dasharray': dash }, g);
      svgEl('text', { x: x + 22, y: y + 4, fill: '#222' }, g).textContent = name;
    });
  }
  /** Legend columns: as many as the longest name allows (12-unit text, ≈ 6.6 units a character). */
  const legendPerRow = (entries, w) => Math.max(1, Math.floor((w - 20) / (30 + 6.6 * Math.max(...entries.map((e) => e[0].length)))));
  const legendRows = (entries, w) => Math.ceil(entries.length / legendPerRow(entries, w));
  const colour = (i) => PALETTE[(i + 1) % PALETTE.length];

  /** The learning curve: pendulum, the batch's average reward; LQR, the exact J of each iterate over J* (log scale). */
  function drawCurve(size) {
    const h = panel.history();
    const mine = panel.kept();
    const lqr = isLqr() && optimum();
    const jStar = optimum()?.optimal_average_reward;
    // LQR: log10(J/J*) ≥ 0 (J* is the best average reward, J ≤ J* < 0); 0 is optimal.
    const ratio = (j) => (j == null || !Number.isFinite(j) ? NaN : Math.log10(Math.max(1, j / jStar)));
    const value = (x) => (lqr ? ratio(x.exactMean) : x.batch);
    const cur = h.map((it) => (lqr ? ratio(it.exact_average_reward_mean) : it.batch_average_reward));
    const curNoise = lqr ? h.map((it) => ratio(it.exact_average_reward)) : [];
    const bandOf = (k) => {
      const b = lqr ? k.exactMean : k.batch;
      if (!b) return null;
      const lo = b.mean.map((m, i) => (m == null ? NaN : m - b.ci95[i]));
      const hi = b.mean.map((m, i) => (m == null ? NaN : m + b.ci95[i]));
      // The exact J's band is cut at J*: no policy does better.
      return lqr ? { mean: b.mean.map(ratio), lo: hi.map((v) => ratio(Math.min(jStar, v))), hi: lo.map(ratio) } : { mean: b.mean, lo, hi };
    };
    const keptLines = mine.map((k) => {
      const band = k.runs > 1 ? bandOf(k) : null;
      return { k, band, mean: band ? band.mean : k.series.map(value) };
    });
    const all = [...cur, ...curNoise, ...keptLines.flatMap((l) => [...l.mean, ...(l.band ? [...l.band.lo, ...l.band.hi] : [])])].filter(Number.isFinite);
    let lo = lqr ? 0 : Math.min(...all, 0), hi = Math.max(...all, lqr ? 1 : 0);
    if (!all.length) { lo = lqr ? 0 : -10; hi = lqr ? 1 : 0; }
    const pad = (hi - lo) * 0.06 || 1;
    const n = Math.max(state.control.iterations, ...mine.map((k) => k.iterations));
    const entries = [];
    if (cur.length) entries.push([`α = ${fmt(state.alpha)} (this run${lqr ? ', mean policy' : ''})`, PALETTE[0]]);
    if (lqr && cur.length) entries.push(['this run with its exploration noise', PALETTE[0], '5 3']);
    keptLines.forEach((l, i) => entries.push([l.k.label, colour(i)]));
    if (lqr) entries.push([`J* = ${fmt(jStar, 4)} (Riccati)`, '#000', '6 4']);
    const bad = [];
    h.forEach((it, j) => { if (policyKept(it)) bad.push(j + 1); });
    if (bad.length) entries.push(['× not converged (policy kept)', UNCONVERGED]);
    const { w: W, scale } = size ?? chartBox('fig-cc-curve', 620, 0, box);
    const rows = legendRows(entries, W);
    const H = size?.h ?? 300 + 16 * rows;
    const title = lqr ? 'Exact J / J* per iteration (log scale)' : 'Batch average reward per iteration';
    const c = new Chart({
      width: W, height: H, scale, title, margin: { b: 50 + 16 * rows, l: 58, r: 14 },
      x: { min: 0, max: n, label: 'iteration' },
      y: lqr ? { min: 0, max: hi + pad, label: 'J / J*', ticks: decades(hi + pad), tickFormat: (t) => fmt(10 ** t) }
        : { min: lo - pad, max: hi + pad, label: 'average reward' },
    });
    if (lqr) c.hline(0, { color: '#000', label: 'J*' });
    keptLines.forEach((l, i) => {
      const xs = l.mean.map((_, j) => j + 1);
      if (l.band) c.band(xs, l.band.lo, l.band.hi, colour(i));
      c.line(xs.map((x, j) => [x, l.mean[j]]), { color: colour(i), width: 2.2 });
      l.k.series?.forEach((s, j) => { if (!s.converged && l.k.runs === 1) c.cross(j + 1, l.mean[j], { color: UNCONVERGED }); });
    });
    if (lqr) c.line(curNoise.map((v, j) => [j + 1, v]), { color: PALETTE[0], width: 2, dash: '5 3' });
    c.line(cur.map((v, j) => [j + 1, v]), { color: PALETTE[0], width: 3, cls: 'current' });
    for (const j of bad) c.cross(j, cur[j - 1], { color: UNCONVERGED, cls: 'unconverged' });
    legendBelow(c, entries, H - 50 - 16 * rows + 36);
    const csv = [['iteration', 'batch_average_reward', 'exact_average_reward', 'exact_average_reward_mean', 'critic_termination',
      ...mine.flatMap((k) => (k.runs > 1 ? [`${k.label} mean`, `${k.label} ci95`] : [k.label]))]];
    for (let i = 0; i < n; i++) {
      const it = h[i];
      csv.push([i + 1, it?.batch_average_reward ?? '', it?.exact_average_reward ?? '', it?.exact_average_reward_mean ?? '', it?.critic_termination ?? '',
        ...mine.flatMap((k) => {
          const b = isLqr() ? k.exactMean : k.batch;
          if (k.runs > 1) return [b?.mean[i] ?? '', b?.ci95[i] ?? ''];
          const s = k.series[i];
          return [s ? (isLqr() ? s.exactMean : s.batch) ?? '' : ''];
        })]);
    }
    if (lqr) csv.push(['J*', jStar]);
    const f = figure(box, 'fig-cc-curve', lqr
      ? 'Exact average reward of each iterate (Lyapunov equation) over the optimum J* (Riccati equation): 1 is optimal. Solid: the mean policy; dashed: with its exploration noise; bands: 95% over seeds, cut at J*.'
      : 'The batch\'s mean reward per iteration (sampled under the policy before the update); bands: 95% over seeds; × an iteration whose critic did not converge (the policy was kept).');
    f.element.hidden = false;
    f.show(c.svg, csv);
    f.element.dataset.unconverged = JSON.stringify(bad);
    f.element.dataset.points = String(cur.filter(Number.isFinite).length);
  }

  /** Integer decades 0..top for a log10 axis. */
  function decades(top) {
    const n = Math.max(1, Math.ceil(top));
    const step = Math.ceil(n / 5);
    const out = [];
    for (let t = 0; t <= top + 1e-9; t += step) out.push(t);
    return out;
  }

  /** LQR: every entry of the gain K (u = Kx + k) per iteration, against K* (dashed). */
  function drawGain() {
    const f = figure(box, 'fig-cc-gain', 'The actor\'s gain K per iteration (u = Kx + k + noise); dashed: the optimal gain K* of the Riccati equation.');
    if (!isLqr() || !optimum()) { f.element.hidden = true; return; }
    f.element.hidden = false;
    const h = panel.history();
    const kStar = optimum().optimal_gain;
    const ks = h.map((it) => it.actor.K);
    const series = kStar.map((_, e) => ks.map((k, j) => [j + 1, k[e]]));
    const vals = [...kStar, ...series.flatMap((s) => s.map((p) => p[1]))].filter(Number.isFinite);
    const lo = Math.min(...vals, 0), hi = Math.max(...vals, 0);
    const pad = (hi - lo) * 0.08 || 0.5;
    const entries = kStar.flatMap((k, e) => [[`K${kStar.length > 1 ? `[${e + 1}]` : ''} (this run)`, PALETTE[e]], [`K*${kStar.length > 1 ? `[${e + 1}]` : ''} = ${fmt(k, 4)}`, PALETTE[e], '6 4']]);
    const { w: W, scale } = chartBox('fig-cc-gain', 620, 0, box);
    const rows = legendRows(entries, W);
    const H = 280 + 16 * rows;
    const c = new Chart({ width: W, height: H, scale, title: 'Gain K per iteration against K*', margin: { b: 50 + 16 * rows, l: 58 },
      x: { min: 0, max: state.control.iterations, label: 'iteration' }, y: { min: lo - pad, max: hi + pad, label: 'gain' } });
    kStar.forEach((k, e) => {
      c.hline(k, { color: PALETTE[e] });
      c.line(series[e], { color: PALETTE[e], width: 2.5 });
    });
    legendBelow(c, entries, H - 50 - 16 * rows + 36);
    const csv = [['iteration', ...kStar.map((_, e) => `K${e + 1}`), ...kStar.map((_, e) => `Kstar${e + 1}`)]];
    ks.forEach((k, j) => csv.push([j + 1, ...k, ...kStar]));
    f.show(c.svg, csv);
  }

  /** The mean policy's rollout: the pendulum animated; LQR x(t) and u(t). */
  function drawMotion(size) {
    const fr = frameAt(run.shown());
    const cap = isLqr()
      ? 'The current mean policy (no exploration noise) from x = (1, …, 1), without process noise: states and actions per step.'
      : `The current mean policy from hanging down (θ = π, θ̇ = 0), 200 steps of ${fmt(PENDULUM.dt)} s, replayed in real time. Red arc: the torque acting (its sweep is |u|/${fmt(PENDULUM.maxTorque)} of the largest; clipped to ±${fmt(PENDULUM.maxTorque)}); green tick: upright, the goal.`;
    const f = figure(box, 'fig-cc-motion', cap);
    f.element.hidden = false;
    if (!fr) return;
    const steps = fr.rollout.steps;
    const csv = [['step', ...steps[0].state.map((_, i) => (isLqr() ? `x${i + 1}` : ['theta', 'theta_dot'][i])), ...steps[0].action.map((_, i) => `u${i + 1}`), 'reward'],
      ...steps.map((s, i) => [i, ...s.state, ...s.action, s.reward])];
    if (!isLqr()) {
      const { w, scale } = size ?? chartBox('fig-cc-motion', 300, 300, box);
      const px = size ? Math.min(size.w, size.h) : w;
      if (!pend || pend.size !== px || pend.scale !== scale) {
        pend = createPendulumChart({ size: px, scale, title: '' });
        Object.assign(pend, { size: px, scale });
        pend.rollout = null;
      }
      if (pend.rollout !== fr.rollout) { pend.set(fr.rollout); pend.rollout = fr.rollout; }
      if (f.element.querySelector('svg') !== pend.svg) f.show(pend.svg, csv);
      else f.element.rows = csv;
      f.element.dataset.iteration = String(run.shown());
      animate();
      return;
    }
    const T = steps.length;
    const dims = steps[0].state.length;
    const vals = steps.flatMap((s) => [...s.state, ...s.action]);
    const lo = Math.min(...vals), hi = Math.max(...vals);
    const pad = (hi - lo) * 0.08 || 0.5;
    const { w: W, scale } = size ?? chartBox('fig-cc-motion', 620, 0, box);
    const entries = [...steps[0].state.map((_, i) => [`x${dims > 1 ? i + 1 : ''}`, PALETTE[i]]), ...steps[0].action.map((_, i) => [`u${steps[0].action.length > 1 ? i + 1 : ''}`, PALETTE[4 + i], '5 3'])];
    const rows = legendRows(entries, W);
    const H = size?.h ?? 240 + 16 * rows;
    const c = new Chart({ width: W, height: H, scale, title: `Rollout of the mean policy, iteration ${run.shown()}`, margin: { b: 50 + 16 * rows, l: 58 },
      x: { min: 0, max: T, label: 'step' }, y: { min: lo - pad, max: hi + pad, label: 'state, action' } });
    for (let i = 0; i < dims; i++) c.line(steps.map((s, t) => [t, s.state[i]]), { color: PALETTE[i], width: 2.5 });
    steps[0].action.forEach((_, i) => c.line(steps.map((s, t) => [t, s.action[i]]), { color: PALETTE[4 + i], width: 2, dash: '5 3' }));
    legendBelow(c, entries, H - 50 - 16 * rows + 36);
    f.show(c.svg, csv);
  }

  /** A heat map over (θ, θ̇) of `values` (row i is θ̇_i), with the rollout's path drawn on it. */
  function heatMap(id, grid, values, { title, label, lo, hi, clipNote, caption }, size) {
    const n = grid.theta.length;
    const ml = 58, mt = 30, barW = 96;
    // On a slide (or a phone) the map shrinks in units so that its text stays large on screen.
    const { w, h, scale } = size ?? chartBox(id, ml + 7 * n + barW, Infinity, box);
    const cell = Math.max(3, Math.min(7, (w - ml - barW) / n, (h - mt - 44) / n));
    const W = ml + n * cell + barW, H = mt + n * cell + 44;
    const c = new Chart({ width: W, height: H, scale, title, x: { min: -Math.PI, max: Math.PI, label: 'θ, rad (0 upright, ±π hanging)', ticks: [-3, -2, -1, 0, 1, 2, 3] },
      y: { min: grid.theta_dot[0], max: grid.theta_dot[n - 1], label: 'θ̇, rad/s', ticks: [-8, -4, 0, 4, 8] }, margin: { l: ml, r: barW, t: mt, b: 44 } });
    const g = c.layer();
    const mid = (hi + lo) / 2, half = (hi - lo) / 2 || 1;
    // One pixel per grid point, drawn as an image (n² SVG rects cost the
    // main thread a long style and paint); cells centred on the grid's points.
    const dx = (c.sx(grid.theta[1]) - c.sx(grid.theta[0])), dy = (c.sy(grid.theta_dot[0]) - c.sy(grid.theta_dot[1]));
    const canvas = document.createElement('canvas');
    canvas.width = canvas.height = n;
    const g2 = canvas.getContext('2d');
    const img = g2.createImageData(n, n);
    for (let i = 0; i < n; i++) {
      for (let j = 0; j < n; j++) {
        const [r, gg, b] = heat((values[i * n + j] - mid) / half).match(/\d+/g).map(Number);
        const o = 4 * ((n - 1 - i) * n + j); // the image's top row is the largest θ̇
        img.data[o] = r; img.data[o + 1] = gg; img.data[o + 2] = b; img.data[o + 3] = 255;
      }
    }
    g2.putImageData(img, 0, 0);
    svgEl('image', {
      href: canvas.toDataURL('image/png'), x: (c.sx(grid.theta[0]) - dx / 2).toFixed(2), y: (c.sy(grid.theta_dot[n - 1]) - dy / 2).toFixed(2),
      width: (n * dx).toFixed(2), height: (n * dy).toFixed(2), preserveAspectRatio: 'none', 'image-rendering': 'pixelated', class: 'heat',
    }, g);
    // The rollout's path (θ wrapped to [−π, π); the line breaks where it wraps).
    const fr = frameAt(run.shown());
    if (fr) {
      let d = '', prev = null;
      for (const s of fr.rollout.steps) {
        const th = Math.atan2(Math.sin(s.state[0]), Math.cos(s.state[0]));
        const dot = s.state[1];
        d += `${prev !== null && Math.abs(th - prev) > Math.PI ? 'M' : d ? 'L' : 'M'}${c.sx(th).toFixed(1)},${c.sy(dot).toFixed(1)}`;
        prev = th;
      }
      svgEl('path', { d, fill: 'none', stroke: '#111', 'stroke-width': 1.6, 'stroke-opacity': 0.85, class: 'path' }, g);
    }
    colorBar(c, { x: W - barW + 10, y: mt + 4, h: n * cell - 8, lo, hi, label });
    // Under the colour bar, level with the tick labels (the axis label below may spill into this column).
    if (clipNote) clipNote.forEach((line, i) => c.text(W - barW + 6, mt + n * cell + 16 + 14 * i, line));
    const csv = [['theta_dot \\ theta', ...grid.theta]];
    for (let i = 0; i < n; i++) csv.push([grid.theta_dot[i], ...values.slice(i * n, (i + 1) * n)]);
    const f = figure(box, id, caption);
    f.element.hidden = false;
    f.show(c.svg, csv);
  }

  function drawHeat(size) {
    const fr = frameAt(run.shown());
    for (const id of ['fig-cc-value', 'fig-cc-action']) { const e = $(id); if (e) e.hidden = isLqr() || !fr?.grid; }
    if (isLqr() || !fr?.grid) return;
    const g = fr.grid;
    const vlo = Math.min(...g.value), vhi = Math.max(...g.value);
    heatMap('fig-cc-value', g, g.value, {
      title: `Critic Vʷ(θ, θ̇), iteration ${run.shown()}`, label: 'Vʷ', lo: vlo, hi: vhi,
      caption: 'The critic Vʷ(s) = wᵀφ(s) on a 40 × 40 grid over (θ, θ̇) (colour bar); black: the rollout\'s path from hanging down. Vʷ is defined up to a constant.',
    }, size);
    const top = PENDULUM.maxTorque;
    const clipped = g.mean_action.map((u) => Math.max(-top, Math.min(top, u)));
    const over = g.mean_action.filter((u) => Math.abs(u) > top).length;
    heatMap('fig-cc-action', g, clipped, {
      title: `Mean action Kψ(s) + k, iteration ${run.shown()}`, label: 'u', lo: -top, hi: top,
      clipNote: over ? [`${over} cells`, 'clipped'] : null,
      caption: `The policy's mean torque over (θ, θ̇); the colour bar is the torque limit ±${fmt(top)} (the dynamics clip the action there${over ? `; ${over} of ${g.mean_action.length} cells ask for more` : ''}).`,
    }, size);
  }

  let raf = 0;
  /** The pendulum's animation: one rAF loop while the view is shown. */
  const still = window.matchMedia?.('(prefers-reduced-motion: reduce)');
  function animate() {
    if (raf) return;
    if (still?.matches) { pend?.still(Math.max(0, (frameAt(run.shown())?.rollout.steps.length ?? 1) - 1)); return; }
    const tick = (now) => {
      raf = 0;
      if (!pend || isLqr() || !ctx.shows('control') || document.hidden) return;
      if (!document.getElementById('fig-cc-motion')?.contains(pend.svg)) return;
      pend.frame(now);
      panel.framesDrawn++;
      raf = requestAnimationFrame(tick);
    };
    raf = requestAnimationFrame(tick);
  }

  function readout() {
    const h = panel.history();
    const last = h[h.length - 1];
    const set = (id, v) => { $(id).textContent = v; };
    set('cc-iteration', run.shown());
    set('cc-eta', last ? fmt(last.eta) : '–');
    set('cc-lambda', last ? fmt(last.lambda, 4) : '–');
    set('cc-div', last ? fmt(last.divergence, 3) : '–');
    set('cc-ess', last ? fmt(last.effective_sample_size, 4) : '–');
    set('cc-clamped', last ? String(last.clamped) : '–');
    set('cc-newton', last ? `${last.critic_newton_steps}${policyKept(last) ? ` (${policyKept(last)}; policy kept)` : ''}` : '–');
    $('cc-newton').classList.toggle('bad', !!last && !!policyKept(last));
    set('cc-batch', last ? fmt(last.batch_average_reward, 4) : '–');
    const lqr = isLqr() && optimum();
    $('cc-lqr-readout').hidden = !lqr;
    if (lqr) {
      const j = last?.exact_average_reward_mean;
      set('cc-exact', j != null ? `${fmt(j, 5)} (J/J* = ${fmt(j / optimum().optimal_average_reward, 4)})` : last ? 'unstable' : '–');
      set('cc-jstar', fmt(optimum().optimal_average_reward, 5));
      set('cc-gain', last ? `[${last.actor.K.map((k) => fmt(k, 4)).join(', ')}]` : '–');
      set('cc-kstar', `[${optimum().optimal_gain.map((k) => fmt(k, 4)).join(', ')}]`);
    }
    set('cc-sigma', last ? `[${last.actor.Sigma.map((v) => fmt(v, 3)).join(', ')}]` : '–');
    const score = isLqr() ? null : frameAt(run.shown())?.score;
    $('cc-score-readout').hidden = !score;
    if (score) set('cc-score', `mean return ${fmt(score.mean, 4)} ± ${fmt(score.std, 3)} (sd) over ${score.episodes} episodes (gymnasium's protocol)`);
  }

  const later = nextFrame(() => draw());

  function draw() {
    const h = panel.history();
    // The iteration reached is part of the link (a replay from a link does not lower it on the way).
    const n = run.shown();
    if (state.control.iteration !== n && run.started && (!run.computing() || n > state.control.iteration)) store.record({ control: { iteration: n } });
    readout();
    const busy = run.computing();
    $('cc-cancel').disabled = !busy && !keptPending;
    $('control').setAttribute('aria-busy', String(busy || keptPending > 0));
    $('cc-error').hidden = !run.failed;
    $('cc-error').textContent = run.failed ? `The run stopped: ${run.error}` : '';
    const last = h[h.length - 1];
    if (run.failed) {
      // the message stays in the status line
    } else if (busy && run.wanted > done()) {
      const times = run.stepTimes;
      const per = times.length ? times.reduce((a, b) => a + b, 0) / times.length : 0;
      say.busy(`Continuous control: computing iteration ${done() + 1} of ${Math.min(run.wanted, iterations())} in the worker${per ? ` (${Math.round(per)} ms each)` : ''}… (Cancel stops it)`);
    } else if (last && policyKept(last)) {
      say.warn(h.length, `Continuous control, iteration ${h.length}: ${policyKept(last)}; the policy was kept.`);
    } else if (!keptPending) {
      say.idle(`Continuous control: iteration ${n} of ${iterations()}.`);
    }
    if (!ctx.shows('control')) { chartsStale = true; return; }
    chartsStale = false;
    const size = stageBox();
    drawMotion(size);
    drawCurve(size);
    drawGain();
    drawHeat(size);
    ctx.emit?.('cc-drawn');
    ctx.textLater?.();
    if (ctx.presenting?.().startsWith('control')) ctx.overlay?.();
  }
  let chartsStale = true;

  let lastSize = '';
  /** The link's iteration (replayed on open and by a preset). */
  const linked = () => Math.min(state.control.iteration, iterations());
  panel.render = () => {
    if (!ctx.shows('control') && !run.key && !state.control.iteration) return; // nothing asked for yet: start on first sight
    const restarted = run.follow(keyOf(settings()), (before) => {
      const sameTask = before && JSON.parse(before).task === state.control.task;
      restart(sameTask ? Math.max(run.shown(), run.wanted) : linked());
    });
    if (restarted) return;
    const size = JSON.stringify([stageBox(), chartBox('fig-cc-curve', 620, 0, box)]);
    if (chartsStale && ctx.shows('control')) draw();
    else if (size !== lastSize) draw();
    lastSize = size;
    if (run.wanted > done() && !run.computing()) run.request(run.wanted);
  };
  /** A preset: replay to its iteration. */
  panel.preset = () => {
    const k = keyOf(settings());
    if (run.key !== k || run.failed) { restart(linked()); return; }
    run.show(Math.max(run.wanted, linked()));
    draw();
  };
  panel.sync = sync;
  panel.settings = settings;
  /** Draws everything now (tests measure it). */
  panel.redraw = draw;
  sync();
  return panel;
}

// Grid-world view (paper Fig. 4): the environment with values and policy
// arrows, played step by step, and learning curves against the optimum.
// Every iteration runs in a worker (a PolicyIteration handle living there):
// the page only asks for "iterations up to n" and draws what comes back.
import { Chart, figure, fmt, PALETTE, svgEl, colorBar, heat, stageHeight, onStage } from './plot.js';
import { ENV_PRESETS, check } from './state.js';
import { createJobs } from './jobs.js';
import { newWorker, route } from './wasm.js';

const $ = (id) => document.getElementById(id);
const NUMBERS = [['eta0', 'eta0'], ['decay', 'decay'], ['epsilon', 'epsilon'], ['samples', 'samples'], ['gseed', 'grid-seed'], ['iters', 'iterations']];
const CELL_FILL = { S: '#c7e9c0', G: '#fdd835', H: '#1a237e', C: '#6d2c1c', '#': '#9e9e9e' };
const CELL_NAME = { S: 'start', G: 'goal', H: 'hole', C: 'cliff', '#': 'wall' };
/** The paper's Fig. 4 curves (mean of 10 sampled runs each). */
export const FIG4_ALPHAS = [-1, 0, 0.5, 1, 2, 10];
const FIG4_RUNS = 10;
/** Marks an iteration whose solver did not converge. */
export const UNCONVERGED = '#d00000';

/** Parses the reward overrides "cell:reward,…". */
function parseRewards(text) {
  return text ? text.split(',').map((p) => p.split(':').map(Number)).filter(([i, r]) => Number.isInteger(i) && Number.isFinite(r)) : [];
}

/** Why a solve stopped, for people. */
function stopped(it) {
  const why = it.termination && it.termination !== 'converged' ? it.termination.replace(/_/g, ' ') : 'not converged';
  return `${why}${it.applied === false ? ', step not applied' : ''}`;
}

export function createGrid(ctx) {
  const { api, state, guard } = ctx;
  const box = $('grid-charts');
  const jobs = createJobs();
  const panel = { stepTimes: [] };
  let view = null; // envView result
  let viewKey = '';
  let key = ''; // the run spec the history belongs to
  let history = []; // iterations computed for `key`
  let wanted = 0; // the iteration the user asked to see
  let requested = 0; // iterations asked of the worker
  let worker = null;
  let playing = false;
  let failed = false;
  let atLast = false; // new runs open at their last iteration (panel.showLast)
  // Kept curves: {env, label, spec, iterations, runs, mean, ci95?, unconverged?}.
  let kept = [];
  let keptPending = 0;

  const envSpec = () => ({ name: state.env, map: state.map, rewards: parseRewards(state.rw) });
  const envKey = () => JSON.stringify(envSpec());
  function runSpec(alpha = state.alpha) {
    const spec = { env: envSpec(), alpha, mode: state.mode, samples: state.samples, seed: state.gseed };
    if (state.mode === 'sampled') spec.fit = state.fit;
    if (state.temp === 'tr') spec.epsilon = state.epsilon;
    else if (state.temp === 'fixed') Object.assign(spec, { eta0: state.eta, decay: 1 });
    else Object.assign(spec, { eta0: state.eta0, decay: state.decay });
    return spec;
  }
  const shown = () => Math.min(wanted, history.length);
  const computing = () => worker !== null && requested > history.length;

  function sync() {
    $('env').value = state.env;
    $('mode').value = state.mode;
    $('temp').value = state.temp;
    $('fit').value = state.fit;
    for (const [k, id] of NUMBERS) $(id).value = state[k];
    $('speed').value = state.speed;
    $('speed-out').textContent = `${state.speed}/s`;
    $('eta0').disabled = $('decay').disabled = state.temp !== 'schedule';
    $('epsilon').disabled = state.temp !== 'tr';
    $('samples').disabled = $('fit').disabled = state.mode !== 'sampled';
  }

  function stopWorker() {
    worker?.terminate();
    worker = null;
    requested = 0;
  }

  /** A fresh worker for the current run spec (the history is kept when the
   * spec did not change: a replay after a cancel skips what is known). */
  function startWorker() {
    stopWorker();
    failed = false;
    const w = newWorker();
    worker = w;
    route(w, () => worker, onMessage);
    w.postMessage({ job: 'grid-start', spec: runSpec() });
  }

  function onMessage(m) {
    if (m.type === 'iter') {
      if (m.index > history.length) {
        history.push(m.it);
        panel.stepTimes.push(m.ms);
      }
      later();
    } else if (m.type === 'idle') {
      later();
    } else if (m.type === 'error') {
      failed = true;
      requested = history.length;
      wanted = Math.min(wanted, history.length);
      setPlaying(false);
      stopWorker();
      ctx.setStatus(`Grid run: ${m.message}`, 'error');
      saidBusy = false; // the error stays in the status line (the next draw must not replace it)
      later();
    }
  }

  /** Asks the worker for iterations up to `n` (at most the iteration count). */
  function request(n) {
    n = Math.min(n, state.iters);
    if (failed || n <= history.length) return;
    if (!worker) startWorker();
    if (n > requested) {
      requested = n;
      worker.postMessage({ job: 'grid-to', to: n });
    }
    later();
  }

  /** The settings changed: a new run, shown at iteration `n` once computed. */
  function restart(n) {
    key = JSON.stringify(runSpec());
    history = [];
    panel.stepTimes = [];
    wanted = atLast ? state.iters : n;
    stopWorker();
    failed = false;
    if (!ensureView()) { failed = true; setPlaying(false); draw(); return; }
    request(playing ? state.iters : wanted); // a run playing through a change keeps playing
    draw();
  }

  /** The environment view (with its optimal gain), rebuilt when the environment changes. */
  function ensureView() {
    const k = envKey();
    if (k === viewKey && view) return true;
    const v = guard('Grid', () => api.envView(envSpec()));
    if (!v) return false;
    view = v;
    viewKey = k;
    return true;
  }

  function setPlaying(on) {
    playing = on && shown() < state.iters && !failed;
    $('play').textContent = playing ? 'Pause' : 'Play';
    $('play').setAttribute('aria-pressed', String(playing));
    if (!playing) return;
    request(state.iters);
    let last = performance.now();
    let owed = 1; // the first iteration shows at once
    const tick = (now) => {
      if (!playing) return;
      owed = Math.min(owed + ((now - last) / 1000) * state.speed, 2);
      last = now;
      let moved = false;
      while (owed >= 1 && wanted < state.iters && history.length > wanted) {
        wanted++;
        owed -= 1;
        moved = true;
      }
      if (moved) draw();
      if (wanted >= state.iters) setPlaying(false);
      else requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  /** `on`: show every run at its last iteration (the presenter's grid
   * slides open on the paper's picture), computed in the worker and drawn as
   * the iterations arrive; a new run (α changed) goes there too. Play, Step
   * and Reset end it. */
  panel.showLast = (on) => {
    atLast = on;
    if (!on || failed || !key) return;
    wanted = state.iters;
    request(state.iters);
    draw();
  };
  /** Iterations computed of those asked for (the presenter's progress bar). */
  panel.progress = () => ({ done: Math.min(history.length, wanted), total: Math.min(wanted, state.iters) });
  panel.togglePlay = () => {
    atLast = false;
    if (!playing && shown() >= state.iters) wanted = 0; // play again from the start
    setPlaying(!playing);
  };
  panel.stepOnce = () => {
    atLast = false;
    setPlaying(false);
    if (wanted >= state.iters) return;
    wanted++; // presses queue up: the view follows as iterations arrive
    request(wanted);
    draw();
  };
  panel.reset = () => { atLast = false; setPlaying(false); wanted = 0; draw(); };
  panel.cancel = () => {
    if (!computing() && !keptPending) return;
    setPlaying(false);
    stopWorker();
    jobs.cancel();
    keptPending = 0;
    $('grid-progress').value = 0;
    wanted = history.length;
    draw();
    ctx.setStatus(`Cancelled at iteration ${history.length}.`);
  };
  /** The iterations shown, for tests and the presenter. */
  panel.history = () => history.slice(0, shown());
  panel.busy = () => computing() || keptPending > 0;

  // Settings only change the state; render() sees the new run spec and replays.
  $('env').addEventListener('change', () => {
    state.env = $('env').value;
    Object.assign(state, ENV_PRESETS[state.env], { map: null, rw: '' });
    sync();
    ctx.changed();
  });
  for (const id of ['mode', 'temp', 'fit']) {
    $(id).addEventListener('change', () => { state[id] = $(id).value; sync(); ctx.changed(); });
  }
  for (const [k, id] of NUMBERS) {
    $(id).addEventListener('change', () => {
      const r = check(k, $(id).value);
      if (r.error) { ctx.setStatus(`Grid: ${r.error.replace(k, id)}`, 'error'); sync(); return; }
      state[k] = r.value;
      ctx.changed();
    });
  }
  $('speed').addEventListener('input', () => { state.speed = Number($('speed').value); $('speed-out').textContent = `${state.speed}/s`; ctx.changed(); });
  $('play').addEventListener('click', () => panel.togglePlay());
  $('step').addEventListener('click', () => panel.stepOnce());
  $('reset').addEventListener('click', () => panel.reset());
  $('grid-cancel').addEventListener('click', () => panel.cancel());
  $('keep-curve').addEventListener('click', () => {
    const h = panel.history();
    if (!h.length) return;
    kept.push({
      env: envKey(), label: `α = ${fmt(state.alpha)} (${state.mode})`, spec: runSpec(), iterations: h.length, runs: 1,
      mean: h.map((x) => x.average_reward), unconverged: h.flatMap((x, i) => (x.converged === false ? [i + 1] : [])),
    });
    saveKept();
    draw();
  });
  $('clear-curves').addEventListener('click', () => { kept = kept.filter((k) => k.env !== envKey()); saveKept(); draw(); });
  $('reset-map').addEventListener('click', () => { state.map = null; state.rw = ''; ctx.changed(); });
  $('average-runs').addEventListener('click', () => {
    computeCurves([{ alpha: state.alpha, runs: 10, label: `α = ${fmt(state.alpha)}, 10 ${state.mode} runs` }]);
  });

  /** Kept curves go into the link as their specs (recomputed on open). */
  function saveKept() {
    state.kc = kept.length ? JSON.stringify(kept.map((k) => ({ l: k.label, s: k.spec, n: k.iterations, r: k.runs }))) : '';
    ctx.saveUrl();
  }

  /** Computes curves in a worker and keeps them: `[{alpha, runs, label}]` for
   * the current settings, or `[{spec, iterations, runs, label}]` as stored. */
  function computeCurves(list, message = 'Averaging runs in a worker') {
    const items = list.map((c, i) => ({
      key: i, spec: c.spec ?? runSpec(c.alpha), iterations: c.iterations ?? state.iters, runs: c.runs, label: c.label,
    }));
    keptPending = items.length;
    $('grid-progress').value = 0;
    ctx.setStatus(`${message}…`, 'busy');
    const t0 = performance.now();
    jobs.start({ job: 'curves', items: items.map(({ key: k, spec, iterations, runs }) => ({ key: k, spec, iterations, runs })) }, (m) => {
      if (m.type === 'progress') {
        $('grid-progress').value = m.done / m.total;
        ctx.setStatus(`${message}: ${m.done} of ${m.total} runs…`, 'busy');
      }
      if (m.type === 'learning') {
        const it = items[m.key];
        const env = JSON.stringify(it.spec.env);
        kept = kept.filter((k) => !(k.env === env && k.label === it.label));
        kept.push({ env, label: it.label, spec: it.spec, iterations: it.iterations, runs: it.runs, mean: m.mean, ci95: m.ci95, unconverged: m.unconverged });
        keptPending--;
        saveKept();
        draw();
      }
      if (m.type === 'done') {
        keptPending = 0;
        panel.lastCurvesMs = performance.now() - t0;
        ctx.setStatus(`${message}: done in ${(panel.lastCurvesMs / 1000).toFixed(1)} s.`);
        ctx.emit?.('curves-done');
      }
      if (m.type === 'error') { keptPending = 0; ctx.setStatus(`Runs: ${m.message}`, 'error'); }
    });
  }

  /** The paper's Fig. 4 for the current environment: its α set, 10 runs each. */
  panel.paperCurves = () => {
    const have = new Set(kept.filter((k) => k.env === envKey()).map((k) => k.label));
    const todo = FIG4_ALPHAS.map((a) => ({ alpha: a, runs: FIG4_RUNS, label: `α = ${fmt(a)}` })).filter((c) => !have.has(c.label));
    if (todo.length) computeCurves(todo, `Fig. 4 (${state.env}): ${FIG4_ALPHAS.length} α × ${FIG4_RUNS} sampled runs in a worker`);
  };
  /** Restores the kept curves of a link. */
  panel.restoreKept = () => {
    if (!state.kc) return;
    let list;
    try { list = JSON.parse(state.kc); } catch { ctx.setStatus('The link\'s kept curves are unreadable; skipped.', 'error'); return; }
    if (!Array.isArray(list) || !list.length) return;
    computeCurves(list.map((k) => ({ spec: k.s, iterations: k.n, runs: k.r, label: k.l })), `Recomputing ${list.length} kept curve${list.length === 1 ? '' : 's'} from the link`);
  };
  panel.kept = () => kept.filter((k) => k.env === envKey());

  /** Clicking a cell with an edit tool changes the map (validated by the MDP constructor). */
  function editCell(cell) {
    const tool = $('edit-tool').value;
    if (!tool || !view.map) return;
    const w = view.map[0].length;
    const [r, c] = [Math.floor(cell / w), cell % w];
    const before = { map: state.map, rw: state.rw };
    if (tool === 'reward') {
      const v = Number($('edit-reward').value);
      if ($('edit-reward').value === '' || !Number.isFinite(v)) { ctx.setStatus('type the reward for entering the cell first', 'error'); return; }
      const rw = parseRewards(state.rw).filter(([i]) => i !== cell);
      rw.push([cell, v]);
      state.rw = rw.map(([i, x]) => `${i}:${x}`).join(',');
    } else {
      const map = view.map.slice();
      if (tool === 'S') for (let i = 0; i < map.length; i++) map[i] = map[i].replace('S', 'F');
      map[r] = map[r].slice(0, c) + tool + map[r].slice(c + 1);
      state.map = map;
    }
    if (!guard('Grid map', () => api.envView(envSpec()))) { Object.assign(state, before); return; }
    ctx.setStatus(tool === 'reward' ? `Cell (${r}, ${c}) now rewards ${state.rw.split(',').pop().split(':')[1]} on entry.` : `Cell (${r}, ${c}) is now ${CELL_NAME[tool] ?? 'free'}.`);
    ctx.changed();
  }

  /** The world at iteration `it` (null: the uniform start) as a chart. */
  function worldChart(it, title, onClick) {
    const k = view.actions;
    const policy = it ? it.policy : Array(view.states * k).fill(1 / k);
    const values = it ? it.values : Array(view.states).fill(0);
    const isGrid = !!view.map;
    const rows = isGrid ? view.map.length : 1;
    const cols = isGrid ? view.map[0].length : view.states;
    const cell = Math.min(56, Math.floor(520 / cols));
    const barW = 96;
    const W = Math.max(cols * cell + 20, 340) + barW, H = rows * cell + 44 + (isGrid ? 0 : 30);
    // (font 16: the world stays legible when two share a slide)
    const chart = new Chart({ width: W, height: H, title: '', x: { min: 0, max: 1, hideTicks: true }, y: { min: 0, max: 1, ticks: [] }, margin: { l: 10, r: 10, t: 26, b: 18 }, axes: false, fontSize: 16 });
    // The title centred over the cells, clear of the colour bar.
    chart.text((W - barW) / 2, 20, title, { 'text-anchor': 'middle', 'font-weight': 600 });
    chart.svg.setAttribute('aria-label', title);
    const g = chart.layer();
    const marks = svgEl('g', { 'pointer-events': 'none' });
    const occupied = (s) => !isGrid || !'HGC#'.includes(view.map[Math.floor(s / cols)][s % cols]);
    const vs = values.filter((_, s) => occupied(s));
    const vmin = Math.min(...vs), vmax = Math.max(...vs);
    const vmid = (vmax + vmin) / 2;
    const vspan = (vmax - vmin) / 2 || 1;
    const x0 = (W - barW - cols * cell) / 2;
    for (let s = 0; s < view.states; s++) {
      const [r, c] = [Math.floor(s / cols), s % cols];
      const x = x0 + c * cell, y = 26 + r * cell;
      const kind = isGrid ? view.map[r][c] : s === view.start ? 'S' : 'F';
      const fill = CELL_FILL[kind] && kind !== 'S' ? CELL_FILL[kind] : heat((values[s] - vmid) / vspan);
      const rect = svgEl('rect', { x, y, width: cell - 2, height: cell - 2, fill, stroke: kind === 'S' ? '#2e7d32' : '#fff', 'stroke-width': kind === 'S' ? 3 : 1 }, g);
      rect.dataset.cell = s;
      const tip = svgEl('title', {}, rect);
      tip.textContent = `state ${s} (${CELL_NAME[kind] ?? 'free'}): V = ${fmt(values[s], 4)}`;
      if (kind in CELL_NAME && kind !== 'S') {
        svgEl('text', { x: x + cell / 2 - 1, y: y + cell / 2 + 5, 'text-anchor': 'middle', fill: kind === 'G' ? '#000' : '#fff', 'font-size': 18, 'font-weight': 700 }, marks).textContent = kind;
        continue;
      }
      const cx = x + cell / 2 - 1, cy = y + cell / 2 - 1;
      const moves = isGrid ? view.moves : [[0, 1], [0, -1]];
      for (let a = 0; a < k; a++) {
        const p = policy[s * k + a];
        if (!(p > 0.01)) continue;
        const [dr, dc] = moves[a];
        const len = p * cell * 0.45;
        const [ex, ey] = [cx + dc * len, cy + dr * len];
        svgEl('line', { x1: cx, y1: cy, x2: ex, y2: ey, stroke: '#111', 'stroke-width': 1 + 2.5 * p, 'stroke-linecap': 'round' }, marks);
        const hs = 3 + 3 * p;
        svgEl('path', { d: `M${ex + dc * hs},${ey + dr * hs} L${ex - dr * hs},${ey + dc * hs} L${ex + dr * hs},${ey - dc * hs}Z`, fill: '#111' }, marks);
      }
      if (!isGrid) svgEl('text', { x: cx, y: y + cell + 16, 'text-anchor': 'middle', 'font-size': 16 }, marks).textContent = `s${s}`;
    }
    g.appendChild(marks);
    colorBar(chart, { x: W - barW + 6, y: 30, h: rows * cell - 8, lo: vmin, hi: vmax, label: 'V' });
    if (onClick) {
      chart.svg.addEventListener('click', (ev) => {
        const s = ev.target?.dataset?.cell;
        if (s !== undefined) onClick(Number(s));
      });
    }
    const rowsCsv = [['state', 'value', ...Array.from({ length: k }, (_, a) => `pi(a=${a})`)],
      ...Array.from({ length: view.states }, (_, s) => [s, values[s], ...policy.slice(s * k, (s + 1) * k)])];
    return { chart, rowsCsv };
  }

  function drawWorld() {
    const h = panel.history();
    const { chart, rowsCsv } = worldChart(h[h.length - 1], `${state.env}, α = ${fmt(state.alpha)}, iteration ${h.length}`, editCell);
    figure(box, 'fig-grid-world', view.map ? 'Start: green border; G goal, H hole, C cliff, grey wall. Colour: value V (colour bar); arrow length: action probability.' : 'Chain: forward (→) and back (←) probabilities; colour = value V (colour bar).').show(chart.svg, rowsCsv);
  }

  function drawCurve() {
    const opt = view.optimal_average_reward;
    const h = panel.history();
    const cur = h.map((x) => x.average_reward);
    const mine = panel.kept();
    const lo = Math.min(opt, ...cur, ...mine.flatMap((c) => c.mean.map((m, i) => m - (c.ci95?.[i] ?? 0))));
    const hi = Math.max(opt, ...cur, ...mine.flatMap((c) => c.mean));
    const pad = (hi - lo) * 0.08 || Math.abs(hi) * 0.5 || 1;
    const n = Math.max(state.iters, ...mine.map((c) => c.mean.length));
    // On a presenter slide the chart takes the stage's shape (620 units wide
    // keep its text ≥ 24 px at 1920×1080); on the page, 620×330.
    const height = stageHeight('fig-grid-curve', 620, 330);
    const staged = onStage('fig-grid-curve');
    const c = new Chart({ width: 620, height, title: 'Average reward J(π) per iteration', margin: { r: staged ? 140 : 180 }, x: { min: 0, max: n, label: 'iteration' }, y: { min: lo - pad, max: hi + pad, label: 'average reward J(π)' } });
    c.hline(opt, { label: `optimum ${fmt(opt, 4)}`, color: '#000' });
    const colour = (i) => PALETTE[(i + 1) % PALETTE.length];
    mine.forEach((kc, i) => {
      const xs = kc.mean.map((_, j) => j + 1);
      // The band is cut at the optimum: no policy's J(π) exceeds it, so neither does the true mean.
      if (kc.ci95) c.band(xs, kc.mean.map((m, j) => m - kc.ci95[j]), kc.mean.map((m, j) => Math.min(opt, m + kc.ci95[j])), colour(i));
      c.line(xs.map((x, j) => [x, kc.mean[j]]), { color: colour(i), width: 2.2 });
      for (const j of kc.unconverged ?? []) c.cross(j, kc.mean[j - 1], { color: UNCONVERGED });
    });
    c.line(cur.map((v, j) => [j + 1, v]), { color: PALETTE[0], width: 3 });
    const bad = [];
    h.forEach((x, j) => { if (x.converged === false) { bad.push(j + 1); c.cross(j + 1, x.average_reward, { color: UNCONVERGED, cls: 'unconverged' }); } });
    const entries = [...(cur.length ? [[`α = ${fmt(state.alpha)} (current run)`, PALETTE[0]]] : []), ...mine.map((kc, i) => [kc.label, colour(i)])];
    if (bad.length || mine.some((k) => k.unconverged?.length)) entries.push(['× not converged', UNCONVERGED]);
    c.legend(entries);
    const rows = [['iteration', 'current', 'current converged', ...mine.flatMap((kc) => [kc.label, `${kc.label} ci95`])]];
    for (let i = 0; i < n; i++) rows.push([i + 1, cur[i] ?? '', h[i] ? String(h[i].converged) : '', ...mine.flatMap((kc) => [kc.mean[i] ?? '', kc.ci95?.[i] ?? ''])]);
    const f = figure(box, 'fig-grid-curve', 'Learning curves; dashed: optimal average reward; bands: 95% over runs, cut at the optimum (no policy exceeds it); × an iteration whose solver did not converge.');
    f.show(c.svg, rows);
    f.element.dataset.unconverged = JSON.stringify(bad);
  }

  let drawQueued = false;
  let saidBusy = false;
  let warnedAt = -1; // the iteration whose non-convergence the status last named
  /** Draws on the next frame (worker messages arrive faster than frames). */
  function later() {
    if (drawQueued) return;
    drawQueued = true;
    requestAnimationFrame(() => { drawQueued = false; draw(); });
  }

  function draw() {
    if (!view) return;
    const h = panel.history();
    if (state.gi !== wanted && !computing()) {
      state.gi = h.length; // the iteration reached is part of the link
      ctx.saveUrl();
    }
    const last = h[h.length - 1];
    const set = (id, v) => { $(id).textContent = v; };
    set('grid-iteration', h.length);
    set('grid-eta', last ? fmt(last.eta) : '–');
    set('grid-lambda', last ? fmt(last.lambda, 4) : '–');
    set('grid-reward', last ? fmt(last.average_reward, 5) : '–');
    $('grid-reward').dataset.value = last ? last.average_reward : '';
    set('grid-optimum', fmt(view.optimal_average_reward, 5));
    $('grid-optimum').dataset.value = view.optimal_average_reward;
    set('grid-newton', last ? `${last.newton_steps}${last.converged === false ? ` (${stopped(last)})` : ''}` : '–');
    $('grid-newton').classList.toggle('bad', last?.converged === false);
    set('grid-flow', last ? fmt(last.flow_residual, 2) : '–');
    const busy = computing();
    $('grid-cancel').disabled = !busy && !keptPending;
    $('grid').setAttribute('aria-busy', String(busy));
    if (busy && wanted > history.length) {
      ctx.setStatus(`Computing iteration ${history.length + 1} of ${Math.min(wanted, state.iters)} in the worker… (Cancel stops it)`, 'busy');
      saidBusy = true;
      warnedAt = -1;
    } else if (last?.converged === false) {
      // Once per iteration reached: a later message (Cancelled, an error) stays.
      if (warnedAt !== h.length) {
        warnedAt = h.length;
        ctx.setStatus(`Iteration ${h.length}: the dual solver stopped without converging (${stopped(last)}); its numbers are not a solution.`, 'warn');
        saidBusy = true;
      }
    } else if (saidBusy) {
      saidBusy = false;
      ctx.setStatus(`Iteration ${h.length} of ${state.iters}.`);
    }
    if (!ctx.shows('grid')) { chartsStale = true; return; }
    chartsStale = false;
    drawWorld();
    drawCurve();
    ctx.emit?.('grid-drawn');
  }
  let chartsStale = true;

  /** Restarts follow a moving α at most every RESTART_MS (a new worker costs
   * the main thread ~20 ms); the last change always gets its run. */
  const RESTART_MS = 150;
  let lastRestart = 0;
  let pendingRestart = 0;
  panel.render = () => {
    // α, the fixed η and the settings restart the run and replay it.
    const k = JSON.stringify(runSpec());
    if (k === key) { if (!ensureView() || (chartsStale && ctx.shows('grid'))) draw(); return; }
    clearTimeout(pendingRestart);
    const wait = lastRestart + RESTART_MS - performance.now();
    if (key && wait > 0) { pendingRestart = setTimeout(() => panel.render(), wait); return; }
    lastRestart = performance.now();
    const sameEnv = key && JSON.stringify(JSON.parse(key).env) === envKey();
    restart(!key ? state.gi : sameEnv ? Math.max(shown(), wanted) : 0);
  };
  /** The world at iteration `n` for α₂, run in its own worker (side by side). */
  panel.worldChart = (it, title) => (view ? worldChart(it, title, null) : null);
  panel.runSpec = runSpec;
  panel.key = () => key;
  panel.view = () => view;
  panel.sync = sync;
  sync();
  return panel;
}

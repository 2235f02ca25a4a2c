// Grid-world view (paper Fig. 4): the environment with values and policy
// arrows, played step by step, and learning curves against the optimum.
import { Chart, figure, fmt, PALETTE, svgEl } from './plot.js';
import { ENV_PRESETS } from './state.js';
import { createJobs } from './jobs.js';

const $ = (id) => document.getElementById(id);
const NUMBERS = [['eta0', 'eta0'], ['decay', 'decay'], ['epsilon', 'epsilon'], ['samples', 'samples'], ['gseed', 'grid-seed'], ['iters', 'iterations']];
const CELL_FILL = { S: '#c7e9c0', G: '#fdd835', H: '#1a237e', C: '#6d2c1c', '#': '#9e9e9e' };
const CELL_NAME = { S: 'start', G: 'goal', H: 'hole', C: 'cliff', '#': 'wall' };
/** Time per animation frame for replaying iterations after a change, in ms. */
const REPLAY_BUDGET = 12;

/** Parses the reward overrides "cell:reward,…". */
function parseRewards(text) {
  return text ? text.split(',').map((p) => p.split(':').map(Number)).filter(([i, r]) => Number.isInteger(i) && Number.isFinite(r)) : [];
}

/** A diverging blue-white-red colour for t in [-1, 1]. */
function heat(t) {
  const c = Math.max(-1, Math.min(1, t));
  const mix = (a, b) => Math.round(a + (b - a) * Math.abs(c));
  return c < 0 ? `rgb(${mix(255, 66)},${mix(255, 115)},${mix(255, 214)})` : `rgb(${mix(255, 214)},${mix(255, 72)},${mix(255, 60)})`;
}

export function createGrid(ctx) {
  const { api, state, guard } = ctx;
  const box = $('grid-charts');
  const jobs = createJobs();
  const panel = { lastStepMs: 0, stepTimes: [] };
  let view = null; // envView result
  let runner = null;
  let history = []; // iterations of the current run
  let kept = []; // {label, mean, ci95?}
  let playing = false;
  let lastKey = '';

  const envSpec = () => ({ name: state.env, map: state.map, rewards: parseRewards(state.rw) });
  function runSpec() {
    const spec = { env: envSpec(), alpha: state.alpha, mode: state.mode, samples: state.samples, seed: state.gseed };
    if (state.temp === 'tr') spec.epsilon = state.epsilon;
    else if (state.temp === 'fixed') Object.assign(spec, { eta0: state.eta, decay: 1 });
    else Object.assign(spec, { eta0: state.eta0, decay: state.decay });
    return spec;
  }

  function sync() {
    $('env').value = state.env;
    $('mode').value = state.mode;
    $('temp').value = state.temp;
    for (const [k, id] of NUMBERS) $(id).value = state[k];
    $('speed').value = state.speed;
    $('speed-out').textContent = `${state.speed}/s`;
    $('eta0').disabled = $('decay').disabled = state.temp !== 'schedule';
    $('epsilon').disabled = state.temp !== 'tr';
    $('samples').disabled = state.mode !== 'sampled';
  }

  /** Rebuilds the run, and the environment view (with its optimal gain) only
   * when the environment changed; false (with a message) if invalid. */
  let viewKey = '';
  function rebuild() {
    const key = JSON.stringify(envSpec());
    const v = key === viewKey ? view : guard(() => api.envView(envSpec()));
    if (!v) return false;
    const r = guard(() => new api.PolicyIteration(runSpec()));
    if (!r) return false;
    view = v;
    viewKey = key;
    runner?.free();
    runner = r;
    history = [];
    return true;
  }

  function stepOnce() {
    if (!runner && !rebuild()) return false;
    if (history.length >= state.iters) { setPlaying(false); return false; }
    const t0 = performance.now();
    const it = guard(() => runner.step());
    const dt = performance.now() - t0;
    if (!it) { setPlaying(false); return false; }
    panel.lastStepMs = dt;
    panel.stepTimes.push(dt);
    history.push(it);
    return true;
  }

  function setPlaying(on) {
    playing = on && history.length < state.iters;
    $('play').textContent = playing ? 'Pause' : 'Play';
    if (playing) {
      let last = performance.now();
      let owed = 0;
      const tick = (now) => {
        if (!playing) return;
        owed += ((now - last) / 1000) * state.speed;
        last = now;
        let did = false;
        while (owed >= 1 && playing) {
          owed -= 1;
          did = stepOnce() || did;
          if (history.length >= state.iters) setPlaying(false);
        }
        if (did) draw();
        if (playing) requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
    }
  }

  panel.togglePlay = () => setPlaying(!playing);
  panel.stepOnce = () => { setPlaying(false); if (stepOnce()) draw(); };
  panel.reset = () => { setPlaying(false); rebuild(); draw(); };

  /** Settings changed: rebuild and replay to iteration `n`, a few per frame. */
  let replaying = 0;
  function replay(n = history.length) {
    const token = ++replaying;
    if (!rebuild()) { draw(); return; }
    const chunk = () => {
      if (token !== replaying) return;
      const t0 = performance.now();
      while (history.length < n && performance.now() - t0 < REPLAY_BUDGET) if (!stepOnce()) break;
      draw();
      if (history.length < n && token === replaying && history.length < state.iters) requestAnimationFrame(chunk);
    };
    chunk();
  }

  // Settings only change the state; render() sees the new run spec and replays.
  $('env').addEventListener('change', () => {
    state.env = $('env').value;
    Object.assign(state, ENV_PRESETS[state.env], { map: null, rw: '' });
    kept = [];
    history = [];
    sync();
    ctx.changed();
  });
  for (const id of ['mode', 'temp']) {
    $(id).addEventListener('change', () => { state[id] = $(id).value; sync(); ctx.changed(); });
  }
  for (const [k, id] of NUMBERS) {
    $(id).addEventListener('change', () => {
      const v = Number($(id).value);
      if ($(id).value === '' || !Number.isFinite(v)) { ctx.setStatus(`${id} must be a number`, 'error'); sync(); return; }
      state[k] = v;
      ctx.changed();
    });
  }
  $('speed').addEventListener('input', () => { state.speed = Number($('speed').value); $('speed-out').textContent = `${state.speed}/s`; ctx.changed(); });
  $('play').addEventListener('click', () => panel.togglePlay());
  $('step').addEventListener('click', () => panel.stepOnce());
  $('reset').addEventListener('click', () => panel.reset());
  $('keep-curve').addEventListener('click', () => {
    if (!history.length) return;
    kept.push({ label: `α = ${fmt(state.alpha)} (${state.mode})`, mean: history.map((h) => h.average_reward) });
    draw();
  });
  $('clear-curves').addEventListener('click', () => { kept = []; draw(); });
  $('reset-map').addEventListener('click', () => { state.map = null; state.rw = ''; history = []; ctx.changed(); });
  $('average-runs').addEventListener('click', () => {
    const spec = { ...runSpec(), iterations: state.iters, runs: 10 };
    const label = `α = ${fmt(state.alpha)}, mean of 10 ${state.mode} runs`;
    $('grid-progress').value = 0;
    ctx.setStatus('Averaging 10 runs in a worker…', 'busy');
    jobs.start({ job: 'learning', spec }, (m) => {
      if (m.type === 'progress') $('grid-progress').value = m.done / m.total;
      if (m.type === 'learning') { kept.push({ label, mean: m.mean, ci95: m.ci95 }); draw(); ctx.setStatus('10 runs averaged.'); }
      if (m.type === 'error') ctx.setStatus(`Runs: ${m.message}`, 'error');
    });
  });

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
    if (!guard(() => api.envView(envSpec()))) { Object.assign(state, before); return; }
    ctx.setStatus(tool === 'reward' ? `Cell (${r}, ${c}) now rewards ${state.rw.split(',').pop().split(':')[1]} on entry.` : `Cell (${r}, ${c}) is now ${CELL_NAME[tool] ?? 'free'}.`);
    kept = [];
    history = [];
    ctx.changed();
  }

  function drawWorld() {
    const last = history[history.length - 1];
    const k = view.actions;
    const policy = last ? last.policy : Array(view.states * k).fill(1 / k);
    const values = last ? last.values : Array(view.states).fill(0);
    const rho = last ? last.rho : null;
    const isGrid = !!view.map;
    const rows = isGrid ? view.map.length : 1;
    const cols = isGrid ? view.map[0].length : view.states;
    const cell = Math.min(56, Math.floor(520 / cols));
    const W = Math.max(cols * cell + 20, 340), H = rows * cell + 44;
    const chart = new Chart({ width: W, height: H, title: `${state.env}: values (colour), policy (arrows)`, x: { min: 0, max: 1, hideTicks: true }, y: { min: 0, max: 1, ticks: [] }, margin: { l: 10, r: 10, t: 26, b: 18 } });
    const g = chart.layer();
    const marks = svgEl('g', { 'pointer-events': 'none' });
    const occupied = (s) => !isGrid || !'HGC#'.includes(view.map[Math.floor(s / cols)][s % cols]);
    const vs = values.filter((_, s) => occupied(s));
    const vmid = (Math.max(...vs) + Math.min(...vs)) / 2;
    const vspan = (Math.max(...vs) - Math.min(...vs)) / 2 || 1;
    for (let s = 0; s < view.states; s++) {
      const [r, c] = [Math.floor(s / cols), s % cols];
      const x = (W - cols * cell) / 2 + c * cell, y = 26 + r * cell;
      const kind = isGrid ? view.map[r][c] : s === view.start ? 'S' : 'F';
      const fill = CELL_FILL[kind] && kind !== 'S' ? CELL_FILL[kind] : heat((values[s] - vmid) / vspan);
      const rect = svgEl('rect', { x, y, width: cell - 2, height: cell - 2, fill, stroke: kind === 'S' ? '#2e7d32' : '#fff', 'stroke-width': kind === 'S' ? 3 : 1 }, g);
      rect.dataset.cell = s;
      if (kind in CELL_NAME && kind !== 'S') {
        svgEl('text', { x: x + cell / 2 - 1, y: y + cell / 2 + 4, 'text-anchor': 'middle', fill: kind === 'G' ? '#000' : '#fff', 'font-size': 11 }, marks).textContent = kind;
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
      if (rho && !isGrid) {
        svgEl('text', { x: cx, y: y + cell + 12, 'text-anchor': 'middle', 'font-size': 10 }, marks).textContent = `s${s}`;
      }
    }
    g.appendChild(marks);
    chart.svg.addEventListener('click', (ev) => {
      const s = ev.target?.dataset?.cell;
      if (s !== undefined) editCell(Number(s));
    });
    const rowsCsv = [['state', 'value', ...Array.from({ length: k }, (_, a) => `pi(a=${a})`)],
      ...Array.from({ length: view.states }, (_, s) => [s, values[s], ...policy.slice(s * k, (s + 1) * k)])];
    figure(box, 'fig-grid-world', isGrid ? 'Grid: start (green border), goal G, holes H, cliff C, walls; arrow length = action probability' : 'Chain: forward (→) and back (←) probabilities; colour = value').show(chart.svg, rowsCsv);
  }

  function drawCurve() {
    const opt = view.optimal_average_reward;
    const cur = history.map((h) => h.average_reward);
    const all = [opt, ...cur, ...kept.flatMap((c) => c.mean.map((m, i) => m + (c.ci95?.[i] ?? 0))), ...kept.flatMap((c) => c.mean.map((m, i) => m - (c.ci95?.[i] ?? 0)))];
    const lo = Math.min(...all), hi = Math.max(...all);
    const pad = (hi - lo) * 0.08 || Math.abs(hi) * 0.5 || 1;
    const n = Math.max(state.iters, ...kept.map((c) => c.mean.length));
    const c = new Chart({ width: 520, height: 300, title: 'Average reward per iteration', x: { min: 0, max: n, label: 'iteration' }, y: { min: lo - pad, max: hi + pad, label: 'average reward J(π)' } });
    c.hline(opt, { label: `optimum ${fmt(opt, 4)}` });
    kept.forEach((kc, i) => {
      const xs = kc.mean.map((_, j) => j + 1);
      if (kc.ci95) c.band(xs, kc.mean.map((m, j) => m - kc.ci95[j]), kc.mean.map((m, j) => m + kc.ci95[j]), PALETTE[(i + 1) % PALETTE.length]);
      c.line(xs.map((x, j) => [x, kc.mean[j]]), { color: PALETTE[(i + 1) % PALETTE.length], width: 1.8 });
    });
    c.line(cur.map((v, j) => [j + 1, v]), { color: PALETTE[0], width: 2.5 });
    c.legend([[`α = ${fmt(state.alpha)} (current)`, PALETTE[0]], ...kept.map((kc, i) => [kc.label, PALETTE[(i + 1) % PALETTE.length]])]);
    const rows = [['iteration', 'current', ...kept.flatMap((kc) => [kc.label, `${kc.label} ci95`])]];
    for (let i = 0; i < n; i++) rows.push([i + 1, cur[i] ?? '', ...kept.flatMap((kc) => [kc.mean[i] ?? '', kc.ci95?.[i] ?? ''])]);
    figure(box, 'fig-grid-curve', 'Learning curve; dashed: optimal average reward').show(c.svg, rows);
  }

  function draw() {
    if (!view) return;
    if (state.gi !== history.length) {
      state.gi = history.length; // the iteration reached is part of the link
      ctx.saveUrl();
    }
    const last = history[history.length - 1];
    const set = (id, v) => { $(id).textContent = v; };
    set('grid-iteration', history.length);
    set('grid-eta', last ? fmt(last.eta) : '–');
    set('grid-lambda', last ? fmt(last.lambda, 4) : '–');
    set('grid-reward', last ? fmt(last.average_reward, 5) : '–');
    $('grid-reward').dataset.value = last ? last.average_reward : '';
    set('grid-optimum', fmt(view.optimal_average_reward, 5));
    $('grid-optimum').dataset.value = view.optimal_average_reward;
    set('grid-newton', last ? `${last.newton_steps}${last.converged ? '' : ' (not converged)'}` : '–');
    set('grid-flow', last ? fmt(last.flow_residual, 2) : '–');
    drawWorld();
    drawCurve();
  }

  panel.render = () => {
    // α, the fixed η and the settings restart the run and replay it.
    const key = JSON.stringify(runSpec());
    if (key !== lastKey || !runner) {
      // The first run replays to the iteration in the link.
      const n = runner ? history.length : state.gi;
      lastKey = key;
      replay(n);
    }
  };
  panel.sync = sync;
  sync();
  return panel;
}

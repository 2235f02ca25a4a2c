// Grid-world view (paper Fig. 4): the environment with values and policy
// arrows, played step by step, and learning curves against the optimum.
// Every iteration runs in a worker (a PolicyIteration handle living there,
// stepped by www/stepped-run.js): this view draws what comes back.
import { Chart, chartBox, figure, fixedBox, fmt, PALETTE, svgEl, colorBar, heat, onStage } from './plot.js';
import { ENV_PRESETS, FIGURES, gridSpec, parseRewards } from './store.js';
import { check } from './url.js';
import { createJobs } from './jobs.js';
import { nextFrame } from './dom.js';
import { JOB, REPLY } from './protocol.js';
import { bindButtons, createSteppedRun, playButton, runStatus } from './stepped-run.js';

const $ = (id) => document.getElementById(id);
/** The view's boxes: its `grid` setting, element id. */
const NUMBERS = [['eta0', 'eta0'], ['decay', 'decay'], ['epsilon', 'epsilon'], ['samples', 'samples'], ['seed', 'grid-seed'], ['iterations', 'iterations']];
const CHOICES = [['mode', 'mode'], ['temperature', 'temp'], ['fit', 'fit']];
const CELL_FILL = { S: '#c7e9c0', G: '#fdd835', H: '#1a237e', C: '#6d2c1c', '#': '#9e9e9e' };
const CELL_NAME = { S: 'start', G: 'goal', H: 'hole', C: 'cliff', '#': 'wall' };
/** The sampled runs of each of the paper's Fig. 4 curves (their α are the catalog's). */
/** Marks an iteration whose solver did not converge. */
export const UNCONVERGED = '#d00000';

/** Why a solve stopped, for people. */
function stopped(it) {
  const why = it.termination && it.termination !== 'converged' ? it.termination.replace(/_/g, ' ') : 'not converged';
  return `${why}${it.applied === false ? ', step not applied' : ''}`;
}

export function createGrid(ctx) {
  const { api, state, store, guard } = ctx;
  const box = $('grid-charts');
  const jobs = createJobs();
  let view = null; // envView result
  let viewKey = '';
  let atLast = false; // new runs open at their last iteration (panel.showLast)
  // Kept curves: {env, label, spec, iterations, runs, mean, ci95?, unconverged?}.
  let kept = [];
  let keptVersion = 0; // counts changes of `kept` (the curve redraws on one)
  let keptPending = 0;

  /** The environment of the state's grid settings, or of a map and rewards being tried. */
  const envSpec = ({ map, rewards } = state.grid) => ({ name: state.grid.env, map, rewards: parseRewards(rewards) });
  const envKey = () => JSON.stringify(envSpec());
  const runSpec = (alpha = state.alpha) => gridSpec(state, alpha);
  const iterations = () => state.grid.iterations;
  const say = runStatus(ctx.setStatus);
  const run = createSteppedRun({
    start: () => ({ job: JOB.GRID_START, spec: runSpec() }),
    stepTo: (to) => ({ job: JOB.GRID_TO, to }),
    limit: iterations,
    pace: () => state.grid.speed,
    onChange: () => later(),
    onPlaying: playButton($('play')),
    onError: (message) => say.failed(`Grid run: ${message}`),
    rerender: () => panel.render(),
  });
  const history = () => run.history;
  // draws: chart redraws, for tests (each chart is redrawn only when what it shows changed).
  const panel = { get stepTimes() { return run.stepTimes; }, draws: { world: 0, curve: 0 } };

  function sync() {
    $('env').value = state.grid.env;
    for (const [k, id] of [...CHOICES, ...NUMBERS]) $(id).value = state.grid[k];
    $('speed').value = state.grid.speed;
    $('speed-out').textContent = `${state.grid.speed}/s`;
    $('eta0').disabled = $('decay').disabled = state.grid.temperature !== 'schedule';
    $('epsilon').disabled = state.grid.temperature !== 'tr';
    $('samples').disabled = $('fit').disabled = state.grid.mode !== 'sampled';
  }

  /** The settings changed: a new run, shown at iteration `n` once computed. */
  function restart(n) {
    run.restart(JSON.stringify(runSpec()), atLast ? iterations() : n, { ok: ensureView() });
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

  /** `on`: show every run at its last iteration (the presenter's grid
   * slides open on the paper's picture), computed in the worker and drawn as
   * the iterations arrive; a new run (α changed) goes there too. Play, Step
   * and Reset end it. */
  panel.showLast = (on) => {
    atLast = on;
    if (!on || run.failed || !run.key) return;
    run.show(iterations());
  };
  /** Iterations computed of those asked for (the presenter's progress bar). */
  panel.progress = () => ({ done: Math.min(history().length, run.wanted), total: Math.min(run.wanted, iterations()) });
  panel.togglePlay = () => {
    atLast = false;
    if (!run.playing && run.shown() >= iterations()) run.rewind(); // play again from the start
    run.play(!run.playing);
  };
  panel.stepOnce = () => {
    atLast = false;
    run.step();
  };
  panel.playing = () => run.playing;
  panel.reset = () => { atLast = false; run.rewind(); };
  panel.cancel = () => {
    if (!run.computing() && !keptPending) return;
    run.cancel();
    jobs.cancel();
    keptPending = 0;
    $('grid-progress').value = 0;
    ctx.setStatus(`Cancelled at iteration ${history().length}.`);
    say.forget(); // the next draw's idle line must not replace it
  };
  /** The iterations shown, for tests and the presenter. */
  panel.history = () => history().slice(0, run.shown());
  panel.busy = () => run.computing() || keptPending > 0;
  /** Why the run failed in the worker ('' when it did not). */
  panel.error = () => run.error;

  // Settings only change the state; render() sees the new run spec and replays.
  $('env').addEventListener('change', () => {
    const env = $('env').value;
    store.update({ grid: { env, ...ENV_PRESETS[env], map: null, rewards: '' } });
    sync();
  });
  for (const [k, id] of CHOICES) {
    $(id).addEventListener('change', () => { store.update({ grid: { [k]: $(id).value } }); sync(); });
  }
  for (const [k, id] of NUMBERS) {
    $(id).addEventListener('change', () => {
      const r = check(`grid.${k}`, $(id).value, id);
      if (r.error) { ctx.setStatus(`Grid: ${r.error}`, 'error'); sync(); return; }
      store.update({ grid: { [k]: r.value } });
    });
  }
  $('speed').addEventListener('input', () => { store.record({ grid: { speed: Number($('speed').value) } }); $('speed-out').textContent = `${state.grid.speed}/s`; });
  bindButtons(panel, { play: $('play'), step: $('step'), reset: $('reset'), cancel: $('grid-cancel') });
  $('keep-curve').addEventListener('click', () => {
    const h = panel.history();
    if (!h.length) return;
    kept.push({
      env: envKey(), label: `α = ${fmt(state.alpha)} (${state.grid.mode})`, spec: runSpec(), iterations: h.length, runs: 1,
      mean: h.map((x) => x.average_reward), unconverged: h.flatMap((x, i) => (x.converged === false ? [i + 1] : [])),
    });
    saveKept();
  });
  $('clear-curves').addEventListener('click', () => { kept = kept.filter((k) => k.env !== envKey()); saveKept(); });
  $('reset-map').addEventListener('click', () => store.update({ grid: { map: null, rewards: '' } }));
  $('average-runs').addEventListener('click', () => {
    computeCurves([{ alpha: state.alpha, runs: 10, label: `α = ${fmt(state.alpha)}, 10 ${state.grid.mode} runs` }]);
  });

  /** Kept curves go into the link as their specs (recomputed on open), and into the curve chart. */
  function saveKept() {
    keptVersion++;
    later();
    store.record({ grid: { kept: kept.length ? JSON.stringify(kept.map((k) => ({ l: k.label, s: k.spec, n: k.iterations, r: k.runs }))) : '' } });
  }

  /** Computes curves in a worker and keeps them: `[{alpha, runs, label}]` for
   * the current settings, or `[{spec, iterations, runs, label}]` as stored. */
  function computeCurves(list, message = 'Averaging runs in a worker') {
    const items = list.map((c, i) => ({
      key: i, spec: c.spec ?? runSpec(c.alpha), iterations: c.iterations ?? state.grid.iterations, runs: c.runs, label: c.label,
    }));
    keptPending = items.length;
    $('grid-progress').value = 0;
    ctx.setStatus(`${message}…`, 'busy');
    const t0 = performance.now();
    jobs.start({ job: JOB.CURVES, items: items.map(({ key: k, spec, iterations, runs }) => ({ key: k, spec, iterations, runs })) }, (m) => {
      if (m.type === REPLY.PROGRESS) {
        $('grid-progress').value = m.done / m.total;
        ctx.setStatus(`${message}: ${m.done} of ${m.total} runs…`, 'busy');
      }
      if (m.type === REPLY.LEARNING) {
        const it = items[m.key];
        const env = JSON.stringify(it.spec.env);
        kept = kept.filter((k) => !(k.env === env && k.label === it.label));
        kept.push({ env, label: it.label, spec: it.spec, iterations: it.iterations, runs: it.runs, mean: m.mean, ci95: m.ci95, unconverged: m.unconverged });
        keptPending--;
        saveKept();
      }
      if (m.type === REPLY.DONE) {
        keptPending = 0;
        panel.lastCurvesMs = performance.now() - t0;
        ctx.setStatus(`${message}: done in ${(panel.lastCurvesMs / 1000).toFixed(1)} s.`);
        ctx.emit?.('curves-done');
      }
      if (m.type === REPLY.ERROR) { keptPending = 0; ctx.setStatus(`Runs: ${m.message}`, 'error'); }
    });
  }

  /** The paper's Fig. 4 for the current environment: its α set, 10 runs each. */
  panel.paperCurves = () => {
    const have = new Set(kept.filter((k) => k.env === envKey()).map((k) => k.label));
    const todo = FIGURES.fig4Alphas.map((a) => ({ alpha: a, runs: FIGURES.fig4Runs, label: `α = ${fmt(a)}` })).filter((c) => !have.has(c.label));
    if (todo.length) computeCurves(todo, `Fig. 4 (${state.grid.env}): ${FIGURES.fig4Alphas.length} α × ${FIGURES.fig4Runs} sampled runs in a worker`);
  };
  /** Restores the kept curves of a link. */
  panel.restoreKept = () => {
    if (!state.grid.kept) return;
    let list;
    try { list = JSON.parse(state.grid.kept); } catch { ctx.setStatus('The link\'s kept curves are unreadable; skipped.', 'error'); return; }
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
    const next = { map: state.grid.map, rewards: state.grid.rewards };
    if (tool === 'reward') {
      const v = Number($('edit-reward').value);
      if ($('edit-reward').value === '' || !Number.isFinite(v)) { ctx.setStatus('type the reward for entering the cell first', 'error'); return; }
      const rw = parseRewards(state.grid.rewards).filter(([i]) => i !== cell);
      rw.push([cell, v]);
      next.rewards = rw.map(([i, x]) => `${i}:${x}`).join(',');
    } else {
      const map = view.map.slice();
      if (tool === 'S') for (let i = 0; i < map.length; i++) map[i] = map[i].replace('S', 'F');
      map[r] = map[r].slice(0, c) + tool + map[r].slice(c + 1);
      next.map = map;
    }
    const checked = guard('Grid map', () => api.envView(envSpec(next)));
    if (!checked) return;
    store.update({ grid: next });
    // The view just built is the new environment's (the redraw comes on the next frame): not built twice.
    view = checked;
    viewKey = envKey();
    ctx.setStatus(tool === 'reward' ? `Cell (${r}, ${c}) now rewards ${state.grid.rewards.split(',').pop().split(':')[1]} on entry.` : `Cell (${r}, ${c}) is now ${CELL_NAME[tool] ?? 'free'}.`);
  }

  /** The world's size in units: its cells, and a colour bar unless `bar` is false. */
  function worldSize(bar = true) {
    const isGrid = !!view.map;
    const [rows, cols] = isGrid ? [view.map.length, view.map[0].length] : [1, view.states];
    const cell = Math.min(56, Math.floor(520 / cols));
    const barW = bar ? 96 : 0;
    return { rows, cols, cell, barW, W: Math.max(cols * cell + 20, 340) + barW, H: rows * cell + 44 + (isGrid ? 0 : 30) };
  }

  /** The world of the current view as a chart in figure `id`, `update(it,
   * title, range)` redrawing it in place at iteration `it` (null: the uniform
   * start; `range` {lo, hi}: the colour scale, else its own values'): only the
   * fills that changed, the arrows and the colour bar's labels are touched, so a
   * frame restyles a few dozen nodes instead of building thousands. `fit`
   * (screen px per unit) and `font` size it as the figure shows it. */
  function worldChart({ onClick = null, bar = true, fit = null, font = null } = {}) {
    const v = view;
    const k = v.actions;
    const isGrid = !!v.map;
    const { rows, cols, cell, barW, W, H } = worldSize(bar);
    // (font 16 at least: the world stays legible when two share a slide)
    if (!fit) ({ fit, font } = fixedBox('fig-grid-world', W, H, box));
    const chart = new Chart({ width: W, height: H, scale: fit, title: '', x: { min: 0, max: 1, hideTicks: true }, y: { min: 0, max: 1, ticks: [] }, margin: { l: 10, r: 10, t: 26, b: 18 }, axes: false, fontSize: font(16) });
    chart.fit = fit;
    // The title centred over the cells, clear of the colour bar.
    const heading = svgEl('text', { x: (W - barW) / 2, y: 20, fill: '#222', 'text-anchor': 'middle', 'font-weight': 600 }, chart.svg);
    const g = chart.layer();
    g.setAttribute('stroke', '#fff');
    const marks = svgEl('g', { 'pointer-events': 'none', stroke: 'none' });
    // The arrows: one path per shaft width (probability to 0.1) and one for
    // all heads, a few dozen nodes instead of two per arrow (2 000 on 16×16).
    const arrows = svgEl('g', {}, marks);
    const kinds = [], cells = [], fills = [], centres = [], corners = [];
    const x0 = (W - barW - cols * cell) / 2;
    for (let s = 0; s < v.states; s++) {
      const [r, c] = [Math.floor(s / cols), s % cols];
      const x = x0 + c * cell, y = 26 + r * cell;
      const kind = isGrid ? v.map[r][c] : s === v.start ? 'S' : 'F';
      const rect = svgEl('rect', { x, y, width: cell - 2, height: cell - 2, ...(kind === 'S' ? { stroke: '#2e7d32', 'stroke-width': 3 } : {}) }, g);
      rect.dataset.cell = s;
      kinds.push(kind);
      cells.push(rect);
      svgEl('title', {}, rect);
      centres.push([x + cell / 2 - 1, y + cell / 2 - 1]);
      corners.push([x, y]);
      if (kind in CELL_NAME && kind !== 'S') {
        svgEl('text', { x: x + cell / 2 - 1, y: y + cell / 2 + 5, 'text-anchor': 'middle', fill: kind === 'G' ? '#000' : '#fff', 'font-size': font(18), 'font-weight': 700 }, marks).textContent = kind;
      } else if (!isGrid) svgEl('text', { x: x + cell / 2 - 1, y: y + cell + 16, 'text-anchor': 'middle', 'font-size': font(16) }, marks).textContent = `s${s}`;
    }
    g.appendChild(marks);
    // Cells singled out (the pair's differing greedy actions): a thick dashed frame.
    const outlines = svgEl('g', { class: 'differs', fill: 'none', stroke: '#000', 'stroke-width': 4, 'stroke-dasharray': '7 4', 'pointer-events': 'none' }, g);
    const mark = (states) => outlines.replaceChildren(...states.map((s) => svgEl('rect', { x: corners[s][0] + 2, y: corners[s][1] + 2, width: cell - 6, height: cell - 6 })));
    // A cell's tip is written when the pointer reaches it.
    g.addEventListener('mouseover', (ev) => {
      const s = ev.target?.dataset?.cell;
      if (s !== undefined) ev.target.firstChild.textContent = `state ${s} (${CELL_NAME[kinds[s]] ?? 'free'}): V = ${fmt(values[s], 4)}`;
    });
    if (onClick) {
      chart.svg.addEventListener('click', (ev) => {
        const s = ev.target?.dataset?.cell;
        if (s !== undefined) onClick(Number(s));
      });
    }
    const occupied = (s) => !'HGC#'.includes(kinds[s]);
    const moves = isGrid ? v.moves : [[0, 1], [0, -1]];
    const xy = (x, y) => `${Math.round(x * 10) / 10},${Math.round(y * 10) / 10}`;
    let policy, values, barText = '';
    function update(it, title, range = null) {
      policy = it ? it.policy : Array(v.states * k).fill(1 / k);
      values = it ? it.values : Array(v.states).fill(0);
      heading.textContent = title;
      chart.svg.setAttribute('aria-label', title);
      const vs = values.filter((_, s) => occupied(s));
      const vmin = range?.lo ?? Math.min(...vs), vmax = range?.hi ?? Math.max(...vs);
      const vmid = (vmax + vmin) / 2;
      const vspan = (vmax - vmin) / 2 || 1;
      const shafts = new Map();
      let heads = '';
      for (let s = 0; s < v.states; s++) {
        const kind = kinds[s];
        const fill = !CELL_FILL[kind] || kind === 'S' ? heat((values[s] - vmid) / vspan) : CELL_FILL[kind];
        if (fill !== fills[s]) cells[s].setAttribute('fill', (fills[s] = fill));
        if (kind in CELL_NAME && kind !== 'S') continue;
        const [cx, cy] = centres[s];
        for (let a = 0; a < k; a++) {
          const p = policy[s * k + a];
          if (!(p > 0.01)) continue;
          const [dr, dc] = moves[a];
          const len = p * cell * 0.45;
          const [ex, ey] = [cx + dc * len, cy + dr * len];
          const q = Math.round(p * 10) / 10;
          shafts.set(q, `${shafts.get(q) ?? ''}M${xy(cx, cy)}L${xy(ex, ey)}`);
          const hs = 3 + 3 * p;
          heads += `M${xy(ex + dc * hs, ey + dr * hs)}L${xy(ex - dr * hs, ey + dc * hs)}L${xy(ex + dr * hs, ey - dc * hs)}Z`;
        }
      }
      arrows.replaceChildren(...[...shafts].map(([q, d]) => svgEl('path', { d, fill: 'none', stroke: '#111', 'stroke-width': 1 + 2.5 * q, 'stroke-linecap': 'round' })));
      if (heads) svgEl('path', { d: heads, fill: '#111' }, arrows);
      const labels = [vmin, (vmin + vmax) / 2, vmax].map((x) => fmt(x, 2)).join(' ');
      if (bar && labels !== barText) {
        barText = labels;
        chart.svg.querySelector('.colorbar')?.remove();
        colorBar(chart, { x: W - barW + 6, y: 30, h: rows * cell - 8, lo: vmin, hi: vmax, label: 'V' });
      }
    }
    // The CSV rows (of the iteration drawn last) are built on export only.
    const rowsFn = () => [['state', 'value', ...Array.from({ length: k }, (_, a) => `pi(a=${a})`)],
      ...Array.from({ length: v.states }, (_, s) => [s, values[s], ...policy.slice(s * k, (s + 1) * k)])];
    return { chart, view: v, update, rowsFn, mark, occupied };
  }

  /** Whether figure `id` is in sight: on the stage when presenting (one not
   * made yet is made, for the stage to take), else with its section on screen. */
  function seen(id) {
    if (!ctx.presenting()) return ctx.shows('grid');
    const fig = document.getElementById(id);
    return !fig || $('slide-figs').contains(fig);
  }

  let world = null; // the world chart, for `view`
  function drawWorld(n) {
    const { W, H } = worldSize();
    const { fit } = fixedBox('fig-grid-world', W, H, box);
    const k = JSON.stringify([run.key, n, viewKey, state.grid.env, state.alpha, fit]);
    if (k === drawn.world || !seen('fig-grid-world')) return;
    drawn.world = k;
    panel.draws.world++;
    if (world?.view !== view || world.chart.fit !== fit) {
      world = worldChart({ onClick: editCell });
      figure(box, 'fig-grid-world', view.map ? 'Start: green border; G goal, H hole, C cliff, grey wall. Colour: value V (colour bar); arrow length: action probability.' : 'Chain: forward (→) and back (←) probabilities; colour = value V (colour bar).').show(world.chart.svg, world.rowsFn);
    }
    world.update(history()[n - 1], `${state.grid.env}, α = ${fmt(state.alpha)}, iteration ${n}`);
  }

  function drawCurve(n) {
    // On a presenter slide the chart fills the stage; on the page, 620×330.
    const size = chartBox('fig-grid-curve', 620, 330, box);
    const staged = onStage('fig-grid-curve');
    const k = JSON.stringify([run.key, n, viewKey, state.alpha, state.grid.iterations, keptVersion, size, staged]);
    if (k === drawn.curve || !seen('fig-grid-curve')) return;
    drawn.curve = k;
    panel.draws.curve++;
    const opt = view.optimal_average_reward;
    const h = history().slice(0, n);
    const cur = h.map((x) => x.average_reward);
    const mine = panel.kept();
    const lo = Math.min(opt, ...cur, ...mine.flatMap((c) => c.mean.map((m, i) => m - (c.ci95?.[i] ?? 0))));
    const hi = Math.max(opt, ...cur, ...mine.flatMap((c) => c.mean));
    const pad = (hi - lo) * 0.08 || Math.abs(hi) * 0.5 || 1;
    const len = Math.max(state.grid.iterations, ...mine.map((c) => c.mean.length));
    const c = new Chart({ width: size.w, height: size.h, scale: size.scale, title: 'Average reward J(π) per iteration', margin: { r: staged ? 140 : 180 }, x: { min: 0, max: len, label: 'iteration' }, y: { min: lo - pad, max: hi + pad, label: 'average reward J(π)' } });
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
    const rowsFn = () => {
      const rows = [['iteration', 'current', 'current converged', ...mine.flatMap((kc) => [kc.label, `${kc.label} ci95`])]];
      for (let i = 0; i < len; i++) rows.push([i + 1, cur[i] ?? '', h[i] ? String(h[i].converged) : '', ...mine.flatMap((kc) => [kc.mean[i] ?? '', kc.ci95?.[i] ?? ''])]);
      return rows;
    };
    const f = figure(box, 'fig-grid-curve', 'Learning curves; dashed: optimal average reward; bands: 95% over runs, cut at the optimum (no policy exceeds it); × an iteration whose solver did not converge.');
    f.show(c.svg, rowsFn);
    f.element.dataset.unconverged = JSON.stringify(bad);
  }

  const drawn = { world: '', curve: '' }; // what each chart shows
  /** Draws on the next frame, once however often asked (worker messages arrive faster than frames). */
  const later = nextFrame(() => draw());

  function draw() {
    if (!view) return;
    const n = run.shown();
    // The iteration reached is part of the link.
    if (state.grid.iteration !== n && !run.computing()) store.record({ grid: { iteration: n } });
    const last = history()[n - 1];
    const set = (id, v) => { $(id).textContent = v; };
    set('grid-iteration', n);
    set('grid-eta', last ? fmt(last.eta) : '–');
    set('grid-lambda', last ? fmt(last.lambda, 4) : '–');
    set('grid-reward', last ? fmt(last.average_reward, 5) : '–');
    $('grid-reward').dataset.value = last ? last.average_reward : '';
    set('grid-optimum', fmt(view.optimal_average_reward, 5));
    $('grid-optimum').dataset.value = view.optimal_average_reward;
    set('grid-newton', last ? `${last.newton_steps}${last.converged === false ? ` (${stopped(last)})` : ''}` : '–');
    $('grid-newton').classList.toggle('bad', last?.converged === false);
    set('grid-flow', last ? fmt(last.flow_residual, 2) : '–');
    const busy = run.computing();
    $('grid-cancel').disabled = !busy && !keptPending;
    $('grid').setAttribute('aria-busy', String(busy));
    const done = history().length;
    if (busy && run.wanted > done) say.busy(`Computing iteration ${done + 1} of ${Math.min(run.wanted, iterations())} in the worker… (Cancel stops it)`);
    else if (last?.converged === false) say.warn(n, `Iteration ${n}: the dual solver stopped without converging (${stopped(last)}); its numbers are not a solution.`);
    else say.idle(`Iteration ${n} of ${iterations()}.`);
    if (!ctx.shows('grid')) return;
    drawWorld(n);
    drawCurve(n);
    ctx.emit?.('grid-drawn');
  }

  panel.render = () => {
    // α, the fixed η and the settings restart the run and replay it: from the
    // link's iteration at first, on the same environment where it was.
    const restarted = run.follow(JSON.stringify(runSpec()), (before) => {
      const sameEnv = before && JSON.stringify(JSON.parse(before).env) === envKey();
      restart(!before ? state.grid.iteration : sameEnv ? Math.max(run.shown(), run.wanted) : 0);
    });
    if (!restarted) { ensureView(); later(); }
  };
  /** A world chart of the current view (for the side-by-side pair). */
  panel.worldChart = (opts) => (view ? worldChart(opts) : null);
  panel.worldSize = (bar) => (view ? worldSize(bar) : null);
  panel.seen = seen;
  /** The iteration shown (its number, and it: null before the first). */
  panel.shown = run.shown;
  panel.last = () => history()[run.shown() - 1] ?? null;
  panel.runSpec = runSpec;
  panel.key = () => run.key;
  panel.view = () => view;
  panel.sync = sync;
  sync();
  return panel;
}

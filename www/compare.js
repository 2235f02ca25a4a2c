// Two α side by side on the same environment, seed and iteration: the grid
// panel's run (α) next to a second run (α₂) computed in its own worker.
import { figure, fmt, svgEl } from './plot.js';
import { newWorker, route } from './wasm.js';
import { check } from './state.js';

const $ = (id) => document.getElementById(id);

export function createCompare(ctx, grid) {
  const { state } = ctx;
  const box = $('compare-charts');
  let worker = null;
  let key = '';
  let history = [];
  let requested = 0;
  const panel = {};

  function start(spec) {
    worker?.terminate();
    history = [];
    requested = 0;
    const w = newWorker();
    worker = w;
    route(w, () => worker, (m) => {
      if (m.type === 'iter' && m.index > history.length) { history.push(m.it); draw(); }
      if (m.type === 'error') { ctx.setStatus(`Second α: ${m.message}`, 'error'); w.terminate(); worker = null; }
    });
    w.postMessage({ job: 'grid-start', spec });
  }

  function draw() {
    const view = grid.view();
    if (!view) return;
    const h1 = grid.history();
    const n = h1.length;
    const h2 = history.slice(0, n);
    const a = grid.worldChart(h1[n - 1] ?? null, `α = ${fmt(state.alpha)}, iteration ${n}`);
    const ready = h2.length === n;
    const b = grid.worldChart(ready ? h2[n - 1] ?? null : null, ready ? `α = ${fmt(state.alpha2)}, iteration ${n}` : `α = ${fmt(state.alpha2)}: computing ${h2.length}/${n}…`);
    if (!a || !b) return;
    // One SVG holding both worlds, so the pair scales (and exports) together:
    // side by side, or stacked when that leaves them larger on a 3:2 stage.
    const [w1, h] = [a.chart.w, a.chart.h];
    const side = Math.min(3 / (2 * w1 + 20), 2 / h) >= Math.min(3 / w1, 2 / (2 * h + 20));
    const [W, H] = side ? [2 * w1 + 20, h] : [w1, 2 * h + 20];
    const svg = svgEl('svg', { xmlns: 'http://www.w3.org/2000/svg', viewBox: `0 0 ${W} ${H}`, width: W, height: H, 'font-family': 'system-ui, sans-serif', 'font-size': 16, role: 'img', 'aria-label': 'two α side by side' });
    const g1 = svgEl('g', {}, svg);
    const g2 = svgEl('g', { transform: side ? `translate(${w1 + 20},0)` : `translate(0,${h + 20})` }, svg);
    for (const [g, c] of [[g1, a.chart], [g2, b.chart]]) {
      c.svg.setAttribute('width', w1);
      c.svg.setAttribute('height', h);
      g.appendChild(c.svg);
    }
    const rows = [['state', `V alpha=${state.alpha}`, `V alpha=${state.alpha2}`], ...Array.from({ length: view.states }, (_, s) => [s, h1[n - 1]?.values[s] ?? 0, h2[n - 1]?.values[s] ?? ''])];
    figure(box, 'fig-compare', `Left α = ${fmt(state.alpha)}, right α = ${fmt(state.alpha2)}: same ${state.env}, seed ${state.gseed}, iteration ${n}; each with its own colour bar.`).show(svg, rows);
  }

  $('alpha2').addEventListener('change', () => {
    const r = check('alpha2', $('alpha2').value);
    if (r.error) { ctx.setStatus(`Side by side: ${r.error.replace('alpha2', 'the second α')}`, 'error'); panel.sync(); return; }
    state.alpha2 = r.value;
    ctx.changed();
  });

  panel.render = () => {
    if (!grid.view()) return;
    const spec = grid.runSpec(state.alpha2);
    const k = JSON.stringify(spec);
    if (k !== key) { key = k; start(spec); }
    // The grid run restarts (throttled) while α moves; draw once it has.
    if (JSON.stringify(grid.runSpec()) !== grid.key()) return;
    const n = grid.history().length;
    if (worker && n > requested) { requested = Math.max(n, requested); worker.postMessage({ job: 'grid-to', to: n }); }
    draw();
  };
  /** The second run's iterations against the first's (the presenter's progress bar). */
  panel.progress = () => ({ done: Math.min(history.length, grid.history().length), total: grid.history().length });
  panel.busy = () => worker !== null && history.length < grid.history().length;
  panel.sync = () => { $('alpha2').value = state.alpha2; };
  panel.sync();
  return panel;
}

// Two α side by side on the same environment, seed and iteration: the grid
// panel's run (α) next to a second run (α₂) stepped in its own worker
// (www/stepped-run.js) as far as the grid's is shown.
import { figure, fmt, svgEl } from './plot.js';
import { check } from './url.js';
import { nextFrame } from './dom.js';
import { JOB } from './protocol.js';
import { createSteppedRun } from './stepped-run.js';

const $ = (id) => document.getElementById(id);

/** The message `text` in lines of about `width` characters, broken at spaces (a longer word is cut). */
function wrap(text, width = 40) {
  const lines = [''];
  for (const w of text.split(' ')) {
    const word = w.length > width ? `${w.slice(0, width - 1)}…` : w;
    const i = lines.length - 1;
    if (lines[i] && lines[i].length + word.length >= width) lines.push(word);
    else lines[i] = lines[i] ? `${lines[i]} ${word}` : word;
  }
  return lines;
}

export function createCompare(ctx, grid) {
  const { state, store } = ctx;
  const box = $('compare-charts');
  let spec = null; // the second run's
  let drawn = ''; // what the pair shows
  // draws: redraws of the pair, for tests.
  const panel = { draws: 0 };
  const run = createSteppedRun({
    start: () => ({ job: JOB.GRID_START, spec }),
    stepTo: (to) => ({ job: JOB.GRID_TO, to }),
    limit: () => state.grid.iterations,
    // Its worker starts with the run (iteration 0 is the uniform policy): a refused α₂ says so at once.
    initial: true,
    onChange: () => later(),
    onError: (message) => {
      // The grid run's own error already says it when both fail alike.
      if (message !== grid.error()) ctx.setStatus(`Side by side (α₂ = ${fmt(state.compare.alpha)}): ${message}`, 'error');
    },
  });
  const history = () => run.history;

  /** Draws on the next frame, once however often asked (each message and grid render asks). */
  const later = nextFrame(() => draw());

  /** A `w`×`h` chart titled with why the second run has no world to show. */
  function failedChart(w, h, title) {
    const svg = svgEl('svg', { viewBox: `0 0 ${w} ${h}`, width: w, height: h, role: 'img', 'aria-label': title });
    svgEl('rect', { x: 0, y: 0, width: w, height: h, fill: '#fff' }, svg);
    wrap(title).forEach((line, i) => {
      svgEl('text', { x: w / 2, y: 20 + 22 * i, 'text-anchor': 'middle', 'font-weight': 600, fill: '#b00020' }, svg).textContent = line;
    });
    return svg;
  }

  let pair = null; // {view, a, b, right}: the two world charts in one SVG, for `view`
  let shownPair = null; // what the pair shows (for its CSV)
  function makePair(view) {
    const [a, b] = [grid.worldChart(), grid.worldChart()];
    // One SVG holding both worlds, so the pair scales (and exports) together:
    // side by side, or stacked when that leaves them larger on a 3:2 stage.
    const [w1, h] = [a.chart.w, a.chart.h];
    const side = Math.min(3 / (2 * w1 + 20), 2 / h) >= Math.min(3 / w1, 2 / (2 * h + 20));
    const [W, H] = side ? [2 * w1 + 20, h] : [w1, 2 * h + 20];
    const svg = svgEl('svg', { xmlns: 'http://www.w3.org/2000/svg', viewBox: `0 0 ${W} ${H}`, width: W, height: H, 'font-family': 'system-ui, sans-serif', 'font-size': 16, role: 'img', 'aria-label': 'two α side by side' });
    const left = svgEl('g', {}, svg);
    const right = svgEl('g', { transform: side ? `translate(${w1 + 20},0)` : `translate(0,${h + 20})` }, svg);
    for (const c of [a.chart.svg, b.chart.svg]) {
      c.setAttribute('width', w1);
      c.setAttribute('height', h);
    }
    left.appendChild(a.chart.svg);
    // The CSV rows are built on export only.
    const rowsFn = () => {
      const { it1, it2, alpha, alpha2 } = shownPair;
      return [['state', `V alpha=${alpha}`, `V alpha=${alpha2}`], ...Array.from({ length: view.states }, (_, s) => [s, it1?.values[s] ?? 0, it2?.values[s] ?? ''])];
    };
    return { view, a, b, right, svg, rowsFn };
  }

  function draw() {
    const view = grid.view();
    if (!view || !grid.seen('fig-compare')) return;
    const n = grid.shown();
    const done = Math.min(history().length, n);
    const error = run.error;
    const k = JSON.stringify([grid.key(), run.key, n, done, error, state.alpha, state.compare.alpha, state.grid.env, state.grid.seed]);
    if (k === drawn) return;
    drawn = k;
    panel.draws++;
    const [alpha, alpha2] = [state.alpha, state.compare.alpha];
    const it1 = grid.last();
    const it2 = done === n && !error ? history()[n - 1] ?? null : null;
    shownPair = { it1, it2, alpha, alpha2 };
    const fresh = pair?.view !== view;
    if (fresh) pair = makePair(view);
    pair.a.update(it1, `α = ${fmt(alpha)}, iteration ${n}`);
    if (error) {
      const { w, h } = pair.a.chart;
      pair.right.replaceChildren(failedChart(w, h, `α₂ = ${fmt(alpha2)}: ${error}`));
    } else {
      pair.b.update(it2, done === n ? `α = ${fmt(alpha2)}, iteration ${n}` : `α = ${fmt(alpha2)}: computing ${done}/${n}…`);
      if (pair.b.chart.svg.parentNode !== pair.right) pair.right.replaceChildren(pair.b.chart.svg);
    }
    const f = figure(box, 'fig-compare', `Left α = ${fmt(alpha)}, right α = ${fmt(alpha2)}: same ${state.grid.env}, seed ${state.grid.seed}, iteration ${n}; each with its own colour bar.`);
    if (fresh) f.show(pair.svg, pair.rowsFn);
    ctx.emit?.('compare-drawn');
  }

  $('alpha2').addEventListener('change', () => {
    const r = check('compare.alpha', $('alpha2').value, 'the second α');
    if (r.error) { ctx.setStatus(`Side by side: ${r.error}`, 'error'); panel.sync(); return; }
    store.update({ compare: { alpha: r.value } });
  });

  panel.render = () => {
    if (!grid.view()) return;
    const next = grid.runSpec(state.compare.alpha);
    const k = JSON.stringify(next);
    if (k !== run.key) { spec = next; run.restart(k, 0); }
    // The grid run restarts (throttled) while α moves; step once it has.
    if (JSON.stringify(grid.runSpec()) !== grid.key()) return;
    run.show(grid.shown());
  };
  /** The second run's iterations against the first's (the presenter's progress bar); nothing is pending once it failed. */
  panel.progress = () => (run.failed ? { done: 0, total: 0 } : { done: Math.min(history().length, grid.shown()), total: grid.shown() });
  panel.busy = () => !run.failed && history().length < grid.shown();
  /** Why the second run failed ('' when it did not). */
  panel.error = () => run.error;
  panel.sync = () => { $('alpha2').value = state.compare.alpha; };
  panel.sync();
  return panel;
}

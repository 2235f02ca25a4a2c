// Two α side by side on the same environment, seed and iteration: the grid
// panel's run (α) next to a second run (α₂) stepped in its own worker
// (www/stepped-run.js) as far as the grid's is shown.
import { figure, fixedBox, fmt, onStage, svgEl } from './plot.js';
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

  let pair = null; // {view, fit, a, b, right}: the two world charts in one SVG, for `view` at scale `fit`
  let shownPair = null; // what the pair shows (for its CSV)
  /** The pair's layout: side by side (a phone stacks them), and its scale. */
  function layout() {
    const a = grid.worldSize(false), b = grid.worldSize(true);
    const side = onStage('fig-compare') || innerWidth > 700;
    const [W, H] = side ? [a.W + 20 + b.W, a.H] : [b.W, 2 * a.H + 20];
    return { side, W, H, ...fixedBox('fig-compare', W, H, box) };
  }
  function makePair(view, { side, W, H, fit, font }) {
    // One SVG holding both worlds, so the pair scales (and exports) together;
    // one colour bar, on the right, for both.
    const [a, b] = [grid.worldChart({ bar: false, fit, font }), grid.worldChart({ bar: true, fit, font })];
    const svg = svgEl('svg', { xmlns: 'http://www.w3.org/2000/svg', viewBox: `0 0 ${W} ${H}`, width: Math.round(W * fit), height: Math.round(H * fit), 'font-family': 'system-ui, sans-serif', 'font-size': font(16), role: 'img', 'aria-label': 'two α side by side' });
    const left = svgEl('g', {}, svg);
    const right = svgEl('g', { transform: side ? `translate(${a.chart.w + 20},0)` : `translate(0,${a.chart.h + 20})` }, svg);
    for (const c of [a.chart, b.chart]) {
      c.svg.setAttribute('width', c.w);
      c.svg.setAttribute('height', c.h);
    }
    left.appendChild(a.chart.svg);
    // The CSV rows are built on export only.
    const rowsFn = () => {
      const { it1, it2, alpha, alpha2, differs } = shownPair;
      return [['state', `V alpha=${alpha}`, `V alpha=${alpha2}`, 'greedy actions differ'],
        ...Array.from({ length: view.states }, (_, s) => [s, it1?.values[s] ?? 0, it2?.values[s] ?? '', differs.has(s) ? 'yes' : ''])];
    };
    return { view, fit, a, b, right, svg, rowsFn };
  }

  /** The states (not holes, goals, cliffs or walls) whose greedy actions under the two policies share none. */
  function differing(view, chart, p1, p2) {
    const k = view.actions;
    const best = (p, s) => {
      const row = p.slice(s * k, (s + 1) * k);
      const top = Math.max(...row);
      return row.map((x, a) => (x >= top - 1e-9 ? a : -1)).filter((a) => a >= 0);
    };
    const out = [];
    for (let s = 0; s < view.states; s++) {
      if (!chart.occupied(s)) continue;
      const b2 = new Set(best(p2, s));
      if (!best(p1, s).some((a) => b2.has(a))) out.push(s);
    }
    return out;
  }

  function draw() {
    const view = grid.view();
    if (!view || !grid.seen('fig-compare')) return;
    const n = grid.shown();
    const done = Math.min(history().length, n);
    const error = run.error;
    const shape = layout();
    const k = JSON.stringify([grid.key(), run.key, n, done, error, state.alpha, state.compare.alpha, state.grid.env, state.grid.seed, shape]);
    if (k === drawn) return;
    drawn = k;
    panel.draws++;
    const [alpha, alpha2] = [state.alpha, state.compare.alpha];
    const it1 = grid.last();
    const it2 = done === n && !error ? history()[n - 1] ?? null : null;
    const fresh = pair?.view !== view || pair.fit !== shape.fit;
    if (fresh) pair = makePair(view, shape);
    // One colour scale for both: equal colours are equal values.
    const occupiedValues = (it) => (it ? it.values.filter((_, s) => pair.a.occupied(s)) : [0]);
    const both = [...occupiedValues(it1), ...(it2 ? occupiedValues(it2) : [])];
    const range = { lo: Math.min(...both), hi: Math.max(...both) };
    const differs = it1 && it2 ? differing(view, pair.a, it1.policy, it2.policy) : [];
    shownPair = { it1, it2, alpha, alpha2, differs: new Set(differs) };
    pair.a.update(it1, `α = ${fmt(alpha)}, iteration ${n}`, range);
    pair.a.mark(differs);
    if (error) {
      const { w, h } = pair.b.chart;
      pair.right.replaceChildren(failedChart(w, h, `α₂ = ${fmt(alpha2)}: ${error}`));
    } else {
      pair.b.update(it2, done === n ? `α = ${fmt(alpha2)}, iteration ${n}` : `α = ${fmt(alpha2)}: computing ${done}/${n}…`, range);
      pair.b.mark(differs);
      if (pair.b.chart.svg.parentNode !== pair.right) pair.right.replaceChildren(pair.b.chart.svg);
    }
    const which = it2 ? `; dashed frames: the ${differs.length} cell${differs.length === 1 ? '' : 's'} whose greedy action differs` : '';
    const f = figure(box, 'fig-compare', `Left α = ${fmt(alpha)}, right α = ${fmt(alpha2)}: same ${state.grid.env}, seed ${state.grid.seed}, iteration ${n}; one colour scale for both (the bar on the right)${which}.`);
    f.element.dataset.differs = JSON.stringify(differs);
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
  /** The second run's iterations. */
  panel.history = history;
  panel.sync = () => { $('alpha2').value = state.compare.alpha; };
  panel.sync();
  return panel;
}

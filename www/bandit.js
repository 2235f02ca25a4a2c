// Bandit view (paper Fig. 1): the paper's α rows as small multiples, Q, the
// first iterations and a later one at the current α, and the weight f*′.
import { Chart, chartBox, figure, fixedBox, fmt, PALETTE, svgEl } from './plot.js';
import { weight, weightEdge } from './explain.js';
import { FIGURES } from './store.js';
import { check } from './url.js';

/** Fig. 1's first columns (iterations; the last is `bandit.iterations`); its rows are the catalog's α. */
const FIG1_FIRST = [1, 2, 3, 4];

const $ = (id) => document.getElementById(id);

export function createBandit(ctx) {
  const { api, state, store, guard } = ctx;
  const box = $('bandit-charts');
  const inputs = { arms: $('arms'), seed: $('bandit-seed'), later: $('later'), q: $('q-text') };
  const panel = { lastRenderMs: 0 };

  // (armValues gives a Float64Array, whose map() cannot make rows.)
  const qValues = () => state.bandit.q ?? Array.from(api.armValues({ arms: state.bandit.arms, seed: state.bandit.seed }));

  function sync() {
    inputs.arms.value = state.bandit.q ? state.bandit.q.length : state.bandit.arms;
    inputs.seed.value = state.bandit.seed;
    inputs.later.value = state.bandit.iterations;
    inputs.q.value = qValues().map((v) => +v.toFixed(3)).join(', ');
  }

  // Each box is checked against the page's one table (www/url.js); a
  // refused value names the box and restores the last good one.
  for (const [k, box, name] of [['arms', inputs.arms, 'arms'], ['seed', inputs.seed, 'seed'], ['iterations', inputs.later, 'the later iteration'], ['q', inputs.q, 'Q']]) {
    box.addEventListener('change', () => {
      const r = check(`bandit.${k}`, box.value, name);
      if (r.error) { ctx.setStatus(`Bandit: ${r.error}`, 'error'); sync(); return; }
      // New arms or a new seed draw new arm values.
      store.update({ bandit: { [k]: r.value, ...(k === 'arms' || k === 'seed' ? { q: null } : {}) } });
      sync();
    });
  }
  $('reroll').addEventListener('click', () => {
    store.update({ bandit: { seed: api.randomSeed(), q: null } });
    sync();
  });

  /** Dragging a Q bar sets its value. */
  function attachDrag(chart, q) {
    const svg = chart.svg;
    let arm = -1;
    const valueAt = (ev) => {
      const r = svg.getBoundingClientRect();
      const px = ((ev.clientX - r.left) / r.width) * chart.w;
      const py = ((ev.clientY - r.top) / r.height) * chart.h;
      const i = Math.round(chart.x.min + ((px - chart.m.l) / (chart.w - chart.m.l - chart.m.r)) * (chart.x.max - chart.x.min));
      const v = chart.y.min + ((chart.h - chart.m.b - py) / (chart.h - chart.m.t - chart.m.b)) * (chart.y.max - chart.y.min);
      return [i, Math.max(chart.y.min, Math.min(chart.y.max, +v.toFixed(2)))];
    };
    const setArm = (from, v) => {
      const next = from.slice();
      next[arm] = v;
      store.update({ bandit: { q: next } });
    };
    svg.style.touchAction = 'none';
    svg.addEventListener('pointerdown', (ev) => {
      const [i, v] = valueAt(ev);
      if (i < 0 || i >= q.length) return;
      arm = i;
      svg.setPointerCapture(ev.pointerId);
      setArm(q, v);
    });
    svg.addEventListener('pointermove', (ev) => {
      if (arm < 0) return;
      setArm(state.bandit.q, valueAt(ev)[1]);
      inputs.q.value = state.bandit.q.map((x) => +x.toFixed(3)).join(', ');
    });
    svg.addEventListener('pointerup', () => { arm = -1; sync(); });
  }

  /** The run of `iterations` steps at α on `q`, or undefined with the reason in
   * the status line: a λ solve that did not converge ends the trajectory early. */
  const fullRun = (alpha, q) => guard('Bandit', () => {
    const run = api.banditRun({ step: { alpha, eta: state.eta, q: Array.from(q) }, iterations: state.bandit.iterations });
    if (run.termination !== 'converged') {
      throw new Error(`at α = ${fmt(alpha)} the λ solve of step ${run.lambdas.length + 1} stopped without converging (${run.termination.replace(/_/g, ' ')}); no policy is shown`);
    }
    return run;
  });

  /** Fig. 1 as small multiples: one row per α, iterations as columns, one SVG
   * sized so that its text stays ≥ 24 px when it fills a 1920×1080 slide. */
  let rowsKey = '';
  let rowsSvg = null;
  let markedAlpha = NaN;
  /** Frames the row of the current α (if it is one of the rows) and sets its label in bold. */
  function markRow() {
    if (!rowsSvg || Object.is(markedAlpha, state.alpha)) return;
    markedAlpha = state.alpha;
    for (const e of rowsSvg.querySelectorAll('.row-mark')) e.setAttribute('visibility', Number(e.dataset.alpha) === state.alpha ? 'visible' : 'hidden');
    for (const e of rowsSvg.querySelectorAll('.row-label')) e.setAttribute('font-weight', Number(e.dataset.alpha) === state.alpha ? 700 : 400);
  }
  function drawRows(q) {
    // α matters only through the highlighted row, which is moved, not redrawn.
    const [W, rowH] = [1500, 92];
    // The labels' columns grow with the type where the figure is small on screen.
    const { fit, font } = fixedBox('fig-bandit-rows', W, 44 + rowH * FIGURES.fig1Alphas.length + 6, $('bandit-rows'));
    const size = font(28);
    const top = Math.max(44, size + 16);
    const H = top + rowH * FIGURES.fig1Alphas.length + 6;
    const key = JSON.stringify([q, state.eta, state.bandit.iterations, fit]);
    if (key === rowsKey) { markRow(); return; }
    const runs = FIGURES.fig1Alphas.map((a) => fullRun(a, q));
    if (runs.some((r) => !r)) return;
    rowsKey = key;
    const cols = [...FIG1_FIRST, state.bandit.iterations];
    const [left, right] = [150, 330].map((m) => (m * size) / 28);
    const cw = (W - left - right) / cols.length;
    const c = new Chart({ width: W, height: H, scale: fit, x: { min: 0, max: 1 }, y: { min: 0, max: 1 }, axes: false, margin: { l: 0, r: 0, t: 0, b: 0 } });
    c.svg.setAttribute('font-size', size);
    c.svg.setAttribute('aria-label', `Fig. 1: the policies of ${FIGURES.fig1Alphas.length} values of α after 1–4 and ${state.bandit.iterations} updates`);
    const g = c.layer();
    const k = q.length;
    cols.forEach((n, j) => { svgEl('text', { x: left + cw * (j + 0.5), y: top - 12, 'text-anchor': 'middle', 'font-weight': 600 }, g).textContent = `π${subscript(n)}`; });
    svgEl('text', { x: W - right + 12, y: top - 12, 'font-weight': 600 }, g).textContent = `regime at π${subscript(state.bandit.iterations)}`;
    // Array.from: q may be a Float64Array, whose map would turn the names into NaN.
    const rowsCsv = [['alpha', 'iteration', ...Array.from(q, (_, i) => `arm ${i}`), 'regime']];
    FIGURES.fig1Alphas.forEach((a, r) => {
      const y0 = top + r * rowH;
      const run = runs[r];
      const ymax = Math.max(...cols.flatMap((n) => run.policies[n]));
      svgEl('text', { x: left - 14, y: y0 + rowH / 2 + 0.36 * size, 'text-anchor': 'end', class: 'row-label', 'data-alpha': a }, g).textContent = `α = ${fmt(a)}`;
      svgEl('rect', { x: 2, y: y0 + 2, width: W - 4, height: rowH - 4, fill: 'none', stroke: PALETTE[1], 'stroke-width': 3, class: 'row-mark', 'data-alpha': a, visibility: 'hidden' }, g);
      cols.forEach((n, j) => {
        const p = run.policies[n];
        const x0 = left + j * cw + 8, w = cw - 16, bw = w / k;
        const base = y0 + rowH - 10, h = rowH - 20;
        svgEl('line', { x1: x0, x2: x0 + w, y1: base, y2: base, stroke: '#333', 'stroke-width': 1.5 }, g);
        p.forEach((v, i) => {
          if (v === 0) {
            svgEl('line', { x1: x0 + i * bw + 1, x2: x0 + (i + 1) * bw - 1, y1: base + 3, y2: base + 3, stroke: '#d00000', 'stroke-width': 5 }, g);
          } else {
            svgEl('rect', { x: x0 + i * bw + 1, y: base - (h * v) / ymax, width: bw - 2, height: (h * v) / ymax, fill: j === cols.length - 1 ? PALETTE[1] : PALETTE[0] }, g);
          }
        });
        rowsCsv.push([a, n, ...p, run.regimes[n]]);
      });
      const label = run.regimes[state.bandit.iterations];
      const t = svgEl('text', { x: W - right + 12, y: y0 + rowH / 2 + 0.36 * size, class: 'regime' }, g);
      const [first, second] = label.split(' (');
      t.textContent = first;
      if (second) {
        t.setAttribute('y', y0 + rowH / 2 - 0.22 * size);
        svgEl('tspan', { x: W - right + 12, dy: 1.15 * size }, t).textContent = `(${second}`;
      }
      t.dataset.alpha = a;
    });
    rowsSvg = c.svg;
    markedAlpha = NaN;
    markRow();
    const f = figure($('bandit-rows'), 'fig-bandit-rows', `Fig. 1: one row per α (the paper's set), policies after 1–4 and ${state.bandit.iterations} updates at η = ${fmt(state.eta)}; each row scaled to its largest bar; red tick: probability exactly 0.`);
    f.show(c.svg, rowsCsv);
    f.element.dataset.rows = JSON.stringify(FIGURES.fig1Alphas.map((a, r) => ({ alpha: a, regime: runs[r].regimes[state.bandit.iterations], policies: cols.map((n) => runs[r].policies[n]) })));
  }

  /** f*′ for the current α, the clamp or domain edge, and where the arms of
   * the first update fall on it. */
  function drawWeight(q, run) {
    const a = state.alpha;
    const ys = Array.from({ length: 201 }, (_, i) => -4 + i * 0.04);
    const b = chartBox('fig-weight', 480, 300, box);
    const c = new Chart({ width: b.w, height: b.h, scale: b.scale, margin: { r: 130 }, title: `weight f*′(y) at α = ${fmt(a)}`, x: { min: -4, max: 4, label: 'y = (Q(a) − λ)/η' }, y: { min: 0, max: 4, label: 'weight f*′(y)' } });
    c.line(ys.map((y) => [y, Math.exp(y)]), { color: '#777', width: 1.5, dash: '5 4' });
    const e = weightEdge(a);
    if (e && e.y >= -4 && e.y <= 4) {
      c.line([[e.y, 0], [e.y, 4]], { color: '#000', width: 1.5, dash: '2 3' });
      c.text(c.sx(e.y) + (e.kind === 'clamp' ? 4 : -4), c.h - c.m.b - 8, e.kind === 'clamp' ? 'clamp: 0 below' : 'domain edge', { 'text-anchor': e.kind === 'clamp' ? 'start' : 'end' });
    } else if (e) {
      c.text(c.m.l + 6, c.m.t + 14, `${e.kind === 'clamp' ? 'clamp' : 'edge'} at y = ${fmt(e.y)} (off this scale)`);
    }
    // Past the edge the weight is infinite: the curve leaves the frame there.
    c.line(ys.map((y) => [y, weight(a, y)]), { color: PALETTE[1], width: 3 });
    // Each arm at its y, at the height of the weight the solver gave it
    // (π₁/π₀: exact even where 1 + (α−1)y is at the float resolution).
    const lam = run.lambdas[0];
    q.forEach((v, i) => {
      const y = (v - lam) / state.eta;
      const w = run.policies[1][i] * q.length;
      if (y >= -4 && y <= 4) c.point(y, Math.min(w, 4), { color: w === 0 ? '#d00000' : '#000', r: 4 });
    });
    c.legend([[`α = ${fmt(a)}`, PALETTE[1]], ['KL: eʸ', '#777'], ['arms, step 1', '#000']]);
    const f = figure(box, 'fig-weight', 'The weight each arm\'s probability is multiplied by; dots: the arms at the first update (red: weight 0, eliminated); ▲: the curve leaves the scale.');
    f.show(c.svg, [['y', 'weight'], ...ys.map((y) => [y, weight(a, y)])]);
  }

  let lastQ = '';
  let weightTimer = 0;
  let rowsTimer = 0;
  panel.render = () => {
    const t0 = performance.now();
    const q = qValues();
    // Off screen, only the numbers (regime, λ) follow; the charts wait.
    const visible = ctx.shows('bandit');
    // Fig. 1's rows (9 α, ~500 nodes when η moves) in a task of their own, as the weight chart.
    clearTimeout(rowsTimer);
    if (visible) rowsTimer = setTimeout(() => drawRows(q), 0);
    const run = fullRun(state.alpha, q);
    if (!run) return;
    panel.lastRun = run;
    const label = run.regimes[state.bandit.iterations];
    $('regime').textContent = label;
    $('regime').dataset.regime = label;
    ctx.setRegime?.(label);
    if (!visible) {
      const later = document.getElementById('fig-bandit-later');
      if (later) later.dataset.policy = JSON.stringify(run.policies[state.bandit.iterations]);
      return;
    }
    const k = q.length;
    const qlim = Math.max(1, ...q.map(Math.abs)) * 1.1;
    const size = (id) => { const b = chartBox(id, 300, 200, box); return { width: b.w, height: b.h, scale: b.scale }; };
    // Q and the uniform π₀ do not depend on α or η: redraw them only when Q changes.
    const qKey = JSON.stringify([q, size('fig-bandit-q')]);
    const redrawQ = qKey !== lastQ;
    lastQ = qKey;
    const qc = redrawQ && new Chart({
      ...size('fig-bandit-q'), title: 'Q (drag the bars)',
      x: { min: -0.5, max: k - 0.5, label: 'arm', ticks: k <= 12 ? [...Array(k).keys()] : undefined },
      y: { min: -qlim, max: qlim, label: 'Q' },
    });
    if (redrawQ) {
      qc.bars(q, { color: '#555', zeroColor: null });
      attachDrag(qc, q);
      figure(box, 'fig-bandit-q', 'Arm values').show(qc.svg, [['arm', 'Q'], ...q.map((v, i) => [i, v])]);
    }

    const shown = [0, 1, 2, 3, 4, state.bandit.iterations];
    const ymax = Math.min(1, Math.max(...shown.flatMap((n) => run.policies[n])) * 1.1);
    shown.forEach((n, j) => {
      const p = run.policies[n];
      const lam = n > 0 ? `, λ = ${fmt(run.lambdas[n - 1])}` : ' (uniform)';
      const id = j === 5 ? 'fig-bandit-later' : `fig-bandit-pi${n}`;
      const c = new Chart({
        ...size(id), title: `π${subscript(n)}${lam}`,
        x: { min: -0.5, max: k - 0.5, label: 'arm', ticks: k <= 12 ? [...Array(k).keys()] : undefined },
        y: { min: 0, max: ymax, label: 'probability' },
      });
      c.bars(p, { color: PALETTE[j === 5 ? 1 : 0] });
      const f = figure(box, id, `Policy after ${n} iteration${n === 1 ? '' : 's'} — ${run.regimes[n]}`);
      f.show(c.svg, [['arm', 'Q', 'probability'], ...p.map((v, i) => [i, q[i], v])]);
      f.element.dataset.policy = JSON.stringify(p);
    });
    // The weight chart in its own task: no single task draws everything.
    clearTimeout(weightTimer);
    weightTimer = setTimeout(() => drawWeight(q, run), 0);
    panel.lastRenderMs = performance.now() - t0;
  };
  panel.sync = sync;
  sync();
  return panel;
}

function subscript(n) {
  return String(n).replace(/\d/g, (d) => '₀₁₂₃₄₅₆₇₈₉'[d]);
}

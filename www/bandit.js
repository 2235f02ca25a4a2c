// Bandit view (paper Fig. 1): Q, π₀ and the first iterations and a later one.
import { Chart, figure, fmt, PALETTE } from './plot.js';

const $ = (id) => document.getElementById(id);

export function createBandit(ctx) {
  const { api, state, guard } = ctx;
  const box = $('bandit-charts');
  const inputs = { arms: $('arms'), seed: $('bandit-seed'), later: $('later'), q: $('q-text') };
  const panel = { lastRenderMs: 0 };

  const qValues = () => state.q ?? api.armValues({ arms: state.arms, seed: state.seed });

  function sync() {
    inputs.arms.value = state.q ? state.q.length : state.arms;
    inputs.seed.value = state.seed;
    inputs.later.value = state.later;
    inputs.q.value = qValues().map((v) => +v.toFixed(3)).join(', ');
  }

  inputs.arms.addEventListener('change', () => {
    const k = Number(inputs.arms.value);
    if (!Number.isInteger(k) || k < 2 || k > 50) { ctx.setStatus('arms must be an integer in [2, 50]', 'error'); sync(); return; }
    state.arms = k;
    state.q = null;
    sync();
    ctx.changed();
  });
  inputs.seed.addEventListener('change', () => {
    const s = Number(inputs.seed.value);
    if (!Number.isInteger(s) || s < 0 || s > 2 ** 32 - 1) { ctx.setStatus('seed must be an integer in [0, 2³²)', 'error'); sync(); return; }
    state.seed = s;
    state.q = null;
    sync();
    ctx.changed();
  });
  inputs.later.addEventListener('change', () => {
    const n = Number(inputs.later.value);
    if (!Number.isInteger(n) || n < 5 || n > 1000) { ctx.setStatus('the later iteration must be an integer in [5, 1000]', 'error'); sync(); return; }
    state.later = n;
    ctx.changed();
  });
  inputs.q.addEventListener('change', () => {
    const q = inputs.q.value.split(/[,\s]+/).filter(Boolean).map(Number);
    if (q.length < 2 || q.length > 50 || !q.every((v) => Number.isFinite(v) && Math.abs(v) <= 1e6)) {
      ctx.setStatus('Q must be 2 to 50 finite numbers (|Q| ≤ 1e6), separated by commas', 'error');
      sync();
      return;
    }
    state.q = q;
    sync();
    ctx.changed();
  });
  $('reroll').addEventListener('click', () => {
    state.seed = api.randomSeed();
    state.q = null;
    sync();
    ctx.changed();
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
    svg.style.touchAction = 'none';
    svg.addEventListener('pointerdown', (ev) => {
      const [i, v] = valueAt(ev);
      if (i < 0 || i >= q.length) return;
      arm = i;
      svg.setPointerCapture(ev.pointerId);
      state.q = q.slice();
      state.q[arm] = v;
      ctx.changed();
    });
    svg.addEventListener('pointermove', (ev) => {
      if (arm < 0) return;
      state.q[arm] = valueAt(ev)[1];
      inputs.q.value = state.q.map((x) => +x.toFixed(3)).join(', ');
      ctx.changed();
    });
    svg.addEventListener('pointerup', () => { arm = -1; sync(); });
  }

  panel.render = () => {
    const t0 = performance.now();
    const q = qValues();
    const run = guard(() => api.banditRun({ step: { alpha: state.alpha, eta: state.eta, q: Array.from(q) }, iterations: state.later }));
    if (!run) return;
    const k = q.length;
    const qlim = Math.max(1, ...q.map(Math.abs)) * 1.1;
    const size = { width: 300, height: 190 };
    const qc = new Chart({
      ...size, title: 'Q (drag the bars)',
      x: { min: -0.5, max: k - 0.5, label: 'arm', ticks: k <= 12 ? [...Array(k).keys()] : undefined },
      y: { min: -qlim, max: qlim, label: 'Q' },
    });
    qc.bars(q, { color: '#555', zeroColor: null });
    attachDrag(qc, q);
    figure(box, 'fig-bandit-q', 'Arm values').show(qc.svg, [['arm', 'Q'], ...q.map((v, i) => [i, v])]);

    const shown = [0, 1, 2, 3, 4, state.later];
    const ymax = Math.min(1, Math.max(...shown.flatMap((n) => run.policies[n])) * 1.1);
    shown.forEach((n, j) => {
      const p = run.policies[n];
      const lam = n > 0 ? `, λ = ${fmt(run.lambdas[n - 1])}` : ' (uniform)';
      const c = new Chart({
        ...size, title: `π${subscript(n)}${lam}`,
        x: { min: -0.5, max: k - 0.5, label: 'arm', ticks: k <= 12 ? [...Array(k).keys()] : undefined },
        y: { min: 0, max: ymax, label: 'probability' },
      });
      c.bars(p, { color: PALETTE[j === 5 ? 1 : 0] });
      const id = j === 5 ? 'fig-bandit-later' : `fig-bandit-pi${n}`;
      const f = figure(box, id, `Policy after ${n} iteration${n === 1 ? '' : 's'} — ${run.regimes[n]}`);
      f.show(c.svg, [['arm', 'Q', 'probability'], ...p.map((v, i) => [i, q[i], v])]);
      f.element.dataset.policy = JSON.stringify(p);
    });
    $('regime').textContent = run.regimes[state.later];
    $('regime').dataset.regime = run.regimes[state.later];
    panel.lastRenderMs = performance.now() - t0;
  };
  panel.sync = sync;
  sync();
  return panel;
}

function subscript(n) {
  return String(n).replace(/\d/g, (d) => '₀₁₂₃₄₅₆₇₈₉'[d]);
}

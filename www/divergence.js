// Divergence view (Appendix A, Fig. A1): f_α for the current α, and the
// α-divergences as points on the parabola y = α(α − 1).
import { Chart, chartBox, figure, fmt, PALETTE } from './plot.js';
import { NAMED } from './names.js';

const $ = (id) => document.getElementById(id);

export function createDivergence(ctx) {
  const { api, state, guard } = ctx;
  const box = $('div-charts');
  const xs = Array.from({ length: 301 }, (_, i) => i * (4 / 300));
  const panel = {};
  let last = '';

  panel.render = () => {
    const box1 = chartBox('fig-generator', 460, 300, box), box2 = chartBox('fig-parabola', 460, 300, box);
    const key = JSON.stringify([state.alpha, box1, box2]);
    if (key === last || !ctx.shows('divergence')) return;
    last = key;
    const f = guard('Divergences', () => api.generatorCurve({ alpha: state.alpha, xs }));
    const kl = guard('Divergences', () => api.generatorCurve({ alpha: 1, xs }));
    if (!f || !kl) return;
    const c = new Chart({ width: box1.w, height: box1.h, scale: box1.scale, margin: { r: 110 }, title: `f_α(x) at α = ${fmt(state.alpha)}`, x: { min: 0, max: 4, label: 'x = π/π₀' }, y: { min: 0, max: 3, label: 'f_α(x)' } });
    c.line(xs.map((x, i) => [x, kl[i]]), { color: '#999', width: 1.5, dash: '5 4' });
    c.line(xs.map((x, i) => [x, f[i]]), { color: PALETTE[1], width: 2.5 });
    c.legend([[`α = ${fmt(state.alpha)}`, PALETTE[1]], ['KL (α = 1)', '#999']]);
    figure(box, 'fig-generator', 'The generator f_α; f(1) = f′(1) = 0, f″(1) = 1 for every α; ▲: the curve leaves the scale (it is clipped, not flat)').show(c.svg,
      [['x', `f_alpha(${state.alpha})`, 'f_1'], ...xs.map((x, i) => [x, f[i], kl[i]])]);

    const as = Array.from({ length: 201 }, (_, i) => -1.5 + i * (4 / 200));
    const p = new Chart({ width: box2.w, height: box2.h, scale: box2.scale, title: 'α-divergences on y = α(α − 1)', x: { min: -1.5, max: 2.5, label: 'α' }, y: { min: -0.5, max: 4, label: 'α(α − 1)' } });
    p.line(as.map((a) => [a, a * (a - 1)]), { color: '#555', width: 1.5 });
    for (const [a, name] of NAMED) p.point(a, a * (a - 1), { color: PALETTE[0], label: name, dy: a === 0.5 ? 16 : -8 });
    const a = state.alpha;
    if (a >= -1.5 && a <= 2.5) {
      p.point(a, a * (a - 1), { color: PALETTE[1], r: 6 });
    } else {
      p.text(p.w / 2, p.m.t + 14, `current α = ${fmt(a)} is off this scale (α(α − 1) = ${fmt(a * (a - 1))})`, { 'text-anchor': 'middle', fill: PALETTE[1] });
    }
    figure(box, 'fig-parabola', 'Reverse pairs sit symmetrically about α = ½ (Hellinger)').show(p.svg,
      [['alpha', 'name', 'alpha(alpha-1)'], ...NAMED.map(([x, n]) => [x, n, x * (x - 1)]), [a, 'current', a * (a - 1)]]);
  };
  return panel;
}

// The pendulum (gymnasium's Pendulum-v1: θ = 0 upright, θ grows
// counter-clockwise) drawn as SVG and animated with requestAnimationFrame
// along a rollout of the mean policy: one step per dt (the catalog's 0.05 s)
// of wall time, as the dynamics integrate. The torque acting (the action clipped to ±2) is
// an arc around the pivot whose sweep is |u|/2 of the largest, with an arrow
// head in the direction it turns.
import { Chart, svgEl, fmt } from './plot.js';
import { PENDULUM } from './store.js';

/** The arc's sweep at the torque bound (radians). */
const FULL_SWEEP = 1.6 * Math.PI;
/** A pause (s) at the end of the rollout before it starts again. */
const HOLD = 1;

/** The rod's end for angle θ, radius r about (cx, cy) in SVG coordinates (y down). */
export function tip(theta, r, cx, cy) {
  return [cx - r * Math.sin(theta), cy - r * Math.cos(theta)];
}

/** The arc for torque u about (cx, cy): from the top, counter-clockwise for
 * u > 0, sweeping |u|/max torque of FULL_SWEEP; '' for u = 0. */
export function torqueArc(u, r, cx, cy) {
  const c = Math.max(-PENDULUM.maxTorque, Math.min(PENDULUM.maxTorque, u));
  const sweep = (Math.abs(c) / PENDULUM.maxTorque) * FULL_SWEEP;
  if (!(sweep > 1e-3)) return { d: '', head: '' };
  const dir = Math.sign(c);
  const a0 = 0, a1 = dir * sweep;
  const [x0, y0] = tip(a0, r, cx, cy), [x1, y1] = tip(a1, r, cx, cy);
  // SVG sweep-flag 0 is counter-clockwise on screen (y down).
  const d = `M${x0.toFixed(1)},${y0.toFixed(1)} A${r},${r} 0 ${sweep > Math.PI ? 1 : 0} ${dir > 0 ? 0 : 1} ${x1.toFixed(1)},${y1.toFixed(1)}`;
  // The head: a triangle at the arc's end pointing along the turn.
  const tx = -Math.cos(a1) * dir, ty = Math.sin(a1) * dir; // tangent (screen) of increasing angle × dir
  const nx = -Math.sin(a1), ny = -Math.cos(a1); // outward normal
  const h = 9;
  const head = `M${(x1 + tx * h).toFixed(1)},${(y1 + ty * h).toFixed(1)} L${(x1 + nx * h * 0.6).toFixed(1)},${(y1 + ny * h * 0.6).toFixed(1)} L${(x1 - nx * h * 0.6).toFixed(1)},${(y1 - ny * h * 0.6).toFixed(1)}Z`;
  return { d, head };
}

/**
 * An animated pendulum chart of `size` units. `set(rollout)` replaces the
 * steps shown ({steps: [{state: [θ, θ̇], action: [u], reward}]}); `frame(now)`
 * draws the step due at time `now` (ms) and returns its index.
 */
export function createPendulumChart({ size = 300, scale = 1, title = '' } = {}) {
  const chart = new Chart({ width: size, height: size, scale, title, x: { min: 0, max: 1, hideTicks: true }, y: { min: 0, max: 1, ticks: [] }, axes: false, margin: { l: 0, r: 0, t: 0, b: 0 } });
  chart.svg.setAttribute('aria-label', title || 'the pendulum under the mean policy');
  const cx = size / 2, cy = size / 2 + 8, r = size * 0.3;
  const g = chart.layer();
  svgEl('circle', { cx, cy, r: r * 1.08, fill: 'none', stroke: '#c4c4c4', 'stroke-dasharray': '3 3' }, g);
  // Upright (the goal) marked at the top.
  svgEl('line', { x1: cx, y1: cy - r * 1.2, x2: cx, y2: cy - r * 0.92, stroke: '#2e7d32', 'stroke-width': 3 }, g);
  const arc = svgEl('path', { d: '', fill: 'none', stroke: '#d62728', 'stroke-width': 5, 'stroke-linecap': 'round', class: 'torque' }, g);
  const head = svgEl('path', { d: '', fill: '#d62728', class: 'torque-head' }, g);
  const rod = svgEl('line', { x1: cx, y1: cy, x2: cx, y2: cy + r, stroke: '#1b1b1b', 'stroke-width': 7, 'stroke-linecap': 'round', class: 'rod' }, g);
  const bob = svgEl('circle', { cx, cy: cy + r, r: 11, fill: '#1f77b4' }, g);
  svgEl('circle', { cx, cy, r: 5, fill: '#1b1b1b' }, g);
  const readout = svgEl('text', { x: 8, y: size - 26, fill: '#222' }, chart.svg);
  const readout2 = svgEl('text', { x: 8, y: size - 8, fill: '#222' }, chart.svg);
  let steps = [];
  let start = null;
  let shown = -1;

  function draw(i) {
    const s = steps[i];
    if (!s) return;
    const [theta, dot] = s.state;
    const u = s.action[0];
    const [x, y] = tip(theta, r, cx, cy);
    rod.setAttribute('x2', x.toFixed(1));
    rod.setAttribute('y2', y.toFixed(1));
    bob.setAttribute('cx', x.toFixed(1));
    bob.setAttribute('cy', y.toFixed(1));
    const a = torqueArc(u, r * 0.45, cx, cy);
    arc.setAttribute('d', a.d);
    head.setAttribute('d', a.head);
    const wrapped = Math.atan2(Math.sin(theta), Math.cos(theta));
    const two = (v) => (Math.abs(v) < 5e-3 ? '0' : fmt(v, 2));
    readout.textContent = `t = ${(i * PENDULUM.dt).toFixed(2)} s   θ = ${two(wrapped)}   θ̇ = ${two(dot)}`;
    const clipped = Math.abs(u) > PENDULUM.maxTorque ? ` (clipped to ${fmt(Math.sign(u) * PENDULUM.maxTorque)})` : '';
    readout2.textContent = `torque u = ${two(u)}${clipped}`;
    chart.svg.dataset.step = i;
    chart.svg.dataset.theta = theta;
  }

  return {
    svg: chart.svg,
    /** New steps (the next iterate's rollout): the clock runs on, so the
     * motion continues at the same time t under the new policy. */
    set(rollout) {
      steps = rollout?.steps ?? [];
      const i = Math.max(0, Math.min(steps.length - 1, shown));
      draw(i);
      shown = i;
    },
    /** Draws the step due at `now`; the index drawn. */
    frame(now) {
      if (!steps.length) return -1;
      if (start === null) start = now;
      const period = steps.length * PENDULUM.dt + HOLD;
      const t = ((now - start) / 1000) % period;
      const i = Math.min(steps.length - 1, Math.floor(t / PENDULUM.dt));
      if (i !== shown) {
        draw(i);
        shown = i;
      }
      return i;
    },
    /** Draws step `i` (a still, e.g. for reduced motion). */
    still(i) { draw(i); shown = i; },
  };
}

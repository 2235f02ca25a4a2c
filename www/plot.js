// Small SVG plotting: a chart with axes, lines, bands, bars and markers, in a
// <figure> with one export menu (PNG / SVG / CSV). Styles are attributes, not
// CSS, so an exported SVG looks the same outside the page. Values outside the
// y range are clipped visibly: the line leaves the frame with a ▲/▼ mark
// instead of running flat along the edge.

import { el as htmlEl } from './dom.js';

const NS = 'http://www.w3.org/2000/svg';
export const PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf',
  '#8c564b', '#e377c2', '#7f7f7f', '#bcbd22', '#393b79', '#637939', '#843c39'];

function el(name, attrs = {}, parent = null) {
  const e = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

/** `title` as one line, or as two split at the space nearest its middle when
 * its estimated width (0.6 em a character, bold) exceeds `width`. */
function titleLines(title, width, fontSize) {
  if (!title || 0.6 * fontSize * title.length <= width - 8) return title ? [title] : [];
  const spaces = [...title.matchAll(/ /g)].map((m) => m.index);
  if (!spaces.length) return [title];
  const cut = spaces.reduce((a, b) => (Math.abs(b - title.length / 2) < Math.abs(a - title.length / 2) ? b : a));
  return [title.slice(0, cut), title.slice(cut + 1)];
}

/** Round, human ticks covering [lo, hi]. */
export function ticks(lo, hi, count = 5) {
  if (!(hi > lo)) return [lo];
  const step0 = (hi - lo) / count;
  const mag = 10 ** Math.floor(Math.log10(step0));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= step0) ?? 10 * mag;
  const out = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) out.push(+t.toPrecision(12));
  return out;
}

export function fmt(v, digits = 3) {
  if (!Number.isFinite(v)) return v > 0 ? '∞' : v < 0 ? '−∞' : '–';
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e4 || a < 1e-3) return v.toExponential(Math.max(0, digits - 1)).replace('-', '−');
  return (+v.toPrecision(digits)).toString().replace('-', '−');
}

/**
 * A chart: `new Chart({width, height, x: {min, max, label}, y: {...}})`, in
 * chart units (12-unit text); `scale` is the screen pixels per unit.
 */
export class Chart {
  constructor(opts) {
    const { width = 380, height = 230, scale = 1, title = '', x, y, margin, axes = true, fontSize = 12 } = opts;
    this.w = width;
    this.h = height;
    // A title wider than the chart (a narrow slide column) takes two lines.
    const lines = titleLines(title, width, fontSize);
    this.m = { l: 52, r: 12, t: title ? 24 + (lines.length - 1) * (fontSize + 2) : 10, b: 40, ...margin };
    this.x = x;
    this.y = y;
    this.svg = el('svg', {
      xmlns: NS, viewBox: `0 0 ${width} ${height}`, width: Math.round(width * scale), height: Math.round(height * scale),
      'font-family': 'system-ui, sans-serif', 'font-size': fontSize, role: 'img', 'aria-label': title,
    });
    el('rect', { x: 0, y: 0, width, height, fill: '#fff' }, this.svg);
    lines.forEach((line, i) => {
      el('text', { x: width / 2, y: fontSize + 4 + i * (fontSize + 2), 'text-anchor': 'middle', 'font-weight': 600 }, this.svg).textContent = line;
    });
    if (axes) this.axes();
    this.plot = el('g', {}, this.svg);
  }

  sx(v) {
    const { min, max } = this.x;
    return this.m.l + ((v - min) / (max - min)) * (this.w - this.m.l - this.m.r);
  }

  sy(v) {
    const { min, max } = this.y;
    const c = Math.min(max, Math.max(min, v));
    return this.h - this.m.b - ((c - min) / (max - min)) * (this.h - this.m.t - this.m.b);
  }

  axes() {
    const g = el('g', { stroke: '#333', 'stroke-width': 1 }, this.svg);
    const [x0, x1, y0, y1] = [this.m.l, this.w - this.m.r, this.h - this.m.b, this.m.t];
    el('line', { x1: x0, y1: y0, x2: x1, y2: y0 }, g);
    el('line', { x1: x0, y1: y0, x2: x0, y2: y1 }, g);
    const label = (txt, attrs) => { el('text', { fill: '#222', stroke: 'none', ...attrs }, this.svg).textContent = txt; };
    if (!this.x.hideTicks) {
      for (const t of this.x.ticks ?? ticks(this.x.min, this.x.max)) {
        const px = this.sx(t);
        el('line', { x1: px, y1: y0, x2: px, y2: y0 + 4 }, g);
        label(this.x.tickFormat ? this.x.tickFormat(t) : fmt(t), { x: px, y: y0 + 16, 'text-anchor': 'middle' });
      }
    }
    for (const t of this.y.ticks ?? ticks(this.y.min, this.y.max, 4)) {
      const py = this.sy(t);
      el('line', { x1: x0 - 4, y1: py, x2: x0, y2: py }, g);
      el('line', { x1: x0, y1: py, x2: x1, y2: py, stroke: '#c4c4c4', 'stroke-dasharray': '3 3' }, g);
      label(this.y.tickFormat ? this.y.tickFormat(t) : fmt(t), { x: x0 - 6, y: py + 4, 'text-anchor': 'end' });
    }
    if (this.x.label) label(this.x.label, { x: (x0 + x1) / 2, y: this.h - 6, 'text-anchor': 'middle' });
    if (this.y.label) {
      label(this.y.label, { x: 12, y: (y0 + y1) / 2, 'text-anchor': 'middle', transform: `rotate(-90 12 ${(y0 + y1) / 2})` });
    }
  }

  /** An SVG path through `points`; gaps at non-finite values. Stretches
   * outside the y range are cut where they cross the frame, and each cut is
   * remembered in `this.cuts` so `line()` can mark it. */
  path(points) {
    const { min, max } = this.y;
    const out = (y) => (y > max ? 1 : y < min ? -1 : 0);
    let d = '';
    let pen = false;
    let prev = null;
    const cuts = [];
    const put = (x, y) => { d += `${pen ? 'L' : 'M'}${this.sx(x).toFixed(1)},${this.sy(y).toFixed(1)}`; pen = true; };
    for (const [x, y] of points) {
      if (!Number.isFinite(x) || Number.isNaN(y)) { pen = false; prev = null; continue; }
      const o = out(y);
      if (prev) {
        const [px, py, po] = prev;
        if (po !== o) {
          // Cross each edge between the two points (both edges for a jump across).
          for (const edge of [po, o]) {
            if (edge === 0) continue;
            const b = edge > 0 ? max : min;
            const t = Number.isFinite(py) && Number.isFinite(y) ? (b - py) / (y - py) : edge === po ? 0 : 1;
            const cx = px + (x - px) * t;
            if (edge === po) { pen = false; put(cx, b); } else { put(cx, b); pen = false; }
            cuts.push([cx, edge]);
          }
        }
      }
      if (o === 0) put(x, y);
      prev = [x, y, o];
    }
    this.cuts = cuts;
    return d;
  }

  line(points, { color = PALETTE[0], width = 2, dash = '', cls = '' } = {}) {
    const p = el('path', { d: this.path(points), fill: 'none', stroke: color, 'stroke-width': width, 'stroke-dasharray': dash }, this.plot);
    if (cls) p.setAttribute('class', cls);
    // Where the line leaves the frame: a triangle pointing off scale.
    for (const [x, edge] of this.cuts) {
      const px = this.sx(x), py = this.sy(edge > 0 ? this.y.max : this.y.min);
      const s = 6 * edge;
      el('path', { d: `M${px - 6},${py + s} L${px + 6},${py + s} L${px},${py - s * 0.4}Z`, fill: color, class: 'off-scale' }, this.plot);
    }
    return p;
  }

  /** An × at (x, y), e.g. an iteration whose solver did not converge. */
  cross(x, y, { color = '#d00000', size = 6, cls = '' } = {}) {
    const [px, py] = [this.sx(x), this.sy(y)];
    el('path', { d: `M${px - size},${py - size}L${px + size},${py + size}M${px - size},${py + size}L${px + size},${py - size}`, stroke: color, 'stroke-width': 3, class: cls }, this.plot);
  }

  /** A filled band between `lo` and `hi` over `xs`. */
  band(xs, lo, hi, color = PALETTE[0]) {
    const up = xs.map((x, i) => [x, hi[i]]);
    const down = xs.map((x, i) => [x, lo[i]]).reverse();
    const d = this.path(up) + this.path(down).replace(/^M/, 'L') + 'Z';
    // Dense enough to survive a projector, with its edges drawn.
    el('path', { d, fill: color, 'fill-opacity': 0.3, stroke: color, 'stroke-opacity': 0.6, 'stroke-width': 0.8 }, this.plot);
  }

  hline(y, { color = '#444', dash = '6 4', label = '' } = {}) {
    const py = this.sy(y);
    el('line', { x1: this.m.l, x2: this.w - this.m.r, y1: py, y2: py, stroke: color, 'stroke-dasharray': dash, 'stroke-width': 1.5 }, this.plot);
    if (label) el('text', { x: this.w - this.m.r - 4, y: py - 4, 'text-anchor': 'end', fill: color }, this.plot).textContent = label;
  }

  /** Bars at x = 0..n-1 (x axis from -0.5 to n-0.5). */
  bars(values, { color = PALETTE[0], zeroColor = '#d62728' } = {}) {
    const bw = (this.sx(1) - this.sx(0)) * 0.8;
    const base = this.sy(Math.max(this.y.min, Math.min(this.y.max, 0)));
    const rects = [];
    values.forEach((v, i) => {
      const top = this.sy(v);
      const r = el('rect', {
        x: this.sx(i) - bw / 2, y: Math.min(top, base), width: bw, height: Math.max(Math.abs(base - top), v === 0 ? 0 : 0.5),
        fill: color,
      }, this.plot);
      if (v === 0 && zeroColor) {
        el('line', { x1: this.sx(i) - bw / 2, x2: this.sx(i) + bw / 2, y1: base, y2: base, stroke: zeroColor, 'stroke-width': 3 }, this.plot);
      }
      rects.push(r);
    });
    return rects;
  }

  point(x, y, { color = PALETTE[1], r = 4, label = '', dy = -8 } = {}) {
    el('circle', { cx: this.sx(x), cy: this.sy(y), r, fill: color }, this.plot);
    if (label) el('text', { x: this.sx(x), y: this.sy(y) + dy, 'text-anchor': 'middle', fill: '#222' }, this.plot).textContent = label;
  }

  text(x, y, txt, attrs = {}) {
    el('text', { x, y, fill: '#222', ...attrs }, this.svg).textContent = txt;
  }

  /** Legend entries `[name, colour]` in the right margin (charts with a
   * legend get `margin.r` ≥ 80), so it never covers data; with a narrow margin,
   * above the plot area. */
  legend(entries) {
    const g = el('g', { class: 'legend' }, this.svg);
    const outside = this.m.r >= 80;
    entries.forEach(([name, color], i) => {
      const y = outside ? this.m.t + 6 + 16 * i : 12;
      const x = outside ? this.w - this.m.r + 8 : this.m.l + 8 + i * 130;
      el('line', { x1: x, x2: x + 16, y1: y, y2: y, stroke: color, 'stroke-width': 3 }, g);
      el('text', { x: x + 20, y: y + 4, fill: '#222' }, g).textContent = name;
    });
  }

  /** A group for raw SVG drawing in pixel coordinates. */
  layer() {
    return el('g', {}, this.plot);
  }
}

export { el as svgEl };

/** True when the figure `id` is on the presenter's stage. */
export function onStage(id) {
  const stage = document.getElementById('slide-figs');
  const fig = document.getElementById(id);
  return !!(stage && fig && stage.contains(fig) && document.body.classList.contains('present') && stage.clientWidth > 0);
}

/** Screen pixels per chart unit on a slide: 12-unit text at 2.25% of the screen's height (24 px at 1080p, 17 px at 768). */
const stageScale = () => Math.max(1, (0.0225 * innerHeight) / 12);

/** Each section's content width, as its ResizeObserver last saw it: charts
 * read it while they are built, and reading layout there would force it. */
const widths = new WeakMap();
function roomOf(section) {
  if (!widths.has(section)) {
    const css = getComputedStyle(section);
    widths.set(section, section.clientWidth - parseFloat(css.paddingLeft) - parseFloat(css.paddingRight));
  }
  return widths.get(section);
}
/** Follows the content widths of `sections`, calling `onChange` when one changes (charts are sized from them). */
export function watchWidths(sections, onChange) {
  const ro = new ResizeObserver((entries) => {
    let changed = false;
    for (const e of entries) {
      const w = e.contentRect.width;
      changed ||= widths.has(e.target) && Math.abs(widths.get(e.target) - w) >= 0.5;
      widths.set(e.target, w);
    }
    if (changed) onChange();
  });
  for (const s of sections) ro.observe(s);
}

/**
 * The size in chart units `{w, h, scale}` of the chart in figure `id`, whose
 * natural size is `w` × `h`, drawn into `where` (its container, for a figure
 * not made yet). On a slide the figure's box on the stage, so the
 * chart fills it at `stageScale()`; on the page 14-px text (18 px in High
 * contrast), with fewer units where the section is narrower (on a phone at
 * 12 px).
 */
export function chartBox(id, w, h, where = null) {
  const fig = document.getElementById(id);
  if (onStage(id) && fig.clientWidth > 0) {
    const scale = stageScale();
    return { w: Math.floor(fig.clientWidth / scale), h: Math.floor(fig.clientHeight / scale) - 4, scale };
  }
  const scale = document.body.classList.contains('projector') ? 1.5 : 14 / 12;
  const section = (fig ?? where)?.closest('section');
  const room = section ? roomOf(section) : Infinity;
  // (a section not laid out, as behind the slides, has no width to fit)
  if (w * scale <= room || !(room > 0)) return inFrame({ w, h, scale }, fig ?? where);
  // Too wide for its column: fewer units at the same scale; on a phone (the page's narrow layout) 12-px text.
  const s = innerWidth > 700 ? scale : 1;
  return inFrame({ w: Math.floor(room / s), h, scale: s }, fig ?? where);
}

/** The fewest units of height a chart is given in a short frame. */
const MIN_FRAME_H = 150;
/** Box `b` of a chart in `el` (its figure or container); embedded (www/embed.js), no taller than the
 * room from its row of charts down to the frame's bottom, less its caption, so a lecturer's frame
 * shows it whole (but never below MIN_FRAME_H units: a shorter chart would be all margins). */
function inFrame(b, el) {
  const row = document.body.classList.contains('embed') ? el?.closest('.charts') : null;
  if (!row) return b;
  const caption = row.querySelector('figcaption');
  const room = innerHeight - (row.getBoundingClientRect().top + scrollY) - (caption ? caption.offsetHeight + 8 : 40);
  return { ...b, h: Math.min(b.h, Math.max(MIN_FRAME_H, Math.floor(room / b.scale))) };
}

/**
 * A chart of fixed shape `W` × `H` in figure `id` (cells, small multiples; `where` as for `chartBox`):
 * `fit`, its screen pixels per unit (filling its box on a slide, else as wide
 * as `chartBox` allows, and as tall: on the page that is `H`, embedded the
 * frame's room), and `font(units)`, a font size no smaller on screen than
 * `chartBox`'s 12-unit text.
 */
export function fixedBox(id, W, H, where = null) {
  const b = chartBox(id, W, H, where);
  const fit = b.scale * Math.min(b.w / W, b.h / H);
  return { fit, font: (units) => Math.max(units, Math.ceil((12 * b.scale) / fit)) };
}

/** A diverging blue-white-red colour for t in [-1, 1]. */
export function heat(t) {
  const c = Math.max(-1, Math.min(1, t));
  const mix = (a, b) => Math.round(a + (b - a) * Math.abs(c));
  return c < 0 ? `rgb(${mix(255, 66)},${mix(255, 115)},${mix(255, 214)})` : `rgb(${mix(255, 214)},${mix(255, 72)},${mix(255, 60)})`;
}

/** A vertical colour bar for `heat` from `lo` (bottom) to `hi` (top), at pixel (x, y). */
export function colorBar(chart, { x, y, h, lo, hi, label = '' }) {
  const g = el('g', { class: 'colorbar' }, chart.svg);
  const n = 24;
  for (let i = 0; i < n; i++) {
    el('rect', { x, y: y + (h * i) / n, width: 14, height: h / n + 0.5, fill: heat(1 - (2 * (i + 0.5)) / n) }, g);
  }
  el('rect', { x, y, width: 14, height: h, fill: 'none', stroke: '#333' }, g);
  const t = (v, yy) => { el('text', { x: x + 18, y: yy, fill: '#222' }, g).textContent = fmt(Math.abs(v) < 1e-9 * Math.max(Math.abs(lo), Math.abs(hi)) ? 0 : v, 2); };
  t(hi, y + 10);
  if (h > 60) t((lo + hi) / 2, y + h / 2 + 4);
  t(lo, y + h);
  if (label) el('text', { x: x + 7, y: y - 4, 'text-anchor': 'middle', fill: '#222', 'font-weight': 600 }, g).textContent = label;
}

function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

function svgText(svg) {
  return new XMLSerializer().serializeToString(svg);
}

async function pngBlob(svg) {
  const scale = 2;
  const img = new Image();
  const url = URL.createObjectURL(new Blob([svgText(svg)], { type: 'image/svg+xml' }));
  await new Promise((ok, fail) => { img.onload = ok; img.onerror = fail; img.src = url; });
  const c = document.createElement('canvas');
  c.width = svg.viewBox.baseVal.width * scale;
  c.height = svg.viewBox.baseVal.height * scale;
  const g = c.getContext('2d');
  g.scale(scale, scale);
  g.drawImage(img, 0, 0);
  URL.revokeObjectURL(url);
  return new Promise((ok) => c.toBlob(ok, 'image/png'));
}

/** The CSV of `rows` (or of those a function returns), one Blob part per
 * row (a long table need not fit one string). A text cell that a spreadsheet
 * would read as a formula (= + - @) gets a leading apostrophe. */
function csvBlob(rows) {
  const list = (typeof rows === 'function' ? rows() : rows) ?? [];
  const cell = (v) => (typeof v === 'number' ? String(v) : `"${String(v).replace(/^[=+\-@\t\r]/, "'$&").replace(/"/g, '""')}"`);
  return new Blob(list.map((r) => `${r.map(cell).join(',')}\n`), { type: 'text/csv' });
}

/**
 * A figure slot inside `container` with id `id`: `slot.show(svg, rows)` puts a
 * chart in it; its buttons save the current chart as PNG or SVG and `rows`
 * (header first; or a function returning them, called on export) as CSV.
 */
export function figure(container, id, caption) {
  let fig = document.getElementById(id);
  if (!fig) {
    fig = document.createElement('figure');
    fig.id = id;
    const button = (x, label) => { const e = htmlEl('button', { textContent: label }); e.dataset.x = x; return e; };
    const summary = htmlEl('summary', { textContent: 'Export' });
    summary.setAttribute('aria-label', 'Export this figure');
    fig.append(htmlEl('div', { className: 'plot' }), htmlEl('figcaption', {}, htmlEl('span'),
      htmlEl('details', { className: 'export' }, summary, htmlEl('div', {}, button('png', 'PNG'), button('svg', 'SVG'), button('csv', 'CSV')))));
    container.appendChild(fig);
    fig.querySelector('figcaption').addEventListener('click', async (ev) => {
      const kind = ev.target.dataset?.x;
      const svg = fig.querySelector('svg');
      if (!kind || !svg) return;
      if (kind === 'svg') download(`${id}.svg`, new Blob([svgText(svg)], { type: 'image/svg+xml' }));
      if (kind === 'png') download(`${id}.png`, await pngBlob(svg));
      if (kind === 'csv') download(`${id}.csv`, csvBlob(fig.rows));
      fig.querySelector('details').open = false;
    });
  }
  fig.querySelector('figcaption span').textContent = caption;
  return {
    element: fig,
    show(svg, rows) {
      const box = fig.querySelector('.plot');
      box.replaceChildren(svg);
      fig.rows = rows;
    },
  };
}

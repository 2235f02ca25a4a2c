// Presenter mode: one figure per full screen, in the paper's order, stepped
// with PageDown/PageUp and → ← (what a clicker sends); each slide has its own
// link (#v=2&slide=…). The slide borrows the page's live figure elements and puts
// them back when it ends, so everything stays interactive and in one place.
// `N` opens the speaker notes in a second window (www/notes.js).
import { explain, TEXT } from './explain.js';
import { DEFAULTS, GROUPS, PRESETS, copyState, withPatch } from './store.js';
import { createNotesLink } from './notes.js';
import { qrSvg } from './qr.js';

const $ = (id) => document.getElementById(id);

/** The slides: the figures they show, their explanation, and what to set up. */
export const SLIDES = [
  { id: 'fig1', figs: ['fig-bandit-rows'], text: 'fig1', preset: 'fig1' },
  { id: 'fig2', figs: ['fig-regret'], text: 'fig2', regret: true },
  { id: 'fig3', figs: ['fig-regret-alpha'], text: 'fig3', regret: true },
  { id: 'fig4-chain', figs: ['fig-grid-curve'], text: 'fig4', preset: 'fig4-chain' },
  { id: 'fig4-cliffwalking', figs: ['fig-grid-curve'], text: 'fig4', preset: 'fig4-cliffwalking' },
  { id: 'fig4-frozenlake', figs: ['fig-grid-curve'], text: 'fig4', preset: 'fig4-frozenlake' },
  { id: 'figA1', figs: ['fig-generator'], text: 'figA1' },
  { id: 'parabola', figs: ['fig-parabola'], text: 'parabola' },
  { id: 'weight', figs: ['fig-weight'], text: 'weight' },
  { id: 'bandit', figs: ['fig-bandit-later'], text: 'bandit' },
  // last: the run opens at its last iteration, computed in the worker.
  { id: 'grid', figs: ['fig-grid-world'], text: 'grid', last: true },
  // wide: the pair takes the stage's width, its explanation below it.
  { id: 'compare', figs: ['fig-compare'], text: 'compare', preset: 'compare', last: true, wide: true },
  // Continuous control (www/control.js): its own play key and live values.
  { id: 'control', figs: ['fig-cc-motion', 'fig-cc-curve'], text: 'control', preset: 'cc-pendulum', live: 'control', play: 'control' },
  // The same run's critic and mean action over (θ, θ̇); the preset changes
  // nothing when the previous slide's run is still set up, so it carries on.
  { id: 'control-maps', figs: ['fig-cc-value', 'fig-cc-action'], text: 'controlMaps', preset: 'cc-pendulum', live: 'control', play: 'control' },
];

/** What a view has reached rather than what it is set to: kept as it is. */
const PROGRESS = new Set(['iteration', 'kept', 'done']);

/** A slide's own settings: the page's defaults with its preset, the same
 * forwards, backwards and from its link; the continuous-control run only
 * where the preset sets one (that run is costly to redo). */
export function slideState(slide) {
  const s = withPatch(DEFAULTS, PRESETS[slide.preset] ?? {});
  const own = { alpha: s.alpha, eta: s.eta };
  for (const g of GROUPS) if (g !== 'control' || PRESETS[slide.preset]?.control) own[g] = s[g];
  return own;
}

/** The part of `settings` that differs from state `s` (progress fields left out). */
function changes(s, settings) {
  const patch = {};
  for (const [k, v] of Object.entries(settings)) {
    if (!GROUPS.includes(k)) {
      if (s[k] !== v) patch[k] = v;
      continue;
    }
    const g = {};
    for (const [f, x] of Object.entries(v)) if (!PROGRESS.has(f) && JSON.stringify(s[k][f]) !== JSON.stringify(x)) g[f] = x;
    if (Object.keys(g).length) patch[k] = g;
  }
  return patch;
}

export function createPresenter(ctx, panels) {
  const { state, store } = ctx;
  let current = null;
  let qrLink = null; // the link the QR code shows; null: hidden
  let home = null; // the page's own state, restored when the slides end
  const borrowed = []; // [figure, its home parent, the node after it]
  let live = {};

  const notes = createNotesLink((key) => { if (current) panel.next(key === 'PageDown' || key === 'ArrowRight' ? 1 : -1); });
  let ticker = 0;

  /** What the slide still computes in a worker, as a fraction (null: nothing). */
  function pending() {
    if (current.regret) return panels.regret.running() ? Number($('regret-progress').value) : null;
    if (current.last) {
      const g = panels.grid.progress(), c = panels.compare.progress();
      const total = g.total + (current.id === 'compare' ? c.total : 0);
      const done = g.done + (current.id === 'compare' ? c.done : 0);
      return total > 0 && done < total ? done / total : null;
    }
    if (current.preset?.startsWith('fig4')) return panels.grid.busy() ? Number($('grid-progress').value) : null;
    if (current.live === 'control') return panels.control.busy() ? panels.control.progress() : null;
    return null;
  }
  /** The slide's progress bar, while its figure is computed. */
  function progress() {
    if (!current) return;
    const f = pending();
    $('slide-busy').hidden = f === null;
    if (f !== null) $('slide-progress').value = f;
    $('slide-figs').dataset.busy = String(f !== null);
  }

  function giveBack() {
    for (const [fig, parent, next] of borrowed.splice(0)) parent.insertBefore(fig, next && next.parentNode === parent ? next : null);
  }

  /** Moves the slide's figures onto the stage (they may appear later: a
   * run); true when it moved one, which is then redrawn at the stage's size. */
  function place() {
    if (!current) return false;
    const box = $('slide-figs');
    let moved = false;
    for (const id of current.figs) {
      const fig = document.getElementById(id);
      if (fig && fig.parentNode !== box) {
        borrowed.push([fig, fig.parentNode, fig.nextSibling]);
        box.appendChild(fig);
        moved = true;
      }
    }
    const missing = current.figs.filter((id) => !document.getElementById(id));
    $('slide-figs').dataset.waiting = missing.length ? 'true' : 'false';
    $('slide-figs').dataset.slide = current.id;
    progress();
    return moved;
  }

  /** The QR code of the slide's link (key Q), redrawn when the link changes. */
  function qr() {
    const box = $('slide-qr');
    box.hidden = qrLink === null;
    if (qrLink === null || qrLink === location.href) return;
    qrLink = location.href;
    let code = null;
    try {
      code = ctx.api.qr(qrLink);
    } catch (e) {
      $('qr-code').replaceChildren();
      $('qr-link').textContent = `This slide's link (${qrLink.length} characters) is too long for a QR code: ${e.message ?? e}`;
      return;
    }
    const px = Math.floor(Math.min(innerHeight * 0.7, innerWidth * 0.6));
    const svg = qrSvg(code, px);
    svg.setAttribute('aria-label', `QR code of this slide's link`);
    $('qr-code').replaceChildren(svg);
    $('qr-link').textContent = qrLink;
  }

  function text(l = live) {
    live = l;
    if (!current) return;
    qr();
    const which = current.live ? live[current.live] : ['fig4', 'grid', 'compare'].includes(current.text) ? live.grid : live.bandit;
    explain($('slide-text'), current.text, state, which ?? { alpha: state.alpha, eta: current.live ? NaN : state.eta });
    $('slide-title').textContent = $('slide-text').querySelector('h3')?.textContent ?? '';
    const i = SLIDES.indexOf(current);
    const after = SLIDES[i + 1];
    // The next slide's title with its preset applied (as it will read).
    const afterState = after && withPatch(state, slideState(after));
    const next = after && TEXT[after.text]?.(afterState, { alpha: afterState.alpha, eta: afterState.eta }).title;
    notes.tell({ id: current.id, index: i, count: SLIDES.length, title: $('slide-title').textContent, next: next ?? '' });
  }

  /** Shows slide `id`; with `own`, in its own settings (a link's state is kept). */
  function show(id, { own = true } = {}) {
    const i = Math.max(0, SLIDES.findIndex((s) => s.id === id));
    const slide = SLIDES[i];
    giveBack();
    if (!current) home = copyState(state);
    current = slide;
    if (own) ctx.applyState(changes(state, slideState(slide)));
    document.body.classList.add('present');
    $('stage').hidden = false;
    $('stage').dataset.wide = String(!!slide.wide);
    $('slide-count').textContent = `${i + 1} / ${SLIDES.length}`;
    store.update({ slide: slide.id });
    if (slide.preset) ctx.preset(slide.preset, { scroll: false });
    panels.grid.showLast(!!slide.last);
    ctx.saveUrlNow();
    if (slide.regret && !panels.regret.curves().length && !panels.regret.running()) panels.regret.run();
    place();
    ctx.renderText();
    clearInterval(ticker);
    ticker = setInterval(progress, 250);
    progress();
  }

  const panel = {
    place,
    text,
    active: () => current !== null,
    current: () => current?.id ?? '',
    open: show,
    close() {
      giveBack();
      clearInterval(ticker);
      panels.grid.showLast(false);
      current = null;
      qrLink = null;
      qr();
      document.body.classList.remove('present');
      $('stage').hidden = true;
      store.update({ slide: '' });
      if (home) ctx.applyState(changes(state, Object.fromEntries(['alpha', 'eta', ...GROUPS].map((k) => [k, home[k]]))));
      home = null;
      ctx.redraw(); // the figures given back, at the page's sizes
    },
    next(d) {
      const i = SLIDES.findIndex((s) => s.id === current.id) + d;
      if (i >= 0 && i < SLIDES.length) show(SLIDES[i].id);
    },
    /** The slide in the state (a link, or the hash changed). */
    fromState() {
      if (state.slide && state.slide !== current?.id) show(state.slide, { own: false });
      else if (!state.slide && current) panel.close();
    },
    /** Presenter keys; true when the key was used. */
    key(ev) {
      const k = ev.key;
      if (k === 'PageDown' || k === 'ArrowRight') { panel.next(1); return true; }
      if (k === 'PageUp' || k === 'ArrowLeft') { panel.next(-1); return true; }
      if (k === 'Escape') { panel.close(); return true; }
      if (k === 'n' || k === 'N') { notes.open(); return true; }
      if (k === 'q' || k === 'Q') { qrLink = qrLink === null ? '' : null; qr(); return true; }
      if (k === '[' || k === ']') { ctx.snapAlpha(k === ']' ? 1 : -1); return true; }
      if (k === ' ') { panels[current.play ?? 'grid'].togglePlay(); return true; }
      if (k === 'ArrowUp' || k === 'ArrowDown') { ctx.snapAlpha(k === 'ArrowUp' ? 1 : -1); return true; }
      return false;
    },
  };
  return panel;
}

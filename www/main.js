// Loads the wasm solver once, owns the store (www/store.js) and its link
// (www/url.js), and hands the API to the panels. Every input is read with Number(), recomputed once per
// animation frame, and every error lands in the status line. Long work runs
// in workers; the main thread only draws.
import { loadSolver } from './wasm.js';
import { loadCatalog, createStore, PRESETS, CC_TASKS } from './store.js';
import { fromUrl, toUrl, loadSchema, check, plainText } from './url.js';
import { createBandit } from './bandit.js';
import { createRegret } from './regret.js';
import { createGrid } from './grid.js';
import { createCompare } from './compare.js';
import { createDivergence } from './divergence.js';
import { createControl } from './control.js';
import { createPresenter, SLIDES } from './presenter.js';
import { openEmbed } from './embed.js';
import { notesWindow } from './notes.js';
import { NAMED, SNAP, ALPHA_STOPS, alphaName } from './names.js';
import { explain } from './explain.js';
import { fmt, watchWidths } from './plot.js';
import { nextFrame } from './dom.js';

const $ = (id) => document.getElementById(id);
const status = $('status');

/** The α slider walks ALPHA_STOPS: 0.1 apart on [−3, 4], then coarser out to ±100. */
export const alphaFromSlider = (u) => ALPHA_STOPS[Math.max(0, Math.min(ALPHA_STOPS.length - 1, Math.round(u)))];
export function sliderFromAlpha(a) {
  let best = 0;
  for (let i = 1; i < ALPHA_STOPS.length; i++) if (Math.abs(ALPHA_STOPS[i] - a) < Math.abs(ALPHA_STOPS[best] - a)) best = i;
  return best;
}
const etaFromSlider = (u) => +(10 ** (-3 + u / 100)).toPrecision(3);
const sliderFromEta = (e) => Math.round((Math.log10(e) + 3) * 100);

function setStatus(msg, kind = 'info') {
  status.textContent = plainText(msg);
  status.className = kind;
}

/** Runs `f`, showing any error (a JS Error from the wasm module included)
 * under the name of the section it came from. */
export function guard(section, f) {
  try {
    return f();
  } catch (e) {
    setStatus(`${section}: ${e?.message ?? e}`, 'error');
    return undefined;
  }
}

/** True for a field the keyboard types into (keys go to it, not to the page). */
function typing(t) {
  if (t instanceof HTMLInputElement) return !['range', 'checkbox', 'radio', 'button', 'submit'].includes(t.type);
  return t instanceof HTMLTextAreaElement || t instanceof HTMLSelectElement || t?.isContentEditable;
}

/** The Theme button: the system's colour theme, or dark or light forced (data-theme on <html>),
 * kept in localStorage, which may throw (file://, privacy modes): then it lasts this visit only.
 * Set before the solver loads, so the page shows the chosen theme from the start. */
const THEMES = ['system', 'dark', 'light'];
function themeButton() {
  const button = $('theme');
  let theme = 'system';
  const show = (t) => {
    theme = THEMES.includes(t) ? t : 'system';
    if (theme === 'system') delete document.documentElement.dataset.theme;
    else document.documentElement.dataset.theme = theme;
    button.textContent = `Theme: ${theme}`;
  };
  try { show(localStorage.getItem('eppo-theme')); } catch { show('system'); }
  button.addEventListener('click', () => {
    show(THEMES[(THEMES.indexOf(theme) + 1) % THEMES.length]);
    try { localStorage.setItem('eppo-theme', theme); } catch { /* this visit only */ }
  });
}
themeButton();

/** Whether the solver has loaded (what a failure of main() says). */
let loaded = false;

async function main() {
  // The speaker notes window (presenter mode's N) is this page with ?notes.
  if (new URLSearchParams(location.search).has('notes')) { notesWindow(); return; }
  // ?embed=VIEW: one view for a frame (www/embed.js), laid out before the solver loads.
  const embed = openEmbed();
  if (embed?.failed) return;
  const t0 = performance.now();
  const api = await loadSolver();
  loaded = true;
  const cat = api.catalog();
  loadCatalog(cat);
  loadSchema(cat, { slides: SLIDES.map((s) => s.id) });
  const opened = fromUrl(location.hash);
  const store = createStore(opened.state);
  const state = store.state;
  const panels = {};
  let dirty = false;
  // (Declared before anything can schedule a render.)
  let renderToken = 0;
  let textTimer = 0;
  let lastText = '';
  let urlTimer = 0;

  const ctx = {
    api, store, state, guard, setStatus,
    statusKind: () => status.className,
    /** Something changed: redraw everything on the next frame and update the URL. */
    changed() {
      if (!dirty) {
        dirty = true;
        requestAnimationFrame(() => {
          dirty = false;
          renderAll();
        });
      }
      ctx.saveUrl();
    },
    /** Writes the state into the URL (throttled). */
    saveUrl() {
      clearTimeout(urlTimer);
      urlTimer = setTimeout(() => history.replaceState(null, '', toUrl(state)), 150);
    },
    /** Writes the URL now (a slide's link must be right at once). */
    saveUrlNow() {
      clearTimeout(urlTimer);
      history.replaceState(null, '', toUrl(state));
    },
    /** Events for the presenter and the tests (`eppo:name` on window). */
    emit(name) {
      if (name === 'grid-drawn') guard('Side by side', () => panels.compare?.render());
      const drawnEvent = ['grid-drawn', 'compare-drawn', 'curves-done', 'regret-done', 'cc-drawn'].includes(name);
      if (drawnEvent && panels.presenter?.place()) renderAll(); // moved onto the stage: redrawn at its size
      window.dispatchEvent(new CustomEvent(`eppo:${name}`));
    },
  };
  // A setting changed: everything redraws; a view recorded how far it got: only the link changes.
  store.subscribe((patch, { record }) => (record ? ctx.saveUrl() : ctx.changed()));
  // Sections off screen skip their charts until they scroll into view (the
  // numbers and runs go on); in presenter mode every figure counts as shown.
  const onScreen = new Set();
  ctx.shows = (id) => panels.presenter?.active() || onScreen.has(id);
  const io = new IntersectionObserver((entries) => {
    let more = false;
    for (const e of entries) {
      if (e.isIntersecting) { more = more || !onScreen.has(e.target.id); onScreen.add(e.target.id); } else onScreen.delete(e.target.id);
    }
    if (more) ctx.changed();
  }, { rootMargin: '200px' });
  for (const sec of document.querySelectorAll('main > section')) io.observe(sec);

  const alphaRange = $('alpha-range'), alphaNumber = $('alpha-number');
  const etaRange = $('eta-range'), etaNumber = $('eta-number');
  alphaRange.max = ALPHA_STOPS.length - 1;
  for (const [a, name] of NAMED) {
    const o = document.createElement('option');
    o.value = sliderFromAlpha(a);
    o.label = name;
    $('alpha-marks').appendChild(o);
  }
  function syncGlobal() {
    // The slider shows the nearest stop; the number field holds the exact α.
    alphaRange.value = sliderFromAlpha(state.alpha);
    alphaRange.setAttribute('aria-valuetext', [`α = ${state.alpha}`, alphaName(state.alpha)].filter(Boolean).join(', '));
    alphaNumber.value = state.alpha;
    etaRange.value = sliderFromEta(state.eta);
    etaNumber.value = state.eta;
    alphaLabel();
    document.body.classList.toggle('projector', state.projector);
    $('projector').setAttribute('aria-pressed', String(state.projector));
    overlay();
  }
  /** Beside α: its named divergence and the regime the solver names for the bandit's later policy (the page's "Regime" readout). */
  let regime = '';
  function alphaLabel() {
    // An embedded view other than the bandit's does not show the policy that regime names.
    const bandit = !embed || embed.section === 'bandit';
    $('alpha-name').textContent = [alphaName(state.alpha), bandit && regime && `bandit: ${regime}`].filter(Boolean).join(' · ');
  }
  ctx.setRegime = (label) => {
    if (label === regime) return;
    regime = label;
    alphaLabel();
    overlay();
  };
  /** The presenter's α/η overlay. The Fig. 4, grid and compare slides run
   * policy iteration with the schedule η_i = η₀·aⁱ (Appendix B), not the bandit's η: show that. */
  function overlay() {
    const slide = panels.presenter?.current() ?? '';
    // The bandit's slides name its policy's regime too; elsewhere it is not what is shown.
    const bandit = ['fig1', 'weight', 'bandit'].includes(slide);
    const name = [alphaName(state.alpha), bandit && regime].filter(Boolean).join(', ');
    $('ov-alpha').textContent = `α = ${fmt(state.alpha)}${name ? ` (${name})` : ''}`;
    const fig4 = /^(fig4|grid|compare)/.test(slide) && state.grid.temperature === 'schedule';
    const trustRegion = slide.startsWith('control') && state.control.temperature === 'tr';
    const eps = trustRegion ? panels.control.history().at(-1)?.epsilon ?? state.control.epsilon : 0;
    $('ov-eta').textContent = fig4 ? `η = η₀·aⁱ = ${fmt(state.grid.eta0)}·${fmt(state.grid.decay)}ⁱ` : trustRegion ? `D_α ≤ ε = ${fmt(eps)}` : `η = ${fmt(state.eta)}`;
  }
  ctx.overlay = overlay;
  /** Sets α (from any control or key) and redraws. */
  ctx.setAlpha = (a) => { store.update({ alpha: a }); syncGlobal(); };
  alphaRange.addEventListener('input', () => ctx.setAlpha(alphaFromSlider(Number(alphaRange.value))));
  etaRange.addEventListener('input', () => { store.update({ eta: etaFromSlider(Number(etaRange.value)) }); syncGlobal(); });
  alphaNumber.addEventListener('change', () => {
    const r = check('alpha', alphaNumber.value, 'α');
    if (r.error) { setStatus(r.error, 'error'); syncGlobal(); return; }
    ctx.setAlpha(r.value);
  });
  etaNumber.addEventListener('change', () => {
    const r = check('eta', etaNumber.value, 'η');
    if (r.error) { setStatus(r.error, 'error'); syncGlobal(); return; }
    store.update({ eta: r.value });
    syncGlobal();
  });
  /** [ and ]: α to the previous / next of the named values and ±10, ±50. */
  ctx.snapAlpha = (dir) => {
    const next = dir > 0 ? SNAP.find((a) => a > state.alpha + 1e-12) : [...SNAP].reverse().find((a) => a < state.alpha - 1e-12);
    if (next !== undefined) ctx.setAlpha(next);
  };
  $('projector').addEventListener('click', () => { store.update({ projector: !state.projector }); syncGlobal(); });
  $('share').addEventListener('click', async () => {
    history.replaceState(null, '', toUrl(state));
    const what = [state.regret.done && 'the regret curves', state.grid.kept && 'the kept curves', state.control.kept && 'the kept control curves', state.control.iteration && 'the control run'].filter(Boolean);
    const verb = what.length === 1 && what[0] === 'the control run' ? 'is' : 'are';
    const note = what.length ? ` (${what.join(' and ')} ${verb} recomputed on open, with the same seeds)` : '';
    try {
      await navigator.clipboard.writeText(location.href);
      setStatus(`Link copied: it reopens this state${note}.`);
    } catch {
      setStatus(`Link${note}: ${location.href}`);
    }
  });

  panels.bandit = createBandit(ctx);
  panels.regret = createRegret(ctx);
  panels.grid = createGrid(ctx);
  panels.compare = createCompare(ctx, panels.grid);
  panels.divergence = createDivergence(ctx);
  ctx.presenting = () => panels.presenter?.current() ?? '';
  panels.control = createControl(ctx);
  const order = [panels.bandit, panels.regret, panels.grid, panels.control, panels.divergence];
  const sections = ['Bandit', 'Regret', 'Grid', 'Continuous control', 'Divergences'];

  /** The explanations next to each section, with the live α, η and λ. */
  function renderText() {
    if (!textKey()) return;
    const lamB = panels.bandit.lastRun?.lambdas?.[0];
    const h = panels.grid.history();
    const last = h[h.length - 1];
    const gridLive = { alpha: state.alpha, eta: last?.eta ?? (state.grid.temperature === 'fixed' ? state.eta : state.grid.eta0), lambda: last?.lambda };
    // Only the sections on screen: parsing and laying out MathML was the
    // largest piece of main-thread work while α is dragged. A section that
    // scrolls into view changes textKey(), so it is filled then.
    if (ctx.shows('bandit')) {
      explain($('explain-fig1'), 'fig1', state, { alpha: state.alpha, eta: state.eta, lambda: lamB }, { rule: false });
      explain($('explain-bandit'), 'weight', state, { alpha: state.alpha, eta: state.eta, lambda: lamB });
    }
    if (ctx.shows('regret')) explain($('explain-fig2'), 'fig2', state, {});
    if (ctx.shows('grid')) explain($('explain-grid'), 'grid', state, gridLive);
    if (ctx.shows('divergence')) explain($('explain-figA1'), 'figA1', state, {});
    const cc = panels.control.history();
    const ccLast = cc[cc.length - 1];
    const controlLive = {
      alpha: state.alpha, eta: ccLast?.eta ?? (state.control.temperature === 'fixed' ? state.eta : NaN), lambda: ccLast?.lambda,
      epsilon: state.control.temperature === 'tr' ? ccLast?.epsilon ?? state.control.epsilon : undefined,
      decay: CC_TASKS[state.control.task]?.decay, epsilonMin: Math.min(CC_TASKS[state.control.task]?.epsilonMin ?? Infinity, state.control.epsilon),
    };
    if (ctx.shows('control')) explain($('explain-control'), 'control', state, controlLive);
    panels.presenter?.text({ bandit: { alpha: state.alpha, eta: state.eta, lambda: lamB }, grid: gridLive, control: controlLive });
  }
  /** The explanations follow a view's new numbers (a worker's iteration) once they settle. */
  ctx.textLater = () => { clearTimeout(textTimer); textTimer = setTimeout(() => guard('Explanations', renderText), 120); };
  /** Each panel renders in its own task, so no single task holds the main
   * thread for long (a frame's worth at most, even at α = 50). */
  function renderAll() {
    const token = ++renderToken;
    // The explanations (MathML, text shaping) follow once α stops moving.
    const steps = [...order.map((p, i) => [sections[i], () => p.render()]), ['Explanations', ctx.textLater], ['Presenter', () => { overlay(); if (panels.presenter?.place()) renderAll(); }]];
    const next = (i) => {
      if (token !== renderToken || i >= steps.length) return;
      guard(...steps[i]);
      if (i === 0) next(1);
      else setTimeout(() => next(i + 1), 0);
    };
    next(0);
  }
  ctx.renderText = () => { lastText = ''; renderText(); };
  ctx.redraw = renderAll;
  /** False when nothing the explanations show has changed. */
  function textKey() {
    const h = panels.grid.history();
    const cc = panels.control.history();
    const k = JSON.stringify([state, panels.bandit.lastRun?.lambdas?.[0], h.length && h[h.length - 1].lambda, cc.length && cc[cc.length - 1].lambda, panels.presenter?.current(), [...onScreen].sort()]);
    if (k === lastText) return false;
    lastText = k;
    return true;
  }

  /** Applies a (partial) state and brings every control and view to it. */
  ctx.applyState = (patch) => {
    if (!Object.keys(patch).length) return;
    store.update(patch);
    syncGlobal();
    for (const p of [...order, panels.compare]) p.sync?.();
  };
  /** A paper preset: its settings, and whatever it needs computed. */
  ctx.preset = (name, { scroll = true } = {}) => {
    ctx.applyState(PRESETS[name]);
    if (name.startsWith('cc-')) panels.control.preset();
    const regret = ['fig2', 'fig2-baselines', 'sutton-barto'].includes(name);
    if (regret && !panels.regret.running()) panels.regret.run();
    if (name.startsWith('fig4')) {
      panels.grid.render(); // the run for the new environment, then its curves
      panels.grid.paperCurves();
    }
    const target = regret ? 'regret' : { fig1: 'bandit', figA1: 'divergence' }[name] ?? (name.startsWith('cc-') ? 'control' : 'grid');
    if (scroll) $(target).scrollIntoView({ behavior: 'smooth' });
  };
  for (const b of document.querySelectorAll('[data-preset]')) {
    b.addEventListener('click', () => {
      $('presets-menu').open = false;
      ctx.preset(b.dataset.preset);
      if (!panels.grid.busy() && !panels.regret.running() && !panels.control.busy()) setStatus(`Preset ${b.textContent} loaded.`);
    });
  }
  $('paper-curves').addEventListener('click', () => panels.grid.paperCurves());

  panels.presenter = createPresenter(ctx, panels);
  $('present').addEventListener('click', () => panels.presenter.open(state.slide || 'fig1'));

  // The keys' list: ? opens and closes it, Esc closes it (the dialog's own cancel), and no other key acts while it is open.
  const help = $('keys');
  $('keys-close').addEventListener('click', () => help.close());
  document.addEventListener('keydown', (ev) => {
    const t = ev.target;
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    if (ev.key === '?' && !typing(t)) { ev.preventDefault(); if (help.open) help.close(); else help.showModal(); return; }
    if (help.open) return;
    if (panels.presenter.active() && panels.presenter.key(ev)) { ev.preventDefault(); return; }
    if (typing(t)) return;
    const range = t instanceof HTMLInputElement && t.type === 'range';
    // With focus in the continuous-control view, Space and → drive its run; an embedded view drives its own, if it has one.
    const view = embed ? embed.player : t instanceof Element && t.closest('#control') ? panels.control : panels.grid;
    if (ev.key === ' ' && view) { ev.preventDefault(); view.togglePlay(); }
    else if (ev.key === 'ArrowRight' && !range && view) { ev.preventDefault(); view.stepOnce(); }
    else if (ev.key === '[' || ev.key === ']') { ev.preventDefault(); ctx.snapAlpha(ev.key === ']' ? 1 : -1); }
  });
  // Space on a button must not also click it (it would re-run the last preset).
  document.addEventListener('keyup', (ev) => { if (ev.key === ' ' && !typing(ev.target)) ev.preventDefault(); });
  /** Says which values of a link were refused (their defaults apply). */
  const linkNotice = (rejected) => {
    const text = rejected.length ? `The link's ${rejected.length === 1 ? 'value' : 'values'} refused, defaults used: ${rejected.join('; ')}.` : '';
    // On the page under the status line; on a slide above its keys.
    for (const el of [$('link-notice'), $('slide-notice')]) {
      el.hidden = !text;
      el.textContent = text;
    }
  };
  window.addEventListener('hashchange', () => {
    const next = fromUrl(location.hash);
    ctx.applyState(next.state);
    linkNotice(next.rejected);
    if (!embed) panels.presenter.fromState(); // an embed shows its one view, never the slides
  });
  // Charts are sized from their section's width (www/plot.js chartBox): a new width
  // (the window, High contrast's type, a scroll bar) redraws them; a new height does not.
  const redraw = nextFrame(renderAll);
  watchWidths(document.querySelectorAll('main > section'), redraw);
  window.addEventListener('resize', redraw);
  syncGlobal();
  renderAll();
  panels.loadMs = performance.now() - t0;
  setStatus('Ready. Move α and η: every view follows.');
  linkNotice(opened.rejected);
  // What the link promised and the page does not store: recompute it.
  if (state.regret.done) panels.regret.run();
  guard('Kept curves', () => panels.grid.restoreKept());
  guard('Kept control curves', () => panels.control.restoreKept());
  if (!embed) panels.presenter.fromState();
  embed?.connect(ctx, panels);
  window.eppo = { state, store, api, panels, ctx };
}

main().catch((e) => setStatus(`${loaded ? 'The page failed to start' : 'The solver failed to load'}: ${e?.message ?? e}`, 'error'));

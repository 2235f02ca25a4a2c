// Embed mode: `index.html?embed=VIEW` shows one view without the page's
// chrome, for a lecturer's slides, course page or LMS to frame; `hide=`
// hides chosen controls. The hash still carries the state (www/url.js).
// Framed, the page also answers the framing page (its parent) through
// postMessage, if the parent's origin is in `origins=` (default: this
// page's own origin):
//   in:  {eppo: 1, type: 'set', alpha?, eta?, seed?, env?}
//        {eppo: 1, type: 'play' | 'pause' | 'step'}
//        {eppo: 1, type: 'get', id?}          → {eppo: 1, type: 'state', id, state}
//        'slide:stop', 'slide:start' (what reveal.js posts to a slide's frames): pause the run, resume it
//   out: {eppo: 1, type: 'ready', state}      once, when the view is up
//        {eppo: 1, type: 'changed', state}    a setting changed
//        {eppo: 1, type: 'iteration', view, iteration}   the run shows a new iteration
// A message is checked in full (its values through url.js's `check`) and
// applied whole or not at all; anything else is ignored.
import { el } from './dom.js';
import { check, get, plainText, toUrl } from './url.js';
import { ENV_PRESETS, CC_TASKS } from './store.js';

const $ = (id) => document.getElementById(id);

/**
 * The views: the section they live in, the parts of it they show in this
 * order (each given by an element inside it; the section's other parts,
 * the headings and explanations included, are hidden), the controls of the
 * header's bar they keep (a view's own Play and Step join it there, so that
 * every run is driven from the same place), the stepped run they drive, and
 * which setting a message's `seed` and `env` set. Figures come first, so a
 * small frame shows one without scrolling; regret's Run comes before its
 * chart, which is empty until run.
 */
const VIEWS = {
  bandit: { section: 'bandit', parts: ['bandit-charts', 'regime', 'arms'], bar: ['alpha-range', 'eta-range'], seed: 'bandit.seed' },
  fig1: { section: 'bandit', parts: ['bandit-rows', 'arms'], bar: ['alpha-range', 'eta-range'], off: ['q-help'], seed: 'bandit.seed' },
  regret: { section: 'regret', parts: ['regret-run', 'regret-charts', 'regret-protocol', 'regret-learners'], bar: ['alpha-range'], seed: 'regret.seed' },
  grid: { section: 'grid', parts: ['grid-charts', 'grid-iteration', 'env', 'reset'], bar: ['alpha-range', 'eta-range', 'play', 'step'], run: 'grid', seed: 'grid.seed', env: 'grid.env' },
  compare: { section: 'grid', parts: ['compare-charts', 'alpha2'], bar: ['alpha-range', 'eta-range', 'play', 'step'], run: 'grid', seed: 'grid.seed', env: 'grid.env' },
  control: { section: 'control', parts: ['cc-error', 'cc-charts', 'cc-iteration', 'cc-reset', 'cc-task'], bar: ['alpha-range', 'eta-range', 'cc-play', 'cc-step'], run: 'control', seed: 'control.seed', env: 'control.task' },
  divergence: { section: 'divergence', parts: ['div-charts'], bar: ['alpha-range'] },
};
export const EMBED_VIEWS = Object.keys(VIEWS);

/** What `hide=` can hide, by name: element ids (a box goes with its label, a slider with its knob, a number with its readout). */
export const CONTROLS = {
  alpha: ['alpha-range'], eta: ['eta-range'],
  play: ['play', 'cc-play'], step: ['step', 'cc-step'], reset: ['reset', 'cc-reset'],
  cancel: ['grid-cancel', 'cc-cancel', 'regret-cancel'],
  seed: ['bandit-seed', 'reroll', 'regret-seed', 'grid-seed', 'cc-seed'],
  arms: ['arms', 'regret-arms'], later: ['later'], q: ['q-text', 'q-help'],
  env: ['env'], task: ['cc-task'], mode: ['mode'], fit: ['fit'], temperature: ['temp', 'cc-temp'],
  schedule: ['eta0', 'decay'], epsilon: ['epsilon', 'cc-epsilon'], samples: ['samples', 'cc-samples'],
  features: ['cc-features'], iterations: ['iterations', 'cc-iterations'], speed: ['speed', 'speed-out'],
  curves: ['keep-curve', 'clear-curves', 'average-runs', 'paper-curves', 'grid-progress', 'cc-keep', 'cc-clear', 'cc-runs', 'cc-progress'],
  edit: ['edit-tool', 'edit-reward', 'reset-map'],
  alpha2: ['alpha2'],
  readout: ['regime', 'grid-iteration', 'cc-iteration'],
};

/** The longest list `hide=` or `origins=` may give (more names than there are is a mistake). */
const MAX_LIST = 40;
const plain = (o) => o !== null && typeof o === 'object' && !Array.isArray(o);
/** A query value echoed in a notice: plain text, and short. */
const echo = (s) => { const t = plainText(s); return t.length > 40 ? `${t.slice(0, 39)}…` : t; };

/** The names of a comma-separated list (empty entries dropped). */
const list = (raw) => (raw ?? '').split(',').map((s) => s.trim()).filter(Boolean);

/** `raw` as an origin (`https://host[:port]`, exactly as browsers write one), or null. */
function origin(raw) {
  try {
    const u = new URL(raw);
    return (u.protocol === 'https:' || u.protocol === 'http:') && u.origin === raw ? raw : null;
  } catch {
    return null;
  }
}

/**
 * The embed settings of query `search`: null without `embed`, else `{view,
 * hide, origins, refused}` (view null for an unknown one; `refused` says
 * what was not taken and why). `self` is this page's origin, the default allow-list.
 */
export function embedQuery(search, self) {
  const q = new URLSearchParams(search);
  if (!q.has('embed')) return null;
  const refused = [];
  const name = q.get('embed');
  const view = Object.hasOwn(VIEWS, name) ? name : null;
  const names = list(q.get('hide'));
  const hide = names.slice(0, MAX_LIST).filter((n) => Object.hasOwn(CONTROLS, n));
  const unknown = names.filter((n) => !Object.hasOwn(CONTROLS, n));
  if (unknown.length) refused.push(`hide: ${unknown.slice(0, 5).map(echo).join(', ')} ${unknown.length === 1 ? 'is not a control' : 'are not controls'} (the names: ${Object.keys(CONTROLS).join(', ')})`);
  if (names.length > MAX_LIST) refused.push(`hide: at most ${MAX_LIST} names`);
  let origins = self && self !== 'null' ? [self] : [];
  if (q.has('origins')) {
    const given = list(q.get('origins'));
    origins = given.slice(0, MAX_LIST).map(origin).filter(Boolean);
    const bad = given.filter((o) => !origin(o));
    if (bad.length) refused.push(`origins: ${bad.slice(0, 3).map(echo).join(', ')} ${bad.length === 1 ? 'is not an origin' : 'are not origins'} (write each as https://host or https://host:port, no path)`);
    if (given.length > MAX_LIST) refused.push(`origins: at most ${MAX_LIST}`);
  }
  return { view, name, hide, origins, refused };
}

/** The element an id names as something to hide: a box with its label, a slider with its knob, a number with its readout. */
const part = (id) => { const e = $(id); return e?.closest('label, .knob, .readout') ?? e; };
const off = (e) => e?.classList.add('embed-off');

/** The message for an unknown view, in place of the page: what the views are, each a link. */
function unknownView(name) {
  const link = (v) => {
    const u = new URL(location.href);
    u.searchParams.set('embed', v);
    return el('li', {}, el('a', { href: u.href, textContent: v }));
  };
  document.title = 'eppo — no such view';
  document.body.replaceChildren(el('main', { id: 'embed-error', role: 'alert' },
    el('h1', { textContent: 'eppo cannot embed this view' }),
    el('p', { textContent: `“${echo(name)}” is not a view. embed= takes one of:` }),
    el('ul', {}, ...EMBED_VIEWS.map(link))));
}

/**
 * Lays the page out as the embed of its query asks (before the solver
 * loads, so the page's chrome does not show first): null without `embed=`,
 * `{failed: true}` for an unknown view (its message replaced the page), else
 * `{view, section, player, connect(ctx, panels)}`: `player` (once connected) is
 * the panel whose run the view's Play and Step drive, null for a view without one.
 */
export function openEmbed() {
  const q = embedQuery(location.search, location.origin);
  if (!q) return null;
  if (!q.view) { unknownView(q.name); return { failed: true }; }
  const spec = VIEWS[q.view];
  document.body.classList.add('embed');
  document.body.dataset.embed = q.view;
  for (const sec of document.querySelectorAll('main > section')) if (sec.id !== spec.section) off(sec);
  // The view's parts, moved into its order (so focus and screen readers follow what is seen); the rest hidden.
  const section = $(spec.section);
  const shown = spec.parts.map((id) => [...section.children].find((c) => c.contains($(id))));
  for (const c of section.children) if (!shown.includes(c)) off(c);
  section.append(...shown);
  for (const id of spec.off ?? []) off($(id));
  // The header keeps only the view's controls (and the status line, for errors).
  for (const id of spec.bar) if (!$(id).closest('header')) document.querySelector('.transport').append($(id));
  const keep = spec.bar.map(part);
  for (const c of document.querySelectorAll('.bar > *, .transport > *')) if (!keep.some((k) => c.contains(k))) off(c);
  off($('help'));
  const title = document.querySelector('h1');
  title.classList.remove('embed-off');
  title.classList.add('embed-title');
  for (const n of q.hide) for (const id of CONTROLS[n]) off(part(id));
  if (q.refused.length) $('link-notice').after(el('p', { id: 'embed-notice', className: 'warn', textContent: `Embed: ${q.refused.join('; ')}.` }));
  const embed = { view: q.view, section: spec.section, origins: q.origins, player: null, failed: false };
  embed.connect = (ctx, panels) => connect(embed, spec, ctx, panels);
  return embed;
}

/** The message's values as a patch of the state, or null if any is refused (a message applies whole or not at all). */
function patchOf(m, spec, state) {
  const patch = {};
  const take = (key, raw) => {
    // Numbers and strings only: an array or object could pass as text ([0.5] reads '0.5').
    if (typeof raw !== 'number' && typeof raw !== 'string') return undefined;
    const r = check(key, raw);
    return 'error' in r ? undefined : r.value;
  };
  for (const k of ['alpha', 'eta']) {
    if (!Object.hasOwn(m, k)) continue;
    const v = take(k, m[k]);
    if (v === undefined) return null;
    patch[k] = v;
  }
  for (const k of ['seed', 'env']) {
    if (!Object.hasOwn(m, k)) continue;
    if (!spec[k]) return null; // a view without one
    const v = take(spec[k], m[k]);
    if (v === undefined) return null;
    const [group, name] = spec[k].split('.');
    const g = (patch[group] ??= {});
    // As the view's own boxes do: a new seed draws new arm values, a new environment or task brings its settings.
    if (spec[k] === 'bandit.seed') Object.assign(g, { seed: v, q: null });
    else if (spec[k] === 'grid.env') { if (v !== state.grid.env) Object.assign(g, { env: v, ...ENV_PRESETS[v], map: null, rewards: '' }); }
    else if (spec[k] === 'control.task') { if (v !== state.control.task) Object.assign(g, { task: v, ...CC_TASKS[v].settings, iteration: 0 }); }
    else g[name] = v;
  }
  return patch;
}

/** The API for the framing page (only when framed): see the top of this file. */
function connect(embed, spec, ctx, panels) {
  const { state, store } = ctx;
  const run = spec.run ? panels[spec.run] : null;
  embed.player = run;
  if (window.parent === window) return;
  const allowed = (o) => embed.origins.includes(o);
  // Where events go: the parent's origin as the browser reports it (Chromium, Safari) or as its referrer
  // says, once it is allowed; else the origin of the parent's first allowed message. postMessage
  // delivers only if the parent really has that origin, so a wrong guess reaches no one.
  const reported = [location.ancestorOrigins?.[0], referrerOrigin()];
  let target = reported.find((o) => o && allowed(o)) ?? null;

  const summary = () => {
    const s = { view: embed.view, alpha: state.alpha, eta: state.eta };
    if (spec.seed) s.seed = get(state, spec.seed);
    if (spec.env) s.env = get(state, spec.env);
    if (run) { s.iteration = run.history().length; s.playing = run.playing(); }
    s.hash = toUrl(state);
    return s;
  };
  const post = (m) => { if (target) window.parent.postMessage({ eppo: 1, ...m }, target); };

  // A setting changed (a drag changes it every frame): one event for what came at once.
  let pending = 0;
  store.subscribe((patch, { record }) => {
    if (record || pending) return;
    pending = setTimeout(() => { pending = 0; post({ type: 'changed', state: summary() }); }, 0);
  });
  if (run) {
    let last = run.history().length;
    window.addEventListener(spec.run === 'grid' ? 'eppo:grid-drawn' : 'eppo:cc-drawn', () => {
      const n = run.history().length;
      if (n !== last) post({ type: 'iteration', view: embed.view, iteration: (last = n) });
    });
  }

  let resume = false; // the run was playing when its slide left
  window.addEventListener('message', (ev) => {
    if (ev.source !== window.parent || !allowed(ev.origin)) return;
    const m = ev.data;
    // reveal.js tells a slide's frames when the slide leaves and enters: the run pauses with it and resumes.
    if (m === 'slide:stop' || m === 'slide:start') {
      if (!run) return;
      if (m === 'slide:stop') { resume = run.playing(); if (resume) run.togglePlay(); }
      else if (resume && !run.playing()) { resume = false; run.togglePlay(); }
      return;
    }
    if (!plain(m) || m.eppo !== 1 || typeof m.type !== 'string') return;
    if (m.type === 'set') {
      const patch = patchOf(m, spec, state);
      if (!patch) return;
      target = ev.origin;
      ctx.applyState(patch);
    } else if (m.type === 'play' || m.type === 'pause' || m.type === 'step') {
      if (!run) return;
      target = ev.origin;
      if (m.type === 'step') run.stepOnce();
      else if (run.playing() !== (m.type === 'play')) run.togglePlay();
    } else if (m.type === 'get') {
      const id = m.id;
      const ok = id === undefined || (typeof id === 'string' && id.length <= 200) || Number.isFinite(id);
      if (!ok) return;
      target = ev.origin;
      post({ type: 'state', id, state: summary() });
    }
  });
  post({ type: 'ready', state: summary() });
}

/** The origin of the page that framed this one, as its referrer says ('' without one). */
function referrerOrigin() {
  try {
    return document.referrer ? new URL(document.referrer).origin : '';
  } catch {
    return '';
  }
}

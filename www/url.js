// The state's round trip through the URL hash, and the one table of checks
// that links and boxes share.
//
// A link is `#v=2&key=value&…`: a key is the value's path in the state
// (www/store.js), `alpha`, `eta`, `slide` and `projector` at the top and a
// view's setting under its group, e.g.
//   #v=2&alpha=0.5&regret.arms=5&grid.env=frozenlake&grid.iterations=30
// Only values that differ from their defaults are written; booleans are 0 or
// 1, Q is comma-separated, a map's rows are joined by /, kept curves are JSON
// (short: see keptText) or, when they are the paper's Fig. 4 set under the
// link's grid settings, its name `paper` (a QR code holds ~2 000 characters).
// A link without `v` is version 1, whose keys were abbreviations (V1_KEYS):
// they still open, as do version 2's keys in such a link. Unknown keys are
// ignored; a value its key does not accept falls back to its default and is
// named in the link's notice, and the rest of the link applies.
import { DEFAULTS, CC_TASKS, BASELINES, MEASURES, PROTOCOLS, FIGURES, copyState, gridSpec } from './store.js';
import { fmt } from './plot.js';

/** The regret settings a protocol sets (a link leaves them out when they are its protocol's). */
const PROTOCOL_SIZES = ['arms', 'runs', 'noise'];

/** The version a link is written in. */
export const VERSION = 2;

/** Version 1's keys (links without `v`), by their version 2 key. */
export const V1_KEYS = Object.freeze({
  arms: 'bandit.arms', seed: 'bandit.seed', later: 'bandit.iterations', q: 'bandit.q',
  ralphas: 'regret.alphas', ucb: 'regret.ucb', rarms: 'regret.arms', runs: 'regret.runs', horizon: 'regret.horizon',
  every: 'regret.updateEvery', reta0: 'regret.eta0', rdecay: 'regret.decay', noise: 'regret.noise', at: 'regret.at',
  rseed: 'regret.seed', rdone: 'regret.done',
  env: 'grid.env', mode: 'grid.mode', temp: 'grid.temperature', fit: 'grid.fit', eta0: 'grid.eta0', decay: 'grid.decay',
  epsilon: 'grid.epsilon', samples: 'grid.samples', iters: 'grid.iterations', gseed: 'grid.seed', speed: 'grid.speed',
  gi: 'grid.iteration', map: 'grid.map', rw: 'grid.rewards', kc: 'grid.kept',
  alpha2: 'compare.alpha',
  ctask: 'control.task', ctemp: 'control.temperature', cseed: 'control.seed', ceps: 'control.epsilon',
  csamples: 'control.samples', cfeat: 'control.features', citers: 'control.iterations', ci: 'control.iteration',
  ckc: 'control.kept',
});

/** What each key accepts, filled by loadSchema from the catalog's ranges:
 * `{kind, …}` with kind one of real, int (min, max, allowed), bool, choice
 * (choices: grid.env, grid.mode, …, slide), numbers (bandit.q), list
 * (regret.alphas, regret.epsilons: numbers in a range, kept as text), names
 * (regret.learners: a subset of choices, kept as text), map, rewards (grid.rewards) and curves (grid.kept,
 * control.kept: kept curves as JSON, or the name of a set: `names`). Links
 * and boxes are checked against this one table. */
export const SCHEMA = {};

/** The longest value of one key a link may carry (a 16×16 map is ~270). */
const MAX_RAW = 20000;
/** Kept curves a link may ask to recompute, and their sizes. */
const MAX_KEPT = 16;
const MAX_KEPT_RUNS = 100;
const MAX_LABEL = 120;
/** The letters of a map's cells (the solver's: start, free, hole, goal, cliff, wall). */
const MAP_CHARS = /^[SFHGC#]+$/;

const real = (r) => ({ kind: 'real', min: r.min, max: r.max, allowed: r.allowed });
const int = (min, max) => ({ kind: 'int', min, max, allowed: `an integer in [${min}, ${max}]` });
const SEED = int(0, 2 ** 32 - 1);

/** Fills SCHEMA from `catalog()`; `slides` are the presenter's slide ids. */
export function loadSchema(cat, { slides = [] } = {}) {
  const r = cat.ranges.reals, c = cat.ranges.counts, l = cat.ranges.learners;
  const count = (k) => int(c[k].min, c[k].max);
  const choice = (...choices) => ({ kind: 'choice', choices, allowed: `one of ${choices.join(', ')}` });
  const bool = { kind: 'bool', allowed: '0 or 1' };
  const cells = cat.ranges.budgets.find((b) => b.name === 'map').limit;
  const curves = (...names) => ({ kind: 'curves', names, allowed: `${names.map((n) => `${n} or `).join('')}a list of at most ${MAX_KEPT} kept curves` });
  Object.assign(SCHEMA, {
    alpha: real(r.alpha), eta: real(r.eta),
    slide: { kind: 'choice', choices: ['', ...slides], allowed: 'a slide of the presentation' },
    projector: bool,
    // The bandit's boxes: up to 50 arms keep every chart legible.
    'bandit.arms': int(2, 50), 'bandit.seed': SEED, 'bandit.iterations': int(5, 1000),
    'bandit.q': { kind: 'numbers', minLength: 2, maxLength: 50, bound: 1e6, allowed: '2 to 50 finite numbers (|Q| ≤ 1e6), separated by commas' },
    'regret.alphas': { kind: 'list', minLength: 0, maxLength: 40, min: r.alpha.min, max: r.alpha.max, allowed: 'at most 40 numbers in [−100, 100], separated by commas' },
    'regret.ucb': bool,
    'regret.learners': { kind: 'names', choices: BASELINES, allowed: `names among ${BASELINES.join(', ')}, separated by commas` },
    'regret.epsilons': { kind: 'list', minLength: 1, maxLength: 10, min: l.epsilon.min, max: l.epsilon.max, allowed: '1 to 10 numbers in [0, 1], separated by commas' },
    'regret.tau': real(l.tau), 'regret.ucbC': real(l.ucb_c),
    'regret.protocol': choice(...Object.keys(cat.presets.protocols)), 'regret.measure': choice(...MEASURES), 'regret.arms': count('regret_arms'), 'regret.runs': count('regret_runs'), 'regret.horizon': count('horizon'),
    'regret.updateEvery': count('update_every'), 'regret.eta0': real(r.eta0), 'regret.decay': real(r.decay), 'regret.noise': real(r.noise),
    'regret.at': int(1, c.horizon.max), 'regret.seed': SEED, 'regret.done': bool,
    'grid.env': choice(...Object.keys(cat.presets.appendix_b)), 'grid.mode': choice('exact', 'sampled'),
    'grid.temperature': choice('schedule', 'fixed', 'tr'), 'grid.fit': choice('proximal', 'ml'),
    'grid.eta0': real(r.eta0), 'grid.decay': real(r.decay), 'grid.epsilon': real(r.epsilon), 'grid.samples': count('samples'),
    'grid.iterations': count('iterations'), 'grid.seed': SEED, 'grid.speed': int(1, 60), 'grid.iteration': int(0, c.iterations.max),
    'grid.map': { kind: 'map', cells, allowed: `rows of S, F, H, G, C or # of equal length joined by /, at most ${cells} cells` },
    'grid.rewards': { kind: 'rewards', cells, bound: 1e6, allowed: `cell:reward pairs (cells in [0, ${cells - 1}], |reward| ≤ 1e6) separated by commas` },
    'grid.kept': curves(PAPER),
    'compare.alpha': real(r.alpha),
    'control.task': choice('pendulum', 'lqr1', 'lqr2'), 'control.temperature': choice('tr', 'fixed'), 'control.seed': SEED,
    'control.epsilon': real(cat.ranges.fa_epsilon), 'control.samples': count('fa_samples'), 'control.features': count('fa_features'),
    'control.iterations': count('iterations'), 'control.iteration': int(0, c.iterations.max),
    'control.kept': curves(),
  });
}

/** The value at `key` (a SCHEMA key) of state `s`. */
export function get(s, key) {
  const [group, name] = key.split('.');
  return name === undefined ? s[group] : s[group][name];
}
/** Sets the value at `key` (a SCHEMA key) of state `s`. */
function put(s, key, v) {
  const [group, name] = key.split('.');
  if (name === undefined) s[group] = v; else s[group][name] = v;
}

/** `parse`'s refusal of a value its key does not accept. */
const reject = () => { throw new Error('refused'); };

/** A number typed or linked: finite, not empty (Number('') is 0). */
function number(raw) {
  const t = String(raw).trim();
  return t === '' ? NaN : Number(t);
}
/** The numbers of a list typed or linked, separated by commas or spaces. */
const numbers = (raw) => raw.split(/[,\s]+/).filter(Boolean).map(number);

/** The value of key `k` from its text (a link's or a box's); throws if `k` does not accept it. */
function parse(k, raw) {
  const sc = SCHEMA[k];
  if (raw.length > MAX_RAW) reject();
  switch (sc.kind) {
    case 'real': case 'int': {
      const v = number(raw);
      if (!Number.isFinite(v) || v < sc.min || v > sc.max || (sc.kind === 'int' && !Number.isInteger(v))) reject();
      return v + 0; // −0 is 0 (its link would read back as 0)
    }
    case 'bool':
      if (raw === '1' || raw === 'true') return true;
      if (raw === '0' || raw === 'false') return false;
      return reject();
    case 'choice':
      if (!sc.choices.includes(raw)) reject();
      return raw;
    case 'numbers': {
      const q = numbers(raw);
      if (q.length < sc.minLength || q.length > sc.maxLength || !q.every((v) => Number.isFinite(v) && Math.abs(v) <= sc.bound)) reject();
      return q.map((v) => v + 0);
    }
    case 'list': {
      const a = numbers(raw);
      if (a.length < sc.minLength || a.length > sc.maxLength || !a.every((v) => Number.isFinite(v) && v >= sc.min && v <= sc.max)) reject();
      return a.map((v) => v + 0).join(',');
    }
    case 'names': {
      const given = raw.split(/[,\s]+/).filter(Boolean);
      if (!given.every((n) => sc.choices.includes(n))) reject();
      return sc.choices.filter((n) => given.includes(n)).join(',');
    }
    case 'map': {
      const rows = raw.split('/');
      const w = rows[0].length;
      if (!w || rows.length * w > sc.cells || !rows.every((row) => row.length === w && MAP_CHARS.test(row))) reject();
      return rows;
    }
    case 'rewards': {
      if (raw === '') return '';
      const pairs = raw.split(',').map((p) => p.split(':').map(number));
      if (pairs.length > sc.cells || !pairs.every((p) => p.length === 2 && Number.isInteger(p[0]) && p[0] >= 0 && p[0] < sc.cells
        && Number.isFinite(p[1]) && Math.abs(p[1]) <= sc.bound)) reject();
      return pairs.map(([i, v]) => `${i}:${v}`).join(',');
    }
    case 'curves': return raw === '' || sc.names.includes(raw) ? raw : keptCurves(raw);
    default: return reject();
  }
}

/** Nesting of kept-curve settings: the deepest real one is 4 (`temperature.trust_region.epsilon`, `env.rewards[i][j]`). */
const MAX_DEPTH = 4;
const plain = (o) => o !== null && typeof o === 'object' && !Array.isArray(o);
/** True for JSON nested at most `depth` deep (so cloning it to a worker and
 * reading it in the solver cannot exhaust a stack). */
const shallow = (v, depth) => v === null || typeof v !== 'object'
  || (depth > 0 && Object.values(v).every((x) => shallow(x, depth - 1)));

/** Kept curves `[{l, s, n, r}]` (label, solver settings, iterations, runs) as
 * normalised JSON. The settings are a plain object the solver checks in full
 * when it recomputes the curve. A curve after the first may be written short
 * (keptText): `d`, what its settings change of the previous curve's, in place
 * of `s`, and no `n` or `r` where they are the previous curve's. */
function keptCurves(raw) {
  let list;
  try { list = JSON.parse(raw); } catch { reject(); }
  const ok = (c) => typeof c.l === 'string' && c.l.length <= MAX_LABEL && plain(c.s) && shallow(c.s, MAX_DEPTH)
    && Number.isInteger(c.n) && c.n >= 1 && c.n <= SCHEMA['grid.iterations'].max
    && Number.isInteger(c.r) && c.r >= 1 && c.r <= MAX_KEPT_RUNS;
  if (!Array.isArray(list) || list.length > MAX_KEPT) reject();
  let prev;
  const full = list.map((c) => {
    if (!plain(c)) reject();
    // What a curve written short leaves out is the previous curve's.
    const own = (key, short) => (Object.hasOwn(c, key) ? c[key] : short);
    const s = own('s', prev && plain(c.d) ? { ...prev.s, ...c.d } : undefined);
    const curve = { l: c.l, s, n: own('n', prev?.n), r: own('r', prev?.r) };
    if (!ok(curve)) reject();
    return (prev = { ...curve, l: plainText(c.l) });
  });
  const text = list.length ? JSON.stringify(full) : '';
  // Written short, curves may not read back to more than a link may carry in full.
  if (text.length > MAX_RAW) reject();
  return text;
}

/** The name of the paper's Fig. 4 set of kept curves. */
const PAPER = 'paper';
/** The paper's Fig. 4 curves under state `s` as kept-curve JSON: what the grid
 * view's "Paper α set" keeps (its α, runs and labels, in its order). */
const paperCurves = (s) => JSON.stringify(FIGURES.fig4Alphas.map((a) => ({ l: `α = ${fmt(a)}`, s: gridSpec(s, a), n: s.grid.iterations, r: FIGURES.fig4Runs })));

/** The link text of kept curves `json` (key `k`) under state `s`: the set's
 * name if they are exactly the paper's set, else the JSON with every curve
 * after the first written short (see keptCurves) where that reads back as the
 * same curve. */
function keptText(k, json, s) {
  if (SCHEMA[k].names.includes(PAPER) && json === paperCurves(s)) return PAPER;
  const list = JSON.parse(json);
  const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);
  return JSON.stringify(list.map((c, i) => {
    const prev = list[i - 1];
    if (!prev) return c;
    const d = Object.fromEntries(Object.entries(c.s).filter(([key, v]) => !same(v, prev.s[key])));
    if (!same({ ...prev.s, ...d }, c.s)) return c;
    const short = { l: c.l, d };
    if (c.n !== prev.n) short.n = c.n;
    if (c.r !== prev.r) short.r = c.r;
    return short;
  }));
}

/** `text` without control characters or bidirectional overrides (for
 * anything echoed from a link, a box, wasm or a worker). */
export function plainText(text) {
  return String(text).replace(/[\u0000-\u001f\u007f-\u009f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]/g, '');
}

/**
 * Checks a box's or a link's text for key `k`: `{value}`, or `{error}` saying
 * what `name` (the key, or the box's label) accepts (an empty box is an
 * error, not 0).
 */
export function check(k, raw, name = k) {
  try {
    return { value: parse(k, String(raw)) };
  } catch {
    // A refusal, or anything else a value can make the parse throw (a RangeError, say).
    return { error: `${name} must be ${SCHEMA[k].allowed}` };
  }
}

/** A link's key → its SCHEMA key, per version (a Map: a link's key is never looked up on an object). */
const current = () => new Map(Object.keys(SCHEMA).map((k) => [k, k]));
const readers = {
  1: () => new Map([...current(), ...Object.entries(V1_KEYS)]),
  [VERSION]: current,
};

/**
 * Parses the hash `#v=2&k=v&…` over the defaults: `{state, rejected}`, the
 * messages of `rejected` naming each refused key as the link wrote it.
 */
export function fromUrl(hash) {
  const s = copyState(DEFAULTS);
  const rejected = [];
  const params = new URLSearchParams(String(hash).replace(/^#/, ''));
  const v = params.get('v') ?? '1';
  if (!Object.hasOwn(readers, v)) rejected.push(`v must be ${Object.keys(readers).join(' or ')} (read as ${VERSION})`);
  const keys = (Object.hasOwn(readers, v) ? readers[v] : readers[VERSION])();
  const seen = new Set();
  for (const [name, raw] of params) {
    const k = keys.get(name);
    if (k === undefined || seen.has(k)) continue;
    seen.add(k);
    const r = check(k, raw, name);
    if ('error' in r) rejected.push(r.error); else put(s, k, r.value);
  }
  // The continuous-control numbers a link leaves out are its task's own defaults, and the regret
  // sizes it leaves out its protocol's.
  for (const [name, d] of Object.entries(CC_TASKS[s.control.task].settings)) if (!seen.has(`control.${name}`)) s.control[name] = d;
  for (const name of PROTOCOL_SIZES) if (!seen.has(`regret.${name}`)) s.regret[name] = PROTOCOLS[s.regret.protocol][name];
  // A named set of kept curves is its curves under the link's own settings (so the state holds JSON only).
  if (s.grid.kept === PAPER) s.grid.kept = paperCurves(s);
  return { state: s, rejected };
}

/** The text of value `v` of key `k` of state `s` in a link. */
function text(k, v, s) {
  switch (SCHEMA[k].kind) {
    case 'bool': return v ? '1' : '0';
    case 'numbers': return v.join(',');
    case 'map': return v.join('/');
    case 'curves': return keptText(k, v, s);
    default: return String(v);
  }
}

/** The hash for `s`, listing only what differs from the defaults ('#' for the defaults). */
export function toUrl(s) {
  const p = new URLSearchParams();
  const cc = CC_TASKS[s.control.task]?.settings ?? {};
  const sizes = PROTOCOLS[s.regret.protocol] ?? {};
  for (const k of Object.keys(SCHEMA)) {
    const [group, name] = k.split('.');
    const d = group === 'control' && Object.hasOwn(cc, name) ? cc[name]
      : group === 'regret' && PROTOCOL_SIZES.includes(name) ? sizes[name] : get(DEFAULTS, k);
    const v = get(s, k);
    if (v === d || v == null) continue;
    p.set(k, text(k, v, s));
  }
  const q = p.toString();
  return q ? `#v=${VERSION}&${q}` : '#';
}

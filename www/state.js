// The page's whole state and its round trip through the URL hash. The
// defaults, the paper's presets and the ranges come from the wasm module's
// catalog() (src/settings.rs): loadCatalog() fills the objects below, which
// main.js calls once after init(), before anything reads them.

/** The page's state keys and their defaults. */
export const DEFAULTS = {};
/** The paper's figures as partial states. */
export const PRESETS = {};
/** The paper's Appendix B settings per environment. */
export const ENV_PRESETS = {};
/** The accepted ranges, by parameter name ({min, max, allowed}). */
export const RANGES = {};
/** The continuous-control view's settings per task (lqr1, lqr2, pendulum),
 * from `catalog().defaults.function_approximation`: page keys, and the
 * task's own trust-region schedule. */
export const CC_TASKS = {};

/** Fills DEFAULTS, PRESETS, ENV_PRESETS, RANGES and SCHEMA from `catalog()`;
 * `slides` are the presenter's slide ids. */
export function loadCatalog(cat, { slides = [] } = {}) {
  const d = cat.defaults, p = cat.presets, r = d.regret, pi = d.policy_iteration;
  const envPreset = (b) => ({ eta0: b.eta0, decay: b.decay, samples: b.samples, iters: b.iterations });
  for (const [name, b] of Object.entries(p.appendix_b)) ENV_PRESETS[name] = envPreset(b);
  const regretState = (g) => ({
    rarms: g.arms, runs: g.runs, horizon: g.horizon, every: g.update_every,
    reta0: g.eta0, rdecay: g.decay, noise: g.noise, at: g.horizon,
  });
  Object.assign(DEFAULTS, {
    alpha: d.bandit_run.step.alpha, eta: d.bandit_run.step.eta,
    // bandit
    arms: d.arms.arms, seed: d.arms.seed, later: d.bandit_run.iterations, q: null,
    // regret
    ralphas: p.fig2.alphas.join(','), ucb: p.fig2.ucb, ...regretState(r), rseed: r.seed,
    // grid
    env: pi.env.name, mode: pi.mode, temp: 'schedule', ...ENV_PRESETS[pi.env.name], epsilon: p.epsilon,
    gseed: pi.seed, speed: 20, map: null, rw: '', gi: 0,
    // sampled-mode policy fit: 'proximal' or 'ml' (src/policy_iteration.rs Fit)
    fit: pi.fit,
    // kept learning curves as JSON [{l: label, s: spec, n: iterations, r: runs}], recomputed on open
    kc: '',
    // the regret curves shown were computed with the regret settings above (rerun on open)
    rdone: false,
    // the second α of the side-by-side grid comparison
    alpha2: 10,
    // presenter mode: the slide shown ('' = the normal page)
    slide: '',
    // high-contrast theme
    projector: false,
  });
  Object.assign(PRESETS, {
    fig1: { alpha: p.fig1.step.alpha, eta: p.fig1.step.eta, arms: d.arms.arms, seed: d.arms.seed, later: p.fig1.iterations, q: null },
    fig2: { ralphas: p.fig2.alphas.join(','), ucb: p.fig2.ucb, ...regretState(p.fig2.regret) },
    figA1: { alpha: p.fig_a1_alpha },
  });
  for (const f of p.fig4) {
    PRESETS[`fig4-${f.env.name}`] = {
      env: f.env.name, mode: f.mode, ...envPreset(f), temp: 'schedule', map: null, rw: '', alpha: f.alpha,
    };
  }
  Object.assign(RANGES, cat.ranges.reals);
  loadControl(cat);
  loadSchema(cat, slides);
}

/** The continuous-control view's keys (www/control.js), its presets and ranges. */
function loadControl(cat) {
  const fa = cat.defaults.function_approximation;
  for (const task of ['pendulum', 'lqr1', 'lqr2']) {
    const d = fa[task];
    const tr = d.temperature.trust_region;
    CC_TASKS[task] = {
      keys: { ceps: tr.epsilon, csamples: d.samples, cfeat: d.features, citers: d.iterations },
      decay: tr.decay, epsilonMin: tr.epsilon_min,
    };
  }
  Object.assign(DEFAULTS, {
    // task, temperature ('tr': trust region D_α ≤ ε; 'fixed': the global η), seed
    ctask: 'pendulum', ctemp: 'tr', cseed: fa.pendulum.seed, ...CC_TASKS.pendulum.keys,
    // the iteration shown (replayed on open), kept curves as JSON [{l, s, n, r}]
    ci: 0, ckc: '',
  });
  Object.assign(PRESETS, {
    'cc-pendulum': { ctask: 'pendulum', ctemp: 'tr', alpha: 1, cseed: fa.pendulum.seed, ...CC_TASKS.pendulum.keys, ci: fa.pendulum.iterations },
    'cc-lqr2': { ctask: 'lqr2', ctemp: 'tr', alpha: 1, cseed: fa.lqr2.seed, ...CC_TASKS.lqr2.keys, ci: fa.lqr2.iterations },
  });
  Object.assign(RANGES, {
    fa_epsilon: cat.ranges.fa_epsilon, fa_samples: cat.ranges.counts.fa_samples,
    fa_features: cat.ranges.counts.fa_features, iterations: cat.ranges.counts.iterations,
  });
}

/** What each state key accepts, filled by loadCatalog from the catalog's
 * ranges: `{kind, …}` with kind one of real, int (min, max, allowed), bool,
 * choice (choices: env, mode, …, slide), numbers (q), alphas (ralphas), map,
 * rewards (rw) and curves (kc, ckc: kept curves as JSON). Links and boxes are
 * checked against this one table. */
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

/** Fills SCHEMA; `slides` are the presenter's slide ids. */
function loadSchema(cat, slides) {
  const r = cat.ranges.reals, c = cat.ranges.counts;
  const count = (k) => int(c[k].min, c[k].max);
  const choice = (...choices) => ({ kind: 'choice', choices, allowed: `one of ${choices.join(', ')}` });
  const bool = { kind: 'bool', allowed: '0 or 1' };
  const cells = cat.ranges.budgets.find((b) => b.name === 'map').limit;
  const curves = { kind: 'curves', allowed: `a list of at most ${MAX_KEPT} kept curves` };
  Object.assign(SCHEMA, {
    alpha: real(r.alpha), eta: real(r.eta),
    // The bandit's boxes: up to 50 arms keep every chart legible.
    arms: int(2, 50), seed: SEED, later: int(5, 1000),
    q: { kind: 'numbers', minLength: 2, maxLength: 50, bound: 1e6, allowed: '2 to 50 finite numbers (|Q| ≤ 1e6), separated by commas' },
    ralphas: { kind: 'alphas', maxLength: 40, min: r.alpha.min, max: r.alpha.max, allowed: '1 to 40 numbers in [−100, 100], separated by commas' },
    ucb: bool, rarms: count('regret_arms'), runs: count('regret_runs'), horizon: count('horizon'),
    every: count('update_every'), reta0: real(r.eta0), rdecay: real(r.decay), noise: real(r.noise),
    at: int(1, c.horizon.max), rseed: SEED, rdone: bool,
    env: choice(...Object.keys(cat.presets.appendix_b)), mode: choice('exact', 'sampled'),
    temp: choice('schedule', 'fixed', 'tr'), fit: choice('proximal', 'ml'),
    eta0: real(r.eta0), decay: real(r.decay), epsilon: real(r.epsilon), samples: count('samples'),
    iters: count('iterations'), gseed: SEED, speed: int(1, 60), gi: int(0, c.iterations.max),
    map: { kind: 'map', cells, allowed: `rows of S, F, H, G, C or # of equal length joined by /, at most ${cells} cells` },
    rw: { kind: 'rewards', cells, bound: 1e6, allowed: `cell:reward pairs (cells in [0, ${cells - 1}], |reward| ≤ 1e6) separated by commas` },
    kc: curves,
    alpha2: real(r.alpha), slide: { kind: 'choice', choices: ['', ...slides], allowed: 'a slide of the presentation' },
    projector: bool,
    ctask: choice('pendulum', 'lqr1', 'lqr2'), ctemp: choice('tr', 'fixed'), cseed: SEED,
    ceps: real(cat.ranges.fa_epsilon), csamples: count('fa_samples'), cfeat: count('fa_features'),
    citers: count('iterations'), ci: int(0, c.iterations.max),
    ckc: curves,
  });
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
    case 'alphas': {
      const a = numbers(raw);
      if (!a.length || a.length > sc.maxLength || !a.every((v) => Number.isFinite(v) && v >= sc.min && v <= sc.max)) reject();
      return a.join(',');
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
    case 'curves': return raw === '' ? '' : keptCurves(raw);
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
 * when it recomputes the curve. */
function keptCurves(raw) {
  let list;
  try { list = JSON.parse(raw); } catch { reject(); }
  const ok = (c) => plain(c) && typeof c.l === 'string' && c.l.length <= MAX_LABEL && plain(c.s) && shallow(c.s, MAX_DEPTH)
    && Number.isInteger(c.n) && c.n >= 1 && c.n <= SCHEMA.iters.max
    && Number.isInteger(c.r) && c.r >= 1 && c.r <= MAX_KEPT_RUNS;
  if (!Array.isArray(list) || list.length > MAX_KEPT || !list.every(ok)) reject();
  return list.length ? JSON.stringify(list.map((c) => ({ l: plainText(c.l), s: c.s, n: c.n, r: c.r }))) : '';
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

/**
 * Parses the hash `#k=v&…` over the defaults: `{state, rejected}`. Unknown
 * keys are ignored; a value its key does not accept falls back to the
 * default and is listed in `rejected` (messages naming the key), and the
 * rest of the link still applies.
 */
export function fromUrl(hash) {
  const s = { ...DEFAULTS };
  const rejected = [];
  const params = new URLSearchParams(String(hash).replace(/^#/, ''));
  const seen = new Set();
  for (const [k, raw] of params) {
    if (!Object.hasOwn(SCHEMA, k) || seen.has(k)) continue;
    seen.add(k);
    const r = check(k, raw);
    if ('error' in r) rejected.push(r.error); else s[k] = r.value;
  }
  // The continuous-control numbers a link leaves out are its task's own defaults.
  for (const [k, v] of Object.entries(CC_TASKS[s.ctask].keys)) if (!seen.has(k)) s[k] = v;
  return { state: s, rejected };
}

/** The hash for `s`, listing only what differs from the defaults. */
export function toUrl(s) {
  const p = new URLSearchParams();
  const cc = CC_TASKS[s.ctask]?.keys ?? {};
  for (const [k, d0] of Object.entries(DEFAULTS)) {
    const d = k in cc ? cc[k] : d0;
    const v = s[k];
    if (v === d || v == null) continue;
    if (typeof d === 'boolean' || typeof v === 'boolean') p.set(k, v ? '1' : '0');
    else if (k === 'q') p.set(k, v.join(','));
    else if (k === 'map') p.set(k, v.join('/'));
    else p.set(k, String(v));
  }
  return '#' + p.toString();
}

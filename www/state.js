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

/** Fills DEFAULTS, PRESETS, ENV_PRESETS and RANGES from `catalog()`. */
export function loadCatalog(cat) {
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

/** Parses the hash `#k=v&…` over the defaults; unknown keys and bad values are ignored. */
export function fromUrl(hash) {
  const s = { ...DEFAULTS };
  const params = new URLSearchParams(hash.replace(/^#/, ''));
  for (const [k, raw] of params) {
    if (!(k in DEFAULTS)) continue;
    const d = DEFAULTS[k];
    if (typeof d === 'number') {
      const v = Number(raw);
      if (Number.isFinite(v)) s[k] = v;
    } else if (typeof d === 'boolean') {
      s[k] = raw === '1';
    } else if (k === 'q' || k === 'map') {
      s[k] = raw ? raw.split(k === 'q' ? ',' : '/') : null;
      if (k === 'q') s.q = s.q.map(Number);
      if (k === 'q' && !s.q.every(Number.isFinite)) s.q = null;
    } else {
      s[k] = raw;
    }
  }
  // The continuous-control numbers a link leaves out are its task's own defaults.
  const cc = CC_TASKS[s.ctask];
  if (cc) for (const [k, v] of Object.entries(cc.keys)) if (!params.has(k)) s[k] = v;
  return s;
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

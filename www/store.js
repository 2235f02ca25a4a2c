// The page's one state, grouped by view, and what the catalog says of it.
// The defaults, the paper's presets, the ranges and the constants the views
// draw with come from the wasm module's catalog() (src/experiment/catalog.rs):
// loadCatalog() fills the objects below, which main.js calls once after
// init(), before anything reads them. The URL codec is www/url.js.
//
// The state: α and η (every view follows them), the presenter's slide and
// the high-contrast theme at the top; each view's own settings in its group:
//   bandit   arms, seed, iterations (Fig. 1's later column), q (arm values; null: from the seed)
//   regret   alphas, ucb, learners (the baselines drawn, by name), epsilons (one
//            ε-greedy curve each), tau, ucbC, protocol, measure (what the chart
//            shows: MEASURES), arms, runs, horizon, updateEvery, eta0, decay, noise, seed,
//            at (the step Fig. 3 reads), done (the curves shown belong to these settings)
//   grid     env, mode, temperature, eta0, decay, epsilon, samples, fit, seed, iterations,
//            speed, map, rewards, iteration (the one shown), kept (kept curves as JSON)
//   compare  alpha (the second α)
//   control  task, temperature, seed, epsilon, samples, features, iterations, iteration, kept

/** The views' groups of the state. */
export const GROUPS = ['bandit', 'regret', 'grid', 'compare', 'control'];

/** What the regret chart can show: pseudo-regret, average reward, % optimal action. */
export const MEASURES = ['regret', 'reward', 'optimal'];
/** The regret experiment's learners, by name: `{describe, options}`. */
export const LEARNERS = {};
/** The names of the baselines the regret view lists with a checkbox each (all
 * but the α learner and UCB, which have their own boxes). */
export const BASELINES = [];
/** The regret protocols' sizes, by name: `{arms, noise, runs, horizon}`. */
export const PROTOCOLS = {};

/** The state's defaults. */
export const DEFAULTS = {};
/** The paper's figures as partial states. */
export const PRESETS = {};
/** The paper's Appendix B settings per environment (a partial `grid` group). */
export const ENV_PRESETS = {};
/** The continuous-control view's settings per task (lqr1, lqr2, pendulum),
 * from `catalog().defaults.function_approximation`: its `control` settings,
 * and the task's own trust-region schedule. */
export const CC_TASKS = {};
/** The α of Fig. 1's rows and of Fig. 4's curves, and the runs each of those curves averages. */
export const FIGURES = {};
/** The pendulum's time step `dt` (s) and torque bound `maxTorque`. */
export const PENDULUM = {};

/** Fills DEFAULTS, PRESETS, ENV_PRESETS, CC_TASKS, FIGURES and PENDULUM from `catalog()` (its ranges are www/url.js's SCHEMA). */
export function loadCatalog(cat) {
  const d = cat.defaults, p = cat.presets, r = d.regret, pi = d.policy_iteration, fa = d.function_approximation;
  const envPreset = (b) => ({ eta0: b.eta0, decay: b.decay, samples: b.samples, iterations: b.iterations });
  for (const [name, b] of Object.entries(p.appendix_b)) ENV_PRESETS[name] = envPreset(b);
  for (const l of p.learners) LEARNERS[l.name] = { describe: l.describe, options: l.options };
  BASELINES.splice(0, BASELINES.length, ...p.learners.map((l) => l.name).filter((n) => n !== 'alpha' && n !== 'ucb'));
  Object.assign(PROTOCOLS, p.protocols);
  // A protocol's arms, runs and noise unless the settings give them.
  const regret = (g) => ({
    protocol: g.protocol, arms: g.arms ?? PROTOCOLS[g.protocol].arms, runs: g.runs ?? PROTOCOLS[g.protocol].runs,
    horizon: g.horizon, updateEvery: g.update_every,
    eta0: g.eta0, decay: g.decay, noise: g.noise ?? PROTOCOLS[g.protocol].noise, at: g.horizon,
  });
  const ld = p.learner_defaults;
  const baselines = { learners: '', epsilons: String(ld.epsilon), tau: ld.tau, ucbC: ld.ucb_c, measure: 'regret' };
  for (const task of ['pendulum', 'lqr1', 'lqr2']) {
    const tr = fa[task].temperature.trust_region;
    CC_TASKS[task] = {
      settings: { epsilon: tr.epsilon, samples: fa[task].samples, features: fa[task].features, iterations: fa[task].iterations },
      decay: tr.decay, epsilonMin: tr.epsilon_min,
    };
  }
  Object.assign(DEFAULTS, {
    alpha: d.bandit_run.step.alpha, eta: d.bandit_run.step.eta,
    // presenter mode: the slide shown ('' = the normal page)
    slide: '',
    projector: false,
    bandit: { arms: d.arms.arms, seed: d.arms.seed, iterations: d.bandit_run.iterations, q: null },
    regret: { alphas: p.fig2.alphas.join(','), ucb: p.fig2.ucb, ...baselines, ...regret(p.fig2.regret), seed: r.seed, done: false },
    grid: {
      env: pi.env.name, mode: pi.mode, temperature: 'schedule', ...ENV_PRESETS[pi.env.name], epsilon: p.epsilon,
      // sampled-mode policy fit: 'proximal' or 'ml' (src/tabular/policy_iteration.rs Fit)
      fit: pi.fit, seed: pi.seed, speed: 20, map: null, rewards: '', iteration: 0,
      // kept learning curves as JSON [{l: label, s: spec, n: iterations, r: runs}], recomputed on open
      kept: '',
    },
    compare: { alpha: 10 },
    // temperature: 'tr' (trust region D_α ≤ ε) or 'fixed' (the global η)
    control: { task: 'pendulum', temperature: 'tr', seed: fa.pendulum.seed, ...CC_TASKS.pendulum.settings, iteration: 0, kept: '' },
  });
  const ccPreset = (task) => ({
    alpha: 1, control: { task, temperature: 'tr', seed: fa[task].seed, ...CC_TASKS[task].settings, iteration: fa[task].iterations },
  });
  Object.assign(PRESETS, {
    fig1: { alpha: p.fig1.step.alpha, eta: p.fig1.step.eta, bandit: { arms: d.arms.arms, seed: d.arms.seed, iterations: p.fig1.iterations, q: null } },
    fig2: { regret: { alphas: p.fig2.alphas.join(','), ucb: p.fig2.ucb, ...baselines, ...regret(p.fig2.regret) } },
    'fig2-baselines': { regret: { alphas: '0.5,1', ucb: true, ...baselines, learners: p.fig2.baselines.join(','), ...regret(p.fig2.regret) } },
    // Sutton and Barto's Fig. 2.2 (ε-greedy, % optimal action) and 2.4 (UCB c = 2, shown by its average reward).
    'sutton-barto': {
      regret: {
        alphas: '', ucb: true, ...baselines, ucbC: p.sutton_barto.ucb_c, learners: 'epsilon-greedy',
        epsilons: p.sutton_barto.epsilons.join(','), measure: 'optimal', ...regret(p.sutton_barto.regret),
      },
    },
    figA1: { alpha: p.fig_a1_alpha },
    'cc-pendulum': ccPreset('pendulum'),
    'cc-lqr2': ccPreset('lqr2'),
    // The side-by-side slide: cliffwalking after 10 exact iterations, where α = 0 and α = 10 still differ in half the cells.
    compare: { alpha: 0, compare: { alpha: 10 }, grid: { env: 'cliffwalking', mode: 'exact', ...ENV_PRESETS.cliffwalking, iterations: 10, temperature: 'schedule', map: null, rewards: '' } },
  });
  for (const f of p.fig4) {
    PRESETS[`fig4-${f.env.name}`] = {
      alpha: f.alpha, grid: { env: f.env.name, mode: f.mode, ...envPreset(f), temperature: 'schedule', map: null, rewards: '' },
    };
  }
  Object.assign(FIGURES, { fig1Alphas: p.fig1_alphas, fig4Alphas: p.fig4_alphas, fig4Runs: p.fig4[0].runs });
  Object.assign(PENDULUM, { dt: d.pendulum.dt, maxTorque: d.pendulum.max_torque });
}

/** Parses the reward overrides "cell:reward,…" (grid.rewards). */
export function parseRewards(text) {
  return text ? text.split(',').map((p) => p.split(':').map(Number)).filter(([i, r]) => Number.isInteger(i) && Number.isFinite(r)) : [];
}

/** The solver's settings of a grid run at `alpha` under state `s`: what the
 * grid view runs and keeps, and what a link's named set of kept curves
 * (www/url.js) is rebuilt from. */
export function gridSpec(s, alpha) {
  const g = s.grid;
  const spec = { env: { name: g.env, map: g.map, rewards: parseRewards(g.rewards) }, alpha, mode: g.mode, samples: g.samples, seed: g.seed };
  if (g.mode === 'sampled') spec.fit = g.fit;
  if (g.temperature === 'tr') spec.epsilon = g.epsilon;
  else if (g.temperature === 'fixed') Object.assign(spec, { eta0: s.eta, decay: 1 });
  else Object.assign(spec, { eta0: g.eta0, decay: g.decay });
  return spec;
}

/** A copy of state `s` (its groups copied, not shared). */
export const copyState = (s) => structuredClone(s);

/** Writes partial state `patch` into `s`: top-level values replace, groups merge. */
function assign(s, patch) {
  for (const [k, v] of Object.entries(patch)) {
    if (GROUPS.includes(k)) Object.assign(s[k], v);
    else s[k] = v;
  }
  return s;
}

/** State `s` with partial state `patch` applied, as a copy (`s` is unchanged). */
export const withPatch = (s, patch) => assign(copyState(s), patch);

/**
 * The page's store over `initial` (kept, not copied: `store.state` is it).
 * `update(patch)` changes settings; `record(patch)` notes what a view has
 * reached (an iteration, kept curves) for the link, without a redraw. Both
 * tell every subscriber `fn(patch, {record})`.
 */
export function createStore(initial) {
  const state = initial;
  const listeners = new Set();
  const notify = (patch, record) => { for (const fn of listeners) fn(patch, { record }); };
  return {
    state,
    update(patch) { assign(state, patch); notify(patch, false); },
    record(patch) { assign(state, patch); notify(patch, true); },
    /** `fn(patch, {record})` after each change; returns the unsubscribe. */
    subscribe(fn) { listeners.add(fn); return () => listeners.delete(fn); },
  };
}

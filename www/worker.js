// Long work off the main thread: regret curves, learning curves, and the grid
// run the page plays (a PolicyIteration handle that lives here). The page
// sends the compiled wasm module first ({job: JOB.INIT, module}); cancelling
// terminates the worker and the page starts a fresh one. The same worker also
// serves as a member of the regret pool (www/pool.js): messages with `op`
// follow www/pool-ops.js's protocol. Every message type is named in www/protocol.js.
import init, { regret, regretRuns, regretFold, regretFinish, learningCurve, PolicyIteration } from '../pkg/eppo.js';
import { JOB, REPLY } from './protocol.js';
import { poolOp, isPoolOp } from './pool-ops.js';

let ready = null;
let runner = null;

/** One learning curve: a single run stepped here (so it equals the run the
 * page plays), or the mean and 95% band of `runs` runs. */
function curve(spec, iterations, runs, progress) {
  if (runs > 1) {
    const c = learningCurve({ ...spec, iterations, runs }, (done) => { progress(done, runs); return true; });
    return { mean: c.mean_average_reward, ci95: c.ci95, unconverged: [] };
  }
  const r = new PolicyIteration(spec);
  try {
    const mean = [], unconverged = [];
    for (let i = 0; i < iterations; i++) {
      const it = r.step();
      mean.push(it.average_reward);
      if (it.converged === false) unconverged.push(i + 1);
    }
    return { mean, unconverged };
  } finally {
    r.free();
  }
}

const jobs = {
  [JOB.REGRET](data) {
    const total = data.requests.length * data.requests[0].runs;
    let before = 0;
    for (const req of data.requests) {
      const t0 = performance.now();
      const c = regret(req, (done) => {
        if (done % 20 === 0 || done === req.runs) self.postMessage({ type: REPLY.PROGRESS, done: before + done, total });
        return true;
      });
      before += req.runs;
      self.postMessage({ type: REPLY.CURVE, alpha: req.alpha, mean: c.mean, ci95: c.ci95, ms: performance.now() - t0 });
    }
  },
  /** `items: [{key, spec, iterations, runs}]`, answered one LEARNING message each. */
  [JOB.CURVES](data) {
    const total = data.items.reduce((s, it) => s + it.runs, 0);
    let before = 0;
    for (const item of data.items) {
      const t0 = performance.now();
      const c = curve(item.spec, item.iterations, item.runs, (done) => self.postMessage({ type: REPLY.PROGRESS, done: before + done, total }));
      before += item.runs;
      self.postMessage({ type: REPLY.PROGRESS, done: before, total });
      self.postMessage({ type: REPLY.LEARNING, key: item.key, mean: c.mean, ci95: c.ci95, unconverged: c.unconverged, ms: performance.now() - t0 });
    }
  },
  /** The grid run: a new handle for `spec`. */
  [JOB.GRID_START](data) {
    runner?.free();
    runner = new PolicyIteration(data.spec);
    self.postMessage({ type: REPLY.STARTED });
  },
  /** Steps the grid run until it has done `to` iterations, posting each:
   * only what the page shows (not ρ), the arrays moved, not copied. */
  [JOB.GRID_TO](data) {
    while (runner.iteration < data.to) {
      const t0 = performance.now();
      const { policy, values, average_reward, converged, termination, applied, eta, lambda, newton_steps, flow_residual } = runner.step();
      const it = {
        policy: Float64Array.from(policy), values: Float64Array.from(values),
        average_reward, converged, termination, applied, eta, lambda, newton_steps, flow_residual,
      };
      self.postMessage({ type: REPLY.ITERATION, index: runner.iteration, ms: performance.now() - t0, it }, [it.policy.buffer, it.values.buffer]);
    }
    self.postMessage({ type: REPLY.IDLE });
  },
};

/** A stepped run's jobs (its handle lives on between them) answer IDLE, not DONE. */
const STEPPED = new Set([JOB.GRID_START, JOB.GRID_TO, JOB.FA_START, JOB.FA_TO]);

self.onmessage = async ({ data }) => {
  // (A message that could not be cloned arrives as null.)
  if (data === null || typeof data !== 'object') { self.postMessage({ type: REPLY.ERROR, message: 'the worker received an unreadable message' }); return; }
  if (data.job === JOB.INIT) {
    ready = init({ module_or_path: data.module });
    return;
  }
  if (isPoolOp(data)) {
    try {
      await ready;
    } catch (e) {
      self.postMessage({ id: data.id, type: REPLY.ERROR, message: e?.message ?? String(e) });
      return;
    }
    poolOp({ regretRuns, regretFold, regretFinish }, data, (m, transfer) => self.postMessage(m, transfer ?? []));
    return;
  }
  try {
    await ready;
    if (!Object.hasOwn(jobs, data.job)) throw new Error(`unknown job ${String(data.job).slice(0, 40)}`);
    jobs[data.job](data);
    if (!STEPPED.has(data.job)) self.postMessage({ type: REPLY.DONE });
  } catch (e) {
    self.postMessage({ type: REPLY.ERROR, message: e?.message ?? String(e) });
  }
};

// ---- Continuous control (www/control.js): Algorithm 1 with function
// approximation. One FaRun handle per worker, stepped on request; each
// iteration is posted with the mean policy's rollout and, on the pendulum,
// the (θ, θ̇) grid of V^w and the mean action and the mean policy's score on
// gymnasium's Pendulum-v1 protocol. The runs over seeds are
// faRun's report (mean and 95% band), with progress.
import { faRun, FaRun } from '../pkg/eppo.js';

let faRunner = null;

/** The current mean policy's Pendulum-v1 score over `n` episodes: {episodes, mean, std}. */
function faScore(n) {
  const e = faRunner.evaluate(n);
  return { episodes: e.episodes, mean: e.mean_return, std: e.std_return };
}

/** What the page draws of the current iterate. */
function faFrame(gridN, scoreN) {
  return { rollout: faRunner.rollout(), grid: gridN ? faRunner.grid(gridN) : null, score: scoreN ? faScore(scoreN) : null };
}

/** One run's learning curve: per iteration what the page plots. */
function faSeries(it) {
  return {
    batch: it.batch_average_reward,
    exact: it.exact_average_reward ?? null,
    exactMean: it.exact_average_reward_mean ?? null,
    converged: it.critic_termination === 'converged' && it.policy_updated !== false,
  };
}

const faJobs = {
  /** A new handle for `settings`; answers its iteration 0 (the initial policy). */
  [JOB.FA_START](data) {
    faRunner?.free();
    faRunner = null;
    faRunner = new FaRun(data.settings);
    self.postMessage({ type: REPLY.STARTED, optimum: faRunner.optimum(), ...faFrame(data.gridN, data.scoreN) });
  },
  /** Steps until `to` iterations are done, posting each. */
  [JOB.FA_TO](data) {
    while (faRunner && faRunner.iteration < data.to) {
      const t0 = performance.now();
      const it = faRunner.step();
      const ms = performance.now() - t0;
      self.postMessage({ type: REPLY.ITERATION, index: faRunner.iteration, ms, it, ...faFrame(data.gridN, data.scoreN) });
    }
    self.postMessage({ type: REPLY.IDLE });
  },
  /** `items: [{key, settings, iterations, runs}]`: one FA_CURVE message
   * each. One run is stepped here (it equals the run the page plays); more
   * runs are faRun's mean and 95% band. */
  [JOB.FA_CURVES](data) {
    const total = data.items.reduce((s, it) => s + it.runs * it.iterations, 0);
    let before = 0;
    for (const item of data.items) {
      const t0 = performance.now();
      const settings = { ...item.settings, iterations: item.iterations, runs: item.runs };
      let curve;
      if (item.runs > 1) {
        const r = faRun(settings, (done) => { self.postMessage({ type: REPLY.PROGRESS, done: before + done, total }); return true; });
        const s = r.summary;
        curve = {
          batch: s.batch_average_reward, exact: s.exact_average_reward, exactMean: s.exact_average_reward_mean,
          unconvergedTotal: s.unconverged_critic_iterations, series: r.iterations.map(faSeries),
        };
      } else {
        const r = new FaRun(settings);
        try {
          const series = [];
          for (let i = 0; i < item.iterations; i++) {
            series.push(faSeries(r.step()));
            self.postMessage({ type: REPLY.PROGRESS, done: before + i + 1, total });
          }
          curve = { series, unconvergedTotal: series.filter((x) => !x.converged).length };
        } finally {
          r.free();
        }
      }
      before += item.runs * item.iterations;
      self.postMessage({ type: REPLY.FA_CURVE, key: item.key, curve, ms: performance.now() - t0 });
    }
  },
};
Object.assign(jobs, faJobs);

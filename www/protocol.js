// Every message type the page, its workers and the notes window exchange.
// It imports nothing, so scripts/dist.mjs can paste it into the single-file
// build's classic worker.

/** What the page asks of a worker (`{job, …}`, www/worker.js). */
export const JOB = Object.freeze({
  /** `{module}`: the compiled wasm module, sent first to every worker. */
  INIT: 'init',
  /** `{requests}`: regret curves, one worker for all runs. */
  REGRET: 'regret',
  /** `{items: [{key, spec, iterations, runs}]}`: grid learning curves. */
  CURVES: 'curves',
  /** `{spec}`: a new grid run (a PolicyIteration handle in the worker). */
  GRID_START: 'grid-start',
  /** `{to}`: step the grid run until it has done `to` iterations. */
  GRID_TO: 'grid-to',
  /** `{settings, gridN, scoreN}`: a new continuous-control run (a FaRun handle). */
  FA_START: 'fa-start',
  /** `{to, gridN, scoreN}`: step the continuous-control run to `to` iterations. */
  FA_TO: 'fa-to',
  /** `{items: [{key, settings, iterations, runs}]}`: continuous-control curves. */
  FA_CURVES: 'fa-curves',
});

/** What the regret pool asks of a worker (`{id, op, …}`, www/pool-ops.js). */
export const OP = Object.freeze({
  /** `{request, start, end}`: the curves of runs start..end. */
  RUNS: 'runs',
  /** `{request, acc, runs, finish}`: fold runs into a Welford accumulator. */
  FOLD: 'fold',
});

/** What a worker answers (`{type, …}`). */
export const REPLY = Object.freeze({
  /** `{done, total}` (a job), or `{id, done}` (a pool operation). */
  PROGRESS: 'progress',
  /** `{alpha, mean, ci95, ms}`: one regret curve. */
  CURVE: 'curve',
  /** `{key, mean, ci95, unconverged, ms}`: one grid learning curve. */
  LEARNING: 'learning',
  /** `{key, curve, ms}`: one continuous-control curve. */
  FA_CURVE: 'fa-curve',
  /** A stepped run's handle is made (continuous control adds its iteration 0: `{optimum, rollout, grid}`). */
  STARTED: 'started',
  /** `{index, ms, it, …}`: a stepped run's next iteration. */
  ITERATION: 'iteration',
  /** A stepped run has done the iterations asked for. */
  IDLE: 'idle',
  /** `{id, value}`: a pool operation's result. */
  RESULT: 'result',
  /** A job is over. */
  DONE: 'done',
  /** `{message}` (and `id` for a pool operation): the job failed. */
  ERROR: 'error',
});

/** What the presenter and its notes window say (www/notes.js). */
export const NOTE = Object.freeze({
  /** The notes window asks for the slide shown. */
  HELLO: 'eppo-notes-hello',
  /** `{key}`: a key pressed in the notes window. */
  KEY: 'eppo-notes-key',
  /** `{id, index, count, title, next}`: the slide shown. */
  SLIDE: 'eppo-slide',
});

/** The buffers of an object's Float64Arrays: the transfer list of a pool message, so that its arrays move rather than copy. */
export function buffers(o) {
  return Object.values(o ?? {}).filter((v) => v instanceof Float64Array).map((v) => v.buffer);
}

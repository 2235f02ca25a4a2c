// A pool of Web Workers, each with its own instance of the wasm module (no
// SharedArrayBuffer, so no cross-origin isolation needed), splitting the runs
// of regret experiments into pieces of consecutive runs. Each worker returns a
// piece's runs in run order (C_1 … C_T, rewards, best-arm indicators); as soon
// as a piece's predecessors are folded, a worker folds it into its request's
// accumulator (wasm `regretFold`, `regretFinish`), so every curve has the same
// bits as one worker computing all runs (`regret`), and a request holds its
// accumulator (4 × T doubles) and a few pieces, never runs × T. The protocol is www/pool-ops.js's.
//
// const pool = createPool();                       // navigator.hardwareConcurrency, at most 8
// const curves = await pool.regret(requests, { onProgress, onCurve });
// pool.cancel();                                   // terminates every worker; pending calls reject

import { OP, REPLY, buffers } from './protocol.js';

/** Workers for this machine: its logical cores, between 1 and `cap`. */
export function defaultSize(cap = 8) {
  const n = Number(globalThis.navigator?.hardwareConcurrency) || 1;
  return Math.max(1, Math.min(cap, Math.floor(n)));
}

/** Contiguous ranges [start, end) covering 0..runs in order, `parts` of them at most, sizes differing by ≤ 1. */
export function splitRuns(runs, parts) {
  const k = Math.max(1, Math.min(parts, runs));
  const out = [];
  for (let i = 0, start = 0; i < k; i++) {
    const end = start + Math.floor(runs / k) + (i < runs % k ? 1 : 0);
    out.push([start, end]);
    start = end;
  }
  return out;
}

export class Cancelled extends Error {
  constructor() { super('cancelled'); this.name = 'Cancelled'; }
}

/** `spawn()` makes one worker that speaks pool-worker.js's protocol (the page
 * passes its own worker.js, which does, so the single-file build's blob
 * workers can join the pool); by default a module worker from `url`. A piece
 * is at most `pieceValues` doubles (or one run). */
export function createPool({
  size = defaultSize(),
  url = null,
  pieceValues = 2 ** 20,
  // (The default URL is made only when used: relative to a blob: module, as in
  // the single-file build, new URL() throws.)
  spawn: make = () => new Worker(url ?? new URL('./pool-worker.js', import.meta.url), { type: 'module' }),
} = {}) {
  let workers = [];      // {worker, job}
  let queue = [];        // {msg, transfer, onProgress, resolve, reject}
  const pending = new Map(); // id -> the job running on a worker
  let nextId = 1;

  function spawn() {
    const w = { worker: make(), job: null };
    w.worker.onmessage = ({ data }) => {
      const job = pending.get(data.id);
      if (!job) return;
      if (data.type === REPLY.PROGRESS) { job.onProgress?.(data.done); return; }
      pending.delete(data.id);
      w.job = null;
      if (data.type === REPLY.RESULT) job.resolve(data.value); else job.reject(new Error(data.message));
      pump();
    };
    w.worker.onerror = (e) => {
      e.preventDefault?.();
      const job = w.job;
      if (job) { pending.delete(job.id); job.reject(new Error(e.message || 'a worker failed')); }
      w.job = null;
      pump();
    };
    return w;
  }

  /** Hands queued jobs to idle workers. */
  function pump() {
    if (queue.length) while (workers.length < size) workers.push(spawn());
    for (const w of workers) {
      if (w.job || !queue.length) continue;
      const job = queue.shift();
      w.job = job;
      pending.set(job.id, job);
      w.worker.postMessage(job.msg, job.transfer ?? []);
    }
  }

  /** Runs one message on the next idle worker; resolves with its result.
   * `first` puts it at the head of the queue. */
  function submit(msg, { transfer, onProgress, first = false } = {}) {
    return new Promise((resolve, reject) => {
      const id = nextId++;
      const job = { id, msg: { ...msg, id }, transfer, onProgress, resolve, reject };
      if (first) queue.unshift(job); else queue.push(job);
      pump();
    });
  }

  /** Terminates the workers that have no job. */
  function release() {
    workers = workers.filter((w) => w.job || void w.worker.terminate());
  }

  /**
   * The regret curves of `requests` (settings of `regret`), each split
   * into pieces of runs over the workers. `onProgress(done, total)` counts runs over all
   * requests and workers; `onCurve(index, curve)` fires as each curve is finished.
   * Resolves with the curves {mean, ci95, average_reward, optimal_action} (Float64Arrays) in request order.
   */
  function regret(requests, { onProgress, onCurve } = {}) {
    const total = requests.reduce((s, r) => s + r.runs, 0);
    let done = 0;
    const tick = (d) => { done += d; onProgress?.(done, total); };
    // Every request in `size` pieces at least (two workers share even a sweep
    // of many α, so the last piece leaves little idle time; runs cost differ by
    // α), and at least 2 × size pieces in all, so a worker finishing early finds
    // more; and pieces of at most max(1, ⌊pieceValues / 3T⌋) runs (a run is 3T values).
    const spread = size === 1 ? 1 : Math.max(size, Math.ceil((2 * size) / requests.length));
    const pieces = []; // {r, k, start, end} in request order, then run order
    let largest = 0; // doubles of the largest piece or accumulator
    const folds = requests.map((request, r) => {
      const cap = Math.max(1, Math.floor(pieceValues / (3 * request.horizon)));
      const ranges = splitRuns(request.runs, Math.max(spread, Math.ceil(request.runs / cap)));
      if (!ranges.length) ranges.push([0, request.runs]); // runs not a count: regretRuns says so
      ranges.forEach(([start, end], k) => {
        pieces.push({ r, k, start, end });
        largest = Math.max(largest, (end - start) * 3 * request.horizon, 4 * request.horizon);
      });
      return { request, count: ranges.length, next: 0, acc: null, ready: new Map(), busy: false };
    });
    return new Promise((resolve, reject) => {
      const curves = new Array(requests.length);
      let sent = 0, held = 0, left = requests.length, failed = false;
      const fail = (e) => { if (!failed) { failed = true; reject(e); } };
      // Pieces go out in run order, at most 2 × size of them computing or
      // waiting for their fold: the earliest is always among them, so the fold
      // always moves on, and the memory held stays a few pieces.
      function feed() {
        while (!failed && held < 2 * size && sent < pieces.length) {
          const p = pieces[sent++];
          held++;
          submit({ op: OP.RUNS, request: requests[p.r], start: p.start, end: p.end }, { onProgress: tick })
            .then((flat) => { folds[p.r].ready.set(p.k, flat); fold(p.r); }).catch(fail);
        }
      }
      /** Folds request r's next piece if it is there and no fold of r is under way. */
      function fold(r) {
        const f = folds[r];
        const flat = f.ready.get(f.next);
        if (failed || f.busy || !flat) return;
        f.ready.delete(f.next);
        f.busy = true;
        const finish = f.next === f.count - 1;
        const transfer = [flat.buffer, ...buffers(f.acc)];
        // Folds jump the queue: they free memory, and each curve shows as soon as its runs are done.
        submit({ op: OP.FOLD, request: f.request, acc: f.acc, runs: flat, finish }, { transfer, first: true }).then((value) => {
          f.busy = false;
          f.next++;
          held--;
          if (!finish) {
            f.acc = value;
            fold(r);
          } else {
            f.acc = null;
            curves[r] = value;
            onCurve?.(r, value);
            if (--left === 0) {
              // A worker's wasm memory never shrinks: one that held ≥ 4 MB of curves would keep it while idle.
              if (largest >= 2 ** 19) release();
              resolve(curves);
            }
          }
          feed();
        }).catch(fail);
      }
      if (!requests.length) resolve(curves);
      feed();
    });
  }

  /** Terminates every worker; every pending or queued call rejects with Cancelled. */
  function cancel() {
    for (const w of workers) w.worker.terminate();
    workers = [];
    const jobs = [...pending.values(), ...queue];
    pending.clear();
    queue = [];
    for (const job of jobs) job.reject(new Cancelled());
  }

  return {
    regret,
    cancel,
    get size() { return size; },
    /** Workers alive (idle ones included). */
    get workers() { return workers.length; },
    get running() { return pending.size + queue.length > 0; },
  };
}

// A pool of Web Workers, each with its own instance of the wasm module (no
// SharedArrayBuffer, so no cross-origin isolation needed), splitting the runs
// of regret experiments by run-index ranges. Each worker returns its runs'
// curves C_1 … C_T in run order; one worker joins the ranges in run order and
// merges them (wasm `regretMerge`), so every curve has the same bits as one
// worker computing all runs (`regret`).
//
// const pool = createPool();                       // navigator.hardwareConcurrency, at most 8
// const curves = await pool.regret(requests, { onProgress, onCurve });
// pool.cancel();                                   // terminates every worker; pending calls reject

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
 * workers can join the pool); by default a module worker from `url`. */
export function createPool({
  size = defaultSize(),
  url = null,
  // (The default URL is made only when used: relative to a blob: module, as in
  // the single-file build, new URL() throws.)
  spawn: make = () => new Worker(url ?? new URL('./pool-worker.js', import.meta.url), { type: 'module' }),
} = {}) {
  let workers = [];      // {worker, busy}
  let queue = [];        // {msg, transfer, onProgress, resolve, reject}
  const pending = new Map(); // id -> the job running on a worker
  let nextId = 1;

  function spawn() {
    const w = { worker: make(), job: null };
    w.worker.onmessage = ({ data }) => {
      const job = pending.get(data.id);
      if (!job) return;
      if (data.type === 'progress') { job.onProgress?.(data.done); return; }
      pending.delete(data.id);
      w.job = null;
      if (data.type === 'result') job.resolve(data.value); else job.reject(new Error(data.message));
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
    if (!workers.length && queue.length) workers = Array.from({ length: size }, spawn);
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

  /**
   * The regret curves of `requests` ({...config, alpha}; alpha null for UCB1), each split
   * into ranges of runs over the workers. `onProgress(done, total)` counts runs over all
   * requests and workers; `onCurve(index, curve)` fires as each curve is merged.
   * Resolves with the curves {mean, ci95} in request order.
   */
  async function regret(requests, { onProgress, onCurve } = {}) {
    const total = requests.reduce((s, r) => s + r.runs, 0);
    let done = 0;
    const tick = (d) => { done += d; onProgress?.(done, total); };
    // Every request in `size` pieces at least (two workers share even a sweep
    // of many α, so the last piece leaves little idle time; runs cost differ by
    // α), and at least 2 × size pieces in all, so a worker finishing early finds more.
    const pieces = size === 1 ? 1 : Math.max(size, Math.ceil((2 * size) / requests.length));
    return Promise.all(requests.map(async (request, index) => {
      const ranges = splitRuns(request.runs, pieces);
      const parts = await Promise.all(ranges.map(([start, end]) =>
        submit({ op: 'runs', request, start, end }, { onProgress: tick })));
      // The parts go to a worker as they are (transferred, not copied); it
      // joins them in run order and merges. Merges jump the queue, so each
      // curve shows as soon as its runs are done.
      const curve = await submit({ op: 'merge', request, runs: parts }, { transfer: parts.map((p) => p.buffer), first: true });
      onCurve?.(index, curve);
      return curve;
    }));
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
    get running() { return pending.size + queue.length > 0; },
  };
}

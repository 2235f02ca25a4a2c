// One Web Worker at a time per caller; cancel() terminates it.
export function createJobs() {
  let worker = null;
  return {
    /** Starts `msg`; `on(message)` sees every message until 'done' or 'error'. */
    start(msg, on) {
      this.cancel();
      worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
      worker.onmessage = ({ data }) => {
        on(data);
        if (data.type === 'done' || data.type === 'error') this.cancel();
      };
      worker.onerror = (e) => { on({ type: 'error', message: e.message || 'the worker failed' }); this.cancel(); };
      worker.postMessage(msg);
    },
    cancel() {
      if (worker) worker.terminate();
      worker = null;
    },
    get running() {
      return worker !== null;
    },
  };
}

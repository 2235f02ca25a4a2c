// One Web Worker at a time per caller; cancel() terminates it.
import { newWorker } from './wasm.js';

export function createJobs() {
  let worker = null;
  return {
    /** Starts `msg`; `on(message)` sees every message until 'done' or 'error'. */
    start(msg, on) {
      this.cancel();
      const w = newWorker();
      worker = w;
      w.onmessage = ({ data }) => {
        if (worker !== w) return;
        on(data);
        if (data.type === 'done' || data.type === 'error') this.cancel();
      };
      w.onerror = (e) => { if (worker === w) { on({ type: 'error', message: e.message || 'the worker failed' }); this.cancel(); } };
      w.postMessage(msg);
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

// One Web Worker at a time per caller; cancel() terminates it.
import { newWorker, route } from './wasm.js';
import { REPLY } from './protocol.js';

export function createJobs() {
  let worker = null;
  return {
    /** Starts `msg`; `on(message)` sees every message until DONE or ERROR. */
    start(msg, on) {
      this.cancel();
      const w = newWorker();
      worker = w;
      route(w, () => worker, (data) => {
        on(data);
        if (data.type === REPLY.DONE || data.type === REPLY.ERROR) this.cancel();
      });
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

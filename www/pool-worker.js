// One worker of the pool (www/pool.js): its own wasm instance, no shared memory.
// Messages in: {id, op: 'runs', request, start, end} or {id, op: 'merge', request, runs};
// out: {id, type: 'progress', done}, {id, type: 'result', value}, {id, type: 'error', message}.
import init, { regretRuns, regretMerge } from '../pkg/eppo.js';

const ready = init();

self.onmessage = async ({ data }) => {
  await ready;
  const { id } = data;
  try {
    if (data.op === 'runs') {
      let last = 0;
      const flat = regretRuns(data.request, data.start, data.end, (done) => {
        // Progress in steps of 10 runs keeps the messages few.
        if (done - last >= 10 || done === data.end - data.start) {
          self.postMessage({ id, type: 'progress', done: done - last });
          last = done;
        }
        return true;
      });
      self.postMessage({ id, type: 'result', value: flat }, [flat.buffer]);
    } else if (data.op === 'merge') {
      self.postMessage({ id, type: 'result', value: regretMerge(data.request, data.runs) });
    } else {
      throw new Error(`unknown operation ${data.op}`);
    }
  } catch (e) {
    self.postMessage({ id, type: 'error', message: e?.message ?? String(e) });
  }
};

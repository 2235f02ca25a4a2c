// The regret pool's two operations (www/pool.js), answered alike by
// www/pool-worker.js and www/worker.js (the page's worker, which joins the
// pool). The wasm functions come in as an argument, so this file imports
// nothing and scripts/dist.mjs can paste it into the single-file build's
// classic worker.
//
// In:  {id, op: 'runs', request, start, end}  the curves C_1 … C_T of runs start..end, flat, in run order
//      {id, op: 'merge', request, runs}       their mean and 95% band (the bits of one `regret` call);
//                                             runs: one flat Float64Array, or the ranges' arrays in run order
// Out: {id, type: 'progress', done}, {id, type: 'result', value}, {id, type: 'error', message}.

/** True for a message of the pool's protocol. */
export const isPoolOp = (data) => typeof data?.op === 'string';

/** The ranges' curves as one array, in run order. */
function join(runs) {
  if (!Array.isArray(runs)) return runs;
  if (runs.length === 1) return runs[0];
  const flat = new Float64Array(runs.reduce((n, r) => n + r.length, 0));
  let at = 0;
  for (const r of runs) { flat.set(r, at); at += r.length; }
  return flat;
}

/** Answers one pool message with `wasm` ({regretRuns, regretMerge}); `post(message, transfer)` sends. */
export function poolOp(wasm, data, post) {
  const { id } = data;
  try {
    if (data.op === 'runs') {
      let last = 0;
      const flat = wasm.regretRuns(data.request, data.start, data.end, (done) => {
        // Progress in steps of 10 runs keeps the messages few.
        if (done - last >= 10 || done === data.end - data.start) {
          post({ id, type: 'progress', done: done - last });
          last = done;
        }
        return true;
      });
      post({ id, type: 'result', value: flat }, [flat.buffer]);
    } else if (data.op === 'merge') {
      post({ id, type: 'result', value: wasm.regretMerge(data.request, join(data.runs)) });
    } else {
      throw new Error(`unknown operation ${data.op}`);
    }
  } catch (e) {
    post({ id, type: 'error', message: e?.message ?? String(e) });
  }
}

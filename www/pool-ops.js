// The regret pool's two operations (www/pool.js), answered alike by
// www/pool-worker.js and www/worker.js (the page's worker, which joins the
// pool). The wasm functions come in as an argument, so this file imports only
// www/protocol.js, and scripts/dist.mjs can paste both into the single-file
// build's classic worker.
//
// In:  {id, op: OP.RUNS, request, start, end}        runs start..end, flat, in run order (per run C_1 … C_T,
//                                                    the rewards, the best-arm indicators)
//      {id, op: OP.FOLD, request, acc, runs, finish} acc ({mean, m2, reward, optimal, runs}: Welford's state and the
//                                                    sums after runs 0..acc.runs, null before the first) with the
//                                                    next runs `runs` folded in; with `finish`, the curves {mean,
//                                                    ci95, average_reward, optimal_action} instead (when every run
//                                                    is folded: the bits of one `regret` call)
// Out: {id, type: REPLY.PROGRESS, done}, {id, type: REPLY.RESULT, value}, {id, type: REPLY.ERROR, message}.
// Every Float64Array goes both ways transferred, not copied.
import { OP, REPLY, buffers } from './protocol.js';

/** True for a message of the pool's protocol. */
export const isPoolOp = (data) => typeof data?.op === 'string';

/** Answers one pool message with `wasm` ({regretRuns, regretFold, regretFinish});
 * `post(message, transfer)` sends. */
export function poolOp(wasm, data, post) {
  const { id } = data;
  try {
    if (data.op === OP.RUNS) {
      let last = 0;
      const flat = wasm.regretRuns(data.request, data.start, data.end, (done) => {
        // Progress in steps of 10 runs keeps the messages few.
        if (done - last >= 10 || done === data.end - data.start) {
          post({ id, type: REPLY.PROGRESS, done: done - last });
          last = done;
        }
        return true;
      });
      post({ id, type: REPLY.RESULT, value: flat }, [flat.buffer]);
    } else if (data.op === OP.FOLD) {
      const acc = wasm.regretFold(data.request, data.acc, data.runs);
      const value = data.finish ? wasm.regretFinish(data.request, acc) : acc;
      post({ id, type: REPLY.RESULT, value }, buffers(value));
    } else {
      throw new Error(`unknown operation ${data.op}`);
    }
  } catch (e) {
    post({ id, type: REPLY.ERROR, message: e?.message ?? String(e) });
  }
}

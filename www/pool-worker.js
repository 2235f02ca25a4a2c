// One worker of the pool (www/pool.js): its own wasm instance, no shared
// memory; the protocol is www/pool-ops.js's.
import init, { regretRuns, regretFold, regretFinish } from '../pkg/eppo.js';
import { poolOp } from './pool-ops.js';
import { REPLY } from './protocol.js';

const ready = init();

self.onmessage = async ({ data }) => {
  try {
    await ready;
  } catch (e) {
    self.postMessage({ id: data.id, type: REPLY.ERROR, message: `the solver failed to load: ${e?.message ?? e}` });
    return;
  }
  poolOp({ regretRuns, regretFold, regretFinish }, data, (m, transfer) => self.postMessage(m, transfer ?? []));
};

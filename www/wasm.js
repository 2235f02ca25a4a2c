// Loads the solver once: compiles the wasm module (from pkg/, or from the
// bytes inlined into the single-file build) and hands the same compiled
// module to every worker, so a worker starts without fetching anything.
import init, * as api from '../pkg/eppo.js';
import { scriptUrl } from './dom.js';
import { JOB, REPLY } from './protocol.js';

let compiled = null;

/** The single-file build (scripts/dist.sh) sets `globalThis.EPPO_INLINE`
 * to `{wasm: base64, worker: source}`. */
const inline = () => globalThis.EPPO_INLINE;

function bytesOf(b64) {
  const s = atob(b64);
  const out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
  return out;
}

/** Compiles and instantiates the module; resolves to the wasm API. */
export async function loadSolver() {
  if (inline()) {
    compiled = await WebAssembly.compile(bytesOf(inline().wasm));
  } else {
    const url = new URL('../pkg/eppo_bg.wasm', import.meta.url);
    const res = await fetch(url);
    if (!res.ok) throw new Error(`${url.pathname}: HTTP ${res.status} (build it with scripts/pkg.sh)`);
    compiled = await WebAssembly.compileStreaming(res);
  }
  await init({ module_or_path: compiled });
  return api;
}

let workerUrl = null;
/** A new worker with the solver (call after loadSolver). */
export function newWorker() {
  if (!workerUrl) {
    workerUrl = inline()
      ? URL.createObjectURL(new Blob([inline().worker], { type: 'text/javascript' }))
      : new URL('./worker.js', import.meta.url);
  }
  // The inlined worker is a classic script (file:// pages cannot start module workers from blob: URLs).
  const w = new Worker(scriptUrl(workerUrl), inline() ? {} : { type: 'module' });
  w.postMessage({ job: JOB.INIT, module: compiled });
  return w;
}

/** Routes `w`'s messages, and its failure as an ERROR reply, to
 * `on` while `current()` is `w` (a replaced worker's late messages are dropped). */
export function route(w, current, on) {
  w.onmessage = ({ data }) => { if (current() === w) on(data); };
  w.onerror = (e) => { if (current() === w) on({ type: REPLY.ERROR, message: e.message || 'the worker failed' }); };
  w.onmessageerror = () => { if (current() === w) on({ type: REPLY.ERROR, message: 'a message from the worker could not be read' }); };
}

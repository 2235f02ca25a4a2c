// A run stepped in a worker, as the grid view and the continuous-control view
// play theirs: a handle lives in the worker (www/worker.js), the view asks
// for "iterations up to n" and shows what comes back. The run keeps every
// iteration computed for its settings (its key), so a replay after a cancel
// or a step back costs nothing, and follows settings that change (a dragged
// α) with at most one new worker per RESTART_MS.
import { newWorker, route } from './wasm.js';
import { REPLY } from './protocol.js';

/** Restarts follow a moving α at most this often (a new worker costs the main thread ~20 ms); the last change always gets its run. */
const RESTART_MS = 150;

/**
 * `start()` and `stepTo(n)` are the jobs that make the worker's handle for
 * the current settings and step it to n iterations; `limit()` is the
 * iteration count; `keep(m)` what the run keeps of an ITERATION reply.
 * `pace()` is the iterations shown per second while playing (all are asked
 * at once); without it, playing asks one iteration at a time and shows each
 * as it arrives, so Pause stops after the one under way. With `initial`, the
 * worker starts with the run, even when no iteration is asked for, and its
 * STARTED reply is the run's iteration 0 (`run.started`). `onChange()` hears
 * of everything to redraw, `onPlaying(on)` of play and pause,
 * `onError(message)` of a failed run, and `rerender()` is called for a
 * restart that `follow` held back. `spawn()` makes a worker with the solver
 * (www/wasm.js's) and `now()` reads the clock of `follow`'s throttle; the
 * tests pass their own.
 */
export function createSteppedRun({
  start, stepTo, limit, keep = (m) => m.it, pace = null, initial = false,
  onChange, onPlaying = () => {}, onError, rerender = () => {}, spawn = newWorker,
  now = () => performance.now(),
}) {
  let key = ''; // the settings the iterations belong to
  let history = []; // what `keep` kept of each iteration computed for `key`
  let started = null; // the STARTED reply (with `initial`)
  let stepTimes = []; // ms per iteration, in the worker
  let wanted = 0; // the iteration the user asked to see
  let requested = 0; // iterations asked of the worker
  let worker = null;
  let playing = false;
  let failed = false;
  let error = ''; // the worker's message when the run failed
  let lastRestart = 0;
  let pendingRestart = 0;

  const shown = () => Math.min(wanted, history.length, limit());
  const computing = () => worker !== null && (requested > history.length || (initial && !started));

  function stopWorker() {
    worker?.terminate();
    worker = null;
    requested = 0;
  }

  /** A fresh worker for the current settings (what is known is kept: a replay skips it). */
  function startWorker() {
    stopWorker();
    const w = spawn();
    worker = w;
    route(w, () => worker, onMessage);
    w.postMessage(start());
  }

  function ask(n) {
    if (n > requested) {
      requested = n;
      worker.postMessage(stepTo(n));
    }
  }

  function onMessage(m) {
    if (m.type === REPLY.STARTED) {
      if (initial && !started) started = m;
    } else if (m.type === REPLY.ITERATION) {
      if (m.index > history.length) {
        history.push(keep(m));
        stepTimes.push(m.ms);
      }
      if (playing && !pace) {
        if (history.length >= limit()) play(false);
        else if (m.index >= requested) ask(Math.min(limit(), history.length + 1));
      }
    } else if (m.type === REPLY.ERROR) {
      failed = true;
      error = m.message;
      wanted = Math.min(wanted, history.length);
      play(false);
      stopWorker();
      onError(m.message);
    }
    onChange();
  }

  /** Asks the worker for iterations up to `n` (at most the iteration count). */
  function request(n) {
    n = Math.min(n, limit());
    if (failed) return;
    if (!worker && (n > history.length || (initial && !started))) startWorker();
    if (worker) ask(playing && !pace ? Math.min(n, history.length + 1) : n);
    onChange();
  }

  /** New settings (`k`): a new run, shown at iteration `n` once computed; with `ok` false it fails at once (the view said why). */
  function restart(k, n, { ok = true } = {}) {
    key = k;
    history = [];
    started = null;
    stepTimes = [];
    wanted = n;
    stopWorker();
    failed = !ok;
    error = '';
    if (failed) play(false);
    else request(playing ? limit() : wanted); // a run playing through a change keeps playing
    onChange();
  }

  function play(on) {
    playing = on && shown() < limit() && !failed;
    onPlaying(playing);
    if (!pace) {
      if (playing) {
        wanted = limit();
        request(limit());
      } else {
        // Pausing: the iteration under way still arrives and is shown; nothing more is asked.
        wanted = Math.min(wanted, Math.max(history.length, requested));
      }
      return;
    }
    if (!playing) return;
    request(limit());
    let last = performance.now();
    let owed = 1; // the first iteration shows at once
    const tick = (now) => {
      if (!playing) return;
      owed = Math.min(owed + ((now - last) / 1000) * pace(), 2);
      last = now;
      let moved = false;
      while (owed >= 1 && wanted < limit() && history.length > wanted) {
        wanted++;
        owed -= 1;
        moved = true;
      }
      if (moved) onChange();
      if (wanted >= limit()) play(false);
      else requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  return {
    get key() { return key; },
    /** What was kept of each iteration computed. */
    get history() { return history; },
    get started() { return started; },
    get stepTimes() { return stepTimes; },
    get wanted() { return wanted; },
    get playing() { return playing; },
    get failed() { return failed; },
    get error() { return error; },
    /** The iteration shown: the one asked for, once computed. */
    shown,
    /** True while the worker computes what was asked. */
    computing,
    request,
    restart,
    play,
    /** Shows iteration `n`, computed in the worker if it is not yet. */
    show(n) {
      wanted = n;
      request(n);
    },
    /** One iteration further (presses queue up: the view follows as iterations arrive); false at the last. */
    step() {
      if (playing) play(false);
      if (wanted >= limit()) return false;
      wanted++;
      request(wanted);
      return true;
    },
    /** Back to iteration 0 (what was computed is kept). */
    rewind() {
      play(false);
      wanted = 0;
      onChange();
    },
    /** Stops the worker; the run shows what it has. */
    cancel() {
      play(false);
      stopWorker();
      wanted = history.length;
      onChange();
    },
    /**
     * Follows settings `k`: false when they are the run's; else `restartFor(previousKey)`
     * restarts the run now, or `rerender()` once RESTART_MS have passed since the last restart.
     */
    follow(k, restartFor) {
      if (k === key) return false;
      clearTimeout(pendingRestart);
      const wait = lastRestart + RESTART_MS - now();
      if (key && wait > 0) {
        pendingRestart = setTimeout(rerender, wait);
        return true;
      }
      lastRestart = now();
      restartFor(key);
      return true;
    },
  };
}

/**
 * A stepped run's status line, through `setStatus`: `busy(text)` while it
 * computes, `warn(n, text)` once per iteration reached (a later message, an
 * error or Cancelled, stays), and `idle(text)` after either, once. `forget()`:
 * the line shows someone else's message now (an error), which idle must not replace;
 * `failed(text)` shows the run's own error, which neither warn nor idle replaces
 * until the next `busy`.
 */
export function runStatus(setStatus) {
  let said = false;
  let warnedAt = -1;
  let failed = false;
  return {
    busy(text) {
      setStatus(text, 'busy');
      said = true;
      warnedAt = -1;
      failed = false;
    },
    warn(n, text) {
      if (failed || warnedAt === n) return;
      warnedAt = n;
      setStatus(text, 'warn');
      said = true;
    },
    idle(text) {
      if (!said) return;
      said = false;
      setStatus(text);
    },
    forget() { said = false; },
    /** An error, which stays in the line (the next draw must not replace it). */
    failed(text) {
      setStatus(text, 'error');
      said = false;
      failed = true;
    },
  };
}

/** An `onPlaying` that shows play or pause on `button` (its text and aria-pressed). */
export const playButton = (button) => (on) => {
  button.textContent = on ? 'Pause' : 'Play';
  button.setAttribute('aria-pressed', String(on));
};

/** Wires a view's Play, Step, Reset and Cancel buttons (elements) to `panel`. */
export function bindButtons(panel, { play, step, reset, cancel }) {
  play.addEventListener('click', () => panel.togglePlay());
  step.addEventListener('click', () => panel.stepOnce());
  reset.addEventListener('click', () => panel.reset());
  cancel.addEventListener('click', () => panel.cancel());
}

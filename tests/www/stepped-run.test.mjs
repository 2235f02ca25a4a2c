// The stepped run (www/stepped-run.js) under Node, against workers that
// record what they are sent and answer what a test tells them to.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const { createSteppedRun, runStatus } = await import(path.join(ROOT, 'www/stepped-run.js'));
const { REPLY } = await import(path.join(ROOT, 'www/protocol.js'));
// Paced play draws on animation frames.
globalThis.requestAnimationFrame ??= (f) => setTimeout(() => f(performance.now()), 16);

/** A stepped run of `limit` iterations over recording workers: `{run, workers, heard, reply}`. */
function setup({ limit = 5, ...options } = {}) {
  const workers = [];
  const heard = { playing: [], errors: [], rerenders: 0 };
  const spawn = () => {
    const w = { sent: [], terminated: false, postMessage(m) { this.sent.push(m); }, terminate() { this.terminated = true; } };
    workers.push(w);
    return w;
  };
  const run = createSteppedRun({
    start: () => ({ job: 'start' }), stepTo: (to) => ({ job: 'to', to }), limit: () => limit, spawn,
    onChange: () => {}, onPlaying: (on) => heard.playing.push(on), onError: (m) => heard.errors.push(m),
    rerender: () => { heard.rerenders++; }, ...options,
  });
  /** The last worker answers `data` (its iteration `index` as `{type, index, ms, it: {index}}` for a number). */
  const reply = (data) => workers.at(-1).onmessage({ data: typeof data === 'number' ? { type: REPLY.ITERATION, index: data, ms: 1, it: { index: data } } : data });
  return { run, workers, heard, reply };
}
const asked = (w) => w.sent.map((m) => (m.job === 'to' ? m.to : m.job));
const until = async (f) => { for (let i = 0; i < 200 && !f(); i++) await new Promise((r) => setTimeout(r, 5)); };

test('a run asks its worker for the iterations wanted and keeps each once; after a cancel a new worker replays and only what is new is kept', () => {
  const { run, workers, reply } = setup();
  run.restart('k', 3);
  assert.deepEqual(asked(workers[0]), ['start', 3]);
  assert.ok(run.computing());
  for (const i of [1, 2, 2, 3]) reply(i);
  assert.deepEqual(run.history.map((it) => it.index), [1, 2, 3]);
  assert.equal(run.shown(), 3);
  assert.ok(!run.computing());
  assert.equal(run.step(), true);
  assert.deepEqual(asked(workers[0]), ['start', 3, 4]);
  run.cancel();
  assert.ok(workers[0].terminated);
  assert.equal(run.shown(), 3);
  run.show(5);
  assert.deepEqual(asked(workers[1]), ['start', 5]);
  for (const i of [1, 2, 3, 4, 5]) reply(i);
  assert.deepEqual(run.history.map((it) => it.index), [1, 2, 3, 4, 5]);
  assert.equal(run.step(), false, 'no step past the last iteration');
  // What is known is shown without a worker.
  run.cancel();
  run.rewind();
  run.show(4);
  assert.equal(workers.length, 2);
  assert.equal(run.shown(), 4);
});

test('without a pace, Play asks one iteration at a time, and Pause still shows the one under way', () => {
  const { run, workers, heard, reply } = setup({ limit: 4 });
  run.restart('k', 0);
  assert.equal(workers.length, 0, 'nothing asked, no worker');
  run.play(true);
  assert.deepEqual(asked(workers[0]), ['start', 1]);
  reply(1);
  assert.deepEqual(asked(workers[0]), ['start', 1, 2]);
  run.play(false);
  reply(2);
  assert.equal(run.shown(), 2);
  assert.deepEqual(asked(workers[0]), ['start', 1, 2], 'nothing more asked once paused');
  run.play(true);
  reply(3);
  reply(4);
  assert.equal(run.shown(), 4);
  assert.equal(run.playing, false, 'the last iteration ends the play');
  assert.deepEqual(heard.playing, [true, false, true, false]);
});

test('with a pace, Play asks every iteration at once and shows them as frames pass', async () => {
  const { run, workers, heard, reply } = setup({ limit: 3, pace: () => 60 });
  run.restart('k', 0);
  run.play(true);
  assert.deepEqual(asked(workers[0]), ['start', 3]);
  for (const i of [1, 2, 3]) reply(i);
  await until(() => !run.playing);
  assert.equal(run.shown(), 3);
  assert.deepEqual(heard.playing, [true, false]);
});

test('with initial, the worker starts with the run and its STARTED reply is iteration 0', () => {
  const { run, workers, reply } = setup({ initial: true });
  run.restart('k', 0);
  assert.deepEqual(asked(workers[0]), ['start']);
  assert.ok(run.computing(), 'waiting for iteration 0');
  reply({ type: REPLY.STARTED, rollout: 'r0' });
  assert.equal(run.started.rollout, 'r0');
  assert.ok(!run.computing());
});

test('a worker\'s error stops the run, keeps what it computed, says why once, and only new settings start again', () => {
  const { run, workers, heard, reply } = setup();
  run.restart('k', 3);
  reply(1);
  reply({ type: REPLY.ERROR, message: 'bad' });
  assert.ok(run.failed && workers[0].terminated);
  assert.equal(run.error, 'bad');
  assert.deepEqual(heard.errors, ['bad']);
  assert.equal(run.shown(), 1);
  run.show(3);
  assert.equal(workers.length, 1, 'a failed run asks nothing');
  run.restart('k2', 2);
  assert.ok(!run.failed && run.error === '');
  assert.deepEqual(asked(workers[1]), ['start', 2]);
  // A reply of the replaced worker is not heard.
  workers[0].onmessage({ data: { type: REPLY.ITERATION, index: 1, ms: 1, it: { stale: true } } });
  assert.equal(run.history.length, 0);
});

test('follow restarts for new settings at most once per 150 ms, and the last settings always get their run', async () => {
  // A clock of the test's own: a loaded machine cannot stretch the 150 ms.
  let clock = 1000;
  const { run, heard } = setup({ now: () => clock });
  const restarts = [];
  const follow = (k) => run.follow(k, (before) => { restarts.push([before, k]); run.restart(k, 0); });
  assert.equal(follow('a'), true);
  assert.equal(follow('a'), false, 'the same settings: nothing to do');
  clock += 100;
  assert.equal(follow('b'), true);
  assert.equal(follow('c'), true);
  assert.deepEqual(restarts, [['', 'a']], 'held back');
  await until(() => heard.rerenders > 0);
  assert.equal(heard.rerenders, 1, 'one rerender for the changes held back');
  clock += 50;
  follow('c');
  assert.deepEqual(restarts, [['', 'a'], ['a', 'c']]);
});

test('the status line says busy, warns once per iteration, and says idle once after either', () => {
  const said = [];
  const say = runStatus((text, kind = 'info') => said.push(`${kind}: ${text}`));
  say.idle('idle 0');
  say.busy('busy 1');
  say.warn(1, 'warn 1');
  say.warn(1, 'warn 1');
  say.idle('idle 1');
  say.idle('idle 1');
  say.busy('busy 2');
  say.forget();
  say.idle('idle 2');
  assert.deepEqual(said, ['busy: busy 1', 'warn: warn 1', 'info: idle 1', 'busy: busy 2']);
  // The run's own error stays until it computes again.
  said.length = 0;
  say.failed('failed 2');
  say.warn(2, 'warn 2');
  say.idle('idle 2');
  say.busy('busy 3');
  say.warn(3, 'warn 3');
  assert.deepEqual(said, ['error: failed 2', 'busy: busy 3', 'warn: warn 3']);
});

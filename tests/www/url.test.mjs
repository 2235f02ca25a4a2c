// The page's URL codec (www/url.js) under Node, with the real catalog: every
// value a link can carry is checked against one table, a refused value never
// leaks into the state or the notice, the codec round-trips what it writes,
// and a version 1 link (no `v`, abbreviated keys) opens as its version 2 form.
import { test, before } from 'node:test';
import assert from 'node:assert/strict';
import { rng } from '../rng.mjs';
import { loadPage } from './page.mjs';

let S, U;
before(async () => ({ store: S, url: U } = await loadPage()));

/** Every key of the state, as a link names it (`alpha`, `grid.iterations`, …). */
const paths = (s) => Object.entries(s).flatMap(([k, v]) => (v !== null && typeof v === 'object' ? Object.keys(v).map((n) => `${k}.${n}`) : [k]));
/** A value key `k` accepts that is not its default, as link text. */
function sample(k) {
  const sc = U.SCHEMA[k], d = U.get(S.DEFAULTS, k);
  switch (sc.kind) {
    case 'real': return String(d === sc.max ? sc.min : Math.min(sc.max, d + (sc.max - d) / 2));
    case 'int': return String(d === sc.max ? sc.min : d + Math.max(1, Math.floor((Math.min(sc.max, d + 1000) - d) / 2)));
    case 'bool': return d ? '0' : '1';
    case 'choice': return sc.choices.find((c) => c !== d);
    case 'numbers': return '1,-2,3';
    case 'list': return d === '0,1' ? '0.5' : '0,1';
    case 'names': return sc.choices.slice(0, 2).join(',');
    case 'map': return 'SF/FG';
    case 'rewards': return '0:1,3:-2';
    case 'curves': return '[{"l":"a","s":{"alpha":1},"n":2,"r":1}]';
    default: throw new Error(k);
  }
}

test('every state key has a check, the defaults write an empty link, and each preset round-trips in version 2', () => {
  assert.deepEqual(paths(S.DEFAULTS).filter((k) => !Object.hasOwn(U.SCHEMA, k)), []);
  assert.equal(U.toUrl(S.DEFAULTS), '#');
  for (const [name, preset] of Object.entries(S.PRESETS)) {
    const want = S.withPatch(S.DEFAULTS, preset);
    const link = U.toUrl(want);
    assert.match(link, /^#(v=2&|$)/, name);
    const { state, rejected } = U.fromUrl(link);
    assert.deepEqual(rejected, [], name);
    assert.deepEqual(state, want, name);
  }
});

test('a version 2 link names each value by its path in the state', () => {
  const { state, rejected } = U.fromUrl('#v=2&alpha=0.5&regret.arms=20&regret.updateEvery=5&grid.env=frozenlake&grid.iterations=30&control.task=lqr1&compare.alpha=-1');
  assert.deepEqual(rejected, []);
  assert.equal(state.alpha, 0.5);
  assert.equal(state.regret.arms, 20);
  assert.equal(state.regret.updateEvery, 5);
  assert.equal(state.grid.env, 'frozenlake');
  assert.equal(state.grid.iterations, 30);
  assert.equal(state.compare.alpha, -1);
  // The control numbers a link leaves out are its task's.
  assert.deepEqual({ ...state.control, task: undefined }, { ...S.DEFAULTS.control, ...S.CC_TASKS.lqr1.settings, task: undefined });
  // Its link lists what differs from the defaults (20 arms are the default), in the table's order.
  assert.equal(U.toUrl(state), '#v=2&alpha=0.5&regret.updateEvery=5&grid.env=frozenlake&grid.iterations=30&compare.alpha=-1&control.task=lqr1');
});

test('every version 1 key opens as its version 2 key, alone and all together', () => {
  assert.deepEqual(Object.values(U.V1_KEYS).filter((k) => !Object.hasOwn(U.SCHEMA, k)), [], 'V1_KEYS maps onto the table');
  // The regret view's baselines came after version 1.
  const since2 = ['regret.learners', 'regret.epsilons', 'regret.tau', 'regret.ucbC', 'regret.measure', 'regret.protocol'];
  assert.deepEqual(paths(S.DEFAULTS).filter((k) => k.includes('.') && !Object.values(U.V1_KEYS).includes(k) && !since2.includes(k)), [],
    'every grouped key but the later ones had a version 1 name');
  const all1 = [], all2 = [];
  for (const [old, key] of Object.entries(U.V1_KEYS)) {
    const raw = sample(key);
    const one = U.fromUrl(`#${new URLSearchParams([[old, raw]])}`);
    const two = U.fromUrl(`#${new URLSearchParams([['v', '2'], [key, raw]])}`);
    assert.deepEqual(one.rejected, [], `${old}=${raw}`);
    assert.deepEqual(two.rejected, [], `${key}=${raw}`);
    assert.deepEqual(one.state, two.state, `${old} → ${key}`);
    assert.notDeepEqual(U.get(one.state, key), U.get(S.DEFAULTS, key), `${old}=${raw} changed nothing`);
    // Its link is written in version 2.
    assert.equal(U.toUrl(one.state), U.toUrl(two.state));
    all1.push([old, raw]);
    all2.push([key, raw]);
  }
  const one = U.fromUrl(`#${new URLSearchParams(all1)}`), two = U.fromUrl(`#${new URLSearchParams([['v', '2'], ...all2])}`);
  assert.deepEqual(one.rejected, []);
  assert.deepEqual(one.state, two.state);
  assert.deepEqual(U.fromUrl(U.toUrl(one.state)).state, one.state);
});

test('the links the page wrote before version 2 open as they did', () => {
  const { state, rejected } = U.fromUrl('#alpha=0.37&eta=0.8&arms=7&later=30&env=frozenlake&ralphas=0,1&gi=7&ctask=lqr1&ctemp=fixed&ci=3&slide=fig1');
  assert.deepEqual(rejected, []);
  assert.deepEqual([state.alpha, state.eta, state.bandit.arms, state.bandit.iterations, state.grid.env, state.regret.alphas, state.grid.iteration],
    [0.37, 0.8, 7, 30, 'frozenlake', '0,1', 7]);
  assert.deepEqual([state.control.task, state.control.temperature, state.control.iteration, state.slide], ['lqr1', 'fixed', 3, 'fig1']);
  assert.equal(state.control.iterations, S.CC_TASKS.lqr1.settings.iterations);
});

test('version 2 ignores version 1\'s abbreviations, and an unknown version is refused by name and read as version 2', () => {
  assert.deepEqual(U.fromUrl('#v=2&arms=7&iters=3').state, S.copyState(S.DEFAULTS));
  const { state, rejected } = U.fromUrl('#v=9&arms=7&bandit.seed=5');
  assert.deepEqual(rejected, ['v must be 1 or 2 (read as 2)']);
  assert.equal(state.bandit.arms, S.DEFAULTS.bandit.arms);
  assert.equal(state.bandit.seed, 5);
  assert.deepEqual(U.fromUrl('#v=1&arms=7').state.bandit.arms, 7);
});

test('values outside their range, fractional counts, unknown choices and empty boxes are refused by name', () => {
  for (const [k, raw] of [['bandit.arms', '2.5'], ['bandit.arms', '1000'], ['bandit.seed', '-1'], ['bandit.seed', '1e300'], ['grid.iterations', '1e9'],
    ['grid.iterations', '0'], ['grid.iteration', '1e9'], ['alpha', '1e308'], ['compare.alpha', 'NaN'], ['eta', 'Infinity'],
    ['control.task', '__proto__'], ['control.task', 'toString'], ['grid.env', 'constructor'], ['grid.temperature', 'bogus'],
    ['bandit.q', '1e308,-1e308'], ['bandit.q', '1'], ['regret.alphas', '200'], ['regret.alphas', '1,x'],
    ['regret.learners', 'bandit'], ['regret.learners', 'alpha'], ['regret.learners', 'thompson,__proto__'], ['regret.epsilons', '1.5'],
    ['regret.epsilons', ''], ['regret.tau', '0'], ['regret.ucbC', '-1'], ['regret.protocol', 'casino'], ['regret.measure', 'toString'], ['grid.map', 'FF/F<'], ['grid.map', 'FFF/FF'],
    ['grid.rewards', '1:2,x:3'], ['grid.kept', '{"l":1}'], ['grid.kept', '[{"l":"a","s":{},"n":1e9,"r":1}]'], ['projector', 'yes']]) {
    const r = U.check(k, raw);
    assert.ok(r.error, `${k}=${raw} was accepted as ${JSON.stringify(r.value)}`);
    assert.ok(r.error.startsWith(`${k} must be `), r.error);
  }
  for (const k of ['grid.iterations', 'alpha', 'bandit.arms', 'regret.horizon']) assert.ok(U.check(k, '').error, `an empty ${k} box`);
  assert.deepEqual(U.check('grid.iterations', ' 40 '), { value: 40 });
  assert.deepEqual(U.check('bandit.q', '1, -2 3'), { value: [1, -2, 3] });
  assert.ok(Object.is(U.check('bandit.q', '-0,1').value[0], 0) && Object.is(U.check('alpha', '-0').value, 0), '−0 reads as 0');
  assert.deepEqual(U.check('grid.map', 'SF/FG'), { value: ['SF', 'FG'] });
  // Baselines in the catalog's order, once each; no α learner is nothing to draw but not an error.
  assert.deepEqual(U.check('regret.learners', 'softmax, thompson,softmax'), { value: 'thompson,softmax' });
  assert.deepEqual(U.check('regret.alphas', ''), { value: '' });
  assert.deepEqual(U.check('regret.epsilons', '0 0.01,0.1'), { value: '0,0.01,0.1' });
  assert.match(U.check('grid.kept', `[${Array(17).fill('{"l":"a","s":{},"n":1,"r":1}').join(',')}]`).error, /at most 16 kept curves/);
  assert.ok(U.check('grid.kept', `[{"l":"a","s":{"x":[[[[[1]]]]]},"n":1,"r":1}]`).error, 'settings nested 5 deep');
  assert.ok(U.check('grid.iterations', '1'.repeat(20001)).error, 'a value longer than a link may carry');
});

test('a link\'s notice names each refused key as the link wrote it, and the rest of the link applies', () => {
  const { state, rejected } = U.fromUrl('#alpha=2&arms=1000&ctask=toString&seed=1e300&q=1e308,-1e308');
  assert.deepEqual(rejected.map((m) => m.split(' must be ')[0]), ['arms', 'ctask', 'seed', 'q']);
  assert.equal(state.alpha, 2);
  assert.deepEqual(state.bandit, S.DEFAULTS.bandit);
  const two = U.fromUrl('#v=2&alpha=2&bandit.arms=1000&control.kept=x');
  assert.deepEqual(two.rejected.map((m) => m.split(' must be ')[0]), ['bandit.arms', 'control.kept']);
  assert.equal(two.state.alpha, 2);
});

test('a link\'s regret protocol sets the arms, runs and noise it leaves out, and its link leaves them out', () => {
  const { state, rejected } = U.fromUrl('#v=2&regret.protocol=sutton-barto&regret.runs=50');
  assert.deepEqual(rejected, []);
  assert.deepEqual([state.regret.arms, state.regret.noise, state.regret.runs], [S.PROTOCOLS['sutton-barto'].arms, S.PROTOCOLS['sutton-barto'].noise, 50]);
  assert.equal(U.toUrl(state), '#v=2&regret.protocol=sutton-barto&regret.runs=50');
  assert.deepEqual(U.fromUrl(U.toUrl(state)).state, state);
});

test('kept curves are stored as normalised JSON, their labels as plain text', () => {
  const { state, rejected } = U.fromUrl(`#kc=${encodeURIComponent('[{"l":"a\u202Eb","s":{"alpha":1},"n":2,"r":1,"extra":3}]')}`);
  assert.deepEqual(rejected, []);
  assert.equal(state.grid.kept, '[{"l":"ab","s":{"alpha":1},"n":2,"r":1}]');
  assert.equal(U.fromUrl('#ckc=%5B%5D').state.control.kept, '');
});

test('prototype names as keys or values neither pollute nor reach the state', () => {
  for (const hash of ['#__proto__=x&constructor=y&toString=z&ctask=__proto__&env=hasOwnProperty',
    '#v=2&__proto__=x&constructor=y&grid.__proto__=1&__proto__.x=1&control.task=__proto__&grid.env=hasOwnProperty']) {
    const { state, rejected } = U.fromUrl(hash);
    assert.equal(({}).x, undefined);
    assert.ok(!Object.hasOwn(state, 'toString') && !Object.hasOwn(state, 'constructor') && !Object.hasOwn(state.grid, '__proto__'));
    assert.equal(Object.getPrototypeOf(state), Object.prototype);
    assert.equal(state.control.task, 'pendulum');
    assert.equal(state.grid.env, S.DEFAULTS.grid.env);
    assert.equal(rejected.length, 2, hash);
  }
  const kc = U.fromUrl(`#grid.kept=${encodeURIComponent('[{"__proto__":{"polluted":1},"l":"a","s":{"__proto__":{"polluted":1}},"n":1,"r":1}]')}`);
  assert.equal(({}).polluted, undefined);
  assert.deepEqual(kc.rejected, []);
});

test('seeded codec fuzz: 20 000 links of either version never throw, every accepted value reads back as itself, and no notice echoes a link', () => {
  const random = rng(7);
  const keys = [...Object.keys(U.SCHEMA), ...Object.keys(U.V1_KEYS), 'v'];
  const pick = (list) => list[Math.floor(random() * list.length)];
  const payloads = ['<img src=x onerror=alert(1)>', '__proto__', 'constructor', '\u202Eevil', '\u0000', '1e308', '-0', '0x1f', '', ' ',
    '[]', '{}', 'null', 'true', '[{"l":"<b>","s":{},"n":1,"r":1}]', 'SFFF/FHFH/FFFH/HFFG', '0:1,5:-1', 'x'.repeat(25000), '1', '2'];
  const value = () => {
    const u = random();
    if (u < 0.4) return pick(payloads);
    if (u < 0.8) return String((random() - 0.5) * 10 ** Math.floor(random() * 12));
    return Array.from({ length: Math.floor(random() * 6) }, () => Math.floor(random() * 1e6) - 5e5).join(pick([',', '/', ':', ' ']));
  };
  for (let i = 0; i < 20000; i++) {
    const pairs = Array.from({ length: 1 + Math.floor(random() * 5) }, () => [random() < 0.9 ? pick(keys) : pick(payloads), value()]);
    if (random() < 0.5) pairs.unshift(['v', '2']);
    const hash = '#' + new URLSearchParams(pairs).toString();
    const { state, rejected } = U.fromUrl(hash);
    // What the link left is exactly what its next link writes and reads back.
    const again = U.fromUrl(U.toUrl(state));
    assert.deepEqual(again.rejected, [], hash.slice(0, 200));
    assert.deepEqual(again.state, state, hash.slice(0, 200));
    for (const m of rejected) {
      assert.match(m, /^[\w.]+ must be /, m);
      assert.ok(!/[<\u0000-\u001f\u202e]|evil|onerror/.test(m), m);
    }
  }
});

test('plainText drops control characters, bidirectional overrides and direction marks', () => {
  assert.equal(U.plainText('a\u202Eb\u0007c\u200Fd\u2066e\n'), 'abcde');
});

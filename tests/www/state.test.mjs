// The page's URL codec (www/state.js) under Node, with the real catalog from
// the wasm package: every value a link can carry is checked against one
// table, a refused value never leaks into the state or the notice, and the
// codec round-trips what it writes. Needs pkg/ (wasm-pack build --target web).
import { test, before } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { rng } from '../rng.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
let S;

before(async () => {
  const wasm = await import(path.join(ROOT, 'pkg/eppo.js'));
  wasm.initSync({ module: fs.readFileSync(path.join(ROOT, 'pkg/eppo_bg.wasm')) });
  S = await import(path.join(ROOT, 'www/state.js'));
  S.loadCatalog(wasm.catalog(), { slides: ['fig1', 'fig4-chain', 'grid', 'compare', 'control'] });
});

test('every state key has a check, the defaults write an empty link, and each preset round-trips', () => {
  for (const k of Object.keys(S.DEFAULTS)) assert.ok(Object.hasOwn(S.SCHEMA, k), k);
  assert.equal(S.toUrl(S.DEFAULTS), '#');
  for (const [name, preset] of Object.entries(S.PRESETS)) {
    const want = { ...S.DEFAULTS, ...preset };
    const { state, rejected } = S.fromUrl(S.toUrl(want));
    assert.deepEqual(rejected, [], name);
    for (const k of Object.keys(preset)) assert.deepEqual(state[k], want[k], `${name}.${k}`);
  }
});

test('values outside their range, fractional counts, unknown choices and empty boxes are refused by name', () => {
  for (const [k, raw] of [['arms', '2.5'], ['arms', '1000'], ['seed', '-1'], ['seed', '1e300'], ['iters', '1e9'], ['iters', '0'],
    ['gi', '1e9'], ['alpha', '1e308'], ['alpha2', 'NaN'], ['eta', 'Infinity'], ['ctask', '__proto__'], ['ctask', 'toString'],
    ['env', 'constructor'], ['temp', 'bogus'], ['q', '1e308,-1e308'], ['q', '1'], ['ralphas', ''], ['map', 'FF/F<'],
    ['map', 'FFF/FF'], ['rw', '1:2,x:3'], ['kc', '{"l":1}'], ['kc', '[{"l":"a","s":{},"n":1e9,"r":1}]'], ['projector', 'yes']]) {
    const r = S.check(k, raw);
    assert.ok(r.error, `${k}=${raw} was accepted as ${JSON.stringify(r.value)}`);
    assert.ok(r.error.startsWith(`${k} must be `), r.error);
  }
  for (const k of ['iters', 'alpha', 'arms', 'horizon']) assert.ok(S.check(k, '').error, `an empty ${k} box`);
  assert.deepEqual(S.check('iters', ' 40 '), { value: 40 });
  assert.deepEqual(S.check('q', '1, -2 3'), { value: [1, -2, 3] });
  assert.ok(Object.is(S.check('q', '-0,1').value[0], 0) && Object.is(S.check('alpha', '-0').value, 0), '−0 reads as 0');
  assert.deepEqual(S.check('map', 'SF/FG'), { value: ['SF', 'FG'] });
});

test('prototype names as keys or values neither pollute nor reach the state', () => {
  const { state, rejected } = S.fromUrl('#__proto__=x&constructor=y&toString=z&ctask=__proto__&env=hasOwnProperty');
  assert.equal(({}).x, undefined);
  assert.ok(!Object.hasOwn(state, 'toString') && !Object.hasOwn(state, 'constructor'));
  assert.equal(Object.getPrototypeOf(state), Object.prototype);
  assert.equal(state.ctask, 'pendulum');
  assert.equal(state.env, S.DEFAULTS.env);
  assert.equal(rejected.length, 2);
  const kc = S.fromUrl(`#kc=${encodeURIComponent('[{"__proto__":{"polluted":1},"l":"a","s":{"__proto__":{"polluted":1}},"n":1,"r":1}]')}`);
  assert.equal(({}).polluted, undefined);
  assert.deepEqual(kc.rejected, []);
});

test('seeded codec fuzz: 20 000 links never throw, every accepted value passes its own check, and no notice echoes a link', () => {
  const random = rng(7);
  const keys = Object.keys(S.SCHEMA);
  const pick = (list) => list[Math.floor(random() * list.length)];
  const payloads = ['<img src=x onerror=alert(1)>', '__proto__', 'constructor', '\u202Eevil', '\u0000', '1e308', '-0', '0x1f', '', ' ',
    '[]', '{}', 'null', 'true', '[{"l":"<b>","s":{},"n":1,"r":1}]', 'SFFF/FHFH/FFFH/HFFG', '0:1,5:-1', 'x'.repeat(25000)];
  const value = () => {
    const u = random();
    if (u < 0.4) return pick(payloads);
    if (u < 0.8) return String((random() - 0.5) * 10 ** Math.floor(random() * 12));
    return Array.from({ length: Math.floor(random() * 6) }, () => Math.floor(random() * 1e6) - 5e5).join(pick([',', '/', ':', ' ']));
  };
  for (let i = 0; i < 20000; i++) {
    const pairs = Array.from({ length: 1 + Math.floor(random() * 5) }, () => [random() < 0.9 ? pick(keys) : pick(payloads), value()]);
    const hash = '#' + new URLSearchParams(pairs).toString();
    const { state, rejected } = S.fromUrl(hash);
    // What the link left is exactly what its next link writes and reads back.
    const again = S.fromUrl(S.toUrl(state));
    assert.deepEqual(again.rejected, [], hash.slice(0, 200));
    assert.deepEqual(again.state, state, hash.slice(0, 200));
    for (const m of rejected) {
      assert.match(m, /^[a-z0-9]+ must be /, m);
      assert.ok(!/[<\u0000-\u001f\u202e]|evil|onerror/.test(m), m);
    }
  }
});

test('plainText drops control characters, bidirectional overrides and direction marks', () => {
  assert.equal(S.plainText('a\u202Eb\u0007c\u200Fd\u2066e\n'), 'abcde');
});

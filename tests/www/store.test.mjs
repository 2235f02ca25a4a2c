// The page's store (www/store.js): its defaults, presets and constants come
// from the catalog, and every change tells its subscribers.
import { test, before } from 'node:test';
import assert from 'node:assert/strict';
import { loadPage } from './page.mjs';

let S, cat;
before(async () => ({ store: S, cat } = await loadPage()));

test('the defaults are the catalog\'s, grouped by view', () => {
  const d = cat.defaults, env = d.policy_iteration.env.name, pendulum = d.function_approximation.pendulum;
  assert.deepEqual(Object.keys(S.DEFAULTS).filter((k) => typeof S.DEFAULTS[k] === 'object' && S.DEFAULTS[k] !== null), S.GROUPS);
  assert.equal(S.DEFAULTS.alpha, d.bandit_run.step.alpha);
  assert.equal(S.DEFAULTS.bandit.arms, d.arms.arms);
  assert.equal(S.DEFAULTS.regret.updateEvery, d.regret.update_every);
  assert.equal(S.DEFAULTS.regret.alphas, cat.presets.fig2.alphas.join(','));
  assert.equal(S.DEFAULTS.grid.env, env);
  assert.equal(S.DEFAULTS.grid.iterations, cat.presets.appendix_b[env].iterations);
  assert.equal(S.DEFAULTS.control.samples, pendulum.samples);
  assert.equal(S.DEFAULTS.control.epsilon, pendulum.temperature.trust_region.epsilon);
  assert.equal(S.CC_TASKS.lqr1.settings.iterations, d.function_approximation.lqr1.iterations);
});

test('the figures\' α lists and the pendulum\'s constants are the catalog\'s', () => {
  assert.deepEqual(S.FIGURES.fig1Alphas, [-50, -10, -1, 0, 0.5, 1, 2, 10, 50]);
  assert.deepEqual(S.FIGURES.fig4Alphas, [-1, 0, 0.5, 1, 2, 10]);
  assert.deepEqual(S.FIGURES.fig1Alphas, cat.presets.fig1_alphas);
  assert.deepEqual(S.PENDULUM, { dt: 0.05, maxTorque: 2 });
});

test('update merges a group and tells every subscriber; record tells them it only records', () => {
  const store = S.createStore(S.copyState(S.DEFAULTS));
  const heard = [];
  const stop = store.subscribe((patch, how) => heard.push([patch, how]));
  store.update({ alpha: 2, grid: { iterations: 7 } });
  assert.equal(store.state.alpha, 2);
  assert.equal(store.state.grid.iterations, 7);
  assert.equal(store.state.grid.env, S.DEFAULTS.grid.env, 'the rest of the group stays');
  store.record({ grid: { iteration: 3 } });
  assert.deepEqual(heard, [[{ alpha: 2, grid: { iterations: 7 } }, { record: false }], [{ grid: { iteration: 3 } }, { record: true }]]);
  stop();
  store.update({ alpha: 3 });
  assert.equal(heard.length, 2, 'an unsubscribed listener hears nothing');
});

test('a copy of the state and a patched copy share no group with it', () => {
  const s = S.copyState(S.DEFAULTS);
  s.grid.iterations = 1;
  assert.notEqual(S.DEFAULTS.grid.iterations, 1);
  const other = Object.keys(S.ENV_PRESETS).find((e) => e !== S.DEFAULTS.grid.env);
  const p = S.withPatch(S.DEFAULTS, S.PRESETS[`fig4-${other}`]);
  assert.equal(p.grid.env, other);
  assert.equal(S.DEFAULTS.grid.env, cat.defaults.policy_iteration.env.name);
  assert.equal(p.regret.arms, S.DEFAULTS.regret.arms);
});

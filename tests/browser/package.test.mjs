// The npm package (scripts/package.mjs): its tarball, installed offline into a
// fresh folder as a user would, then used from that folder alone: the solvers
// under Node, and the solvers, the worker pool and the element in headless
// Chromium on a page served from the folder (never from the repository).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { execFileSync } from 'node:child_process';
import { ROOT, serve, launch, collectProblems } from './static-server.mjs';

const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.json': 'application/json' };
let tmp, tarball, server, base, browser;

before(async () => {
  execFileSync('node', [path.join(ROOT, 'scripts', 'package.mjs')]);
  const { version } = JSON.parse(fs.readFileSync(path.join(ROOT, 'packages', 'eppo', 'package.json'), 'utf8'));
  tarball = path.join(ROOT, 'packages', `eppo-${version}.tgz`);
  tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'eppo-package-'));
  execFileSync('npm', ['install', '--no-audit', '--no-fund', '--offline', tarball], { cwd: tmp, stdio: 'pipe' });
  // Every request is answered from the folder: a file the package lacks is a 404 there.
  ({ server, base } = await serve((pathname, res) => {
    const file = path.join(tmp, decodeURIComponent(pathname));
    if (!file.startsWith(tmp + path.sep) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) res.writeHead(404).end();
    else res.writeHead(200, { 'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream' }).end(fs.readFileSync(file));
    return true;
  }));
  browser = await launch();
});

after(async () => {
  await browser?.close();
  server?.close();
  if (tmp) fs.rmSync(tmp, { recursive: true, force: true });
});

test('the tarball holds the wasm package with its types, the pool, the element, the README and both licenses', () => {
  const files = execFileSync('tar', ['-tzf', tarball], { encoding: 'utf8' }).trim().split('\n').map((f) => f.replace(/^package\//, ''));
  assert.deepEqual(files.sort(), ['LICENSE-APACHE', 'LICENSE-MIT', 'README.md', 'package.json',
    'pkg/eppo.d.ts', 'pkg/eppo.js', 'pkg/eppo_bg.wasm',
    'www/eppo-view.js', 'www/pool-ops.js', 'www/pool-worker.js', 'www/pool.js', 'www/protocol.js']);
  const installed = path.join(tmp, 'node_modules', 'eppo');
  for (const f of ['LICENSE-MIT', 'LICENSE-APACHE']) assert.ok(fs.readFileSync(path.join(installed, f)).equals(fs.readFileSync(path.join(ROOT, f))), f);
  const json = JSON.parse(fs.readFileSync(path.join(installed, 'package.json'), 'utf8'));
  const cargo = fs.readFileSync(path.join(ROOT, 'Cargo.toml'), 'utf8');
  assert.equal(json.version, cargo.match(/\[workspace\.package\]\nversion = "([^"]+)"/)[1]);
  assert.equal(json.license, 'MIT OR Apache-2.0');
  assert.equal(json.repository, undefined);
  assert.equal(json.homepage, undefined);
  assert.ok(fs.existsSync(path.join(installed, json.types)));
});

test('the installed package runs a bandit under Node, as its README shows', () => {
  fs.writeFileSync(path.join(tmp, 'node.mjs'), `import fs from 'node:fs';
import { initSync, banditRun } from 'eppo';
initSync({ module: fs.readFileSync(new URL('eppo_bg.wasm', import.meta.resolve('eppo'))) });
console.log(JSON.stringify(banditRun({ step: { alpha: 0.5, eta: 1, q: [1, 0, -1] }, iterations: 3 }).policies));\n`);
  const policies = JSON.parse(execFileSync('node', ['node.mjs'], { cwd: tmp, encoding: 'utf8' }));
  assert.equal(policies.length, 4);
  for (const p of policies) assert.ok(Math.abs(p.reduce((s, x) => s + x, 0) - 1) < 1e-12, `${p} sums to 1`);
  assert.ok(policies[3][0] > policies[0][0], 'the best arm gains');
});

test('a page importing the installed package through its exports runs a bandit and pooled regret curves and defines <eppo-view>, with no console errors', async () => {
  // The import map names what Node resolves through the package's exports map.
  const require = createRequire(path.join(tmp, 'page.js'));
  const imports = Object.fromEntries(['eppo', 'eppo/pool', 'eppo/element'].map((s) => [s, `./${path.relative(tmp, require.resolve(s)).split(path.sep).join('/')}`]));
  fs.writeFileSync(path.join(tmp, 'index.html'), `<!doctype html><html lang="en"><head><meta charset="utf-8"><title>eppo from npm</title>
<link rel="icon" href="data:,"><script type="importmap">${JSON.stringify({ imports })}</script>
<script type="module">
import init, { banditRun, regret } from 'eppo';
import { createPool } from 'eppo/pool';
import 'eppo/element';
window.result = (async () => {
  await init();
  const policies = banditRun({ step: { alpha: 0.5, eta: 1, q: [1, 0, -1] }, iterations: 3 }).policies;
  const request = { alpha: 0.5, arms: 10, horizon: 100, runs: 12, update_every: 20, eta0: 1, decay: 0.8, seed: 5 };
  const pool = createPool({ size: 2 });
  const [curve] = await pool.regret([request]);
  const workers = pool.workers;
  pool.cancel();
  return { policies, pooled: [...curve.mean], single: [...regret(request, () => true).mean], workers,
    element: customElements.get('eppo-view') !== undefined };
})();
</script></head><body></body></html>`);
  const p = await browser.newPage();
  const problems = collectProblems(p);
  await p.goto(`${base}/index.html`);
  const out = await p.evaluate(() => window.result);
  assert.equal(out.policies.length, 4);
  for (const pi of out.policies) assert.ok(Math.abs(pi.reduce((s, x) => s + x, 0) - 1) < 1e-12, `${pi} sums to 1`);
  assert.equal(out.workers, 2);
  assert.equal(out.pooled.length, 100);
  assert.deepEqual(out.pooled, out.single, 'the pool gives the curve of one regret call');
  assert.ok(out.pooled.every(Number.isFinite));
  assert.equal(out.element, true);
  assert.deepEqual(problems, []);
  await p.close();
});

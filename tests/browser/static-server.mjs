// The browser tests' static server: the repository served on loopback, as
// any static host would serve it (`/` is index.html), and the headless
// Chromium they drive. Not a test file itself.
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { execFileSync } from 'node:child_process';
import { before, after } from 'node:test';
import { chromium } from 'playwright-core';

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
/** Where the browser tests' screenshots go. */
export const SHOTS = path.join(ROOT, 'test-output', 'screenshots');
const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.wasm': 'application/wasm', '.json': 'application/json' };

/** Starts the server; `special(pathname, res)` may answer a request first
 * (returning true). Resolves to `{ server, base }`. */
export function serve(special = () => false) {
  return new Promise((ok) => {
    const server = http.createServer((req, res) => {
      const url = new URL(req.url, 'http://x');
      if (special(url.pathname, res)) return;
      const file = path.join(ROOT, decodeURIComponent(url.pathname === '/' ? '/index.html' : url.pathname));
      if (!file.startsWith(ROOT) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) {
        res.writeHead(404).end();
        return;
      }
      res.writeHead(200, { 'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream' });
      fs.createReadStream(file).pipe(res);
    });
    server.listen(0, '127.0.0.1', () => ok({ server, base: `http://127.0.0.1:${server.address().port}` }));
  });
}

/** Headless Chromium (`$CHROMIUM`, else /usr/bin/chromium), quiet: no
 * background networking, updates or sync. */
export function launch() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-quic'],
  });
}

/** dist/eppo.html (and the rest of dist/), rebuilt by scripts/dist.mjs when
 * the page, www/, the lecture deck, the wasm package or the script itself is
 * newer than it. Resolves to its path. */
export function distHtml() {
  const html = path.join(ROOT, 'dist', 'eppo.html');
  const built = fs.existsSync(html) ? fs.statSync(html).mtimeMs : 0;
  const dir = (d) => fs.readdirSync(path.join(ROOT, d)).map((f) => `${d}/${f}`);
  const inputs = ['pkg/eppo_bg.wasm', 'pkg/eppo.js', 'index.html', 'scripts/dist.mjs', ...dir('www'), ...dir('examples/lecture')];
  if (inputs.some((f) => fs.statSync(path.join(ROOT, f)).mtimeMs > built)) execFileSync('node', [path.join(ROOT, 'scripts', 'dist.mjs')]);
  return html;
}

/** Pushes the page's console errors and warnings and its uncaught exceptions onto `into` (returned). */
export function collectProblems(p, into = []) {
  p.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') into.push(`${m.type()}: ${m.text()}`); });
  p.on('pageerror', (e) => into.push(`pageerror: ${e.message}`));
  return into;
}

/**
 * A browser test file's frame: before its tests a static server (`special`
 * as for `serve`) and Chromium, after them both closed and `figures` (lines
 * the tests measured) printed under `title`. Returns `{server, base,
 * browser}`, filled once they have started.
 */
export function useBrowser({ special, title = '', figures = [] } = {}) {
  const web = {};
  before(async () => {
    fs.mkdirSync(SHOTS, { recursive: true });
    Object.assign(web, await serve(special));
    web.browser = await launch();
  });
  after(async () => {
    await web.browser?.close();
    web.server?.close();
    if (title) console.log(`\n${title}:\n${figures.map((f) => `  ${f}`).join('\n')}`);
  });
  return web;
}

// Writes the offline builds: dist/eppo/ (the page, www/ and the wasm package,
// for any static host), dist/lecture/ (the reveal.js deck of examples/lecture/
// framing it) and dist/eppo.html, one file that works from file://:
// the stylesheet, the page's modules bundled by esbuild into one inline module
// script, the worker (www/worker.js and what it imports) bundled into one
// classic script that the page starts from a blob: URL, and the wasm (base64),
// compiled once by the page and sent to each worker by postMessage (see www/wasm.js).
import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const esbuild = await import('esbuild').catch(() => {
  throw new Error('esbuild is missing: run npm ci (scripts/setup.sh does)');
});

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const OUT = path.join(ROOT, 'dist');
const read = (f) => fs.readFileSync(path.join(ROOT, f), 'utf8');

for (const f of ['pkg/eppo.js', 'pkg/eppo_bg.wasm']) {
  if (!fs.existsSync(path.join(ROOT, f))) throw new Error(`${f} is missing: run scripts/pkg.sh`);
}
fs.rmSync(OUT, { recursive: true, force: true });

// 1. The folder.
const folder = path.join(OUT, 'eppo');
fs.mkdirSync(path.join(folder, 'www'), { recursive: true });
fs.mkdirSync(path.join(folder, 'pkg'), { recursive: true });
fs.copyFileSync(path.join(ROOT, 'index.html'), path.join(folder, 'index.html'));
for (const f of fs.readdirSync(path.join(ROOT, 'www'))) fs.copyFileSync(path.join(ROOT, 'www', f), path.join(folder, 'www', f));
for (const f of ['eppo.js', 'eppo_bg.wasm']) fs.copyFileSync(path.join(ROOT, 'pkg', f), path.join(folder, 'pkg', f));

// 2. The lecture deck (examples/lecture/), framing dist/eppo/, with reveal.js beside it.
const lecture = path.join(OUT, 'lecture');
const reveal = path.join(ROOT, 'node_modules/reveal.js/dist');
if (!fs.existsSync(reveal)) throw new Error('reveal.js is missing: run npm ci (scripts/setup.sh does)');
for (const f of ['reveal.css', 'reveal.esm.js', 'theme/white.css', 'theme/fonts/source-sans-pro']) {
  fs.cpSync(path.join(reveal, f), path.join(lecture, 'reveal', f), { recursive: true });
}
for (const f of fs.readdirSync(path.join(ROOT, 'examples/lecture'))) {
  const text = read(`examples/lecture/${f}`).replaceAll('../../node_modules/reveal.js/dist/', './reveal/').replaceAll('"../../index.html"', '"../eppo/index.html"');
  fs.writeFileSync(path.join(lecture, f), text);
}

// 3. The single file.
/** `entry` and everything it imports as one minified script: {text, inputs}. */
async function bundle(entry, options) {
  const r = await esbuild.build({
    absWorkingDir: ROOT, entryPoints: [entry], bundle: true, minify: true, write: false,
    metafile: true, legalComments: 'none', logLevel: 'warning', ...options,
  });
  return { text: r.outputFiles[0].text, inputs: Object.keys(r.metafile.inputs) };
}
const page = await bundle('www/main.js', { format: 'esm' });
if (page.inputs.includes('www/worker.js')) throw new Error('the page must not import the worker');
// Chromium refuses module workers from blob: URLs on file:// pages, so the
// worker is a classic script (its one import.meta.url, the glue's default wasm path, is never used).
const worker = await bundle('www/worker.js', { format: 'iife', define: { 'import.meta.url': 'self.location.href' } });
const wasm = fs.readFileSync(path.join(ROOT, 'pkg/eppo_bg.wasm')).toString('base64');
const css = (await esbuild.transform(read('www/style.css'), { loader: 'css', minify: true })).code;

const js = (v) => JSON.stringify(v).replace(/<\//g, '<\\/');
const script = `globalThis.EPPO_INLINE={wasm:${js(wasm)},worker:${js(worker.text)}};\n${page.text}`;
// Either would end or derail the inline script (esbuild escapes </script, not <!--).
if (/<\/script|<!--/i.test(script)) throw new Error('the inline script holds </script or <!--');
let html = read('index.html');
html = html.replace(/<link rel="stylesheet" href="\.\/www\/style\.css">/, () => `<style>${css}</style>`);
html = html.replace(/ *<script id="file-check"[^>]*><\/script>\n/, '');
html = html.replace(/<script type="module" src="\.\/www\/main\.js"><\/script>/, () => `<script type="module">${script}</script>`);
if (html.includes('src="./www/') || html.includes('href="./www/')) throw new Error('index.html still refers to www/');
// The page's CSP, for one file: its inline script and stylesheet by hash, the
// worker from the blob: URL the page makes, no fetches.
const sha = (text) => `'sha256-${crypto.createHash('sha256').update(text, 'utf8').digest('base64')}'`;
const csp = [
  "default-src 'none'", `script-src ${sha(script)} 'wasm-unsafe-eval'`, 'worker-src blob:', "img-src data: blob:",
  `style-src ${sha(css)}`, "base-uri 'none'", "form-action 'none'", "object-src 'none'",
  "require-trusted-types-for 'script'", 'trusted-types eppo',
].join('; ');
const meta = /<meta http-equiv="Content-Security-Policy" content="[^"]*">/;
if (!meta.test(html)) throw new Error('index.html: its Content-Security-Policy meta tag is missing');
html = html.replace(meta, () => `<meta http-equiv="Content-Security-Policy" content="${csp}">`);
fs.writeFileSync(path.join(OUT, 'eppo.html'), html);
const kB = (s) => `${Math.round(Buffer.byteLength(s) / 1e3)} kB`;
console.log(`dist/eppo/ (static host), dist/lecture/ (its deck) and dist/eppo.html (${kB(html)}: page ${kB(page.text)} from ${page.inputs.length} modules, worker ${kB(worker.text)}, wasm ${kB(wasm)} in base64)`);

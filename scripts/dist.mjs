// Writes the offline builds: dist/eppo/ (the page, www/ and the wasm package,
// for any static host) and dist/eppo.html, one file with the stylesheet, every
// module, the worker and the wasm (base64) inlined, which works from file://.
// Modules become blob: URLs at load time (imports rewritten to them); the
// worker is the wasm-bindgen glue followed by www/worker.js (with the
// modules it imports pasted in) as one classic script, started from a blob:
// URL, and gets the compiled module by postMessage (see www/wasm.js).
import crypto from 'node:crypto';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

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

// 2. The single file.
const modules = {};
const IMPORT = /(\bfrom\s*|\bimport\s*)(['"])(\.{1,2}\/[^'"]+)\2/g;
function collect(file) {
  if (file in modules) return;
  modules[file] = '';
  const src = read(file).replace(IMPORT, (m, kw, q, spec) => {
    const dep = path.posix.normalize(path.posix.join(path.posix.dirname(file), spec));
    collect(dep);
    return `${kw}"@@${dep}@@"`;
  });
  modules[file] = src;
}
collect('www/main.js');
if ('www/worker.js' in modules) throw new Error('the page must not import the worker');

// Chromium refuses module workers from blob: URLs on file:// pages, so the
// worker is a classic script: the glue without its export syntax.
const glue = read('pkg/eppo.js')
  .replace(/^export \{[^}]*\};?$/m, '')
  .replace(/^export (class|function|const|let|async function) /gm, '$1 ')
  .replace(/import\.meta\.url/g, 'self.location.href');
if (/^\s*(export|import)\b/m.test(glue)) throw new Error('pkg/eppo.js: module syntax left in the classic worker');
// The worker's own modules (www/pool-ops.js, www/protocol.js) are pasted in
// place of their import lines, once each, before the module that imports them
// first, without their export keywords.
const pasted = new Set();
function pasteImports(file, src) {
  return src.replace(/^import \{[^}]*\} from '\.\/([\w-]+\.js)';$/gm, (_, f) => {
    if (pasted.has(f)) return '';
    pasted.add(f);
    const dep = pasteImports(`www/${f}`, read(`www/${f}`)).replace(/^export (class|function|const|let|async function) /gm, '$1 ');
    if (/^\s*(export|import)\b/m.test(dep)) throw new Error(`www/${f}: module syntax left for the classic worker`);
    return `// ---- www/${f}\n${dep}// ---- ${file}\n`;
  });
}
let workerBody = read('www/worker.js').replace(/^import init, \{([^}]*)\} from '\.\.\/pkg\/eppo\.js';$/m, 'const init = __wbg_init;');
if (workerBody === read('www/worker.js')) throw new Error('www/worker.js: its import line changed; update scripts/dist.mjs');
// Further imports of the glue (a view's own block in the worker) name what the glue already defines.
workerBody = workerBody.replace(/^import \{[^}]*\} from '\.\.\/pkg\/eppo\.js';$/gm, '');
workerBody = pasteImports('www/worker.js', workerBody);
if (/^\s*(export|import)\b/m.test(workerBody)) throw new Error('www/worker.js: an import that scripts/dist.mjs cannot inline');
const worker = `${glue}\n${workerBody}`;
const wasm = fs.readFileSync(path.join(ROOT, 'pkg/eppo_bg.wasm')).toString('base64');

const js = (v) => JSON.stringify(v).replace(/<\//g, '<\\/');
const loader = `
globalThis.EPPO_INLINE = { wasm: ${js(wasm)}, worker: ${js(worker)} };
(() => {
  const SRC = ${js(modules)};
  const urls = {};
  const url = (name) => urls[name] ?? (urls[name] = URL.createObjectURL(new Blob(
    [SRC[name].replace(/"@@([^@]+)@@"/g, (_, dep) => JSON.stringify(url(dep)))], { type: 'text/javascript' })));
  import(url('www/main.js')).catch((e) => {
    const s = document.getElementById('status');
    s.textContent = 'The explorer failed to start: ' + (e && e.message ? e.message : e);
    s.className = 'error';
  });
})();
`;
let html = read('index.html');
const css = read('www/style.css');
html = html.replace(/<link rel="stylesheet" href="\.\/www\/style\.css">/, () => `<style>\n${css}</style>`);
html = html.replace(/ *<script id="file-check"[^>]*><\/script>\n/, '');
html = html.replace(/<script type="module" src="\.\/www\/main\.js"><\/script>/, () => `<script>${loader}</script>`);
if (html.includes('src="./www/') || html.includes('href="./www/')) throw new Error('index.html still refers to www/');
// The page's CSP, for one file: its inline loader and stylesheet by hash, the
// modules and the worker from the blob: URLs the loader makes, no fetches.
const sha = (text) => `'sha256-${crypto.createHash('sha256').update(text, 'utf8').digest('base64')}'`;
const csp = [
  "default-src 'none'", `script-src ${sha(loader)} blob: 'wasm-unsafe-eval'`, 'worker-src blob:', "img-src data: blob:",
  `style-src ${sha(`\n${css}`)}`, "base-uri 'none'", "form-action 'none'", "object-src 'none'",
  "require-trusted-types-for 'script'", 'trusted-types eppo',
].join('; ');
const meta = /<meta http-equiv="Content-Security-Policy" content="[^"]*">/;
if (!meta.test(html)) throw new Error('index.html: its Content-Security-Policy meta tag is missing');
html = html.replace(meta, () => `<meta http-equiv="Content-Security-Policy" content="${csp}">`);
fs.writeFileSync(path.join(OUT, 'eppo.html'), html);
console.log(`dist/eppo/ (static host) and dist/eppo.html (${(html.length / 1e6).toFixed(2)} MB, ${Object.keys(modules).length} modules, worker and wasm inlined)`);

// Builds packages/eppo/, the npm package "eppo", and packs it into
// packages/eppo-VERSION.tgz: the wasm package (pkg/, from scripts/pkg.sh; not
// rebuilt here), the worker pool and the <eppo-view> element from www/, the
// README (scripts/package-readme.md) and both licenses. The files are copied
// as they are, in the page's layout (pkg/ beside www/), so their relative
// imports hold: www/pool-worker.js imports ../pkg/eppo.js.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { execFileSync } from 'node:child_process';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const OUT = path.join(ROOT, 'packages', 'eppo');

// What wasm-pack lists as its package's files (eppo.js, eppo_bg.wasm, eppo.d.ts).
const manifest = path.join(ROOT, 'pkg', 'package.json');
if (!fs.existsSync(manifest)) throw new Error('pkg/ is missing: run scripts/pkg.sh');
const PKG = JSON.parse(fs.readFileSync(manifest, 'utf8')).files.map((f) => `pkg/${f}`);
// The pool, its worker and what they import; the element (it imports nothing).
const WWW = ['pool.js', 'pool-worker.js', 'pool-ops.js', 'protocol.js', 'eppo-view.js'].map((f) => `www/${f}`);
const FILES = [...PKG, ...WWW, 'LICENSE-MIT', 'LICENSE-APACHE'];

// The version, description, keywords and license of the library crate (its
// version is the workspace's).
const cargo = JSON.parse(execFileSync('cargo', ['metadata', '--no-deps', '--format-version', '1', '--offline'], { cwd: ROOT }));
const crate = cargo.packages.find((p) => p.name === 'eppo');

fs.rmSync(OUT, { recursive: true, force: true });
for (const f of FILES) {
  fs.mkdirSync(path.dirname(path.join(OUT, f)), { recursive: true });
  fs.copyFileSync(path.join(ROOT, f), path.join(OUT, f));
}
fs.copyFileSync(path.join(ROOT, 'scripts', 'package-readme.md'), path.join(OUT, 'README.md'));
const json = {
  name: 'eppo',
  version: crate.version,
  description: crate.description,
  keywords: crate.keywords,
  license: crate.license,
  type: 'module',
  exports: {
    '.': { types: './pkg/eppo.d.ts', default: './pkg/eppo.js' },
    './pool': './www/pool.js',
    './element': './www/eppo-view.js',
  },
  types: './pkg/eppo.d.ts',
  files: [...FILES, 'README.md'],
};
fs.writeFileSync(path.join(OUT, 'package.json'), `${JSON.stringify(json, null, 2)}\n`);

const [packed] = JSON.parse(execFileSync('npm', ['pack', '--json', '--pack-destination', '..'], { cwd: OUT, encoding: 'utf8' }));
console.log(`packages/${packed.filename}: ${packed.entryCount} files, ${(packed.size / 1024).toFixed(0)} kB`);

// The page's store and codec under Node, loaded from the real catalog of the
// wasm package (needs pkg/: scripts/pkg.sh).
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
/** The presenter's slide ids the codec is loaded with. */
export const SLIDES = ['fig1', 'fig4-chain', 'grid', 'compare', 'control'];

/** `{store, url, cat}`: www/store.js and www/url.js with the catalog loaded. */
export async function loadPage() {
  const wasm = await import(path.join(ROOT, 'pkg/eppo.js'));
  wasm.initSync({ module: fs.readFileSync(path.join(ROOT, 'pkg/eppo_bg.wasm')) });
  const store = await import(path.join(ROOT, 'www/store.js'));
  const url = await import(path.join(ROOT, 'www/url.js'));
  const cat = wasm.catalog();
  store.loadCatalog(cat);
  url.loadSchema(cat, { slides: SLIDES });
  return { store, url, cat };
}

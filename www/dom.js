// The page's only HTML parsing and worker URLs, under Trusted Types
// (index.html's CSP requires them for every HTML and script-URL sink).
// `html` is a template tag: its static parts are this codebase's own markup,
// and every interpolated value is escaped as text unless it is itself `html`,
// so no string from a link, a box, wasm or a worker is ever parsed as HTML.
//
//   render(el, html`<p>α = ${fmt(a)}</p>`);

/** Markup built by `html` (its text is safe to parse). */
class Markup {
  constructor(text) { this.text = text; }
}

const ESCAPES = { '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' };
const escape = (s) => String(s).replace(/[&<>"']/g, (c) => ESCAPES[c]);
const part = (v) => {
  if (v instanceof Markup) return v.text;
  if (Array.isArray(v)) return v.map(part).join('');
  return v == null || v === false ? '' : escape(v);
};

/** Markup from a template literal: `html\`<p>${value}</p>\``. */
export function html(strings, ...values) {
  if (!Array.isArray(strings?.raw)) throw new TypeError('html is a template tag');
  let text = strings[0];
  values.forEach((v, i) => { text += part(v) + strings[i + 1]; });
  return new Markup(text);
}

/** An element with properties (id, className, textContent, …) and children. */
export function el(tag, props = {}, ...children) {
  const e = Object.assign(document.createElement(tag), props);
  e.append(...children);
  return e;
}

/** `f`, called on the next animation frame, once however often it is asked for before then. */
export function nextFrame(f) {
  let queued = false;
  return () => {
    if (queued) return;
    queued = true;
    requestAnimationFrame(() => { queued = false; f(); });
  };
}

/** True for markup made by `html`. */
export const isMarkup = (v) => v instanceof Markup;

const isBlob = (u) => u.startsWith('blob:');
const policy = globalThis.trustedTypes?.createPolicy?.('eppo', {
  // Only `render` below calls it, and only on Markup's text.
  createHTML: (text) => text,
  // Workers come from this page's own files or the blob: URLs it made itself.
  createScriptURL: (url) => {
    if (isBlob(url) || new URL(url, location.href).origin === location.origin) return url;
    throw new TypeError(`not a worker of this page: ${url}`);
  },
});

/** Replaces `el`'s children with `markup` (made by `html`). */
export function render(el, markup) {
  if (!(markup instanceof Markup)) throw new TypeError('render takes markup made by html');
  const tpl = document.createElement('template');
  tpl.innerHTML = policy ? policy.createHTML(markup.text) : markup.text;
  el.replaceChildren(tpl.content);
}

/** `url` (this page's file or blob: URL) as a worker's script URL. */
export function scriptUrl(url) {
  const u = String(url);
  return policy ? policy.createScriptURL(u) : u;
}

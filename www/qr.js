// The slide's link as a QR code on the stage (presenter key Q), so that a
// class opens the same view on their phones. The code comes from wasm
// (`qr`: the `qrcode` crate); here only its modules are drawn, as SVG rects.
import { svgEl } from './plot.js';

/** Modules of quiet zone on each side (the standard's minimum). */
const QUIET = 4;

/** An SVG of `code` = `{size, modules}` (row-major, 1 = dark), `px` pixels a side. */
export function qrSvg(code, px) {
  const n = code.size + 2 * QUIET;
  const svg = svgEl('svg', { viewBox: `0 0 ${n} ${n}`, width: px, height: px, role: 'img', 'shape-rendering': 'crispEdges' });
  svgEl('rect', { x: 0, y: 0, width: n, height: n, fill: '#fff' }, svg);
  // One path of unit squares: a few thousand rects would cost the DOM more.
  let d = '';
  for (let y = 0; y < code.size; y++) {
    for (let x = 0; x < code.size; x++) {
      if (code.modules[y * code.size + x]) d += `M${x + QUIET} ${y + QUIET}h1v1h-1z`;
    }
  }
  svgEl('path', { d, fill: '#000' }, svg);
  return svg;
}

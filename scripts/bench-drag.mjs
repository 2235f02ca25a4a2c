// Frames while a lecturer drags α or η across its whole range, in headless
// Chromium at 1920×1080: the page with a cliffwalking run at iteration 40
// (the grid replays in its worker; the bandit views redraw on the main
// thread). The mouse moves one slider step per animation frame, as a hand
// does; main-thread long tasks ('longtask' entries) and the time between
// animation frames are recorded during each drag. Prints, per slider and
// repeat, the longest task, the 95th-percentile frame and the frames over
// 50 ms. Measures only: wall-clock figures belong here, not in the tests.
//
// node scripts/bench-drag.mjs [repeats=3]   (after scripts/pkg.sh)
import os from 'node:os';
import { launch, serve } from '../tests/browser/static-server.mjs';

const REPEATS = Math.max(1, Number(process.argv[2]) || 3);
const HASH = '#env=cliffwalking&mode=exact&gi=40';

/** Drags slider `id` from its first to its last step, one step per frame. */
async function drag(p, id) {
  await p.evaluate(() => {
    window.drag = { tasks: [], frames: [], last: performance.now(), on: true };
    new PerformanceObserver((l) => { for (const e of l.getEntries()) if (window.drag.on) window.drag.tasks.push(e.duration); }).observe({ type: 'longtask' });
    const tick = (t) => {
      if (!window.drag.on) return;
      window.drag.frames.push(t - window.drag.last);
      window.drag.last = t;
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  });
  const box = await p.locator(`#${id}`).boundingBox();
  const max = await p.$eval(`#${id}`, (el) => Number(el.max));
  const x = (u) => box.x + 8 + ((box.width - 16) * u) / max;
  const y = box.y + box.height / 2;
  await p.mouse.move(x(0), y);
  await p.mouse.down();
  for (let u = 1; u <= max; u++) {
    await p.mouse.move(x(u), y);
    await p.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
  }
  await p.mouse.up();
  return p.evaluate(() => { window.drag.on = false; return { tasks: window.drag.tasks, frames: window.drag.frames.slice(1) }; });
}

const pct = (v, q) => { const s = [...v].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(q * s.length))]; };

async function main() {
  const { server, base } = await serve();
  let browser;
  try {
    browser = await launch();
  } catch (e) {
    server.close();
    return console.log(`drag benchmark: skipped (${e.message.split('\n')[0]})`);
  }
  const rows = [];
  const load0 = os.loadavg()[0];
  try {
    for (let r = 0; r < REPEATS; r++) {
      for (const id of ['alpha-range', 'eta-range']) {
        const p = await browser.newPage({ viewport: { width: 1920, height: 1080 } });
        await p.goto(`${base}/index.html${HASH}`);
        await p.waitForFunction(() => window.eppo && document.getElementById('grid-iteration').textContent === '40', null, { timeout: 120000 });
        // The page's load ends with its explanations' first layout (MathML, ~100 ms): a drag starts after it.
        await p.waitForTimeout(1500);
        const { tasks, frames } = await drag(p, id);
        rows.push({ id, longest: Math.max(0, ...tasks), tasks: tasks.length, p95: pct(frames, 0.95), over50: frames.filter((f) => f > 50).length, n: frames.length });
        await p.close();
      }
    }
  } finally {
    await browser.close();
    server.close();
  }
  const load1 = os.loadavg()[0];
  console.log([
    `dragging a slider across its range, one step per frame (1920×1080, ${HASH}; load average ${load0.toFixed(1)} → ${load1.toFixed(1)} on ${os.cpus().length} cores):`,
    '| slider | longest main-thread task | long tasks | 95th-percentile frame | frames over 50 ms |',
    '|---|---|---|---|---|',
    ...rows.map((r) => `| ${r.id === 'alpha-range' ? 'α' : 'η'} | ${r.longest.toFixed(0)} ms | ${r.tasks} | ${r.p95.toFixed(0)} ms | ${r.over50} of ${r.n} |`),
  ].join('\n'));
}

main();

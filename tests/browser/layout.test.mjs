// How the charts are sized and what the side-by-side pair shows, in headless
// Chromium: chart text on the desktop page, in High contrast and on a phone;
// the pair on one colour scale with its differing cells framed; one name for
// a policy's regime. Screenshots go to test-output/screenshots/ (layout-*.png).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { SHOTS, collectProblems, useBrowser } from './static-server.mjs';

const problems = [];
const figures = [];

async function open(hash = '', options = { viewport: { width: 1920, height: 1080 } }) {
  const p = await web.browser.newPage(options);
  collectProblems(p, problems);
  await p.goto(`${web.base}/index.html${hash}`);
  await p.waitForFunction(() => window.eppo && document.querySelector('#fig-bandit-later svg'), null, { timeout: 20000 });
  return p;
}
const frames = (p) => p.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

const web = useBrowser({ title: 'layout figures', figures });

/** The smallest chart text of each figure on the page (font size × the SVG's screen scale, CSS px), each scrolled into view first. */
async function chartText(p) {
  const ids = ['fig-bandit-rows', 'fig-bandit-q', 'fig-bandit-later', 'fig-weight', 'fig-regret', 'fig-grid-world', 'fig-grid-curve', 'fig-compare', 'fig-cc-motion', 'fig-cc-curve', 'fig-generator', 'fig-parabola'];
  const out = {};
  for (const id of ids) {
    const section = { bandit: 'bandit', weight: 'bandit', regret: 'regret', grid: 'grid', compare: 'grid', cc: 'control' }[id.split('-')[1]] ?? 'divergence';
    // Scrolled to until it is drawn: sections above draw as they pass and push it down again.
    await p.waitForFunction(([i, sec]) => {
      const f = document.getElementById(i);
      (f ?? document.getElementById(sec)).scrollIntoView();
      return f?.querySelector('svg text');
    }, [id, section], { timeout: 60000, polling: 200 });
    await frames(p);
    await frames(p);
    out[id] = await p.$eval(`#${id}`, (f) => {
      let min = Infinity;
      for (const t of f.querySelectorAll('svg text')) {
        if (!t.textContent.trim() || t.getBoundingClientRect().width === 0) continue;
        const m = t.getScreenCTM();
        min = Math.min(min, parseFloat(getComputedStyle(t).fontSize) * Math.hypot(m.a, m.b));
      }
      return min;
    });
  }
  return out;
}

test('chart text is at least 14 px on the desktop page, 18 px in High contrast and 10 px on a 390 px phone, with no horizontal overflow', async () => {
  const places = [
    ['desktop 1920×1080', { viewport: { width: 1920, height: 1080 } }, false, 14],
    ['High contrast 1920×1080', { viewport: { width: 1920, height: 1080 } }, true, 18],
    ['phone 390×844', { viewport: { width: 390, height: 844 }, isMobile: true, hasTouch: true }, false, 10],
  ];
  for (const [name, options, contrast, least] of places) {
    const p = await open('', options);
    if (contrast) await p.click('#projector');
    const sizes = await chartText(p);
    for (const [id, px] of Object.entries(sizes)) assert.ok(px >= least - 0.05, `${name}: ${id} text ${px.toFixed(1)} px`);
    assert.ok(await p.evaluate(() => document.documentElement.scrollWidth <= innerWidth), `${name}: the page overflows sideways`);
    figures.push(`${name}: smallest chart text ${Math.min(...Object.values(sizes)).toFixed(1)} px`);
    await p.$eval('#grid', (el) => el.scrollIntoView());
    await frames(p);
    await p.screenshot({ path: path.join(SHOTS, `layout-${name.split(' ')[0].toLowerCase()}-grid.png`) });
    await p.close();
  }
  assert.deepEqual(problems, []);
});

test('the side-by-side slide shows the two worlds next to each other on one colour scale, framing each cell whose greedy action differs', async () => {
  const p = await open('#slide=compare');
  await p.waitForFunction(() => document.getElementById('slide-figs').dataset.slide === 'compare' && !window.eppo.panels.grid.busy()
    && !window.eppo.panels.compare.busy() && document.getElementById('fig-compare')?.dataset.differs, null, { timeout: 120000 });
  await frames(p);
  const r = await p.evaluate(async () => {
    const { heat } = await import('./www/plot.js');
    const { grid, compare } = window.eppo.panels;
    const [left, right] = [...document.querySelectorAll('#fig-compare > .plot > svg > g > svg')];
    const [a, b] = [left.getBoundingClientRect(), right.getBoundingClientRect()];
    const view = grid.view();
    const it1 = grid.last(), it2 = compare.history()[grid.shown() - 1];
    // Which cells a colour stands for: the free ones (holes, goals, cliffs and walls have their own).
    const free = (s) => !'HGC#'.includes(view.map ? view.map.flat().join('')[s] : 'F');
    const values = [...it1.values, ...it2.values].filter((_, i) => free(i % view.states));
    const lo = Math.min(...values), hi = Math.max(...values);
    const want = (v) => heat((v - (lo + hi) / 2) / ((hi - lo) / 2));
    const fills = (svg) => [...svg.querySelectorAll('rect[data-cell]')].map((c) => c.getAttribute('fill'));
    const wrongFill = [[left, it1], [right, it2]].flatMap(([svg, it]) => fills(svg).filter((f, s) => free(s) && f !== want(it.values[s])));
    // The greedy actions, independently: the arg-max set of each state's row.
    const k = view.actions;
    const best = (p, s) => { const row = Array.from(p.slice(s * k, (s + 1) * k)); const m = Math.max(...row); return row.flatMap((x, i) => (x === m ? [i] : [])); };
    const differs = [];
    for (let s = 0; s < view.states; s++) if (free(s) && !best(it1.policy, s).some((x) => best(it2.policy, s).includes(x))) differs.push(s);
    return {
      sideBySide: Math.abs(a.top - b.top) < 1 && a.right <= b.left,
      bars: document.querySelectorAll('#fig-compare .colorbar').length,
      wrongFill: wrongFill.length,
      differs, shown: JSON.parse(document.getElementById('fig-compare').dataset.differs),
      frames: [left, right].map((svg) => svg.querySelectorAll('.differs rect').length),
      env: window.eppo.state.grid.env, alphas: [window.eppo.state.alpha, window.eppo.state.compare.alpha],
      notes: document.getElementById('fig-compare').querySelector('figcaption').textContent,
    };
  });
  assert.ok(r.sideBySide, 'the two worlds are not next to each other');
  assert.equal(r.bars, 1, 'one colour bar for both');
  assert.equal(r.wrongFill, 0, 'a cell is not coloured on the shared scale');
  assert.deepEqual(r.shown, r.differs);
  assert.ok(r.differs.length >= 5, `only ${r.differs.length} cells differ on ${r.env}`);
  assert.deepEqual(r.frames, [r.differs.length, r.differs.length]);
  assert.match(r.notes, new RegExp(`the ${r.differs.length} cells whose greedy action differs`));
  figures.push(`side by side: ${r.env}, α = ${r.alphas.join(' and ')}, ${r.differs.length} cells differ`);
  await p.screenshot({ path: path.join(SHOTS, 'layout-compare-1920x1080.png') });
  await p.close();
});

test('one name for a policy\'s regime: the header, the page\'s readout, Fig. 1\'s row and the slide\'s corner agree', async () => {
  const p = await open('#slide=fig1');
  await p.waitForFunction(() => document.getElementById('slide-figs').dataset.slide === 'fig1' && document.getElementById('regime').textContent, null, { timeout: 30000 });
  await frames(p);
  const r = await p.evaluate(() => {
    const alpha = window.eppo.state.alpha;
    const row = JSON.parse(document.getElementById('fig-bandit-rows').dataset.rows).find((x) => x.alpha === alpha);
    return {
      alpha, row: row?.regime, readout: document.getElementById('regime').textContent,
      header: document.getElementById('alpha-name').textContent, corner: document.getElementById('ov-alpha').textContent,
    };
  });
  assert.equal(r.readout, r.row, `α = ${r.alpha}`);
  assert.ok(r.header.includes(r.readout) && r.corner.includes(r.readout), JSON.stringify(r));
  assert.doesNotMatch(r.header + r.corner, /toward/);
  await p.close();
});

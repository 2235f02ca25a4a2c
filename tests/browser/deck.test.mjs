// The reveal.js lecture deck (examples/lecture/, and its offline copy in
// dist/lecture/) in headless Chromium: each slide's live view gets the
// slide's α from the deck, and a run pauses when its slide leaves and
// resumes when it comes back. Screenshots go to test-output/screenshots/.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { SHOTS, collectProblems, distHtml, useBrowser } from './static-server.mjs';

const problems = [];

const web = useBrowser();

/** The frame showing embed view `view`. */
const frameOf = (p, view) => p.frames().find((f) => new URL(f.url()).searchParams.get('embed') === view);
const grid = (f) => f.evaluate(() => ({ n: window.eppo.panels.grid.history().length, playing: window.eppo.panels.grid.playing() }));

for (const where of ['examples/lecture', 'dist/lecture']) {
  test(`the deck in ${where} sends each slide's α to its view, and a run pauses with its slide and resumes with it`, async () => {
    if (where.startsWith('dist')) distHtml();
    const p = await web.browser.newPage({ viewport: { width: 1280, height: 800 } });
    collectProblems(p, problems);
    await p.goto(`${web.base}/${where}/index.html`);
    await p.waitForFunction(() => document.querySelectorAll('iframe[data-view]').length === 5, null, { timeout: 20000 });
    const fig1 = async () => frameOf(p, 'fig1')?.evaluate(() => window.eppo?.state.alpha);
    for (let i = 0; i < 100 && (await fig1().catch(() => undefined)) !== -10; i++) await p.waitForTimeout(200);
    assert.equal(await fig1(), -10);
    // A new α for the first slide reaches its view by message when the slide comes back (the frame's link still says −10).
    await p.evaluate(() => { document.querySelector('section[data-alpha]').dataset.alpha = '3'; });
    await p.keyboard.press('ArrowRight');
    await p.keyboard.press('ArrowLeft');
    for (let i = 0; i < 50 && (await fig1()) !== 3; i++) await p.waitForTimeout(100);
    assert.equal(await fig1(), 3, 'the slide\'s α did not reach its view');
    // The grid slide (4th) plays its run; leaving it pauses the run, coming back resumes it.
    for (let k = 0; k < 3; k++) await p.keyboard.press('ArrowRight');
    const g = frameOf(p, 'grid');
    await g.waitForFunction(() => window.eppo?.panels.grid.playing() && window.eppo.panels.grid.history().length >= 2, null, { timeout: 60000 });
    await p.screenshot({ path: path.join(SHOTS, `deck-${where.split('/')[0]}-grid.png`) });
    await p.keyboard.press('ArrowRight');
    await g.waitForFunction(() => !window.eppo.panels.grid.playing(), null, { timeout: 10000 });
    const paused = await grid(g);
    await p.waitForTimeout(600);
    assert.equal((await grid(g)).n, paused.n, 'the run went on after its slide left');
    assert.ok(paused.n < 40, `the run had already ended (${paused.n} iterations)`);
    await p.keyboard.press('ArrowLeft');
    await g.waitForFunction((n) => window.eppo.panels.grid.playing() && window.eppo.panels.grid.history().length > n, paused.n, { timeout: 30000 });
    assert.deepEqual(problems, []);
    await p.close();
  });
}

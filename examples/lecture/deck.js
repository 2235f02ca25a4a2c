// A reveal.js deck whose slides frame live eppo views (index.html?embed=VIEW).
// Each slide names its α (data-alpha): when the slide enters, the deck sends
// it to the slide's view through the view's message API; a slide marked
// data-play starts its run. reveal.js itself tells a slide's frames when the
// slide leaves and enters ('slide:stop', 'slide:start'), and the view pauses
// and resumes its run with it.
import Reveal from '../../node_modules/reveal.js/dist/reveal.esm.js';

const page = new URL(document.querySelector('meta[name=eppo-page]').content, location.href);
const ready = new WeakSet(); // frames whose view has said it is up

for (const frame of document.querySelectorAll('iframe[data-view]')) {
  const url = new URL(page);
  url.searchParams.set('embed', frame.dataset.view);
  url.hash = `alpha=${frame.closest('section').dataset.alpha}${frame.dataset.hash ? `&${frame.dataset.hash}` : ''}`;
  frame.src = url.href;
}

/** Sends the current slide's α to its view, and starts its run if the slide asks for it. */
function enter(slide) {
  const frame = slide?.querySelector('iframe[data-view]');
  if (!frame || !ready.has(frame.contentWindow)) return;
  const send = (m) => frame.contentWindow.postMessage({ eppo: 1, ...m }, page.origin);
  send({ type: 'set', alpha: Number(slide.dataset.alpha) });
  if (slide.hasAttribute('data-play')) send({ type: 'play' });
}

window.addEventListener('message', (ev) => {
  if (ev.origin !== page.origin || ev.data?.eppo !== 1 || ev.data.type !== 'ready') return;
  ready.add(ev.source);
  if (Reveal.isReady() && Reveal.getCurrentSlide()?.querySelector('iframe')?.contentWindow === ev.source) enter(Reveal.getCurrentSlide());
});

Reveal.on('ready', (e) => enter(e.currentSlide));
Reveal.on('slidechanged', (e) => enter(e.currentSlide));
Reveal.initialize({ hash: true, width: 1280, height: 800, margin: 0.02, center: false, transition: 'none' });

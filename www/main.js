// Loads the wasm solver once, owns the global state (α, η, URL), and hands the
// API to the panels. Every input is read with Number(), recomputed once per
// animation frame, and every error lands in the status line.
import init, * as api from '../pkg/eppo.js';
import { fromUrl, toUrl, loadCatalog, PRESETS, RANGES } from './state.js';
import { createBandit } from './bandit.js';
import { createRegret } from './regret.js';
import { createGrid } from './grid.js';
import { createDivergence } from './divergence.js';
import { NAMED } from './names.js';

const $ = (id) => document.getElementById(id);
const status = $('status');


// The α slider: positions 150…850 are α = −3…4 in steps of 0.01; the outer
// 150 positions on each side reach the range's ends (±100, RANGES.alpha) quadratically.
const A_LO = -3, A_HI = 4, U_LO = 150, U_HI = 850, U_MAX = 1000;
const aMin = () => RANGES.alpha?.min ?? -100, aMax = () => RANGES.alpha?.max ?? 100;
export function alphaFromSlider(u) {
  if (u < U_LO) return A_LO + (aMin() - A_LO) * ((U_LO - u) / U_LO) ** 2;
  if (u > U_HI) return A_HI + (aMax() - A_HI) * ((u - U_HI) / (U_MAX - U_HI)) ** 2;
  return Math.round((A_LO + (u - U_LO) * 0.01) * 100) / 100;
}
export function sliderFromAlpha(a) {
  if (a < A_LO) return Math.round(U_LO - U_LO * Math.sqrt((a - A_LO) / (aMin() - A_LO)));
  if (a > A_HI) return Math.round(U_HI + (U_MAX - U_HI) * Math.sqrt((a - A_HI) / (aMax() - A_HI)));
  return Math.round(U_LO + (a - A_LO) * 100);
}
const etaFromSlider = (u) => +(10 ** (-3 + u / 100)).toPrecision(3);
const sliderFromEta = (e) => Math.round((Math.log10(e) + 3) * 100);

function setStatus(msg, kind = 'info') {
  status.textContent = msg;
  status.className = kind;
}

/** Runs `f`, showing any error (a JS Error from the wasm module included). */
export function guard(f) {
  try {
    return f();
  } catch (e) {
    setStatus(`Error: ${e?.message ?? e}`, 'error');
    return undefined;
  }
}

async function main() {
  await init();
  loadCatalog(api.catalog());
  const state = fromUrl(location.hash);
  const panels = [];
  let dirty = false;
  let urlTimer = 0;

  const ctx = {
    api, state, guard, setStatus,
    /** Something changed: redraw everything on the next frame and update the URL. */
    changed() {
      if (!dirty) {
        dirty = true;
        requestAnimationFrame(() => {
          dirty = false;
          renderAll();
        });
      }
      ctx.saveUrl();
    },
    /** Writes the state into the URL (throttled). */
    saveUrl() {
      clearTimeout(urlTimer);
      urlTimer = setTimeout(() => history.replaceState(null, '', toUrl(state)), 150);
    },
  };

  const alphaRange = $('alpha-range'), alphaNumber = $('alpha-number');
  const etaRange = $('eta-range'), etaNumber = $('eta-number');
  const marks = $('alpha-marks');
  for (const [a, name] of NAMED) {
    const o = document.createElement('option');
    o.value = sliderFromAlpha(a);
    o.label = name;
    marks.appendChild(o);
  }
  function syncGlobal() {
    alphaRange.value = sliderFromAlpha(state.alpha);
    alphaNumber.value = state.alpha;
    etaRange.value = sliderFromEta(state.eta);
    etaNumber.value = state.eta;
    const named = NAMED.find(([a]) => a === state.alpha);
    $('alpha-name').textContent = named ? named[1] : state.alpha < -3 ? 'toward ε-greedy' : state.alpha > 4 ? 'toward ε-elimination' : '';
    document.body.classList.toggle('projector', state.projector);
    $('projector').setAttribute('aria-pressed', String(state.projector));
  }
  alphaRange.addEventListener('input', () => { state.alpha = alphaFromSlider(Number(alphaRange.value)); syncGlobal(); ctx.changed(); });
  etaRange.addEventListener('input', () => { state.eta = etaFromSlider(Number(etaRange.value)); syncGlobal(); ctx.changed(); });
  alphaNumber.addEventListener('change', () => {
    const a = Number(alphaNumber.value);
    if (alphaNumber.value === '' || !Number.isFinite(a) || a < RANGES.alpha.min || a > RANGES.alpha.max) {
      setStatus(`α must be ${RANGES.alpha.allowed}`, 'error');
      syncGlobal();
      return;
    }
    state.alpha = a;
    syncGlobal();
    ctx.changed();
  });
  etaNumber.addEventListener('change', () => {
    const e = Number(etaNumber.value);
    if (etaNumber.value === '' || !(e >= RANGES.eta.min && e <= RANGES.eta.max)) {
      setStatus(`η must be ${RANGES.eta.allowed}`, 'error');
      syncGlobal();
      return;
    }
    state.eta = e;
    syncGlobal();
    ctx.changed();
  });
  $('projector').addEventListener('click', () => { state.projector = !state.projector; syncGlobal(); ctx.changed(); });
  $('share').addEventListener('click', async () => {
    history.replaceState(null, '', toUrl(state));
    try {
      await navigator.clipboard.writeText(location.href);
      setStatus('Link copied: it reopens this exact state.');
    } catch {
      setStatus(`Link: ${location.href}`);
    }
  });

  panels.push(createBandit(ctx), createRegret(ctx), createGrid(ctx), createDivergence(ctx));
  function renderAll() {
    for (const p of panels) guard(() => p.render());
  }
  for (const b of document.querySelectorAll('[data-preset]')) {
    b.addEventListener('click', () => {
      const name = b.dataset.preset;
      Object.assign(state, PRESETS[name]);
      syncGlobal();
      for (const p of panels) p.sync?.();
      if (name === 'fig2') panels[1].run();
      const target = { fig1: 'bandit', fig2: 'regret', figA1: 'divergence' }[name] ?? 'grid';
      $(target).scrollIntoView({ behavior: 'smooth' });
      ctx.changed();
      setStatus(`Preset ${b.textContent} loaded.`);
    });
  }
  document.addEventListener('keydown', (ev) => {
    const t = ev.target;
    const typing = t instanceof HTMLInputElement && t.type !== 'range' && t.type !== 'checkbox';
    if (typing || t instanceof HTMLSelectElement || t instanceof HTMLTextAreaElement) return;
    if (ev.key === ' ' && !(t instanceof HTMLButtonElement)) { ev.preventDefault(); panels[2].togglePlay(); }
    if (ev.key === 'ArrowRight' && !(t instanceof HTMLInputElement)) { ev.preventDefault(); panels[2].stepOnce(); }
  });
  window.addEventListener('hashchange', () => {
    Object.assign(state, fromUrl(location.hash));
    syncGlobal();
    for (const p of panels) p.sync?.();
    ctx.changed();
  });
  syncGlobal();
  renderAll();
  setStatus('Ready. Move α and η: every view follows.');
  window.eppo = { state, api, panels };
}

main().catch((e) => setStatus(`The solver failed to load: ${e?.message ?? e}`, 'error'));

// Speaker notes for presenter mode: what to say and what to point at on each
// slide (from the paper's text on that figure), shown in a second window
// that the lecturer keeps on the laptop screen, never on the projected slide.
// `N` in presenter mode opens this page again with `?notes` in a popup; the
// presenter tells it the slide shown (window.postMessage to the popup, and a
// BroadcastChannel for a notes window opened by hand or reloaded, but not from
// file://), and the notes window sends PageDown/PageUp/→/← back, so either
// window steps the talk.
import { el } from './dom.js';
import { NOTE } from './protocol.js';

/** The notes of each slide, by slide id (www/presenter.js SLIDES). */
export const NOTES = {
  fig1: [
    'Each row is one α; the columns are the first four updates from the uniform policy and a later one: 10 arms, Q(a) ~ N(0, 1), η = 2 fixed for every α.',
    'Point at the top rows (α = −50, −10): the mass jumps to the best arm and the rest share what is left equally — ε-greedy.',
    'Point at the bottom rows (α = 10, 50): red ticks are arms set to exactly 0, one by one, and the survivors stay equal — ε-elimination.',
    'The middle rows weigh arms by their values: for α > 1 bad arms still drop to zero, for α ≤ 1 they keep a small probability.',
    'For α ≥ 1 the end can drag on, deciding between the two best arms; for α < 1 the last steps are faster.',
  ],
  fig2: [
    'Pseudo-regret Cₙ = n·Q_max − Σ Q(aₜ), the mean of 400 runs with 95% bands: 20 arms, rewards N(Q(a), 0.5), the policy updated every 20 steps from the sample means, η starting at 1 and multiplied by 0.8 at each update.',
    'Point at the extreme α (−10, 10): steep at first, then flat — they commit to one arm early.',
    'Point at α in [0, 2]: less regret, but still climbing — they keep exploring suboptimal arms longer.',
    'The dashed black curve is UCB1: α in [0, 2] are comparable to it after about 400 steps, once the value estimates are reliable.',
  ],
  fig3: [
    'The same runs, read off at one step and plotted against α; the horizontal line is UCB1.',
    'Left end: very negative α is ε-greedy, and a small ε often commits to a wrong arm and finds the best one late.',
    'Right end: large α is ε-elimination, which can drop the best arm by mistake or dither between the last two.',
    'The best α depends on the horizon: the minimum moves from slightly negative α towards [0, 2] as the horizon grows (change "regret at step" to show it).',
  ],
  'fig4-chain': [
    'Policy iteration with the α penalty on the chain (8 states; an action does the other thing with probability 0.1; going back to the start pays 2 at once, pushing on to the far end pays 10 there): 800 samples per update, η = 15·0.9ⁱ, mean and 95% band of 10 runs; the dashed line is the optimum.',
    'Point at α < 0: fastest at first — it jumps to the mode and keeps exploration low — then it is overtaken by α in [0, 1].',
    'Point at the wide bands of α > 1: a pessimistic advantage estimate clamps a good action to zero and the run never recovers; α = 10 may miss the optimum.',
    'The effect of α is neither linear nor symmetric about ½: −3 → −2 changes little, 3 → 4 a lot.',
  ],
  'fig4-cliffwalking': [
    'Cliffwalking: −1 per step, −10 for falling off the cliff (back to the start), 100 for the goal; 1500 samples per update, η = 50·0.9ⁱ, 40 iterations, 10 runs.',
    'Point at α < 0 rising first, then α in [0, 1] overtaking it.',
    'Point at α = 10: high variance, and it may never reach the optimum (the dashed line).',
    'The paper: the most stable and reliable α lie between reverse KL (α = 0) and KL (α = 1).',
  ],
  'fig4-frozenlake': [
    'FrozenLake (4×4, slippery: the intended move with probability 0.8; a hole or the goal ends the episode, which restarts): 2000 samples per update, η = 1·0.8ⁱ, 50 iterations, 10 runs.',
    'The paper: here Hellinger (α = 0.5) beats both reverse KL (α = 0) and KL (α = 1). Compare those three late in the run, where the mean curves dip below the optimum.',
    'A dip in a mean curve is some of its 10 runs leaving the best path for a while; its band widens there.',
    'Summary of Fig. 4: α < 0 is risk averse and may explore too little, α > 1 risk seeking and may eliminate too much; the paper recommends α in [0, 1].',
  ],
  figA1: [
    'The generator f_α(x) = ((x^α − 1) − α(x − 1)) / (α(α − 1)) of every α-divergence D_α(π‖π₀) = Σ π₀ f_α(π/π₀); x = π/π₀ is how much an action\'s probability changed.',
    'All are convex with f(1) = f′(1) = 0 and f″(1) = 1: near x = 1 they agree (they all look like Pearson χ² there, the high-temperature limit).',
    'Point at x → 0: α ≤ 0 punishes taking mass away without bound; point at large x: α ≥ 2 punishes piling mass up hard.',
    'Move α with [ and ] and watch the curve leave the dashed KL.',
  ],
  parabola: [
    'The named divergences as points on y = α(α − 1): Neyman χ² (−1), reverse KL (0), Hellinger (½), KL (1), Pearson χ² (2).',
    'Pairs symmetric about α = ½ are each other\'s reverse: D_α(p‖q) = D_{1−α}(q‖p); Hellinger is its own reverse.',
    'Yet policy iteration is not symmetric about ½ (Fig. 4): the penalty acts on π/π₀, not on a symmetric pair.',
  ],
  weight: [
    'The weight an action gets: π₁ = π₀·f*′(y) with y = (Q − λ)/η and f*′(y) = (1 + (α − 1)y)^{1/(α − 1)}; λ makes the probabilities sum to 1.',
    'For α > 1 point at the clamp: below y = −1/(α − 1) the weight is exactly 0 — that is why α > 1 sets arms to zero.',
    'For α < 1 point at the domain edge y = 1/(1 − α): the best arm\'s weight grows without bound as α → −∞ — ε-greedy.',
    'At α = 1 the weight is eʸ: the softmax of KL-regularised updates.',
  ],
  bandit: [
    'One update at the current α: the policy before and after, on the same arm values.',
    'η is a temperature, not a step size: a small η makes a big step, a large η a small one.',
    'Snap α with [ and ] through the named divergences and ±10, ±50; watch arms drop to zero for α > 1.',
  ],
  grid: [
    'Policy iteration on the grid world at its last iteration: colours are the values V, arrows the policy π(a|s).',
    'The update reweights the state-action distribution ρ(s, a) = ρ₀(s, a)·f*′(y) with y from the advantage, then π ∝ ρ.',
    'Point at the cells next to holes or the cliff: which way the policy hedges there.',
    'Space plays the run from the start; an iteration whose solver did not converge is marked ×.',
  ],
  compare: [
    'The same environment, seed and iteration for two α, side by side on one colour scale: equal colours are equal values.',
    'Point at the dashed frames: the cells whose greedy (longest) arrow differs between the two.',
    'Near the goal α = 10 already keeps a single arrow (the others clamped to exactly zero); far from it every action is still alive and equal, so its values are lower (bluer) than α = 0\'s, which spreads its mass by value everywhere.',
    'Change the second α on the page, or α with [ and ], and the slide recomputes both runs to the same iteration.',
  ],
  control: [
    'Algorithm 1 of the paper with function approximation: a linear critic V^w(s) = wᵀφ(s) fitted by minimising the sample dual, and a Gaussian policy refitted by weighted maximum likelihood.',
    'Each iteration samples N one-step transitions; each sample is weighted by f*′ of its advantage, exactly the tabular weights with V replaced by V^w.',
    'Point at the pendulum: it starts hanging down (θ = π); the red arc is the torque, at most ±2, too weak to lift it straight up, so the policy must learn to swing.',
    'Press Space to play the run; the learning curve is the batch average reward, and the arm swings under the current mean policy.',
    'For α = 1 this is the relative-entropy policy search family; change α with [ and ] and restart to compare how fast and how reliably it learns.',
  ],
  'control-maps': [
    'The same run: left the critic Vʷ over angle θ and speed θ̇ (θ = 0 upright), right the mean torque of the Gaussian policy, clipped to ±2.',
    'Point along the black rollout: Vʷ rises from hanging down towards upright. The corners are extrapolation, where no sample went; Vʷ is defined only up to a constant, so read differences, not levels.',
    'Point at the torque map: away from upright (|θ| beyond about 1.5) the torque has the sign of θ̇, pushing along the swing to pump energy in; in the diagonal band through upright it brakes and balances.',
    'Space keeps playing the run: the maps sharpen as the critic and the policy improve together.',
  ],
};

/** The notes window's URL: this page with `?notes`. */
function notesUrl() {
  const u = new URL(location.href);
  u.search = '?notes';
  u.hash = '';
  return u.href;
}

/** The keys the notes window forwards to the presenter. */
const KEYS = ['PageDown', 'PageUp', 'ArrowRight', 'ArrowLeft'];
// file:// origins are opaque (events say 'null'), which postMessage cannot target: there the event.source checks alone protect.
const FILE = location.protocol === 'file:';

// Same-origin by construction (and a same-origin page could script this one
// anyway); it carries the slides shown and the notes window's hello and keys,
// checked like window messages. Not from file://, where every local file
// shares one channel origin: there only the window messages are used.
const CHANNEL = 'eppo-presenter';
const channel = () => (typeof BroadcastChannel === 'function' && !FILE ? new BroadcastChannel(CHANNEL) : null);
const TARGET = FILE ? '*' : location.origin;
/** A message from this page's origin (from file://: from an opaque one). */
const ours = (ev) => ev.origin === (FILE ? 'null' : location.origin);
const short = (s) => typeof s === 'string' && s.length <= 300;
const small = (n) => Number.isInteger(n) && n >= 0 && n < 1000;

/** What the presenter takes from the notes window: its hello or a key; else null. */
function fromNotes(m) {
  if (m?.type === NOTE.HELLO) return { type: m.type };
  if (m?.type === NOTE.KEY && KEYS.includes(m.key)) return { type: m.type, key: m.key };
  return null;
}

/** What the notes window takes from the presenter: the slide shown; else null. */
function fromPresenter(m) {
  if (m?.type !== NOTE.SLIDE || ![m.id, m.title, m.next].every(short) || !small(m.index) || !small(m.count)) return null;
  return { type: m.type, id: m.id, index: m.index, count: m.count, title: m.title, next: m.next };
}

/**
 * The presenter's end: `open()` shows the notes window, `tell(slide)` sends
 * it the slide shown ({id, index, count, title, next}); `onKey(key)` hears
 * the keys pressed in the notes window.
 */
export function createNotesLink(onKey) {
  let win = null;
  let last = null;
  const bc = channel();
  const send = (m) => {
    if (win && !win.closed) win.postMessage(m, TARGET);
    bc?.postMessage(m);
  };
  const hear = (m) => {
    if (m?.type === NOTE.HELLO && last) send(last);
    if (m?.type === NOTE.KEY) onKey(m.key);
  };
  window.addEventListener('message', (ev) => {
    const m = fromNotes(ev.data);
    if (!m || !ev.source || !ours(ev)) return;
    // Only the notes window this page opened; after this page reloaded, its
    // notes window is still the one whose opener is this window.
    if (ev.source !== win) {
      if ((win && !win.closed) || ev.source.opener !== window) return;
      win = ev.source;
    }
    hear(m);
  });
  // A notes window opened by hand uses the channel. Each key comes one way only.
  if (bc) bc.onmessage = ({ data }) => hear(fromNotes(data));
  return {
    open() {
      if (win && !win.closed) { win.focus(); return win; }
      win = window.open(notesUrl(), 'eppo-notes', 'popup,width=960,height=720');
      return win;
    },
    tell(slide) {
      last = { type: NOTE.SLIDE, ...slide };
      send(last);
    },
  };
}

const two = (n) => String(n).padStart(2, '0');

/** The notes window (the page opened with `?notes`): replaces the page. */
export function notesWindow() {
  document.title = 'eppo — speaker notes';
  document.body.className = 'notes-window';
  const main = el('main', { id: 'notes' },
    el('p', { id: 'notes-clock' },
      el('span', { id: 'notes-time' }), ' · ', el('span', { id: 'notes-elapsed', title: 'time since the notes opened' }), ' ',
      el('button', { id: 'notes-restart', textContent: 'Restart timer' })),
    el('p', { id: 'notes-count' }),
    el('h1', { id: 'notes-title', textContent: 'Waiting for the presenter…' }),
    el('ul', { id: 'notes-lines' }),
    el('p', { id: 'notes-next' }),
    el('p', { className: 'hint', textContent: 'PageDown / → and PageUp / ← here step the slides too. Press N in presenter mode to bring this window back.' }));
  main.setAttribute('aria-live', 'polite');
  document.body.replaceChildren(main);
  const $ = (id) => document.getElementById(id);
  let t0 = Date.now();
  const tick = () => {
    const now = new Date();
    $('notes-time').textContent = `${two(now.getHours())}:${two(now.getMinutes())}:${two(now.getSeconds())}`;
    const s = Math.floor((Date.now() - t0) / 1000);
    $('notes-elapsed').textContent = `${two(Math.floor(s / 60))}:${two(s % 60)} elapsed`;
  };
  tick();
  setInterval(tick, 1000);
  $('notes-restart').addEventListener('click', () => { t0 = Date.now(); tick(); });

  function show(m) {
    $('notes-count').textContent = `Slide ${m.index + 1} of ${m.count}`;
    $('notes-title').textContent = m.title;
    const lines = Object.hasOwn(NOTES, m.id) ? NOTES[m.id] : ['No notes for this slide.'];
    $('notes-lines').replaceChildren(...lines.map((l) => el('li', { textContent: l })));
    $('notes-next').textContent = m.next ? `Next: ${m.next}` : 'Last slide.';
    document.body.dataset.slide = m.id;
  }
  const bc = channel();
  const hear = (m) => { if (m) show(m); };
  window.addEventListener('message', (ev) => { if (ev.source && ev.source === window.opener && ours(ev)) hear(fromPresenter(ev.data)); });
  if (bc) bc.onmessage = ({ data }) => hear(fromPresenter(data));
  const say = (m) => {
    if (window.opener && !window.opener.closed) window.opener.postMessage(m, TARGET);
    else bc?.postMessage(m);
  };
  say({ type: NOTE.HELLO });
  document.addEventListener('keydown', (ev) => {
    if (KEYS.includes(ev.key)) {
      ev.preventDefault();
      say({ type: NOTE.KEY, key: ev.key });
    }
  });
}

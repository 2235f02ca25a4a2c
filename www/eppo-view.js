// <eppo-view view="grid" alpha="0.5" env="cliffwalking">: one live view of
// the explorer in any page, with two lines of HTML:
//   <script type="module" src="https://example.org/eppo/www/eppo-view.js"></script>
//   <eppo-view view="grid" alpha="0.5" env="cliffwalking"></eppo-view>
// The element frames the page's embed mode (index.html?embed=VIEW, beside
// this module, or the explorer its `src` attribute names) and speaks its message API (www/embed.js): the attributes
// alpha, eta, seed and env are sent to the view when they change, and follow
// it when it changes them itself (its own slider, a key); `hide` and `hash`
// (more state, as a link's) apply when the view loads. Events (on the
// element, `detail` the view's state): eppo-ready, eppo-change,
// eppo-iteration. Methods: play(), pause(), step(); `state`, the last known.
// Each element is its own frame, with its own solver.

const PAGE = new URL('../index.html', import.meta.url);
/** The settings mirrored both ways between attributes and the view. */
const LIVE = ['alpha', 'eta', 'seed', 'env'];
/** The state keys of a view's link that LIVE attributes stand for, per view (see www/url.js). */
const KEYS = { seed: { bandit: 'bandit.seed', fig1: 'bandit.seed', regret: 'regret.seed', grid: 'grid.seed', compare: 'grid.seed', control: 'control.seed' },
  env: { grid: 'grid.env', compare: 'grid.env', control: 'control.task' } };

class EppoView extends HTMLElement {
  static observedAttributes = [...LIVE, 'view', 'hide', 'hash', 'src'];

  #frame = null;
  #page = PAGE; // the explorer framed
  #ready = false;
  #state = null;
  #echo = false; // attributes being set from the view's own state: not sent back

  connectedCallback() {
    if (!this.#frame) this.#load();
  }

  attributeChangedCallback(name, old, value) {
    if (!this.#frame || old === value || this.#echo) return;
    if (name === 'view' || name === 'hide' || name === 'hash' || name === 'src') this.#load();
    else if (this.#ready) this.#send({ type: 'set', [name]: name === 'env' ? value : Number(value) });
  }

  /** The view's state as it last said (null before it is up). */
  get state() { return this.#state; }
  play() { this.#send({ type: 'play' }); }
  pause() { this.#send({ type: 'pause' }); }
  step() { this.#send({ type: 'step' }); }

  /** (Re)loads the frame from the attributes. */
  #load() {
    const view = this.getAttribute('view') ?? 'bandit';
    this.#page = new URL(this.getAttribute('src') ?? PAGE, document.baseURI);
    const url = new URL(this.#page);
    url.searchParams.set('embed', view);
    if (this.hasAttribute('hide')) url.searchParams.set('hide', this.getAttribute('hide'));
    // The frame answers this page only (its allow-list), whichever origin serves it.
    if (location.origin !== 'null') url.searchParams.set('origins', location.origin);
    // The attributes go in as a link's values, checked there like any link.
    const hash = new URLSearchParams(this.getAttribute('hash') ?? '');
    hash.set('v', '2');
    for (const name of LIVE) {
      const key = name === 'alpha' || name === 'eta' ? name : KEYS[name][view];
      if (key && this.hasAttribute(name)) hash.set(key, this.getAttribute(name));
    }
    url.hash = hash.toString();
    this.#ready = false;
    if (!this.#frame) {
      this.#frame = document.createElement('iframe');
      this.#frame.title = this.getAttribute('title') ?? `eppo: the ${view} view`;
      this.#frame.style.cssText = 'width: 100%; height: 100%; border: 0; display: block';
      if (!this.style.display) this.style.display = 'block';
      if (!this.style.height) this.style.height = this.getAttribute('height') ?? '420px';
      window.addEventListener('message', (ev) => this.#heard(ev));
      this.append(this.#frame);
    }
    this.#frame.src = url.href;
  }

  #send(m) {
    if (this.#ready) this.#frame.contentWindow.postMessage({ eppo: 1, ...m }, this.#page.origin === 'null' ? '*' : this.#page.origin);
  }

  /** A message from this element's frame: its state mirrored into the attributes, and re-sent as an event. */
  #heard(ev) {
    if (ev.source !== this.#frame?.contentWindow || ev.data?.eppo !== 1) return;
    const { type, state, iteration } = ev.data;
    if (state && typeof state === 'object') {
      this.#state = state;
      this.#echo = true;
      for (const name of LIVE) if (state[name] !== undefined && this.getAttribute(name) !== String(state[name])) this.setAttribute(name, String(state[name]));
      this.#echo = false;
    }
    if (type === 'ready') this.#ready = true;
    const event = { ready: 'eppo-ready', changed: 'eppo-change', iteration: 'eppo-iteration' }[type];
    if (event) this.dispatchEvent(new CustomEvent(event, { detail: type === 'iteration' ? { iteration } : this.#state }));
  }
}

if (!customElements.get('eppo-view')) customElements.define('eppo-view', EppoView);

// The page's whole state, its defaults, and its round trip through the URL hash.

export const DEFAULTS = {
  alpha: 1, eta: 2,
  // bandit
  arms: 10, seed: 1, later: 20, q: null,
  // regret
  ralphas: '-10,-3,-1,0,0.5,1,2,3,10', ucb: true, rarms: 20, runs: 400, horizon: 1000,
  every: 20, reta0: 1, rdecay: 0.8, noise: 0.5, rseed: 0, at: 1000,
  // grid
  env: 'cliffwalking', mode: 'exact', temp: 'schedule', eta0: 50, decay: 0.9, epsilon: 0.1,
  samples: 1500, gseed: 0, iters: 40, speed: 20, map: null, rw: '', gi: 0,
  // sampled-mode policy fit: 'proximal' or 'ml'
  fit: 'proximal',
  // kept learning curves as JSON [{l: label, s: spec, n: iterations, r: runs}], recomputed on open
  kc: '',
  // the regret curves shown were computed with the regret settings above (rerun on open)
  rdone: false,
  // the second α of the side-by-side grid comparison
  alpha2: 10,
  // presenter mode: the slide shown ('' = the normal page)
  slide: '',
  // high-contrast theme
  projector: false,
};

/** Parses the hash `#k=v&…` over the defaults; unknown keys and bad values are ignored. */
export function fromUrl(hash) {
  const s = { ...DEFAULTS };
  const params = new URLSearchParams(hash.replace(/^#/, ''));
  for (const [k, raw] of params) {
    if (!(k in DEFAULTS)) continue;
    const d = DEFAULTS[k];
    if (typeof d === 'number') {
      const v = Number(raw);
      if (Number.isFinite(v)) s[k] = v;
    } else if (typeof d === 'boolean') {
      s[k] = raw === '1';
    } else if (k === 'q' || k === 'map') {
      s[k] = raw ? raw.split(k === 'q' ? ',' : '/') : null;
      if (k === 'q') s.q = s.q.map(Number);
      if (k === 'q' && !s.q.every(Number.isFinite)) s.q = null;
    } else {
      s[k] = raw;
    }
  }
  return s;
}

/** The hash for `s`, listing only what differs from the defaults. */
export function toUrl(s) {
  const p = new URLSearchParams();
  for (const [k, d] of Object.entries(DEFAULTS)) {
    const v = s[k];
    if (v === d || v == null) continue;
    if (typeof d === 'boolean' || typeof v === 'boolean') p.set(k, v ? '1' : '0');
    else if (k === 'q') p.set(k, v.join(','));
    else if (k === 'map') p.set(k, v.join('/'));
    else p.set(k, String(v));
  }
  return '#' + p.toString();
}

/** The paper's figures as partial states. */
export const PRESETS = {
  fig1: { alpha: -10, eta: 2, arms: 10, seed: 1, later: 10, q: null },
  fig2: { ralphas: '-10,-3,-1,0,0.5,1,2,3,10', ucb: true, rarms: 20, runs: 400, horizon: 1000, every: 20, reta0: 1, rdecay: 0.8, noise: 0.5, at: 1000 },
  'fig4-chain': { env: 'chain', mode: 'sampled', eta0: 15, decay: 0.9, samples: 800, iters: 30, temp: 'schedule', map: null, rw: '', alpha: 0.5 },
  'fig4-cliffwalking': { env: 'cliffwalking', mode: 'sampled', eta0: 50, decay: 0.9, samples: 1500, iters: 40, temp: 'schedule', map: null, rw: '', alpha: 0.5 },
  'fig4-frozenlake': { env: 'frozenlake', mode: 'sampled', eta0: 1, decay: 0.8, samples: 2000, iters: 50, temp: 'schedule', map: null, rw: '', alpha: 0.5 },
  figA1: { alpha: 0.5 },
};

/** The paper's Appendix B settings per environment. */
export const ENV_PRESETS = {
  chain: { eta0: 15, decay: 0.9, samples: 800, iters: 30 },
  cliffwalking: { eta0: 50, decay: 0.9, samples: 1500, iters: 40 },
  frozenlake: { eta0: 1, decay: 0.8, samples: 2000, iters: 50 },
};

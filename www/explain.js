// What each figure shows: a few sentences and the update rule it draws, as
// MathML (the browser renders it; no library) with the live α, η and λ.
import { fmt } from './plot.js';
import { html, render } from './dom.js';

/** f*′₊(y) = max(0, 1 + (α−1)y)^{1/(α−1)} (exp(y) at α = 1): the weight an
 * action with normalised advantage y = (A − λ)/η gets (paper §3; the κ clamp
 * for α > 1 is the max(0, ·)). Infinity past the domain edge y ≥ 1/(1−α) for α < 1. */
export function weight(alpha, y) {
  if (alpha === 1) return Math.exp(y);
  const base = 1 + (alpha - 1) * y;
  if (base <= 0) return alpha > 1 ? 0 : Infinity;
  return base ** (1 / (alpha - 1));
}

/** For α > 1 the clamp y = −1/(α−1) (weight 0 below); for α < 1 the domain
 * edge y = 1/(1−α) (weight → ∞); none for α = 1. */
export function weightEdge(alpha) {
  if (alpha > 1) return { kind: 'clamp', y: -1 / (alpha - 1) };
  if (alpha < 1) return { kind: 'edge', y: 1 / (1 - alpha) };
  return null;
}

const mn = (v) => html`<mn>${fmt(v, 3)}</mn>`;
const paren = (v) => (v < 0 ? html`<mo>(</mo>${mn(v)}<mo>)</mo>` : mn(v));
const math = (body) => html`<math display="block"><mrow>${body}</mrow></math>`;
const Y = html`<mi>y</mi>`;
const Yt = html`<msub><mi>y</mi><mi>t</mi></msub>`;
/** f*′(y), with `y` the argument's symbol. */
const fstar = (y = Y) => html`<msup><mi>f</mi><mo>*′</mo></msup><mo>(</mo>${y}<mo>)</mo>`;

/** y = (X − λ)/η and the weight f*′(y), as two MathML lines (they fit a
 * slide's side column), with X the advantage's symbol and `y` the argument's. */
function weightLines(x, { alpha, eta, lambda }, y = Y) {
  const lam = Number.isFinite(lambda) ? paren(lambda) : html`<mi>λ</mi>`;
  const et = Number.isFinite(eta) ? mn(eta) : html`<mi>η</mi>`;
  const def = math(html`${y}<mo>=</mo><mfrac><mrow>${x}<mo>−</mo>${lam}</mrow>${et}</mfrac>`);
  if (alpha === 1) return html`${def}${math(html`${fstar()}<mo>=</mo><msup><mi>e</mi><mi>y</mi></msup>`)}`;
  const am1 = alpha - 1;
  return html`${def}${math(html`${fstar()}<mo>=</mo><msup><msub><mrow><mo>[</mo><mn>1</mn><mo>+</mo>${paren(am1)}<mi>y</mi><mo>]</mo></mrow><mo>+</mo></msub><mrow><mn>1</mn><mo>/</mo>${paren(am1)}</mrow></msup>`)}`;
}

/** The bandit update (paper §5.1). */
export function banditRule(live) {
  return html`${math(html`<msub><mi>π</mi><mrow><mi>k</mi><mo>+</mo><mn>1</mn></mrow></msub><mo>(</mo><mi>a</mi><mo>)</mo><mo>=</mo><msub><mi>π</mi><mi>k</mi></msub><mo>(</mo><mi>a</mi><mo>)</mo><mo>·</mo>${fstar()}`)}${weightLines(html`<mi>Q</mi><mo>(</mo><mi>a</mi><mo>)</mo>`, live)}`;
}

/** The MDP update (paper §3, Algorithm 1). */
export function gridRule(live) {
  return html`${math(html`<mi>ρ</mi><mo>(</mo><mi>s</mi><mo>,</mo><mi>a</mi><mo>)</mo><mo>=</mo><msub><mi>ρ</mi><mn>0</mn></msub><mo>(</mo><mi>s</mi><mo>,</mo><mi>a</mi><mo>)</mo><mo>·</mo>${fstar()}`)}${math(html`<mi>π</mi><mo>(</mo><mi>a</mi><mo>|</mo><mi>s</mi><mo>)</mo><mo>∝</mo><mi>ρ</mi><mo>(</mo><mi>s</mi><mo>,</mo><mi>a</mi><mo>)</mo>`)}${weightLines(html`<msub><mi>A</mi><mi>V</mi></msub><mo>(</mo><mi>s</mi><mo>,</mo><mi>a</mi><mo>)</mo>`, live)}`;
}

/** Algorithm 1 with function approximation (paper §3.4 and eq. WML): the
 * critic's sample dual in w with λ eliminated, and the weighted ML fit. */
export function controlRule(live) {
  const hat = html`<msub><mover><mi>A</mi><mo>^</mo></mover><mi>t</mi></msub>`;
  const fs = html`<msub><msup><mi>f</mi><mo>*</mo></msup><mo>+</mo></msub>`;
  const eps = Number.isFinite(live.epsilon) ? html`<mo>+</mo><mi>η</mi><mo>·</mo>${mn(live.epsilon)}` : '';
  const advantage = math(html`${hat}<mo>=</mo><msub><mi>r</mi><mi>t</mi></msub><mo>+</mo><msup><mi>w</mi><mo>⊤</mo></msup><mo>(</mo><mi>φ</mi><mo>(</mo><msubsup><mi>s</mi><mi>t</mi><mo>′</mo></msubsup><mo>)</mo><mo>−</mo><mi>φ</mi><mo>(</mo><msub><mi>s</mi><mi>t</mi></msub><mo>)</mo><mo>)</mo>`);
  const dual = math(html`<mi>G</mi><mo>(</mo><mi>w</mi><mo>)</mo><mo>=</mo><munder><mi>min</mi><mi>λ</mi></munder><mi>η</mi><mfrac><mn>1</mn><mi>N</mi></mfrac><munder><mo>∑</mo><mi>t</mi></munder>${fs}<mo>(</mo>${Yt}<mo>)</mo><mo>+</mo><mi>λ</mi>${eps}`);
  const fit = math(html`<mi>θ</mi><mo>=</mo><munder><mi>argmax</mi><mi>θ</mi></munder><munder><mo>∑</mo><mi>t</mi></munder>${fstar(Yt)}<mi>log</mi><msub><mi>π</mi><mi>θ</mi></msub><mo>(</mo><msub><mi>a</mi><mi>t</mi></msub><mo>|</mo><msub><mi>s</mi><mi>t</mi></msub><mo>)</mo>`);
  return html`${advantage}${dual}${fit}${weightLines(hat, live, Yt)}`;
}

/** f_α (Appendix A). */
export function generatorRule({ alpha }) {
  const a = mn(alpha);
  if (alpha === 1) return math(html`<msub><mi>f</mi><mn>1</mn></msub><mo>(</mo><mi>x</mi><mo>)</mo><mo>=</mo><mi>x</mi><mi>log</mi><mi>x</mi><mo>−</mo><mo>(</mo><mi>x</mi><mo>−</mo><mn>1</mn><mo>)</mo>`);
  if (alpha === 0) return math(html`<msub><mi>f</mi><mn>0</mn></msub><mo>(</mo><mi>x</mi><mo>)</mo><mo>=</mo><mo>−</mo><mi>log</mi><mi>x</mi><mo>+</mo><mo>(</mo><mi>x</mi><mo>−</mo><mn>1</mn><mo>)</mo>`);
  return math(html`<msub><mi>f</mi><mi>α</mi></msub><mo>(</mo><mi>x</mi><mo>)</mo><mo>=</mo><mfrac><mrow><mo>(</mo><msup><mi>x</mi>${a}</msup><mo>−</mo><mn>1</mn><mo>)</mo><mo>−</mo>${paren(alpha)}<mo>(</mo><mi>x</mi><mo>−</mo><mn>1</mn><mo>)</mo></mrow><mrow>${paren(alpha)}<mo>(</mo>${paren(alpha)}<mo>−</mo><mn>1</mn><mo>)</mo></mrow></mfrac>`);
}

/** The temperature schedule of the regret experiment and Fig. 4. */
function scheduleRule(eta0, decay) {
  return math(html`<msub><mi>η</mi><mi>k</mi></msub><mo>=</mo>${mn(eta0)}<mo>·</mo><msup>${mn(decay)}<mi>k</mi></msup>`);
}

/** Sentences and a rule for each slide / section, from the live state. */
export const TEXT = {
  fig1: (s, live) => ({
    title: 'Fig. 1 — the choice of α shapes each policy update',
    body: html`<p>Each row is one α; the columns are the policies after 1, 2, 3, 4 and ${s.bandit.iterations} updates from the uniform policy, on the same 10 arm values Q, at temperature η = ${fmt(s.eta)}.</p>
      <p>Large negative α puts almost all mass on the best arm and shares the rest equally (ε-greedy). Large positive α drops arms to exactly 0 one by one (red ticks) and keeps the survivors equal (ε-elimination). In between, probabilities follow the values.</p>`,
    rule: banditRule(live),
  }),
  bandit: (s, live) => ({
    title: `Bandit updates at α = ${fmt(s.alpha)}`,
    body: html`<p>Each update multiplies the current policy by the weight f*′ of the arm's advantage. λ is the normaliser: the one number that makes the probabilities sum to 1.</p>
      <p>The temperature η sets how far one update moves: a small η makes a big step.</p>`,
    rule: banditRule(live),
  }),
  weight: (s, live) => {
    const e = weightEdge(s.alpha);
    return {
      title: `The weight f*′ at α = ${fmt(s.alpha)}`,
      body: html`<p>The update multiplies π(a) by f*′((Q(a) − λ)/η). ${e?.kind === 'clamp'
        ? html`For α &gt; 1 the weight reaches 0 at y = −1/(α−1) = ${fmt(e.y)}: every arm whose advantage falls below that clamp gets probability exactly 0 and never returns; as α grows the clamp moves up to 0, so all but the best few arms die (ε-elimination).`
        : e ? html`For α &lt; 1 the weight is finite only below the domain edge y = 1/(1−α) = ${fmt(e.y)}; λ must keep every arm below it, so the best arm sits near the edge with a huge weight while the others stay alive with small, nearly equal weights. As α → −∞ the edge moves to 0: ε-greedy.`
          : 'At α = 1 (KL) the weight is the exponential: no clamp, no edge; every arm keeps some probability.'}</p>`,
      rule: banditRule(live),
    };
  },
  fig2: (s) => ({
    title: 'Fig. 2 — regret over time',
    body: html`<p>Mean pseudo-regret Cₙ = n·Q_max − Σ Q(aₜ) over ${s.regret.runs} runs of a ${s.regret.arms}-armed Gaussian bandit (noise sd ${s.regret.noise}), with 95% bands. The policy is updated every ${s.regret.updateEvery} steps from the arms' sample means.</p>
      <p>Extreme α accumulate more regret but flatten out once they commit to one arm; moderate α regret less but keep exploring longer. The dashed curves are the field's learners: UCB1 in black, and the baselines chosen below (on the paper's arms Thompson sampling and KL-UCB regret least, Exp3 and Tsallis-INF, made for adversarial rewards, most). "show" switches to the average reward or the % of runs pulling a best arm, the measures of Sutton and Barto's Figs. 2.2 and 2.4.</p>`,
    rule: scheduleRule(s.regret.eta0, s.regret.decay),
  }),
  fig3: (s) => ({
    title: `Fig. 3 — regret after ${s.regret.at} steps against α`,
    body: html`<p>The same runs, read at one horizon: each point is the mean regret of one α with its 95% interval; the dashed lines are UCB1 and the baselines chosen. The paper finds extreme α accumulating more regret than moderate ones; the red line marks the current α.</p>`,
    rule: scheduleRule(s.regret.eta0, s.regret.decay),
  }),
  fig4: (s, live) => ({
    title: `Fig. 4 — policy iteration on ${s.grid.env}`,
    body: html`<p>Average reward J(π) per iteration for the paper's α set, each the mean of 10 sampled runs (batches of ${s.grid.samples} transitions run on to the start state, ${s.grid.fit} fit) with its 95% band; the dashed line is the optimum.</p>
      <p>The paper: negative α improve fastest at first, then moderate α ∈ [0, 1] overtake them; α &gt; 1 vary most, because clamped actions never come back. ${s.grid.fit === 'ml' ? 'The ml fit also kills every action a batch did not sample, which stalls runs below the optimum. ' : ''}η follows η₀·aⁱ — a temperature that cools.</p>`,
    rule: gridRule(live),
  }),
  grid: (s, live) => ({
    title: `Policy iteration on ${s.grid.env}, α = ${fmt(s.alpha)}`,
    body: html`<p>Each iteration evaluates the current policy, solves the dual for the values V and the normaliser λ with Newton steps, and reweights every state-action pair by f*′ of its advantage A_V. Colour is V; arrow length is the action's probability.</p>
      <p>${s.grid.mode === 'exact' ? 'Exact mode uses the known model, so J(π) can only rise.' : `Sampled mode estimates the model from ${s.grid.samples} transitions per iteration, continued until the walk is back at the start state (whole cycles, so the batch's flow balances); the fit is ${s.grid.fit}.`}</p>`,
    rule: gridRule(live),
  }),
  compare: (s, live) => ({
    title: `α = ${fmt(s.alpha)} and α = ${fmt(s.compare.alpha)} side by side`,
    body: html`<p>The same environment, seed and iteration for two α on one colour scale, so the policies and values can be compared cell by cell; dashed frames mark the cells whose greedy action differs. Press Space to play both.</p>`,
    rule: gridRule(live),
  }),
  figA1: (s) => ({
    title: 'Fig. A1 — the generator f_α',
    body: html`<p>Every α-divergence D_α(π‖π₀) = Σ π₀ f_α(π/π₀) uses a generator with f(1) = f′(1) = 0 and f″(1) = 1, so all agree near x = 1 and differ in how hard they punish moving mass away (x → 0) or piling it up (x large). The dashed curve is KL.</p>`,
    rule: generatorRule(s),
  }),
  control: (s, live) => ({
    title: `Algorithm 1 on the ${{ pendulum: 'pendulum swing-up', lqr1: 'LQR 1-D', lqr2: 'LQR 2-D' }[s.control.task]}, α = ${fmt(s.alpha)}`,
    body: html`<p>Each iteration samples N = ${s.control.samples} transitions under the Gaussian policy, fits the critic V<sup>w</sup>(s) = wᵀφ(s) by minimising the sample dual G(w) (plus a tiny ridge on w that keeps it strictly convex), and refits the policy by weighted maximum likelihood, each sample weighted by f*′ of its advantage.</p>
      <p>${s.control.temperature === 'fixed' ? `η is the global slider's ${fmt(s.eta)}.` : `η is solved for: the step's divergence D_α(ρ‖ρ₀) equals ε = ${fmt(live.epsilon ?? s.control.epsilon)}${live.decay < 1 ? ` (this task shrinks it, ε_i = max(${fmt(s.control.epsilon)}·${fmt(live.decay)}ⁱ, ${fmt(live.epsilonMin)}))` : ''}.`}
      ${s.control.task === 'pendulum' ? 'The pendulum must swing up from hanging down and stay upright.' : 'J* and K* come from the Riccati equation, each iterate\'s exact J from a Lyapunov equation: the plots are certificates.'}</p>`,
    rule: controlRule(live),
  }),
  controlMaps: (s, live) => ({
    title: `The pendulum's critic and policy, α = ${fmt(s.alpha)}`,
    body: html`<p>Left, the critic Vʷ(s) = wᵀφ(s) over the angle θ (0 upright, ±π hanging down) and the angular speed θ̇; right, the policy's mean torque on the same grid, clipped to ±2. The black line is the rollout from hanging down under the mean policy.</p>
      <p>Away from upright the torque has the sign of θ̇: it pushes along the swing and puts energy in. In the diagonal band through upright it brakes and balances. Read Vʷ along the path, where the samples are; far from it Vʷ is extrapolated.</p>`,
    rule: controlRule(live),
  }),
  parabola: () => ({
    title: 'The α-divergences on y = α(α − 1)',
    body: html`<p>Neyman χ² (−1), reverse KL (0), Hellinger (½), KL (1) and Pearson χ² (2) sit on one parabola; pairs symmetric about α = ½ are each other\'s reverse.</p>`,
    rule: '',
  }),
};

/** The markup each element shows, so an unchanged explanation is not re-parsed. */
const shown = new WeakMap();

/** Fills `el` with the explanation `name` for the live state. */
export function explain(el, name, state, live, { rule = true } = {}) {
  const t = TEXT[name](state, live);
  const m = html`<h3>${t.title}</h3>${t.body}${t.rule && rule ? html`<div class="rule">${t.rule}</div>` : ''}`;
  if (shown.get(el) !== m.text) {
    render(el, m);
    shown.set(el, m.text);
  }
}

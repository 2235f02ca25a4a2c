// The named divergences on the α axis (paper Appendix A).
export const NAMED = [[-1, 'Neyman χ²'], [0, 'reverse KL'], [0.5, 'Hellinger'], [1, 'KL'], [2, 'Pearson χ²']];

/** The α values the [ and ] keys snap to: the named divergences and ±10, ±50. */
export const SNAP = [-50, -10, -1, 0, 0.5, 1, 2, 10, 50];

/** The α slider's positions: steps of 0.1 on [−3, 4], whole numbers out to
 * ±10, then ±15, ±20, ±30, ±40, ±50, ±75, ±100 — so a drag lands on ±10 and
 * ±50 and an arrow press moves by a visible amount. */
export const ALPHA_STOPS = [
  -100, -75, -50, -40, -30, -20, -15, -10, -9, -8, -7, -6, -5, -4,
  ...Array.from({ length: 71 }, (_, i) => Math.round((-3 + i * 0.1) * 10) / 10),
  5, 6, 7, 8, 9, 10, 15, 20, 30, 40, 50, 75, 100,
];

/** The named divergence at α ('' for the others). A policy's regime is the
 * solver's to name (src/bandit/mod.rs `regime`), never guessed from α. */
export function alphaName(a) {
  return NAMED.find(([x]) => x === a)?.[1] ?? '';
}

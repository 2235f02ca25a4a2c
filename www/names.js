// The named divergences on the α axis (paper Appendix A).
export const NAMED = [[-1, 'Neyman χ²'], [0, 'reverse KL'], [0.5, 'Hellinger'], [1, 'KL'], [2, 'Pearson χ²']];

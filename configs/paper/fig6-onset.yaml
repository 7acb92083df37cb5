# Fig. 6 near onset: FF and PF at slack 0.3 just above their folds (FF 11.99, PF 9.19 N/m at
# N = 50): how the frequency behaves as F -> F_cr+.
study: frequency
description: "Fig. 6 near onset: FF / PF slack 0.3, F just above the fold"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: 0.3
  drag: morrison
  F: [9.2, 9.25, 9.35, 9.6, 10.0, 10.8, 12.0, 12.05, 12.15, 12.4, 12.8, 13.6]
solver: {n_elements: 50, dt: 0.01, t_end: 40.0, t_max: 200.0}
output: {path: fig6-onset.h5, save_dt: 0.02}

# Fig. 4: energy exchange and figure-8 trajectories, PF (P->F), slack 0.3, F just above onset.
# The onset is a fold of the static branch at F_cr = 9.19 N/m (N = 50, linear; bisection 9.16);
# "F = F_cr" is taken as 9.3 N/m (1.2 % above the fold, where the rod flaps).
study: simulate
description: "paper Fig. 4: energies E_B, E_K, W_F, D and point trajectories, PF slack 0.3, F at onset"
sweep:
  bc: PF
  direction: towards-fixed
  slack: 0.3
  drag: morrison
  F: 9.3
solver: {n_elements: 50, dt: 0.01, t_end: 80.0}
output: {path: fig4.h5, save_dt: 0.02, points: [0.25, 0.5, 0.75]}

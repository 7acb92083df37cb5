# PF with F->P at slack 0.5 past the fold of its static branch (12.57 N/m linear, 12.52 bisection):
# does the rod flap, or settle on another static state? Long runs (200 s) from the F = 0 base
# state plus the kick, as the bisection does.
study: simulate
description: "PF F->P slack 0.5 above the fold: flapping or a new static state?"
sweep:
  bc: PF
  direction: away-from-fixed
  slack: 0.5
  drag: morrison
  F: [12.6, 15.0, 20.0, 40.0]
solver: {n_elements: 50, dt: 0.01, t_end: 200.0}
output: {path: fig3-reverse-sim.h5, save_dt: 0.05, points: [0.25, 0.5, 0.75]}

# Claim: PF flaps only when the force points from the pin to the clamp. Here the reverse
# direction (F->P = away-from-fixed), both methods, searched up to 40 N/m.
# seed: linear: each bisection brackets the linear onset of its own point, a few rtol wide, and
# the runs (integrations from the F = 0 base state) verify or move it (docs/accuracy.md)
study: critical
description: "PF with F->P follower force: is there an onset up to 40 N/m?"
sweep:
  bc: PF
  direction: away-from-fixed
  slack: [0.05, 0.3, 0.5]
  drag: morrison
  method: [linear, bisection]
force: {bracket: [0.5, 40.0], rtol: 0.005, F_max: 40.0, seed: linear}
solver: {n_elements: 50, dt: 0.01, t_end: 40.0, t_max: 320.0}
output: {path: fig5a-reverse.h5}

# Fig. 5a: F_cr against slack 0.05 .. 0.5 for FF and PF (P->F), Morrison drag, by linear
# stability and by bisection over time integrations (the paper's method: every run starts from
# the F = 0 base state with F switched on at t = 0, force.start: rest; docs/accuracy.md). E_B0 (Fig. 5b) is a
# column of the same table.
# seed: linear: each bisection brackets the linear onset of its own point, a few rtol wide, and
# the runs (integrations from the F = 0 base state) verify or move it (docs/accuracy.md)
study: critical
description: "paper Fig. 5a: F_cr vs slack, FF and PF, [M], both methods"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: {start: 0.05, stop: 0.5, num: 10}
  drag: morrison
  method: [linear, bisection]
force: {bracket: [0.5, 40.0], rtol: 0.005, F_max: 60.0, start: rest, seed: linear}
solver: {n_elements: 50, dt: 0.01, t_end: 40.0, t_max: 320.0}
output: {path: fig5a.h5}

# Fig. 5a, claim (iii): F_cr for no drag and Stokes-like drag [S] (to compare with fig5a.yaml's
# Morrison values), both methods, three slacks; bisection rows report both protocols (F_rest:
# from the F = 0 base state, F_static: from the static state under F; docs/paper.md claim (iii)).
# seed: linear: each bisection brackets the linear onset of its own point, a few rtol wide, and
# the runs (integrations from the F = 0 base state) verify or move it (docs/accuracy.md)
study: critical
description: "paper Fig. 5a claim (iii): F_cr with none / [S] drag, FF and PF"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: [0.05, 0.3, 0.5]
  drag: [none, stokes]
  method: [linear, bisection]
force: {bracket: [0.5, 40.0], rtol: 0.005, F_max: 60.0, start: [rest, static], seed: linear}
solver: {n_elements: 50, dt: 0.01, t_end: 40.0, t_max: 320.0}
output: {path: fig5a-drag.h5}

# Fig. 5a with error bars: the linear F_cr of FF and PF (P->F) at N/2, N, 2N (N = 50),
# Richardson-extrapolated, with F_cr_err and the measured order (docs/accuracy.md).
study: critical
description: "Fig. 5a, linear F_cr with Richardson error bars"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: {start: 0.05, stop: 0.5, num: 10}
  drag: morrison
  method: linear
force: {bracket: [0.5, 40.0], rtol: 0.005, F_max: 60.0}
solver: {n_elements: 50, refine: richardson}
output: {path: fig5a-refined.h5}

# Fig. 5b: bending energy E_B of the base state against slack, FF and PF (N = 200; fig5a.h5
# also carries E_B0 at N = 50).
study: basestate
description: "paper Fig. 5b: base-state E_B vs slack, FF and PF"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: {start: 0.05, stop: 0.5, num: 10}
  drag: morrison
  F: 0.0
solver: {n_elements: 200}
output: {path: fig5b.h5}

# Fig. 1: buckled base states of FF and PF rods for several L_ee/L (shapes, tension f_3 along s).
study: basestate
description: "paper Fig. 1: FF and PF base shapes and tension for L_ee/L = 0.95 .. 0.5"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: [0.05, 0.1, 0.2, 0.3, 0.4, 0.5]
  drag: morrison
  F: 0.0
solver: {n_elements: 200}
output: {path: fig1.h5}

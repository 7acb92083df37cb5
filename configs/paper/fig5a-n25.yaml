# Resolution study for Fig. 5a: N = 25 and the linear method (cheap), all slacks.
study: critical
description: "Fig. 5a resolution check: N = 25, linear"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: {start: 0.05, stop: 0.5, num: 10}
  drag: morrison
  method: linear
force: {bracket: [0.5, 40.0], rtol: 0.005, F_max: 60.0}
solver: {n_elements: 25}
output: {path: fig5a-n25.h5}

# Fig. 6 resolution check far above onset: N = 200.
study: frequency
description: "Fig. 6 resolution check: N = 200"
sweep:
  bc: [cantilever, PF]
  direction: towards-fixed
  slack: 0.3
  drag: morrison
  F: [100.0, 300.0]
solver: {n_elements: 200, dt: 0.0025, t_end: 40.0, t_max: 120.0}
output: {path: fig6-n200.h5, save_dt: 0.005}

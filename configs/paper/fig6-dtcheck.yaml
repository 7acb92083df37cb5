# Fig. 6 time-step check: the largest force with dt halved (0.00125 s), to compare with fig6.h5
# and fig6-cantilever.h5 at F = 300 N/m.
study: frequency
description: "Fig. 6 dt check: F = 300 N/m, dt = 0.00125 s"
sweep:
  bc: [cantilever, FF, PF]
  direction: towards-fixed
  slack: 0.3
  drag: morrison
  F: 300.0
solver: {n_elements: 50, dt: 0.00125, t_end: 40.0, t_max: 120.0}
output: {path: fig6-dtcheck.h5, save_dt: 0.0025}

# Fig. 6 resolution check far above onset: N = 100 (fig6 files use N = 50). The bending length
# (EI/F)^(1/3) is 0.46 m at 300 N/m, i.e. ~3 segments of L/50.
study: frequency
description: "Fig. 6 resolution check: N = 100"
sweep:
  bc: [cantilever, PF]
  direction: towards-fixed
  slack: 0.3
  drag: morrison
  F: [50.0, 100.0, 200.0, 300.0]
solver: {n_elements: 100, dt: 0.0025, t_end: 40.0, t_max: 120.0}
output: {path: fig6-n100.h5, save_dt: 0.005}

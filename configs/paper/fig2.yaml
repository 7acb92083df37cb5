# Fig. 2: shapes over one period at F = 20 N/m, Morrison drag, for FF, PF (slack 0.3) and the
# cantilever. The plot overlays ~8 centreline snapshots of the last full period.
study: simulate
description: "paper Fig. 2: shapes over one period, F = 20 N/m, [M], FF / PF (slack 0.3) / cantilever"
sweep:
  bc: [cantilever, FF, PF]
  direction: towards-fixed
  slack: 0.3
  drag: morrison
  F: 20.0
solver: {n_elements: 50, dt: 0.005, t_end: 40.0}
output: {path: fig2.h5, save_dt: 0.01, points: [0.25, 0.5, 0.75]}

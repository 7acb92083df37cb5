# Fig. 6, far above onset: FF and PF at three slacks, F = 50 .. 300 N/m, Morrison drag.
# dt = 0.0025 s is >= 90 steps per period at 300 N/m (fig6-dtcheck.yaml halves it);
# save_dt = 0.005 s resolves each cycle (>= 45 samples; the steady-state test compares
# per-cycle ranges to 1 %, which a coarser save_dt fails by sampling alone).
study: frequency
description: "paper Fig. 6: frequency vs F far above onset, FF and PF, slack 0.1 / 0.3 / 0.5, [M]"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: [0.1, 0.3, 0.5]
  drag: morrison
  F: [50.0, 63.0, 80.0, 100.0, 130.0, 160.0, 200.0, 250.0, 300.0]
solver: {n_elements: 50, dt: 0.0025, t_end: 40.0, t_max: 120.0}
output: {path: fig6-high.h5, save_dt: 0.005}

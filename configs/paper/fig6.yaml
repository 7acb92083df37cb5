# Fig. 6: flapping frequency against F (log-log), FF and PF at three slacks, Morrison drag,
# from just below the onsets (8 N/m) to 40 N/m (fig6-high.yaml: 50 .. 300 N/m). dt = 0.005 s is
# >= 180 steps per period here; save_dt resolves each cycle (>= 90 samples).
study: frequency
description: "paper Fig. 6: frequency vs F, FF and PF, slack 0.1 / 0.3 / 0.5, [M]"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: [0.1, 0.3, 0.5]
  drag: morrison
  F: [8.0, 9.5, 11.0, 12.5, 14.0, 16.0, 20.0, 25.0, 32.0, 40.0]
solver: {n_elements: 50, dt: 0.005, t_end: 40.0, t_max: 120.0}
output: {path: fig6.h5, save_dt: 0.01}

# Fig. 6: the cantilever's frequency curve (onset 2.29 N/m with [M]).
study: frequency
description: "paper Fig. 6: cantilever frequency vs F, [M]"
sweep:
  bc: cantilever
  direction: towards-fixed
  drag: morrison
  F: [2.4, 2.7, 3.2, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 32.0, 40.0, 50.0, 63.0, 80.0, 100.0, 130.0, 160.0, 200.0, 250.0, 300.0]
solver: {n_elements: 50, dt: 0.0025, t_end: 40.0, t_max: 120.0}
output: {path: fig6-cantilever.h5, save_dt: 0.005}

# Fig. 5a caption: the stress-free cantilever's F_cr (paper: F_cr L^3/(4 pi^2 EI) = 0.0916),
# for each drag law, both methods.
study: critical
description: "paper Fig. 5a caption: cantilever F_cr, none / [S] / [M]"
sweep:
  bc: cantilever
  direction: towards-fixed
  drag: [none, stokes, morrison]
  method: [linear, bisection]
force: {bracket: [0.5, 8.0], rtol: 0.005, F_max: 20.0}
solver: {n_elements: 50, dt: 0.01, t_end: 40.0, t_max: 320.0}
output: {path: fig5a-cantilever.h5}

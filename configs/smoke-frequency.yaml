# CI smoke sweep: flapping frequency of the cantilever and of FF / PF at slack 0.3, F = 20 N/m,
# Morrison drag. Seconds on 2 cores.
study: frequency
sweep:
  bc: [cantilever, FF, PF]
  slack: 0.3
  drag: morrison
  F: 20.0
solver: {n_elements: 30, t_end: 40.0, t_max: 80.0}

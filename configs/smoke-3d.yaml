# Smoke sweep of the 3D checks: planar flapping of the cantilever and of FF at slack 0.3 under
# F = 20 N/m with Morrison drag, each checked against out-of-plane perturbations (model: auto)
# and rerun in 3D where the check fails. About a minute on 2 cores.
study: frequency
model: auto
sweep:
  bc: [cantilever, FF]
  slack: 0.3
  drag: morrison
  F: 20.0
solver: {n_elements: 20, t_end: 40.0, t_max: 120.0}

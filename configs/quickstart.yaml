# Quick start: the critical follower force of the paper's FF and PF rods at two slacks,
# by linear stability, with Morrison drag. Runs in well under a minute on 2 cores.
study: critical
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: [0.1, 0.3]
  drag: morrison
  method: linear
force:
  bracket: [0.5, 30.0]
  F_max: 30.0
solver:
  n_elements: 50
output:
  path: quickstart.h5

# Onset type of FF / PF (P->F): after the bisection, sweep the force downwards from F_cr on the
# flapping state to find F_off, the lowest force at which flapping persists (hysteresis when
# F_off < F_cr). Slack 0.3, [M].
# seed: linear: each bisection brackets the linear onset of its own point, a few rtol wide, and
# the runs (integrations from the F = 0 base state) verify or move it (docs/accuracy.md)
study: critical
description: "FF / PF slack 0.3: downward sweep for F_off (hysteresis of the fold onset)"
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: 0.3
  drag: morrison
  method: bisection
force: {bracket: [0.5, 40.0], rtol: 0.005, F_max: 60.0, downward: true, start: [rest, static], seed: linear}
solver: {n_elements: 50, dt: 0.01, t_end: 40.0, t_max: 320.0}
output: {path: fig5a-hysteresis.h5}

# quick variant of ../fig5a.yaml
# seed: linear: each bisection brackets the linear onset of its own point, a few rtol wide, and
# the runs (integrations from the F = 0 base state) verify or move it (docs/accuracy.md)
study: critical
sweep: {bc: [FF, PF], direction: towards-fixed, slack: [0.05, 0.3, 0.5], drag: morrison, method: [linear, bisection]}
force: {bracket: [0.5, 40.0], rtol: 0.01, F_max: 60.0, seed: linear}
solver: {n_elements: 30, dt: 0.01, t_end: 40.0, t_max: 320.0}
output: {path: fig5a.h5}

# quick variant of ../fig5a-reverse.yaml (linear method only)
# seed: linear: each bisection brackets the linear onset of its own point, a few rtol wide, and
# the runs (integrations from the F = 0 base state) verify or move it (docs/accuracy.md)
study: critical
sweep: {bc: PF, direction: away-from-fixed, slack: [0.05, 0.3, 0.5], drag: morrison, method: linear}
force: {bracket: [0.5, 40.0], F_max: 40.0, seed: linear}
solver: {n_elements: 30}
output: {path: fig5a-reverse.h5}

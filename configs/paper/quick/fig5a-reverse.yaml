# quick variant of ../fig5a-reverse.yaml (linear method only)
study: critical
sweep: {bc: PF, direction: away-from-fixed, slack: [0.05, 0.3, 0.5], drag: morrison, method: linear}
force: {bracket: [0.5, 40.0], F_max: 40.0}
solver: {n_elements: 30}
output: {path: fig5a-reverse.h5}

# quick variant of ../fig1.yaml
study: basestate
sweep: {bc: [FF, PF], direction: towards-fixed, slack: [0.1, 0.3, 0.5], drag: morrison, F: 0.0}
solver: {n_elements: 60}
output: {path: fig1.h5}

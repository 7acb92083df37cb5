# quick variant of ../fig5b.yaml
study: basestate
sweep: {bc: [FF, PF], direction: towards-fixed, slack: {start: 0.05, stop: 0.5, num: 10}, drag: morrison, F: 0.0}
solver: {n_elements: 60}
output: {path: fig5b.h5}

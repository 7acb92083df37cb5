# quick variant of ../fig3.yaml
study: basestate
sweep: {bc: PF, direction: away-from-fixed, slack: 0.3, drag: morrison, F: [0.0, 5.0, 10.0, 20.0, 30.0]}
solver: {n_elements: 40}
output: {path: fig3.h5}

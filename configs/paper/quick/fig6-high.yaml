# quick variant of ../fig6-high.yaml
study: frequency
sweep: {bc: [FF, PF], direction: towards-fixed, slack: 0.3, drag: morrison, F: [60.0, 120.0, 240.0]}
solver: {n_elements: 30, dt: 0.0025, t_end: 20.0, t_max: 60.0}
output: {path: fig6-high.h5, save_dt: 0.005}

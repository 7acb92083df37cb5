# quick variant of ../fig6.yaml
study: frequency
sweep: {bc: [FF, PF], direction: towards-fixed, slack: 0.3, drag: morrison, F: [11.0, 14.0, 20.0, 40.0]}
solver: {n_elements: 30, dt: 0.005, t_end: 30.0, t_max: 60.0}
output: {path: fig6.h5, save_dt: 0.01}

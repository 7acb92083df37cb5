# quick variant of ../fig2.yaml
study: simulate
sweep: {bc: [cantilever, FF, PF], direction: towards-fixed, slack: 0.3, drag: morrison, F: 20.0}
solver: {n_elements: 30, dt: 0.01, t_end: 20.0}
output: {path: fig2.h5, save_dt: 0.01, points: [0.25, 0.5, 0.75]}

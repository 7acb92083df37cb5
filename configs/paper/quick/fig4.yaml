# quick variant of ../fig4.yaml (N = 30: the fold sits at a slightly different F, so 9.4 N/m)
study: simulate
sweep: {bc: PF, direction: towards-fixed, slack: 0.3, drag: morrison, F: 9.4}
solver: {n_elements: 30, dt: 0.01, t_end: 50.0}
output: {path: fig4.h5, save_dt: 0.02, points: [0.25, 0.5, 0.75]}

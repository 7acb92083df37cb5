# quick variant of ../fig3-reverse-sim.yaml
study: simulate
sweep: {bc: PF, direction: away-from-fixed, slack: 0.5, drag: morrison, F: [15.0, 40.0]}
solver: {n_elements: 30, dt: 0.01, t_end: 60.0}
output: {path: fig3-reverse-sim.h5, save_dt: 0.05, points: [0.25, 0.5, 0.75]}

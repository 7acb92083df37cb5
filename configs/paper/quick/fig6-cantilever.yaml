# quick variant of ../fig6-cantilever.yaml
study: frequency
sweep: {bc: cantilever, direction: towards-fixed, drag: morrison, F: [3.0, 6.0, 20.0, 60.0, 120.0, 240.0]}
solver: {n_elements: 30, dt: 0.0025, t_end: 20.0, t_max: 60.0}
output: {path: fig6-cantilever.h5, save_dt: 0.005}

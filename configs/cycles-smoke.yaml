# CI smoke: the flapping branch of FF slack 0.3 with Morrison drag at a coarse resolution, a few
# continuation points each way from 5 % above the linear onset (docs/cycles.md).
study: cycles
sweep: {bc: FF, slack: 0.3, drag: morrison}
solver: {n_elements: 16, dt: 0.02}
continuation: {max_points: 4, ds: 0.1, t_settle: 40.0, F_max: 30.0}

# The flapping branches of FF and PF (P->F) at slack 0.3 with Morrison drag: stable cycles from
# 5 % above the fold of the static branch down to where flapping stops (F_off), then the
# unstable branch (docs/cycles.md, bifurcation diagrams).
study: cycles
description: "FF / PF slack 0.3 [M]: periodic-orbit branches, Floquet stability, F_off"
sweep: {bc: [FF, PF], direction: towards-fixed, slack: 0.3, drag: morrison}
solver: {n_elements: 50, dt: 0.01}
continuation: {max_points: 40, ds: 0.1, t_settle: 60.0, F_max: 14.0, T_max_factor: 2.5}
output: {path: cycles-ff-pf.h5}

# The cantilever's flapping branch with linear ([S], Table 1 literal) drag from its Hopf point
# (F L^3/EI = 52.0, F = 2.97 N/m), and the undamped / Morrison cases (docs/cycles.md).
study: cycles
description: "cantilever: branch from the Hopf point, [S] / [M] / none"
sweep: {bc: cantilever, drag: [stokes, morrison, none]}
solver: {n_elements: 30, dt: 0.01}
continuation: {max_points: 30, ds: 0.05, t_settle: 200.0, F_max: 10.0, start_margin: 0.1}
output: {path: cycles-cantilever.h5}

# quick variant of ../fig5a-cantilever.yaml
study: critical
sweep: {bc: cantilever, direction: towards-fixed, drag: [none, stokes, morrison], method: linear}
force: {bracket: [0.5, 8.0], F_max: 20.0}
solver: {n_elements: 30}
output: {path: fig5a-cantilever.h5}

# docs/3d.md, question 1: which motion a round cantilever selects just above its onset (a double
# Hopf: the in-plane and out-of-plane pairs cross together), per drag law. Onsets: none and [M]
# at the undamped Leipholz load 2.29 N/m, [S] at the damped one 2.97 N/m.
study: frequency
model: auto
sweep:
  bc: cantilever
  drag: [none, stokes, morrison]
  F: [2.5, 3.3, 5.0]
solver: {n_elements: 20, t_end: 40.0, t_max: 200.0}

# docs/3d.md, question 1b: the cantilever with I1 / I2 = 0.8 (I2 = Table 1's I is the in-plane
# axis, I1 the out-of-plane one): which motion is selected above onset.
study: frequency
model: auto
rod: {I1: 3.3920000000000003e-10}
sweep:
  bc: cantilever
  drag: [stokes, morrison]
  F: [3.3, 5.0]
solver: {n_elements: 20, t_end: 40.0, t_max: 200.0}

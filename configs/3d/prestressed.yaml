# docs/3d.md, question 2: is the planar flapping of FF and PF (P->F, spherical pin) stable to
# out-of-plane perturbations along the Fig. 6 force range, and what replaces it where not.
study: frequency
model: auto
sweep:
  bc: [FF, PF]
  direction: towards-fixed
  slack: [0.1, 0.3, 0.5]
  drag: morrison
  F: [15.0, 30.0, 60.0]
solver: {n_elements: 20, t_end: 40.0, t_max: 200.0}

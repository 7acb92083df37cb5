# docs/3d.md, question 2b: PF (P->F) with the pin read as a hinge (rotation about the normal of
# the base state's plane only) instead of a spherical joint.
study: frequency
model: auto
ends: {pin: hinge}
sweep:
  bc: PF
  direction: towards-fixed
  slack: [0.1, 0.3, 0.5]
  drag: morrison
  F: [15.0, 30.0, 60.0]
solver: {n_elements: 20, t_end: 40.0, t_max: 200.0}

# docs/3d.md, question 3: the onset of a 3D rod: the in-plane fold of the static branch against
# its first out-of-plane loss of stability, PF (P->F) with the pin read as a hinge.
study: critical
model: auto
ends: {pin: hinge}
sweep:
  bc: PF
  direction: towards-fixed
  slack: [0.1, 0.3, 0.5]
  drag: morrison
  method: linear
force: {F_max: 60.0, bracket: [0.5, 30.0]}
solver: {n_elements: 40}

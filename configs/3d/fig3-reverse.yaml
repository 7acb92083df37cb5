# docs/3d.md, question 4: do the static shapes of PF pushed F->P (Fig. 3) stay planar?
study: basestate
model: auto
sweep: {bc: PF, direction: away-from-fixed, slack: 0.3, drag: morrison, F: [0.0, 5.0, 10.0, 20.0, 30.0]}
solver: {n_elements: 40}

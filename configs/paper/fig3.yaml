# Fig. 3: PF static shapes for increasing F when the follower force points from the fixed end
# (clamp, s = 0) to the pin (F->P = away-from-fixed); slack 0.3.
study: basestate
description: "paper Fig. 3: PF static equilibria under F->P follower force, slack 0.3"
sweep:
  bc: PF
  direction: away-from-fixed
  slack: 0.3
  drag: morrison
  F: [0.0, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0]
solver: {n_elements: 100}
output: {path: fig3.h5}

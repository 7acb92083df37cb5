# CI smoke sweep: the Leipholz column (no drag) and its damped version ([S], Table 1 literal),
# by linear stability and by bisection over time integrations. Seconds on 2 cores.
study: critical
sweep:
  bc: cantilever
  drag: [none, stokes]
  method: [linear, bisection]
force: {bracket: [1.0, 8.0], F_max: 20.0}
solver: {n_elements: 30}

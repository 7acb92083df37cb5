"""The numerical resolution of a run, apart from the physics of the scene (so one scene can be
solved at several resolutions). No numba here: the study-file schema takes its defaults from
:class:`Solver`, which is therefore their one home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rodsweep.limits import MAX_HALVINGS_MAX, N_MIN, RHO_INF_MAX, RHO_INF_MIN


@dataclass(frozen=True)
class Solver:
    """Numerical resolution.

    n_elements: segments N (>= 2); dt: time step, s (> 0); rho_inf: spectral radius at infinite
    frequency of generalized-alpha, in [0, 1] (1: no numerical damping, 0: asymptotic
    annihilation); newton_tol: increment tolerance (positions / L, angles in rad; the chord
    iteration of both kernels also stops when its estimated error is below 0.1 newton_tol);
    max_newton: iterations per step; max_halvings: a failed step is retried as up to
    2**max_halvings sub-steps before the run stops with a failure status.
    """

    n_elements: int = 50
    dt: float = 0.01
    rho_inf: float = 0.8
    newton_tol: float = 1e-9
    max_newton: int = 12
    max_halvings: int = 4

    def __post_init__(self):
        if not (isinstance(self.n_elements, (int, np.integer)) and self.n_elements >= N_MIN):
            raise ValueError(f"n_elements must be an integer >= {N_MIN} (got {self.n_elements!r})")
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be a finite time step > 0 s (got {self.dt!r})")
        if not (RHO_INF_MIN <= self.rho_inf <= RHO_INF_MAX):
            raise ValueError(f"rho_inf must lie in [{RHO_INF_MIN:g}, {RHO_INF_MAX:g}] "
                             f"(got {self.rho_inf!r})")
        if not (self.newton_tol > 0):
            raise ValueError(f"newton_tol must be > 0 (got {self.newton_tol!r})")
        if not (int(self.max_newton) >= 1):
            raise ValueError(f"max_newton must be an integer >= 1 (got {self.max_newton!r})")
        if not (0 <= int(self.max_halvings) <= MAX_HALVINGS_MAX):
            raise ValueError(f"max_halvings must be an integer in [0, {MAX_HALVINGS_MAX}] "
                             f"(got {self.max_halvings!r})")

"""The 3D rod behind the planar front door: base states, static states under F, integration and
the linear spectrum of :mod:`rodsweep.model.rod3d`, from the same :class:`Scene` and
:class:`Solver` as the planar model.

The scene carries what only the 3D model reads: ``rod.I1``, ``rod.I2`` (None: the round rod's I),
the pin of a pinned end (``End.pin``: spherical | hinge) and the kick's direction
(``Perturbation.direction``). The planar base states are built by the planar continuation (the
buckled states are planar) and re-solved on the 3D discretization, whose planar equilibria differ
from rod2d's by O(h^2) (discrete Darboux vector (2/h) sin(dtheta/2) against dtheta/h).
"""

from __future__ import annotations

import numpy as np

from rodsweep.model import rod3d as R3
from rodsweep.model.scene import Scene
from rodsweep.model.solver import Solver
from rodsweep.solve.branches import state_at_force
from rodsweep.solve.statics import BaseStateError, base_state


def kw3d(scene: Scene) -> dict:
    """Keyword arguments of :mod:`rodsweep.model.rod3d` functions for ``scene``."""
    pinned = [e for e in (scene.end0, scene.endL) if e.kind == "pinned"]
    return {"I1": scene.rod.I1, "I2": scene.rod.I2,
            "pin": pinned[0].pin if pinned else "spherical",
            "pert_direction": scene.perturbation.vector}


def lift(scene: Scene, u2d: np.ndarray, F: float | None = None, *, tol: float = 1e-11,
         max_it: int = 30) -> np.ndarray:
    """The 3D model's planar static state next to the rod2d state ``u2d`` at force ``F``
    (default scene.F): embedded, then Newton on the in-plane block of the 3D residual with the
    out-of-plane unknowns held at 0 (:func:`rodsweep.model.rod3d.newton_static3d`, planar).
    The reflection z -> -z makes the out-of-plane residual vanish identically at planar
    states, and the in-plane block has no symmetry mode (the 3D static Jacobian of a round FF
    or PF rod is singular: the state can turn about the chord)."""
    N = (u2d.shape[0] - 2) // 5
    u, ok, _ = R3.newton_static3d(scene, R3.embed_planar(u2d, N), tol=tol, max_it=max_it, F=F,
                                  planar=True, **kw3d(scene))
    if ok:
        return u
    raise BaseStateError("the planar state did not converge on the 3D discretization")


def base_state3d(scene: Scene, n_elements: int) -> np.ndarray:
    """The F = 0 base state (buckled or straight) on the 3D discretization."""
    return lift(scene, base_state(scene, n_elements).u, F=0.0)


def start_state3d(scene: Scene, n_elements: int) -> tuple[np.ndarray, str]:
    """(u, start): the 3D static state under ``scene.F`` where the planar branch reaches it
    ("base-under-F"), else the F = 0 base state ("base-at-F0")."""
    eq = base_state(scene, n_elements)
    u = state_at_force(scene, eq.u, scene.F)
    if u is None:
        return lift(scene, eq.u, F=0.0), "base-at-F0"
    return lift(scene, u), "base-under-F"


def integrate3d(scene: Scene, state: R3.State3D, *, solver: Solver, t_end: float,
                save_dt: float = 0.05, init: bool = True) -> R3.Trajectory3D:
    """Integrate ``scene`` in 3D from ``state`` to ``t_end`` with the planar model's
    :class:`Solver` (same generalized-alpha parameters, Newton controls and retries)."""
    return R3.integrate3d(scene, state, n_elements=solver.n_elements, dt=solver.dt,
                          rho_inf=solver.rho_inf, t_end=t_end, save_dt=save_dt,
                          newton_tol=solver.newton_tol, max_newton=solver.max_newton,
                          max_halvings=solver.max_halvings, init=init, **kw3d(scene))


def spectrum3d(scene: Scene, u3: np.ndarray) -> R3.Spectrum3D:
    """All eigenvalues of the 3D linearization about the static state ``u3``."""
    return R3.spectrum3d(scene, u3, **kw3d(scene))


def planar_blocks(scene: Scene, u3: np.ndarray) -> tuple[R3.Spectrum3D, R3.Spectrum3D]:
    """(in-plane, out-of-plane) spectra of the 3D linearization about a planar state."""
    return R3.planar_spectra3d(scene, u3, **kw3d(scene))


def material_point(traj: R3.Trajectory3D, s_frac: float) -> np.ndarray:
    """Path (n_save, 3), m, of the material point at s = s_frac L (linear between nodes)."""
    r = traj.r
    N = r.shape[1] - 1
    x = s_frac * N
    j = min(int(x), N - 1)
    w = x - j
    return (1 - w) * r[:, j] + w * r[:, j + 1]

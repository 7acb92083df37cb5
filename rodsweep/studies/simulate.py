"""The ``simulate`` study: one time integration per point, from the base state under F (or at
F = 0 where the static branch has folded) plus the perturbation, with its whole trajectory.
``model: 3d`` (and ``auto``: a single trajectory has no planar shortcut) integrates the 3D rod and
stores the node positions r (3 components) and the twist along s."""

from __future__ import annotations

import numpy as np

from rodsweep.model.state import rest_state
from rodsweep.schema import StudyFile
from rodsweep.solve.branches import state_at_force
from rodsweep.solve.integrate import integrate
from rodsweep.solve.model3d import material_point, start_state3d
from rodsweep.solve.statics import base_state
from rodsweep.studies._scene import scene_for
from rodsweep.studies._three_d import seeded

COLUMNS = (
    ("t_end", "f8", "s", "time integrated"),
    ("steps", "i8", "1", "time steps"),
    ("newton_iterations", "i8", "1", "Newton iterations in all"),
    ("retried_steps", "i8", "1", "steps retried with sub-steps"),
    ("energy_residual", "f8", "J", "E_B + E_K - E(0) - (W_F - D + W_pert) at the end"),
    ("W_F_end", "f8", "J", "work of the follower force at the end"),
    ("start", "str", "", "base-under-F | base-at-F0"),
)
UNITS = {"t": "s", "E_B": "J", "E_K": "J", "W_F": "J", "D": "J", "W_pert": "J", "x": "m",
         "y": "m", "theta": "rad", "tension": "N", "points": "m"}
UNITS_3D = {"t": "s", "E_B": "J", "E_K": "J", "W_F": "J", "D": "J", "W_pert": "J", "x": "m",
            "y": "m", "z": "m", "twist": "rad", "points": "m"}


def _run_3d(scene, study: StudyFile) -> dict:
    solver = study.solver.build()
    u3, start = start_state3d(scene, solver.n_elements)
    tr = integrate(scene, seeded(scene, u3), solver=solver, t_end=study.solver.t_end,
                   save_dt=study.output.save_dt)
    if not tr.ok:
        raise RuntimeError(tr.message)
    points = np.stack([material_point(tr, s) for s in study.output.points], axis=1)
    arrays = {"t": tr.t, "E_B": tr.E_B, "E_K": tr.E_K, "W_F": tr.W_F, "D": tr.D,
              "W_pert": tr.W_pert, "x": tr.r[..., 0], "y": tr.r[..., 1], "z": tr.r[..., 2],
              "twist": tr.twist, "points": points}
    return {"t_end": float(tr.t[-1]), "steps": tr.steps, "newton_iterations": tr.newton_iterations,
            "retried_steps": tr.retried_steps, "energy_residual": float(tr.energy_residual[-1]),
            "W_F_end": float(tr.W_F[-1]), "start": start, "_arrays": arrays, "_units": UNITS_3D}


def run_point(point: dict, study: StudyFile) -> dict:
    """One run to ``solver.t_end``. Arrays t, E_B, E_K, W_F, D, W_pert, x, y, theta, tension,
    points (see :class:`rodsweep.solve.integrate.Trajectory`)."""
    scene = scene_for(point, study)
    if study.model != "planar":
        return _run_3d(scene, study)
    solver = study.solver.build()
    eq = base_state(scene, solver.n_elements)
    u = state_at_force(scene, eq.u, scene.F)
    start = "base-under-F" if u is not None else "base-at-F0"
    tr = integrate(scene, rest_state(eq.u if u is None else u), solver=solver,
                   t_end=study.solver.t_end, save_dt=study.output.save_dt,
                   s_points=tuple(study.output.points))
    if not tr.ok:
        raise RuntimeError(tr.message)
    return {"t_end": float(tr.t[-1]), "steps": tr.steps, "newton_iterations": tr.newton_iterations,
            "retried_steps": tr.retried_steps, "energy_residual": float(tr.energy_residual[-1]),
            "W_F_end": float(tr.W_F[-1]), "start": start,
            "_arrays": {k: getattr(tr, k) for k in UNITS}, "_units": UNITS}

"""The ``simulate`` study: one time integration per point, from the base state under F (or at
F = 0 where the static branch has folded) plus the perturbation, with its whole trajectory."""

from __future__ import annotations

from rodsweep.model.state import rest_state
from rodsweep.schema import StudyFile
from rodsweep.solve.branches import state_at_force
from rodsweep.solve.integrate import integrate
from rodsweep.solve.statics import base_state
from rodsweep.studies._scene import scene_for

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


def run_point(point: dict, study: StudyFile) -> dict:
    """One run to ``solver.t_end``. Arrays t, E_B, E_K, W_F, D, W_pert, x, y, theta, tension,
    points (see :class:`rodsweep.solve.integrate.Trajectory`)."""
    scene = scene_for(point, study)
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

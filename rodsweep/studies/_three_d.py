"""What the studies do with ``model: 3d`` and ``model: auto`` (physics.md section 8; docs/3d.md).

* ``3d``: the point runs on the 3D rod from the 3D static state under F (or the F = 0 base state
  where the planar branch has folded), kicked by the perturbation along its ``direction``.
* ``auto``: the point runs on the planar rod; its answer is then checked against out-of-plane
  perturbations with the 3D model (static states: the out-of-plane block of the spectrum; cycles:
  the out-of-plane Floquet multipliers). Where the check fails, the point is rerun in 3D from the
  planar state plus an out-of-plane kick, and the row reports the 3D attractor.

Columns added to the frequency table (:data:`FREQUENCY_COLUMNS`) and to the critical table
(:data:`CRITICAL_COLUMNS`).
"""

from __future__ import annotations

import math

import numpy as np

from rodsweep.model import rod3d as R3
from rodsweep.model.scene import Perturbation, Scene
from rodsweep.model.solver import Solver
from rodsweep.schema import StudyFile
from rodsweep.solve.model3d import start_state3d
from rodsweep.solve.motion3d import measure3d
from rodsweep.solve.planarity import embed_state, oop_floquet, oop_onset

FREQUENCY_COLUMNS = (
    ("model_used", "str", "", "planar | 3d: the model whose motion the row reports"),
    ("planar_stable", "i8", "1", "planar flapping stable to out-of-plane perturbations: 1 yes, "
                                 "0 no, -1 not checked (model: planar)"),
    ("oop_multiplier_max", "f8", "1", "largest out-of-plane Floquet multiplier of the planar cycle"),
    ("motion", "str", "", "3D steady state: static | planar-flapping | whirling | periodic-3d | "
                          "quasi-periodic | chaotic ('' for the planar model)"),
    ("frequency2_hz", "f8", "Hz", "second, independent frequency (quasi-periodic motion)"),
    ("z_amplitude", "f8", "m", "out-of-plane half range of the point s = 0.75 L (3D runs)"),
    ("frequency_planar_hz", "f8", "Hz", "the planar model's flapping frequency (model: auto)"),
)
CRITICAL_COLUMNS = (
    ("F_cr_oop", "f8", "N/m", "first force at which the planar static branch is unstable out of "
                              "plane (linear method, model: auto or 3d; NaN: none up to F_searched)"),
    ("onset_oop", "str", "", "kind of the out-of-plane loss: hopf | divergence | none"),
    ("omega_oop", "f8", "rad/s", "angular frequency of the out-of-plane onset (Hopf)"),
    ("F_cr_3d", "f8", "N/m", "the true onset for a 3D rod: min(F_cr, F_cr_oop)"),
)
#: a planar limit cycle whose largest out-of-plane multiplier exceeds this is unstable
#: (the multipliers' discretization error at the default resolution is ~1e-3, docs/3d.md)
MULTIPLIER_TOL = 1e-3


def _kicked(scene: Scene, direction: str) -> Scene:
    p = scene.perturbation
    return scene.with_(perturbation=Perturbation(p.amplitude, p.duration, direction))


def _motion_row(m, scene: Scene) -> dict:
    periodic = m.settled and m.motion in ("planar-flapping", "whirling", "periodic-3d")
    f = m.freq_hz if periodic else float("nan")
    return {"model_used": "3d", "motion": m.motion, "frequency_hz": f,
            "omega": 2 * math.pi * f, "Omega": 2 * math.pi * f * scene.rod.time_scale,
            "frequency2_hz": m.freq2_hz, "amplitude": m.amplitude, "z_amplitude": m.z_amplitude,
            "quality": "periodic" if periodic else (m.motion if m.settled else "not-steady"),
            "P_follower": m.P_follower, "P_drag": m.P_drag, "t_total": m.t_total,
            "power_balance": (m.P_follower - m.P_drag) / m.P_follower if m.P_follower else float("nan")}


def seeded(scene: Scene, u3) -> R3.State3D:
    """A state at rest at ``u3`` whose out-of-plane velocity carries a seed of 1e-9 L/T with
    the shape (s/L)^2. The kick acts along one fixed direction, so a straight cantilever (an
    axisymmetric start) kicked along any direction would move in one plane exactly; the seed
    makes every 3D run see the other directions, deterministically."""
    st = R3.rest_state3d(u3)
    N = R3.n_elements_of(u3)
    nodes, _ = R3._idx(N)
    s = np.arange(N + 1) / N
    st.v[nodes + 2] = 1e-9 * scene.rod.L / scene.rod.time_scale * s**2
    return st


def frequency_3d(scene: Scene, study: StudyFile) -> dict:
    """A frequency row of ``model: 3d``."""
    solver = study.solver.build()
    u3, start = start_state3d(scene, solver.n_elements)
    m = measure3d(scene, seeded(scene, u3), solver=solver, t_end=study.solver.t_end,
                  t_max=study.solver.t_max, save_dt=study.output.save_dt)
    return {**_motion_row(m, scene), "start": start, "planar_stable": -1}


def frequency_auto(scene: Scene, study: StudyFile, planar_final, period: float) -> dict:
    """The out-of-plane check of a planar frequency row (``model: auto``), and the 3D rerun where
    it fails. ``planar_final``: the last planar State of the converged run; ``period`` (s)."""
    solver: Solver = study.solver.build()
    if not (math.isfinite(period) and period > 0) or planar_final is None:
        return {"model_used": "planar", "planar_stable": -1}
    try:
        fl = oop_floquet(scene, planar_final, period, solver=solver, tol=MULTIPLIER_TOL)
    except RuntimeError as exc:   # the planar row stands; its 3D verdict is missing, and says why
        return {"model_used": "planar", "planar_stable": -1, "frequency_planar_hz": 1.0 / period,
                "_log": f"F = {scene.F:g} N/m: out-of-plane check failed: {exc}"}
    row = {"oop_multiplier_max": fl.multiplier_max, "planar_stable": int(fl.stable),
           "model_used": "planar", "motion": "planar-flapping", "frequency_planar_hz": 1.0 / period}
    if fl.stable:
        return row
    kicked = _kicked(scene, "out-of-plane")
    start = embed_state(planar_final)
    start.t = 0.0
    m = measure3d(kicked, start, solver=solver, t_end=study.solver.t_end,
                  t_max=study.solver.t_max, save_dt=study.output.save_dt)
    return {**row, **_motion_row(m, scene)}


def critical_oop(scene: Scene, base_u, study: StudyFile, F_cr: float) -> dict:
    """The out-of-plane onset along the planar static branch (``model: auto`` or ``3d``)."""
    on = oop_onset(scene, base_u, F_max=study.force.F_max)
    F3 = min(F_cr, on.F) if math.isfinite(on.F) and math.isfinite(F_cr) else (
        on.F if math.isfinite(on.F) else F_cr)
    return {"F_cr_oop": on.F, "onset_oop": on.kind, "omega_oop": on.omega, "F_cr_3d": F3}

"""The ``critical`` study: F_cr per end condition, slack, direction and drag, by linear
stability of the static branch (:mod:`rodsweep.solve.stability`) or by bisection over classified
time integrations (:mod:`rodsweep.solve.critical`)."""

from __future__ import annotations

import json

from rodsweep.schema import StudyFile
from rodsweep.solve.critical import bisect_threshold
from rodsweep.solve.stability import onset as linear_onset
from rodsweep.solve.statics import base_state
from rodsweep.studies._scene import scene_for

COLUMNS = (
    ("F_cr", "f8", "N/m", "critical follower force density"),
    ("F_cr_lo", "f8", "N/m", "final bracket, lower end (stable)"),
    ("F_cr_hi", "f8", "N/m", "final bracket, upper end (flapping / unstable)"),
    ("F_cr_norm", "f8", "1", "F_cr L^3 / EI"),
    ("onset", "str", "", "hopf | fold | divergence | none | undecided"),
    ("omega_onset", "f8", "rad/s", "angular frequency at onset (Hopf)"),
    ("Omega_onset", "f8", "1", "omega_onset sqrt(m L^4 / EI)"),
    ("F_searched", "f8", "N/m", "largest force searched"),
    ("F_off", "f8", "N/m", "lowest force at which flapping persisted on the way down"),
    ("F_off_lo", "f8", "N/m", "first force on the way down where flapping stopped"),
    ("n_runs", "i8", "1", "time integrations (bisection) or eigen-solves (linear)"),
    ("linear_drag", "i8", "1", "1 if the linearization contains drag"),
    ("E_B0", "f8", "J", "bending energy of the F = 0 base state"),
    ("evidence", "str", "", "JSON list of the runs: F, verdict, growth rate, amplitude, time"),
)


def run_point(point: dict, study: StudyFile) -> dict:
    """One row (see COLUMNS)."""
    scene = scene_for(point, study, F=0.0)
    solver = study.solver.build()
    force = study.force
    eq = base_state(scene, solver.n_elements)
    Fs, T = scene.rod.force_scale, scene.rod.time_scale
    row = {"E_B0": eq.summary()["E_B"], "F_searched": force.F_max,
           "linear_drag": int(scene.drag == "stokes")}
    if point["method"] == "linear":
        on = linear_onset(scene, eq.u, F_max=force.F_max)
        row.update(F_cr=on.F, F_cr_lo=on.F_lo, F_cr_hi=on.F_hi, onset=on.kind,
                   omega_onset=on.omega, n_runs=on.evaluations, F_searched=on.F_searched)
        row["evidence"] = ("linearization about rest has no drag term (Morrison drag is "
                           "quadratic in the velocity)" if scene.drag == "morrison" else
                           "linearization about rest includes drag" if scene.drag == "stokes"
                           else "no drag")
    else:
        th = bisect_threshold(scene, eq.u, solver=solver, bracket=tuple(force.bracket),
                              rtol=force.rtol, F_max=force.F_max, t_end=study.solver.t_end,
                              t_max=study.solver.t_max, save_dt=study.output.save_dt,
                              downward=force.downward)
        row.update(F_cr=th.F_cr, F_cr_lo=th.F_lo, F_cr_hi=th.F_hi, onset=th.onset,
                   omega_onset=th.omega, n_runs=len(th.runs), F_off=th.F_off, F_off_lo=th.F_off_lo,
                   evidence=json.dumps([r.as_dict() for r in th.runs]))
        if th.status != "ok":
            row["_log"] = f"bisection: {th.status}"
    row["F_cr_norm"] = row["F_cr"] / Fs
    row["Omega_onset"] = row["omega_onset"] * T
    return row

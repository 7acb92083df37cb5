"""The ``cycles`` study: the branch of periodic orbits (flapping) of one scene, by shooting on the
time stepper and pseudo-arclength continuation in F, with Floquet stability
(:mod:`rodsweep.solve.orbits`, docs/cycles.md).

One sweep point (bc, direction, slack, drag) is one branch. Unless ``continuation.F_start`` is
given, the point first finds the onset of the static branch by the linear method
(:func:`rodsweep.solve.stability.onset`), integrates just above it (F_start = (1 +
``start_margin``) F_onset, ``t_settle`` s from the static state under F, or the F = 0 base state
where the branch has folded), shoots the orbit the run settled on and continues it both ways.
The row holds the branch's summary; the per-branch-point table is stored as per-point arrays
(``_arrays``): F, period_s, frequency_hz, amplitude (half peak-to-peak transverse displacement
of s = 0.75 L, m), multiplier_max (largest nontrivial |mu|), trivial_error (|mu_trivial - 1|),
n_unstable, stable (1, 0, or -1 = undetermined: the phase multiplier was not found within 1e-2
of 1), event_code (index into :data:`rodsweep.solve.orbits.EVENTS`) and s
(arclength in the continuation metric).
"""

from __future__ import annotations

import json
import math

import numpy as np

from rodsweep.model.state import rest_state
from rodsweep.schema import StudyFile
from rodsweep.solve.branches import state_at_force, static_branch
from rodsweep.solve.integrate import warm_up as _warm_up
from rodsweep.solve.orbits import EVENTS, continue_branch, from_integration, shoot, warm_up_kernels
from rodsweep.solve.stability import onset as linear_onset
from rodsweep.solve.statics import base_state
from rodsweep.studies._scene import scene_for


def warm_up(*, points=None, model: str = "planar"):
    """The sweep's warm-up (:func:`rodsweep.solve.integrate.warm_up`) and the periodic-orbit
    kernels this study alone uses, so that workers load them instead of compiling them."""
    return _warm_up(points=points, model=model, extra=("orbits", warm_up_kernels))


#: |mu_trivial - 1| above which a point's stability is reported undetermined (stable = -1)
TRIVIAL_TOL = 1e-2

COLUMNS = (
    ("onset", "str", "", "loss of the static state: hopf | fold | divergence | none"),
    ("F_onset", "f8", "N/m", "onset force of the static branch (linear method)"),
    ("omega_onset", "f8", "rad/s", "angular frequency at a Hopf onset"),
    ("F_start", "f8", "N/m", "force of the time integration the branch starts from"),
    ("T_start", "f8", "s", "period of the starting orbit"),
    ("F_off", "f8", "N/m", "lowest force with a stable cycle on the branch (flapping stops below)"),
    ("F_fold", "f8", "N/m", "first located fold of cycles (NaN: none)"),
    ("F_hopf", "f8", "N/m", "Hopf end of the branch (amplitude -> 0, extrapolated)"),
    ("T_hopf", "f8", "s", "period at the last point before the Hopf end"),
    ("F_homoclinic", "f8", "N/m", "homoclinic end (period -> infinity), fitted T = a - b ln(F - F_h)"),
    ("F_pd", "f8", "N/m", "first period doubling (multiplier through -1)"),
    ("F_torus", "f8", "N/m", "first torus bifurcation (complex pair through |mu| = 1)"),
    ("criticality", "str", "",
     "subcritical (stable cycles below the onset: hysteresis) | supercritical | undetermined"),
    ("margin_min", "f8", "m", "smallest unstable-cycle amplitude in the bistable window (NaN: none)"),
    ("events", "str", "", "JSON list of located events: kind, F, T, amplitude, how"),
    ("end_down", "str", "", "how the downward continuation stopped"),
    ("end_up", "str", "", "how the upward continuation stopped"),
    ("n_points", "i8", "1", "branch points"),
    ("n_stable", "i8", "1", "branch points with all nontrivial |mu| <= 1"),
    ("n_undetermined", "i8", "1", "branch points whose phase multiplier is not within 1e-2 of 1"),
    ("trivial_error_max", "f8", "1", "largest |mu_trivial - 1| on the branch"),
    ("result", "str", "", "ok | no-flapping | start-failed | shooting-failed"),
)


def _start_state(scene, eq_u, F):
    branch = static_branch(scene, eq_u, F_max=F, stop_at_fold=True)
    u = state_at_force(scene, eq_u, F, branch=branch)
    return rest_state(u if u is not None else eq_u)


def run_point(point: dict, study: StudyFile) -> dict:
    """One branch (see COLUMNS and the module docstring)."""
    cont = study.continuation
    solver = study.solver.build()
    scene0 = scene_for(point, study, F=0.0)
    eq = base_state(scene0, solver.n_elements)
    on = linear_onset(scene0, eq.u, F_max=cont.F_max)
    row = {"onset": on.kind, "F_onset": on.F, "omega_onset": on.omega}
    F_start = cont.F_start if cont.F_start is not None else (1 + cont.start_margin) * on.F
    if not math.isfinite(F_start):
        row["result"] = "no-flapping"
        row["_log"] = f"no onset below F_max = {cont.F_max:g} N/m and no F_start given"
        return row
    row["F_start"] = F_start
    scene = scene0.with_(F=F_start)
    st, T, how = from_integration(scene, _start_state(scene0, eq.u, F_start), solver=solver,
                                  t_settle=cont.t_settle)
    if how != "ok":
        row["result"] = "no-flapping" if how == "not-oscillating" else "start-failed"
        row["_log"] = f"F = {F_start:g} N/m: the time integration is {how}"
        return row
    st.t = 0.0
    orb = shoot(scene, st, T, solver=solver, multipliers=cont.multipliers)
    if not orb.ok:
        row["result"] = "shooting-failed"
        row["_log"] = f"F = {F_start:g} N/m: shooting {orb.status} (residual {orb.residual:.3g})"
        return row
    row["T_start"] = orb.T
    br = continue_branch(scene, orb, solver=solver, F_min=cont.F_min, F_max=cont.F_max,
                         ds=cont.ds, max_points=cont.max_points, T_max=cont.T_max_factor * orb.T,
                         multipliers=cont.multipliers)
    return {**row, **summarize(br, on.F, on.kind)}


def summarize(br, F_onset: float, onset_kind: str) -> dict:
    """Scalar columns and per-point arrays of a :class:`rodsweep.solve.orbits.CycleBranch`."""
    F = br.column("F")
    T = br.column("T")
    amp = br.column("amplitude")
    mu = np.array([o.mu_max for o in br.orbits])
    nun = np.array([o.n_unstable for o in br.orbits], dtype=np.int64)
    triv = np.array([abs(o.trivial - 1) for o in br.orbits])
    # the phase multiplier not found near 1 (ill-conditioned monodromy, e.g. close to a
    # homoclinic orbit): the stability of that point is undetermined
    reliable = triv < TRIVIAL_TOL
    stable = (nun == 0) & reliable
    stable_code = np.where(reliable, (nun == 0).astype(np.int64), -1)
    codes = np.array([EVENTS.index(c.split("+")[0]) if c.split("+")[0] in EVENTS else 0
                      for c in br.codes], dtype=np.int64)
    first = {}
    for e in br.events:
        first.setdefault(e.kind, e)
    row = {"F_off": float(F[stable].min()) if stable.any() else float("nan"),
           "F_fold": first["fold"].F if "fold" in first else float("nan"),
           "F_hopf": first["hopf"].F if "hopf" in first else float("nan"),
           "T_hopf": first["hopf"].T if "hopf" in first else float("nan"),
           "F_homoclinic": first["homoclinic"].F if "homoclinic" in first else float("nan"),
           "F_pd": first["pd"].F if "pd" in first else float("nan"),
           "F_torus": first["torus"].F if "torus" in first else float("nan"),
           "events": json.dumps([{"kind": e.kind, "F": round(e.F, 9), "T": round(e.T, 9),
                                  "amplitude": round(e.amplitude, 9), "how": e.how}
                                 for e in br.events]),
           "end_down": br.end_down, "end_up": br.end_up, "n_points": len(F),
           "n_stable": int(stable.sum()), "n_undetermined": int((~reliable).sum()),
           "trivial_error_max": float(np.nanmax(triv)) if len(triv) else float("nan"),
           "result": "ok"}
    # a stable fold event refines F_off (the branch's lowest stable point is a grid value)
    folds = [e for e in br.events if e.kind in ("fold", "homoclinic")]
    if folds and stable.any():
        row["F_off"] = min(row["F_off"], min(e.F for e in folds))
    if math.isfinite(F_onset):
        below = stable & (F < F_onset)
        unstable_below = (~stable) & reliable & (F < F_onset)
        row["criticality"] = ("subcritical" if below.any() else
                              "supercritical" if onset_kind == "hopf" and stable.any() else
                              "undetermined")
        row["margin_min"] = float(amp[unstable_below].min()) if unstable_below.any() else float("nan")
    row["_arrays"] = {"F": F, "period_s": T, "frequency_hz": 1.0 / T, "amplitude": amp,
                      "multiplier_max": mu, "trivial_error": triv, "n_unstable": nun,
                      "stable": stable_code, "event_code": codes, "s": br.s}
    return row

"""The ``frequency`` study: the steady flapping frequency, amplitude and energy budget per
scene and force (:func:`rodsweep.solve.frequency.measure`), and power-law fits of a table.

Base states and static branches come from the per-process cache of
:mod:`rodsweep.solve.branches`, shared by the points of one scene. With ``solver.refine:
richardson`` the frequency is also measured at 2N (and dt / 2 where needed) and extrapolated
(:func:`rodsweep.solve.frequency.refine`). ``solver.window_cycles`` caps the analysed window at
that many periods and stops each run once it is covered (null: the fixed 40 s window)."""

from __future__ import annotations

import math

import numpy as np

from rodsweep import observables as obs
from rodsweep.schema import StudyFile
from rodsweep.solve.branches import cached_base_state
from rodsweep.solve.frequency import SIGNAL_S, measure, refine
from rodsweep.studies._scene import scene_for
from rodsweep.studies._three_d import FREQUENCY_COLUMNS, frequency_3d, frequency_auto

COLUMNS = (
    ("frequency_hz", "f8", "Hz", "flapping frequency (FFT)"),
    ("omega", "f8", "rad/s", "flapping angular frequency"),
    ("Omega", "f8", "1", "omega sqrt(m L^4 / EI)"),
    ("period_zc", "f8", "s", "mean period from upward mean crossings"),
    ("amplitude", "f8", "m", "half the transverse range of the point s = 0.75 L"),
    ("cycles", "f8", "1", "periods in the analysed window"),
    ("quality", "str", "", "periodic | not-oscillating | not-periodic | too-few-cycles | transient | not-steady"),
    ("spread", "f8", "1", "spectral power outside the harmonic lines"),
    ("t_steady", "f8", "s", "time from which the oscillation is steady"),
    ("t_total", "f8", "s", "time integrated"),
    ("P_follower", "f8", "W", "cycle-averaged power of the follower force"),
    ("P_drag", "f8", "W", "cycle-averaged drag dissipation"),
    ("power_balance", "f8", "1", "(P_follower - P_drag) / P_follower over whole cycles"),
    ("start", "str", "", "base-under-F | base-at-F0"),
    ("frequency_window_err", "f8", "Hz",
     "half the frequency difference of the two halves of the window (measurement, not discretization)"),
    ("frequency_ext", "f8", "Hz", "Richardson-extrapolated frequency (refine: richardson)"),
    ("frequency_err", "f8", "Hz", "estimated discretization error of frequency_hz (refine: richardson)"),
    ("frequency_err_dt", "f8", "Hz", "time-step part of frequency_err (a-priori bound when dt/2 was not run)"),
    ("refine_runs", "str", "", "resolutions run: N | N,2N | N,2N,dt/2 (empty: refine none)"),
) + FREQUENCY_COLUMNS   # model, planar_stable, oop_multiplier_max, motion, ... (studies._three_d)


def run_point(point: dict, study: StudyFile) -> dict:
    """One row (see COLUMNS); with ``output.traces`` also the arrays t, E_B, E_K, W_F, D and the
    signal y(s = 0.75 L), decimated to at most ~4000 samples."""
    scene = scene_for(point, study)
    if study.model == "3d":
        return frequency_3d(scene, study)
    solver = study.solver.build()
    out = study.output
    kw = dict(solver=solver, t_end=study.solver.t_end, t_max=study.solver.t_max,
              save_dt=out.save_dt, window_cycles=study.solver.window_cycles,
              s_points=tuple(out.points))
    extra = {}
    if study.solver.refine == "richardson":
        ref = refine(scene, **kw)
        res = ref.base
        extra = {"frequency_ext": ref.extrapolated, "frequency_err": ref.error,
                 "frequency_err_dt": abs(ref.err_dt) + ref.err_dt_prior, "refine_runs": ref.runs}
    else:
        res = measure(scene, cached_base_state(scene, solver.n_elements).u, **kw)
    e = res.estimate
    t = res.trajectory["t"]
    row = {"frequency_hz": e.freq_hz if res.quality == "periodic" else float("nan"),
           "omega": e.omega if res.quality == "periodic" else float("nan"),
           "period_zc": res.period_zc, "amplitude": e.amplitude, "cycles": e.cycles,
           "quality": res.quality, "spread": e.spread, "t_steady": res.t_steady,
           "t_total": float(t[-1] - t[0]), "P_follower": res.P_follower, "P_drag": res.P_drag,
           "power_balance": res.power_balance, "start": res.start,
           "frequency_window_err": res.window_err, **extra}
    row["Omega"] = row["omega"] * scene.rod.time_scale
    row["model_used"], row["planar_stable"] = "planar", -1
    if study.model == "auto" and res.quality == "periodic":
        row.update(frequency_auto(scene, study, res.final, 1.0 / e.freq_hz))
    if out.traces:
        d = res.trajectory
        step = max(1, len(t) // 4000)
        row["_arrays"] = {k: d[k][::step] for k in ("t", "E_B", "E_K", "W_F", "D")}
        row["_arrays"]["y_signal"] = d["y"][::step, int(round(SIGNAL_S * solver.n_elements))]
    if res.quality != "periodic":
        row["_log"] = f"F = {scene.F:g} N/m: {res.quality}"
    return row




def power_laws(table: dict, *, F_min: float = 0.0, F_max: float = math.inf) -> list[dict]:
    """Fit frequency ~ F^b per curve (bc, direction, slack, drag) of a ``frequency`` table over
    F_min <= F <= F_max, using rows whose quality is "periodic". Least squares in log-log
    (:func:`rodsweep.observables.power_law_fit`); returns one dict per curve with the exponent,
    its standard error, the prefactor (Hz at F = 1 N/m) and the number of points."""
    rows = []
    keys = ("bc", "direction", "slack", "drag")

    def key(i):   # NaN (a collapsed slack) must compare equal to itself
        return tuple(None if isinstance(v, float) and math.isnan(v) else v
                     for v in (table[k][i] for k in keys))
    labels = [key(i) for i in range(len(table["F"]))]
    for curve in dict.fromkeys(labels):
        sel = np.array([lab == curve for lab in labels])
        sel &= (table["quality"] == "periodic") & (table["F"] >= F_min) & (table["F"] <= F_max)
        if sel.sum() < 2:
            continue
        fit = obs.power_law_fit(table["F"][sel], table["frequency_hz"][sel])
        rows.append({**dict(zip(keys, curve)), "exponent": fit.exponent,
                     "exponent_stderr": fit.exponent_stderr, "prefactor_hz": fit.prefactor,
                     "n": fit.n, "F_lo": float(table["F"][sel].min()),
                     "F_hi": float(table["F"][sel].max())})
    return rows

"""The ``critical`` study: F_cr per end condition, slack, direction and drag, by linear
stability of the static branch (:mod:`rodsweep.solve.stability`) or by bisection over classified
time integrations (:mod:`rodsweep.solve.critical`) under the protocol(s) of ``force.start``
(``rest``: from the F = 0 base state, the paper's; ``static``: from the static state under F).
With ``solver.refine: richardson`` every F_cr is also computed at 2N (linear: and N/2, to
measure the order and the error) and extrapolated; ``F_cr_err`` and ``accuracy`` say how
accurate each row is (docs/accuracy.md)."""

from __future__ import annotations

import hashlib
import json
import math
from collections import OrderedDict
from dataclasses import replace

import numpy as np

from rodsweep import shared, slots
from rodsweep.schema import StudyFile
from rodsweep.solve.branches import lru
from rodsweep.solve.critical import (bisect_threshold, crossing_force, fold_force,
                                     rest_threshold, richardson)
from rodsweep.solve.stability import onset as linear_onset
from rodsweep.solve.statics import base_state
from rodsweep.studies._scene import scene_for
from rodsweep.studies._three_d import CRITICAL_COLUMNS, critical_oop

COLUMNS = (
    ("F_cr", "f8", "N/m", "critical follower force density"),
    ("F_cr_lo", "f8", "N/m", "final bracket, lower end (stable)"),
    ("F_cr_hi", "f8", "N/m", "final bracket, upper end (flapping / unstable)"),
    ("F_cr_norm", "f8", "1", "F_cr L^3 / EI"),
    ("onset", "str", "", "linear and static bisection: hopf | fold | divergence | none | "
                         "undecided; rest bisection (from the motion): hopf | jump | snap | none "
                         "| undecided"),
    ("omega_onset", "f8", "rad/s", "angular frequency at onset (Hopf)"),
    ("Omega_onset", "f8", "1", "omega_onset sqrt(m L^4 / EI)"),
    ("F_searched", "f8", "N/m", "largest force searched"),
    ("F_off", "f8", "N/m", "lowest force at which flapping persisted on the way down"),
    ("F_off_lo", "f8", "N/m", "first force on the way down where flapping stopped"),
    ("n_runs", "i8", "1", "time integrations (bisection) or eigen-solves (linear)"),
    ("linear_drag", "i8", "1", "1 if the linearization contains drag"),
    ("E_B0", "f8", "J", "bending energy of the F = 0 base state"),
    ("evidence", "str", "", "JSON list of the runs: F, verdict, growth rate, amplitude, time"),
    ("protocol", "str", "", "linear | rest | static: how F_cr was found (bisection: force.start)"),
    ("F_rest", "f8", "N/m", "bisection threshold at N from the F = 0 base state (NaN: not asked)"),
    ("F_static", "f8", "N/m", "bisection threshold at N from the static state under F (NaN: not "
                              "asked)"),
    ("F_cr_err", "f8", "N/m", "estimated error of F_cr (refine: richardson; NaN: not refined)"),
    ("F_cr_coarse", "f8", "N/m", "F_cr at N (refined rows; F_cr itself is extrapolated)"),
    ("F_cr_fine", "f8", "N/m", "F_cr at 2N (refined rows)"),
    ("order", "f8", "1", "convergence order measured from N/2, N, 2N (refined linear rows)"),
    ("accuracy", "str", "", "how accurate F_cr is: bracket, refinement, known bias"),
    ("t_simulated", "f8", "s", "simulated time over all runs of the point (bisection)"),
    ("F_seed", "f8", "N/m", "linear onset the bracket was seeded from (force.seed: linear); "
                            "NaN: not seeded"),
    ("seed_held", "i8", "1", "1: the first two runs of F_cr's bisection at N straddled the "
                             "seed; 0: they did not and the bracket moved; -1: not seeded"),
) + CRITICAL_COLUMNS   # the out-of-plane onset (model: auto | 3d; studies._three_d)


#: measured bias of unrefined linear F_cr at N = 50 (docs/accuracy.md, Richardson references)
_BIAS_N50 = {"cantilever": "-0.14 to -0.20 %", "FF": "-0.74 to -0.77 %", "PF": "-0.44 to -0.46 %"}


#: linear onsets this process computed, by scene, base state, F_max and rtol: a seeded
#: bisection row and the linear row of the same scene ask for the same one
_ONSETS: OrderedDict = OrderedDict()


def _onset(scene, u, *, F_max: float, rtol: float = 1e-5):
    """:func:`rodsweep.solve.stability.onset`, computed once per process for the same inputs
    and shared with the sweep's other workers (:mod:`rodsweep.shared`; the result is read
    only)."""
    key = repr((repr(scene), float(F_max), float(rtol),
                hashlib.sha1(np.ascontiguousarray(u, dtype=np.float64).tobytes()).hexdigest()))

    def make():
        store = shared.current()
        on = store.get(key) if store is not None else None
        if on is None:
            on = linear_onset(scene, u, F_max=F_max, rtol=rtol)
            if store is not None:
                store.put(key, on)
        return on
    return lru(_ONSETS, key, make, size=64)[0]


def run_point(point: dict, study: StudyFile) -> dict:
    """One row (see COLUMNS)."""
    scene = scene_for(point, study, F=0.0)
    solver = study.solver.build()
    force = study.force
    refine = study.solver.refine == "richardson"
    eq = base_state(scene, solver.n_elements)
    Fs, T = scene.rod.force_scale, scene.rod.time_scale
    row = {"E_B0": eq.summary()["E_B"], "F_searched": force.F_max,
           "linear_drag": int(scene.drag == "stokes")}
    if point["method"] == "linear":
        on = _onset(scene, eq.u, F_max=force.F_max, rtol=1e-8 if refine else 1e-5)
        row.update(F_cr=on.F, F_cr_lo=on.F_lo, F_cr_hi=on.F_hi, onset=on.kind,
                   omega_onset=on.omega, n_runs=on.evaluations, F_searched=on.F_searched,
                   protocol="linear")
        if study.model != "planar":
            row.update(critical_oop(scene, eq.u, study, on.F))
        row["evidence"] = ("linearization about rest has no drag term (Morrison drag is "
                           "quadratic in the velocity)" if scene.drag == "morrison" else
                           "linearization about rest includes drag" if scene.drag == "stokes"
                           else "no drag")
        row.update(_refine_linear(scene, on, solver.n_elements, force.F_max) if refine else
                   {"accuracy": f"bracket +-{on.F_hi / on.F - 1:.0e} rel; not refined: N = "
                                f"{solver.n_elements} discretization bias, at N = 50 "
                                f"{_BIAS_N50[point['bc']]} (docs/accuracy.md)"})
    else:
        row.update(_bisection_row(point, study, scene, eq, solver, refine))
    row["F_cr_norm"] = row["F_cr"] / Fs
    row["Omega_onset"] = row["omega_onset"] * T
    return row


def _refine_linear(scene, on, N, F_max) -> dict:
    """Richardson over N/2, N, 2N of a linear onset (same locator at each level)."""
    if on.kind not in ("fold", "hopf", "divergence"):
        return {"accuracy": f"no onset to refine ({on.kind})"}

    n_half = max(N // 2, 4)
    if on.kind == "fold":      # the same continuation and fit as the N result
        F_half, F_N = fold_force(scene, base_state(scene, n_half).u, F_max=F_max), on.F
        F_2N = fold_force(scene, base_state(scene, 2 * N).u, F_max=F_max)
    else:                      # Brent on the rightmost eigenvalue, bracketed from below
        F_half = crossing_force(scene, base_state(scene, n_half).u, F_guess=on.F)
        F_N = on.F   # (refine: Brent to rtol 1e-8 in linear_onset)
        F_2N = crossing_force(scene, base_state(scene, 2 * N).u, rel=1e-4,
                              F_guess=F_N + (F_N - F_half) / 4)   # order-2 prediction
    r = richardson(F_half, F_N, F_2N)
    return {"F_cr": r.value, "F_cr_err": r.err, "F_cr_coarse": F_N, "F_cr_fine": F_2N,
            "F_cr_lo": r.value - r.err, "F_cr_hi": r.value + r.err, "order": r.order,
            "accuracy": f"richardson N = {max(N // 2, 4)}/{N}/{2 * N}, measured order "
                        f"{r.order:.2f}, err {r.err / r.value:.1e} rel"}


def _bisection_row(point, study, scene, eq, solver, refine) -> dict:
    force, sv = study.force, study.solver
    starts = [force.start] if isinstance(force.start, str) else list(force.start)
    seed = None
    if force.seed == "linear":
        # opt-in (docs/accuracy.md): the search starts at the linear onset (4 runs when the
        # runs confirm it); the rest threshold is then no longer an independent witness of it
        on = _onset(scene, eq.u, F_max=force.F_max)
        seed = on.F if math.isfinite(on.F) else None
    common = dict(bracket=tuple(force.bracket), rtol=force.rtol, F_max=force.F_max,
                  t_end=sv.t_end, t_max=sv.t_max, save_dt=study.output.save_dt,
                  downward=force.downward)

    def threshold(start, sc, u, slv, at):
        # idle cores of the sweep (rodsweep.slots) start the runs the search may ask for next
        if start == "rest":
            return rest_threshold(sc, u, solver=slv, ramp=force.ramp, seed=at,
                                  spare=slots.current(), **common)
        return bisect_threshold(sc, u, solver=slv, seed=at, spare=slots.current(), **common)

    found = {s: threshold(s, scene, eq.u, solver, seed) for s in starts}
    th = found[starts[0]]
    runs = {s: [r.as_dict() for r in t.runs] for s, t in found.items()}
    row = dict(F_cr=th.F_cr, F_cr_lo=th.F_lo, F_cr_hi=th.F_hi, onset=th.onset,
               omega_onset=th.omega, F_off=th.F_off, F_off_lo=th.F_off_lo,
               protocol=starts[0] + (f" (ramp {force.ramp:g} s)" if starts[0] == "rest" and
                                     force.ramp > 0 else ""),
               F_rest=found["rest"].F_cr if "rest" in found else math.nan,
               F_static=found["static"].F_cr if "static" in found else math.nan,
               n_runs=sum(len(t.runs) for t in found.values()),
               t_simulated=sum(t.t_simulated for t in found.values()),
               F_seed=th.seed, seed_held=int(th.seed_held) if math.isfinite(th.seed) else -1)
    w = th.F_hi - th.F_lo
    seeded = ("" if seed is None else
              f"; seeded from the linear onset {seed:.5g} N/m ("
              f"{'held: its first bracket straddled the threshold' if th.seed_held else 'moved by the runs'})")
    row["accuracy"] = (f"bracket +-{0.5 * w:.3g} N/m{seeded}; not refined: N = "
                       f"{solver.n_elements} discretization bias, at N = 50 "
                       f"{_BIAS_N50[point['bc']]} (docs/accuracy.md)")
    if refine and th.status == "ok" and math.isfinite(th.F_cr):
        # the same protocol at 2N, seeded from the N result (the seeded search: its ends are
        # verified at 2N and moved by the runs when they do not straddle)
        n2 = 2 * solver.n_elements
        slv2 = replace(solver, n_elements=n2)
        th2 = threshold(starts[0], scene, base_state(scene, n2).u, slv2, th.F_cr)
        runs[starts[0] + f" N={n2}"] = [r.as_dict() for r in th2.runs]
        row["n_runs"] += len(th2.runs)
        row["t_simulated"] += th2.t_simulated
        if th2.status == "ok" and math.isfinite(th2.F_cr):
            r = richardson(math.nan, th.F_cr, th2.F_cr)
            w2 = th2.F_hi - th2.F_lo
            err = 4 / 3 * 0.5 * w2 + 1 / 3 * 0.5 * w
            row.update(F_cr=r.value, F_cr_err=err, F_cr_coarse=th.F_cr, F_cr_fine=th2.F_cr,
                       F_cr_lo=r.value - err, F_cr_hi=r.value + err,
                       accuracy=f"richardson N = {solver.n_elements}/{n2} (order 2, measured "
                                "by the linear method); err = propagated bracket widths"
                                f"{seeded}")
    row["evidence"] = json.dumps(runs[starts[0]] if len(runs) == 1 else runs)
    if th.status != "ok":
        row["_log"] = f"bisection: {th.status}"
    return row

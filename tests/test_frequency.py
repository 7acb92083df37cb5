"""Limit cycles: the FFT frequency against the zero-crossing period, convergence in dt and h
(measured orders, Richardson refinement), the cycle-averaged power balance of a steady state,
the per-process cache of base states and branches (same results, hit or miss), and the window
measured in cycles (solver.window_cycles: same frequency as the 40 s window, shorter runs)."""

import math

import numpy as np
import pytest

from rodsweep.solve import branches
from rodsweep.solve.statics import base_state
from rodsweep.solve.frequency import ORDER_DT, ORDER_H, measure
from rodsweep.schema import StudyFile
from rodsweep.studies.frequency import run_point
from rodsweep.model.solver import Solver
from rodsweep.model.state import layout
from rodsweep.model.scene import Perturbation, paper_scene


def _measure(bc, slack, F, drag, N=50, dt=0.01, save_dt=0.05, window_cycles=None):
    sc = paper_scene(bc, slack=slack, F=F, drag=drag, perturbation=Perturbation(1e-3, 0.5))
    return measure(sc, base_state(sc, N).u, solver=Solver(n_elements=N, dt=dt), t_end=40.0,
                   t_max=200.0, save_dt=save_dt, window_cycles=window_cycles)


@pytest.mark.parametrize("bc, slack, F, drag", [("cantilever", 0.0, 5.0, "stokes"),
                                                ("FF", 0.3, 20.0, "morrison"),
                                                ("PF", 0.3, 20.0, "morrison")])
def test_fft_agrees_with_zero_crossings_and_power_balances(bc, slack, F, drag):
    r = _measure(bc, slack, F, drag)
    assert r.quality == "periodic" and r.estimate.cycles >= 8
    assert r.estimate.freq_hz * r.period_zc == pytest.approx(1.0, rel=5e-3)
    assert r.P_follower > 0
    assert abs(r.power_balance) < 0.01


@pytest.mark.slow
def test_frequency_converges_in_dt_and_h():
    f = {key: _measure("FF", 0.3, 20.0, "morrison", N=N, dt=dt).estimate.freq_hz
         for key, (N, dt) in {"coarse": (25, 0.02), "mid": (50, 0.01), "fine": (100, 0.005)}.items()}
    assert abs(f["mid"] - f["fine"]) < 0.5 * abs(f["coarse"] - f["fine"])
    assert f["mid"] == pytest.approx(f["fine"], rel=0.01)


def _order(f1, f2, f4):
    return math.log2((f1 - f2) / (f2 - f4))


def test_frequency_error_is_second_order_in_h_and_refine_extrapolates():
    """The observed order in h (N = 20, 40, 80 at one dt, so the time error is common) is the
    ORDER_H that refine uses; the row of refine: richardson at N = 20 extrapolates towards the
    converged frequency and estimates the error of its N = 20 value."""
    f = {N: _measure("FF", 0.3, 20.0, "morrison", N=N, dt=0.02).estimate.freq_hz
         for N in (20, 40, 80)}
    assert _order(f[20], f[40], f[80]) == pytest.approx(ORDER_H, abs=0.3)
    study = StudyFile(study="frequency", solver={"n_elements": 20, "dt": 0.02, "t_end": 40.0,
                                                 "t_max": 200.0, "refine": "richardson"})
    row = run_point({"bc": "FF", "direction": "towards-fixed", "slack": 0.3, "drag": "morrison",
                     "F": 20.0}, study)
    # the (N, dt) value, as with refine: none (to the Newton tolerance: the row starts from the
    # cached branch)
    assert row["frequency_hz"] == pytest.approx(f[20], rel=1e-9)
    assert row["refine_runs"] in ("N,2N", "N,2N,dt/2")
    # against the converged value of docs/performance.md (Richardson from N = 100, 200 and
    # dt = 0.0025, 0.005): the extrapolation removes most of the error it estimates
    ref = 0.549919
    assert abs(row["frequency_ext"] - ref) < 0.2 * abs(f[20] - ref)
    assert row["frequency_err"] == pytest.approx(abs(f[20] - ref), rel=0.3)


def test_frequency_error_is_second_order_in_dt():
    """Observed order in dt at N = 24 (dt = 0.02, 0.01, 0.005: the asymptotic range)."""
    f = {dt: _measure("FF", 0.3, 20.0, "morrison", N=24, dt=dt).estimate.freq_hz
         for dt in (0.02, 0.01, 0.005)}
    assert _order(f[0.02], f[0.01], f[0.005]) == pytest.approx(ORDER_DT, abs=0.4)


def test_cached_branch_gives_the_same_points_in_any_order():
    """A sweep over F shares its scene's base state and branch; a point's result is the same
    whether the cache was hit or missed, and whatever F came first (bitwise)."""
    def run(F, cache):
        sc = paper_scene("FF", slack=0.3, F=F, drag="morrison")
        u0 = branches.cached_base_state(sc, 12).u
        return measure(sc, u0, solver=Solver(n_elements=12, dt=0.04), t_end=10.0, t_max=10.0,
                       save_dt=0.05, cache=cache).trajectory["y"]
    forces = (6.0, 20.0, 3.0)
    fresh = {F: run(F, cache=False) for F in forces}
    branches.clear_cache()
    for order in (forces, forces[::-1]):
        branches.clear_cache()
        for F in order:
            assert np.array_equal(run(F, cache=True), fresh[F])
        assert branches.CACHE_STATS["branch_misses"] == 1
        assert branches.CACHE_STATS["branch_hits"] == 2 and branches.CACHE_STATS["base_hits"] == 2


@pytest.mark.parametrize("bc, forces", [("FF", (2.0, 7.0, 11.9)), ("PF", (3.0, 8.5, 9.1))])
def test_coarse_walk_gives_the_states_of_a_fine_walk(bc, forces):
    """branch_through walks with steps up to WALK_MAX_DS (its points only seed a Newton solve):
    the states it gives at F are those of a walk with steps 16x shorter, up to just below the
    fold (FF 11.94, PF 9.2 N/m at slack 0.3, N = 40), and beyond the fold neither gives one."""
    sc = paper_scene(bc, slack=0.3, drag="morrison")
    u0 = base_state(sc, 40).u
    fine = branches.static_branch(sc, u0, F_max=30.0, max_ds=branches.WALK_MAX_DS / 16,
                                  stop_at_fold=True, max_points=2000)
    for F in forces + (20.0,):
        coarse = branches.branch_through(sc, u0, F, cache=False)
        a = branches.state_at_force(sc, u0, F, branch=coarse)
        b = branches.state_at_force(sc, u0, F, branch=fine)
        if F == 20.0:
            assert a is None and b is None
        else:
            assert np.max(np.abs(a - b)) < 1e-9
    assert fine.folds and len(coarse.F) < len(fine.F) / 4


def test_walk_reaches_far_forces_on_a_branch_without_fold():
    """The straight cantilever is the static state at every follower force (the load stays
    along the tangent): the walk reaches F = 300 N/m, the paper's largest, and the state there
    is straight (it ran out of points near 180 N/m with a limit of 400)."""
    sc = paper_scene("cantilever", F=300.0, drag="morrison")
    u0 = base_state(sc, 10).u
    br = branches.branch_through(sc, u0, 300.0, cache=False)
    assert br.F[-1] >= 300.0 and not br.folds and len(br.F) > 400
    u = branches.state_at_force(sc, u0, 300.0, branch=br)
    assert u is not None and np.max(np.abs(layout(u)["theta"])) < 1e-12


def test_cached_branch_shared_by_threads_gives_the_same_points():
    """The threads backend runs points of one scene at once: threads that walk the same cached
    branch (and ask for its base state) at the same time give the same points as walks of
    their own, and the cache made the walk once."""
    import threading

    sc = paper_scene("FF", slack=0.3, F=0.0, drag="morrison")
    branches.clear_cache()
    forces = (20.0, 6.0, 14.0, 3.0)
    u0 = branches.cached_base_state(sc, 12).u
    fresh = {F: branches.branch_through(sc.with_(F=F), u0, F, cache=False) for F in forces}
    branches.clear_cache()
    got = {}

    def point(F):
        u = branches.cached_base_state(sc, 12).u
        got[F] = branches.branch_through(sc.with_(F=F), u, F)
    threads = [threading.Thread(target=point, args=(F,)) for F in forces]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for F in forces:    # a walk of its own stops at F; the shared one may have gone further
        k = len(fresh[F].F)
        assert np.array_equal(got[F].F[:k], fresh[F].F) and np.array_equal(got[F].u[:k], fresh[F].u)
    assert branches.CACHE_STATS["branch_misses"] == 1 and branches.CACHE_STATS["base_misses"] == 1


def test_lru_makes_a_key_once_when_threads_ask_together():
    import threading
    import time
    from collections import OrderedDict

    cache, made = OrderedDict(), []

    def make():
        made.append(1)
        time.sleep(0.1)
        return object()
    out = []
    threads = [threading.Thread(target=lambda: out.append(branches.lru(cache, "k", make)))
               for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(made) == 1 and len({id(v) for v, _ in out}) == 1
    assert sorted(hit for _, hit in out) == [False, True, True]


def test_no_oscillation_below_onset_is_flagged():
    """Below F_cr the kicked rod returns to rest: no frequency is reported."""
    row = run_point({"bc": "cantilever", "direction": "towards-fixed", "slack": None,
                     "drag": "stokes", "F": 1.0},
                    StudyFile(study="frequency",
                              solver={"n_elements": 30, "t_end": 40.0, "t_max": 80.0},
                              perturbation={"amplitude": 1e-3, "duration": 0.5}))
    assert row["quality"] != "periodic" and row["frequency_hz"] != row["frequency_hz"]


def test_power_law_fit_recovers_a_known_exponent():
    """power_laws groups a frequency table by curve and fits each in log-log."""
    import numpy as np

    from rodsweep.studies.frequency import power_laws
    F = np.array([10.0, 20.0, 40.0, 80.0] * 2)
    table = {"bc": np.array(["FF"] * 4 + ["cantilever"] * 4), "direction": np.array([""] * 8),
             "slack": np.array([0.3] * 4 + [np.nan] * 4), "drag": np.array(["morrison"] * 8),
             "F": F, "quality": np.array(["periodic"] * 8),
             "frequency_hz": np.r_[0.1 * F[:4] ** (5 / 6), 0.2 * F[4:] ** (4 / 3)]}
    rows = power_laws(table, F_min=15.0)
    assert len(rows) == 2 and rows[0]["n"] == 3
    assert rows[0]["exponent"] == pytest.approx(5 / 6, rel=1e-9)
    assert rows[1]["exponent"] == pytest.approx(4 / 3, rel=1e-9) and rows[1]["slack"] is None


@pytest.mark.parametrize("bc, F, dt", [("FF", 100.0, 0.01), ("FF", 300.0, 0.005),
                                       ("cantilever", 150.0, 0.01)])
def test_cycles_window_agrees_with_the_40s_window_and_stops_early(bc, F, dt):
    """Far above onset (periods 0.2 to 0.5 s) a 30-cycle window gives the frequency of the 40 s
    window (the reference) to a few window errors and to 1e-5 relative (the measurement budget,
    far below the ~1e-3 discretization error at N = 50), after at most half the simulated time."""
    kw = dict(bc=bc, slack=0.3 if bc == "FF" else 0.0, F=F, drag="morrison", N=20, dt=dt,
              save_dt=0.01 if dt == 0.01 else 0.005)
    ref, short = _measure(**kw), _measure(**kw, window_cycles=30.0)
    assert ref.quality == short.quality == "periodic"
    assert ref.estimate.cycles > 60 and short.estimate.cycles == pytest.approx(30.0, abs=0.5)
    f, f_ref = short.estimate.freq_hz, ref.estimate.freq_hz
    assert abs(f - f_ref) < 3 * max(ref.window_err, short.window_err)
    assert abs(f / f_ref - 1) < 1e-5 and short.window_err / f < 1e-5
    t_ref, t_short = (r.trajectory["t"][-1] - r.trajectory["t"][0] for r in (ref, short))
    assert t_ref == pytest.approx(40.0) and t_short <= 0.5 * t_ref


def test_cycles_window_longer_than_40s_gives_the_fixed_window_result():
    """FF at 20 N/m has a period of 1.8 s: 40 s hold ~22 < 30 cycles, so the default
    window_cycles changes nothing: the same samples (bitwise), run length and frequency as
    window_cycles null (the times of the samples agree to rounding: the first chunk is shorter)."""
    a = _measure("FF", 0.3, 20.0, "morrison", N=20, dt=0.02)
    b = _measure("FF", 0.3, 20.0, "morrison", N=20, dt=0.02, window_cycles=30.0)
    assert a.quality == "periodic" and a.estimate.cycles < 30
    assert np.array_equal(a.trajectory["y"], b.trajectory["y"])
    assert np.allclose(a.trajectory["t"], b.trajectory["t"], rtol=0, atol=1e-12)
    assert b.estimate.freq_hz == pytest.approx(a.estimate.freq_hz, rel=1e-12, abs=0)
    assert b.window_err == pytest.approx(a.window_err, rel=1e-6) and b.t_steady == a.t_steady
    point = {"bc": "FF", "direction": "towards-fixed", "slack": 0.3, "drag": "morrison", "F": 20.0}
    rows = [run_point(point, StudyFile(study="frequency",
                                       solver={"n_elements": 20, "dt": 0.02, "t_max": 200.0,
                                               **extra}))
            for extra in ({}, {"window_cycles": None})]
    assert StudyFile(study="frequency").solver.window_cycles == 30.0
    assert rows[0]["t_total"] == rows[1]["t_total"] == pytest.approx(40.0)
    assert rows[0]["frequency_hz"] == pytest.approx(rows[1]["frequency_hz"], rel=1e-12, abs=0)


def test_refine_with_a_cycles_window():
    """refine: richardson with the cycles window (every run picks its own window) extrapolates
    to the value it gives with the 40 s window, to a small fraction of the error it estimates."""
    point = {"bc": "FF", "direction": "towards-fixed", "slack": 0.3, "drag": "morrison",
             "F": 100.0}
    rows = {wc: run_point(point, StudyFile(
        study="frequency", solver={"n_elements": 20, "dt": 0.01, "t_max": 80.0,
                                   "refine": "richardson", "window_cycles": wc},
        output={"save_dt": 0.01}))
        for wc in (None, 30.0)}
    short, ref = rows[30.0], rows[None]
    assert short["refine_runs"] == ref["refine_runs"] and short["t_total"] < 0.5 * ref["t_total"]
    assert short["frequency_err"] == pytest.approx(ref["frequency_err"], rel=0.01)
    assert abs(short["frequency_ext"] - ref["frequency_ext"]) < 0.01 * ref["frequency_err"]

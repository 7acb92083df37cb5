"""Speculative runs on idle slots (rodsweep.solve.speculate, rodsweep.slots): the search asks
for the same forces in the same order and ends at the same bracket with any number of slots;
the slots come back; runs nobody wants are stopped; a failing run fails the search that asks
for it and nothing else. The reference is the plain sequential search on an exact threshold."""

import threading
import time

import numpy as np
import pytest

from rodsweep import slots
from rodsweep.model.scene import Perturbation, paper_scene
from rodsweep.model.solver import Solver
from rodsweep.solve.critical import _bisect, rest_threshold
from rodsweep.solve.speculate import Speculator
from rodsweep.solve.statics import base_state


class _Ev:
    def __init__(self, F, verdict):
        self.F, self.verdict = F, verdict


def _evaluate(F_c, seconds=0.02, fail_at=None, calls=None):
    def evaluate(F, stop):
        if calls is not None:
            calls.append(F)
        t = seconds
        while t > 0:
            if stop():
                return _Ev(F, "cancelled")
            time.sleep(0.005)
            t -= 0.005
        if fail_at is not None and F == fail_at:
            raise RuntimeError(f"run at {F} failed")
        return _Ev(F, "flapping" if F > F_c else "stable")
    return evaluate


def _run(evaluate, search, spare, prefer=None):
    asked = []
    with Speculator(evaluate, search, spare, prefer=prefer) as spec:
        r = search(lambda F: (asked.append(F), spec.get(F))[1])
    return r, asked, spec


@pytest.fixture
def pool():
    p = slots.SlotPool()
    yield p
    p.close()


@pytest.mark.parametrize("F_c", [1.3, 3.3, 7.9, 30.0])
@pytest.mark.parametrize("seed_factor", [None, 1.01, 0.8])
@pytest.mark.parametrize("n_spare", [1, 3])
def test_same_forces_and_bracket_with_any_number_of_slots(pool, F_c, seed_factor, n_spare):
    seed = None if seed_factor is None else seed_factor * F_c
    search = lambda run: _bisect(run, (1.0, 8.0), 0.01, 60.0, seed)  # noqa: E731
    plain = []
    ref = search(lambda F: (plain.append(F), _evaluate(F_c, 0.0)(F, lambda: False))[1])
    pool.lend(n_spare)
    spare = slots.Slots(pool.root)
    prefer = None if seed is None else (lambda F: "flapping" if F > seed else "stable")
    r, asked, spec = _run(_evaluate(F_c), search, spare, prefer)
    assert asked == plain and (r.lo, r.hi, r.status) == (ref.lo, ref.hi, ref.status)
    assert ref.hi - ref.lo <= 0.01 * ref.hi and ref.lo <= F_c < ref.hi
    assert spec.speculated > 0 and 0 <= spec.wasted <= spec.speculated
    assert spare.speculated == spec.speculated
    time.sleep(0.05)   # cancelled runs return their slots at their next check
    assert sorted(p.name.split("-")[0] for p in pool.root.iterdir()) == ["free"] * n_spare


def test_speculation_uses_the_idle_slot():
    """With one spare slot two runs are in progress at once (the one asked for and a guess), at
    most three (an asked run may start beside a guess that is stopping), and the search asks for
    the same forces as without. (The speed this buys is measured by scripts/bench_sweep.py,
    not here.)"""
    lock, now, most = threading.Lock(), [0], [0]

    def evaluate(F, stop):
        with lock:
            now[0] += 1
            most[0] = max(most[0], now[0])
        try:
            return _evaluate(3.3, 0.02)(F, stop)
        finally:
            with lock:
                now[0] -= 1
    p = slots.SlotPool()
    try:
        search = lambda run: _bisect(run, (1.0, 8.0), 0.01, 60.0, None)  # noqa: E731
        _, plain, _ = _run(evaluate, search, None)
        assert most[0] == 1
        p.lend(1)
        _, asked, spec = _run(evaluate, search, slots.Slots(p.root))
        assert asked == plain and spec.speculated > 0 and 2 <= most[0] <= 3
    finally:
        p.close()


def test_no_slots_means_plain_calls_in_this_thread():
    threads = set()

    def evaluate(F, stop):
        threads.add(threading.get_ident())
        return _Ev(F, "flapping" if F > 2.0 else "stable")
    search = lambda run: _bisect(run, (1.0, 8.0), 0.01, 60.0, None)  # noqa: E731
    r, asked, spec = _run(evaluate, search, None)
    assert threads == {threading.get_ident()} and spec.speculated == 0 and r.lo <= 2.0 < r.hi


def test_a_failing_run_fails_only_when_the_search_asks_for_it(pool):
    pool.lend(2)
    search = lambda run: _bisect(run, (1.0, 8.0), 0.01, 60.0, None)  # noqa: E731
    plain = []
    search(lambda F: (plain.append(F), _evaluate(3.3, 0.0)(F, lambda: False))[1])
    with pytest.raises(RuntimeError, match="failed"):   # a force the search does ask for
        _run(_evaluate(3.3, fail_at=plain[4]), search, slots.Slots(pool.root))
    # a force only a wrong guess asked for: the search never sees its failure
    calls: list = []
    r, asked, _ = _run(_evaluate(3.3, calls=calls), search, slots.Slots(pool.root))
    wrong = sorted(set(calls) - set(asked))
    assert asked == plain and wrong    # two spare slots: both verdicts of a midpoint are tried
    r2, asked2, _ = _run(_evaluate(3.3, fail_at=wrong[0]), search, slots.Slots(pool.root))
    assert asked2 == plain and (r2.lo, r2.hi) == (r.lo, r.hi)


def test_tokens_are_shared_and_never_handed_out_twice(pool):
    pool.lend(3)
    a, b = slots.Slots(pool.root), slots.Slots(pool.root)
    got = [a.acquire(), b.acquire(), a.acquire(), b.acquire()]
    assert sum(t is not None for t in got) == 3 and got[3] is None
    a.release(got[0])
    assert b.acquire() is not None
    pool.lend(2)          # never fewer than lent
    assert pool.lent == 3


def test_rest_threshold_is_the_same_with_a_spare_slot(pool):
    """The paper's search on a real scene (cantilever, [S] drag, N = 12): the same
    runs, verdicts and bracket with one spare slot as without."""
    sc = paper_scene("cantilever", drag="stokes", perturbation=Perturbation(1e-3, 0.5))
    u = base_state(sc, 12).u
    kw = dict(solver=Solver(n_elements=12), bracket=(1.0, 8.0), rtol=0.02, F_max=20.0,
              t_end=40.0, t_max=160.0, save_dt=0.05, ramp=0.0, downward=False)
    ref = rest_threshold(sc, u, **kw)
    pool.lend(1)
    th = rest_threshold(sc, u, spare=slots.Slots(pool.root), **kw)
    assert [r.as_dict() for r in th.runs] == [r.as_dict() for r in ref.runs]
    assert (th.F_lo, th.F_hi, th.onset) == (ref.F_lo, ref.F_hi, ref.onset)
    assert np.isfinite(ref.F_cr)


def test_shared_results_roundtrip_and_a_missing_folder(tmp_path):
    from rodsweep import shared
    store = shared.Shared(tmp_path / "shared")
    assert store.get("k") is None
    store.put("k", {"F": 1.25})
    assert shared.Shared(tmp_path / "shared").get("k") == {"F": 1.25}   # another process's view
    gone = shared.Shared(tmp_path / "no" / "such" / "folder")
    gone.put("k", 1.0)                                                 # the sweep ended: nothing
    assert gone.get("k") is None


def test_linear_row_reads_the_onset_another_worker_computed(tmp_path, monkeypatch):
    """A seeded bisection row leaves its linear onset in the sweep's shared folder; the linear
    row of the same scene in another process (here: the process cache emptied, the linear
    method disabled) takes it from there, and its F_cr equals a fresh computation's."""
    import math

    import rodsweep.studies.critical as crit
    from rodsweep import shared
    from rodsweep.schema import StudyFile
    point = {"bc": "cantilever", "direction": "", "slack": math.nan, "drag": "stokes"}
    study = StudyFile(study="critical", force={"F_max": 20.0, "seed": "linear", "rtol": 0.04,
                                               "bracket": [2.0, 4.0]},
                      solver={"n_elements": 12, "t_max": 160.0})
    crit._ONSETS.clear()
    ref = crit.run_point({**point, "method": "linear"}, study)
    crit._ONSETS.clear()
    store = shared.Shared(tmp_path / "shared")
    shared.set_current(store)
    try:
        crit.run_point({**point, "method": "bisection"}, study)
        crit._ONSETS.clear()

        def boom(*args, **kwargs):
            raise AssertionError("the linear onset was computed again")
        monkeypatch.setattr(crit, "linear_onset", boom)
        row = crit.run_point({**point, "method": "linear"}, study)
    finally:
        shared.set_current(None)
    assert row["F_cr"] == ref["F_cr"] and store.hits == 1
    crit._ONSETS.clear()

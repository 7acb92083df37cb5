"""The seeded bisection (issue 17): a bracket a few rtol wide around a predicted threshold,
moved only when its runs disagree with the prediction. The search arithmetic against a known
step threshold; the rest protocol against the Leipholz column with right and wrong seeds; the
``critical`` study's ``force.seed: linear``."""

import json
import math

import pytest

import rodsweep.studies.critical as _study
from rodsweep.model.scene import Perturbation, Rod, paper_scene
from rodsweep.model.solver import Solver
from rodsweep.schema import StudyFile
from rodsweep.solve.critical import RunEvidence, _bisect, rest_threshold
from rodsweep.solve.stability import onset
from rodsweep.solve.statics import base_state
from rodsweep.studies.critical import run_point

FS = Rod().force_scale
LEIPHOLZ_F = 40.05      # F L^3/EI, undamped (Leipholz)
N = 12                  # coarse rod: the fast tests of test_critical.py use the same
RTOL = 0.01
#: discretization error of F_cr at N = 12: the measured N = 50 bias of the cantilever, at most
#: -0.20 % (docs/accuracy.md), scaled by (50 / 12)^2 (second order in h, measured)
DISC_N12 = 0.0020 * (50 / N) ** 2


# --- the search itself, on a known step threshold ---------------------------------------------

def _step(F_c, undecided=()):
    """run(F) of a rod that flaps exactly at F >= F_c; the runs numbered in ``undecided``
    (0-based) get no verdict. Returns (run, list of the forces run)."""
    calls = []

    def run(F):
        calls.append(F)
        verdict = ("undecided" if len(calls) - 1 in undecided
                   else "flapping" if F >= F_c else "stable")
        return RunEvidence(F, verdict)
    return run, calls


@pytest.mark.parametrize("rtol", [0.001, 0.005, 0.02, 0.1, 0.3, 0.49])
@pytest.mark.parametrize("error", [-1.3, -0.5, 0.0, 0.3, 0.75])    # x rtol
def test_a_seed_that_holds_costs_four_runs(rtol, error):
    """Threshold within -1.3 / +0.75 rtol of the seed: the seed holds, and the stopping rule
    hi - lo <= rtol hi is met after the two seeded ends and at most two midpoints, at every
    allowed rtol. No run lands on the seed itself (where a run at the true onset could not
    decide)."""
    seed = 10.0
    F_c = seed * (1 + error * rtol)
    run, calls = _step(F_c)
    s = _bisect(run, (0.5, 40.0), rtol, 100.0, seed)
    assert s.status == "ok" and s.seed_held and s.seed == seed
    assert s.lo <= F_c <= s.hi and s.hi - s.lo <= rtol * s.hi
    assert len(calls) <= 4 and (len(calls) == 4 or rtol > 0.1)
    assert min(abs(F / seed - 1) for F in calls) > 0.1 * rtol


@pytest.mark.parametrize("factor", [0.05, 0.5, 0.8, 0.97, 1.03, 1.25, 3.0])
def test_a_wrong_seed_is_moved_by_the_runs(factor):
    """The runs, not the seed, decide: a seed off by any factor still ends at a bracket of
    width <= rtol hi around the true threshold, with both ends run."""
    F_c = 10.0
    run, calls = _step(F_c)
    s = _bisect(run, (0.5, 40.0), 0.005, 100.0, factor * F_c)
    assert s.status == "ok" and not s.seed_held
    assert s.lo <= F_c <= s.hi and s.hi - s.lo <= 0.005 * s.hi
    assert s.lo in calls and s.hi in calls
    assert s.ev_lo.verdict == "stable" and s.ev_hi.verdict == "flapping"


def test_seed_outcomes_at_the_limits():
    """Flapping down to bracket[0]/64, stable up to F_max: the usual outcomes; a seed that is
    no force in (0, F_max) falls back to the wide start."""
    run, calls = _step(0.001)
    s = _bisect(run, (0.5, 40.0), 0.005, 100.0, 10.0)
    assert s.message == "flapping already at the smallest force tried"
    assert min(calls) == pytest.approx(0.5 / 64) and min(calls) >= 0.5 / 64
    run, calls = _step(1e3)
    s = _bisect(run, (0.5, 40.0), 0.005, 100.0, 10.0)
    assert s.message == "none" and max(calls) == 100.0 and s.ev_hi is None
    for bad in (math.nan, -1.0, 150.0):
        run, calls = _step(10.0)
        s = _bisect(run, (0.5, 40.0), 0.005, 100.0, bad)
        assert math.isnan(s.seed) and not s.seed_held and calls[0] == 0.5


def test_undecided_runs_as_in_the_wide_bisection():
    """An undecided midpoint is retried a quarter of the way up; a second undecided run stops
    with status undecided and the verified bracket so far (the seeded ends)."""
    F_c, rtol = 10.0, 0.005
    run, calls = _step(F_c, undecided=(2,))
    s = _bisect(run, (0.5, 40.0), rtol, 100.0, F_c)
    lo, hi = calls[:2]
    assert s.status == "ok" and s.lo <= F_c <= s.hi and s.hi - s.lo <= rtol * s.hi
    assert calls[2] == pytest.approx(0.5 * (lo + hi)) and calls[3] == pytest.approx(
        lo + 0.25 * (hi - lo))
    run, calls = _step(F_c, undecided=(2, 3))
    s = _bisect(run, (0.5, 40.0), rtol, 100.0, F_c)
    assert s.status == "undecided" and (s.lo, s.hi) == (lo, hi) and len(calls) == 4
    run, calls = _step(F_c, undecided=(0,))      # an undecided seeded end: no bracket
    s = _bisect(run, (0.5, 40.0), rtol, 100.0, F_c)
    assert s.status == "undecided" and not s.seed_held


# --- the rest protocol against the Leipholz column -------------------------------------------

@pytest.fixture(scope="module")
def cantilever():
    """Undamped cantilever at N = 12: scene, base state, linear onset, unseeded rest result."""
    sc = paper_scene("cantilever", drag="none", perturbation=Perturbation(1e-3, 0.5))
    u = base_state(sc, N).u
    lin = onset(sc, u, F_max=100.0)
    assert lin.kind == "hopf"
    wide = _rest(sc, u, seed=None)
    assert wide.status == "ok" and wide.onset == "hopf"
    return sc, u, lin, wide


def _rest(sc, u, seed):
    return rest_threshold(sc, u, solver=Solver(n_elements=N), bracket=(0.5, 40.0), rtol=RTOL,
                          F_max=100.0, t_end=40.0, t_max=160.0, save_dt=0.05, ramp=0.0,
                          downward=False, seed=seed)


def test_seeded_rest_bisection_at_the_linear_onset(cantilever):
    """Seeded with the linear onset: a bracket of width <= rtol containing it, in at most 4
    runs, agreeing with the unseeded (wide-bracket) result to within rtol; every run from rest."""
    sc, u, lin, wide = cantilever
    th = _rest(sc, u, seed=lin.F)
    assert th.status == "ok" and th.onset == "hopf" and th.seed_held and th.seed == lin.F
    assert len(th.runs) <= 4 < len(wide.runs)
    assert th.F_lo <= lin.F * (1 + 1e-9) and lin.F <= th.F_hi * (1 + 1e-9)
    assert th.F_hi - th.F_lo <= RTOL * th.F_hi
    assert abs(th.F_cr - wide.F_cr) <= RTOL * wide.F_cr
    assert th.F_cr / FS == pytest.approx(LEIPHOLZ_F, rel=DISC_N12 + RTOL)
    assert all(r.start == "rest" for r in th.runs)


@pytest.mark.parametrize("factor", [0.8, 1.25])
def test_wrong_seed_still_finds_leipholz(cantilever, factor):
    """A seed 20-25 % off: the runs at its ends agree with each other, the bracket moves, and
    the result is the Leipholz value (to the N = 12 discretization error) and the unseeded one
    (to rtol), with the seed itself outside the final bracket."""
    sc, u, lin, wide = cantilever
    th = _rest(sc, u, seed=factor * lin.F)
    assert th.status == "ok" and th.onset == "hopf" and not th.seed_held
    assert not th.F_lo <= factor * lin.F <= th.F_hi
    assert th.F_hi - th.F_lo <= RTOL * th.F_hi
    assert th.F_lo / FS <= LEIPHOLZ_F * (1 + DISC_N12) and th.F_hi / FS >= LEIPHOLZ_F * (
        1 - DISC_N12)
    assert abs(th.F_cr - wide.F_cr) <= RTOL * wide.F_cr


# --- the study: force.seed ---------------------------------------------------------------------

POINT = {"bc": "cantilever", "direction": "towards-fixed", "slack": None, "drag": "none",
         "method": "bisection"}


def _settings(seed, refine="none"):
    return StudyFile(study="critical",
                     force={"F_max": 100.0, "bracket": [0.5, 40.0], "rtol": RTOL, "seed": seed},
                     solver={"n_elements": N, "t_max": 160.0, "refine": refine})


def test_study_seed_linear(cantilever):
    """force.seed: linear seeds from the linear onset of the point's own scene; the seed holds
    for the cantilever, so the row took at most 4 integrations."""
    _, _, lin, wide = cantilever
    row = run_point(dict(POINT), _settings("linear"))
    assert row["F_seed"] == pytest.approx(lin.F, rel=1e-4)
    assert row["seed_held"] == 1 and row["n_runs"] <= 4
    assert row["F_cr_lo"] <= row["F_seed"] * (1 + 1e-4) <= row["F_cr_hi"] * (1 + 2e-4)
    assert abs(row["F_cr"] - wide.F_cr) <= RTOL * wide.F_cr
    assert "seeded from the linear onset" in row["accuracy"]
    assert len(json.loads(row["evidence"])) == row["n_runs"]


def test_study_default_does_not_seed(monkeypatch):
    """The default (seed: none) never calls the linear method: the rest threshold stays an
    independent witness of it."""
    def boom(*args, **kwargs):
        raise AssertionError("seed: none called the linear onset")
    monkeypatch.setattr(_study, "linear_onset", boom)
    monkeypatch.setattr(_study, "_onset", boom)     # nor its per-process cache
    row = run_point(dict(POINT), StudyFile(
        study="critical", force={"F_max": 100.0, "bracket": [2.1, 2.3], "rtol": 0.04},
        solver={"n_elements": N, "t_max": 160.0}))
    assert math.isnan(row["F_seed"]) and row["seed_held"] == -1 and math.isfinite(row["F_cr"])

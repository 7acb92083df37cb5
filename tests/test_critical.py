"""Critical follower force against the Leipholz column, the damped Leipholz value, and the two
methods against each other on the paper's pre-stressed rods."""

import math

import pytest

from rodsweep.solve.statics import base_state
from rodsweep.solve.critical import bisect_threshold
from rodsweep.schema import StudyFile
from rodsweep.studies.critical import run_point
from rodsweep.model.solver import Solver
from rodsweep.model.scene import Perturbation, Rod, paper_scene
from rodsweep.solve.stability import onset

ROD = Rod()
FS = ROD.force_scale
LEIPHOLZ_F, LEIPHOLZ_OMEGA = 40.05, 11.03      # F L^3/EI and Omega, no damping
DAMPED_F = 52.0                                 # Table 1 with [S] taken literally (physics.md)
N = 50


def _linear(bc, drag, slack=0.0, direction="towards-fixed", F_max=100.0):
    sc = paper_scene(bc, slack=slack, drag=drag, direction=direction)
    return onset(sc, base_state(sc, N).u, F_max=F_max)


def _bisection(bc, drag, slack=0.0, direction="towards-fixed", F_max=100.0):
    sc = paper_scene(bc, slack=slack, drag=drag, direction=direction,
                     perturbation=Perturbation(1e-3, 0.5))
    return bisect_threshold(sc, base_state(sc, N).u, solver=Solver(n_elements=N),
                            bracket=(0.5, 40.0), F_max=F_max, rtol=0.005, t_end=40.0,
                            t_max=400.0, save_dt=0.05)


@pytest.mark.parametrize("drag", ["none", "morrison"])
def test_leipholz_linear(drag):
    on = _linear("cantilever", drag)
    assert on.kind == "hopf"
    assert on.F / FS == pytest.approx(LEIPHOLZ_F, rel=5e-3)
    assert on.omega * ROD.time_scale == pytest.approx(LEIPHOLZ_OMEGA, rel=1e-2)
    assert not on.linear_drag


def test_damped_leipholz_linear():
    on = _linear("cantilever", "stokes")
    assert on.kind == "hopf" and on.linear_drag
    assert on.F / FS == pytest.approx(DAMPED_F, rel=1e-2)


@pytest.mark.parametrize("drag, ref, rel", [("none", LEIPHOLZ_F, 0.015),
                                            ("stokes", DAMPED_F, 0.02)])
def test_bisection_against_literature(drag, ref, rel):
    th = _bisection("cantilever", drag)
    assert th.status == "ok" and th.onset == "hopf"
    assert th.F_cr / FS == pytest.approx(ref, rel=rel)
    assert th.F_hi - th.F_lo <= 0.005 * th.F_hi * 1.0001


@pytest.mark.slow
def test_bisection_leipholz_with_morrison():
    th = _bisection("cantilever", "morrison")
    assert th.onset == "hopf"
    assert th.F_cr / FS == pytest.approx(LEIPHOLZ_F, rel=0.015)


def _agree(bc, slack):
    lin = _linear(bc, "morrison", slack=slack, F_max=40.0)
    bis = _bisection(bc, "morrison", slack=slack)
    assert bis.status == "ok"
    assert bis.onset == lin.kind
    assert bis.F_cr == pytest.approx(lin.F, rel=0.02)
    return lin.F


@pytest.mark.parametrize("bc", ["FF", "PF"])
def test_methods_agree_on_prestressed_rods(bc):
    """Fast CI version of the slack sweep: one slack per end condition."""
    _agree(bc, 0.3)


@pytest.mark.slow
@pytest.mark.parametrize("bc", ["FF", "PF"])
def test_methods_agree_over_the_slack_range(bc):
    values = [_agree(bc, s) for s in (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)]
    assert all(b > a for a, b in zip(values, values[1:]))   # F_cr rises with slack


def test_paper_findings_fast():
    """F_cr rises with slack, FF above PF, and (a fold) is the same for every drag law."""
    ff = [_linear("FF", "morrison", slack=s, F_max=40.0).F for s in (0.1, 0.3, 0.5)]
    pf = [_linear("PF", "morrison", slack=s, F_max=40.0).F for s in (0.1, 0.3, 0.5)]
    assert ff[0] < ff[1] < ff[2] and pf[0] < pf[1] < pf[2]
    assert all(f > p for f, p in zip(ff, pf))
    stokes = _linear("PF", "stokes", slack=0.3, F_max=40.0)
    assert stokes.F == pytest.approx(pf[1], rel=1e-6)


def test_pf_pushed_towards_the_pin_does_not_flap():
    lin = _linear("PF", "morrison", slack=0.3, direction="away-from-fixed", F_max=20.0)
    assert lin.kind == "none" and math.isnan(lin.F) and lin.F_searched >= 20.0
    bis = _bisection("PF", "morrison", slack=0.3, direction="away-from-fixed", F_max=20.0)
    assert bis.onset == "none" and math.isnan(bis.F_cr)


def test_run_point_row():
    settings = StudyFile(study="critical", force={"F_max": 30.0, "bracket": [0.5, 30.0]},
                         solver={"n_elements": 30})
    row = run_point({"bc": "PF", "direction": "towards-fixed", "slack": 0.2, "drag": "morrison",
                     "method": "linear"}, settings)
    assert row["onset"] == "fold" and 5.0 < row["F_cr"] < 15.0
    assert row["F_cr_lo"] <= row["F_cr"] <= row["F_cr_hi"]
    assert row["F_cr_norm"] == pytest.approx(row["F_cr"] / FS)
    assert row["linear_drag"] == 0 and "no drag term" in row["evidence"]


def test_downward_sweep_hysteresis():
    """Supercritical Hopf (cantilever, [S]): flapping stops where it starts (within the step of
    the downward sweep). PF at a fold: flapping, once started, persists below the largest force
    at which the base state was found stable."""
    sc = paper_scene("cantilever", drag="stokes", perturbation=Perturbation(1e-3, 0.5))
    th = bisect_threshold(sc, base_state(sc, 40).u, solver=Solver(n_elements=40),
                          bracket=(1.0, 20.0), F_max=40.0, rtol=0.01, downward=True,
                          t_end=40.0, t_max=400.0, save_dt=0.05)
    assert th.F_off_lo < th.F_cr <= th.F_off * 1.04
    sc = paper_scene("PF", slack=0.3, drag="morrison", perturbation=Perturbation(1e-3, 0.5))
    th = bisect_threshold(sc, base_state(sc, 40).u, solver=Solver(n_elements=40),
                          bracket=(1.0, 20.0), F_max=40.0, rtol=0.01, downward=True,
                          t_end=40.0, t_max=400.0, save_dt=0.05)
    # bistable window: flapping persists at a force where the rest state was found stable
    assert th.onset == "fold" and th.F_off_lo < th.F_off < th.F_lo

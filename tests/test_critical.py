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


def _linear(bc, drag, slack=0.0, direction="towards-fixed", F_max=100.0, n=N):
    sc = paper_scene(bc, slack=slack, drag=drag, direction=direction)
    return onset(sc, base_state(sc, n).u, F_max=F_max)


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


@pytest.mark.slow   # fast version: test_cantilever_both_protocols_find_the_hopf_to_the_bracket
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


@pytest.mark.slow
@pytest.mark.parametrize("bc", ["FF", "PF"])
def test_methods_agree_on_prestressed_rods(bc):
    """One slack per end condition, static protocol against the fold within 2 % (the fast
    checks to the bracket width are test_fold_protocols_fast)."""
    _agree(bc, 0.3)


@pytest.mark.slow
@pytest.mark.parametrize("bc", ["FF", "PF"])
def test_methods_agree_over_the_slack_range(bc):
    values = [_agree(bc, s) for s in (0.05, 0.1, 0.2, 0.3, 0.4, 0.5)]
    assert all(b > a for a, b in zip(values, values[1:]))   # F_cr rises with slack


def test_paper_findings_fast():
    """F_cr rises with slack, FF above PF, and (a fold) is the same for every drag law. N = 24:
    the slack steps change F_cr by 7-8 %; the N = 24 bias (about -3 %, second order in h, of one
    sign at every slack: docs/accuracy.md) does not reorder them."""
    ff = [_linear("FF", "morrison", slack=s, F_max=40.0, n=24).F for s in (0.1, 0.3, 0.5)]
    pf = [_linear("PF", "morrison", slack=s, F_max=40.0, n=24).F for s in (0.1, 0.3, 0.5)]
    assert ff[0] < ff[1] < ff[2] and pf[0] < pf[1] < pf[2]
    assert all(f > p for f, p in zip(ff, pf))
    stokes = _linear("PF", "stokes", slack=0.3, F_max=40.0, n=24)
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


@pytest.mark.slow   # fast version of the PF window: test_orbits.py (branch end vs time integration)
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


# --- the rest protocol (force.start: rest) and error bars (solver.refine: richardson) ---------

import rodsweep.solve.branches as _branches          # noqa: E402
import rodsweep.solve.critical as _critical          # noqa: E402
import rodsweep.solve.stability as _stability        # noqa: E402
from rodsweep.solve.critical import (classify, crossing_force, fold_force,  # noqa: E402
                                     rest_threshold, richardson)

NF = 12          # fast tests: coarse rods, both methods at the same N


def _no_continuation(monkeypatch):
    def boom(*args, **kwargs):
        raise AssertionError("the rest protocol called the continuation")
    for mod in (_branches, _critical):
        monkeypatch.setattr(mod, "static_branch", boom, raising=False)
        monkeypatch.setattr(mod, "state_at_force", boom, raising=False)
    monkeypatch.setattr(_stability, "onset", boom)


def _protocols(bc, drag, slack=0.0, n=NF, rtol=0.01, window=(0.9, 1.03), t_max=160.0,
               monkeypatch=None):
    """(linear onset, rest threshold, static threshold) at n segments; the bisection bracket
    is a window around the expected force (it only saves runs: each protocol expands it when
    it does not straddle its own threshold)."""
    sc = paper_scene(bc, slack=slack, drag=drag, perturbation=Perturbation(1e-3, 0.5))
    u = base_state(sc, n).u
    lin = onset(sc, u, F_max=100.0)
    kw = dict(solver=Solver(n_elements=n), bracket=(window[0] * lin.F, window[1] * lin.F),
              rtol=rtol, F_max=100.0, t_end=40.0, t_max=t_max, save_dt=0.05)
    static = bisect_threshold(sc, u, **kw)
    if monkeypatch is not None:
        _no_continuation(monkeypatch)
    rest = rest_threshold(sc, u, ramp=0.0, downward=False, **kw)
    return lin, rest, static


@pytest.mark.parametrize("drag", ["stokes", "none"])
def test_cantilever_both_protocols_find_the_hopf_to_the_bracket(drag, monkeypatch):
    """The straight cantilever is an equilibrium under any F: rest and static starts coincide,
    and both must find the linear Hopf to within the bracket width (rtol), not 2 %. The rest
    bisection runs with the continuation unavailable (it must not need it)."""
    lin, rest, static = _protocols("cantilever", drag, monkeypatch=monkeypatch)
    assert lin.kind == "hopf"
    for th in (rest, static):
        assert th.status == "ok" and th.onset == "hopf"
        assert th.F_lo <= lin.F * (1 + 1e-9) and lin.F <= th.F_hi * (1 + 1e-9)
        assert abs(th.F_cr - lin.F) <= 0.01 * th.F_hi
    assert all(r.start == "rest" for r in rest.runs)


def test_rest_cantilever_independent_of_continuation(monkeypatch):
    """The same rest bisection with and without the branch code gives the same runs."""
    sc = paper_scene("cantilever", drag="stokes", perturbation=Perturbation(1e-3, 0.5))
    u = base_state(sc, 12).u
    kw = dict(solver=Solver(n_elements=12), bracket=(2.6, 3.3), rtol=0.04, F_max=20.0,
              t_end=40.0, t_max=160.0, save_dt=0.05, ramp=0.0, downward=False)
    free = rest_threshold(sc, u, **kw)
    _no_continuation(monkeypatch)
    blocked = rest_threshold(sc, u, **kw)
    assert [r.as_dict() for r in free.runs] == [r.as_dict() for r in blocked.runs]
    assert blocked.F_cr == free.F_cr and blocked.onset == "hopf"


def _fold_window(bc, drag, n, t_max):
    lin, rest, static = _protocols(bc, drag, slack=0.3, n=n, window=(0.93, 1.02), t_max=t_max)
    assert lin.kind == "fold"
    assert static.status == "ok" and static.onset == "fold"
    assert abs(static.F_cr - lin.F) <= 0.01 * static.F_hi          # static = end of branch
    assert rest.status == "ok" and rest.onset in ("jump", "hopf")
    assert rest.F_lo <= lin.F * (1 + 0.01)                          # rest at or below the fold
    return lin, rest, static


def test_fold_protocols_fast():
    """PF slack 0.3, Morrison: static protocol at the fold, rest protocol at or below it."""
    _fold_window("PF", "morrison", NF, 160.0)


@pytest.mark.slow
@pytest.mark.parametrize("bc", ["FF", "PF"])
@pytest.mark.parametrize("drag", ["none", "stokes", "morrison"])
def test_fold_protocols_every_drag(bc, drag):
    _fold_window(bc, drag, 30, 320.0)


def test_sudden_load_ringing_is_not_flapping():
    """Without drag a suddenly applied F below the fold leaves a ringing about the static
    state under F that never decays: the classifier measures the motion about its own centre,
    so the ringing is 'stable' (motion ringing); a ramp over 10 s makes it much smaller."""
    sc = paper_scene("FF", slack=0.3, drag="none", F=5.0, perturbation=Perturbation(1e-3, 0.5))
    u = base_state(sc.with_(F=0.0), NF).u
    kw = dict(solver=Solver(n_elements=NF), t_end=40.0, t_max=80.0, save_dt=0.05, centre=True)
    sudden = classify(sc, u, **kw)
    ramped = classify(sc, u, ramp=10.0, **kw)
    assert sudden.verdict == "stable" and sudden.motion == "ringing"
    assert ramped.verdict == "stable" and ramped.motion in ("ringing", "rest")
    assert sudden.late_amplitude > 1e-3                 # it does ring (no drag, no decay)
    assert ramped.late_amplitude < 0.3 * sudden.late_amplitude
    # the static-protocol measure (displacement from the start) would see the offset too
    assert sudden.offset > 1e-3


def _refined_fold(bc, N):
    sc = paper_scene(bc, slack=0.3, drag="morrison")
    F = {n: fold_force(sc, base_state(sc, n).u, F_max=60.0) for n in (N // 2, N, 2 * N)}
    return sc, richardson(F[N // 2], F[N], F[2 * N])


def _check_refined_fold(bc, N, n_ref, order=(1.9, 2.1)):
    """Refined fold at N (levels N/2, N, 2N) against an independent fine reference (the
    Richardson value of n_ref and 2 n_ref, >= 100x more accurate than the value tested):
    within 0.1 %, order measured 2, error estimate within 3x of the true error."""
    sc, r = _refined_fold(bc, N)
    Fa, Fb = (fold_force(sc, base_state(sc, n).u, F_max=60.0) for n in (n_ref, 2 * n_ref))
    ref = Fb + (Fb - Fa) / 3
    true = abs(r.value - ref)
    assert true / ref < 1e-3
    assert order[0] < r.order < order[1]
    assert true / 3 <= r.err <= 3 * true
    return r, ref


@pytest.mark.parametrize("bc", ["FF", "PF"])
def test_richardson_fold_fast(bc):
    _check_refined_fold(bc, 20, 40, order=(1.8, 2.2))   # N = 10 is not yet asymptotic


@pytest.mark.slow
@pytest.mark.parametrize("bc", ["FF", "PF"])
def test_richardson_fold_at_study_resolution(bc):
    r, ref = _check_refined_fold(bc, 50, 200)
    assert abs(r.levels[1] / ref - 1) > 3e-3        # unrefined N = 50 is 0.3-0.8 % low


def test_richardson_cantilever_against_leipholz():
    """Leipholz (40.05) and damped (52.0) from N = 10/20/40; true error against a fine
    reference (Richardson of 40/80, ~16x more accurate); error estimate within
    3x of it."""
    for drag, lit in (("none", LEIPHOLZ_F), ("stokes", DAMPED_F)):
        sc = paper_scene("cantilever", drag=drag)
        F = {n: crossing_force(sc, base_state(sc, n).u, F_guess=lit * FS) / FS
             for n in (10, 20, 40, 80)}
        r = richardson(F[10], F[20], F[40])
        ref = richardson(F[20], F[40], F[80]).value
        assert r.value / lit == pytest.approx(1, abs=1e-3)
        true = abs(r.value - ref)
        assert true / 3 <= r.err <= 3 * true
        assert 1.9 < r.order < 2.1


def test_refined_row_reports_its_error():
    settings = StudyFile(study="critical", force={"F_max": 30.0, "bracket": [0.5, 30.0]},
                         solver={"n_elements": 10, "refine": "richardson"})
    row = run_point({"bc": "PF", "direction": "towards-fixed", "slack": 0.3, "drag": "morrison",
                     "method": "linear"}, settings)
    assert row["onset"] == "fold" and row["protocol"] == "linear"
    assert row["F_cr_err"] > 0 and row["F_cr_coarse"] < row["F_cr_fine"] < row["F_cr"]
    assert 1.8 < row["order"] < 2.2 and "richardson" in row["accuracy"]


def test_refined_bisection_row_and_both_protocols():
    """A bisection row with refine: richardson and both protocols: F_cr extrapolated from N
    and 2N with the propagated bracket error; F_rest and F_static both filled."""
    settings = StudyFile(study="critical",
                         force={"F_max": 10.0, "bracket": [2.6, 3.2], "rtol": 0.04,
                                "start": ["rest", "static"]},
                         solver={"n_elements": 8, "refine": "richardson", "t_max": 160.0})
    row = run_point({"bc": "cantilever", "direction": "towards-fixed", "slack": None,
                     "drag": "stokes", "method": "bisection"}, settings)
    assert row["protocol"] == "rest" and row["onset"] == "hopf"
    assert math.isfinite(row["F_rest"]) and math.isfinite(row["F_static"])
    assert row["F_cr_coarse"] == row["F_rest"] and math.isfinite(row["F_cr_fine"])
    assert row["F_cr"] == pytest.approx(row["F_cr_fine"] + (row["F_cr_fine"] -
                                                            row["F_cr_coarse"]) / 3)
    assert 0 < row["F_cr_err"] < 0.05 * row["F_cr"] and row["t_simulated"] > 0
    assert DAMPED_F * FS == pytest.approx(row["F_cr"], rel=0.05)


# --- the dense linear algebra of the linear method against slower independent references ---------
import numpy as np                                    # noqa: E402
import scipy.linalg as sla                            # noqa: E402
import scipy.sparse.linalg as spla                    # noqa: E402

from rodsweep.model.linalg import null_space           # noqa: E402
from rodsweep.model.state import jacobian             # noqa: E402
from rodsweep.solve.branches import state_at_force    # noqa: E402
from rodsweep.solve.statics import increment_error, newton_static  # noqa: E402


def test_null_space_by_qr_is_the_svd_kernel_and_falls_back_when_rank_deficient():
    rng = np.random.default_rng(3)
    G = rng.standard_normal((30, 47))
    Z = null_space(G)
    Zs = sla.null_space(G)
    assert Z.shape == Zs.shape == (47, 17)
    np.testing.assert_allclose(Z.T @ Z, np.eye(17), atol=1e-12)
    np.testing.assert_allclose(G @ Z, 0.0, atol=1e-12)
    np.testing.assert_allclose(Z @ Z.T, Zs @ Zs.T, atol=1e-12)   # the same subspace
    Gd = np.vstack([G, G[:1] + G[1:2]])          # a dependent row: rank 30 of 31 rows
    Zd = null_space(Gd)
    assert Zd.shape == (47, 17)
    np.testing.assert_allclose(Gd @ Zd, 0.0, atol=1e-11)


def _reference_spectrum(scene, u):
    """The linearization's eigenvalues through other building blocks: sparse Jacobians made
    dense, the SVD null space, and the generalized eigenproblem of the first-order pencil
    (no inverse of the reduced mass matrix)."""
    n = u.shape[0]
    q, cons, dyn = _stability._index_sets(n, scene)
    Kd, Cd, Md = (jacobian(scene, u, ck=k, cv=v, ca=a)[1].toarray()
                  for k, v, a in ((1, 0, 0), (0, 1, 0), (0, 0, 1)))
    Z = sla.null_space(Kd[np.ix_(cons, q)])
    pos = {int(i): j for j, i in enumerate(q)}
    Ze = Z[[pos[int(i)] for i in dyn]]
    Kr, Cr, Mr = (Ze.T @ X[np.ix_(dyn, q)] @ Z for X in (Kd, Cd, Md))
    m = Z.shape[1]
    I, O = np.eye(m), np.zeros((m, m))
    return sla.eigvals(np.block([[O, I], [-Kr, -Cr]]), np.block([[I, O], [O, Mr]]))


@pytest.mark.parametrize("bc, slack, drag, F", [("FF", 0.3, "morrison", 10.0),
                                                ("PF", 0.1, "stokes", 7.0),
                                                ("cantilever", 0.0, "none", 3.0)])
def test_spectrum_and_static_newton_against_references(bc, slack, drag, F):
    """spectrum() (banded assembly made dense, QR null space, eigvals of M^-1 pencil) gives the
    reference's eigenvalues to rounding; newton_static (banded LU) converges to the state that
    Newton with scipy's sparse LU converges to."""
    sc = paper_scene(bc, slack=slack, drag=drag, F=F)
    u0 = base_state(sc, 20).u
    u = state_at_force(sc, u0, F)
    mu = _stability.spectrum(sc, u).mu
    ref = _reference_spectrum(sc, u)
    ref = ref[np.isfinite(ref)]
    assert len(mu) == len(ref)
    dist = np.abs(mu[:, None] - ref[None, :])
    scale = np.maximum(np.abs(mu), 1.0)
    assert np.max(dist.min(axis=1) / scale) < 1e-8
    assert np.max(dist.min(axis=0) / np.maximum(np.abs(ref), 1.0)) < 1e-8
    guess = u + 1e-3 * sc.rod.L * np.sin(np.arange(u.shape[0]))
    ub, ok, _ = newton_static(sc, guess, tol=1e-12, F=F)
    us = guess.copy()
    for _ in range(25):
        R, J = jacobian(sc, us, F=F)
        du = spla.spsolve(J.tocsc(), -R)
        us += du
        if increment_error(du, sc.rod.L) < 1e-12:
            break
    assert ok and increment_error(ub - us, sc.rod.L) < 1e-10


@pytest.mark.parametrize("bc, slack, drag, direction", [("FF", 0.3, "morrison", "towards-fixed"),
                                                        ("PF", 0.1, "none", "towards-fixed"),
                                                        ("FF", 0.05, "stokes", "away-from-fixed")])
def test_fold_walks_checked_at_their_end_give_the_full_scan_onset(bc, slack, drag, direction):
    """The fold path of onset() takes the spectrum of each fine walk at its last point before
    the fold only (its first points lie between coarse points found stable): the same onset,
    bracket and kind as the spectra of every fine point, with a fraction of the spectra."""
    sc = paper_scene(bc, slack=slack, drag=drag, direction=direction)
    u0 = base_state(sc, 20).u
    quick = onset(sc, u0, F_max=60.0)
    full = onset(sc, u0, F_max=60.0, scan_fold_walks=True)
    assert quick.kind == full.kind == "fold"
    assert (quick.F, quick.F_lo, quick.F_hi) == (full.F, full.F_lo, full.F_hi)
    assert quick.evaluations < 0.5 * full.evaluations

"""Pre-stressed base states against the exact elastica, an independent BVP solution, the Euler
loads, and the dynamics that must leave them at rest."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from rodsweep.solve.statics import BaseStateError, base_state, buckled_state, describe
from rodsweep.solve.branches import static_branch
from rodsweep.model.solver import Solver
from rodsweep.solve.integrate import integrate
from rodsweep.model.state import rest_state
from rodsweep.model.scene import Rod, paper_scene

ROD = Rod()
N_DEFAULT = 200   # the basestate study's default resolution (rodsweep.config)


def _elastica_ff(slack):
    """Clamped-clamped first mode: P L^2/EI = 16 K(p)^2, slack = 2 (1 - E/K), w_mid/L = p/K."""
    p = brentq(lambda p: 2 * (1 - ellipe(p * p) / ellipk(p * p)) - slack, 1e-12, 1 - 1e-12)
    K = ellipk(p * p)
    return 16 * K**2, p / K


def _ff(slack, N):
    eq = buckled_state(paper_scene("FF", slack=slack), N)
    d = eq.summary()
    return -d["RLx"] * ROD.L**2 / ROD.EI, d["max_deflection"] / ROD.L


@pytest.mark.parametrize("slack", [0.05, 0.1, 0.2, 0.3, 0.4, 0.5])
def test_ff_matches_exact_elastica(slack):
    P, w = _ff(slack, N_DEFAULT)
    P_ex, w_ex = _elastica_ff(slack)
    assert P == pytest.approx(P_ex, rel=1e-4)
    assert w == pytest.approx(w_ex, rel=1e-4)


def test_ff_converges_at_second_order():
    P_ex, w_ex = _elastica_ff(0.3)
    Ns = np.array([20, 40, 80, 160])   # even: a node sits at mid-span
    errP = [abs(_ff(0.3, N)[0] - P_ex) for N in Ns]
    errw = [abs(_ff(0.3, N)[1] - w_ex) for N in Ns]
    for err in (errP, errw):
        assert abs(np.polyfit(np.log(1.0 / Ns), np.log(err), 1)[0] - 2.0) < 0.3


@pytest.mark.parametrize("bc, P_euler", [("FF", 4 * math.pi**2), ("PF", 4.493409457909064**2)])
def test_zero_slack_limit_is_the_euler_load(bc, P_euler):
    d = buckled_state(paper_scene(bc, slack=1e-4), N_DEFAULT).summary()
    assert -d["RLx"] * ROD.L**2 / ROD.EI == pytest.approx(P_euler, rel=1e-3)


def _pf_reference(slack):
    """Clamped (s = 0) - pinned (s = L) elastica by scipy's collocation BVP solver, in units
    L = EI = 1: x' = cos th, y' = sin th, th' = k, k' = nx sin th - ny cos th, with the end
    reaction (nx, ny) as unknown parameters; returns P = -nx, max |y|, E_B."""
    k = 4.493409457909064
    s = np.linspace(0, 1, 401)
    z = 1 - s
    th0 = -(np.cos(k * z) - np.cos(k))
    A = math.sqrt(2 * slack / np.trapezoid(th0**2, s))
    th = A * th0
    y0 = np.vstack([np.cumsum(np.cos(th)) / 400, np.cumsum(np.sin(th)) / 400, th, np.gradient(th, s)])

    def f(s, Y, p):
        return np.vstack([np.cos(Y[2]), np.sin(Y[2]), Y[3], p[0] * np.sin(Y[2]) - p[1] * np.cos(Y[2])])

    def bc(a, b, p):
        return np.array([a[0], a[1], a[2], b[0] - (1 - slack), b[1], b[3]])

    sol = solve_bvp(f, bc, s, y0, p=[-k * k, 0.0], tol=1e-10, max_nodes=200000)
    assert sol.success
    ss = np.linspace(0, 1, 20001)
    Y = sol.sol(ss)
    return -sol.p[0], np.abs(Y[1]).max(), 0.5 * np.trapezoid(Y[3] ** 2, ss)


@pytest.mark.parametrize("slack", [0.05, 0.3, 0.5])
def test_pf_matches_independent_bvp_solution(slack):
    P_ref, w_ref, eb_ref = _pf_reference(slack)
    d = buckled_state(paper_scene("PF", slack=slack), N_DEFAULT).summary()
    assert -d["RLx"] * ROD.L**2 / ROD.EI == pytest.approx(P_ref, rel=1e-4)
    assert d["max_deflection"] / ROD.L == pytest.approx(w_ref, rel=1e-4)
    assert d["E_B"] * ROD.L / ROD.EI == pytest.approx(eb_ref, rel=2e-4)


@pytest.mark.parametrize("bc", ["FF", "PF"])
def test_dynamic_run_from_base_state_stays_put(bc):
    sc = paper_scene(bc, slack=0.3, drag="stokes")
    eq = buckled_state(sc, 50)
    tr = integrate(sc, rest_state(eq.u), solver=Solver(n_elements=50), t_end=10.0, save_dt=0.5)
    drift = np.hypot(tr.x - tr.x[0], tr.y - tr.y[0]).max()
    assert tr.ok and drift < 1e-8 * ROD.L


def test_ff_stores_more_bending_energy_than_pf():
    """The paper's Fig. 5b: E_B(FF) > E_B(PF) at every slack."""
    for slack in np.linspace(0.05, 0.5, 10):
        e_ff = buckled_state(paper_scene("FF", slack=slack), 50).summary()["E_B"]
        e_pf = buckled_state(paper_scene("PF", slack=slack), 50).summary()["E_B"]
        assert e_ff > e_pf > 0


def test_either_side_of_the_axis():
    up = buckled_state(paper_scene("FF", slack=0.2), 40, side=1).summary()
    down = buckled_state(paper_scene("FF", slack=0.2), 40, side=-1).summary()
    assert up["y"].max() > 0 > down["y"].min()
    assert np.allclose(up["y"], -down["y"], atol=1e-10)


def test_branch_under_follower_force_passes_its_fold():
    """PF pushed from the pin towards the clamp: the static branch turns back at a fold, which
    pseudo-arclength continuation passes and locates."""
    sc = paper_scene("PF", slack=0.3, drag="morrison")
    br = static_branch(sc, base_state(sc, 40).u, F_max=30.0)
    assert len(br.folds) >= 1
    k = br.first_segment()
    assert br.F[k] <= br.folds[0] + 1e-9 and np.any(br.F[k + 1:] < br.folds[0])


def test_pf_pushed_towards_the_pin_evolves_statically():
    """The paper's Fig. 3: force from the clamp towards the pin gives static shapes that keep
    evolving with F (no fold up to 20 N/m); the branch returns each state."""
    sc = paper_scene("PF", slack=0.3, direction="away-from-fixed", drag="morrison")
    br = static_branch(sc, base_state(sc, 40).u, F_max=20.0)
    assert br.complete and not br.folds
    shapes = [describe(sc.with_(F=F), u)["max_deflection"] for F, u in zip(br.F, br.u)]
    assert abs(shapes[-1] - shapes[0]) > 0.01 * ROD.L


@pytest.mark.parametrize("make, words", [
    (lambda: buckled_state(paper_scene("cantilever"), 20), "both ends"),
    (lambda: buckled_state(paper_scene("FF", slack=0.7), 20), r"slack must lie in \[0, 0.6\]"),
    (lambda: paper_scene("FF", slack=-0.1), "slack"),
    (lambda: paper_scene("PF", slack=1.2), "slack"),
])
def test_bad_base_state_requests_fail_clearly(make, words):
    with pytest.raises((BaseStateError, ValueError), match=words):
        make()

"""Periodic orbits by shooting on the time stepper (rodsweep.solve.orbits): the tangent-linear map
against finite differences, the orbit against plain time integration (an independent method:
FFT period, amplitude, return after one period, attraction / repulsion), the trivial Floquet
multiplier, and F_off against the downward sweep of time integrations."""

import numpy as np
import pytest

from rodsweep import observables as obs
from rodsweep.model.scene import Perturbation, paper_scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import rest_state
from rodsweep.solve import orbits as O
from rodsweep.solve.integrate import integrate
from rodsweep.solve.stability import onset
from rodsweep.solve.statics import base_state

KICK = Perturbation(1e-3, 0.5)


def _orbit(bc, F, *, N, dt, drag="morrison", t_settle=60.0, kick=KICK):
    sc = paper_scene(bc, slack=0.3, F=F, drag=drag, perturbation=kick)
    solver = Solver(n_elements=N, dt=dt)
    eq = base_state(sc, N)
    st, T, how = O.from_integration(sc, rest_state(eq.u), solver=solver, t_settle=t_settle)
    assert how == "ok"
    st.t = 0.0
    orb = O.shoot(sc, st, T, solver=solver)
    assert orb.ok, orb.message
    return sc, solver, orb


@pytest.fixture(scope="module")
def ff16():
    return _orbit("FF", 12.5, N=16, dt=0.02)


def _distance(sc, a, b):
    """Max scaled difference of two states: positions / L, angles, velocities x (T/2pi) / L."""
    k = np.arange(len(a.u)) % 5
    q = k < 3
    w = np.where(k == 2, 1.0, 1.0 / sc.rod.L)
    return float(max(np.abs((a.u - b.u) * w)[q].max(), np.abs((a.v - b.v) * w)[q].max()))


def _transverse_distance(sc, orb, st):
    """Scaled distance of ``st`` from the orbit's section state with the component along the
    flow removed (a perturbation shifts the phase; that component is neutral, multiplier 1):
    configuration / L and velocity x (T/2pi) / L over the free slots."""
    om = O.make_map(sc, Solver(n_elements=orb.state.n_elements, dt=orb.T / orb.n_steps),
                    orb.n_steps)
    ev = O.evaluate(om, orb.state, orb.T, orb.F)
    sc_ = O._scales(om, orb.T)[:2 * om.m]
    f = O.flow_direction(om, ev)[:2 * om.m] * sc_
    f /= np.linalg.norm(f)
    d = (O.pack(om, st) - O.pack(om, orb.state))[:2 * om.m] * sc_
    return float(np.linalg.norm(d - (d @ f) * f))


def test_tangent_map_matches_central_differences():
    sc = paper_scene("PF", slack=0.3, F=9.5, drag="morrison", perturbation=KICK)
    solver = Solver(n_elements=8, dt=0.02)
    tr = integrate(sc, rest_state(base_state(sc, 8).u), solver=solver, t_end=5.0)
    st = tr.final
    st.t = 0.0
    om = O.make_map(sc, solver, 20)
    ev = O.evaluate(om, st, 0.4, 9.5)
    z0 = O.pack(om, st)
    dz = np.random.default_rng(1).standard_normal(len(z0)) * 1e-2
    for d, dT, dF, eps in ((dz, 0.0, 0.0, 1e-5), (0 * dz, 1.0, 0.0, 1e-5), (0 * dz, 0.0, 1.0, 1e-3)):
        J = O.jvp(om, ev, d, dT, dF)
        e1 = O.evaluate(om, O.unpack(om, z0 + eps * d, st), 0.4 + eps * dT, 9.5 + eps * dF)
        e2 = O.evaluate(om, O.unpack(om, z0 - eps * d, st), 0.4 - eps * dT, 9.5 - eps * dF)
        fd = (O.pack(om, e1.end) - O.pack(om, e2.end)) / (2 * eps)
        assert np.abs(fd - J).max() <= 2e-5 * np.abs(fd).max()   # FD truncation ~ eps^2


def test_shooting_period_is_the_integrations_fft_period(ff16):
    sc, solver, orb = ff16
    dt = orb.T / orb.n_steps
    # the same discretization (dt = T/n), started from the base state, integrated to steady state
    tr = integrate(sc, rest_state(base_state(sc, 16).u), solver=Solver(n_elements=16, dt=dt),
                   t_end=120.0, save_dt=dt, s_points=(0.75,))
    t, y = tr.t, tr.points[:, 0, 1]
    late = t >= 60.0
    fe = obs.frequency_fft(t[late], y[late])
    assert fe.quality == "periodic"
    assert abs(1.0 / fe.freq_hz / orb.T - 1) < 1e-4
    assert abs(0.5 * np.ptp(y[late]) / orb.amplitude - 1) < 1e-3   # both sampled at steps


def test_orbit_returns_after_one_period_of_plain_integration(ff16):
    # the orbit is a fixed point of the Newton-converged step map; the plain integration's chord
    # iteration stops at newton_tol, so it runs here with a tolerance well below the distance
    sc, solver, orb = ff16
    dt = orb.T / orb.n_steps
    tr = integrate(sc.with_(perturbation=Perturbation(0.0, 0.5)), orb.state,
                   solver=Solver(n_elements=16, dt=dt, newton_tol=1e-12), t_end=orb.T, init=False)
    assert tr.steps == orb.n_steps
    assert _distance(sc, tr.final, orb.state) < 1e-8


def test_stable_orbit_attracts_a_perturbation(ff16):
    sc, solver, orb = ff16
    assert orb.stable and orb.n_unstable == 0 and orb.mu_max < 1
    st = orb.state.copy()
    st.v[5 * 12 + 1] += 1e-3     # a transverse velocity kick at s = 0.75 L
    dt = orb.T / orb.n_steps
    sc0 = sc.with_(perturbation=Perturbation(0.0, 0.5))
    s16 = Solver(n_elements=16, dt=dt)
    d0 = _transverse_distance(sc, orb, st)
    tr = integrate(sc0, st, solver=s16, t_end=3 * orb.T, init=False)   # 3 n steps
    d3 = _transverse_distance(sc, orb, tr.final)
    assert d0 > 1e-6 and d3 < 0.05 * d0   # floor: the flow direction is O(dt^2) accurate


def test_trivial_multiplier_is_one_with_smooth_drag():
    # Stokes drag is smooth: the discrete map's phase multiplier is 1 to roundoff
    sc0 = paper_scene("cantilever", drag="stokes")
    eq = base_state(sc0, 12)
    on = onset(sc0, eq.u, F_max=10.0)
    assert on.kind == "hopf"
    sc = sc0.with_(F=1.1 * on.F, perturbation=Perturbation(0.1, 0.5))
    solver = Solver(n_elements=12, dt=0.01)
    st, T, how = O.from_integration(sc, rest_state(eq.u), solver=solver, t_settle=120.0)
    st.t = 0.0
    orb = O.shoot(sc, st, T, solver=solver)
    assert orb.ok
    assert abs(orb.trivial - 1) < 1e-6
    first = orb.multipliers.copy()     # ARPACK starts from a fixed vector: the same again
    O.floquet(O.make_map(sc, solver, orb.n_steps), orb, k=len(first))
    assert np.array_equal(orb.multipliers, first)


def test_trivial_multiplier_error_shrinks_with_dt_under_morrison_drag():
    # |u|u is only C^1: the phase multiplier of the discrete map is 1 + O(dt^2) (docs/cycles.md)
    errs = []
    for dt in (0.02, 0.01):
        _, _, orb = _orbit("FF", 12.5, N=12, dt=dt, t_settle=40.0)
        errs.append(abs(orb.trivial - 1))
    assert errs[1] < errs[0] / 2.5
    assert errs[1] < 2e-3


def test_branch_ends_where_time_integration_stops_flapping():
    """Going down, the stable branch ends at a homoclinic orbit (the period grows without
    bound, all nontrivial multipliers stay small): started from the branch's last orbit, time
    integration keeps flapping at its F and comes to rest 3 % below the fitted end F_h."""
    sc, solver, orb = _orbit("FF", 12.5, N=12, dt=0.02, t_settle=40.0)
    br = O.continue_branch(sc, orb, solver=solver, F_min=5.0, F_max=12.6, ds=0.2,
                           max_points=30, T_max=1.6 * orb.T)
    assert br.end_down == "homoclinic"
    assert all(o.stable for o in br.orbits)
    (hom,) = [e for e in br.events if e.kind == "homoclinic"]
    low = br.orbits[0]
    assert hom.F <= low.F
    sc0 = sc.with_(perturbation=Perturbation(0.0, 0.5))
    amp = {}
    for f in (low.F, 0.97 * hom.F):
        tr = integrate(sc0.with_(F=f), low.state, solver=solver, t_end=60.0, save_dt=0.1,
                       s_points=(0.75,), init=False)
        amp[f] = 0.5 * np.ptp(tr.points[tr.t >= 45.0, 0, 1])
    assert amp[low.F] > 0.9 * low.amplitude
    assert amp[0.97 * hom.F] < 1e-2 * low.amplitude


@pytest.mark.slow
@pytest.mark.parametrize("bc,F0", [("FF", 12.5), ("PF", 9.5)])
def test_F_off_inside_the_downward_sweep_bracket(bc, F0):
    from rodsweep.solve.critical import bisect_threshold
    N = 30
    sc, solver, orb = _orbit(bc, F0, N=N, dt=0.01)
    br = O.continue_branch(sc, orb, solver=solver, F_min=0.5 * F0, F_max=F0, ds=0.1,
                           max_points=40)
    F = br.column("F")
    stable = np.array([o.stable for o in br.orbits])
    F_off = min([F[stable].min()] + [e.F for e in br.events if e.kind in ("fold", "homoclinic")])
    sc0 = sc.with_(F=0.0)
    th = bisect_threshold(sc0, base_state(sc0, N).u, solver=solver, bracket=(0.5, 40.0),
                          rtol=0.005, F_max=60.0, t_end=40.0, t_max=320.0, save_dt=0.05,
                          downward=True)
    assert th.F_off_lo <= F_off <= th.F_off * 1.001


def test_cantilever_stokes_branch_tends_to_the_hopf_point():
    """[S] cantilever: the branch continued down from 10 % above the linear onset approaches the
    Hopf point: amplitude^2 linear in F extrapolates to F_cr, the period tends to 2 pi/omega."""
    sc0 = paper_scene("cantilever", drag="stokes")
    N = 12
    eq = base_state(sc0, N)
    on = onset(sc0, eq.u, F_max=10.0)
    sc = sc0.with_(F=1.1 * on.F, perturbation=Perturbation(0.1, 0.5))
    solver = Solver(n_elements=N, dt=0.01)
    st, T, how = O.from_integration(sc, rest_state(eq.u), solver=solver, t_settle=150.0)
    st.t = 0.0
    orb = O.shoot(sc, st, T, solver=solver)
    br = O.continue_branch(sc, orb, solver=solver, F_min=on.F, F_max=1.1 * on.F, ds=0.1,
                           max_points=8)
    F, A, P = br.column("F"), br.column("amplitude"), br.column("T")
    k = np.argsort(F)[:3]
    slope, icpt = np.polyfit(F[k], A[k] ** 2, 1)
    assert slope > 0                                    # supercritical
    assert abs(-icpt / slope / on.F - 1) < 5e-3
    assert abs(P[k[0]] * on.omega / (2 * np.pi) - 1) < 1e-2

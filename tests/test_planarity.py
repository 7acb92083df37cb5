"""Does the planar answer hold? The out-of-plane checks (rodsweep.solve.planarity) against
closed forms, against the full 3D linearization, and against nonlinear 3D time integration."""

import math

import numpy as np
import pytest

from rodsweep.model import rod3d as R3
from rodsweep.model.scene import Perturbation, Rod, paper_scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import rest_state
from rodsweep.observables import classify_motion, growth_rate
from rodsweep.solve.branches import state_at_force
from rodsweep.solve.integrate import integrate
from rodsweep.solve.model3d import integrate3d, kw3d, lift
from rodsweep.solve.motion3d import measure3d
from rodsweep.solve.planarity import embed_state, oop_floquet, oop_onset, oop_static
from rodsweep.solve.stability import onset
from rodsweep.solve.statics import base_state

LEIPHOLZ = 40.05            # F_cr L^3 / EI of the undamped cantilever (physics.md section 7)
BETA_CF = (1.8751, 4.6941)  # cantilever free vibration, beta_n L


def test_blocks_are_the_full_3d_spectrum():
    """In-plane and out-of-plane blocks together are exactly the spectrum of the full 3D
    linearization about a bent planar state (no approximation beyond the discretization)."""
    sc = paper_scene("cantilever", F=1.5, drag="stokes")
    N = 12
    u2 = state_at_force(sc, base_state(sc, N).u, sc.F)
    u3 = lift(sc, u2)
    ip, oop = R3.planar_spectra3d(sc, u3, **kw3d(sc))
    full = R3.spectrum3d(sc, u3, **kw3d(sc))
    both = np.concatenate([ip.mu, oop.mu, oop.neutral])
    key = lambda z: (round(z.real, 6), round(z.imag, 6))   # noqa: E731
    a, b = sorted(full.mu, key=key), sorted(both, key=key)
    assert len(a) == len(b)
    assert np.allclose(a, b, rtol=1e-8, atol=1e-8 * np.abs(full.mu).max())


def test_out_of_plane_free_vibration_matches_beta_n_l():
    """At F = 0 the out-of-plane bending frequencies of a round cantilever are the in-plane
    beta_n L values; with I1 = 2 I they are sqrt(2) higher (the rotary inertia is kept: it shifts
    them by ~1e-6; the tolerance 0.5 % is the discretization's at N = 40)."""
    N = 40
    for factor in (1.0, 2.0):
        rod = Rod(I1=factor * Rod().I)
        sc = paper_scene("cantilever", rod=rod)
        res_ip, res_oop = R3.planar_spectra3d(sc, lift(sc, base_state(sc, N).u), **kw3d(sc))
        w = np.sort(np.abs(res_oop.mu.imag[res_oop.mu.imag > 1e-9]))
        scale = math.sqrt(factor * rod.EI / (rod.m * rod.L**4))
        for beta, got in zip(BETA_CF, w[:2]):
            assert got == pytest.approx(beta**2 * scale, rel=5e-3)


def test_leipholz_double_hopf_and_its_split():
    """For a round rod the out-of-plane pair crosses at the in-plane Leipholz load and frequency
    (the straight state: the two blocks are the same problem); with I1 = 2 I the out-of-plane
    load doubles (F_cr L^3 / (E I1) is again Leipholz's)."""
    N = 20
    sc = paper_scene("cantilever")
    base = base_state(sc, N).u
    ip = onset(sc, base, F_max=4.0, rtol=1e-9)
    oop = oop_onset(sc, base, F_max=4.0, rtol=1e-9)
    assert ip.kind == oop.kind == "hopf"
    assert oop.F == pytest.approx(ip.F, rel=1e-6)
    # N = 20 is 1.2 % low (second order in h; docs/accuracy.md)
    assert oop.F * sc.rod.L**3 / sc.rod.EI == pytest.approx(LEIPHOLZ, rel=1.5e-2)
    stiff = paper_scene("cantilever", rod=Rod(I1=2 * Rod().I))
    split = oop_onset(stiff, base, F_max=8.0, rtol=1e-7)
    assert split.kind == "hopf"
    assert split.F / ip.F == pytest.approx(2.0, rel=2e-3)
    assert oop_onset(stiff, base, F_max=0.99 * split.F).kind == "none"


def _z_growth(sc, state3, t_end, solver):
    tr = integrate3d(sc, state3, solver=solver, t_end=state3.t + t_end, save_dt=0.02)
    assert tr.ok, tr.message
    z = np.abs(tr.r[:, :, 2]).max(axis=1)
    return tr.t - tr.t[0], z


def test_static_out_of_plane_divergence_grows_at_the_predicted_rate():
    """FF at slack 0.3 just below its in-plane fold: the check calls the planar static state
    unstable out of plane (lateral buckling); a 3D run kicked out of plane grows at the
    predicted rate within 5 %."""
    N = 20
    sc = paper_scene("FF", slack=0.3, drag="morrison")
    base = base_state(sc, N).u
    on = oop_onset(sc, base, F_max=30.0)
    assert on.kind == "divergence"
    F = on.F * 1.01
    scF = sc.with_(F=F)
    u2 = state_at_force(scF, base, F)
    res = oop_static(scF, u2)
    assert not res.stable and res.growth > 0.1
    st = R3.rest_state3d(lift(scF, u2))
    nodes, _ = R3._idx(N)
    st.v[nodes[1:-1] + 2] = 1e-8 * np.sin(np.pi * np.arange(1, N) / N)
    t, z = _z_growth(scF, st, 8.0, Solver(n_elements=N, dt=0.005))
    keep = (t > 2.0) & (z < 1e-3)
    g = growth_rate(t[keep], z[keep])
    assert g.rate == pytest.approx(res.growth, rel=0.05)


def _planar_cycle(bc, slack, F, drag, N):
    sc = paper_scene(bc, slack=slack, F=F, drag=drag, perturbation=Perturbation(1e-3, 0.5))
    solver = Solver(n_elements=N, dt=0.01)
    base = base_state(sc, N).u
    u = state_at_force(sc, base, F)
    tr = integrate(sc, rest_state(base if u is None else u), solver=solver, t_end=120.0)
    assert tr.ok
    y = tr.points[:, -1, 1]
    from rodsweep.observables import frequency_fft
    est = frequency_fft(tr.t[tr.t > 80], y[tr.t > 80])
    assert est.quality == "periodic"
    return sc, solver, tr.final, 1.0 / est.freq_hz


def test_unstable_planar_cycle_grows_out_of_plane_at_the_floquet_rate():
    """Planar flapping of FF (slack 0.3, F = 20 N/m, Morrison drag) has an out-of-plane
    multiplier far above 1; a 3D run from the cycle with a tiny out-of-plane kick grows as
    |multiplier|^(t / T) within 5 %."""
    N = 20
    sc, solver, final, T = _planar_cycle("FF", 0.3, 20.0, "morrison", N)
    fl = oop_floquet(sc, final, T, solver=solver, settle_periods=2)
    assert not fl.stable and fl.multiplier_max > 10 and fl.planar_drift < 1e-12
    again = oop_floquet(sc, final, T, solver=solver, settle_periods=2)   # ARPACK's fixed start
    assert np.array_equal(again.multipliers, fl.multipliers)
    st = embed_state(final)
    nodes, _ = R3._idx(N)
    st.v[nodes[1:-1] + 2] = 1e-9 * np.sin(np.pi * np.arange(1, N) / N)
    t, z = _z_growth(sc, st, 4 * T, solver)
    keep = (t > T) & (z < 1e-3)
    g = growth_rate(t[keep], z[keep])
    assert g.rate == pytest.approx(math.log(fl.multiplier_max) / T, rel=0.05)


@pytest.mark.slow
def test_stable_planar_cycle_decays_out_of_plane_at_the_floquet_rate():
    """Just above the damped Hopf of the cantilever with linear drag ([S], F = 3.3 N/m against
    the onset 2.97 N/m) planar flapping is stable out of plane: a kicked 3D run decays as
    |multiplier|^(t / T) within 5 %."""
    N = 20
    sc, solver, final, T = _planar_cycle("cantilever", 0.0, 3.3, "stokes", N)
    fl = oop_floquet(sc, final, T, solver=solver, settle_periods=2)
    assert fl.stable and fl.multiplier_max < 0.5
    st = embed_state(final)
    nodes, _ = R3._idx(N)
    st.v[nodes[1:] + 2] = 1e-6 * (np.arange(1, N + 1) / N) ** 2
    tr = integrate3d(sc, st, solver=solver, t_end=st.t + 4 * T, save_dt=0.02)
    assert tr.ok
    # the distance from planarity: the second singular value of the nodes' (y, z); turning the
    # plane of flapping about the clamp axis (the neutral symmetry mode) leaves it 0
    sig2 = np.array([np.linalg.svd(r[:, 1:], compute_uv=False)[1] for r in tr.r])
    t = tr.t - tr.t[0]
    keep = t > 0.5 * T
    g = growth_rate(t[keep], sig2[keep])
    assert g.rate == pytest.approx(math.log(fl.multiplier_max) / T, rel=0.05)


@pytest.mark.slow
def test_3d_attractor_does_not_depend_on_the_kick():
    """From the unstable planar flapping of the cantilever (F = 20 N/m, Morrison drag), two
    different out-of-plane kicks (size 1e-3 over 0.5 s, 3e-3 over 1 s) reach the same 3D motion
    with the same frequency and amplitude (0.5 %), as model: auto reruns a point."""
    N = 12
    sc, solver, final, T = _planar_cycle("cantilever", 0.0, 20.0, "morrison", N)
    out = []
    for amp, dur in ((1e-3, 0.5), (3e-3, 1.0)):
        kicked = sc.with_(perturbation=Perturbation(amp, dur, "out-of-plane"))
        st = embed_state(final)
        st.t = 0.0
        m = measure3d(kicked, st, solver=solver, t_end=40.0, t_max=120.0, save_dt=0.05)
        out.append(m)
    assert out[0].settled and out[1].settled
    assert out[0].motion == out[1].motion == "whirling"
    assert out[0].freq_hz == pytest.approx(out[1].freq_hz, rel=5e-3)
    assert out[0].amplitude == pytest.approx(out[1].amplitude, rel=5e-3)


@pytest.mark.parametrize("y, z, motion", [
    (lambda w, t: np.cos(w * t) * 0.8, lambda w, t: np.cos(w * t) * 0.6, "planar-flapping"),
    (lambda w, t: np.cos(w * t), lambda w, t: np.sin(w * t), "whirling"),
    (lambda w, t: np.cos(w * t), lambda w, t: 0.5 * np.sin(2 * w * t), "periodic-3d"),
    (lambda w, t: np.cos(w * t), lambda w, t: 0.5 * np.sin(math.sqrt(2) * w * t), "quasi-periodic"),
    (lambda w, t: 1e-6 * np.cos(w * t), lambda w, t: 0 * t, "static"),
])
def test_motion_classes_of_known_paths(y, z, motion):
    t = np.linspace(0.0, 40.0, 4001)
    w = 2 * math.pi * 0.5
    m = classify_motion(t, np.column_stack([0 * t, y(w, t), z(w, t)]), atol=1e-3)
    assert m.motion == motion
    if motion in ("planar-flapping", "whirling", "periodic-3d"):
        assert m.freq_hz == pytest.approx(0.5, rel=1e-6)
    if motion == "quasi-periodic":
        assert sorted([m.freq_hz, m.freq2_hz]) == pytest.approx([0.5, 0.5 * math.sqrt(2)], rel=1e-4)


def test_3d_model_with_bisection_is_refused_when_read():
    from rodsweep.config import ConfigError, parse_study
    with pytest.raises(ConfigError, match=r"x.yaml:2:8: model: .*use model: planar for method: bisection"):
        parse_study("study: critical\nmodel: 3d\nsweep: {method: [linear, bisection]}\n", source="x.yaml")
    assert parse_study("study: critical\nmodel: auto\nsweep: {method: linear}\n").model.model == "auto"


@pytest.mark.parametrize("bc, slack", [("PF", 0.1), ("FF", 0.3)])
def test_oop_fold_walks_checked_at_their_end_give_the_full_scan_onset(bc, slack):
    """oop_onset's fine walks into the fold are checked at their last point with a 3D state
    first (PF 0.1: stable there, no onset; FF 0.3: a lateral divergence just before the fold,
    found by the scan that follows): the same onset as the spectra of every fine point."""
    sc = paper_scene(bc, slack=slack, drag="morrison")
    u0 = base_state(sc, 12).u
    quick = oop_onset(sc, u0, F_max=60.0)
    full = oop_onset(sc, u0, F_max=60.0, scan_fold_walks=True)
    assert (quick.kind, quick.F_searched) == (full.kind, full.F_searched)
    assert quick.F == full.F or (math.isnan(quick.F) and math.isnan(full.F))
    assert quick.kind == ("none" if bc == "PF" else "divergence")

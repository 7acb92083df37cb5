"""Independent frequency references (physics.md section 7): the Hopf frequency of the linear
method against the frequency of a time integration just above onset (and Leipholz's
Omega = 11.03), and free-vibration frequencies of the cantilever against beta_n L = 1.8751,
4.6941, by the linear spectrum and by time integration."""

import math

import numpy as np
import pytest

from rodsweep.model.scene import Perturbation, Rod, paper_scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import rest_state
from rodsweep.solve.integrate import integrate
from rodsweep.solve.stability import onset, spectrum
from rodsweep.solve.statics import base_state, newton_static

ROD = Rod()
T = ROD.time_scale                      # sqrt(m L^4 / EI), s
BETA_L = (1.8751, 4.6941)               # clamped-free
LEIPHOLZ_OMEGA = 11.03


def _peak(t, y, lo, hi):
    """Angular frequency of the largest spectral peak of y in the band [lo, hi] rad/s
    (Hann window, 16x zero padding, parabolic refinement)."""
    y = (y - y.mean()) * np.hanning(len(y))
    n = 16 * len(y)
    P = np.abs(np.fft.rfft(y, n))
    w = 2 * np.pi * np.fft.rfftfreq(n, t[1] - t[0])
    band = np.nonzero((w >= lo) & (w <= hi))[0]
    k = band[np.argmax(P[band])]
    a, b, c = np.log(P[k - 1: k + 2])
    return w[k] + 0.5 * (a - c) / (a - 2 * b + c) * (w[1] - w[0])


def test_cantilever_free_vibration_linear_spectrum():
    sc = paper_scene("cantilever", drag="none")
    mu = spectrum(sc, base_state(sc, 50).u).mu
    om = np.sort(np.unique(np.round(np.abs(mu.imag[mu.imag > 0]), 9)))[:2]
    beta = np.sqrt(om * T)
    assert beta == pytest.approx(BETA_L, rel=2e-3)      # N = 50: second order in h


def test_cantilever_free_vibration_time_integration():
    """The pulse excites modes 1 and 2; their peaks in the tip signal over 120 s."""
    N = 30
    sc = paper_scene("cantilever", drag="none", perturbation=Perturbation(1e-2, 0.5))
    tr = integrate(sc, rest_state(base_state(sc, N).u), solver=Solver(n_elements=N, dt=0.01),
                   t_end=120.0, save_dt=0.02, s_points=(1.0,))
    keep = tr.t > 1.0
    t, y = tr.t[keep], tr.points[keep, 0, 1]
    w1, w2 = (b**2 / T for b in BETA_L)
    assert math.sqrt(_peak(t, y, 0.5 * w1, 2 * w1) * T) == pytest.approx(BETA_L[0], rel=2e-3)
    assert math.sqrt(_peak(t, y, 0.7 * w2, 1.3 * w2) * T) == pytest.approx(BETA_L[1], rel=3e-3)


def test_hopf_frequency_linear_vs_time_integration():
    """The linear Hopf frequency: Leipholz's Omega = 11.03 without drag; with [S] (other modes
    decay, so the growing one is alone) it equals the frequency of the motion that grows from
    rest 2 % above F_cr, measured over the last 60 s of a 120 s run."""
    N = 30
    sc = paper_scene("cantilever", drag="none")
    on = onset(sc, base_state(sc, N).u, F_max=10.0)
    assert on.kind == "hopf" and on.omega * T == pytest.approx(LEIPHOLZ_OMEGA, rel=1e-2)
    sc = paper_scene("cantilever", drag="stokes", perturbation=Perturbation(1e-3, 0.5))
    u = base_state(sc, N).u
    on = onset(sc, u, F_max=10.0)
    F = 1.02 * on.F
    uF, ok, _ = newton_static(sc, u, F=F)
    w_lin = abs(spectrum(sc.with_(F=F), uF).rightmost.imag)
    tr = integrate(sc.with_(F=F), rest_state(u), solver=Solver(n_elements=N), t_end=120.0,
                   save_dt=0.05, s_points=(0.75,))
    keep = tr.t > tr.t[-1] - 60.0
    w = _peak(tr.t[keep], tr.points[keep, 0, 1], 0.5 * on.omega, 2 * on.omega)
    assert ok and tr.ok and on.kind == "hopf"
    assert np.abs(tr.points[:, 0, 1]).max() < 0.01 * ROD.L       # still small: linear regime
    assert w == pytest.approx(w_lin, rel=1e-3)
    assert w == pytest.approx(on.omega, rel=2e-3)

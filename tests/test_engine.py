"""The planar engine against closed forms, conservation laws, convergence orders and an
independent NumPy reference of the discrete equations."""

import math

import numpy as np
import pytest

from rodsweep.model.kernels import rod2d as K
from rodsweep.solve.statics import base_state
from rodsweep.model.state import jacobian
from rodsweep.solve.branches import state_at_force
from rodsweep.model.solver import Solver
from rodsweep.model.state import from_angles, kernel_arrays, rest_state
from rodsweep.solve.integrate import integrate
from rodsweep.model.scene import End, Perturbation, Rod, Scene, paper_scene
from rodsweep.solve.stability import spectrum

ROD = Rod()
OMEGA0 = math.sqrt(ROD.EI / (ROD.m * ROD.L**4))   # rad/s per (beta L)^2


def _bent(sc, N, amp):
    """A smooth large-amplitude initial bend of the cantilever."""
    s = (np.arange(N) + 0.5) / N
    return rest_state(from_angles(sc, amp * s * (2 - s)))


# ---------------------------------------------------------------- free vibration
@pytest.mark.parametrize("bc, betas", [
    ("cantilever", (1.8751, 4.6941)),
    ("FF", (4.7300, 7.8532)),
    ("PF", (3.9266, 7.0686)),
])
def test_natural_frequencies_within_half_percent(bc, betas):
    """First two natural frequencies at N = 50 against beta_n L (Euler-Bernoulli)."""
    sc = paper_scene(bc, slack=0.0)
    eq = base_state(sc, 50)
    w = np.sort(np.abs(spectrum(sc, eq.u).mu.imag))
    w = np.unique(np.round(w, 10))
    for k, b in enumerate(betas):
        assert w[k] == pytest.approx(b**2 * OMEGA0, rel=5e-3)


def _peak(t, y, f_lo, f_hi):
    """Frequency (rad/s) of the largest spectral peak of y in [f_lo, f_hi] rad/s: Hann window,
    zero padding, parabolic interpolation of the log magnitude."""
    n = 1 << 20
    Y = np.log(np.abs(np.fft.rfft((y - y.mean()) * np.hanning(len(y)), n)) + 1e-300)
    w = 2 * np.pi * np.fft.rfftfreq(n, t[1] - t[0])
    band = np.nonzero((w >= f_lo) & (w <= f_hi))[0]
    k = band[np.argmax(Y[band])]
    d = 0.5 * (Y[k - 1] - Y[k + 1]) / (Y[k - 1] - 2 * Y[k] + Y[k + 1])
    return w[k] + d * (w[1] - w[0])


def test_cantilever_free_vibration_in_time_domain():
    """The tip of a cantilever released from a small bend vibrates at beta_1 L = 1.8751 and
    beta_2 L = 4.6941 (time integration, FFT). Rods held at both ends at distance L cannot move
    at finite amplitude when inextensible, so their modes are checked on the linearization."""
    sc = paper_scene("cantilever")
    s = (np.arange(50) + 0.5) / 50
    st = rest_state(from_angles(sc, 1e-4 * (s * (2 - s) + 0.5 * np.sin(3 * np.pi * s / 2))))
    tr = integrate(sc, st, solver=Solver(n_elements=50, dt=0.005, rho_inf=1.0),
                   t_end=200.0, save_dt=0.01)
    y = tr.y[:, -1]
    w1, w2 = 1.8751**2 * OMEGA0, 4.6941**2 * OMEGA0
    assert _peak(tr.t, y, 0.5 * w1, 1.5 * w1) == pytest.approx(w1, rel=5e-3)
    assert _peak(tr.t, y, 0.7 * w2, 1.3 * w2) == pytest.approx(w2, rel=5e-3)


# ---------------------------------------------------------------- convergence orders
def _slope(x, err):
    return np.polyfit(np.log(x), np.log(err), 1)[0]


def _flapping_tip(N, dt):
    """Large-amplitude nonlinear scene: cantilever above flutter (F = 5 N/m, Stokes drag)
    kicked by a strong smooth pulse; the tip swings to ~(4.4, 5.6) m within 4 s."""
    sc = paper_scene("cantilever", F=5.0, drag="stokes", perturbation=Perturbation(20.0, 1.0))
    u = state_at_force(sc, base_state(sc, N).u, sc.F)
    tr = integrate(sc, rest_state(u), solver=Solver(n_elements=N, dt=dt, newton_tol=1e-12),
                   t_end=4.0, save_dt=4.0)
    assert tr.ok
    return np.array([tr.x[-1, -1], tr.y[-1, -1]])


def test_second_order_in_time():
    ref = _flapping_tip(20, 0.0003125)
    assert np.hypot(*ref) > 5.0
    dts = np.array([0.02, 0.01, 0.005, 0.0025])
    err = [np.linalg.norm(_flapping_tip(20, dt) - ref) for dt in dts]
    assert abs(_slope(dts, err) - 2.0) < 0.3


def test_second_order_in_space():
    ref = _flapping_tip(320, 0.0025)
    Ns = np.array([10, 20, 40, 80])
    err = [np.linalg.norm(_flapping_tip(N, 0.0025) - ref) for N in Ns]
    assert abs(_slope(1.0 / Ns, err) - 2.0) < 0.3


# ---------------------------------------------------------------- energy
def test_energy_conserved_without_damping():
    """rho_inf = 1, no drag, no load: total energy constant to 1e-4 over 50 periods."""
    sc = paper_scene("cantilever")
    T1 = 2 * math.pi / (1.8751**2 * OMEGA0)
    tr = integrate(sc, _bent(sc, 50, 0.3), solver=Solver(n_elements=50, dt=0.02, rho_inf=1.0),
                   t_end=50 * T1, save_dt=0.2)
    e = tr.E_B + tr.E_K
    assert tr.ok and np.abs(e / e[0] - 1).max() < 1e-4


@pytest.mark.parametrize("rho_inf", [0.0, 0.5, 0.8, 0.95])
def test_energy_never_increases_with_numerical_damping(rho_inf):
    """rho_inf < 1 dissipates: the energy averaged over each period of the first mode falls
    from period to period, and no sample exceeds E(0) by more than 1e-4 (generalized-alpha
    dissipates an algorithmic energy; the physical one fluctuates at O(dt^2) within a period)."""
    sc = paper_scene("cantilever")
    T1 = 2 * math.pi / (1.8751**2 * OMEGA0)
    tr = integrate(sc, _bent(sc, 30, 0.5), solver=Solver(n_elements=30, dt=0.02, rho_inf=rho_inf),
                   t_end=10 * T1, save_dt=0.02)
    e = tr.E_B + tr.E_K
    k = int(round(T1 / 0.02))
    means = e[: len(e) // k * k].reshape(-1, k).mean(axis=1)
    assert tr.ok and np.all(np.diff(means) < 0)
    assert e.max() <= e[0] * (1 + 1e-4) and e[-1] < e[0]


@pytest.mark.parametrize("bc, slack, F, drag", [("cantilever", 0.0, 5.0, "stokes"),
                                                ("FF", 0.3, 20.0, "morrison")])
def test_energy_balance_closes_at_second_order(bc, slack, F, drag):
    """|E_B + E_K - E(0) - (W_F - D + W_pert)| < 0.5% of W_F over 40 s, ~4x smaller at dt/2."""
    sc = paper_scene(bc, slack=slack, F=F, drag=drag, perturbation=Perturbation(1e-3, 0.5))
    eq = base_state(sc, 50)
    u = state_at_force(sc, eq.u, F)
    res = []
    for dt in (0.01, 0.005):
        tr = integrate(sc, rest_state(eq.u if u is None else u), solver=Solver(n_elements=50, dt=dt),
                       t_end=40.0)
        assert tr.ok and tr.W_F[-1] > 0 and tr.D[-1] > 0
        res.append(np.abs(tr.energy_residual).max() / tr.W_F[-1])
    assert res[0] < 5e-3
    assert 3.0 < res[0] / res[1] < 5.0


def test_length_is_conserved():
    sc = paper_scene("cantilever", F=5.0, drag="stokes", perturbation=Perturbation(1e-2, 0.5))
    tr = integrate(sc, rest_state(base_state(sc, 40).u), solver=Solver(n_elements=40), t_end=20.0)
    seg = np.hypot(np.diff(tr.x, axis=1), np.diff(tr.y, axis=1))
    assert np.abs(seg.sum(axis=1) / sc.rod.L - 1).max() < 1e-6
    assert np.abs(tr.y).max() > 0.5   # the rod really moved


# ---------------------------------------------------------------- Leipholz column
@pytest.mark.parametrize("factor, grows", [(0.97, False), (1.03, True)])
def test_leipholz_threshold(factor, grows):
    """Cantilever, distributed follower load, no drag: F_cr L^3/EI = 40.05 (Leipholz)."""
    from rodsweep.solve.critical import classify
    sc = paper_scene("cantilever", F=factor * 40.05 * ROD.force_scale,
                     perturbation=Perturbation(1e-3, 0.5))
    u = state_at_force(sc, base_state(sc, 50).u, sc.F)
    ev = classify(sc, u, solver=Solver(n_elements=50), t_end=40.0, t_max=200.0, save_dt=0.05)
    assert ev.verdict == ("flapping" if grows else "stable")


# ---------------------------------------------------------------- kernel vs NumPy reference
def _numpy_residual(sc, u, v, acc, t):
    """Independent vectorized transcription of the discrete equations (docs/model.md)."""
    r = sc.rod
    N = (len(u) - 2) // 5
    h = r.L / N
    nodes = np.r_[np.arange(N) * 5, 5 * N]
    x, y = u[nodes], u[nodes + 1]
    th, nx, ny = u[2:5 * N:5], u[3:5 * N:5], u[4:5 * N:5]
    vx, vy = v[nodes], v[nodes + 1]
    ax, ay, ath = acc[nodes], acc[nodes + 1], acc[2:5 * N:5]
    w = np.full(N + 1, h)
    w[[0, -1]] = h / 2
    sF = sc.sigma * sc.F
    tx, ty = np.cos(th), np.sin(th)
    Fx = np.zeros(N + 1)
    Fy = np.zeros(N + 1)
    for a in (slice(0, N), slice(1, N + 1)):   # each segment's follower force, half per node
        Fx[a] += -sF * h / 2 * tx
        Fy[a] += -sF * h / 2 * ty
    phi = np.r_[th[0], 0.5 * (th[:-1] + th[1:]), th[-1]]
    ex, ey = np.cos(phi), np.sin(phi)
    ut, un = vx * ex + vy * ey, -vx * ey + vy * ex
    if sc.drag == "stokes":
        gn, gt = r.c_n * un, r.c_t * ut
    elif sc.drag == "morrison":
        gn, gt = r.c_n * abs(un) * un, r.c_t * abs(ut) * ut
    else:
        gn = gt = 0 * un
    Dx, Dy = -w * (gn * -ey + gt * ex), -w * (gn * ex + gt * ey)
    nxe, nye = np.r_[0, nx, 0], np.r_[0, ny, 0]
    pert = 0.0
    if sc.perturbation.amplitude and t < sc.perturbation.duration:
        pert = sc.perturbation.amplitude * r.force_scale * math.sin(math.pi * t / sc.perturbation.duration)
    Rx = r.m * w * ax - np.diff(nxe) - Fx - Dx
    Ry = r.m * w * ay - np.diff(nye) - Fy - Dy - w * pert * np.linspace(0, 1, N + 1)
    M = np.r_[0.0, r.EI * np.diff(th) / h, 0.0]
    if sc.end0.kind == "clamped":
        M[0] = 2 * r.EI * (th[0] - sc.end0.angle) / h
    if sc.endL.kind == "clamped":
        M[-1] = 2 * r.EI * (sc.endL.angle - th[-1]) / h
    Rth = r.rhoI * h * ath - np.diff(M) - h * (tx * ny - ty * nx)
    Cx, Cy = np.diff(x) - h * tx, np.diff(y) - h * ty
    for i, end in ((0, sc.end0), (N, sc.endL)):
        if end.kind != "free":
            Rx[i], Ry[i] = x[i] - end.x, y[i] - end.y
    R = np.zeros_like(u)
    R[nodes], R[nodes + 1] = Rx, Ry
    R[2:5 * N:5], R[3:5 * N:5], R[4:5 * N:5] = Rth, Cx, Cy
    return R


@pytest.mark.parametrize("bc, drag", [("cantilever", "morrison"), ("FF", "stokes"), ("PF", "none")])
def test_kernel_residual_matches_numpy_reference(bc, drag):
    rng = np.random.default_rng(1)
    sc = paper_scene(bc, slack=0.2, F=3.0, drag=drag, direction="away-from-fixed",
                     perturbation=Perturbation(0.5, 1.0))
    N = 12
    u = from_angles(sc, 0.3 * rng.standard_normal(N))
    u += 0.01 * rng.standard_normal(u.size)
    v, acc = rng.standard_normal(u.size), rng.standard_normal(u.size)
    p, c = kernel_arrays(sc, N)
    R, B = np.empty(u.size), np.empty((u.size, K.BW))
    K.assemble(u, v, acc, 0.3, p, c, 1.0, 0.0, 0.0, 0, R, B)
    assert np.allclose(R, _numpy_residual(sc, u, v, acc, 0.3), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("drag", ["none", "stokes", "morrison"])
def test_jacobians_match_finite_differences(drag):
    """The exact Jacobians (u, v, acc), follower and drag terms included."""
    rng = np.random.default_rng(2)
    sc = paper_scene("cantilever", F=4.0, drag=drag)
    N = 8
    u = from_angles(sc, 0.4 * rng.standard_normal(N)) + 0.01 * rng.standard_normal(5 * N + 2)
    u[3::5][:N] = rng.standard_normal(N)
    v, acc = rng.standard_normal(u.size), rng.standard_normal(u.size)
    for (ck, cv, ca), which in (((1, 0, 0), 0), ((0, 1, 0), 1), ((0, 0, 1), 2)):
        _, J = jacobian(sc, u, v, acc, ck=ck, cv=cv, ca=ca)
        eps = 1e-6
        fd = np.zeros((u.size, u.size))
        for k in range(u.size):
            args = [u.copy(), v.copy(), acc.copy()]
            args[which][k] += eps
            rp, _ = jacobian(sc, *args)
            args[which][k] -= 2 * eps
            rm, _ = jacobian(sc, *args)
            fd[:, k] = (rp - rm) / (2 * eps)
        if which > 0:   # the kernel only fills v/acc columns of position and angle slots
            fd[:, np.arange(u.size) % 5 >= 3] = 0
        assert np.allclose(J.toarray(), fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_band_solve_matches_dense_solve():
    rng = np.random.default_rng(3)
    sc = paper_scene("FF", slack=0.3, F=2.0, drag="stokes")
    u = base_state(sc, 10).u
    p, c = kernel_arrays(sc, 10)
    n = u.size
    R, B = np.empty(n), np.empty((n, K.BW))
    K.assemble(u, rng.standard_normal(n), np.zeros(n), 1e9, p, c, 1.0, 50.0, 1e3, 0, R, B)
    _, J = jacobian(sc, u, None, None)
    dense = np.zeros((n, n))
    for r in range(n):
        for off in range(K.BW):
            col = r + off - K.KL
            if 0 <= col < n:
                dense[r, col] = B[r, off]
    b = rng.standard_normal(n)
    x = b.copy()
    assert K.band_solve(B.copy(), x, n) == K.OK
    assert np.allclose(x, np.linalg.solve(dense, b), rtol=1e-10, atol=1e-12)
    # the same factors through band_factor / band_lu_solve (the chord iterations of a step)
    F, piv, y = B.copy(), np.empty(n, dtype=np.int64), b.copy()
    assert K.band_factor(F, piv, n) == K.OK
    K.band_lu_solve(F, piv, y, n)
    assert np.allclose(y, x, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("p", [1, 2, 3])
def test_spd_band_solve_matches_dense_solve_and_refuses_indefinite(p):
    """Banded Cholesky (the velocity projection's solve) against a dense solve; a matrix that
    is not positive definite is SINGULAR, not a wrong answer."""
    rng = np.random.default_rng(p)
    n = 24
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - p), i + 1):
            A[i, j] = A[j, i] = rng.standard_normal()
    A += (np.abs(A).sum(axis=1).max() + 1.0) * np.eye(n)
    B = np.zeros((n, K.BW))
    for i in range(n):
        for j in range(max(0, i - p), min(n, i + p + 1)):
            B[i, j - i + K.KL] = A[i, j]
    b = rng.standard_normal(n)
    x = b.copy()
    assert K.spd_band_solve(B.copy(), x, n, np.int64(p)) == K.OK
    assert np.allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-14)
    B[n // 2, K.KL] = -1.0
    assert K.spd_band_solve(B, b.copy(), n, np.int64(p)) == K.SINGULAR


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("make, words", [
    (lambda: Solver(n_elements=1), "n_elements"),
    (lambda: Solver(dt=0.0), "dt"),
    (lambda: Solver(dt=-1e-3), "dt"),
    (lambda: Solver(rho_inf=1.5), "rho_inf"),
    (lambda: Solver(rho_inf=-0.1), "rho_inf"),
    (lambda: Rod(E=-1.0), "E"),
    (lambda: Rod(m=0.0), "m"),
    (lambda: End("hinged"), "end kind"),
    (lambda: Scene(drag="linear"), "drag"),
    (lambda: paper_scene("free-free"), "bc"),
    (lambda: paper_scene("FF", slack=1.0), "slack"),
    (lambda: Scene(F=-1.0), "F"),
])
def test_bad_parameters_name_themselves(make, words):
    with pytest.raises(ValueError, match=words):
        make()


def test_newton_failure_is_a_status_not_an_exception():
    """An absurd step on a violent scene ends the run with a status and keeps its samples."""
    sc = paper_scene("cantilever", F=60.0, perturbation=Perturbation(1e-2, 0.5))
    tr = integrate(sc, rest_state(base_state(sc, 20).u),
                   solver=Solver(n_elements=20, dt=0.2, max_newton=3, max_halvings=1),
                   t_end=200.0, save_dt=0.2)
    assert tr.status == "newton-failed" and "Newton" in tr.message
    assert len(tr.t) >= 1 and np.all(np.isfinite(tr.x))

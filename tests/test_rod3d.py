"""Tests of the 3D rod kernel (rodsweep/model/kernels/rod3d.py) and its Python side, by kind:
kernel vs a slow NumPy reference and finite differences; reduction to the planar kernel; closed
forms of the linear spectrum; invariants and power balance; convergence orders by fit."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from rodsweep.model import rod3d as M
from rodsweep.model.kernels import rod2d as K2
from rodsweep.model.kernels import rod3d as K
from rodsweep.model.scene import Perturbation, Rod, paper_scene

ROD = Rod()
FS = ROD.force_scale
T = ROD.time_scale


# ----------------------------------------------------------------------- NumPy reference
def qmul(a, b):
    a0, av = a[..., :1], a[..., 1:]
    b0, bv = b[..., :1], b[..., 1:]
    return np.concatenate([a0 * b0 - np.sum(av * bv, -1, keepdims=True),
                           a0 * bv + b0 * av + np.cross(av, bv)], -1)


def conj(a):
    return a * np.array([1.0, -1.0, -1.0, -1.0])


def d3_of(q):
    """vec(p (0, e_x) conj(p)): the rotated e_x, homogeneous quadratic in p."""
    ex = np.zeros(q.shape[:-1] + (4,), dtype=q.dtype)
    ex[..., 1] = 1.0
    return qmul(qmul(q, ex), conj(q))[..., 1:]


def cstep(f, x, eps=1e-30):
    """Gradient of the real polynomial f at x by complex-step differentiation."""
    g = np.zeros(x.shape)
    for k in np.ndindex(x.shape):
        xc = x.astype(complex)
        xc[k] += 1j * eps
        g[k] = f(xc).imag / eps
    return g


def ref_residual(u, v, acc, t, p, c):
    """Residual of the equations of motion from energies and Lagrange's equations (complex-step
    gradients), written independently of the kernel."""
    N, bc0, bcL, drag = (int(x) for x in c[:4])
    n = u.shape[0]
    L, h, m, sF, cn, ct = p[:6]
    Bw, Jw = p[K.P_B:K.P_B + 3], p[K.P_J:K.P_J + 3]
    r, q, nf = M.positions(u), M.quaternions(u), M.forces(u)
    rv, qd, qdd, ra = M.positions(v), M.quaternions(v), M.quaternions(acc), M.positions(acc)
    lam = u[2 + 11 * np.arange(N) + 10]
    R = np.zeros(n)
    res_r = np.zeros((N + 1, 3))
    res_q = np.zeros((N, 4))
    w = np.full(N + 1, h)
    w[[0, N]] = h / 2
    d3 = d3_of(q)
    pulse = p[K.P_PAMP] * math.sin(math.pi * t / p[K.P_PDUR]) if t < p[K.P_PDUR] else 0.0
    e = p[K.P_PDIR:K.P_PDIR + 3]
    for i in range(N + 1):
        f = np.zeros(3)
        segs = [j for j in (i - 1, i) if 0 <= j < N]
        for j in segs:
            f -= sF * h / 2 * d3[j]
        if drag:
            s = sum(d3[j] for j in segs)
            tt = s / np.linalg.norm(s)
            vt = rv[i] @ tt
            vn = rv[i] - vt * tt
            if drag == 1:
                f -= w[i] * (cn * vn + ct * vt * tt)
            else:
                f -= w[i] * (cn * np.linalg.norm(vn) * vn + ct * abs(vt) * vt * tt)
        f += w[i] * pulse * (i * h / L) * e
        nin = nf[i] if i < N else 0.0
        nout = nf[i - 1] if i > 0 else 0.0
        res_r[i] = m * w[i] * ra[i] - nin + nout - f

    def V(qq):
        E = 0.0
        W = qmul(conj(qq[:-1]), qq[1:])[:, 1:]
        E = E + (2 / h) * np.sum(Bw * W * W)
        if bc0 == K.BC_CLAMPED:
            W0 = qmul(conj(p[K.P_Q0:K.P_Q0 + 4]), qq[0])[1:]
            E = E + (4 / h) * np.sum(Bw * W0 * W0)
        if bcL == K.BC_CLAMPED:
            WL = qmul(conj(qq[-1]), p[K.P_QL:K.P_QL + 4])[1:]
            E = E + (4 / h) * np.sum(Bw * WL * WL)
        return E

    def Tq(qq, qv):   # rotational kinetic energy, Omega = 2 vec(conj(p) p')
        Om = 2 * qmul(conj(qq), qv)[..., 1:]
        return 0.5 * h * np.sum(Jw * Om * Om)

    res_q += cstep(V, q)
    # Lagrange: d/dt dT/dqd - dT/dq, dT/dqd = M(q) qd linear in qd; d/dt by the chain rule
    def Mfun(y):   # M(y) of T = (1/2) x^T M(y) x, by polarization
        return np.array([[_tq_bilinear(Tq, y, ea, eb) for eb in np.eye(4)] for ea in np.eye(4)])

    for j in range(N):
        Mq = Mfun(q[j])
        Mdot = Mfun(q[j] + 1e-30j * qd[j]).imag / 1e-30    # dM/dt along qd (complex step)
        dTdq = cstep(lambda y: Tq(y, qd[j]), q[j])
        res_q[j] += Mq @ qdd[j] + Mdot @ qd[j] - dTdq
        res_q[j] -= cstep(lambda y: h * np.sum(nf[j] * d3_of(y)), q[j])
        res_q[j] += lam[j] * q[j]
    for e_, kind, j, k0 in ((0, bc0, 0, 0), (1, bcL, N - 1, n - 2)):
        if kind == K.BC_HINGE:
            res_q[j, 1] += u[k0]
            res_q[j, 2] += u[k0 + 1]
            R[k0], R[k0 + 1] = q[j, 1], q[j, 2]
        else:
            R[k0], R[k0 + 1] = u[k0], u[k0 + 1]
    for i, kind, o in ((0, bc0, K.P_R0), (N, bcL, K.P_RL)):
        if kind != K.BC_FREE:
            res_r[i] = r[i] - p[o:o + 3]
    nodes = 2 + 11 * np.arange(N + 1)
    seg = 2 + 11 * np.arange(N)
    R[nodes[:, None] + np.arange(3)] = res_r
    R[seg[:, None] + 3 + np.arange(4)] = res_q
    R[seg[:, None] + 7 + np.arange(3)] = r[1:] - r[:-1] - h * d3
    R[seg + 10] = 0.5 * (np.sum(q * q, -1) - 1)
    return R


def _tq_bilinear(Tq, y, ea, eb):
    """ea^T M(y) eb of the quadratic form T(y, x) = (1/2) x^T M(y) x, by polarization."""
    return 0.5 * (Tq(y, ea + eb) - Tq(y, ea - eb))


def _random_case(rng, N, drag, ends, pin, I1=3e-10, I2=5e-10):
    sc = paper_scene("cantilever", F=3.0, drag=drag)
    p, c = M.kernel_arrays3d(sc, N, ends=ends, pin=pin, I1=I1, I2=I2,
                             pert_direction=(0.6, 0.0, 0.8))
    p[K.P_PAMP], p[K.P_PDUR] = 0.3, 1.0
    p[K.P_Q0:K.P_Q0 + 4] = rng.normal(size=4)
    p[K.P_QL:K.P_QL + 4] = rng.normal(size=4)
    n = K.n_unknowns(N)
    return p, c, rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)


CASES = [(d, e, pin) for d in ("none", "stokes", "morrison")
         for e, pin in ((("clamped", "free"), "spherical"), (("clamped", "pinned"), "spherical"),
                        (("pinned", "clamped"), "hinge"), (("free", "free"), "spherical"),
                        (("clamped", "pinned"), "hinge"))]


@pytest.mark.parametrize("drag,ends,pin", CASES)
def test_residual_matches_numpy_reference(drag, ends, pin):
    rng = np.random.default_rng(7)
    N = 4
    p, c, u, v, acc = _random_case(rng, N, drag, ends, pin)
    n = u.shape[0]
    R = np.empty(n)
    K.assemble(u, v, acc, 0.3, p, c, 1.0, 0.0, 0.0, 0, R, np.empty((n, K.BW)))
    Rref = ref_residual(u, v, acc, 0.3, p, c)
    assert np.abs(R - Rref).max() <= 1e-12 * max(1.0, np.abs(Rref).max())


def _dense(B, n):
    A = np.zeros((n, n))
    for r in range(n):
        for k in range(K.BW):
            col = r + k - K.KL
            if 0 <= col < n:
                A[r, col] = B[r, k]
    return A


@pytest.mark.parametrize("drag,ends,pin", CASES)
def test_jacobian_matches_finite_differences(drag, ends, pin):
    rng = np.random.default_rng(11)
    N = 4
    for _ in range(2):
        p, c, u, v, acc = _random_case(rng, N, drag, ends, pin)
        n = u.shape[0]
        qm = M.q_mask(N)
        for mode, (ck, cv, ca) in ((0, (1, 0, 0)), (0, (0, 1, 0)), (0, (0, 0, 1)), (1, (0, 0, 1))):
            B = np.empty((n, K.BW))
            R0 = np.empty(n)
            K.assemble(u, v, acc, 0.3, p, c, ck, cv, ca, mode, R0, B)
            A = _dense(B, n)
            eps = 1e-6 if ck else 1e-4
            Afd = np.zeros((n, n))
            for k in range(n):
                if mode == 1:
                    var = acc if qm[k] else u
                else:
                    var = u if ck else (v if cv else acc)
                Rp, Rm = np.empty(n), np.empty(n)
                old = var[k]
                var[k] = old + eps
                K.assemble(u, v, acc, 0.3, p, c, ck, cv, ca, mode, Rp, np.empty((n, K.BW)))
                var[k] = old - eps
                K.assemble(u, v, acc, 0.3, p, c, ck, cv, ca, mode, Rm, np.empty((n, K.BW)))
                var[k] = old
                Afd[:, k] = (Rp - Rm) / (2 * eps)
            if mode == 0 and not ck:     # multiplier columns carry the weight ck = 0
                A, Afd = A[:, qm], Afd[:, qm]
            assert np.abs(A - Afd).max() <= 3e-8 * max(1.0, np.abs(Afd).max())


@pytest.mark.parametrize("ends,pin", [(("clamped", "free"), "spherical"),
                                      (("pinned", "clamped"), "hinge"),
                                      (("free", "free"), "spherical")])
def test_band_factor_and_lu_solve_match_dense_solve(ends, pin):
    """One factorization of the step's iteration matrix (ck = 1, cv = gamma/(beta dt), ca =
    (1 - am)/((1 - af) beta dt^2) at dt = 0.01) and of the acceleration-level matrix (zero
    diagonal blocks: pivoting needed) serves several right-hand sides; the solutions match
    np.linalg.solve of the band expanded to dense, and band_solve gives the same."""
    rng = np.random.default_rng(5)
    N = 5
    dt = 0.01
    am, af, gamma, beta = K.galpha_coefficients(0.8)
    coef = [(1.0, gamma / (beta * dt), (1 - am) / ((1 - af) * beta * dt * dt), 0),
            (0.0, 0.0, 1.0, 1)]
    for ck, cv, ca, mode in coef:
        p, c, u, v, acc = _random_case(rng, N, "morrison", ends, pin)
        n = u.shape[0]
        B = np.empty((n, K.BW))
        K.assemble(u, v, acc, 0.3, p, c, ck, cv, ca, mode, np.empty(n), B)
        A = _dense(B, n)
        F = B.copy()
        piv, last = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
        assert K.band_factor(F, piv, last, n) == K.OK
        assert np.any(piv != np.arange(n))
        assert np.all(last >= np.arange(n)) and np.all(last <= np.arange(n) + K.KL + K.KU)
        factors = F.copy()
        for _ in range(3):
            b = rng.normal(size=n)
            x = b.copy()
            K.band_lu_solve(F, piv, last, x, n)
            ref = np.linalg.solve(A, b)
            assert np.abs(x - ref).max() <= 1e-9 * np.abs(ref).max()
            assert np.abs(A @ x - b).max() <= 1e-13 * np.abs(A).max() * np.abs(x).max()
            y = b.copy()
            assert K.band_solve(B.copy(), y, n) == K.OK
            assert np.array_equal(x, y)
        assert np.array_equal(F, factors)


# ----------------------------------------------------------------------- planar reduction
def _arrays2d(sc, N):
    """rod2d's p, c of a scene (written out here so the test does not depend on the planar
    front door)."""
    r = sc.rod
    p = np.zeros(K2.P_SIZE)
    p[K2.P_L], p[K2.P_H], p[K2.P_M], p[K2.P_EI], p[K2.P_RHOI] = r.L, r.L / N, r.m, r.EI, r.rhoI
    p[K2.P_FS] = sc.sigma * sc.F
    p[K2.P_CN], p[K2.P_CT] = r.c_n, r.c_t
    p[K2.P_X0], p[K2.P_Y0], p[K2.P_TH0] = sc.end0.x, sc.end0.y, sc.end0.angle
    p[K2.P_XL], p[K2.P_YL], p[K2.P_THL] = sc.endL.x, sc.endL.y, sc.endL.angle
    p[K2.P_PAMP] = sc.perturbation.amplitude * r.force_scale
    p[K2.P_PDUR] = sc.perturbation.duration
    codes = {"free": K2.BC_FREE, "pinned": K2.BC_PINNED, "clamped": K2.BC_CLAMPED}
    c = np.zeros(K2.C_SIZE, dtype=np.int64)
    c[K2.C_N], c[K2.C_BC0], c[K2.C_BCL] = N, codes[sc.end0.kind], codes[sc.endL.kind]
    c[K2.C_DRAG] = {"none": 0, "stokes": 1, "morrison": 2}[sc.drag]
    return p, c


def _run2d(sc, u0, N, dt, n_steps, every, rho_inf=0.8):
    """rod2d trajectory by its step and projection kernels: saved u (n_save, 5N+2), E (n_save)."""
    p, c = _arrays2d(sc, N)
    n = u0.shape[0]
    u, v, acc = u0.copy(), np.zeros(n), np.zeros(n)
    R, B = np.empty(n), np.empty((n, K2.BW))
    assert K2.initial_acceleration(u, v, 0.0, p, c, R, B, acc) == K2.OK
    a = acc.copy()
    e2 = np.empty(2)
    out, E = [u.copy()], []
    K2.energies(u, v, p, c, e2)
    E.append(e2.sum())
    t = 0.0
    for s in range(n_steps):
        st, _ = K2.step(u, v, a, acc, t, dt, p, c, rho_inf, 1e-10, 12, R, B, False, B,
                        np.empty(0, dtype=np.int64), np.zeros(2))
        assert st == K2.OK
        K2.project_velocity(u, v, p, c, B, R)
        t += dt
        if (s + 1) % every == 0:
            out.append(u.copy())
            K2.energies(u, v, p, c, e2)
            E.append(e2.sum())
    return np.array(out), np.array(E)


def _planar_of(u3):
    """rod2d vector (x, y, theta, nx, ny) of a planar 3D vector."""
    N = M.n_elements_of(u3)
    r, th, nf = M.positions(u3), M.planar_angles(u3), M.forces(u3)
    u = np.zeros(5 * N + 2)
    u[0:5 * N:5], u[1:5 * N:5], u[2:5 * N:5] = r[:N, 0], r[:N, 1], th
    u[3:5 * N:5], u[4:5 * N:5] = nf[:, 0], nf[:, 1]
    u[5 * N], u[5 * N + 1] = r[N, 0], r[N, 1]
    return u


def buckled_ff(slack, N, **kw):
    """Planar FF base state by 3D Newton and continuation in slack (steps 0.02) from the first
    Euler mode theta = a sin(2 pi s/L) (slack ~ a^2/4)."""
    L = ROD.L
    h = L / N
    s = (np.arange(N) + 0.5) / N
    th = math.sqrt(4 * 0.02) * np.sin(2 * np.pi * s)
    x = np.concatenate([[0], np.cumsum(h * np.cos(th))])
    y = np.concatenate([[0], np.cumsum(h * np.sin(th))])
    q = np.stack([np.cos(th / 2), 0 * th, 0 * th, np.sin(th / 2)], -1)
    u = M.pack3d(np.stack([x, y, 0 * x], -1), q)
    for sl in np.append(np.arange(0.02, slack, 0.02), slack):
        u, ok, _ = M.newton_static3d(paper_scene("FF", slack=sl), u, **kw)
        assert ok
    return u


def buckled_pf(slack, N):
    """Planar PF base state (pin at end L) by continuation in slack from the clamped-pinned
    Euler mode theta = -(cos(k (1 - s/L)) - cos k), tan k = k."""
    h = ROD.L / N
    s = (np.arange(N) + 0.5) / N
    k = 4.493409457909064
    th = 0.25 * -(np.cos(k * (1 - s)) - np.cos(k))
    x = np.concatenate([[0], np.cumsum(h * np.cos(th))])
    y = np.concatenate([[0], np.cumsum(h * np.sin(th))])
    u = M.pack3d(np.stack([x, y, 0 * x], -1),
                 np.stack([np.cos(th / 2), 0 * th, 0 * th, np.sin(th / 2)], -1))
    for sl in np.append(np.arange(0.02, slack, 0.03), slack):
        u, ok, _ = M.newton_static3d(paper_scene("PF", slack=sl), u)
        assert ok
    return u


def test_embed_planar_round_trip():
    rng = np.random.default_rng(3)
    N = 6
    th = rng.normal(size=N)
    u2 = np.zeros(5 * N + 2)
    u2[2:5 * N:5] = th
    u2[3:5 * N:5], u2[4:5 * N:5] = rng.normal(size=N), rng.normal(size=N)
    u2[0:5 * N:5] = np.cumsum(np.r_[0, np.cos(th[:-1])])
    u3 = M.embed_planar(u2, N)
    d3 = M.directors(u3)[2]
    assert np.allclose(d3[:, 0], np.cos(th)) and np.allclose(d3[:, 1], np.sin(th))
    assert np.allclose(_planar_of(u3), u2)


@pytest.mark.parametrize("case", ["cantilever", "FF"])
def test_planar_scene_stays_planar_and_matches_rod2d(case):
    """Same N, dt, rho_inf and kick: the 3D run stays exactly planar and follows rod2d to the
    difference of the two bending laws, (2/h) sin(dtheta/2) vs dtheta/h, which is O(h^2):
    measured max |r3 - r2|/L over 10 s: cantilever (tip amplitude 0.16 L) 8.3e-6 (N = 20) ->
    2.2e-6 (N = 40), energies 6.1e-5 -> 1.5e-5 relative; FF slack 0.3: 1.2e-3 -> 3.9e-4,
    energies 7.7e-3 -> 2.1e-3."""
    diffs = []
    for N in (20, 40):
        if case == "cantilever":
            sc = paper_scene("cantilever", F=20 * FS, drag="morrison",
                             perturbation=Perturbation(amplitude=30.0, duration=0.5))
            u3 = M.straight_state3d(sc, N).u
        else:
            sc = paper_scene("FF", slack=0.3, F=10 * FS, drag="morrison",
                             perturbation=Perturbation(amplitude=2.0, duration=0.5))
            u3 = buckled_ff(0.3, N)
        tr = M.integrate3d(sc, M.rest_state3d(u3), n_elements=N, dt=0.01, t_end=10.0,
                           save_dt=0.1, newton_tol=1e-10)
        assert tr.ok
        U2, E2 = _run2d(sc, _planar_of(u3), N, 0.01, 1000, 10)
        r2 = np.stack([U2[:, np.r_[0:5 * N:5, 5 * N]], U2[:, np.r_[1:5 * N:5, 5 * N + 1]]], -1)
        assert np.abs(tr.r[..., 2]).max() < 1e-10 * ROD.L
        assert np.abs(M.quaternions(tr.u)[..., 1:3]).max() < 1e-10
        assert np.abs(M.forces(tr.u)[..., 2]).max() < 1e-10 * np.abs(M.forces(tr.u)).max()
        dr = np.abs(tr.r[..., :2] - r2).max() / ROD.L
        dE = np.abs(tr.E_B + tr.E_K - E2).max() / E2.max()
        diffs.append((dr, dE))
    (dr1, dE1), (dr2, dE2) = diffs
    assert dr1 < (3e-5 if case == "cantilever" else 3e-3)
    assert 2.8 < dr1 / dr2 < 5.0 and 2.8 < dE1 / dE2 < 5.0   # the O(h^2) scheme difference


# ----------------------------------------------------------------------- linear spectrum
def _omegas(sp):
    """Positive angular frequencies (rad/s), sorted."""
    w = sp.mu.imag
    return np.sort(w[w > 1e-9])


def _straight(bc, N):
    """The straight rod between its ends at rest, F = 0: an exact equilibrium with zero
    multipliers (at slack 0 the tension of a taut rod is not unique, so no Newton here)."""
    sc = paper_scene(bc, slack=0.0)
    u = M.straight_state3d(sc, N).u
    R, _ = M.jacobian3d(sc, u)
    assert np.abs(R).max() < 1e-14
    return sc, u


@pytest.mark.parametrize("bc,beta", [("cantilever", (1.8751, 4.6941)), ("FF", (4.7300, 7.8532)),
                                     ("PF", (3.9266, 7.0686))])
def test_bending_frequencies_in_and_out_of_plane(bc, beta):
    """beta_n L of the straight rod (physics.md table) from both blocks, Richardson-extrapolated
    from N = 20, 40 (the scheme is O(h^2)); out-of-plane = in-plane for I1 = I2, and the
    out-of-plane frequencies scale by sqrt(I1/I2) otherwise (in-plane bending is about d2 = e_z,
    stiffness EI2)."""
    got = {}
    for N in (20, 40):
        sc, u = _straight(bc, N)
        ip, op = M.planar_spectra3d(sc, u)
        bi = np.sqrt(_omegas(ip)[:2] * T)
        bo = np.sqrt(_omegas(op)[:2] * T)   # torsion starts at 617 rad/s: above these
        assert np.allclose(bi, bo, rtol=1e-6, atol=0)   # rounding: torsion at 1e4 rad/s
        got[N] = bi
        if N == 20:
            ip2, op2 = M.planar_spectra3d(sc, u, I1=0.6 * ROD.I)
            ratio = _omegas(op2)[:2] / _omegas(ip2)[:2]
            assert np.allclose(ratio, math.sqrt(0.6), rtol=2e-6)
    extrap = got[40] + (got[40] - got[20]) / 3
    assert np.allclose(extrap, beta, rtol=2e-4)
    assert np.all(np.abs(got[40] / np.array(beta) - 1) < 3e-3)


def test_torsional_frequencies_clamped_free():
    """omega_k = (2k-1) pi/(2L) sqrt(GJ/(rho J)) (physics.md section 8; 617.4 rad/s for k = 1);
    the discrete chain with the clamp's half-segment ghost has exactly
    omega_k = (2/h) sqrt(GJ/rhoJ) sin((2k-1) pi/(4N))."""
    N = 40
    sc, u = _straight("cantilever", N)
    _, op = M.planar_spectra3d(sc, u)
    w = _omegas(op)
    rho = ROD.m / (math.pi * ROD.d**2 / 4)
    c = math.sqrt(ROD.G * ROD.I3 / (rho * ROD.I3))
    h = ROD.L / N
    for k in (1, 2, 3):
        exact = (2 * k - 1) * math.pi / (2 * ROD.L) * c
        discrete = 2 / h * c * math.sin((2 * k - 1) * math.pi / (4 * N))
        near = w[np.argmin(np.abs(w - discrete))]
        assert abs(near / discrete - 1) < 1e-9
        assert abs(near / exact - 1) < 2e-3 * k**2
    assert abs(w[np.argmin(np.abs(w - 617.4))] - 617.4) < 0.1


def _leipholz(N, bracket=(39.0, 40.5), **kw):
    """In-plane Hopf of the straight cantilever under distributed follower load: (F_cr L^3/EI,
    spectra(f) -> (in-plane, out-of-plane))."""
    sc0 = paper_scene("cantilever")
    u0 = M.straight_state3d(sc0, N).u

    def spectra(f):
        sc = sc0.with_(F=f * FS)
        u, ok, _ = M.newton_static3d(sc, u0, **kw)
        assert ok
        return M.planar_spectra3d(sc, u, **kw)

    Fc = brentq(lambda f: _collision(spectra(f)[0]), *bracket, xtol=1e-9)
    return Fc, spectra


def _collision(sp):
    """A function of F that is smooth through a Hamiltonian-Hopf collision: sigma^2 -
    (gap/2)^2 (T-scaled), sigma the largest real part, gap the smallest distance between the
    frequencies of the three lowest modes (the colliding pair merges: gap = 0 above onset)."""
    w = np.sort(sp.mu.imag[sp.mu.imag > 1e-9])[:4] * T
    gap = np.diff(w).min()
    sigma = max(sp.growth_rate() * T, 0.0)
    return sigma**2 - (gap / 2) ** 2


def _check_double_hopf(Fi, spectra):
    """The out-of-plane pair crosses within 1e-6 relative of the in-plane one, at the same
    frequency."""
    ip_lo, op_lo = spectra(Fi * (1 - 1e-6))
    ip_hi, op_hi = spectra(Fi * (1 + 1e-6))
    assert op_lo.growth_rate() * T < 1e-7 < op_hi.growth_rate() * T
    assert ip_lo.growth_rate() * T < 1e-7 < ip_hi.growth_rate() * T
    wi, wo = abs(ip_hi.rightmost.imag), abs(op_hi.rightmost.imag)
    assert abs(wo / wi - 1) < 1e-6
    return wi


def test_leipholz_onset_from_3d_spectrum():
    """Leipholz column (cantilever, distributed follower load; F_cr L^3/EI = 40.05, Omega =
    11.03, physics.md table) at N = 20: measured 39.57 / 10.98 (O(h^2) low); for I1 = I2 the
    out-of-plane pair crosses at the same F and omega (a double Hopf, physics.md section 8)."""
    Fi, spectra = _leipholz(20, bracket=(39.0, 40.0))
    wi = _check_double_hopf(Fi, spectra)
    assert abs(Fi / 40.05 - 1) < 0.015 and abs(wi * T / 11.03 - 1) < 0.01


@pytest.mark.slow
def test_leipholz_onset_richardson():
    """N = 20 and 40 extrapolated (h^2): measured 40.05 / 11.03 to 1e-3."""
    res = {}
    for N, br in ((20, (39.0, 40.0)), (40, (39.5, 40.3))):
        Fi, spectra = _leipholz(N, bracket=br)
        res[N] = np.array([Fi, _check_double_hopf(Fi, spectra) * T])
    ex = res[40] + (res[40] - res[20]) / 3
    assert abs(ex[0] / 40.05 - 1) < 1e-3 and abs(ex[1] / 11.03 - 1) < 1e-3


def test_leipholz_onset_splits_when_I1_differs():
    """Out-of-plane bending has stiffness EI1: with I1 = 0.7 I2 the in-plane Hopf stays, the
    out-of-plane one moves to 0.7 F_cr (F_cr scales with the stiffness) with frequency ratio
    sqrt(0.7)."""
    N = 20
    F0, _ = _leipholz(N, bracket=(39.0, 40.0))
    Fi, spectra = _leipholz(N, bracket=(39.0, 40.0), I1=0.7 * ROD.I)
    assert abs(Fi / F0 - 1) < 1e-6
    _, op_lo = spectra(0.7 * F0 * (1 - 1e-4))
    _, op_hi = spectra(0.7 * F0 * (1 + 1e-4))
    assert op_lo.growth_rate() * T < 1e-7 < op_hi.growth_rate() * T
    ip, op = spectra(F0 * (1 + 1e-6))
    assert abs(abs(op_hi.rightmost.imag) / abs(ip.rightmost.imag) - math.sqrt(0.7)) < 1e-3


def test_chord_rotation_is_recognised_as_neutral():
    """About a buckled FF or PF (spherical pin) state of a round rod the rigid rotation about
    the chord is an exact zero mode of the out-of-plane block: it is deflated (two zeros without
    damping, one with Stokes drag) and the remaining spectrum is stable. With a hinge pin, or
    I1 != I2, there is no such mode."""
    N = 20
    u = buckled_ff(0.3, N)
    sc = paper_scene("FF", slack=0.3)
    ip, op = M.planar_spectra3d(sc, u)
    assert len(op.neutral) == 2
    assert op.growth_rate() * T < 1e-8 and ip.growth_rate() * T < 1e-8
    assert np.abs(op.mu).min() * T > 1e-3            # nothing else near zero
    _, opS = M.planar_spectra3d(sc.with_(drag="stokes"), u)
    assert len(opS.neutral) == 1 and opS.growth_rate() < 0
    _, op2 = M.planar_spectra3d(sc, u, I1=0.7 * ROD.I)
    assert len(op2.neutral) == 0 and np.abs(op2.mu).min() * T > 1e-3


# ----------------------------------------------------------------------- invariants
def _qmul(a, b):
    return qmul(np.asarray(a, float), np.asarray(b, float))


def _axis_quat(ax, ang):
    return np.concatenate([[math.cos(ang / 2)], math.sin(ang / 2) * np.asarray(ax, float)])


def _free_rod_state(N, spin=(0.05, 0.3, 0.2), a=0.3, b=0.2):
    """A bent, twist-free (parallel-transported frames) free-free rod spinning rigidly with
    angular velocity ``spin`` about its centroid: tangent angles th = a cos(pi s/L) in the
    plane, ph = b cos(2 pi s/L) out of it (curvature zero at the free ends)."""
    L = ROD.L
    h = L / N
    s = (np.arange(N) + 0.5) * h
    th, ph = a * np.cos(np.pi * s / L), b * np.cos(2 * np.pi * s / L)
    t3 = np.stack([np.cos(th) * np.cos(ph), np.sin(th) * np.cos(ph), np.sin(ph)], -1)
    q = [_qmul(_axis_quat([0, 0, 1], th[0]), _axis_quat([0, 1, 0], -ph[0]))]
    for j in range(1, N):
        ax = np.cross(t3[j - 1], t3[j])
        q.append(_qmul(_axis_quat(ax / np.linalg.norm(ax), math.atan2(np.linalg.norm(ax),
                                                                      t3[j - 1] @ t3[j])), q[-1]))
    q = np.array(q)
    r = np.concatenate([[np.zeros(3)], np.cumsum(h * M.directors(M.pack3d(
        np.zeros((N + 1, 3)), q))[2], 0)])
    om = np.asarray(spin, float)
    rc = r.mean(0)
    v = M.pack3d(np.cross(om, r - rc), 0.5 * qmul(np.broadcast_to(np.r_[0.0, om], q.shape), q))
    return M.pack3d(r, q), v


def angular_momentum(u, v, p):
    """sum m w r x v + sum h R(p) J Omega (spatial), kg m^2/s."""
    N = M.n_elements_of(u)
    h = p[K.P_H]
    w = np.full(N + 1, h)
    w[[0, N]] = h / 2
    r, rv = M.positions(u), M.positions(v)
    q, qd = M.quaternions(u), M.quaternions(v)
    Om = 2 * qmul(conj(q), qd)[:, 1:]
    Rm = M.rotation_matrices(q)
    return (np.sum(p[K.P_M] * w[:, None] * np.cross(r, rv), 0)
            + np.sum(h * np.einsum("jab,jb->ja", Rm, p[K.P_J:K.P_J + 3] * Om), 0))


def _slope(x, y):
    return np.polyfit(np.log(x), np.log(y), 1)[0]


def test_free_rod_conserves_energy_and_angular_momentum_to_second_order():
    """No loads, rho_inf = 1: energy and angular momentum drift O(dt^2). Measured (N = 12,
    4 s): energy 3.9e-3, 6.9e-4, 1.7e-4 and angular momentum 5.0e-4, 1.1e-4, 2.8e-5 (relative)
    at dt = 0.02, 0.01, 0.005 (slopes 2.3, 2.1)."""
    N = 12
    sc = paper_scene("cantilever")
    ff = dict(ends=("free", "free"))
    p, _ = M.kernel_arrays3d(sc, N, **ff)
    u, v = _free_rod_state(N)
    dts, eE, eL = (0.02, 0.01, 0.005), [], []
    for dt in dts:
        tr = M.integrate3d(sc, M.rest_state3d(u, v=v), n_elements=N, dt=dt, rho_inf=1.0,
                           t_end=4.0, save_dt=0.04, newton_tol=1e-11, max_newton=20, **ff)
        assert tr.ok
        E = tr.E_B + tr.E_K
        Lm = np.array([angular_momentum(a, b, p) for a, b in zip(tr.u, tr.v)])
        eE.append(np.abs(E - E[0]).max() / E[0])
        eL.append(np.abs(Lm - Lm[0]).max() / np.linalg.norm(Lm[0]))
    assert eE[-1] < 5e-4 and eL[-1] < 5e-4
    assert _slope(dts, eE) > 1.7 and _slope(dts, eL) > 1.7


def _newton_run(sc, st0, N, dt, n_steps, every, tol, rho_inf=0.8, **kw):
    """The same integration as :func:`M.integrate3d` (consistent start, steps and velocity
    projection, no retries) with Newton's method (``step`` with ``chord`` False) driven from
    Python: saved u (n_save, 11N+7) and E_B + E_K (n_save)."""
    st = M.consistent3d(sc, st0, **kw)
    p, c = M.kernel_arrays3d(sc, N, **kw)
    n = st.u.shape[0]
    u, v, a, acc = st.u, st.v, st.a, st.acc
    R, B = np.empty(n), np.empty((n, K.BW))
    none = np.empty(0, dtype=np.int64)
    e2 = np.empty(2)
    K.energies(u, v, p, c, e2)
    out, E = [u.copy()], [e2.sum()]
    t = st.t
    for s in range(n_steps):
        status, _ = K.step(u, v, a, acc, t, dt, p, c, rho_inf, tol, 20, R, B, False, B, none,
                           none, np.zeros(2))
        assert status == K.OK
        assert K.project_velocity(u, v, p, c, B, R) == K.OK
        t += dt
        if (s + 1) % every == 0:
            out.append(u.copy())
            K.energies(u, v, p, c, e2)
            E.append(e2.sum())
    return np.array(out), np.array(E)


def test_chord_run_matches_newton_run():
    """FF, slack 0.3, F = 20 N/m, Morrison drag, kicked in and out of the plane (N = 12, 10 s,
    dt = 0.01): run's chord iteration against Newton, both at newton_tol = 1e-13. Measured: max
    |r_chord - r_Newton| = 1.4e-14 L, where halving dt moves the trajectory by 1.3e-3 L; the
    chord at the default 1e-9 is within 7e-10 L of the 1e-13 Newton run."""
    N = 12
    sc = paper_scene("FF", slack=0.3, F=20.0, drag="morrison",
                     perturbation=Perturbation(amplitude=20.0, duration=0.5))
    kw = dict(pert_direction=(0.0, 0.6, 0.8))
    st = M.rest_state3d(buckled_ff(0.3, N))
    U, _ = _newton_run(sc, st, N, 0.01, 1000, 10, 1e-13, **kw)
    r_newton = M.positions(U)
    run = {}
    for dt, tol in ((0.01, 1e-13), (0.005, 1e-13), (0.01, 1e-9)):
        tr = M.integrate3d(sc, st, n_elements=N, dt=dt, t_end=10.0, save_dt=0.1, newton_tol=tol,
                           **kw)
        assert tr.ok and tr.retried_steps == 0
        run[dt, tol] = tr.r
    assert np.abs(run[0.01, 1e-13][..., 2]).max() > 0.1 * ROD.L   # out of the plane
    halving = np.abs(run[0.005, 1e-13] - run[0.01, 1e-13]).max()
    assert halving > 1e-4 * ROD.L
    assert np.abs(run[0.01, 1e-13] - r_newton).max() < 1e-12 * ROD.L
    assert np.abs(run[0.01, 1e-9] - r_newton).max() < 1e-5 * halving


def test_chord_energy_drift_not_worse_than_newton():
    """The undamped free rod of the energy test above (rho_inf = 1, N = 12, dt = 0.01, 4 s) at the
    default newton_tol = 1e-9: the chord's energy drift is Newton's to 1e-5 (measured
    6.866625e-4 against 6.866558e-4; at 1e-11 equal to 9 digits)."""
    N = 12
    sc = paper_scene("cantilever")
    ff = dict(ends=("free", "free"))
    u, v = _free_rod_state(N)
    tr = M.integrate3d(sc, M.rest_state3d(u, v=v), n_elements=N, dt=0.01, rho_inf=1.0,
                       t_end=4.0, save_dt=0.04, **ff)
    assert tr.ok
    E = tr.E_B + tr.E_K
    _, En = _newton_run(sc, M.rest_state3d(u, v=v), N, 0.01, 400, 4, 1e-9, rho_inf=1.0, **ff)
    drift, drift_newton = (np.abs(x - x[0]).max() / x[0] for x in (E, En))
    assert drift <= (1 + 1e-4) * drift_newton


@pytest.mark.parametrize("bc,drag,pin", [("cantilever", "stokes", "spherical"),
                                         ("cantilever", "morrison", "spherical"),
                                         ("FF", "morrison", "spherical"),
                                         ("PF", "morrison", "hinge")])
def test_power_balance_second_order(bc, drag, pin):
    """E_B + E_K - E(0) = W_F - D + W_pert under follower force, drag and an out-of-plane kick
    (I1 = 0.6 I2, so the motion is not planar): the residual is ~4x smaller at dt/2 (measured
    4.01, 4.01, 3.85, 4.07; at dt = 0.01 it is 1.8e-4, 2.1e-4, 1.1e-3, 2.3e-4 of max |W_pert|).
    Cantilever from the straight state, FF and PF (hinge) from slack 0.2."""
    N = 16
    sc = paper_scene(bc, slack=0.2, F=(25 if bc == "cantilever" else 15) * FS, drag=drag,
                     perturbation=Perturbation(amplitude=20.0, duration=0.5))
    u0 = {"cantilever": lambda: M.straight_state3d(sc, N).u, "FF": lambda: buckled_ff(0.2, N),
          "PF": lambda: buckled_pf(0.2, N)}[bc]()
    kw = dict(I1=0.6 * ROD.I, pert_direction=(0.0, 0.6, 0.8), pin=pin)
    res = []
    for dt in (0.02, 0.01):
        tr = M.integrate3d(sc, M.rest_state3d(u0), n_elements=N, dt=dt, t_end=4.0,
                           save_dt=0.04, newton_tol=1e-11, **kw)
        assert tr.ok
        assert np.abs(tr.r[..., 2]).max() > 0.01 * ROD.L
        if pin == "hinge":
            assert np.abs(M.quaternions(tr.u)[:, -1, 1:3]).max() < 1e-12
        res.append(np.abs(tr.energy_residual).max() / np.abs(tr.W_pert).max())
    assert res[1] < 2e-3
    assert 3.0 < res[0] / res[1] < 5.5


def test_bent_about_the_stiff_axis_is_twist_unstable():
    """A planar PF state (spherical pin) of a rod with I1 < I2 is bent about its stiffer axis
    (d2 = e_z): turning the material frame about the tangent lowers the bending energy, resisted
    only by GJ and rho J (lateral-torsional instability): a real eigenvalue, measured
    1.34 1/s (I1 = 0.9 I2) and 570 1/s (I1 = 0.6 I2) at slack 0.2, N = 16; stable with a hinge
    or with I1 > I2."""
    N = 16
    u = buckled_pf(0.2, N)
    sc = paper_scene("PF", slack=0.2)
    for f in (0.9, 0.6):
        _, op = M.planar_spectra3d(sc, u, I1=f * ROD.I)
        assert op.growth_rate() > 1.0 and abs(op.rightmost.imag) < 1e-9
    _, op = M.planar_spectra3d(sc, u, I1=1.2 * ROD.I)
    assert op.growth_rate() * T < 1e-8
    _, op = M.planar_spectra3d(sc, u, I1=0.6 * ROD.I, pin="hinge")
    assert op.growth_rate() * T < 1e-8


# ----------------------------------------------------------------------- convergence orders
def _tip(N, dt, t_end=3.0):
    sc = paper_scene("cantilever", F=25 * FS, drag="morrison",
                     perturbation=Perturbation(amplitude=20.0, duration=0.5))
    tr = M.integrate3d(sc, M.straight_state3d(sc, N), n_elements=N, dt=dt, t_end=t_end,
                       save_dt=t_end, newton_tol=1e-12, I1=0.6 * ROD.I,
                       pert_direction=(0.0, 0.6, 0.8))
    assert tr.ok
    return tr.r[-1, -1]


def test_second_order_in_time_on_3d_motion():
    """Tip position at t = 3 s of an out-of-plane flapping cantilever (N = 12), errors against
    dt = 0.00125: 2.5e-4, 6.5e-5, 1.6e-5 m at dt = 0.02, 0.01, 0.005, slope 2.01."""
    N = 12
    ref = _tip(N, 0.00125)
    dts = np.array([0.02, 0.01, 0.005])
    err = [np.linalg.norm(_tip(N, dt) - ref) for dt in dts]
    assert 1.8 < _slope(dts, err) < 2.3


def test_second_order_in_space_on_3d_motion():
    """Same motion at dt = 0.01, errors against N = 64: 0.102, 0.025, 0.0052 m at N = 8, 16, 32
    (slope 2.01 over the first two intervals, 2.15 over all three)."""
    dt = 0.01
    ref = _tip(64, dt)
    Ns = np.array([8, 16, 32])
    err = [np.linalg.norm(_tip(N, dt) - ref) for N in Ns]
    # the N = 64 reference's own error is 1/4 of the N = 32 one: fit the first two intervals
    assert 1.8 < _slope(1.0 / Ns[:2], err[:2]) < 2.4


# ----------------------------------------------------------------------- front door
def test_layout_views_and_directors():
    sc = paper_scene("cantilever")
    st = M.straight_state3d(sc, 5)
    r = M.positions(st.u)
    assert r.shape == (6, 3) and np.shares_memory(r, st.u)
    assert M.quaternions(st.u).shape == (5, 4) and M.forces(st.u).shape == (5, 3)
    d1, d2, d3 = M.directors(st.u)
    assert np.allclose(d1, [0, 1, 0]) and np.allclose(d2, [0, 0, 1]) and np.allclose(d3, [1, 0, 0])
    assert np.allclose(M.twist(st.u, ROD.L / 5), 0.0)


def test_run_reports_which_failure():
    sc = paper_scene("cantilever", F=50 * FS, perturbation=Perturbation(amplitude=30.0))
    N = 8
    tr = M.integrate3d(sc, M.straight_state3d(sc, N), n_elements=N, dt=0.2, t_end=2.0,
                       max_newton=1, max_halvings=1)
    assert tr.status == "newton-failed" and "newton-failed" in tr.message
    p, c = M.kernel_arrays3d(sc, N)
    p[K.P_M] = np.nan
    st = M.consistent3d(sc, M.straight_state3d(sc, N))
    stats = np.zeros(6, dtype=np.int64)
    n = st.u.shape[0]
    rec = K.Record(np.zeros(3), np.zeros((3, n)), np.zeros((3, n)), np.zeros((3, 5)), stats)
    K.run(K.Dynamic(st.u, st.v, st.a, st.acc, st.work),
          K.Model(p, c, np.array([0.8, 1e-9, 12, 1, 1.0])), 0.0, 0.01, 2, 1, rec)
    assert stats[0] in (K.SINGULAR, K.NOT_FINITE) and stats[1] == 0


def test_hinge_pin_has_no_neutral_mode():
    """A hinge at the PF pin forbids the rotation about the chord: no zero mode, and the
    buckled state is stable out of plane; with the spherical pin the zero mode is deflated."""
    N = 16
    u = buckled_pf(0.2, N)
    L = ROD.L
    sc = paper_scene("PF", slack=0.2)
    assert abs(M.positions(u)[-1, 0] - L * 0.8) < 1e-12
    _, op_s = M.planar_spectra3d(sc, u)
    _, op_h = M.planar_spectra3d(sc, u, pin="hinge")
    assert len(op_s.neutral) == 2 and len(op_h.neutral) == 0
    assert op_h.growth_rate() * T < 1e-8 and np.abs(op_h.mu).min() * T > 1e-3


# ----------------------------------------------------------------------- twist-bend
def _twisted_ff(Phi, N):
    """Straight clamped-clamped rod (slack 0) with the end-L clamp turned by Phi about the
    axis: the discrete equilibrium has interior twist steps dphi and clamp half-steps delta with
    sin(dphi) = 2 sin(delta) (equal moments (GJ/h) sin(dphi)) and (N-1) dphi + 2 delta = Phi;
    n = 0 (a taut rod's tension is not unique; zero is Greenhill's case), lam from the residual.
    Returns (u, kw, residual, twisting moment)."""
    sc = paper_scene("FF", slack=0.0)
    GJ = ROD.G * ROD.I3
    h = ROD.L / N
    dphi = brentq(lambda d: (N - 1) * d + 2 * math.asin(0.5 * math.sin(d)) - Phi, 0.0, 1.5)
    phi = math.asin(0.5 * math.sin(dphi)) + dphi * np.arange(N)
    q = np.stack([np.cos(phi / 2), np.sin(phi / 2), 0 * phi, 0 * phi], -1)
    s = np.arange(N + 1) * h
    u = M.pack3d(np.stack([s, 0 * s, 0 * s], -1), q)
    kw = dict(end_quats=((1.0, 0.0, 0.0, 0.0), (math.cos(Phi / 2), math.sin(Phi / 2), 0.0, 0.0)))
    R, _ = M.jacobian3d(sc, u, **kw)
    u[2 + 11 * np.arange(N) + 10] = -np.sum(M.quaternions(u) * M.quaternions(R), -1)
    R, _ = M.jacobian3d(sc, u, **kw)
    return sc, u, kw, np.abs(R).max(), GJ / h * math.sin(dphi)


@pytest.mark.slow
def test_greenhill_twisted_clamped_rod():
    """Twist-bend buckling (Greenhill's problem with built-in ends): a straight clamped-clamped
    rod twisted by turning one clamp buckles when the twisting moment reaches M L/EI = 2.861 pi
    = 8.9868. Closed form derived for the linearized Kirchhoff rod (EI w''' - i M w'' = const,
    w = y + i z, w = w' = 0 at both ends): (e^{i th} - 1)(1 - i th/2) = i th, th = M L/EI, i.e.
    tan(th/2) = th/2; the value 2.86 pi is the one quoted for Greenhill's clamped shaft
    (Timoshenko & Gere, Theory of Elastic Stability, 2nd ed. 1961, sec. 2.14: 8.99 EI/L).
    Measured: N = 20: 8.573, N = 40: 8.881, Richardson 8.984."""
    got = []
    for N in (20, 40):
        def lam_min(Phi):
            sc, u, kw, _, _ = _twisted_ff(Phi, N)
            return (-(M.spectrum3d(sc, u, **kw).mu ** 2)).real.min()

        Pc = brentq(lam_min, 9.0, 13.0, xtol=1e-9)
        _, _, _, res, Mt = _twisted_ff(Pc, N)
        assert res < 1e-9
        got.append(Mt * ROD.L / ROD.EI)
    x = brentq(lambda x: math.tan(x) - x, 4.4, 4.6)
    assert abs(2 * x / (2.861 * math.pi) - 1) < 1e-3
    assert abs(got[1] + (got[1] - got[0]) / 3 - 2 * x) < 1e-3 * 2 * x


def test_torsional_modes_damped_at_flapping_step():
    """The first torsional mode (617 rad/s, omega dt = 6.2 at dt = 0.01) started at 0.1 rad with
    the rod at rest: generalized-alpha damps it without trouble. Measured over 1 s: rho_inf =
    0.8: twist 0.096 -> 1.1e-3 rad (4.3 Newton iterations per step, measured before the chord
    iteration); rho_inf = 0.5: -> 5e-15 rad (2.3 per step); rho_inf = 1 keeps it (0.089 rad)."""
    sc = paper_scene("cantilever")
    N = 20
    s = (np.arange(N) + 0.5) * ROD.L / N
    psi = 0.1 * np.sin(np.pi * s / (2 * ROD.L))
    st = M.straight_state3d(sc, N)
    M.quaternions(st.u)[:] = np.stack([np.cos(psi / 2), np.sin(psi / 2), 0 * psi, 0 * psi], -1)
    out = {}
    for rho in (0.8, 0.5, 1.0):
        tr = M.integrate3d(sc, st, n_elements=N, dt=0.01, rho_inf=rho, t_end=1.0, save_dt=0.01)
        assert tr.ok and tr.retried_steps == 0
        tw = np.abs(tr.twist).max(-1)
        out[rho] = tw[-1] / tw[0]
    assert out[0.8] < 0.02 and out[0.5] < 1e-10 and out[1.0] > 0.8


def test_full_spectrum_is_the_union_of_the_planar_blocks():
    """spectrum3d (no symmetry split) about a planar cantilever state under F = 20 EI/L^3 with
    Stokes drag equals the in-plane and out-of-plane spectra together."""
    N = 10
    sc = paper_scene("cantilever", F=20 * FS, drag="stokes")
    u, ok, _ = M.newton_static3d(sc, M.straight_state3d(sc, N).u)
    assert ok
    full = M.spectrum3d(sc, u, I1=0.7 * ROD.I).mu
    ip, op = M.planar_spectra3d(sc, u, I1=0.7 * ROD.I)
    both = np.concatenate([ip.mu, op.mu])
    assert full.shape == both.shape
    d = np.abs(full[:, None] - both[None, :])
    tol = 1e-7 * np.maximum(np.abs(full)[:, None], 1.0)
    assert np.all((d < tol).any(1)) and np.all((d < tol.max()).any(0))


@pytest.mark.parametrize("bc, slack, F, planar", [("FF", 0.3, 5.0, True), ("PF", 0.3, 4.0, True),
                                                  ("cantilever", 0.0, 1.0, False)])
def test_static_newton_on_the_band_matches_the_sparse_lu(bc, slack, F, planar):
    """newton_static3d steps on the band (a planar solve pins the out-of-plane unknowns in the
    band, linalg.pin_band) and converges to the state that Newton with scipy's sparse LU of the
    free block of the CSR Jacobian converges to, from the same perturbed guess; a planar solve
    leaves the out-of-plane unknowns at 0."""
    import scipy.sparse.linalg as spla
    from rodsweep.solve.model3d import kw3d
    from rodsweep.solve.statics import base_state
    sc = paper_scene(bc, slack=slack, drag="morrison")
    N = 12
    u3 = M.embed_planar(base_state(sc, N).u, N)
    free = M._blocks(sc, u3)[0] if planar else np.ones(u3.shape[0], dtype=bool)
    k = np.arange(u3.shape[0])
    guess = u3 + np.where(free, 1e-3 * np.sin(k), 0.0)
    kw = kw3d(sc)
    ub, ok, its = M.newton_static3d(sc, guess, F=F, planar=planar, tol=1e-12, **kw)
    us, idx = guess.copy(), np.flatnonzero(free)
    for _ in range(30):
        R, J = M.jacobian3d(sc, us, F=F, **kw)
        du = spla.spsolve(J.tocsc()[idx][:, idx].tocsc(), -R[idx])
        us[idx] += du
        if np.abs(du).max() < 1e-13:
            break
    assert ok and its <= 8
    assert np.abs(ub - us).max() < 1e-10
    assert np.all(ub[~free] == 0.0)
    R0, _ = M.jacobian3d(sc, guess, F=F, **kw)
    R, _ = M.jacobian3d(sc, ub, F=F, **kw)
    assert np.abs(R).max() < 1e-9 * np.abs(R0).max()

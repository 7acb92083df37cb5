"""Numba kernels of the planar inextensible rod: residual, banded Jacobian, banded LU solve and
the generalized-alpha time step. Plain float64 arrays and integer codes only; nothing here raises,
failures come back as status codes.

Discretization (docs/model.md). ``N`` segments of length ``h = L/N``; nodes ``i = 0..N`` carry
positions ``r_i``; segments ``j = 0..N-1`` carry the tangent angle ``theta_j`` and the internal
force ``n_j`` (force of the part s > s_j on the part s < s_j, a Lagrange multiplier of the
inextensibility constraint). The unknown vector ``u`` interleaves them,

    u = [x_0, y_0, th_0, nx_0, ny_0, x_1, ..., nx_{N-1}, ny_{N-1}, x_N, y_N],  len 5N + 2,

so node ``i`` sits at ``5i``, segment ``j`` at ``5j + 2`` and its force at ``5j + 3``. Velocity
``v`` and acceleration ``acc`` share the layout (their force slots are unused). Equations, rows
in the same layout (planar Kirchhoff rod, physics.md section 2):

* node i, translation:  m w_i r_i'' = n_i - n_{i-1} + w_i (f_drag + f_pert) + f_follower,i
  (w_i = h inside, h/2 at the ends; a fixed coordinate replaces its row by ``x - x_end = 0``);
* segment j, rotation:  rhoI h th_j'' = M_{j+1} - M_j + h e_z.(t_j x n_j),
  M_i = EI (th_i - th_{i-1}) / h inside, 2 EI (th_0 - th_clamp) / h at a clamp, 0 otherwise;
* segment j, constraint: r_{j+1} - r_j - h t_j = 0 (every segment exactly h long).

The follower force of segment j, -sigma F h t_j, is shared equally by its two nodes; drag acts
at the nodes with the node tangent at angle (th_{j-1} + th_j) / 2.

Time stepping: generalized-alpha for constrained mechanical systems in the form of Arnold &
Bruls (2007, Multibody Syst. Dyn. 18:185) with Chung & Hulbert (1993) parameters: the equations
hold exactly at t_{n+1}; a pseudo-acceleration ``a`` obeys
(1 - am) a_{n+1} + am a_n = (1 - af) acc_{n+1} + af acc_n and drives the Newmark updates.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

# integer codes
BC_FREE, BC_PINNED, BC_CLAMPED = 0, 1, 2
DRAG_NONE, DRAG_STOKES, DRAG_MORRISON = 0, 1, 2

# float parameter vector p
P_L, P_H, P_M, P_EI, P_RHOI, P_FS, P_CN, P_CT = 0, 1, 2, 3, 4, 5, 6, 7
P_X0, P_Y0, P_TH0, P_XL, P_YL, P_THL, P_PAMP, P_PDUR = 8, 9, 10, 11, 12, 13, 14, 15
P_SIZE = 16
# integer code vector c
C_N, C_BC0, C_BCL, C_DRAG = 0, 1, 2, 3
C_SIZE = 4

# band: A[r, col] is stored at B[r, col - r + KL]; room for LU fill up to col = r + KL + KU
KL = 5
KU = 5
BW = 2 * KL + KU + 1

# status codes of a step / a run
OK, NEWTON_FAILED, NOT_FINITE, SINGULAR = 0, 1, 2, 3
#: a chord iteration that contracts the increment by less than this re-factors the Jacobian
#: (measured on rest-protocol runs under Stokes drag, 5 Newton iterations per step: 1/2 took
#: 12 chord iterations per step and was 1.3x slower than Newton, 1/32 is 1.16x faster)
CHORD_THETA = 1.0 / 32.0
#: a step starts from the previous step's factors when that step took at most this many
#: iterations (a nearly linear motion: small runs near a threshold, the straight cantilever)
REUSE_ITS = 2
#: the chord also stops when the estimated error of its iterate, theta / (1 - theta) |d_k|, is
#: at most CHORD_KAPPA newton_tol (Hairer & Wanner's rule with their kappa range 0.01..0.1;
#: measured: 10-18 % faster steps, trajectories within 1e-7 L of a 1e-13 solve after 40 s, where
#: halving dt moves them by 2e-3..1e-2 L; the undamped energy drift unchanged)
CHORD_KAPPA = 0.1


@njit(cache=True, nogil=True)
def is_q(k):
    """True for position/angle slots, False for the internal-force slots."""
    return k % 5 < 3


@njit(cache=True, nogil=True)
def _add(B, r, col, val):
    B[r, col - r + KL] += val


@njit(cache=True, nogil=True)
def _pulse(t, p):
    """Perturbation load density at the tip scale, N/m: P_PAMP sin(pi t / P_PDUR) while
    t < P_PDUR, else 0 (it acts along +y with weight s/L)."""
    if p[P_PAMP] != 0.0 and t < p[P_PDUR]:
        return p[P_PAMP] * math.sin(math.pi * t / p[P_PDUR])
    return 0.0


@njit(cache=True, nogil=True)
def _node_segments(i, N):
    """(first, last) segment adjacent to node i and the weight of each in the node tangent."""
    jlo = i - 1 if i > 0 else 0
    jhi = i if i < N else N - 1
    return jlo, jhi, (0.5 if jlo != jhi else 1.0)


@njit(cache=True, nogil=True)
def assemble(u, v, acc, t, p, c, ck, cv, ca, mode, R, B):
    """Residual ``R`` and Jacobian ``ck dR/du + cv dR/dv + ca dR/dacc`` into band ``B``.

    mode 0: the equations of motion (static solves use v = acc = 0, ca = cv = 0).
    mode 1: acceleration level, for consistent initial accelerations: unknowns (acc, n), the
    constraint rows differentiated twice in time; call with ck = cv = 0, ca = 1.
    """
    N = c[C_N]
    L, h, m, EI, rhoI = p[P_L], p[P_H], p[P_M], p[P_EI], p[P_RHOI]
    sF, cn, ct = p[P_FS], p[P_CN], p[P_CT]
    bc0, bcL, drag = c[C_BC0], c[C_BCL], c[C_DRAG]
    cl = ck if mode == 0 else 1.0   # weight of the force (multiplier) columns
    R[:] = 0.0
    B[:, :] = 0.0
    pulse = _pulse(t, p)
    h2 = 0.5 * h
    # ---- node rows: translation
    for i in range(N + 1):
        ix = 5 * i
        iy = ix + 1
        fixed = (i == 0 and bc0 != BC_FREE) or (i == N and bcL != BC_FREE)
        if fixed:
            if mode == 0:
                xe = p[P_X0] if i == 0 else p[P_XL]
                ye = p[P_Y0] if i == 0 else p[P_YL]
                R[ix] = u[ix] - xe
                R[iy] = u[iy] - ye
                _add(B, ix, ix, ck)
                _add(B, iy, iy, ck)
            else:
                R[ix] = acc[ix]
                R[iy] = acc[iy]
                _add(B, ix, ix, 1.0)
                _add(B, iy, iy, 1.0)
            continue
        w = h if (0 < i < N) else h2
        R[ix] = m * w * acc[ix]
        R[iy] = m * w * acc[iy]
        _add(B, ix, ix, ca * m * w)
        _add(B, iy, iy, ca * m * w)
        if i < N:       # -n_i
            R[ix] -= u[5 * i + 3]
            R[iy] -= u[5 * i + 4]
            _add(B, ix, 5 * i + 3, -cl)
            _add(B, iy, 5 * i + 4, -cl)
        if i > 0:       # +n_{i-1}
            R[ix] += u[5 * i - 2]
            R[iy] += u[5 * i - 1]
            _add(B, ix, 5 * i - 2, cl)
            _add(B, iy, 5 * i - 1, cl)
        jlo, jhi, wj = _node_segments(i, N)
        # follower force: residual carries -f = +sigma F h/2 t_j per adjacent segment
        if sF != 0.0:
            for j in range(jlo, jhi + 1):
                th = u[5 * j + 2]
                cs, sn = math.cos(th), math.sin(th)
                R[ix] += sF * h2 * cs
                R[iy] += sF * h2 * sn
                _add(B, ix, 5 * j + 2, -ck * sF * h2 * sn)
                _add(B, iy, 5 * j + 2, ck * sF * h2 * cs)
        # drag: residual carries -f_D = g_n(u_n) nu + g_t(u_t) tau
        if drag != DRAG_NONE:
            phi = 0.0
            for j in range(jlo, jhi + 1):
                phi += wj * u[5 * j + 2]
            tx, ty = math.cos(phi), math.sin(phi)
            nxv, nyv = -ty, tx
            vx, vy = v[ix], v[iy]
            ut = vx * tx + vy * ty
            un = vx * nxv + vy * nyv
            if drag == DRAG_STOKES:
                gn, gnp, gt, gtp = cn * un, cn, ct * ut, ct
            else:
                gn, gnp = cn * abs(un) * un, 2.0 * cn * abs(un)
                gt, gtp = ct * abs(ut) * ut, 2.0 * ct * abs(ut)
            R[ix] += w * (gn * nxv + gt * tx)
            R[iy] += w * (gn * nyv + gt * ty)
            _add(B, ix, ix, cv * w * (gnp * nxv * nxv + gtp * tx * tx))
            _add(B, ix, iy, cv * w * (gnp * nxv * nyv + gtp * tx * ty))
            _add(B, iy, ix, cv * w * (gnp * nyv * nxv + gtp * ty * tx))
            _add(B, iy, iy, cv * w * (gnp * nyv * nyv + gtp * ty * ty))
            dgx = (gt - gnp * ut) * nxv + (gtp * un - gn) * tx
            dgy = (gt - gnp * ut) * nyv + (gtp * un - gn) * ty
            for j in range(jlo, jhi + 1):
                _add(B, ix, 5 * j + 2, ck * w * wj * dgx)
                _add(B, iy, 5 * j + 2, ck * w * wj * dgy)
        if pulse != 0.0:
            R[iy] -= w * pulse * (i * h / L)
    # ---- segment rows: rotation and constraint
    kb = EI / h
    for j in range(N):
        r = 5 * j + 2
        th = u[r]
        cs, sn = math.cos(th), math.sin(th)
        fx, fy = u[r + 1], u[r + 2]
        R[r] = rhoI * h * acc[r]
        _add(B, r, r, ca * rhoI * h)
        # -(M_{j+1} - M_j)
        if j + 1 < N:
            R[r] -= kb * (u[r + 5] - th)
            _add(B, r, r + 5, -ck * kb)
            _add(B, r, r, ck * kb)
        elif bcL == BC_CLAMPED:
            R[r] -= 2.0 * kb * (p[P_THL] - th)
            _add(B, r, r, 2.0 * ck * kb)
        if j > 0:
            R[r] += kb * (th - u[r - 5])
            _add(B, r, r, ck * kb)
            _add(B, r, r - 5, -ck * kb)
        elif bc0 == BC_CLAMPED:
            R[r] += 2.0 * kb * (th - p[P_TH0])
            _add(B, r, r, 2.0 * ck * kb)
        # -h e_z.(t x n)
        R[r] -= h * (cs * fy - sn * fx)
        _add(B, r, r, ck * h * (sn * fy + cs * fx))
        _add(B, r, r + 1, cl * h * sn)
        _add(B, r, r + 2, -cl * h * cs)
        # constraint rows
        rx, ry = r + 1, r + 2
        i0, i1 = 5 * j, 5 * j + 5
        g = 1.0 if mode == 1 else ck
        if mode == 0:
            R[rx] = u[i1] - u[i0] - h * cs
            R[ry] = u[i1 + 1] - u[i0 + 1] - h * sn
        else:
            w2 = v[r] * v[r]
            R[rx] = acc[i1] - acc[i0] + h * sn * acc[r] + h * cs * w2
            R[ry] = acc[i1 + 1] - acc[i0 + 1] - h * cs * acc[r] + h * sn * w2
        _add(B, rx, i1, g)
        _add(B, rx, i0, -g)
        _add(B, rx, r, g * h * sn)
        _add(B, ry, i1 + 1, g)
        _add(B, ry, i0 + 1, -g)
        _add(B, ry, r, -g * h * cs)


@njit(cache=True, nogil=True)
def band_solve(B, rhs, n):
    """Solve A x = rhs in place (x returned in ``rhs``) by banded Gaussian elimination with
    partial pivoting (the saddle-point structure has zero diagonal blocks): :func:`band_factor`
    then :func:`band_lu_solve`. ``B`` is destroyed. Returns OK or SINGULAR."""
    piv = np.empty(n, dtype=np.int64)
    st = band_factor(B, piv, n)
    if st == OK:
        band_lu_solve(B, piv, rhs, n)
    return st


@njit(cache=True, nogil=True)
def band_factor(B, piv, n):
    """Banded LU with partial pivoting in place (the pivoting of :func:`band_solve`), keeping the
    multipliers in the sub-diagonal slots of ``B`` and the row swaps in ``piv`` (int64, (n,)) so
    that :func:`band_lu_solve` reuses the factors. Returns OK or SINGULAR."""
    for k in range(n):
        rmax = min(k + KL, n - 1)
        cmax = min(k + KL + KU, n - 1)
        pk = k
        amax = abs(B[k, KL])
        for r in range(k + 1, rmax + 1):
            a = abs(B[r, k - r + KL])
            if a > amax:
                amax = a
                pk = r
        if not (amax > 0.0) or not math.isfinite(amax):
            return SINGULAR
        piv[k] = pk
        if pk != k:
            for col in range(k, cmax + 1):
                tmp = B[k, col - k + KL]
                B[k, col - k + KL] = B[pk, col - pk + KL]
                B[pk, col - pk + KL] = tmp
        d = B[k, KL]
        for r in range(k + 1, rmax + 1):
            lf = B[r, k - r + KL] / d
            B[r, k - r + KL] = lf
            if lf != 0.0:
                for col in range(k + 1, cmax + 1):
                    B[r, col - r + KL] -= lf * B[k, col - k + KL]
    return OK


@njit(cache=True, nogil=True)
def band_lu_solve(B, piv, rhs, n):
    """Solve A x = rhs in place with the factors of :func:`band_factor`. The back substitution
    adds the newest unknown last, so the other products of a row need not wait for it (a
    latency chain of one multiply-add per row instead of KL + KU: 1.6x faster)."""
    for k in range(n):
        pk = piv[k]
        if pk != k:
            tmp = rhs[k]
            rhs[k] = rhs[pk]
            rhs[pk] = tmp
        x = rhs[k]
        if x != 0.0:
            for d in range(1, min(KL, n - 1 - k) + 1):
                rhs[k + d] -= B[k + d, KL - d] * x
    for k in range(n - 1, -1, -1):
        s = rhs[k]
        for d in range(min(KL + KU, n - 1 - k), 0, -1):
            s -= B[k, KL + d] * rhs[k + d]
        rhs[k] = s / B[k, KL]


@njit(cache=True, nogil=True)
def spd_band_solve(B, rhs, n, p):
    """Solve A x = rhs in place for a symmetric positive definite A of half-bandwidth ``p`` <=
    KL (stored as by :func:`_add`; only its lower band is read) by banded Cholesky, A = L L^T
    (Golub & Van Loan, Matrix Computations, 4th ed., algorithm 4.3.5), L overwriting the lower
    band of ``B``. About n p^2 operations instead of the n KL (KL + KU) of :func:`band_solve`:
    the velocity projection's G W G^T has p = 2. Returns OK, or SINGULAR for a pivot that is not
    positive (A not positive definite)."""
    for k in range(n):
        j0 = max(0, k - p)
        s = B[k, KL]
        for j in range(j0, k):
            s -= B[k, j - k + KL] ** 2
        if not (s > 0.0) or not math.isfinite(s):
            return SINGULAR
        d = math.sqrt(s)
        B[k, KL] = d
        for i in range(k + 1, min(k + p, n - 1) + 1):
            s = B[i, k - i + KL]
            for j in range(max(0, i - p), k):
                s -= B[i, j - i + KL] * B[k, j - k + KL]
            B[i, k - i + KL] = s / d
    for k in range(n):                       # L y = rhs
        s = rhs[k]
        for j in range(max(0, k - p), k):
            s -= B[k, j - k + KL] * rhs[j]
        rhs[k] = s / B[k, KL]
    for k in range(n - 1, -1, -1):           # L^T x = y
        s = rhs[k]
        for i in range(k + 1, min(k + p, n - 1) + 1):
            s -= B[i, k - i + KL] * rhs[i]
        rhs[k] = s / B[k, KL]
    return OK


@njit(cache=True, nogil=True)
def energies(u, v, p, c, out):
    """out[0] = bending energy E_B, out[1] = kinetic energy E_K (translation + rotation), J.
    E_B = sum EI (th_i - th_{i-1})^2 / (2h) (+ EI (th - th_clamp)^2 / h per clamp), consistent
    with the moments of :func:`assemble`."""
    N = c[C_N]
    h, m, EI, rhoI = p[P_H], p[P_M], p[P_EI], p[P_RHOI]
    eb = 0.0
    for j in range(1, N):
        d = u[5 * j + 2] - u[5 * j - 3]
        eb += 0.5 * EI * d * d / h
    if c[C_BC0] == BC_CLAMPED:
        d = u[2] - p[P_TH0]
        eb += EI * d * d / h
    if c[C_BCL] == BC_CLAMPED:
        d = u[5 * N - 3] - p[P_THL]
        eb += EI * d * d / h
    ek = 0.0
    for i in range(N + 1):
        w = h if (0 < i < N) else 0.5 * h
        ek += 0.5 * m * w * (v[5 * i] ** 2 + v[5 * i + 1] ** 2)
    for j in range(N):
        ek += 0.5 * rhoI * h * v[5 * j + 2] ** 2
    out[0] = eb
    out[1] = ek


@njit(cache=True, nogil=True)
def powers(u, v, t, p, c, out):
    """Power of the external loads at one instant, W: out[0] follower force, out[1] drag
    (<= 0), out[2] perturbation load."""
    N = c[C_N]
    L, h, sF, cn, ct = p[P_L], p[P_H], p[P_FS], p[P_CN], p[P_CT]
    drag = c[C_DRAG]
    pulse = _pulse(t, p)
    pf = 0.0
    pd = 0.0
    pp = 0.0
    for j in range(N):
        th = u[5 * j + 2]
        vx = 0.5 * (v[5 * j] + v[5 * j + 5])
        vy = 0.5 * (v[5 * j + 1] + v[5 * j + 6])
        pf -= sF * h * (math.cos(th) * vx + math.sin(th) * vy)
    for i in range(N + 1):
        w = h if (0 < i < N) else 0.5 * h
        vx, vy = v[5 * i], v[5 * i + 1]
        if drag != DRAG_NONE:
            jlo, jhi, wj = _node_segments(i, N)
            phi = wj * (u[5 * jlo + 2] + u[5 * jhi + 2]) if jlo != jhi else u[5 * jlo + 2]
            tx, ty = math.cos(phi), math.sin(phi)
            ut = vx * tx + vy * ty
            un = -vx * ty + vy * tx
            if drag == DRAG_STOKES:
                pd -= w * (cn * un * un + ct * ut * ut)
            else:
                pd -= w * (cn * abs(un) * un * un + ct * abs(ut) * ut * ut)
        pp += w * pulse * (i * h / L) * vy
    out[0] = pf
    out[1] = pd
    out[2] = pp


@njit(cache=True, nogil=True)
def initial_acceleration(u, v, t, p, c, R, B, acc):
    """Consistent acc(0) and internal forces n(0) for a state (u, v) that satisfies the
    constraints: solves [M G^T; G 0] [acc; n] = [f; -Gdot v] (one linear solve). Returns status."""
    n = u.shape[0]
    acc[:] = 0.0
    assemble(u, v, acc, t, p, c, 0.0, 0.0, 1.0, np.int64(1), R, B)
    for k in range(n):
        R[k] = -R[k]
    st = band_solve(B, R, n)
    if st != OK:
        return st
    for k in range(n):
        if is_q(k):
            acc[k] = R[k]
        else:
            u[k] += R[k]
    return OK


@njit(cache=True, nogil=True)
def project_velocity(u, v, p, c, B, rhs):
    """Post-stabilization of the velocities (Ascher, Chin, Petzold & Reich 1995): replace v by
    its M-orthogonal projection onto the tangent space of the constraints,
    v <- v - W G^T (G W G^T)^{-1} G v with W = M^{-1}, G v_j = v_{j+1} - v_j - h th'_j t_j^perp.
    Index-3 generalized-alpha leaves G v = O(local error); without this the velocity drift can
    feed energy into the rod at rho_inf near 1. The projection never raises the kinetic energy.
    Without rotary inertia the angle slots get the weight of a rotary inertia m h^2 / 12."""
    N = c[C_N]
    h, m, rhoI = p[P_H], p[P_M], p[P_RHOI]
    bc0, bcL = c[C_BC0], c[C_BCL]
    if bc0 != BC_FREE:
        v[0] = 0.0
        v[1] = 0.0
    if bcL != BC_FREE:
        v[5 * N] = 0.0
        v[5 * N + 1] = 0.0
    wth = 1.0 / (h * (rhoI if rhoI > 0.0 else m * h * h / 12.0))
    n = 2 * N
    B[:n, :] = 0.0
    for j in range(N):
        th = u[5 * j + 2]
        px, py = -math.sin(th), math.cos(th)   # t_perp
        i0, i1 = 5 * j, 5 * j + 5
        w0 = 0.0 if (j == 0 and bc0 != BC_FREE) else 1.0 / (m * (h if j > 0 else 0.5 * h))
        w1 = 0.0 if (j == N - 1 and bcL != BC_FREE) else 1.0 / (m * (h if j + 1 < N else 0.5 * h))
        rhs[2 * j] = v[i1] - v[i0] - h * v[5 * j + 2] * px
        rhs[2 * j + 1] = v[i1 + 1] - v[i0 + 1] - h * v[5 * j + 2] * py
        # diagonal 2x2 block: (w0 + w1) I + h^2 wth t_perp t_perp^T
        r0, r1 = 2 * j, 2 * j + 1
        _add(B, r0, r0, w0 + w1 + h * h * wth * px * px)
        _add(B, r0, r1, h * h * wth * px * py)
        _add(B, r1, r0, h * h * wth * py * px)
        _add(B, r1, r1, w0 + w1 + h * h * wth * py * py)
        if j + 1 < N:   # coupling through the shared node j+1: -w1 I
            _add(B, r0, r0 + 2, -w1)
            _add(B, r1, r1 + 2, -w1)
            _add(B, r0 + 2, r0, -w1)
            _add(B, r1 + 2, r1, -w1)
    st = spd_band_solve(B, rhs, n, np.int64(2))
    if st != OK:
        return st
    for j in range(N):
        yx, yy = rhs[2 * j], rhs[2 * j + 1]
        th = u[5 * j + 2]
        px, py = -math.sin(th), math.cos(th)
        i0, i1 = 5 * j, 5 * j + 5
        w0 = 0.0 if (j == 0 and bc0 != BC_FREE) else 1.0 / (m * (h if j > 0 else 0.5 * h))
        w1 = 0.0 if (j == N - 1 and bcL != BC_FREE) else 1.0 / (m * (h if j + 1 < N else 0.5 * h))
        v[i0] += w0 * yx
        v[i0 + 1] += w0 * yy
        v[i1] -= w1 * yx
        v[i1 + 1] -= w1 * yy
        v[5 * j + 2] += wth * h * (px * yx + py * yy)
    return OK


@njit(cache=True, nogil=True)
def galpha_coefficients(rho_inf):
    """(alpha_m, alpha_f, gamma, beta) of Chung & Hulbert (1993) for spectral radius rho_inf,
    in the convention where alpha weights the old step (physics.md section 2)."""
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return am, af, gamma, beta


@njit(cache=True, nogil=True)
def step(u, v, a, acc, t, dt, p, c, rho_inf, tol, max_it, R, B, chord, B2, piv, lu):
    """One generalized-alpha step from t to t + dt, in place, from the constant-acceleration
    predictor. Returns (status, iterations). On failure the state is garbage and the caller
    restores it.

    ``chord`` False: Newton's method, a new Jacobian every iteration, stopped when the increment
    max |du| (positions / L, angles) is <= tol (the accepted iterate is then far more accurate
    than tol: quadratic convergence). The periodic-orbit tangent (:func:`orbit_run`) uses this.
    ``B2``, ``piv`` and ``lu`` unused.

    ``chord`` True (:func:`run`): the chord method (simplified Newton: the Jacobian of the first
    iterate, factored once by :func:`band_factor` and reused; ``B2`` and ``piv`` scratch; Hairer
    & Wanner, Solving ODEs II, section IV.8, the same iteration in implicit integrators). It
    stops when the increment is <= tol (its contraction theta = |d_k| / |d_(k-1)| is about the
    size of the first increment, so the accepted iterate's error is about theta |d_k| << tol),
    or when the estimated error theta / (1 - theta) |d_k| is <= CHORD_KAPPA tol; a theta >=
    CHORD_THETA re-factors the Jacobian at the current iterate. An iteration after the first
    costs an assembly and two triangular solves instead of a factorization: 1.2-1.4x faster
    steps, one more iteration per step on average. A step whose predecessor of the same size
    took at most REUSE_ITS iterations starts from that step's factors (``lu`` = [step size of
    the factors in ``B``, iterations of the last step], updated here): in nearly linear motion
    (small runs near a threshold, the straight cantilever) a step is then one assembly and two
    triangular solves, 1.8x faster. A non-finite increment from such old factors re-factors at
    once. With reused factors a step depends on the steps before it, so a run cut into chunks
    can differ from one run by O(tol); without, a step depends on its start only. (Stopping on
    the estimated error <= tol, kappa = 1, would save another 10 %, but lets errors of 1e-9
    accumulate: 10x the energy drift of the undamped test in tests/test_engine.py.)"""
    n = u.shape[0]
    L = p[P_L]
    am, af, gamma, beta = galpha_coefficients(rho_inf)
    for k in range(n):
        if is_q(k):
            an = a[k]
            a_new = ((1.0 - af) * acc[k] + af * acc[k] - am * an) / (1.0 - am)
            u[k] += dt * v[k] + dt * dt * ((0.5 - beta) * an + beta * a_new)
            v[k] += dt * ((1.0 - gamma) * an + gamma * a_new)
            a[k] = a_new
    cu = 1.0 / (beta * dt * dt)
    cvv = gamma / (beta * dt)
    caa = (1.0 - am) / ((1.0 - af) * beta * dt * dt)
    t1 = t + dt
    # the factors in B of an earlier step of this size, when that step was nearly linear
    fresh = not (chord and lu[0] == dt and lu[1] <= REUSE_ITS)
    stale = not fresh
    prev = 0.0
    for it in range(1, max_it + 1):
        if chord and not fresh:
            assemble(u, v, acc, t1, p, c, 1.0, cvv, caa, np.int64(0), R, B2)
        else:
            assemble(u, v, acc, t1, p, c, 1.0, cvv, caa, np.int64(0), R, B)
        for k in range(n):
            R[k] = -R[k]
        if not chord:
            st = band_solve(B, R, n)
        elif fresh:
            st = band_factor(B, piv, n)
            lu[0] = dt if st == OK else 0.0
            if st == OK:
                band_lu_solve(B, piv, R, n)
            fresh = False
            stale = False
        else:
            st = OK
            band_lu_solve(B, piv, R, n)
            if stale and not np.all(np.isfinite(R)):
                fresh = True     # an earlier step's Jacobian failed here: a new one
                prev = 0.0
                continue
        if st != OK:
            return st, it
        err = 0.0
        for k in range(n):
            d = R[k]
            if not math.isfinite(d):
                return NOT_FINITE, it
            u[k] += d
            if is_q(k):
                v[k] += cvv * d
                acc[k] += caa * d
                a[k] += cu * d
                e = abs(d) if k % 5 == 2 else abs(d) / L
                if e > err:
                    err = e
        if err <= tol:
            lu[1] = it
            return OK, it
        if chord and prev > 0.0 and err < prev and err * err <= CHORD_KAPPA * tol * (prev - err):
            lu[1] = it       # estimated error theta / (1 - theta) |d_k| <= kappa tol
            return OK, it
        if chord and prev > 0.0 and err >= CHORD_THETA * prev:
            fresh = True     # slow contraction: a new Jacobian at this iterate
        prev = err
    return NEWTON_FAILED, max_it


class Model(NamedTuple):
    """What a run needs besides the state: the scene's float parameters ``p`` (P_SIZE,) and
    integer codes ``c`` (C_SIZE,), and the solver controls ``ctrl`` = [rho_inf, newton_tol,
    max_newton, max_halvings] (float64)."""

    p: np.ndarray
    c: np.ndarray
    ctrl: np.ndarray


class Dynamic(NamedTuple):
    """The integrator state, updated in place: unknowns ``u``, velocity ``v``,
    pseudo-acceleration ``a``, acceleration ``acc`` (all (5N+2,)) and ``work`` = [W_F, D, W_pert]
    (J; D >= 0 the energy lost to drag)."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    acc: np.ndarray
    work: np.ndarray


class Record(NamedTuple):
    """Output buffers of :func:`run`: ``t`` (n_save,), ``u`` and ``v`` (n_save, 5N+2), ``e``
    (n_save, 5) = E_B, E_K, W_F, D, W_pert, and ``stats`` (int64, 6) = [status, steps done,
    Newton iterations, retried steps, most iterations of a step, samples written]."""

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    e: np.ndarray
    stats: np.ndarray


@njit(cache=True, nogil=True)
def _save(k, t, dyn, p, c, rec, e2):
    energies(dyn.u, dyn.v, p, c, e2)
    rec.t[k] = t
    rec.u[k, :] = dyn.u
    rec.v[k, :] = dyn.v
    rec.e[k, 0], rec.e[k, 1] = e2[0], e2[1]
    rec.e[k, 2], rec.e[k, 3], rec.e[k, 4] = dyn.work[0], dyn.work[1], dyn.work[2]


@njit(cache=True, nogil=True)
def run(dyn, model, t0, dt, n_steps, save_every, rec):
    """Integrate ``n_steps`` steps of size ``dt`` from ``t0``, in place on ``dyn``
    (:class:`Dynamic`), with the scene and controls of ``model`` (:class:`Model`), saving every
    ``save_every`` steps into ``rec`` (:class:`Record`; sample 0 = the initial state; 0 saves
    nothing).

    A step that fails (Newton not converged, singular matrix, non-finite increment) is retried
    as 2, 4, ... 2**max_halvings sub-steps; if every level fails the run stops, the state is the
    last good one and ``rec.stats[0]`` holds the status of the last failed attempt
    (NEWTON_FAILED, SINGULAR or NOT_FINITE). Work and dissipation are integrated by the
    trapezoid rule on the step's end points, consistent with the second-order scheme.
    Returns nothing; never raises.
    """
    u, v, a, acc, work = dyn.u, dyn.v, dyn.a, dyn.acc, dyn.work
    p, c, ctrl = model.p, model.c, model.ctrl
    stats = rec.stats
    n = u.shape[0]
    rho_inf, tol = ctrl[0], ctrl[1]
    max_it, max_halv = int(ctrl[2]), int(ctrl[3])
    R = np.empty(n)
    B = np.empty((n, BW))
    su = np.empty(n)
    sv = np.empty(n)
    sa = np.empty(n)
    sacc = np.empty(n)
    e2 = np.empty(2)
    pw0 = np.empty(3)
    pw1 = np.empty(3)
    LU = np.empty((n, BW))              # the chord's factors, kept from step to step (B is the
    piv = np.empty(n, dtype=np.int64)   # chord's assembly scratch and then the projection's)
    lu = np.zeros(2)                    # the step size of the factors in LU (0: none), the
    #                                     iterations of the last step
    stats[:] = 0
    t = t0
    powers(u, v, t, p, c, pw0)
    k_save = 0
    if save_every > 0:
        _save(np.int64(0), t, dyn, p, c, rec, e2)
        k_save = 1
    for s in range(n_steps):
        su[:] = u
        sv[:] = v
        sa[:] = a
        sacc[:] = acc
        ok = False
        failure = OK
        for lev in range(max_halv + 1):
            nsub = 1 << lev
            h_sub = dt / nsub
            good = True
            tt = t
            pa = pw0.copy()
            wk = work.copy()
            for _ in range(nsub):
                st, its = step(u, v, a, acc, tt, h_sub, p, c, rho_inf, tol, max_it, R, LU,
                               True, B, piv, lu)
                stats[2] += its
                if its > stats[4]:
                    stats[4] = its
                if st == OK:
                    st = project_velocity(u, v, p, c, B, R)
                if st != OK:
                    good = False
                    failure = st
                    break
                tt += h_sub
                powers(u, v, tt, p, c, pw1)
                # W_F and W_pert accumulate power; D accumulates minus the drag power
                wk[0] += 0.5 * h_sub * (pa[0] + pw1[0])
                wk[1] -= 0.5 * h_sub * (pa[1] + pw1[1])
                wk[2] += 0.5 * h_sub * (pa[2] + pw1[2])
                pa[:] = pw1
            if good:
                ok = True
                work[0], work[1], work[2] = wk[0], wk[1], wk[2]
                pw0[:] = pa
                if lev > 0:
                    stats[3] += 1
                break
            u[:] = su
            v[:] = sv
            a[:] = sa
            acc[:] = sacc
        if not ok:
            stats[0] = failure
            stats[5] = k_save
            return
        t = t0 + (s + 1) * dt
        stats[1] = s + 1
        if save_every > 0 and (s + 1) % save_every == 0 and k_save < rec.t.shape[0]:
            _save(k_save, t, dyn, p, c, rec, e2)
            k_save += 1
    stats[5] = k_save


# ==================================================================================================
# Tangent-linear propagation of the discrete time-T map (periodic orbits: rodsweep.solve.orbits).
# The map is :func:`step` with ``chord`` False (Newton from the constant-acceleration predictor).
#
# One step of the map, z_n = (u, v, a, acc)_n -> z_{n+1}, is :func:`step` followed by
# :func:`project_velocity`. Its derivative (Sanchez, Net, Garcia-Archilla & Simo 2004, J. Comput.
# Phys. 201:13, time-stepper shooting): with x = u_{n+1} (configuration and multipliers) and
# Delta = q_{n+1} - q_pred, the converged step satisfies R(x, v_pred + cvv Delta, acc_n + caa
# Delta) = 0, so
#     J dx = -(C e_v + M e_acc + dR/d(sF) d(sF)),  J = K + cvv C + caa M (the Newton matrix at the
#     converged state), e_v = dv_pred - cvv dq_pred - (cvv/dt) Delta ddt,
#     e_acc = dacc_n - caa dq_pred - (2 caa/dt) Delta ddt, e_a = da_pred - cu dq_pred - (2 cu/dt) Delta ddt,
# and then dq = dx, dv = e_v + cvv dx, dacc = e_acc + caa dx, da = e_a + cu dx; the projection
# v <- v - W G^T y, (G W G^T) y = G v, differentiates to
#     w = dv - W (dG^T y),  (G W G^T) dy = G w + dG v_new,  dv_new = w - W G^T dy.
# The step's Jacobian is re-assembled and factored at the converged state (the Newton iterations
# factor it one iterate earlier), so the derivative is exact up to the step's Newton tolerance.
# ==================================================================================================


@njit(cache=True, nogil=True)
def band_matvec(B, x, y, n):
    """y = A x for an assembled (not factored) band ``B``."""
    for r in range(n):
        s = 0.0
        for col in range(max(0, r - KL), min(n - 1, r + KL + KU) + 1):
            s += B[r, col - r + KL] * x[col]
        y[r] = s


@njit(cache=True, nogil=True)
def follower_dR(u, p, c, out):
    """out = dR/d(sigma F) at fixed state (the residual of :func:`assemble` is affine in it)."""
    N = c[C_N]
    h2 = 0.5 * p[P_H]
    bc0, bcL = c[C_BC0], c[C_BCL]
    out[:] = 0.0
    for i in range(N + 1):
        if (i == 0 and bc0 != BC_FREE) or (i == N and bcL != BC_FREE):
            continue
        jlo, jhi, _ = _node_segments(i, N)
        for j in range(jlo, jhi + 1):
            th = u[5 * j + 2]
            out[5 * i] += h2 * math.cos(th)
            out[5 * i + 1] += h2 * math.sin(th)


@njit(cache=True, nogil=True)
def _proj_weights(j, N, bc0, bcL, m, h):
    w0 = 0.0 if (j == 0 and bc0 != BC_FREE) else 1.0 / (m * (h if j > 0 else 0.5 * h))
    w1 = 0.0 if (j == N - 1 and bcL != BC_FREE) else 1.0 / (m * (h if j + 1 < N else 0.5 * h))
    return w0, w1


@njit(cache=True, nogil=True)
def proj_factor(u, v, p, c, B, piv, y):
    """Factor G W G^T of :func:`project_velocity` at configuration ``u`` into (B, piv) and solve
    (G W G^T) y = G v (``v`` with its fixed-end slots already zero). Returns a status."""
    N = c[C_N]
    h, m, rhoI = p[P_H], p[P_M], p[P_RHOI]
    bc0, bcL = c[C_BC0], c[C_BCL]
    wth = 1.0 / (h * (rhoI if rhoI > 0.0 else m * h * h / 12.0))
    n = 2 * N
    B[:n, :] = 0.0
    for j in range(N):
        th = u[5 * j + 2]
        px, py = -math.sin(th), math.cos(th)
        i0, i1 = 5 * j, 5 * j + 5
        w0, w1 = _proj_weights(j, N, bc0, bcL, m, h)
        y[2 * j] = v[i1] - v[i0] - h * v[5 * j + 2] * px
        y[2 * j + 1] = v[i1 + 1] - v[i0 + 1] - h * v[5 * j + 2] * py
        r0, r1 = 2 * j, 2 * j + 1
        _add(B, r0, r0, w0 + w1 + h * h * wth * px * px)
        _add(B, r0, r1, h * h * wth * px * py)
        _add(B, r1, r0, h * h * wth * py * px)
        _add(B, r1, r1, w0 + w1 + h * h * wth * py * py)
        if j + 1 < N:
            _add(B, r0, r0 + 2, -w1)
            _add(B, r1, r1 + 2, -w1)
            _add(B, r0 + 2, r0, -w1)
            _add(B, r1 + 2, r1, -w1)
    st = band_factor(B, piv, n)
    if st != OK:
        return st
    band_lu_solve(B, piv, y, n)
    return OK


class Tape(NamedTuple):
    """What :func:`orbit_run` keeps of each step s for :func:`orbit_tangent` (n = 5N+2):
    ``Z`` (ns, 4, n) the state (u, v, a, acc) before the step, ``DQ`` (ns, n) q_{n+1} - q_pred,
    ``LU``/``PIV`` (ns, n, BW)/(ns, n) the factored Newton matrix at the converged state, ``CB``
    (ns, n, BW) the damping band dR/dv, ``MB`` (n, BW) the mass band dR/dacc (constant), ``FD``
    (ns, n) dR/d(sigma F), ``PLU``/``PPIV``/``Y`` (ns, 2N, BW)/(ns, 2N)/(ns, 2N) the factored
    projection matrix and its multipliers, ``UN``/``VN`` (ns, n) u and v after the step, and
    ``stats`` (int64, 4) = [status, steps done, Newton iterations, most iterations of a step]."""

    Z: np.ndarray
    DQ: np.ndarray
    LU: np.ndarray
    PIV: np.ndarray
    CB: np.ndarray
    MB: np.ndarray
    FD: np.ndarray
    PLU: np.ndarray
    PPIV: np.ndarray
    Y: np.ndarray
    UN: np.ndarray
    VN: np.ndarray
    stats: np.ndarray


@njit(cache=True, nogil=True)
def orbit_run(dyn, model, dt, n_steps, tape):
    """``n_steps`` steps of size ``dt`` from t = 0 in place on ``dyn`` (:class:`Dynamic`; work is
    not accumulated), exactly the map of :func:`run` without sub-step retries (a failed step
    ends the run with its status in ``tape.stats[0]``), recording the :class:`Tape`."""
    u, v, a, acc = dyn.u, dyn.v, dyn.a, dyn.acc
    p, c, ctrl = model.p, model.c, model.ctrl
    n = u.shape[0]
    N = c[C_N]
    rho_inf, tol, max_it = ctrl[0], ctrl[1], int(ctrl[2])
    am, af, gamma, beta = galpha_coefficients(rho_inf)
    cvv = gamma / (beta * dt)
    caa = (1.0 - am) / ((1.0 - af) * beta * dt * dt)
    R = np.empty(n)
    B = np.empty((n, BW))
    no_piv = np.empty(0, dtype=np.int64)   # step's chord-mode scratch, unused here
    no_lu = np.zeros(2)
    qp = np.empty(n)
    stats = tape.stats
    stats[:] = 0
    assemble(u, v, acc, 0.0, p, c, 0.0, 0.0, 1.0, np.int64(0), R, tape.MB)
    t = 0.0
    for s in range(n_steps):
        tape.Z[s, 0, :] = u
        tape.Z[s, 1, :] = v
        tape.Z[s, 2, :] = a
        tape.Z[s, 3, :] = acc
        for k in range(n):
            if is_q(k):
                ap = (acc[k] - am * a[k]) / (1.0 - am)
                qp[k] = u[k] + dt * v[k] + dt * dt * ((0.5 - beta) * a[k] + beta * ap)
        st, its = step(u, v, a, acc, t, dt, p, c, rho_inf, tol, max_it, R, B, False, B,
                       no_piv, no_lu)
        stats[2] += its
        if its > stats[3]:
            stats[3] = its
        if st != OK:
            stats[0] = st
            return
        for k in range(n):
            tape.DQ[s, k] = u[k] - qp[k] if is_q(k) else 0.0
        t += dt
        assemble(u, v, acc, t, p, c, 1.0, cvv, caa, np.int64(0), R, tape.LU[s])
        st = band_factor(tape.LU[s], tape.PIV[s], n)
        if st != OK:
            stats[0] = st
            return
        assemble(u, v, acc, t, p, c, 0.0, 1.0, 0.0, np.int64(0), R, tape.CB[s])
        follower_dR(u, p, c, tape.FD[s])
        if c[C_BC0] != BC_FREE:
            v[0] = 0.0
            v[1] = 0.0
        if c[C_BCL] != BC_FREE:
            v[5 * N] = 0.0
            v[5 * N + 1] = 0.0
        st = proj_factor(u, v, p, c, tape.PLU[s], tape.PPIV[s], tape.Y[s])
        if st == OK:
            st = project_velocity(u, v, p, c, B, R)
        if st != OK:
            stats[0] = st
            return
        tape.UN[s, :] = u
        tape.VN[s, :] = v
        stats[1] = s + 1


@njit(cache=True, nogil=True)
def orbit_tangent(tape, p, c, rho_inf, dt, n_steps, dz, ddt, dsf):
    """Propagate k tangent directions through the recorded steps, in place: ``dz`` (k, 4, n)
    holds (du, dv, da, dacc) (force slots ignored on input, du's force slots hold dn on output),
    ``ddt`` (k,) a change of the step size and ``dsf`` (k,) of sigma F, per direction. Implements
    the linearization written at the top of this section. Never raises."""
    n = dz.shape[2]
    N = c[C_N]
    kdir = dz.shape[0]
    h, m, rhoI = p[P_H], p[P_M], p[P_RHOI]
    bc0, bcL = c[C_BC0], c[C_BCL]
    wth = 1.0 / (h * (rhoI if rhoI > 0.0 else m * h * h / 12.0))
    am, af, gamma, beta = galpha_coefficients(rho_inf)
    cu = 1.0 / (beta * dt * dt)
    cvv = gamma / (beta * dt)
    caa = (1.0 - am) / ((1.0 - af) * beta * dt * dt)
    ev = np.empty(n)
    eacc = np.empty(n)
    ea = np.empty(n)
    rhs = np.empty(n)
    ry = np.empty(2 * N)
    for s in range(n_steps):
        Z = tape.Z[s]
        DQ = tape.DQ[s]
        for i in range(kdir):
            du, dv, da, dacc = dz[i, 0], dz[i, 1], dz[i, 2], dz[i, 3]
            dd = ddt[i]
            for k in range(n):
                if is_q(k):
                    an = Z[2, k]
                    apn = (Z[3, k] - am * an) / (1.0 - am)
                    dap = (dacc[k] - am * da[k]) / (1.0 - am)
                    dqp = du[k] + dt * dv[k] + dt * dt * ((0.5 - beta) * da[k] + beta * dap) \
                        + dd * (Z[1, k] + 2.0 * dt * ((0.5 - beta) * an + beta * apn))
                    dvp = dv[k] + dt * ((1.0 - gamma) * da[k] + gamma * dap) \
                        + dd * ((1.0 - gamma) * an + gamma * apn)
                    ev[k] = dvp - cvv * dqp - dd * (cvv / dt) * DQ[k]
                    eacc[k] = dacc[k] - caa * dqp - dd * (2.0 * caa / dt) * DQ[k]
                    ea[k] = dap - cu * dqp - dd * (2.0 * cu / dt) * DQ[k]
                else:
                    ev[k] = 0.0
                    eacc[k] = 0.0
                    ea[k] = 0.0
            # C e_v + M e_acc: dR/dv has only the nodes' 2x2 drag blocks, dR/dacc is diagonal
            CB = tape.CB[s]
            for k in range(n):
                rhs[k] = -tape.MB[k, KL] * eacc[k] - tape.FD[s, k] * dsf[i]
            for nd in range(N + 1):
                ix, iy = 5 * nd, 5 * nd + 1
                rhs[ix] -= CB[ix, KL] * ev[ix] + CB[ix, KL + 1] * ev[iy]
                rhs[iy] -= CB[iy, KL - 1] * ev[ix] + CB[iy, KL] * ev[iy]
            band_lu_solve(tape.LU[s], tape.PIV[s], rhs, n)
            for k in range(n):
                du[k] = rhs[k]
                if is_q(k):
                    dv[k] = ev[k] + cvv * rhs[k]
                    dacc[k] = eacc[k] + caa * rhs[k]
                    da[k] = ea[k] + cu * rhs[k]
                else:
                    dv[k] = 0.0
                    dacc[k] = 0.0
                    da[k] = 0.0
            # the projection's derivative
            if bc0 != BC_FREE:
                dv[0] = 0.0
                dv[1] = 0.0
            if bcL != BC_FREE:
                dv[5 * N] = 0.0
                dv[5 * N + 1] = 0.0
            un = tape.UN[s]
            vn = tape.VN[s]
            Y = tape.Y[s]
            for j in range(N):
                th = un[5 * j + 2]
                cs, sn = math.cos(th), math.sin(th)
                dth = rhs[5 * j + 2]
                dv[5 * j + 2] -= wth * h * (cs * Y[2 * j] + sn * Y[2 * j + 1]) * dth
            for j in range(N):
                th = un[5 * j + 2]
                cs, sn = math.cos(th), math.sin(th)
                px, py = -sn, cs
                dth = rhs[5 * j + 2]
                i0, i1 = 5 * j, 5 * j + 5
                ry[2 * j] = dv[i1] - dv[i0] - h * dv[5 * j + 2] * px + h * vn[5 * j + 2] * dth * cs
                ry[2 * j + 1] = dv[i1 + 1] - dv[i0 + 1] - h * dv[5 * j + 2] * py \
                    + h * vn[5 * j + 2] * dth * sn
            band_lu_solve(tape.PLU[s], tape.PPIV[s], ry, 2 * N)
            for j in range(N):
                th = un[5 * j + 2]
                px, py = -math.sin(th), math.cos(th)
                i0, i1 = 5 * j, 5 * j + 5
                w0, w1 = _proj_weights(j, N, bc0, bcL, m, h)
                yx, yy = ry[2 * j], ry[2 * j + 1]
                dv[i0] += w0 * yx
                dv[i0 + 1] += w0 * yy
                dv[i1] -= w1 * yx
                dv[i1 + 1] -= w1 * yy
                dv[5 * j + 2] += wth * h * (px * yx + py * yy)

"""Numba kernels of the 3D inextensible, unshearable Kirchhoff rod: residual, banded Jacobian,
banded LU solve, generalized-alpha step and run loop, in the style of :mod:`rod2d`. Plain float64
arrays and integer codes only; nothing here raises, failures come back as status codes.

Discretization (docs/rod3d.md). ``N`` segments of length ``h = L/N``; nodes ``i = 0..N`` carry
positions ``r_i``; segment ``j`` carries a quaternion ``p_j`` (its material frame
``d_k = R(p_j) D_k`` with reference directors D1 = e_y, D2 = e_z, D3 = e_x, so the unstressed rod
lies along x and rotations about e_z keep it in the x-y plane), the internal force ``n_j``
(multiplier of ``r_{j+1} - r_j - h d3(p_j) = 0``) and ``lam_j`` (multiplier of
``(|p_j|^2 - 1)/2 = 0``). Two hinge multipliers sit at each end. Layout, ``n = 11 N + 7``:

    u = [mu0_a, mu0_b, r_0(3), p_0(4), n_0(3), lam_0, r_1, ..., lam_{N-1}, r_N(3), muL_a, muL_b]

node i at ``2 + 11 i``, quaternion j at ``2 + 11 j + 3``, force at ``+7``, lam at ``+10``.
``v``, ``acc`` share the layout (multiplier slots unused). Equations (rows in the same layout):

* node i: ``m w_i r_i'' = n_i - n_{i-1} + w_i (f_drag + f_pert) + f_follower`` (w = h, h/2 at the
  ends; a fixed node replaces its rows by ``r - r_end = 0``);
* quaternion j: Lagrange's equations of
  ``T_rot = 2 h p'^T G^T J G p'`` (body angular velocity ``Omega = 2 G(p) p'``, G(p) q =
  vec(conj(p) q)), i.e. ``4h G^T J G p'' + 8h G(p')^T J G(p) p' + dV/dp - h D(p)^T n + lam p
  (+ hinge multipliers) = 0`` with ``D = d d3/dp``;
* bending and twist (Lang, Linn & Arnold 2011, Multibody Syst. Dyn. 25:285): discrete Darboux
  vector ``kappa_{j+1/2} = (2/h) vec(conj(p_j) p_{j+1})`` in reference components (x: twist,
  y: about d1, z: about d2), ``V = sum (h/2) kappa^T B kappa``, B = diag(GJ, EI1, EI2); a clamp
  is a ghost segment at distance h/2 with weight h/2 (rod2d's ``2 EI (th0 - thc)/h``):
  ``kappa = (4/h) vec(conj(p_c) p_0)``;
* hinge end: the end segment rotates only about e_z: ``p[1] = p[2] = 0`` (two multipliers).

Loads as in rod2d: follower ``-sigma F h d3_j`` shared by the two nodes of segment j; drag at the
nodes with the tangent ``t = (d3_{i-1} + d3_i) / |...|`` (planar: exactly rod2d's mean angle);
perturbation dead load ``amp (s/L) sin(pi t/dur) e`` along the unit vector e for t < dur.

Time stepping: generalized-alpha for constrained systems (Arnold & Bruls 2007) with Chung &
Hulbert parameters, as rod2d, each step solved by rod2d's chord iteration (:func:`step`);
velocity post-stabilization after each step.

Every kernel is compiled with ``error_model="numpy"``: a division by zero gives inf/NaN (caught
as NOT_FINITE or SINGULAR) instead of raising.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from rodsweep.model.kernels import rod2d as _rod2d

# integer codes (0..2 as rod2d)
BC_FREE, BC_PINNED, BC_CLAMPED, BC_HINGE = 0, 1, 2, 3
DRAG_NONE, DRAG_STOKES, DRAG_MORRISON = 0, 1, 2

# float parameter vector p
P_L, P_H, P_M, P_FS, P_CN, P_CT = 0, 1, 2, 3, 4, 5
P_B = 6      # 3: GJ, EI1, EI2 (reference components x, y, z)
P_J = 9      # 3: rhoJ, rhoI1, rhoI2
P_R0 = 12    # 3: position of end 0
P_Q0 = 15    # 4: clamp quaternion at end 0
P_RL = 19    # 3
P_QL = 22    # 4
P_PAMP, P_PDUR = 26, 27
P_PDIR = 28  # 3: unit direction of the perturbation load
P_SIZE = 31
# integer code vector c
C_N, C_BC0, C_BCL, C_DRAG = 0, 1, 2, 3
C_SIZE = 4

# band: A[r, col] stored at B[r, col - r + KL]
KL = 14
KU = 14
BW = 2 * KL + KU + 1

# status codes
OK, NEWTON_FAILED, NOT_FINITE, SINGULAR = 0, 1, 2, 3
#: a chord iteration that contracts the increment by less than this re-factors the Jacobian.
#: Not rod2d's 1/32: a 3D factorization costs 2.2 iterations (45 against 20 us at N = 20; 2D:
#: 1.5), so re-factoring pays later. Measured on 40 s runs at N = 20 (docs/performance.md
#: section 6.8): 1/32 re-factored 2.6 times per step on the smoke-3d cantilever (0.97x Newton's
#: speed), 1/8 once (1.3-1.4x), with the same or better speed on FF, PF and undamped FF; 1/4
#: exhausted max_newton on undamped FF (460 retried steps).
CHORD_THETA = 1.0 / 8.0
# REUSE_ITS and CHORD_KAPPA are rod2d's (tuned there, docs/performance.md section 1). numba
# freezes them into this module's compiled code and its cache is keyed on this file only:
# after changing them in rod2d, touch this file (or clear the cache).
REUSE_ITS, CHORD_KAPPA = _rod2d.REUSE_ITS, _rod2d.CHORD_KAPPA

BLK = 11     # unknowns per segment


@njit(cache=True, nogil=True, error_model="numpy")
def n_unknowns(N):
    return BLK * N + 7


@njit(cache=True, nogil=True, error_model="numpy")
def node(i):
    return 2 + BLK * i


@njit(cache=True, nogil=True, error_model="numpy")
def quat(j):
    return 5 + BLK * j


@njit(cache=True, nogil=True, error_model="numpy")
def is_q(k, n):
    """True for position/quaternion slots, False for multiplier slots."""
    return 2 <= k < n - 2 and (k - 2) % BLK < 7


@njit(cache=True, nogil=True, error_model="numpy")
def _add(B, r, col, val):
    B[r, col - r + KL] += val


@njit(cache=True, nogil=True, error_model="numpy")
def _gmat(x, o, G):
    """G(p) (3x4) with G(p) q = vec(conj(p) q), p = x[o:o+4]."""
    p0, p1, p2, p3 = x[o], x[o + 1], x[o + 2], x[o + 3]
    G[0, 0], G[0, 1], G[0, 2], G[0, 3] = -p1, p0, p3, -p2
    G[1, 0], G[1, 1], G[1, 2], G[1, 3] = -p2, -p3, p0, p1
    G[2, 0], G[2, 1], G[2, 2], G[2, 3] = -p3, p2, -p1, p0


@njit(cache=True, nogil=True, error_model="numpy")
def _dmat(x, o, D):
    """D(p) = d d3/dp (3x4), d3(p) = (p0^2+p1^2-p2^2-p3^2, 2(p1p2+p0p3), 2(p1p3-p0p2))."""
    p0, p1, p2, p3 = x[o], x[o + 1], x[o + 2], x[o + 3]
    D[0, 0], D[0, 1], D[0, 2], D[0, 3] = 2 * p0, 2 * p1, -2 * p2, -2 * p3
    D[1, 0], D[1, 1], D[1, 2], D[1, 3] = 2 * p3, 2 * p2, 2 * p1, 2 * p0
    D[2, 0], D[2, 1], D[2, 2], D[2, 3] = -2 * p2, 2 * p3, -2 * p0, 2 * p1


@njit(cache=True, nogil=True, error_model="numpy")
def _d3(x, o, out):
    p0, p1, p2, p3 = x[o], x[o + 1], x[o + 2], x[o + 3]
    out[0] = p0 * p0 + p1 * p1 - p2 * p2 - p3 * p3
    out[1] = 2.0 * (p1 * p2 + p0 * p3)
    out[2] = 2.0 * (p1 * p3 - p0 * p2)


@njit(cache=True, nogil=True, error_model="numpy")
def _rm(z0, z1, z2, M):
    """4x4 matrix of q -> q o (0, z) (right multiplication by a pure quaternion; antisymmetric)."""
    M[0, 0], M[0, 1], M[0, 2], M[0, 3] = 0.0, -z0, -z1, -z2
    M[1, 0], M[1, 1], M[1, 2], M[1, 3] = z0, 0.0, z2, -z1
    M[2, 0], M[2, 1], M[2, 2], M[2, 3] = z1, -z2, 0.0, z0
    M[3, 0], M[3, 1], M[3, 2], M[3, 3] = z2, z1, -z0, 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _gtwg(Ga, w, Gb, coef, B, r0, c0):
    """B[r0:r0+4, c0:c0+4] += coef Ga^T diag(w) Gb."""
    for a in range(4):
        for b in range(4):
            s = 0.0
            for k in range(3):
                s += Ga[k, a] * w[k] * Gb[k, b]
            if s != 0.0:
                _add(B, r0 + a, c0 + b, coef * s)


@njit(cache=True, nogil=True, error_model="numpy")
def _joint(pa, pb, cb, Bw, qa, qb, va, vb, ck, R, B, Ga, Gb, M):
    """Bending/twist energy cb w^T diag(Bw) w of w = G(pa) pb: gradient into R and ck * Hessian
    into B for the rows/columns of the variable quaternions (qa if va, qb if vb)."""
    _gmat(pa, 0, Ga)
    _gmat(pb, 0, Gb)
    w0 = Ga[0, 0] * pb[0] + Ga[0, 1] * pb[1] + Ga[0, 2] * pb[2] + Ga[0, 3] * pb[3]
    w1 = Ga[1, 0] * pb[0] + Ga[1, 1] * pb[1] + Ga[1, 2] * pb[2] + Ga[1, 3] * pb[3]
    w2 = Ga[2, 0] * pb[0] + Ga[2, 1] * pb[1] + Ga[2, 2] * pb[2] + Ga[2, 3] * pb[3]
    z0, z1, z2 = Bw[0] * w0, Bw[1] * w1, Bw[2] * w2
    c2 = 2.0 * cb
    _rm(z0, z1, z2, M)
    if va:   # dV/dpa = -2cb G(pb)^T z
        for l in range(4):
            R[qa + l] -= c2 * (Gb[0, l] * z0 + Gb[1, l] * z1 + Gb[2, l] * z2)
        _gtwg(Gb, Bw, Gb, ck * c2, B, qa, qa)
        if vb:
            _gtwg(Gb, Bw, Ga, -ck * c2, B, qa, qb)
            for a in range(4):
                for b in range(4):
                    if M[a, b] != 0.0:
                        _add(B, qa + a, qb + b, -ck * c2 * M[a, b])
    if vb:   # dV/dpb = 2cb G(pa)^T z
        for l in range(4):
            R[qb + l] += c2 * (Ga[0, l] * z0 + Ga[1, l] * z1 + Ga[2, l] * z2)
        _gtwg(Ga, Bw, Ga, ck * c2, B, qb, qb)
        if va:
            _gtwg(Ga, Bw, Gb, -ck * c2, B, qb, qa)
            for a in range(4):
                for b in range(4):
                    if M[a, b] != 0.0:
                        _add(B, qb + a, qa + b, ck * c2 * M[a, b])


@njit(cache=True, nogil=True, error_model="numpy")
def _pulse(t, p):
    if p[P_PAMP] != 0.0 and 0.0 < p[P_PDUR] and t < p[P_PDUR]:
        return p[P_PAMP] * math.sin(math.pi * t / p[P_PDUR])
    return 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _drag_force(vx, vy, vz, tx, ty, tz, cn, ct, law, F, Fv, Ft):
    """Drag per length with sign reversed (the residual's -f_D) of velocity v at unit tangent t,
    into F (3); Fv = dF/dv, Ft = dF/dt (3x3)."""
    ut = vx * tx + vy * ty + vz * tz
    t3 = (tx, ty, tz)
    v3 = (vx, vy, vz)
    vn = (vx - ut * tx, vy - ut * ty, vz - ut * tz)
    if law == DRAG_STOKES:
        for a in range(3):
            F[a] = cn * vn[a] + ct * ut * t3[a]
            for b in range(3):
                Fv[a, b] = (ct - cn) * t3[a] * t3[b]
                Ft[a, b] = (ct - cn) * t3[a] * v3[b]
            Fv[a, a] += cn
            Ft[a, a] += (ct - cn) * ut
    else:
        an = math.sqrt(vn[0] ** 2 + vn[1] ** 2 + vn[2] ** 2)
        aut = abs(ut)
        for a in range(3):
            F[a] = cn * an * vn[a] + ct * aut * ut * t3[a]
            for b in range(3):
                P = (1.0 if a == b else 0.0) - t3[a] * t3[b]
                Fv[a, b] = cn * an * P + 2.0 * ct * aut * t3[a] * t3[b]
                Ft[a, b] = -cn * an * t3[a] * v3[b] + 2.0 * ct * aut * t3[a] * v3[b]
                if an > 0.0:
                    Fv[a, b] += cn * vn[a] * vn[b] / an
                    Ft[a, b] -= cn * ut * vn[a] * vn[b] / an
            Ft[a, a] += -cn * an * ut + ct * aut * ut


@njit(cache=True, nogil=True, error_model="numpy")
def assemble(u, v, acc, t, p, c, ck, cv, ca, mode, R, B):
    """Residual ``R`` and Jacobian ``ck dR/du + cv dR/dv + ca dR/dacc`` into band ``B``.

    mode 0: the equations of motion (static solves: v = acc = 0, cv = ca = 0).
    mode 1: acceleration level (unknowns acc and multipliers; constraints differentiated twice
    in time); call with ck = cv = 0, ca = 1.
    """
    N = c[C_N]
    n = BLK * N + 7
    L, h, m = p[P_L], p[P_H], p[P_M]
    sF, cn, ct = p[P_FS], p[P_CN], p[P_CT]
    bc0, bcL, drag = c[C_BC0], c[C_BCL], c[C_DRAG]
    Bw = p[P_B:P_B + 3]
    Jw = p[P_J:P_J + 3]
    cl = ck if mode == 0 else 1.0
    g = 1.0 if mode == 1 else ck
    R[:] = 0.0
    B[:, :] = 0.0
    pulse = _pulse(t, p)
    h2 = 0.5 * h
    Dm = np.empty((N, 3, 4))
    d3 = np.empty((N, 3))
    for j in range(N):
        _dmat(u, quat(j), Dm[j])
        _d3(u, quat(j), d3[j])
    Gp = np.empty((3, 4))
    Gq = np.empty((3, 4))
    M4 = np.empty((4, 4))
    F = np.empty(3)
    Fv = np.empty((3, 3))
    Ft = np.empty((3, 3))
    Pt = np.empty((3, 3))
    tmp = np.empty((3, 4))
    # ---- node rows: translation
    for i in range(N + 1):
        ix = node(i)
        fixed = (i == 0 and bc0 != BC_FREE) or (i == N and bcL != BC_FREE)
        if fixed:
            o = P_R0 if i == 0 else P_RL
            for a in range(3):
                R[ix + a] = u[ix + a] - p[o + a] if mode == 0 else acc[ix + a]
                _add(B, ix + a, ix + a, g)
            continue
        w = h if (0 < i < N) else h2
        for a in range(3):
            R[ix + a] = m * w * acc[ix + a]
            _add(B, ix + a, ix + a, ca * m * w)
            if i < N:     # -n_i
                R[ix + a] -= u[ix + 7 + a]
                _add(B, ix + a, ix + 7 + a, -cl)
            if i > 0:     # +n_{i-1}
                R[ix + a] += u[ix - 4 + a]
                _add(B, ix + a, ix - 4 + a, cl)
        jlo = i - 1 if i > 0 else 0
        jhi = i if i < N else N - 1
        if sF != 0.0:     # residual carries +sigma F h/2 d3_j per adjacent segment
            for j in range(jlo, jhi + 1):
                qj = quat(j)
                for a in range(3):
                    R[ix + a] += sF * h2 * d3[j, a]
                    for b in range(4):
                        _add(B, ix + a, qj + b, ck * sF * h2 * Dm[j, a, b])
        if drag != DRAG_NONE:
            sx = sy = sz = 0.0
            for j in range(jlo, jhi + 1):
                sx += d3[j, 0]
                sy += d3[j, 1]
                sz += d3[j, 2]
            ns = math.sqrt(sx * sx + sy * sy + sz * sz)
            if not ns > 0.0:     # folded-back segments (or NaN): never divide by zero
                ns = 1e-300
            tx, ty, tz = sx / ns, sy / ns, sz / ns
            _drag_force(v[ix], v[ix + 1], v[ix + 2], tx, ty, tz, cn, ct, drag, F, Fv, Ft)
            tt = (tx, ty, tz)
            for a in range(3):
                R[ix + a] += w * F[a]
                for b in range(3):
                    _add(B, ix + a, ix + b, cv * w * Fv[a, b])
            if ck != 0.0:
                # dF/ds = Ft (I - t t^T) / |s|
                for a in range(3):
                    for b in range(3):
                        s = 0.0
                        for k in range(3):
                            s += Ft[a, k] * ((1.0 if k == b else 0.0) - tt[k] * tt[b])
                        Pt[a, b] = s / ns
                for j in range(jlo, jhi + 1):
                    qj = quat(j)
                    for a in range(3):
                        for b in range(4):
                            s = Pt[a, 0] * Dm[j, 0, b] + Pt[a, 1] * Dm[j, 1, b] + Pt[a, 2] * Dm[j, 2, b]
                            _add(B, ix + a, qj + b, ck * w * s)
        if pulse != 0.0:
            for a in range(3):
                R[ix + a] -= w * pulse * (i * h / L) * p[P_PDIR + a]
    # ---- quaternion rows: rotational inertia, internal force, norm multiplier
    c4 = 4.0 * h
    c8 = 8.0 * h
    z1 = np.empty(3)
    zv = np.empty(3)
    for j in range(N):
        q = quat(j)
        _gmat(u, q, Gp)
        # inertia T1 = 4h G^T J G a, T2 = 8h G(v)^T J G(p) v
        for k in range(3):
            s1 = 0.0
            sv = 0.0
            for l in range(4):
                s1 += Gp[k, l] * acc[q + l]
                sv += Gp[k, l] * v[q + l]
            z1[k] = Jw[k] * s1
            zv[k] = Jw[k] * sv
        _gmat(v, q, Gq)
        for l in range(4):
            R[q + l] += c4 * (Gp[0, l] * z1[0] + Gp[1, l] * z1[1] + Gp[2, l] * z1[2])
            R[q + l] += c8 * (Gq[0, l] * zv[0] + Gq[1, l] * zv[1] + Gq[2, l] * zv[2])
        if ca != 0.0:
            _gtwg(Gp, Jw, Gp, ca * c4, B, q, q)
        if cv != 0.0:
            _rm(zv[0], zv[1], zv[2], M4)
            for a in range(4):
                for b in range(4):
                    if M4[a, b] != 0.0:
                        _add(B, q + a, q + b, cv * c8 * M4[a, b])
            _gtwg(Gq, Jw, Gp, cv * c8, B, q, q)
        if ck != 0.0:
            _rm(z1[0], z1[1], z1[2], M4)
            for a in range(4):
                for b in range(4):
                    if M4[a, b] != 0.0:
                        _add(B, q + a, q + b, ck * c4 * M4[a, b])
            _gmat(acc, q, tmp)
            _gtwg(Gp, Jw, tmp, -ck * c4, B, q, q)
            _gtwg(Gq, Jw, Gq, -ck * c8, B, q, q)
        # -h D(p)^T n
        fo = q + 4
        nx, ny, nz = u[fo], u[fo + 1], u[fo + 2]
        for l in range(4):
            R[q + l] -= h * (Dm[j, 0, l] * nx + Dm[j, 1, l] * ny + Dm[j, 2, l] * nz)
            for k in range(3):
                _add(B, q + l, fo + k, -cl * h * Dm[j, k, l])
        if ck != 0.0:   # -h Hess(n . d3)
            e = -ck * h * 2.0
            _add(B, q, q, e * nx)
            _add(B, q + 1, q + 1, e * nx)
            _add(B, q + 2, q + 2, -e * nx)
            _add(B, q + 3, q + 3, -e * nx)
            _add(B, q + 1, q + 2, e * ny)
            _add(B, q + 2, q + 1, e * ny)
            _add(B, q, q + 3, e * ny)
            _add(B, q + 3, q, e * ny)
            _add(B, q + 1, q + 3, e * nz)
            _add(B, q + 3, q + 1, e * nz)
            _add(B, q, q + 2, -e * nz)
            _add(B, q + 2, q, -e * nz)
        # + lam p
        lm = q + 7
        for l in range(4):
            R[q + l] += u[lm] * u[q + l]
            _add(B, q + l, lm, cl * u[q + l])
            _add(B, q + l, q + l, ck * u[lm])
        # constraint rows: r_{j+1} - r_j - h d3 = 0 and (|p|^2 - 1)/2 = 0
        i0, i1 = node(j), node(j + 1)
        if mode == 1:
            _dmat(v, q, tmp)
        for a in range(3):
            if mode == 0:
                R[fo + a] = u[i1 + a] - u[i0 + a] - h * d3[j, a]
            else:
                s = acc[i1 + a] - acc[i0 + a]
                for b in range(4):
                    s -= h * Dm[j, a, b] * acc[q + b]
                for b in range(4):
                    s -= h * tmp[a, b] * v[q + b]
                R[fo + a] = s
            _add(B, fo + a, i1 + a, g)
            _add(B, fo + a, i0 + a, -g)
            for b in range(4):
                _add(B, fo + a, q + b, -g * h * Dm[j, a, b])
        if mode == 0:
            s = 0.0
            for l in range(4):
                s += u[q + l] * u[q + l]
            R[lm] = 0.5 * (s - 1.0)
        else:
            s = 0.0
            for l in range(4):
                s += u[q + l] * acc[q + l] + v[q + l] * v[q + l]
            R[lm] = s
        for l in range(4):
            _add(B, lm, q + l, g * u[q + l])
    # ---- bending and twist
    pa = np.empty(4)
    pb = np.empty(4)
    Ga = np.empty((3, 4))
    Gb = np.empty((3, 4))
    cb = 2.0 / h
    yes, no = np.bool_(True), np.bool_(False)   # (not literals: _joint compiled once)
    for j in range(N - 1):
        qa, qb = quat(j), quat(j + 1)
        for l in range(4):
            pa[l] = u[qa + l]
            pb[l] = u[qb + l]
        _joint(pa, pb, cb, Bw, qa, qb, yes, yes, ck, R, B, Ga, Gb, M4)
    if bc0 == BC_CLAMPED:
        for l in range(4):
            pa[l] = p[P_Q0 + l]
            pb[l] = u[quat(0) + l]
        _joint(pa, pb, 2.0 * cb, Bw, np.int64(0), quat(0), no, yes, ck, R, B, Ga, Gb, M4)
    if bcL == BC_CLAMPED:
        for l in range(4):
            pa[l] = u[quat(N - 1) + l]
            pb[l] = p[P_QL + l]
        _joint(pa, pb, 2.0 * cb, Bw, quat(N - 1), np.int64(0), yes, no, ck, R, B, Ga, Gb, M4)
    # ---- hinge multipliers: the end segment rotates about e_z only (p[1] = p[2] = 0)
    for e in range(2):
        kind = bc0 if e == 0 else bcL
        k0 = 0 if e == 0 else n - 2
        q = quat(0) if e == 0 else quat(N - 1)
        if kind == BC_HINGE:
            for a in range(2):
                R[q + 1 + a] += u[k0 + a]
                _add(B, q + 1 + a, k0 + a, cl)
                R[k0 + a] = u[q + 1 + a] if mode == 0 else acc[q + 1 + a]
                _add(B, k0 + a, q + 1 + a, g)
        else:
            for a in range(2):
                R[k0 + a] = u[k0 + a]
                _add(B, k0 + a, k0 + a, cl)


@njit(cache=True, nogil=True, error_model="numpy")
def band_solve(B, rhs, n):
    """Solve A x = rhs in place (x returned in ``rhs``) by banded Gaussian elimination with
    partial pivoting: :func:`band_factor` then :func:`band_lu_solve`. ``B`` is destroyed.
    Returns OK or SINGULAR."""
    piv = np.empty(n, dtype=np.int64)
    last = np.empty(n, dtype=np.int64)
    st = band_factor(B, piv, last, n)
    if st == OK:
        band_lu_solve(B, piv, last, rhs, n)
    return st


@njit(cache=True, nogil=True, error_model="numpy")
def band_factor(B, piv, last, n):
    """Banded LU with partial pivoting in place (LINPACK's dgbfa order, as rod2d), skipping the
    empty part of the band: ``last[r]`` (int64, (n,)) tracks row r's last nonzero column, from
    the assembled band and then through the row swaps and the fill, so that a swap and an update
    touch columns up to it only (the 11-unknown blocks leave most of the 2 KL + KU + 1 band
    empty). On return ``B`` holds U on and above the diagonal and the multipliers in the
    sub-diagonal slots, ``piv`` (int64, (n,)) the row swaps and ``last`` U's last column per
    row, for :func:`band_lu_solve`. Returns OK or SINGULAR."""
    for r in range(n):
        last[r] = r
        for idx in range(BW - 1, KL, -1):
            if B[r, idx] != 0.0:
                last[r] = min(r + idx - KL, n - 1)
                break
    for k in range(n):
        rmax = min(k + KL, n - 1)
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
            cmax = max(last[k], last[pk])
            for col in range(k, cmax + 1):
                tmp = B[k, col - k + KL]
                B[k, col - k + KL] = B[pk, col - pk + KL]
                B[pk, col - pk + KL] = tmp
            li = last[k]
            last[k] = last[pk]
            last[pk] = li
        d = B[k, KL]
        ck = last[k]
        for r in range(k + 1, rmax + 1):
            lf = B[r, k - r + KL] / d
            B[r, k - r + KL] = lf
            if lf != 0.0:
                for col in range(k + 1, ck + 1):
                    B[r, col - r + KL] -= lf * B[k, col - k + KL]
                if ck > last[r]:
                    last[r] = ck
    return OK


@njit(cache=True, nogil=True, error_model="numpy")
def band_lu_solve(B, piv, last, rhs, n):
    """Solve A x = rhs in place with the factors of :func:`band_factor` (``B``, ``piv``,
    ``last`` unchanged, so one factorization serves many right-hand sides). The back
    substitution runs over row k's columns up to ``last[k]`` only and adds the nearest unknown
    last (rod2d's order: the other products need not wait for it)."""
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
        for col in range(last[k], k, -1):
            s -= B[k, col - k + KL] * rhs[col]
        rhs[k] = s / B[k, KL]


@njit(cache=True, nogil=True, error_model="numpy")
def _omega(u, v, q, out):
    """Body angular velocity Omega = 2 G(p) p' (reference components)."""
    p0, p1, p2, p3 = u[q], u[q + 1], u[q + 2], u[q + 3]
    w0, w1, w2, w3 = v[q], v[q + 1], v[q + 2], v[q + 3]
    out[0] = 2.0 * (-p1 * w0 + p0 * w1 + p3 * w2 - p2 * w3)
    out[1] = 2.0 * (-p2 * w0 - p3 * w1 + p0 * w2 + p1 * w3)
    out[2] = 2.0 * (-p3 * w0 + p2 * w1 - p1 * w2 + p0 * w3)


@njit(cache=True, nogil=True, error_model="numpy")
def _wvec(x, a, y, b, out):
    """vec(conj(x[a:a+4]) y[b:b+4])."""
    p0, p1, p2, p3 = x[a], x[a + 1], x[a + 2], x[a + 3]
    q0, q1, q2, q3 = y[b], y[b + 1], y[b + 2], y[b + 3]
    out[0] = -p1 * q0 + p0 * q1 + p3 * q2 - p2 * q3
    out[1] = -p2 * q0 - p3 * q1 + p0 * q2 + p1 * q3
    out[2] = -p3 * q0 + p2 * q1 - p1 * q2 + p0 * q3


@njit(cache=True, nogil=True, error_model="numpy")
def energies(u, v, p, c, out):
    """out[0] = bending + twist energy E_B, out[1] = kinetic energy E_K (translation +
    rotation), J; E_B is the exact potential of :func:`assemble`'s moments."""
    N = c[C_N]
    h, m = p[P_H], p[P_M]
    w = np.empty(3)
    eb = 0.0
    for j in range(N - 1):
        _wvec(u, quat(j), u, quat(j + 1), w)
        for k in range(3):
            eb += (2.0 / h) * p[P_B + k] * w[k] * w[k]
    if c[C_BC0] == BC_CLAMPED:
        _wvec(p, np.int64(P_Q0), u, quat(0), w)
        for k in range(3):
            eb += (4.0 / h) * p[P_B + k] * w[k] * w[k]
    if c[C_BCL] == BC_CLAMPED:
        _wvec(u, quat(N - 1), p, np.int64(P_QL), w)
        for k in range(3):
            eb += (4.0 / h) * p[P_B + k] * w[k] * w[k]
    ek = 0.0
    for i in range(N + 1):
        wi = h if (0 < i < N) else 0.5 * h
        o = node(i)
        ek += 0.5 * m * wi * (v[o] ** 2 + v[o + 1] ** 2 + v[o + 2] ** 2)
    for j in range(N):
        _omega(u, v, quat(j), w)
        for k in range(3):
            ek += 0.5 * h * p[P_J + k] * w[k] * w[k]
    out[0] = eb
    out[1] = ek


@njit(cache=True, nogil=True, error_model="numpy")
def powers(u, v, t, p, c, out):
    """Power of the external loads, W: out[0] follower, out[1] drag (<= 0), out[2] perturbation."""
    N = c[C_N]
    L, h, sF, cn, ct = p[P_L], p[P_H], p[P_FS], p[P_CN], p[P_CT]
    drag = c[C_DRAG]
    pulse = _pulse(t, p)
    d3 = np.empty((N, 3))
    for j in range(N):
        _d3(u, quat(j), d3[j])
    F = np.empty(3)
    Fv = np.empty((3, 3))
    Ft = np.empty((3, 3))
    pf = 0.0
    pd = 0.0
    pp = 0.0
    for j in range(N):
        a, b = node(j), node(j + 1)
        for k in range(3):
            pf -= sF * h * d3[j, k] * 0.5 * (v[a + k] + v[b + k])
    for i in range(N + 1):
        wi = h if (0 < i < N) else 0.5 * h
        o = node(i)
        if drag != DRAG_NONE:
            jlo = i - 1 if i > 0 else 0
            jhi = i if i < N else N - 1
            sx = d3[jlo, 0] + (d3[jhi, 0] if jhi != jlo else 0.0)
            sy = d3[jlo, 1] + (d3[jhi, 1] if jhi != jlo else 0.0)
            sz = d3[jlo, 2] + (d3[jhi, 2] if jhi != jlo else 0.0)
            ns = math.sqrt(sx * sx + sy * sy + sz * sz)
            if not ns > 0.0:
                ns = 1e-300
            _drag_force(v[o], v[o + 1], v[o + 2], sx / ns, sy / ns, sz / ns, cn, ct, drag,
                        F, Fv, Ft)
            pd -= wi * (F[0] * v[o] + F[1] * v[o + 1] + F[2] * v[o + 2])
        for k in range(3):
            pp += wi * pulse * (i * h / L) * p[P_PDIR + k] * v[o + k]
    out[0] = pf
    out[1] = pd
    out[2] = pp


@njit(cache=True, nogil=True, error_model="numpy")
def initial_acceleration(u, v, t, p, c, R, B, acc):
    """Consistent acc(0) and multipliers for a state (u, v) on the constraints: one solve of the
    acceleration-level system. Returns status."""
    n = u.shape[0]
    acc[:] = 0.0
    assemble(u, v, acc, t, p, c, 0.0, 0.0, 1.0, np.int64(1), R, B)
    for k in range(n):
        R[k] = -R[k]
    st = band_solve(B, R, n)
    if st != OK:
        return st
    for k in range(n):
        if is_q(k, n):
            acc[k] = R[k]
        else:
            u[k] += R[k]
    return OK


@njit(cache=True, nogil=True, error_model="numpy")
def _wquat(u, q, Jw, jbar, c4, W, G):
    """Inverse mass of a unit quaternion's velocity, regularized along p:
    W = (p p^T / jbar + G^T diag(1/J) G) / (4h) (the 4x4 map [p^T; G] is orthogonal);
    G (3x4) is scratch."""
    _gmat(u, q, G)
    for a in range(4):
        for b in range(4):
            s = u[q + a] * u[q + b] / jbar
            for k in range(3):
                s += G[k, a] * G[k, b] / Jw[k]
            W[a, b] = s / c4


@njit(cache=True, nogil=True, error_model="numpy")
def project_velocity(u, v, p, c, B, rhs):
    """Post-stabilization of the velocities (Ascher, Chin, Petzold & Reich 1995): v <- v - W C^T
    (C W C^T)^{-1} C v, the W-orthogonal projection (W the inverse mass, regularized along p) onto
    the tangent space of the constraints C v = 0: v_{j+1} - v_j - h D(p_j) p_j' = 0,
    p_j . p_j' = 0, the hinge rows p'[1] = p'[2] = 0, fixed nodes v = 0. Banded system of size
    4N + 4. Zero rotary inertias get the weight m h^2 / 12. Returns status."""
    N = c[C_N]
    h, m = p[P_H], p[P_M]
    bc0, bcL = c[C_BC0], c[C_BCL]
    Jw = np.empty(3)
    for k in range(3):
        Jw[k] = p[P_J + k] if p[P_J + k] > 0.0 else m * h * h / 12.0
    jbar = (Jw[0] + Jw[1] + Jw[2]) / 3.0
    c4 = 4.0 * h
    if bc0 != BC_FREE:
        for a in range(3):
            v[node(0) + a] = 0.0
    if bcL != BC_FREE:
        for a in range(3):
            v[node(N) + a] = 0.0
    ns = 4 * N + 4
    B[:ns, :] = 0.0
    W = np.empty((4, 4))
    Cq = np.empty((6, 4))
    rows = np.empty(6, dtype=np.int64)
    D = np.empty((3, 4))
    Gs = np.empty((3, 4))
    g = np.empty(4)
    for j in range(N):
        q = quat(j)
        i0, i1 = node(j), node(j + 1)
        w0 = 0.0 if (j == 0 and bc0 != BC_FREE) else 1.0 / (m * (h if j > 0 else 0.5 * h))
        w1 = 0.0 if (j == N - 1 and bcL != BC_FREE) else 1.0 / (m * (h if j + 1 < N else 0.5 * h))
        r0 = 2 + 4 * j
        _dmat(u, q, D)
        for a in range(3):
            s = v[i1 + a] - v[i0 + a]
            for b in range(4):
                s -= h * D[a, b] * v[q + b]
            rhs[r0 + a] = s
            _add(B, r0 + a, r0 + a, w0 + w1)
            if j + 1 < N:
                _add(B, r0 + a, r0 + 4 + a, -w1)
                _add(B, r0 + 4 + a, r0 + a, -w1)
        s = 0.0
        for b in range(4):
            s += u[q + b] * v[q + b]
        rhs[r0 + 3] = s
        nr = 4
        for a in range(3):
            rows[a] = r0 + a
            for b in range(4):
                Cq[a, b] = -h * D[a, b]
        rows[3] = r0 + 3
        for b in range(4):
            Cq[3, b] = u[q + b]
        for e in range(2):
            kind = bc0 if e == 0 else bcL
            if kind == BC_HINGE and j == (0 if e == 0 else N - 1):
                k0 = 0 if e == 0 else ns - 2
                for a in range(2):
                    rows[nr] = k0 + a
                    for b in range(4):
                        Cq[nr, b] = 1.0 if b == a + 1 else 0.0
                    rhs[k0 + a] = v[q + a + 1]
                    nr += 1
        _wquat(u, q, Jw, jbar, c4, W, Gs)
        for a in range(nr):
            for b in range(nr):
                s = 0.0
                for k in range(4):
                    for l in range(4):
                        s += Cq[a, k] * W[k, l] * Cq[b, l]
                _add(B, rows[a], rows[b], s)
    for e in range(2):
        kind = bc0 if e == 0 else bcL
        if kind != BC_HINGE:
            k0 = 0 if e == 0 else ns - 2
            for a in range(2):
                rhs[k0 + a] = 0.0
                _add(B, k0 + a, k0 + a, 1.0)
    st = band_solve(B, rhs, ns)
    if st != OK:
        return st
    for j in range(N):
        q = quat(j)
        i0, i1 = node(j), node(j + 1)
        w0 = 0.0 if (j == 0 and bc0 != BC_FREE) else 1.0 / (m * (h if j > 0 else 0.5 * h))
        w1 = 0.0 if (j == N - 1 and bcL != BC_FREE) else 1.0 / (m * (h if j + 1 < N else 0.5 * h))
        r0 = 2 + 4 * j
        for a in range(3):
            v[i0 + a] += w0 * rhs[r0 + a]
            v[i1 + a] -= w1 * rhs[r0 + a]
        # p' -= W Cq^T y
        _dmat(u, q, D)
        for b in range(4):
            s = u[q + b] * rhs[r0 + 3]
            for a in range(3):
                s -= h * D[a, b] * rhs[r0 + a]
            g[b] = s
        for e in range(2):
            kind = bc0 if e == 0 else bcL
            if kind == BC_HINGE and j == (0 if e == 0 else N - 1):
                k0 = 0 if e == 0 else ns - 2
                g[1] += rhs[k0]
                g[2] += rhs[k0 + 1]
        _wquat(u, q, Jw, jbar, c4, W, Gs)
        for a in range(4):
            s = 0.0
            for b in range(4):
                s += W[a, b] * g[b]
            v[q + a] -= s
    return OK


@njit(cache=True, nogil=True, error_model="numpy")
def galpha_coefficients(rho_inf):
    """(alpha_m, alpha_f, gamma, beta) of Chung & Hulbert (1993), alpha weighting the old step."""
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - am + af
    beta = 0.25 * (1.0 - am + af) ** 2
    return am, af, gamma, beta


@njit(cache=True, nogil=True, error_model="numpy")
def step(u, v, a, acc, t, dt, p, c, rho_inf, tol, max_it, R, B, chord, B2, piv, last, lu):
    """One generalized-alpha step from t to t + dt in place, from the constant-acceleration
    predictor, by rod2d.step's two iterations. Returns (status, iterations); on failure the
    state is garbage and the caller restores it. Convergence is measured by the increment,
    max |du| over positions / L and quaternion components (multipliers not counted).

    ``chord`` False: Newton's method, a new Jacobian assembled into ``B`` and factored by
    :func:`band_solve` every iteration, stopped when the increment is <= tol. ``B2``, ``piv``,
    ``last`` and ``lu`` unused.

    ``chord`` True (:func:`run`): the chord method (simplified Newton; Hairer & Wanner, Solving
    ODEs II, section IV.8) with rod2d's rules and constants: the Jacobian of the first iterate
    is factored once into ``B`` (:func:`band_factor`; ``piv`` and ``last`` hold its pivots and
    row ends) and the later iterations assemble the residual into the scratch band ``B2`` and
    do two triangular solves (:func:`band_lu_solve`). It stops when the increment is <= tol or
    when the estimated error theta / (1 - theta) |d_k| (theta = |d_k| / |d_(k-1)|) is <=
    CHORD_KAPPA tol; theta >= CHORD_THETA re-factors at the current iterate. A step whose
    predecessor of the same size took at most REUSE_ITS iterations starts from that step's
    factors (``lu`` = [step size of the factors in ``B`` (0: none), iterations of the last
    step], updated here); a non-finite increment from those old factors re-factors at once.
    With reused factors a step depends on the steps before it (a run cut into chunks can differ
    from one run by O(tol)). REUSE_ITS and CHORD_KAPPA are rod2d's; CHORD_THETA is 1/8, not
    rod2d's 1/32 (a 3D factorization costs more iterations; measured, see its comment).
    Measured on 40 s runs at N = 20 (docs/performance.md section 6.8): 1.3-1.7x faster than
    Newton, 3.2-5.7 iterations per step against Newton's 3.0-4.8."""
    n = u.shape[0]
    L = p[P_L]
    am, af, gamma, beta = galpha_coefficients(rho_inf)
    for k in range(n):
        if is_q(k, n):
            an = a[k]
            a_new = (acc[k] - am * an) / (1.0 - am)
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
            st = band_factor(B, piv, last, n)
            lu[0] = dt if st == OK else 0.0
            if st == OK:
                band_lu_solve(B, piv, last, R, n)
            fresh = False
            stale = False
        else:
            st = OK
            band_lu_solve(B, piv, last, R, n)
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
            if is_q(k, n):
                v[k] += cvv * d
                acc[k] += caa * d
                a[k] += cu * d
                e = abs(d) / L if (k - 2) % BLK < 3 else abs(d)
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
    """What a run needs besides the state: float parameters ``p`` (P_SIZE,), integer codes ``c``
    (C_SIZE,) and controls ``ctrl`` = [rho_inf, newton_tol, max_newton, max_halvings, project]
    (float64; project = 1 applies :func:`project_velocity` after every step)."""

    p: np.ndarray
    c: np.ndarray
    ctrl: np.ndarray


class Dynamic(NamedTuple):
    """The integrator state, updated in place: ``u``, ``v``, pseudo-acceleration ``a``,
    acceleration ``acc`` (all (11N+7,)) and ``work`` = [W_F, D, W_pert] (J; D >= 0)."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    acc: np.ndarray
    work: np.ndarray


class Record(NamedTuple):
    """Output buffers of :func:`run`: ``t`` (n_save,), ``u`` and ``v`` (n_save, 11N+7), ``e``
    (n_save, 5) = E_B, E_K, W_F, D, W_pert, and ``stats`` (int64, 6) = [status, steps done,
    Newton iterations, retried steps, most iterations of a step, samples written]."""

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    e: np.ndarray
    stats: np.ndarray


@njit(cache=True, nogil=True, error_model="numpy")
def _save(k, t, dyn, p, c, rec, e2):
    energies(dyn.u, dyn.v, p, c, e2)
    rec.t[k] = t
    rec.u[k, :] = dyn.u
    rec.v[k, :] = dyn.v
    rec.e[k, 0], rec.e[k, 1] = e2[0], e2[1]
    rec.e[k, 2], rec.e[k, 3], rec.e[k, 4] = dyn.work[0], dyn.work[1], dyn.work[2]


@njit(cache=True, nogil=True, error_model="numpy")
def run(dyn, model, t0, dt, n_steps, save_every, rec):
    """Integrate ``n_steps`` steps of size ``dt`` from ``t0`` in place on ``dyn`` with the
    parameters and controls of ``model``, saving every ``save_every`` steps into ``rec`` (sample
    0 = the initial state; 0 saves nothing); the contract of rod2d.run. Each step is solved by
    the chord iteration of :func:`step`, whose factors (band ``LU``) are kept from step to step
    apart from ``B``, the scratch of the chord's assemblies and of the velocity projection.

    A failing step (Newton not converged, singular matrix, non-finite increment) is retried as
    2, 4, ... 2**max_halvings sub-steps; if every level fails the run stops at the last good
    state and ``rec.stats[0]`` holds the status of the last failed attempt (NEWTON_FAILED,
    SINGULAR or NOT_FINITE). Work and dissipation: trapezoid rule on the step's end points.
    Never raises.
    """
    u, v, a, acc, work = dyn.u, dyn.v, dyn.a, dyn.acc, dyn.work
    p, c, ctrl = model.p, model.c, model.ctrl
    stats = rec.stats
    n = u.shape[0]
    rho_inf, tol = ctrl[0], ctrl[1]
    max_it, max_halv = int(ctrl[2]), int(ctrl[3])
    project = ctrl[4] != 0.0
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
    last = np.empty(n, dtype=np.int64)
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
                               True, B, piv, last, lu)
                stats[2] += its
                if its > stats[4]:
                    stats[4] = its
                if st == OK and project:
                    st = project_velocity(u, v, p, c, B, R)
                if st != OK:
                    good = False
                    failure = st
                    break
                tt += h_sub
                powers(u, v, tt, p, c, pw1)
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

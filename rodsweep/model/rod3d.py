"""Python side of the 3D rod model (:mod:`rodsweep.model.kernels.rod3d`): kernel arrays from a
planar :class:`~rodsweep.model.scene.Scene`, the state layout, the embedding of planar states,
time integration, static Newton and the linear spectrum (whole, or split into in-plane and
out-of-plane blocks by the reflection z -> -z). Formulation and measured numbers: docs/rod3d.md.

Quantities the planar scene lacks are keyword arguments: ``I1``, ``I2`` (second moments about
d1 and d2, m^4; default ``rod.I``; about a planar state d2 = e_z, so EI2 is the in-plane and EI1
the out-of-plane bending stiffness), ``J`` (polar moment, default ``rod.I3``), ``pin``
("spherical": position fixed, moment free; "hinge": rotation about e_z only), ``pert_direction``
(unit vector of the perturbation load, default +y) and ``ends`` (override the two end kinds, e.g.
("free", "free") for invariance tests, which a Scene does not allow) and ``end_quats`` (clamp
frames as quaternions, e.g. a twisted clamp).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from rodsweep.model.kernels import rod3d as K
from rodsweep.model.linalg import csr_from_band, dense_from_band, null_space, pin_band
from rodsweep.model.scene import Scene

PINS = {"spherical": K.BC_PINNED, "hinge": K.BC_HINGE}
DRAG_CODES = {"none": K.DRAG_NONE, "stokes": K.DRAG_STOKES, "morrison": K.DRAG_MORRISON}
STATUS_TEXT = {K.OK: "ok", K.NEWTON_FAILED: "newton-failed", K.NOT_FINITE: "not-finite",
               K.SINGULAR: "singular"}
_NO_PULSE = 1e300


def _zquat(angle: float) -> np.ndarray:
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def kernel_arrays3d(scene: Scene, n_elements: int, *, I1=None, I2=None, J=None, pin="spherical",
                    pert_direction=(0.0, 1.0, 0.0), ends=None,
                    end_quats=None) -> tuple[np.ndarray, np.ndarray]:
    """Float parameters ``p`` (P_SIZE,) and integer codes ``c`` (C_SIZE,) for the 3D kernel.
    Rotary inertias are (m/A) I1, (m/A) I2, (m/A) J (zero when ``rod.rotary_inertia`` is off).
    ``end_quats`` = (q0, qL) unit quaternions of the two clamps, overriding the scene's planar
    clamp angles (e.g. a clamp turned about its tangent to impose a twist)."""
    N = int(n_elements)
    if N < 2:
        raise ValueError(f"n_elements must be an integer >= 2 (got {n_elements!r})")
    if pin not in PINS:
        raise ValueError(f"pin must be one of {sorted(PINS)} (got {pin!r})")
    e = np.asarray(pert_direction, dtype=np.float64)
    if e.shape != (3,) or not np.isclose(np.linalg.norm(e), 1.0, rtol=1e-9):
        raise ValueError(f"pert_direction must be a unit 3-vector (got {pert_direction!r})")
    r = scene.rod
    I1 = r.I if I1 is None else float(I1)
    I2 = r.I if I2 is None else float(I2)
    J = r.I3 if J is None else float(J)
    for name, val in (("I1", I1), ("I2", I2), ("J", J)):
        if not (val > 0 and math.isfinite(val)):
            raise ValueError(f"{name} must be a finite number > 0 (got {val!r})")
    rho = r.m / (math.pi * r.d**2 / 4.0) if r.rotary_inertia else 0.0
    kinds = (scene.end0.kind, scene.endL.kind) if ends is None else tuple(ends)
    codes = []
    for kind in kinds:
        if kind == "pinned":
            codes.append(PINS[pin])
        elif kind in ("free", "clamped"):
            codes.append(K.BC_FREE if kind == "free" else K.BC_CLAMPED)
        else:
            raise ValueError(f"end kind must be free, pinned or clamped (got {kind!r})")
    p = np.zeros(K.P_SIZE)
    p[K.P_L], p[K.P_H], p[K.P_M] = r.L, r.L / N, r.m
    p[K.P_FS] = scene.sigma * scene.F
    p[K.P_CN], p[K.P_CT] = r.c_n, r.c_t
    p[K.P_B:K.P_B + 3] = r.G * J, r.E * I1, r.E * I2
    p[K.P_J:K.P_J + 3] = rho * J, rho * I1, rho * I2
    p[K.P_R0:K.P_R0 + 3] = scene.end0.x, scene.end0.y, 0.0
    p[K.P_RL:K.P_RL + 3] = scene.endL.x, scene.endL.y, 0.0
    p[K.P_Q0:K.P_Q0 + 4] = _zquat(scene.end0.angle)
    p[K.P_QL:K.P_QL + 4] = _zquat(scene.endL.angle)
    if end_quats is not None:
        for o, q in zip((K.P_Q0, K.P_QL), end_quats):
            q = np.asarray(q, dtype=np.float64)
            if q.shape != (4,) or not np.isclose(np.linalg.norm(q), 1.0, rtol=1e-12):
                raise ValueError(f"end_quats must be two unit quaternions (got {end_quats!r})")
            p[o:o + 4] = q
    p[K.P_PAMP] = scene.perturbation.amplitude * r.force_scale
    p[K.P_PDUR] = scene.perturbation.duration
    p[K.P_PDIR:K.P_PDIR + 3] = e
    c = np.zeros(K.C_SIZE, dtype=np.int64)
    c[K.C_N], c[K.C_BC0], c[K.C_BCL] = N, codes[0], codes[1]
    c[K.C_DRAG] = DRAG_CODES[scene.drag]
    return p, c


# ------------------------------------------------------------------------------ layout
def n_elements_of(u: np.ndarray) -> int:
    return (u.shape[-1] - 7) // K.BLK


def _idx(N: int):
    nodes = 2 + K.BLK * np.arange(N + 1)
    seg = 2 + K.BLK * np.arange(N)
    return nodes, seg


def _view(u, start, count, width):
    """(count, width) rows at start + 11 k of a 1-D kernel vector: a writable view (strided);
    for stacked vectors (..., n) a copy by fancy indexing."""
    if u.ndim == 1 and u.flags.c_contiguous:
        return np.lib.stride_tricks.as_strided(u[start:], shape=(count, width),
                                               strides=(K.BLK * u.itemsize, u.itemsize))
    return u[..., (start + K.BLK * np.arange(count))[:, None] + np.arange(width)]


def positions(u: np.ndarray) -> np.ndarray:
    """Node positions r (N+1, 3), m: a view of a 1-D kernel vector ((..., N+1, 3) copy for
    stacked vectors)."""
    return _view(u, 2, n_elements_of(u) + 1, 3)


def quaternions(u: np.ndarray) -> np.ndarray:
    """Segment quaternions p (N, 4), scalar first (view / copy as :func:`positions`)."""
    return _view(u, 5, n_elements_of(u), 4)


def forces(u: np.ndarray) -> np.ndarray:
    """Internal forces n (N, 3), N: force of the part beyond s_j on the part before (view /
    copy as :func:`positions`)."""
    return _view(u, 9, n_elements_of(u), 3)


def q_mask(n_elements: int) -> np.ndarray:
    """Boolean mask of position/quaternion slots (the rest are multipliers)."""
    n = K.BLK * n_elements + 7
    k = np.arange(n)
    return (k >= 2) & (k < n - 2) & ((k - 2) % K.BLK < 7)


def rotation_matrices(q: np.ndarray) -> np.ndarray:
    """R(p) (..., 3, 3) of unit quaternions (..., 4)."""
    p0, p1, p2, p3 = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (p2**2 + p3**2), 2 * (p1 * p2 - p0 * p3), 2 * (p1 * p3 + p0 * p2)], -1),
        np.stack([2 * (p1 * p2 + p0 * p3), 1 - 2 * (p1**2 + p3**2), 2 * (p2 * p3 - p0 * p1)], -1),
        np.stack([2 * (p1 * p3 - p0 * p2), 2 * (p2 * p3 + p0 * p1), 1 - 2 * (p1**2 + p2**2)], -1),
    ], -2)


def directors(u: np.ndarray):
    """(d1, d2, d3) per segment, each (..., N, 3): d1 = R e_y, d2 = R e_z, d3 = R e_x = r_s."""
    Rm = rotation_matrices(quaternions(u))
    return Rm[..., :, 1], Rm[..., :, 2], Rm[..., :, 0]


def darboux(u: np.ndarray, h: float) -> np.ndarray:
    """Discrete Darboux vector (2/h) vec(conj(p_j) p_{j+1}) at interior nodes, (..., N-1, 3) in
    components (twist, about d1, about d2), 1/m."""
    q = quaternions(u)
    a, b = q[..., :-1, :], q[..., 1:, :]
    a0, av = a[..., :1], a[..., 1:]
    b0, bv = b[..., :1], b[..., 1:]
    return (2.0 / h) * (a0 * bv - b0 * av - np.cross(av, bv))


def twist(u: np.ndarray, h: float) -> np.ndarray:
    """Twist angle along s at the nodes (..., N+1), rad: the frame of segment j is turned about
    the tangent by tw_j = sum_{k<j} h kappa_3(k+1/2) relative to segment 0 (the discrete
    integral of the twist density); node values are the means of the adjacent segments' (the
    end nodes take their segment's)."""
    k3 = darboux(u, h)[..., 0]
    z = np.zeros(k3.shape[:-1] + (1,))
    seg = np.concatenate([z, np.cumsum(h * k3, axis=-1)], axis=-1)
    return np.concatenate([seg[..., :1], 0.5 * (seg[..., :-1] + seg[..., 1:]), seg[..., -1:]],
                          axis=-1)


def pack3d(r: np.ndarray, q: np.ndarray, n=None) -> np.ndarray:
    """Kernel vector from positions (N+1, 3), quaternions (N, 4) and forces (N, 3)."""
    N = q.shape[0]
    u = np.zeros(K.BLK * N + 7)
    nodes, seg = _idx(N)
    u[nodes[:, None] + np.arange(3)] = r
    u[seg[:, None] + 3 + np.arange(4)] = q
    if n is not None:
        u[seg[:, None] + 7 + np.arange(3)] = n
    return u


def embed_planar(u2d: np.ndarray, N: int) -> np.ndarray:
    """The 3D kernel vector of a planar rod2d vector (x, y, theta, nx, ny interleaved, 5N+2):
    z = 0, p_j = rotation by theta_j about e_z, n_j = (nx, ny, 0); norm and hinge multipliers 0
    (:func:`consistent3d` or a static solve sets them)."""
    u2d = np.asarray(u2d, dtype=np.float64)
    if u2d.shape != (5 * N + 2,):
        raise ValueError(f"a planar state of N = {N} segments has length {5 * N + 2}")
    nodes = np.concatenate([np.arange(N) * 5, [5 * N]])
    seg = np.arange(N) * 5
    r = np.stack([u2d[nodes], u2d[nodes + 1], np.zeros(N + 1)], -1)
    th = u2d[seg + 2]
    q = np.stack([np.cos(th / 2), 0 * th, 0 * th, np.sin(th / 2)], -1)
    n = np.stack([u2d[seg + 3], u2d[seg + 4], np.zeros(N)], -1)
    return pack3d(r, q, n)


def planar_angles(u: np.ndarray) -> np.ndarray:
    """Tangent angles atan2(d3_y, d3_x) per segment (..., N) (for comparison with rod2d)."""
    d3 = directors(u)[2]
    return np.arctan2(d3[..., 1], d3[..., 0])


# ------------------------------------------------------------------------------ states
@dataclass
class State3D:
    """Integrator state at time t: u, v, a (pseudo-acceleration), acc (kernel layout, 11N+7)
    and work = [W_F, D, W_pert] (J) since the run began."""

    t: float
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    acc: np.ndarray
    work: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def n_elements(self) -> int:
        return n_elements_of(self.u)

    def copy(self) -> "State3D":
        return State3D(self.t, self.u.copy(), self.v.copy(), self.a.copy(), self.acc.copy(),
                       self.work.copy())


def rest_state3d(u: np.ndarray, t: float = 0.0, v: np.ndarray | None = None) -> State3D:
    """A state with configuration u (and velocity v, default rest)."""
    z = np.zeros_like(u)
    return State3D(float(t), np.array(u, dtype=np.float64),
                   z.copy() if v is None else np.array(v, dtype=np.float64), z.copy(), z.copy())


def straight_state3d(scene: Scene, n_elements: int) -> State3D:
    """The straight rod from end 0 along its clamp angle in the x-y plane, at rest."""
    N = int(n_elements)
    h = scene.rod.L / N
    a = scene.end0.angle
    s = np.arange(N + 1) * h
    r = np.stack([scene.end0.x + s * math.cos(a), scene.end0.y + s * math.sin(a),
                  np.zeros(N + 1)], -1)
    q = np.tile(_zquat(a), (N, 1))
    return rest_state3d(pack3d(r, q))


def consistent3d(scene: Scene, state: State3D, **kw) -> State3D:
    """Copy of ``state`` with accelerations and multipliers consistent with (u, v)."""
    st = state.copy()
    p, c = kernel_arrays3d(scene, st.n_elements, **kw)
    n = st.u.shape[0]
    status = K.initial_acceleration(st.u, st.v, st.t, p, c, np.empty(n), np.empty((n, K.BW)),
                                    st.acc)
    if status != K.OK:
        raise ValueError("inconsistent initial state: the acceleration system is singular")
    st.a[:] = st.acc
    return st


@dataclass
class Trajectory3D:
    """Saved channels (n_save, ...): t (s), r (N+1, 3) node positions (m), twist (N+1) rad,
    u, v (kernel vectors), energies E_B (bending + twist), E_K (translation + rotation), W_F, D,
    W_pert (J); final state; status ok | newton-failed | not-finite | singular with a message."""

    t: np.ndarray
    r: np.ndarray
    twist: np.ndarray
    u: np.ndarray
    v: np.ndarray
    E_B: np.ndarray
    E_K: np.ndarray
    W_F: np.ndarray
    D: np.ndarray
    W_pert: np.ndarray
    final: State3D
    status: str
    message: str
    steps: int
    newton_iterations: int
    retried_steps: int
    wall_s: float

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def energy_residual(self) -> np.ndarray:
        """E_B + E_K - E(0) - (W_F - D + W_pert), J."""
        e = self.E_B + self.E_K
        return e - e[0] - (self.W_F - self.D + self.W_pert)


def integrate3d(scene: Scene, state: State3D, *, n_elements: int, dt: float = 0.01,
                rho_inf: float = 0.8, t_end: float, save_dt: float = 0.05,
                newton_tol: float = 1e-9, max_newton: int = 12, max_halvings: int = 4,
                project: bool = True, init: bool = True, **kw) -> Trajectory3D:
    """Integrate ``scene`` in 3D from ``state`` to ``t_end`` (s) with generalized-alpha.
    ``kw``: I1, I2, J, pin, pert_direction, ends (see :func:`kernel_arrays3d`). With ``init``
    the accelerations and multipliers are made consistent first; ``project`` applies the
    velocity post-stabilization after each step."""
    if state.n_elements != n_elements:
        raise ValueError(f"state has {state.n_elements} elements, n_elements is {n_elements}")
    if not (t_end > state.t):
        raise ValueError(f"t_end must be later than the state's time {state.t} (got {t_end!r})")
    if not (dt > 0 and save_dt > 0):
        raise ValueError("dt and save_dt must be > 0")
    if not (0.0 <= rho_inf <= 1.0):
        raise ValueError(f"rho_inf must lie in [0, 1] (got {rho_inf!r})")
    t0 = time.perf_counter()
    st = consistent3d(scene, state, **kw) if init else state.copy()
    p, c = kernel_arrays3d(scene, n_elements, **kw)
    n_steps = int(math.ceil((t_end - st.t) / dt - 1e-9))
    dt = (t_end - st.t) / n_steps
    save_every = max(1, int(round(save_dt / dt)))
    n_save = n_steps // save_every + 1
    n = st.u.shape[0]
    out_t = np.full(n_save, np.nan)
    out_u = np.full((n_save, n), np.nan)
    out_v = np.full((n_save, n), np.nan)
    out_e = np.full((n_save, 5), np.nan)
    stats = np.zeros(6, dtype=np.int64)
    ctrl = np.array([rho_inf, newton_tol, max_newton, max_halvings, 1.0 if project else 0.0])
    t_start = st.t
    K.run(K.Dynamic(st.u, st.v, st.a, st.acc, st.work), K.Model(p, c, ctrl), st.t, dt, n_steps,
          save_every, K.Record(out_t, out_u, out_v, out_e, stats))
    status, steps, its, retried, _, k = (int(x) for x in stats)
    st.t = t_start + steps * dt
    out_t, out_u, out_v, out_e = out_t[:k], out_u[:k], out_v[:k], out_e[:k]
    text = STATUS_TEXT.get(status, "failed")
    message = "" if status == K.OK else (
        f"step at t = {st.t:.6g} s failed ({text}) even with {2 ** max_halvings} sub-steps "
        f"(dt = {dt:.3g} s)")
    h = scene.rod.L / n_elements
    return Trajectory3D(
        t=out_t, r=positions(out_u), twist=twist(out_u, h), u=out_u, v=out_v,
        E_B=out_e[:, 0], E_K=out_e[:, 1], W_F=out_e[:, 2], D=out_e[:, 3], W_pert=out_e[:, 4],
        final=st, status=text, message=message, steps=steps, newton_iterations=its,
        retried_steps=retried, wall_s=time.perf_counter() - t0)


# ------------------------------------------------------------------------------ statics
def _band3d(u, v, acc, t, p, c, ck, cv, ca):
    """Residual R (n,) and banded Jacobian B (n, rod3d.BW) from the kernel arrays ``p``, ``c``."""
    n = u.shape[0]
    z = np.zeros(n)
    R = np.empty(n)
    B = np.empty((n, K.BW))
    K.assemble(np.asarray(u, float), z if v is None else v, z if acc is None else acc, t, p, c,
               ck, cv, ca, 0, R, B)
    return R, B


def jacobian3d(scene: Scene, u: np.ndarray, v=None, acc=None, *, ck=1.0, cv=0.0, ca=0.0,
               F=None, t=_NO_PULSE, **kw):
    """Residual R (n,) and sparse Jacobian ck dR/du + cv dR/dv + ca dR/dacc (CSR). ``F``
    overrides the force density."""
    N = n_elements_of(u)
    p, c = kernel_arrays3d(scene, N, **kw)
    if F is not None:
        p[K.P_FS] = scene.sigma * F
    R, B = _band3d(u, v, acc, t, p, c, ck, cv, ca)
    return R, csr_from_band(B, K.KL)


def newton_static3d(scene: Scene, u0: np.ndarray, *, tol: float = 1e-11, max_it: int = 30,
                    F: float | None = None, planar: bool | None = None, **kw):
    """Static equilibrium near ``u0`` (v = acc = 0). Returns (u, converged, iterations).

    ``planar`` (default: whether ``u0`` is planar, z = p1 = p2 = 0): solve only the in-plane
    block and keep the out-of-plane unknowns at 0. By the reflection z -> -z the out-of-plane
    residual vanishes identically at planar states, and the full static Jacobian of a round FF
    or PF rod is singular there (the state can turn about the chord).

    Each step solves on the band (``rod3d.band_solve``, the integrator's banded LU), the
    out-of-plane unknowns of a planar solve held by :func:`rodsweep.model.linalg.pin_band`; a
    singular or non-finite band step is redone by scipy's sparse LU of the same block."""
    u = np.array(u0, dtype=np.float64)
    n = u.shape[0]
    N = n_elements_of(u)
    qm = q_mask(N)
    pos = qm & ((np.arange(n) - 2) % K.BLK < 3)
    if planar is None:
        planar = (np.abs(positions(u)[:, 2]).max() == 0.0
                  and np.abs(quaternions(u)[:, 1:3]).max() == 0.0)
    free = _blocks(scene, u)[0] if planar else np.ones(n, dtype=bool)
    p, c = kernel_arrays3d(scene, N, **kw)
    if F is not None:
        p[K.P_FS] = scene.sigma * F
    L = scene.rod.L
    for it in range(1, max_it + 1):
        R, B = _band3d(u, None, None, _NO_PULSE, p, c, 1.0, 0.0, 0.0)
        du = np.where(free, -R, 0.0)
        if planar:
            pin_band(B, K.KL, ~free)
        if K.band_solve(B, du, n) != K.OK or not np.all(np.isfinite(du)):
            du = _sparse_step(scene, u, F, free, kw)
            if du is None:
                return u, False, it
        if not np.all(np.isfinite(du)):
            return u, False, it
        u += du
        err = max(np.abs(du[pos]).max() / L, np.abs(du[qm & ~pos]).max())
        if err < tol:
            return u, True, it
    return u, False, max_it


def _sparse_step(scene, u, F, free, kw):
    """The Newton step of :func:`newton_static3d` by scipy's sparse LU of the free block (None
    when it is singular)."""
    import scipy.sparse.linalg as spla  # noqa: PLC0415 - lazy scipy, see rodsweep.model.linalg
    idx = np.flatnonzero(free)
    R, Jm = jacobian3d(scene, u, F=F, **kw)
    du = np.zeros(u.shape[0])
    try:
        du[idx] = spla.spsolve(Jm.tocsc()[idx][:, idx].tocsc(), -R[idx])
    except RuntimeError:
        return None
    return du


# ------------------------------------------------------------------------------ spectrum
@dataclass(frozen=True)
class Spectrum3D:
    """Eigenvalues mu (1/s) sorted by decreasing real part; ``neutral``: eigenvalues removed
    exactly as the symmetry mode (rigid rotation about the chord), 0, 1 or 2 of them."""

    mu: np.ndarray
    neutral: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))

    @property
    def rightmost(self) -> complex:
        return complex(self.mu[0])

    def growth_rate(self) -> float:
        return float(self.mu[0].real)


def dense_jacobians3d(scene, u, coefficients, **kw) -> list[np.ndarray]:
    """Dense Jacobians ``ck dR/du + cv dR/dv + ca dR/dacc`` at the state ``u`` at rest, one per
    ``(ck, cv, ca)``: the band assembly unpacked (rodsweep.model.linalg), the kernel arrays
    built once."""
    p, c = kernel_arrays3d(scene, n_elements_of(u), **kw)
    return [dense_from_band(_band3d(u, None, None, _NO_PULSE, p, c, ck, cv, ca)[1], K.KL)
            for ck, cv, ca in coefficients]


def _matrices(scene, u, **kw):
    return dense_jacobians3d(scene, u, ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), **kw)


def _sets(scene, u, **kw):
    """q slots, constraint rows (multipliers, fixed node coordinates), dynamic rows."""
    n = u.shape[0]
    N = n_elements_of(u)
    p, c = kernel_arrays3d(scene, N, **kw)
    k = np.arange(n)
    qm = q_mask(N)
    fixed = []
    if c[K.C_BC0] != K.BC_FREE:
        fixed += [2, 3, 4]
    if c[K.C_BCL] != K.BC_FREE:
        fixed += [K.node(N), K.node(N) + 1, K.node(N) + 2]
    hinge = []
    if c[K.C_BC0] == K.BC_HINGE:
        hinge += [0, 1]
    if c[K.C_BCL] == K.BC_HINGE:
        hinge += [n - 2, n - 1]
    mult = k[(~qm) & ~np.isin(k, [0, 1, n - 2, n - 1])]
    cons = np.concatenate([mult, np.array(hinge + fixed, dtype=int)])
    dyn = k[qm & ~np.isin(k, fixed)]
    return k[qm], cons, dyn


@dataclass(frozen=True)
class Reduced:
    """Linearization reduced to the constraint null space: dq = Z xi (Z (len(q), m), columns
    orthonormal, over the position/quaternion slots ``q`` of the kernel vector) and
    ``Mr xi'' + Cr xi' + Kr xi = 0`` (m x m). ``deflated``: the first column of Z is the
    symmetry mode (rigid rotation about the chord), a cyclic coordinate (Kr[:, 0] = 0)."""

    q: np.ndarray
    Z: np.ndarray
    Mr: np.ndarray
    Cr: np.ndarray
    Kr: np.ndarray
    deflated: bool


def _reduce(Kd, Cd, Md, q, cons, dyn, neutral_q=None) -> Reduced:
    """Restrict (mu^2 M + mu C + K) to ker G (G = K[cons, q]) as rodsweep's planar stability
    module does; ``neutral_q`` (len(q),): a candidate exact null mode, put first in Z if it lies
    in ker G and the reduced K annihilates it (to 1e-9 relative)."""
    G = Kd[np.ix_(cons, q)]
    Z = null_space(G)
    pos = {int(i): j for j, i in enumerate(q)}
    rows = [pos[int(i)] for i in dyn]
    deflated = False
    if neutral_q is not None:
        xi = Z.T @ neutral_q
        in_ker = np.linalg.norm(Z @ xi - neutral_q) < 1e-9 * np.linalg.norm(neutral_q)
        kres = Z[rows].T @ Kd[np.ix_(dyn, q)] @ neutral_q
        kscale = np.abs(Kd[np.ix_(dyn, q)]).max() * np.linalg.norm(neutral_q)
        if in_ker and np.linalg.norm(kres) < 1e-9 * kscale:
            xi /= np.linalg.norm(xi)
            Z = Z @ np.column_stack([xi, null_space(xi[None, :])])
            deflated = True
    Ze = Z[rows]
    Kr = Ze.T @ Kd[np.ix_(dyn, q)] @ Z
    if deflated:
        Kr[:, 0] = 0.0     # exact by the symmetry; rounding-level before
    return Reduced(np.asarray(q), Z, Ze.T @ Md[np.ix_(dyn, q)] @ Z,
                   Ze.T @ Cd[np.ix_(dyn, q)] @ Z, Kr, deflated)


def _eigs(red: Reduced) -> Spectrum3D:
    """Eigenvalues in first-order form; a deflated symmetry mode is removed exactly: its
    amplitude's column of the first-order matrix is zero, and without damping of the mode its
    velocity's column too."""
    Mr, Cr, Kr = red.Mr, red.Cr, red.Kr
    m = Mr.shape[0]
    A = np.block([[np.zeros((m, m)), np.eye(m)],
                  [-np.linalg.solve(Mr, Kr), -np.linalg.solve(Mr, Cr)]])
    keep = np.ones(2 * m, bool)
    neutral = np.zeros(0, complex)
    if red.deflated:
        keep[0] = False
        neutral = np.array([0.0 + 0j])
        scale = np.abs(A[m:, m:]).max() + 1e-300
        if np.abs(A[keep, m]).max() <= 1e-10 * scale:
            keep[m] = False
            neutral = np.array([0.0 + 0j, 0.0 + 0j])
    mu = np.linalg.eigvals(A[np.ix_(keep, keep)])
    return Spectrum3D(mu[np.argsort(-mu.real)], neutral)


def _reduced_eigs(Kd, Cd, Md, q, cons, dyn, neutral_q=None):
    return _eigs(_reduce(Kd, Cd, Md, q, cons, dyn, neutral_q))


def spectrum3d(scene: Scene, u: np.ndarray, **kw) -> Spectrum3D:
    """All finite eigenvalues of the linearization about the static state ``u`` (reduced to
    the constraint null space as rodsweep.stability does for the planar model)."""
    Kf, Cf, Mf = _matrices(scene, u, **kw)
    q, cons, dyn = _sets(scene, u, **kw)
    return _reduced_eigs(Kf, Cf, Mf, q, cons, dyn)


def chord_rotation_mode(u: np.ndarray, axis=None) -> np.ndarray:
    """The infinitesimal rigid rotation about the chord (through r_0, along r_N - r_0 or
    ``axis``) combined with the uniform material rotation about each tangent that keeps the end
    frames: dr = e x (r - r_0), dp_j = (1/2) [(0, e) p_j - p_j (0, e_ref)], with e_ref the chord
    direction in each segment's reference components (the end frames' tangents lie on the
    chord). A kernel vector (multiplier slots 0)."""
    N = n_elements_of(u)
    r = positions(u)
    qs = quaternions(u)
    e = (r[-1] - r[0]) if axis is None else np.asarray(axis, float)
    e = e / np.linalg.norm(e)
    dr = np.cross(e, r - r[0])

    def qmul(a, b):
        a0, av = a[..., :1], a[..., 1:]
        b0, bv = b[..., :1], b[..., 1:]
        return np.concatenate([a0 * b0 - np.sum(av * bv, -1, keepdims=True),
                               a0 * bv + b0 * av + np.cross(av, bv)], -1)

    E = np.concatenate([[0.0], e])
    Eb = np.zeros((N, 4))
    Eb[:, 1] = 1.0   # body axis D3: the same material rotation about every tangent
    dq = 0.5 * (qmul(np.broadcast_to(E, qs.shape), qs) - qmul(qs, Eb))
    return pack3d(dr, dq)


def _blocks(scene, u, **kw):
    """Index sets of the in-plane (x, y, p0, p3 and their multipliers) and out-of-plane (z, p1,
    p2, n_z, hinge) parts of the kernel vector."""
    n = u.shape[0]
    k = np.arange(n)
    loc = (k - 2) % K.BLK
    odd = np.isin(loc, [2, 4, 5, 9]) | np.isin(k, [0, 1, n - 2, n - 1])
    return ~odd, odd


def planar_blocks3d(scene: Scene, u: np.ndarray, *, coupling_tol: float = 1e-9,
                    **kw) -> tuple[Reduced, Reduced]:
    """(in-plane, out-of-plane) reduced linearizations about a planar static state ``u``
    (z = 0, rotations about e_z). The reflection z -> -z makes the linearization block diagonal
    (checked: the coupling blocks must vanish to ``coupling_tol`` relative). In-plane = x, y,
    p0, p3 (rotation about e_z; the planar model's spectrum); out-of-plane = z, p1, p2 (rotations
    about x and y, incl. twist). For a round rod held at both ends on the chord (FF, PF with a
    spherical pin) the rigid rotation about the chord is an exact zero mode of the out-of-plane
    block: it becomes the first, deflated coordinate (``Reduced.deflated``)."""
    r = positions(u)
    qs = quaternions(u)
    if np.abs(r[:, 2]).max() > 1e-12 * scene.rod.L or np.abs(qs[:, 1:3]).max() > 1e-12:
        raise ValueError("the state is not planar (z = 0, rotations about e_z)")
    Kf, Cf, Mf = _matrices(scene, u, **kw)
    q, cons, dyn = _sets(scene, u, **kw)
    even, odd = _blocks(scene, u, **kw)
    for A in (Kf, Cf, Mf):
        scale = np.abs(A).max()
        if np.abs(A[np.ix_(even, odd)]).max() > coupling_tol * scale or \
                np.abs(A[np.ix_(odd, even)]).max() > coupling_tol * scale:
            raise ValueError("in-plane and out-of-plane blocks do not decouple")
    out = []
    for blk in (even, odd):
        qb, cb, db = q[blk[q]], cons[blk[cons]], dyn[blk[dyn]]
        neutral_q = None
        if blk is odd:
            vq = chord_rotation_mode(u)
            size = np.abs(vq).max()
            if size > 1e-9 * scene.rod.L and np.abs(vq[~odd]).max() < 1e-12 * size:
                neutral_q = vq[qb]
        out.append(_reduce(Kf, Cf, Mf, qb, cb, db, neutral_q))
    return out[0], out[1]


def planar_spectra3d(scene: Scene, u: np.ndarray, *, coupling_tol: float = 1e-9, **kw):
    """(in-plane, out-of-plane) spectra (:class:`Spectrum3D`) about a planar static state: the
    eigenvalues of :func:`planar_blocks3d`'s blocks; the chord-rotation zero mode of a round
    rod held on the chord is removed exactly and listed in ``neutral``."""
    ip, op = planar_blocks3d(scene, u, coupling_tol=coupling_tol, **kw)
    return _eigs(ip), _eigs(op)

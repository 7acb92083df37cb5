"""The planar model's state and its bridge to the kernel: the layout of the unknown vector,
:class:`State`, initial configurations, the kernel arrays of a :class:`~rodsweep.model.scene.Scene`,
and the Jacobian front door (:func:`jacobian`) that static solves and stability use.

Layout (kernel ``rod2d``): ``u = [x_0, y_0, th_0, nx_0, ny_0, x_1, ..., x_N, y_N]``, len 5N+2;
node i at 5i, segment angle j at 5j+2, segment force at 5j+3, 5j+4. A second rod model brings its
own state module with the same functions (``layout``, ``kernel_arrays``, ``jacobian``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rodsweep.limits import N_MIN
from rodsweep.model.kernels import rod2d as K
from rodsweep.model.linalg import csr_from_band, dense_from_band
from rodsweep.model.scene import Scene

END_CODES = {"free": K.BC_FREE, "pinned": K.BC_PINNED, "clamped": K.BC_CLAMPED}
DRAG_CODES = {"none": K.DRAG_NONE, "stokes": K.DRAG_STOKES, "morrison": K.DRAG_MORRISON}
#: a time after any perturbation pulse (static solves)
NO_PULSE = 1e300


def kernel_arrays(scene: Scene, n_elements: int) -> tuple[np.ndarray, np.ndarray]:
    """Float parameters ``p`` (P_SIZE,) and integer codes ``c`` (C_SIZE,) of ``scene`` for
    :mod:`rodsweep.model.kernels.rod2d` at ``n_elements`` segments."""
    n = int(n_elements)
    if n < N_MIN:
        raise ValueError(f"n_elements must be an integer >= {N_MIN} (got {n_elements!r})")
    r = scene.rod
    p = np.zeros(K.P_SIZE)
    p[K.P_L], p[K.P_H], p[K.P_M], p[K.P_EI], p[K.P_RHOI] = r.L, r.L / n, r.m, r.EI, r.rhoI
    p[K.P_FS] = scene.sigma * scene.F
    p[K.P_CN], p[K.P_CT] = r.c_n, r.c_t
    p[K.P_X0], p[K.P_Y0], p[K.P_TH0] = scene.end0.x, scene.end0.y, scene.end0.angle
    p[K.P_XL], p[K.P_YL], p[K.P_THL] = scene.endL.x, scene.endL.y, scene.endL.angle
    p[K.P_PAMP] = scene.perturbation.amplitude * r.force_scale
    p[K.P_PDUR] = scene.perturbation.duration
    c = np.zeros(K.C_SIZE, dtype=np.int64)
    c[K.C_N] = n
    c[K.C_BC0], c[K.C_BCL] = END_CODES[scene.end0.kind], END_CODES[scene.endL.kind]
    c[K.C_DRAG] = DRAG_CODES[scene.drag]
    return p, c


@dataclass
class State:
    """Full integrator state at time ``t``: unknowns ``u`` (kernel layout, len 5N+2), velocity
    ``v``, pseudo-acceleration ``a``, acceleration ``acc``, and ``work`` = [W_F, D, W_pert] (J)
    accumulated since the run began."""

    t: float
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    acc: np.ndarray
    work: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @property
    def n_elements(self) -> int:
        return (self.u.shape[0] - 2) // 5

    def copy(self) -> "State":
        return State(self.t, self.u.copy(), self.v.copy(), self.a.copy(), self.acc.copy(),
                     self.work.copy())


def n_of(u: np.ndarray) -> int:
    """Segments N of a kernel vector (len 5N+2)."""
    return (u.shape[-1] - 2) // 5


def layout(u: np.ndarray) -> dict[str, np.ndarray]:
    """Views of a kernel vector (or a stack of them): x, y (N+1 nodes), theta, nx, ny (N
    segments). Strided views, not copies: writing into one writes into ``u``."""
    N = n_of(u)
    return {"x": u[..., 0:5 * N + 1:5], "y": u[..., 1:5 * N + 2:5], "theta": u[..., 2:5 * N:5],
            "nx": u[..., 3:5 * N:5], "ny": u[..., 4:5 * N:5]}


def q_mask(n_elements: int) -> np.ndarray:
    """Boolean mask of position/angle slots (the rest are internal forces)."""
    return np.arange(5 * n_elements + 2) % 5 < 3


def pack(x, y, theta, nx=None, ny=None) -> np.ndarray:
    """Kernel vector from node positions (N+1) and segment angles and forces (N)."""
    N = len(theta)
    u = np.zeros(5 * N + 2)
    u[0:5 * N:5], u[1:5 * N:5], u[2:5 * N:5] = x[:N], y[:N], theta
    u[5 * N], u[5 * N + 1] = x[N], y[N]
    if nx is not None:
        u[3:5 * N:5], u[4:5 * N:5] = nx, ny
    return u


def from_angles(scene: Scene, theta: np.ndarray) -> np.ndarray:
    """Kernel vector with nodes built from end 0 along segment angles ``theta`` (forces 0)."""
    h = scene.rod.L / len(theta)
    x = scene.end0.x + np.concatenate([[0.0], np.cumsum(h * np.cos(theta))])
    y = scene.end0.y + np.concatenate([[0.0], np.cumsum(h * np.sin(theta))])
    return pack(x, y, theta)


def rest_state(u: np.ndarray, t: float = 0.0) -> State:
    """A state at rest with configuration ``u`` (accelerations made consistent by
    :func:`rodsweep.solve.integrate.integrate`)."""
    z = np.zeros_like(u)
    return State(float(t), np.array(u, dtype=np.float64), z.copy(), z.copy(), z.copy())


def straight_state(scene: Scene, n_elements: int) -> State:
    """The straight rod along the clamp (or x) direction from end 0, at rest."""
    theta = np.full(int(n_elements), scene.end0.angle)
    return rest_state(from_angles(scene, theta))


def internal_forces(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(tension n.t, shear n.t_perp) per segment, N (works on stacks of vectors)."""
    lay = layout(u)
    th = lay["theta"]
    c, s = np.cos(th), np.sin(th)
    return lay["nx"] * c + lay["ny"] * s, -lay["nx"] * s + lay["ny"] * c


def static_band(u: np.ndarray, p: np.ndarray, c: np.ndarray, *, v=None, acc=None, ck=1.0, cv=0.0,
                ca=0.0) -> tuple[np.ndarray, np.ndarray]:
    """Residual R (n,) and banded Jacobian B (n, rod2d.BW; B[r, col - r + KL]) of
    ``ck dR/du + cv dR/dv + ca dR/dacc`` for the kernel arrays ``p``, ``c`` (rod2d.assemble,
    exact; no perturbation pulse). The one call of the assembly outside the integrator."""
    n = u.shape[0]
    z = np.zeros(n)
    R = np.empty(n)
    B = np.empty((n, K.BW))
    K.assemble(u, z if v is None else v, z if acc is None else acc, NO_PULSE, p, c,
               ck, cv, ca, np.int64(0), R, B)
    return R, B


def jacobian(scene: Scene, u: np.ndarray, v=None, acc=None, *, ck=1.0, cv=0.0, ca=0.0, F=None):
    """Residual R (n,) and sparse Jacobian ``ck dR/du + cv dR/dv + ca dR/dacc`` (CSR, n x n) of
    the planar equations of motion (:func:`static_band`). ``F`` overrides the scene's force
    density (any sign: continuation may step below 0). No perturbation pulse."""
    p, c = kernel_arrays(scene, n_of(u))
    if F is not None:
        p[K.P_FS] = scene.sigma * F
    R, B = static_band(u, p, c, v=v, acc=acc, ck=ck, cv=cv, ca=ca)
    return R, csr_from_band(B, K.KL)


def dense_jacobians(scene: Scene, u: np.ndarray, coefficients) -> list[np.ndarray]:
    """Dense n x n Jacobians ``ck dR/du + cv dR/dv + ca dR/dacc`` at the state ``u`` at rest,
    one per ``(ck, cv, ca)`` in ``coefficients``: :func:`static_band`'s banded assembly unpacked
    into a dense array, with the kernel arrays built once (for dense eigenproblems, without the
    sparse matrix of :func:`jacobian`)."""
    p, c = kernel_arrays(scene, n_of(u))
    return [dense_from_band(static_band(u, p, c, ck=ck, cv=cv, ca=ca)[1], K.KL)
            for ck, cv, ca in coefficients]


def energies(scene: Scene, u: np.ndarray, v: np.ndarray | None = None) -> tuple[float, float]:
    """(E_B, E_K) of a configuration and velocity, J (kernel rod2d.energies)."""
    p, c = kernel_arrays(scene, n_of(u))
    e = np.empty(2)
    K.energies(u, np.zeros_like(u) if v is None else v, p, c, e)
    return float(e[0]), float(e[1])

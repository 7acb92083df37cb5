"""Time integration front door: checks, allocates, runs the generalized-alpha kernel.

``integrate(scene, state, solver=..., t_end=...)`` returns a :class:`Trajectory` with the saved
channels, the energy budget and a status; :func:`straight_state` and
:func:`rodsweep.base_state.buckled_state` make initial states.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from rodsweep.model.kernels import rod2d as K
from rodsweep.model.scene import Scene

STATUS_TEXT = {K.OK: "ok", K.NEWTON_FAILED: "newton-failed", K.NOT_FINITE: "not-finite",
               K.SINGULAR: "singular"}


@dataclass(frozen=True)
class Solver:
    """Numerical resolution.

    n_elements: segments N (>= 2); dt: time step, s (> 0); rho_inf: spectral radius at infinite
    frequency of generalized-alpha, in [0, 1] (1: no numerical damping, 0: asymptotic
    annihilation); newton_tol: increment tolerance (positions / L, angles in rad);
    max_newton: iterations per step; max_halvings: a failed step is retried as up to
    2**max_halvings sub-steps before the run stops with status newton-failed.
    """

    n_elements: int = 50
    dt: float = 0.01
    rho_inf: float = 0.8
    newton_tol: float = 1e-9
    max_newton: int = 12
    max_halvings: int = 4

    def __post_init__(self):
        if not (isinstance(self.n_elements, (int, np.integer)) and self.n_elements >= 2):
            raise ValueError(f"n_elements must be an integer >= 2 (got {self.n_elements!r})")
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be a finite time step > 0 s (got {self.dt!r})")
        if not (0.0 <= self.rho_inf <= 1.0):
            raise ValueError(f"rho_inf must lie in [0, 1] (got {self.rho_inf!r})")
        if not (self.newton_tol > 0):
            raise ValueError(f"newton_tol must be > 0 (got {self.newton_tol!r})")
        if not (int(self.max_newton) >= 1):
            raise ValueError(f"max_newton must be an integer >= 1 (got {self.max_newton!r})")
        if not (0 <= int(self.max_halvings) <= 10):
            raise ValueError(f"max_halvings must be an integer in [0, 10] (got {self.max_halvings!r})")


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


def layout(u: np.ndarray) -> dict[str, np.ndarray]:
    """Views of a kernel vector: x, y (N+1 nodes), theta, nx, ny (N segments)."""
    N = (u.shape[-1] - 2) // 5
    nodes = np.concatenate([np.arange(N) * 5, [5 * N]])
    seg = np.arange(N) * 5
    return {"x": u[..., nodes], "y": u[..., nodes + 1], "theta": u[..., seg + 2],
            "nx": u[..., seg + 3], "ny": u[..., seg + 4]}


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
    :func:`integrate`)."""
    z = np.zeros_like(u)
    return State(float(t), np.array(u, dtype=np.float64), z.copy(), z.copy(), z.copy())


def straight_state(scene: Scene, n_elements: int) -> State:
    """The straight rod along the clamp (or x) direction from end 0, at rest."""
    theta = np.full(int(n_elements), scene.end0.angle)
    return rest_state(from_angles(scene, theta))


@dataclass
class Trajectory:
    """Saved channels of one run (SI units). Arrays are (n_save, ...) at times ``t``.

    x, y: node positions (n_save, N+1), m; theta: segment angles (n_save, N), rad;
    kappa: curvature at interior nodes (n_save, N-1), 1/m; tension, shear: n.t and n.t_perp per
    segment (n_save, N), N; vx, vy: node velocities, m/s; E_B, E_K: bending and kinetic energy,
    J; W_F: work of the follower force on the rod, J; D: energy dissipated by drag (>= 0), J;
    W_pert: work of the perturbation load, J; points: (n_save, n_points, 2) positions of the
    material points at arc lengths ``s_points`` (m). Energy balance:
    E_B + E_K - (E_B + E_K)[0] = W_F - D + W_pert up to the time-discretization error.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    kappa: np.ndarray
    tension: np.ndarray
    shear: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    E_B: np.ndarray
    E_K: np.ndarray
    W_F: np.ndarray
    D: np.ndarray
    W_pert: np.ndarray
    s_points: np.ndarray
    points: np.ndarray
    final: State
    status: str
    message: str
    steps: int
    newton_iterations: int
    retried_steps: int
    max_iterations: int
    wall_s: float

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def energy_residual(self) -> np.ndarray:
        """E_B + E_K - E(0) - (W_F - D + W_pert), J."""
        e = self.E_B + self.E_K
        return e - e[0] - (self.W_F - self.D + self.W_pert)


def _material_points(x, y, L, s_points):
    N = x.shape[-1] - 1
    s_nodes = np.linspace(0.0, L, N + 1)
    out = np.empty(x.shape[:-1] + (len(s_points), 2))
    for k, s in enumerate(s_points):
        out[..., k, 0] = np.array([np.interp(s, s_nodes, xi) for xi in x])
        out[..., k, 1] = np.array([np.interp(s, s_nodes, yi) for yi in y])
    return out


def consistent(scene: Scene, state: State) -> State:
    """A copy of ``state`` with accelerations and internal forces consistent with its
    configuration and velocity (needed at the start of a run for second-order accuracy)."""
    st = state.copy()
    p, c = scene.kernel_arrays(st.n_elements)
    n = st.u.shape[0]
    status = K.initial_acceleration(st.u, st.v, st.t, p, c, np.empty(n), np.empty((n, K.BW)),
                                    st.acc)
    if status != K.OK:
        raise ValueError("inconsistent initial state: the acceleration system is singular")
    st.a[:] = st.acc
    return st


def integrate(scene: Scene, state: State, *, solver: Solver = Solver(), t_end: float,
              save_dt: float = 0.05, s_points=(0.25, 0.5, 0.75), init: bool = True) -> Trajectory:
    """Integrate ``scene`` from ``state`` to time ``t_end`` (s).

    ``save_dt`` is rounded to a whole number of steps. With ``init`` the accelerations and
    internal forces of ``state`` are first made consistent (set False to continue a run from its
    ``final`` state). ``s_points`` are fractions of L of the material points tracked.
    A Newton failure that survives the sub-step retries ends the run early with status
    ``newton-failed``: the saved samples up to that time are kept.
    """
    if state.n_elements != solver.n_elements:
        raise ValueError(f"state has {state.n_elements} elements, solver.n_elements is "
                         f"{solver.n_elements}")
    if not (t_end > state.t):
        raise ValueError(f"t_end must be later than the state's time {state.t} s (got {t_end!r})")
    if not (save_dt > 0):
        raise ValueError(f"save_dt must be > 0 s (got {save_dt!r})")
    s_points = np.asarray(s_points, dtype=np.float64)
    if np.any((s_points < 0) | (s_points > 1)):
        raise ValueError(f"material points are fractions of L in [0, 1] (got {s_points.tolist()})")
    t0 = time.perf_counter()
    st = consistent(scene, state) if init else state.copy()
    p, c = scene.kernel_arrays(solver.n_elements)
    n_steps = int(math.ceil((t_end - st.t) / solver.dt - 1e-9))
    dt = (t_end - st.t) / n_steps
    save_every = max(1, int(round(save_dt / dt)))
    n_save = n_steps // save_every + 1
    n = st.u.shape[0]
    out_t = np.full(n_save, np.nan)
    out_u = np.full((n_save, n), np.nan)
    out_v = np.full((n_save, n), np.nan)
    out_e = np.full((n_save, 5), np.nan)
    stats = np.zeros(6, dtype=np.int64)
    ctrl = np.array([solver.rho_inf, solver.newton_tol, solver.max_newton, solver.max_halvings],
                    dtype=np.float64)
    K.run(st.u, st.v, st.a, st.acc, st.work, st.t, dt, n_steps, save_every, p, c, ctrl,
          out_t, out_u, out_v, out_e, stats)
    status, steps, its, retried, max_its, k = (int(x) for x in stats)
    st.t = st.t + steps * dt
    out_t, out_u, out_v, out_e = out_t[:k], out_u[:k], out_v[:k], out_e[:k]
    lay, vel = layout(out_u), layout(out_v)
    th = lay["theta"]
    h = scene.rod.L / solver.n_elements
    tension = lay["nx"] * np.cos(th) + lay["ny"] * np.sin(th)
    shear = -lay["nx"] * np.sin(th) + lay["ny"] * np.cos(th)
    message = "" if status == K.OK else (
        f"Newton did not converge at t = {st.t + dt:.6g} s even with "
        f"{2 ** solver.max_halvings} sub-steps (dt = {dt:.3g} s)")
    return Trajectory(
        t=out_t, x=lay["x"], y=lay["y"], theta=th, kappa=np.diff(th, axis=-1) / h,
        tension=tension, shear=shear, vx=vel["x"], vy=vel["y"],
        E_B=out_e[:, 0], E_K=out_e[:, 1], W_F=out_e[:, 2], D=out_e[:, 3], W_pert=out_e[:, 4],
        s_points=s_points * scene.rod.L,
        points=_material_points(lay["x"], lay["y"], scene.rod.L, s_points * scene.rod.L),
        final=st, status=STATUS_TEXT.get(status, "failed"), message=message, steps=steps,
        newton_iterations=its, retried_steps=retried, max_iterations=max_its,
        wall_s=time.perf_counter() - t0)


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel with the production argument types, in
    the calling process, before workers start. Returns the seconds it took."""
    from rodsweep.model.scene import paper_scene
    t0 = time.perf_counter()
    sc = paper_scene("cantilever", F=0.1, drag="morrison")
    integrate(sc, straight_state(sc, 4), solver=Solver(n_elements=4), t_end=0.02, save_dt=0.01)
    return time.perf_counter() - t0


def solver_from_settings(settings: dict) -> Solver:
    """The :class:`Solver` of a study's ``solver`` section (extra keys such as t_end ignored)."""
    s = settings.get("solver", {})
    keys = ("n_elements", "dt", "rho_inf", "newton_tol", "max_newton", "max_halvings")
    return Solver(**{k: s[k] for k in keys if k in s})


COLUMNS = (
    ("t_end", "f8", "s", "time integrated"),
    ("steps", "i8", "1", "time steps"),
    ("newton_iterations", "i8", "1", "Newton iterations in all"),
    ("retried_steps", "i8", "1", "steps retried with sub-steps"),
    ("energy_residual", "f8", "J", "E_B + E_K - E(0) - (W_F - D + W_pert) at the end"),
    ("W_F_end", "f8", "J", "work of the follower force at the end"),
    ("start", "str", "", "base-under-F | base-at-F0"),
)


def run_point(point: dict, settings: dict) -> dict:
    """One ``simulate`` run: from the base state under F (or at F = 0 when the static branch
    has folded) plus the perturbation, to ``solver.t_end``. Arrays t, E_B, E_K, W_F, D, W_pert,
    x, y, theta, tension, points (see :class:`Trajectory`)."""
    from rodsweep.base_state import base_state, state_at_force
    from rodsweep.model.scene import scene_from_point
    scene = scene_from_point(point, settings)
    solver = solver_from_settings(settings)
    out = settings.get("output", {})
    eq = base_state(scene, solver.n_elements)
    u = state_at_force(scene, eq.u, scene.F)
    start = "base-under-F" if u is not None else "base-at-F0"
    tr = integrate(scene, rest_state(eq.u if u is None else u), solver=solver,
                   t_end=float(settings.get("solver", {}).get("t_end", 40.0)),
                   save_dt=float(out.get("save_dt", 0.05)),
                   s_points=tuple(out.get("points", (0.25, 0.5, 0.75))))
    if not tr.ok:
        raise RuntimeError(tr.message)
    arrays = {k: getattr(tr, k) for k in ("t", "E_B", "E_K", "W_F", "D", "W_pert", "x", "y",
                                          "theta", "tension", "points")}
    return {"t_end": float(tr.t[-1]), "steps": tr.steps, "newton_iterations": tr.newton_iterations,
            "retried_steps": tr.retried_steps, "energy_residual": float(tr.energy_residual[-1]),
            "W_F_end": float(tr.W_F[-1]), "start": start, "_arrays": arrays,
            "_units": {"t": "s", "E_B": "J", "E_K": "J", "W_F": "J", "D": "J", "W_pert": "J",
                       "x": "m", "y": "m", "theta": "rad", "tension": "N", "points": "m"}}

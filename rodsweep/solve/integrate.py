"""Time integration front door: checks, allocates, runs the generalized-alpha kernel.

``integrate(scene, state, solver=..., t_end=...)`` returns a :class:`Trajectory` with the saved
channels, the energy budget and a status; :func:`rodsweep.model.state.straight_state` and
:func:`rodsweep.solve.statics.buckled_state` make initial states.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba.core import event as numba_event
from numba.core.dispatcher import Dispatcher

from rodsweep.limits import warm_up_parts
from rodsweep.model.kernels import rod2d as K
from rodsweep.model.kernels import rod3d as K3
from rodsweep.model.rod3d import State3D, newton_static3d, straight_state3d
from rodsweep.model.scene import Scene, paper_scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import (State, energies, internal_forces, kernel_arrays, layout,
                                  static_band, straight_state)
from rodsweep.solve.branches import static_branch
from rodsweep.solve.model3d import integrate3d, kw3d

#: kernel status -> the Trajectory's status text
STATUS_TEXT = {K.OK: "ok", K.NEWTON_FAILED: "newton-failed", K.NOT_FINITE: "not-finite",
               K.SINGULAR: "singular"}
_FAILURE = {K.NEWTON_FAILED: "Newton did not converge",
            K.NOT_FINITE: "the Newton increment was not finite (the state blew up)",
            K.SINGULAR: "the step's Jacobian was singular"}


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
    ``status``: ok | newton-failed | singular | not-finite (see :data:`STATUS_TEXT`).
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
    """Positions (n_save, n_points, 2) of the material points at arc lengths ``s_points`` (m),
    linear between nodes: np.interp's formula, y_j + (s - s_j) (y_(j+1) - y_j) / (s_(j+1) - s_j),
    on all samples at once."""
    N = x.shape[-1] - 1
    s_nodes = np.linspace(0.0, L, N + 1)
    out = np.empty(x.shape[:-1] + (len(s_points), 2))
    for k, s in enumerate(s_points):
        j = int(np.clip(np.searchsorted(s_nodes, s, side="right") - 1, 0, N - 1))
        if s >= s_nodes[-1]:
            out[..., k, 0], out[..., k, 1] = x[..., N], y[..., N]
            continue
        ds = s_nodes[j + 1] - s_nodes[j]
        for c, z in ((0, x), (1, y)):
            out[..., k, c] = (z[..., j + 1] - z[..., j]) / ds * (s - s_nodes[j]) + z[..., j]
    return out


def consistent(scene: Scene, state: State) -> State:
    """A copy of ``state`` with accelerations and internal forces consistent with its
    configuration and velocity (needed at the start of a run for second-order accuracy)."""
    st = state.copy()
    p, c = kernel_arrays(scene, st.n_elements)
    n = st.u.shape[0]
    status = K.initial_acceleration(st.u, st.v, st.t, p, c, np.empty(n), np.empty((n, K.BW)),
                                    st.acc)
    if status != K.OK:
        raise ValueError("inconsistent initial state: the acceleration system is singular")
    st.a[:] = st.acc
    return st


def integrate(scene: Scene, state: State, *, solver: Solver, t_end: float,
              save_dt: float = 0.05, s_points=(0.25, 0.5, 0.75), init: bool = True) -> Trajectory:
    """Integrate ``scene`` from ``state`` to time ``t_end`` (s).

    ``save_dt`` is rounded to a whole number of steps. With ``init`` the accelerations and
    internal forces of ``state`` are first made consistent (set False to continue a run from its
    ``final`` state). ``s_points`` are fractions of L of the material points tracked.
    A step failure that survives the sub-step retries ends the run early with the failure's
    status and a message saying what failed: the saved samples up to that time are kept.
    A 3D state (:class:`rodsweep.model.rod3d.State3D`) is integrated by the 3D model with the
    same solver (:func:`rodsweep.solve.model3d.integrate3d`; ``s_points`` unused there).
    """
    if isinstance(state, State3D):
        return integrate3d(scene, state, solver=solver, t_end=t_end, save_dt=save_dt, init=init)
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
    p, c = kernel_arrays(scene, solver.n_elements)
    n_steps = int(math.ceil((t_end - st.t) / solver.dt - 1e-9))
    dt = (t_end - st.t) / n_steps
    save_every = max(1, int(round(save_dt / dt)))
    n_save = n_steps // save_every + 1
    n = st.u.shape[0]
    rec = K.Record(np.full(n_save, np.nan), np.full((n_save, n), np.nan),
                   np.full((n_save, n), np.nan), np.full((n_save, 5), np.nan),
                   np.zeros(6, dtype=np.int64))
    ctrl = np.array([solver.rho_inf, solver.newton_tol, solver.max_newton, solver.max_halvings],
                    dtype=np.float64)
    K.run(K.Dynamic(st.u, st.v, st.a, st.acc, st.work), K.Model(p, c, ctrl), st.t, dt, n_steps,
          save_every, rec)
    status, steps, its, retried, max_its, k = (int(x) for x in rec.stats)
    st.t = st.t + steps * dt
    out_t, out_u, out_v, out_e = rec.t[:k], rec.u[:k], rec.v[:k], rec.e[:k]
    lay, vel = layout(out_u), layout(out_v)
    th = lay["theta"]
    h = scene.rod.L / solver.n_elements
    tension, shear = internal_forces(out_u)
    message = "" if status == K.OK else (
        f"{_FAILURE.get(status, 'the step failed')} at t = {st.t + dt:.6g} s even with "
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


@dataclass(frozen=True)
class WarmUp:
    """What :func:`warm_up` did: ``seconds`` in all; ``compile_s`` of them spent compiling (the
    outermost numba compile events; the rest is loading numba's on-disk cache and running the
    tiny problems); ``compiled`` and ``loaded``: kernel specializations compiled and loaded from
    the cache; ``parts``: what was warmed (statics, dynamics). Formats as ``seconds``."""

    seconds: float
    compile_s: float
    compiled: int
    loaded: int
    parts: str

    def __float__(self) -> float:
        return self.seconds

    def __format__(self, spec: str) -> str:
        return format(self.seconds, spec)

    def attrs(self) -> dict:
        """Provenance attributes of a results file (``warm_up_*``)."""
        return {"warm_up_compile_s": self.compile_s, "warm_up_compiled": self.compiled,
                "warm_up_loaded": self.loaded, "warm_up_parts": self.parts}


def _cache_counts() -> tuple[int, int]:
    hits = misses = 0
    for f in [*vars(K).values(), *vars(K3).values()]:
        if isinstance(f, Dispatcher):
            hits += sum(f.stats.cache_hits.values())
            misses += sum(f.stats.cache_misses.values())
    return hits, misses


def _compile_seconds(buffer) -> float:
    """Wall time covered by the outermost numba:compile events of a recorder's buffer."""
    depth, total, start = 0, 0.0, 0.0
    for ts, event in buffer:
        if event.is_start:
            depth += 1
            if depth == 1:
                start = ts
        else:
            depth -= 1
            if depth == 0:
                total += ts - start
    return total


def warm_up(*, points=None, model: str = "planar", extra=None) -> WarmUp:
    """Compile (or load from numba's cache) the kernels a sweep will use, with the production
    argument types, in the calling process, before workers start, so that workers only load the
    cache.

    Planar statics (``rod2d.assemble`` through :func:`rodsweep.model.state.static_band`,
    ``rod2d.energies``, and the banded LU kernels of the continuation's bordered solves) are
    always warmed; planar dynamics (``rod2d.run`` and what it calls)
    unless ``points`` (the sweep's point dicts) are given and every one has ``method: linear``:
    a linear-stability sweep never integrates, and compiling the integrator is most of a cold
    warm-up. ``model`` (the study's ``model`` key): anything but ``planar`` also warms the 3D
    kernels (``rod3d.assemble`` and ``band_solve`` through
    :func:`rodsweep.model.rod3d.newton_static3d`, and
    ``rod3d.run``), which the out-of-plane checks and the 3D runs use. ``extra``: ``(name,
    function)`` of a study's own kernels, called inside the same measurement (the ``cycles``
    study's periodic-orbit kernels)."""
    t0 = time.perf_counter()
    h0, m0 = _cache_counts()
    parts = warm_up_parts(points, model, extra[0] if extra else "")
    dynamics, three_d = "dynamics" in parts, "3d" in parts
    sc = paper_scene("cantilever", F=0.1, drag="morrison")
    st = straight_state(sc, 4)
    with numba_event.install_recorder("numba:compile") as rec:
        static_band(st.u, *kernel_arrays(sc, 4))
        energies(sc, st.u)
        static_branch(sc, st.u, F_max=0.3, max_points=3)   # the banded bordered solves
        if dynamics:
            integrate(sc, st, solver=Solver(n_elements=4), t_end=0.02, save_dt=0.01)
        if three_d:
            s3 = straight_state3d(sc, 4)
            newton_static3d(sc, s3.u, **kw3d(sc))   # rod3d.assemble and band_solve
            integrate3d(sc, s3, solver=Solver(n_elements=4), t_end=0.02, save_dt=0.01)
        if extra is not None:
            extra[1]()
    h1, m1 = _cache_counts()
    return WarmUp(time.perf_counter() - t0, _compile_seconds(rec.buffer), m1 - m0, h1 - h0,
                  parts)

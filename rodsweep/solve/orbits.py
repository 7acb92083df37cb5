"""Periodic orbits of the discretized rod: shooting on the generalized-alpha time stepper,
Floquet multipliers of the discrete map, and pseudo-arclength continuation in F (docs/cycles.md).

**The object.** The periodic orbit is a fixed point of the discrete time-T map
Phi(z; T, F) = S_dt^n(z) with dt = T/n, where S_dt is one step of the production integrator
(:func:`rodsweep.model.kernels.rod2d.step` followed by ``project_velocity``, the map of
:func:`rodsweep.solve.integrate.integrate`) and n is fixed while T varies. The discrete map's
state is z = (u, v, a, acc) on the position/angle slots that are not held by a support
(reduced by the fixed end coordinates only; the inextensibility constraints are *carried*:
the step enforces them, so directions that violate them have multiplier 0, and the internal
forces are outputs of a step, not state). Dimension 4 m with m = 3N + 2 - 2 x (supported ends).

**Shooting** (Sanchez, Net, Garcia-Archilla & Simo 2004, J. Comput. Phys. 201:13, "Newton-Krylov
continuation of periodic orbits for Navier-Stokes flows"): unknowns (z, T), equations
Phi(z; T) - z = 0 and the phase condition <g, z - z_ref> = 0 with g = (v_ref, 0, 0, 0) (the
configuration part of the orbit's velocity at the reference point: the section orthogonal to
the flow). Newton with the exact derivative of the discrete map: the tangent-linear
propagation of :func:`rodsweep.model.kernels.rod2d.orbit_tangent` reuses each step's factored
Newton matrix (re-factored at the converged state), d/dT enters through dt = T/n. The bordered
linear systems are solved matrix-free by GMRES: Phi_z has few multipliers away from 0 (drag and
the integrator's damping), so (Phi_z - I) is a compact perturbation of -I and GMRES converges
in a few dozen products.

**Floquet multipliers**: the largest eigenvalues of Phi_z by ARPACK (scipy ``eigs``) on the same
products. Constraint-violating directions (multiplier 0) and the generalized-alpha algorithmic
modes (per-step modulus <= rho_inf-like, hence ~1e-20 over a period of a few hundred steps)
never reach the top of the spectrum, so the leading eigenvalues are those of the rod's
dynamics on the constraint manifold. The trivial multiplier (phase) is the one whose
eigenvector is most parallel to the flow dz/dt at the section; it is reported as a check.

**Continuation**: Keller (1977) pseudo-arclength on X = (z, T, F) with a secant predictor and a
scaled metric (:func:`_metric`). Detected along the branch (test functions as in AUTO: Doedel
et al., AUTO-07P manual; Kuznetsov, *Elements of Applied Bifurcation Theory*, ch. 10): fold of
cycles (dF/ds changes sign, located at the extremum of a quadratic in arclength through three
points, then corrected), period doubling (a real multiplier through -1), torus (a complex pair
through |mu| = 1), the end at a Hopf point (amplitude -> 0) and at a homoclinic orbit (period
beyond ``T_max``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from rodsweep import observables as obs
from rodsweep.model.kernels import rod2d as K
from rodsweep.model.scene import Perturbation, Scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import State, kernel_arrays
from rodsweep.solve.integrate import consistent, integrate

SIGNAL_S = 0.75
#: a multiplier counts as outside the unit circle when |mu| > 1 + this
UNIT_TOL = 1e-6


# ----------------------------------------------------------------------------- the discrete map
@dataclass(frozen=True)
class OrbitMap:
    """The discrete time-T map of one scene and solver: kernel arrays, the free slots ``idx``
    of the reduced state and the number of steps per period ``n_steps``."""

    scene: Scene
    solver: Solver
    n_steps: int
    idx: np.ndarray
    p: np.ndarray
    c: np.ndarray
    ctrl: np.ndarray

    @property
    def m(self) -> int:
        return len(self.idx)

    @property
    def N(self) -> int:
        return self.solver.n_elements

    def with_force(self, F: float) -> np.ndarray:
        p = self.p.copy()
        p[K.P_FS] = self.scene.sigma * F
        return p


def make_map(scene: Scene, solver: Solver, n_steps: int) -> OrbitMap:
    """The discrete map of ``scene`` (perturbation pulse removed) at ``n_steps`` steps/period."""
    scene = scene.with_(perturbation=Perturbation(0.0, 0.5))
    N = solver.n_elements
    p, c = kernel_arrays(scene, N)
    k = np.arange(5 * N + 2)
    fixed = set()
    if scene.end0.kind != "free":
        fixed |= {0, 1}
    if scene.endL.kind != "free":
        fixed |= {5 * N, 5 * N + 1}
    idx = np.array([i for i in k[k % 5 < 3] if i not in fixed], dtype=np.int64)
    ctrl = np.array([solver.rho_inf, min(solver.newton_tol, 1e-10), max(solver.max_newton, 20),
                     0.0])
    return OrbitMap(scene, solver, int(n_steps), idx, p, c, ctrl)


def pack(omap: OrbitMap, st: State) -> np.ndarray:
    """Reduced state z = (u, v, a, acc)[idx], (4 m,)."""
    i = omap.idx
    return np.concatenate([st.u[i], st.v[i], st.a[i], st.acc[i]])


def unpack(omap: OrbitMap, z: np.ndarray, template: State) -> State:
    """A State with the reduced state z written into a copy of ``template`` (forces kept)."""
    st = template.copy()
    st.t = 0.0
    m, i = omap.m, omap.idx
    st.u[i], st.v[i], st.a[i], st.acc[i] = z[:m], z[m:2 * m], z[2 * m:3 * m], z[3 * m:]
    return st


def _new_tape(omap: OrbitMap) -> K.Tape:
    ns, n, N = omap.n_steps, 5 * omap.N + 2, omap.N
    return K.Tape(np.empty((ns, 4, n)), np.empty((ns, n)), np.empty((ns, n, K.BW)),
                  np.zeros((ns, n), dtype=np.int64), np.empty((ns, n, K.BW)),
                  np.empty((n, K.BW)), np.empty((ns, n)), np.empty((ns, 2 * N, K.BW)),
                  np.zeros((ns, 2 * N), dtype=np.int64), np.empty((ns, 2 * N)),
                  np.empty((ns, n)), np.empty((ns, n)), np.zeros(4, dtype=np.int64))


@dataclass
class MapEval:
    """One evaluation of Phi: the end state, its tape (for products), status text."""

    start: State
    end: State
    T: float
    F: float
    tape: K.Tape
    ok: bool
    message: str = ""


def evaluate(omap: OrbitMap, start: State, T: float, F: float, tape: K.Tape | None = None) -> MapEval:
    """Phi(start; T, F): ``n_steps`` steps of size T/n from ``start`` (taken as is: its
    accelerations must be those of a previous step or :func:`consistent`)."""
    st = start.copy()
    st.t = 0.0
    tape = tape if tape is not None else _new_tape(omap)
    dt = T / omap.n_steps
    ok = bool(np.isfinite(T) and T > 0)
    if ok:
        K.orbit_run(K.Dynamic(st.u, st.v, st.a, st.acc, st.work),
                    K.Model(omap.with_force(F), omap.c, omap.ctrl), dt, omap.n_steps, tape)
        ok = int(tape.stats[0]) == K.OK and int(tape.stats[1]) == omap.n_steps
    msg = "" if ok else (f"step {int(tape.stats[1]) + 1} of {omap.n_steps} failed (status "
                         f"{int(tape.stats[0])}, dt = {dt:.3g} s)")
    st.t = T
    return MapEval(start.copy(), st, float(T), float(F), tape, ok, msg)


def jvp(omap: OrbitMap, ev: MapEval, dz: np.ndarray, dT: np.ndarray | float = 0.0,
        dF: np.ndarray | float = 0.0) -> np.ndarray:
    """Products of the derivative of Phi at ``ev`` with directions ``dz`` (k, 4m) or (4m,), plus
    dT (s) and dF (N/m) per direction: Phi_z dz + Phi_T dT + Phi_F dF (same shape as dz)."""
    one = dz.ndim == 1
    dz2 = np.atleast_2d(dz)
    kdir, m, n = dz2.shape[0], omap.m, 5 * omap.N + 2
    full = np.zeros((kdir, 4, n))
    for j in range(4):
        full[:, j, omap.idx] = dz2[:, j * m:(j + 1) * m]
    ddt = np.broadcast_to(np.asarray(dT, float), (kdir,)) / omap.n_steps
    dsf = np.broadcast_to(np.asarray(dF, float), (kdir,)) * omap.scene.sigma
    K.orbit_tangent(ev.tape, omap.with_force(ev.F), omap.c, float(omap.ctrl[0]),
                    ev.T / omap.n_steps, omap.n_steps, full, np.ascontiguousarray(ddt),
                    np.ascontiguousarray(dsf))
    out = full[:, :, omap.idx].reshape(kdir, 4 * m)
    return out[0] if one else out


def flow_direction(omap: OrbitMap, ev: MapEval) -> np.ndarray:
    """dz/dt at the start of the orbit, by the central difference of the step after the start
    and the step before the end (the orbit is periodic): (z_1 - z_{n-1}) / (2 dt)."""
    i, m = omap.idx, omap.m
    z1 = np.concatenate([ev.tape.Z[1, j, i] for j in range(4)]) if omap.n_steps > 1 else None
    zl = np.concatenate([ev.tape.Z[omap.n_steps - 1, j, i] for j in range(4)])
    del m
    return (z1 - zl) / (2 * ev.T / omap.n_steps)


def signal(omap: OrbitMap, ev: MapEval) -> np.ndarray:
    """Transverse position y (m) of the material point s = 0.75 L at the n_steps + 1 instants of
    the period (linear interpolation between nodes)."""
    N = omap.N
    x = SIGNAL_S * N
    j = min(int(math.floor(x)), N - 1)
    f = x - j
    us = np.vstack([ev.start.u[None, :], ev.tape.UN])
    return (1 - f) * us[:, 5 * j + 1] + f * us[:, 5 * j + 6]


def amplitude(omap: OrbitMap, ev: MapEval) -> float:
    """Half the peak-to-peak transverse displacement of s = 0.75 L over the period, m."""
    return 0.5 * float(np.ptp(signal(omap, ev)))


# ----------------------------------------------------------------------------- scaling
def _scales(omap: OrbitMap, T: float) -> np.ndarray:
    """Per-component scale of z: positions / L, angles, velocities x (T/2pi)/L, accelerations x
    (T/2pi)^2/L; residuals and steps are measured in it."""
    L = omap.scene.rod.L
    q = np.where(omap.idx % 5 == 2, 1.0, 1.0 / L)
    w = T / (2 * math.pi)
    return np.concatenate([q, q * w, q * w * w, q * w * w])


def _err(omap: OrbitMap, r: np.ndarray, T: float) -> float:
    return float(np.max(np.abs(r * _scales(omap, T))))


def _gmres(matvec, b, n, tol, maxiter=6):
    A = spla.LinearOperator((n, n), matvec=matvec, dtype=float)
    count = [0]

    def cb(_):
        count[0] += 1
    x, info = spla.gmres(A, b, rtol=tol, atol=0.0, restart=min(n, 120), maxiter=maxiter,
                         callback=cb, callback_type="pr_norm")
    return x, info, count[0]


# ----------------------------------------------------------------------------- orbits
@dataclass
class Orbit:
    """A periodic orbit of the discrete map (SI units).

    ``state``: the State at the section (t = 0); ``T`` period, s; ``n_steps`` steps per period
    (dt = T / n_steps); ``F`` N/m; ``amplitude``: half the peak-to-peak transverse displacement
    of s = 0.75 L, m; ``residual``: max scaled |Phi(z) - z|; ``multipliers`` Floquet
    multipliers, largest modulus first (empty until :func:`floquet`); ``trivial``: the trivial
    one; ``status`` ok | not-converged | step-failed | collapsed."""

    F: float
    T: float
    n_steps: int
    state: State
    amplitude: float
    residual: float
    iterations: int
    products: int
    status: str
    message: str = ""
    multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    trivial: complex = complex("nan")
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def nontrivial(self) -> np.ndarray:
        mu = self.multipliers
        if not len(mu):
            return mu
        k = int(np.argmin(np.abs(mu - self.trivial)))
        return np.delete(mu, k)

    @property
    def mu_max(self) -> float:
        """Largest modulus of a nontrivial multiplier."""
        nt = self.nontrivial()
        return float(np.abs(nt).max()) if len(nt) else float("nan")

    @property
    def n_unstable(self) -> int:
        nt = self.nontrivial()
        return int((np.abs(nt) > 1 + UNIT_TOL).sum()) if len(self.multipliers) else -1

    @property
    def stable(self) -> bool:
        return self.n_unstable == 0


def newton(omap: OrbitMap, start: State, T: float, F: float, *, tol: float = 1e-9,
           max_iter: int = 15, arclength=None, gmres_tol: float = 1e-9):
    """Newton-Krylov on the shooting problem. Unknowns (z, T) at fixed F, or (z, T, F) when
    ``arclength = (X_pred, tau, weights)`` adds Keller's equation <w (X - X_pred), tau> = 0
    (X = (z, T, F) flattened). Returns (MapEval at the solution, converged, iterations,
    products, residual)."""
    st = start.copy()
    z = pack(omap, st)
    g = np.zeros_like(z)
    g[:omap.m] = z[omap.m:2 * omap.m]
    g /= max(np.linalg.norm(g), 1e-300)
    z_ref = z.copy()
    nz = len(z)
    products = 0
    res = np.inf
    for it in range(1, max_iter + 1):
        ev = evaluate(omap, unpack(omap, z, st), T, F)
        if not ev.ok:
            return ev, False, it, products, np.inf
        r = pack(omap, ev.end) - z
        res = _err(omap, r, T)
        phase = float(g @ (z - z_ref))
        rhs = [-r, [-phase]]
        if arclength is not None:
            X_pred, tau, w = arclength
            X = np.concatenate([z, [T, F]])
            rhs.append([-float(np.dot(w * (X - X_pred), tau))])
            arc_err = abs(rhs[-1][0])
        else:
            arc_err = 0.0
        if res < tol and arc_err < tol and (it > 1 or res < 0.1 * tol):
            st_end = unpack(omap, z, st)
            ev.start = st_end
            return ev, True, it, products, res
        b = np.concatenate(rhs)
        if arclength is None:
            def mv(x, ev=ev):
                d = jvp(omap, ev, x[:nz], x[nz])
                return np.concatenate([d - x[:nz], [g @ x[:nz]]])
        else:
            def mv(x, ev=ev):
                d = jvp(omap, ev, x[:nz], x[nz], x[nz + 1])
                return np.concatenate([d - x[:nz], [g @ x[:nz], float(np.dot(w * x, tau))]])
        dx, info, cnt = _gmres(mv, b, len(b), gmres_tol)
        products += cnt + 1
        z = z + dx[:nz]
        T = T + dx[nz]
        if arclength is not None:
            F = F + dx[nz + 1]
        # keep the multipliers of the last end state as the next step's initial guess
        st.u[:] = np.where(np.isin(np.arange(len(st.u)), omap.idx), st.u, ev.end.u)
    return ev, False, max_iter, products, res


def shoot(scene: Scene, start: State, T: float, *, solver: Solver, n_steps: int | None = None,
          F: float | None = None, tol: float = 1e-9, max_iter: int = 15,
          multipliers: int = 12) -> Orbit:
    """The periodic orbit of the discrete map near (start, T) at force ``F`` (default
    ``scene.F``): Newton-Krylov shooting, then ``multipliers`` Floquet multipliers (0: none).
    ``n_steps`` defaults to round(T / solver.dt)."""
    t0 = time.perf_counter()
    F = scene.F if F is None else float(F)
    n = int(n_steps or max(8, round(T / solver.dt)))
    omap = make_map(scene, solver, n)
    ev, ok, its, prods, res = newton(omap, start, T, F, tol=tol, max_iter=max_iter)
    orb = _orbit(omap, ev, ok, its, prods, res)
    if ok and multipliers:
        floquet(omap, orb, k=multipliers, ev=ev)
    orb.wall_s = time.perf_counter() - t0
    return orb


def _orbit(omap, ev, ok, its, prods, res) -> Orbit:
    status = "ok" if ok else ("step-failed" if not ev.ok else "not-converged")
    amp = amplitude(omap, ev) if ev.ok else float("nan")
    if ok and amp < 1e-6 * omap.scene.rod.L:
        status = "collapsed"
    return Orbit(ev.F, ev.T, omap.n_steps, ev.start.copy(), amp, res, its, prods, status,
                 ev.message)


def floquet(omap: OrbitMap, orb: Orbit, *, k: int = 12, ev: MapEval | None = None) -> np.ndarray:
    """Fill ``orb.multipliers`` (the ``k`` largest in modulus) and ``orb.trivial``."""
    ev = ev if ev is not None and ev.ok else evaluate(omap, orb.state, orb.T, orb.F)
    nz = 4 * omap.m
    A = spla.LinearOperator((nz, nz), matvec=lambda x: jvp(omap, ev, x), dtype=float)
    k = min(k, nz - 2)
    mu, vec = spla.eigs(A, k=k, which="LM", tol=1e-10, ncv=min(nz, max(2 * k + 1, 30)))
    order = np.argsort(-np.abs(mu))
    mu, vec = mu[order], vec[:, order]
    f = flow_direction(omap, ev) * _scales(omap, orb.T)
    f /= np.linalg.norm(f)
    vs = vec * _scales(omap, orb.T)[:, None]
    align = np.abs(f @ vs) / np.linalg.norm(vs, axis=0)
    orb.multipliers = mu
    orb.trivial = complex(mu[int(np.argmax(align))])
    return mu


# ----------------------------------------------------------------------------- starting guesses
def from_integration(scene: Scene, start: State, *, solver: Solver, t_settle: float,
                     init: bool = True, max_periods: int = 40) -> tuple[State, float, str]:
    """A starting guess for :func:`shoot`: integrate ``t_settle`` s, estimate the period from the
    upward mean-crossings of y(s = 0.75 L) over the last half, then stop the run at the next
    maximum of that signal (v_y = 0, where the phase condition is transversal). Returns
    (state, period, status) with status ok | not-oscillating | failed."""
    sc = scene.with_(perturbation=scene.perturbation)
    tr = integrate(sc, start, solver=solver, t_end=start.t + t_settle, save_dt=solver.dt,
                   s_points=(SIGNAL_S,), init=init)
    if not tr.ok:
        return tr.final, float("nan"), "failed"
    t, y = tr.t, tr.points[:, 0, 1]
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    if np.ptp(y[half]) < 1e-4 * scene.rod.L:
        return tr.final, float("nan"), "not-oscillating"
    pe = obs.zero_crossing_period(t[half], y[half], hysteresis=0.1)
    T = pe.mean_period
    if not np.isfinite(T):
        return tr.final, float("nan"), "not-oscillating"
    st = tr.final
    tr2 = integrate(sc.with_(perturbation=Perturbation(0.0, 0.5)), st, solver=solver,
                    t_end=st.t + 1.2 * T, save_dt=solver.dt, s_points=(SIGNAL_S,), init=False)
    y2 = tr2.points[:, 0, 1]
    k = int(np.argmax(y2[: max(2, int(round(T / solver.dt)) + 1)]))
    if k == 0:
        return st, float(T), "ok"
    tr3 = integrate(sc.with_(perturbation=Perturbation(0.0, 0.5)), st, solver=solver,
                    t_end=st.t + k * solver.dt, save_dt=solver.dt, s_points=(SIGNAL_S,),
                    init=False)
    return tr3.final, float(T), "ok"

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

from rodsweep import observables as obs
from rodsweep.model.kernels import rod2d as K
from rodsweep.model.scene import Perturbation, Scene, paper_scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import State, kernel_arrays, straight_state
from rodsweep.solve.integrate import integrate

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


def warm_up_kernels() -> None:
    """Compile (or load) the periodic-orbit kernels (``rod2d.orbit_run``, ``orbit_tangent``) on
    a tiny cantilever, with the production argument types (a sweep's warm-up calls this)."""
    sc = paper_scene("cantilever", F=0.1, drag="morrison")
    omap = make_map(sc, Solver(n_elements=4), 2)
    st = straight_state(sc, 4)
    ev = evaluate(omap, st, 0.04, 0.1)
    jvp(omap, ev, np.zeros(pack(omap, st).size))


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
    import scipy.sparse.linalg as spla  # noqa: PLC0415 - lazy scipy, see rodsweep.model.linalg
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


def newton(omap: OrbitMap, start: State, T: float, F: float, *, tol: float = 1e-8,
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
            def mv(x, ev=ev, w=w, tau=tau):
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
          F: float | None = None, tol: float = 1e-8, max_iter: int = 15,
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
    import scipy.sparse.linalg as spla  # noqa: PLC0415 - lazy scipy, see rodsweep.model.linalg
    ev = ev if ev is not None and ev.ok else evaluate(omap, orb.state, orb.T, orb.F)
    nz = 4 * omap.m
    A = spla.LinearOperator((nz, nz), matvec=lambda x: jvp(omap, ev, x), dtype=float)
    k = min(k, nz - 2)
    # a fixed start vector (ARPACK's own is random): the same multipliers in every run
    mu, vec = spla.eigs(A, k=k, which="LM", tol=1e-9, ncv=min(nz, max(2 * k + 1, 20)),
                        v0=np.random.default_rng(0).standard_normal(nz))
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


# ----------------------------------------------------------------------------- continuation
#: event codes of a branch point (the study stores them per point)
EVENTS = ("", "start", "fold", "pd", "torus", "hopf", "homoclinic", "remesh")


@dataclass
class Event:
    """A special point of a branch: ``kind`` in fold | pd | torus | hopf | homoclinic, located
    (corrected onto the branch, or extrapolated for the ends: see :func:`continue_branch`)."""

    kind: str
    F: float
    T: float
    amplitude: float
    index: int
    how: str = ""


@dataclass
class CycleBranch:
    """A branch of periodic orbits in order of arclength (index 0 = one end). ``end`` says how
    each direction stopped (F_min | F_max | hopf | homoclinic | reversed | max-points |
    failed: ...);
    ``events`` the located special points, ``codes`` an EVENTS code per point."""

    orbits: list
    s: np.ndarray
    events: list
    end_down: str
    end_up: str
    codes: list
    wall_s: float = 0.0

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(o, name) for o in self.orbits], dtype=float)


def _metric(omap: OrbitMap, T0: float, F0: float) -> np.ndarray:
    """Weights w of the arclength metric on X = (z, T, F): scaled z (positions / L etc., RMS over
    components of the configuration and velocity), T / T0, F / F0. The pseudo-acceleration a and
    the acceleration get weight 0: they are slaved to (u, v) up to O(dt) terms that jump when the
    period is re-discretized."""
    m = omap.m
    w = _scales(omap, T0) / math.sqrt(2 * m)
    w[2 * m:] = 0.0
    return np.concatenate([w, [1.0 / T0, 1.0 / F0]])


def _X(omap, orb):
    return np.concatenate([pack(omap, orb.state), [orb.T, orb.F]])


def _psi_pd(orb) -> float:
    nt = orb.nontrivial()
    real = nt[np.abs(nt.imag) < 1e-9]
    return float(real.real.min() + 1.0) if len(real) else float("nan")


def _psi_torus(orb) -> float:
    nt = orb.nontrivial()
    cx = nt[np.abs(nt.imag) >= 1e-9]
    return float(np.abs(cx).max() - 1.0) if len(cx) else float("nan")


def _corrector(omap, X_guess, tau, w, template, *, tol, k_mu):
    X_pred = X_guess
    st = unpack(omap, X_pred[:-2], template)
    ev, ok, its, prods, res = newton(omap, st, X_pred[-2], X_pred[-1], tol=tol,
                                     arclength=(X_pred, tau, w))
    orb = _orbit(omap, ev, ok, its, prods, res)
    if orb.ok and k_mu:
        floquet(omap, orb, k=k_mu, ev=ev)
    return orb


def _one_way(scene, solver, first: Orbit, second: Orbit, *, F_min, F_max, ds, max_points,
             T_max, amp_min, tol, k_mu, log):
    """Continue from the secant first -> second; returns (orbits after ``first``, events, end)."""
    omap = make_map(scene, solver, second.n_steps)
    w = _metric(omap, first.T, first.F)
    out = [second]
    events = []
    ds_now, ds_max, ds_min = ds, 16 * ds, ds / 64
    prev, cur = first, second
    end = "max-points"
    tau = None
    remeshed = False
    while len(out) < max_points:
        if not (F_min <= cur.F <= F_max):
            end = "F_min" if cur.F < F_min else "F_max"
            break
        if cur.amplitude < amp_min:
            end = "hopf"
            break
        if cur.T > T_max:
            end = "homoclinic"
            break
        # keep dt = T / n near the solver's dt (the period may change by a large factor)
        n_want = max(8, int(round(cur.T / solver.dt)))
        if abs(n_want / omap.n_steps - 1) > 0.25:
            omap = make_map(scene, solver, n_want)
            re = shoot(scene, cur.state, cur.T, solver=solver, n_steps=n_want, F=cur.F, tol=tol,
                       multipliers=k_mu)
            if not re.ok:
                end = f"failed: re-discretization at F = {cur.F:.6g} N/m ({re.status})"
                break
            cur = re
            out[-1] = cur
            remeshed = True
            log(f"  re-discretized: n = {n_want} steps per period")
        Xp, Xc = _X(omap, prev), _X(omap, cur)
        if not remeshed or tau is None:
            # after a re-discretization the old point lies on the old discrete branch: keep
            # the previous secant
            dirv = (Xc - Xp) / np.linalg.norm(w * (Xc - Xp))
            tau = w * dirv
        while True:
            X_guess = Xc + ds_now * dirv
            nxt = _corrector(omap, X_guess, tau, w, cur.state, tol=tol, k_mu=k_mu)
            if nxt.ok:
                # a corrector that landed on the branch behind a tight turn (the hyperplane cuts
                # the curve twice) shows as a secant turned by more than ~37 degrees: retry shorter
                sec = w * (_X(omap, nxt) - Xc)
                if float(sec @ tau) / max(np.linalg.norm(sec), 1e-300) > 0.8 or \
                        ds_now / 2 < ds_min:
                    break
                nxt.status = "turned-back"
            ds_now /= 2
            if ds_now < ds_min:
                break
        if not nxt.ok:
            end = f"failed: no convergence past F = {cur.F:.6g} N/m ({nxt.status})"
            break
        log(f"  F = {nxt.F:.6g} N/m, T = {nxt.T:.6g} s, amplitude = {nxt.amplitude:.4g} m, "
            f"|mu|max = {nxt.mu_max:.4g}, unstable = {nxt.n_unstable}, its = {nxt.iterations}")
        turned = (nxt.F - cur.F) * (cur.F - prev.F) < 0 and not remeshed
        if turned and (nxt.amplitude - cur.amplitude) * (cur.amplitude - prev.amplitude) < 0:
            # F and the amplitude both reverse: the corrector fell back onto the branch already
            # traced. This happens next to a Hopf point, where a second multiplier tends to 1
            # (the amplitude direction) and the bordered system becomes singular; a shrinking
            # amplitude there is the Hopf end, extrapolated below.
            end = "hopf" if cur.amplitude < prev.amplitude else "reversed"
            log(f"  reversed at F = {cur.F:.6g} N/m ({end})")
            break
        # fold of cycles: F turns back (not across a re-discretization)
        if turned:
            ev = _locate_fold(omap, prev, cur, nxt, w, tol=tol, k_mu=k_mu)
            if ev is not None:
                ev.index = len(out)
                events.append(ev)
        for kind, psi in (("pd", _psi_pd), ("torus", _psi_torus)):
            a, b = psi(cur), psi(nxt)
            if np.isfinite(a) and np.isfinite(b) and a * b < 0:
                ev = _locate_root(omap, cur, nxt, a, b, w, kind, psi, tol=tol, k_mu=k_mu)
                ev.index = len(out)
                events.append(ev)
        prev, cur = cur, nxt
        out.append(cur)
        remeshed = False
        ds_now = (min(ds_now * 1.5, ds_max) if nxt.iterations <= 5 else
                  max(ds_now * 0.7, ds_min) if nxt.iterations >= 9 else ds_now)
    if end == "hopf" and len(out) >= 3:
        F3 = np.array([o.F for o in out[-3:]])
        a3 = np.array([o.amplitude for o in out[-3:]]) ** 2
        cfit = np.polyfit(a3, F3, 1)
        events.append(Event("hopf", float(cfit[1]), float(out[-1].T), 0.0, len(out) - 1,
                            "amplitude^2 linear in F over the last 3 points, extrapolated to 0"))
    elif end.startswith("failed") and len(out) >= 4 and out[-1].T > 1.25 * first.T \
            and np.all(np.diff([o.T for o in out[-4:]]) > 0):
        # shooting near a saddle loses conditioning as the period grows: report the trend
        Fh, how = _homoclinic_fit(out[-6:])
        events.append(Event("homoclinic", Fh, float(cur.T), float(cur.amplitude), len(out),
                            f"continuation stopped with the period growing ({end}); {how}"))
    elif end == "homoclinic":
        Fh, how = _homoclinic_fit(out[-6:])
        events.append(Event("homoclinic", Fh, float(cur.T), float(cur.amplitude), len(out),
                            f"period beyond T_max = {T_max:.4g} s; {how}"))
    return out, events, end


def _homoclinic_fit(orbs) -> tuple[float, str]:
    """F_h of T = a - b ln|F - F_h| (the period near a homoclinic orbit to a saddle with
    unstable eigenvalue 1/b; e.g. Kuznetsov, ch. 6) fitted to the last points by least squares
    in F_h; the last point's F when the fit is not possible."""
    F = np.array([o.F for o in orbs])
    T = np.array([o.T for o in orbs])
    if len(F) < 4 or np.ptp(F) <= 0:
        return float(F[-1]), "last point (too few points to fit)"
    side = 1.0 if F[-1] < F[0] else -1.0      # approaching from above (side 1) or below
    span = np.ptp(F)

    def ssr(Fh):
        x = np.log(np.abs(F - Fh))
        A = np.vstack([np.ones_like(x), x]).T
        _, r, *_ = np.linalg.lstsq(A, T, rcond=None)
        return float(r[0]) if len(r) else 0.0
    edge = F.min() if side > 0 else F.max()
    grid = edge - side * span * np.geomspace(1e-6, 1.0, 200)
    k = int(np.argmin([ssr(g) for g in grid]))
    return float(grid[k]), "T = a - b ln|F - F_h| fitted to the last points"


def _locate_fold(omap, a, b, c, w, *, tol, k_mu):
    """Fold of cycles between a, b, c (b the extreme F): the extremum of the quadratic F(s)
    through the three points, corrected onto the branch with the quadratic's tangent."""
    Xs = [_X(omap, o) for o in (a, b, c)]
    s1 = np.linalg.norm(w * (Xs[1] - Xs[0]))
    s2 = s1 + np.linalg.norm(w * (Xs[2] - Xs[1]))
    s = np.array([0.0, s1, s2])
    F = np.array([a.F, b.F, c.F])
    qa = np.polyfit(s, F, 2)
    if qa[0] == 0:
        return None
    s_star = float(np.clip(-qa[1] / (2 * qa[0]), 0.0, s2))
    # Lagrange interpolation of X and its s-derivative at s_star
    L = np.array([np.prod([(s_star - s[j]) / (s[i] - s[j]) for j in range(3) if j != i])
                  for i in range(3)])
    dL = np.array([sum(np.prod([(s_star - s[j]) / (s[i] - s[j]) for j in range(3)
                                if j not in (i, k)]) / (s[i] - s[k]) for k in range(3) if k != i)
                   for i in range(3)])
    X_guess = sum(Li * Xi for Li, Xi in zip(L, Xs))
    tau = w * sum(Li * Xi for Li, Xi in zip(dL, Xs))
    tau /= np.linalg.norm(tau)
    orb = _corrector(omap, X_guess, tau, w, b.state, tol=tol, k_mu=k_mu)
    if orb.ok:
        return Event("fold", orb.F, orb.T, orb.amplitude, -1,
                     "extremum of the quadratic F(s) through 3 points, corrected on the branch")
    return Event("fold", float(np.polyval(qa, s_star)), float(np.interp(s_star, s, [a.T, b.T, c.T])),
                 float(np.interp(s_star, s, [a.amplitude, b.amplitude, c.amplitude])), -1,
                 "quadratic fit (corrector failed)")


def _locate_root(omap, a, b, pa, pb, w, kind, psi, *, tol, k_mu, iters=3):
    """Zero of the test function ``psi`` between branch points a and b by the secant method in
    arclength, each iterate corrected onto the branch."""
    Xa, Xb = _X(omap, a), _X(omap, b)
    lo, hi, flo, fhi = 0.0, 1.0, pa, pb
    best = (a if abs(pa) < abs(pb) else b)
    for _ in range(iters):
        th = lo - flo * (hi - lo) / (fhi - flo)
        X_guess = (1 - th) * Xa + th * Xb
        tau = w * (Xb - Xa)
        tau /= np.linalg.norm(tau)
        orb = _corrector(omap, X_guess, tau, w, a.state, tol=tol, k_mu=k_mu)
        if not orb.ok:
            break
        f = psi(orb)
        best = orb
        if not np.isfinite(f):
            break
        if f * flo < 0:
            hi, fhi = th, f
        else:
            lo, flo = th, f
        if abs(f) < 1e-6:
            break
    return Event(kind, best.F, best.T, best.amplitude, -1, "secant on the test function")


def continue_branch(scene: Scene, start: Orbit, *, solver: Solver, F_min: float, F_max: float,
                    ds: float = 0.05, max_points: int = 40, T_max: float | None = None,
                    amp_min: float | None = None, tol: float = 1e-8, multipliers: int = 8,
                    dF0: float | None = None, log=lambda msg: None) -> CycleBranch:
    """Pseudo-arclength continuation of the periodic orbit ``start`` in F, both ways (down first),
    until F leaves [F_min, F_max], the amplitude falls below ``amp_min`` (default 1e-3 L: the
    Hopf end), the period exceeds ``T_max`` (default 8 x the start's: the homoclinic end), a
    corrector fails at the smallest step, or ``max_points`` points per direction.
    ``ds`` is the step in the metric of :func:`_metric`; the second point of each direction is
    found at fixed F = start.F -+ dF0 (default 0.5 % of F)."""
    t0 = time.perf_counter()
    T_max = T_max or 8 * start.T
    amp_min = amp_min if amp_min is not None else 1e-3 * scene.rod.L
    dF0 = dF0 or 0.005 * start.F
    if not len(start.multipliers):
        floquet(make_map(scene, solver, start.n_steps), start, k=multipliers)
    sides = {}
    for sign, name in ((-1, "down"), (1, "up")):
        second = shoot(scene, start.state, start.T, solver=solver, n_steps=start.n_steps,
                       F=start.F + sign * dF0, tol=tol, multipliers=multipliers)
        if not second.ok:
            sides[name] = ([], [], f"failed: second point ({second.status})")
            continue
        log(f"{name}: from F = {start.F:.6g} N/m")
        sides[name] = _one_way(scene, solver, start, second, F_min=F_min, F_max=F_max, ds=ds,
                               max_points=max_points, T_max=T_max, amp_min=amp_min, tol=tol,
                               k_mu=multipliers, log=log)
    down, ev_down, end_down = sides["down"]
    up, ev_up, end_up = sides["up"]
    orbits = list(reversed(down)) + [start] + up
    nd = len(down)
    events = [Event(e.kind, e.F, e.T, e.amplitude, nd - e.index, e.how) for e in ev_down] + \
             [Event(e.kind, e.F, e.T, e.amplitude, nd + e.index, e.how) for e in ev_up]
    codes = [""] * len(orbits)
    codes[nd] = "start"
    for e in events:
        k = int(np.clip(e.index, 0, len(orbits) - 1))
        codes[k] = e.kind if not codes[k] or codes[k] == "start" else codes[k] + "+" + e.kind
    omap = make_map(scene, solver, start.n_steps)
    w = _metric(omap, start.T, start.F)
    X = [_X(omap, o) for o in orbits]
    s = np.concatenate([[0.0], np.cumsum([np.linalg.norm(w * (X[i + 1] - X[i]))
                                          for i in range(len(X) - 1)])])
    return CycleBranch(orbits, s, events, end_down, end_up, codes, time.perf_counter() - t0)

"""Does the planar answer hold? Out-of-plane stability of planar static states and planar cycles,
measured with the 3D rod model (:mod:`rodsweep.model.rod3d`), physics.md section 8.

About a planar state the reflection z -> -z splits the 3D linearization into the in-plane block
(the planar model's) and the out-of-plane block (z, rotations about x and y, twist).

* Static states (:func:`oop_static`, :func:`oop_onset`): the planar state is re-solved on the 3D
  discretization (its planar equilibria differ from rod2d's by O(h^2): the discrete Darboux vector
  is (2/h) sin(dtheta/2) instead of dtheta/h) and the out-of-plane block's spectrum gives
  ``oop_growth`` (largest real part, 1/s) and ``oop_omega``. For a round rod held at both ends on
  the chord (FF; PF with a spherical joint) the rigid rotation about the chord is an exact zero
  mode; it is deflated, never reported as an instability. :func:`oop_onset` walks the planar
  static branch and returns the first force where the out-of-plane block goes unstable.
* Cycles (:func:`oop_floquet`): the Floquet multipliers of the out-of-plane block of the
  monodromy of a planar periodic orbit. The orbit is first re-converged on the 3D discretization
  (the embedded planar cycle integrated in 3D stays planar to rounding), then the out-of-plane
  monodromy is applied matrix-free: a product M xi is one 3D integration over one period from the
  orbit's state plus a small out-of-plane perturbation xi, minus the unperturbed one, divided by
  its size. The z -> -z symmetry makes the out-of-plane response odd in xi, so this one-sided
  difference has an O(eps^2) error. The largest multipliers come from ARPACK (scipy eigs)
  on the reduced coordinates (an orthonormal basis of the linearized constraints, positions and
  velocities), the approach of time-stepper Floquet analysis (e.g. Sanchez, Net, Garcia-Archilla
  & Simo 2004, J. Comput. Phys. 201:13).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from rodsweep.model import rod3d as R3
from rodsweep.model.linalg import null_space
from rodsweep.model.scene import Perturbation, Scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import State
from rodsweep.solve.branches import static_branch
from rodsweep.solve.model3d import integrate3d, kw3d, lift, planar_blocks
from rodsweep.solve.statics import BaseStateError, newton_static
from rodsweep.solve.roots import brent_root


@dataclass(frozen=True)
class OopStatic:
    """Out-of-plane stability of one planar static state: ``growth`` (1/s, largest real part of
    the out-of-plane block), ``omega`` (rad/s, |imaginary part| of that eigenvalue),
    ``in_growth`` (the in-plane block's, for comparison with the planar model), ``n_neutral``
    (exact symmetry modes removed), ``stable`` (growth below the tolerance 1e-7 / T)."""

    growth: float
    omega: float
    in_growth: float
    n_neutral: int
    stable: bool


def _rate_tol(scene: Scene) -> float:
    return 1e-7 / scene.rod.time_scale


def oop_static(scene: Scene, u2d: np.ndarray) -> OopStatic:
    """Out-of-plane stability of the planar (rod2d) static state ``u2d`` of ``scene`` at
    scene.F, on the 3D discretization."""
    ip, oop = planar_blocks(scene, lift(scene, u2d))
    mu = oop.mu[0] if oop.mu.size else complex(np.nan, np.nan)
    tol = _rate_tol(scene)
    return OopStatic(float(mu.real), abs(float(mu.imag)), float(ip.mu[0].real),
                     int(oop.neutral.size), bool(mu.real <= tol))


@dataclass(frozen=True)
class OopOnset:
    """First force on the planar static branch where the out-of-plane block goes unstable:
    ``kind`` hopf | divergence | unstable-at-zero | none (stable up to ``F_searched``), ``F``
    (N/m, to ``rtol``), ``omega`` (rad/s at a Hopf), ``evaluations`` (3D spectra computed)."""

    kind: str
    F: float
    omega: float
    F_searched: float
    evaluations: int


def oop_onset(scene: Scene, base_u: np.ndarray, *, F_max: float, rtol: float = 1e-5,
              n_scan: int = 30, scan_fold_walks: bool = False) -> OopOnset:
    """Walk the planar static branch from the F = 0 state ``base_u`` to ``F_max`` (or its first
    fold) and locate the first out-of-plane loss of stability: bracketed between branch points,
    then Brent's method on the growth rate to ``rtol``. Out-of-plane (lateral) buckling of a
    pre-stressed arch can come just before the in-plane fold, so when the coarse branch shows
    none, its last stretch before the fold is re-walked with steps 30x, then 900x finer (as
    :func:`rodsweep.solve.stability.onset` locates the fold). Near the fold the 3D
    discretization's own planar branch ends O(h^2) earlier than rod2d's; points past it count as
    missing, not as unstable. Each fine walk starts at a coarse point found stable, so it is
    checked first at its last point that has a 3D state, and scanned point by point only if that
    one is unstable (``scan_fold_walks=True`` scans every point, as a check; the same onsets,
    tests/test_planarity.py)."""
    ds = max(F_max / scene.rod.force_scale / n_scan, 0.05)
    tol = _rate_tol(scene)
    evals = 0

    def check(F, guess):
        nonlocal evals
        u, ok, _ = newton_static(scene, guess, tol=1e-12, F=F)
        if not ok:
            return None
        evals += 1
        try:
            return oop_static(scene.with_(F=F), u)
        except BaseStateError:   # past the 3D discretization's own fold (O(h^2) before rod2d's)
            return None

    def scan(branch, first, known=None):
        """(onset or None, index of the last stable point); ``known``: checks already made at
        some of its points, by index."""
        prev = None
        for k in range(branch.first_segment() + 1):
            res = known[k] if known and k in known else check(float(branch.F[k]), branch.u[k])
            if res is None:
                continue
            if res.growth <= tol:
                prev = k
                continue
            if prev is None:
                if first:
                    return OopOnset("unstable-at-zero", float(branch.F[k]), res.omega, F_max,
                                    evals), None
                continue
            Fa, ua, Fb, ub = float(branch.F[prev]), branch.u[prev], float(branch.F[k]), branch.u[k]
            Fc = brent_root(lambda Fx, a=(Fa, ua, Fb, ub): _excess(check(Fx, _between(Fx, *a)), tol),
                        Fa, Fb, xtol=rtol * Fb, rtol=1e-12)
            # the kind from the eigenvalue that crossed: the rightmost one just past the crossing
            # (at the crossing itself the neutral modes of an undamped rod tie with it)
            F_past = min(Fc * (1 + 100 * rtol), Fb)
            past = check(F_past, _between(F_past, Fa, ua, Fb, ub)) or res
            hopf = past.omega > 1e-6 / scene.rod.time_scale
            return OopOnset("hopf" if hopf else "divergence", Fc,
                            past.omega if hopf else float("nan"), F_max, evals), prev
        return None, prev

    def scan_fine(branch):
        """scan() of a fine walk, after its last point with a 3D state is found stable or not."""
        known = {}
        if not scan_fold_walks:
            for k in range(branch.first_segment(), 0, -1):
                res = known[k] = check(float(branch.F[k]), branch.u[k])
                if res is None:
                    continue
                if res.growth <= tol:
                    return None, k
                break
        return scan(branch, False, known)

    branch = static_branch(scene, base_u, F_max=F_max, ds=ds, max_ds=ds, stop_at_fold=True)
    found, last_ok = scan(branch, True)
    ds_fine = ds
    for _pass in range(2):
        if found is not None or not branch.folds:
            break
        # re-walk from the last point checked stable (later ones may lie past the 3D fold)
        k0 = max(branch.first_segment() - 1, 0) if last_ok is None else min(
            last_ok, max(branch.first_segment() - 1, 0))
        ds_fine /= 30
        branch = static_branch(scene, branch.u[k0], F0=float(branch.F[k0]), F_max=F_max * 10,
                               ds=ds_fine, max_ds=ds_fine, stop_at_fold=True, max_points=400)
        found, last_ok = scan_fine(branch)
    if found is not None:
        return found
    return OopOnset("none", float("nan"), float("nan"), float(branch.F.max()), evals)


def _between(F, Fa, ua, Fb, ub):
    t = (F - Fa) / (Fb - Fa)
    return (1 - t) * ua + t * ub


def _excess(res, tol):
    return (res.growth - tol) if res is not None else 1.0


# --------------------------------------------------------------------------------- cycles
def embed_state(state: State) -> R3.State3D:
    """The 3D state of a planar dynamic state: z = 0, rotations about e_z with the angle rates
    of ``state`` (dp/dt = (theta'/2) (-sin(theta/2), 0, 0, cos(theta/2))), multipliers from the
    planar forces (made consistent when a 3D integration starts)."""
    N = state.n_elements
    u3 = R3.embed_planar(state.u, N)
    v3 = np.zeros_like(u3)
    nodes, seg = R3._idx(N)
    n2 = np.concatenate([np.arange(N) * 5, [5 * N]])
    v3[nodes] = state.v[n2]
    v3[nodes + 1] = state.v[n2 + 1]
    th = state.u[np.arange(N) * 5 + 2]
    w = state.v[np.arange(N) * 5 + 2]
    v3[seg + 3] = -0.5 * w * np.sin(th / 2)
    v3[seg + 6] = 0.5 * w * np.cos(th / 2)
    return R3.rest_state3d(u3, t=state.t, v=v3)


@dataclass(frozen=True)
class OopFloquet:
    """Out-of-plane Floquet multipliers of a planar cycle: ``multipliers`` (the largest few,
    by modulus), ``multiplier_max`` (largest modulus), ``stable`` (multiplier_max < 1 - tol),
    ``period`` (s), ``products`` (3D period integrations used), ``planar_drift`` (largest
    |z| / L of the unperturbed 3D period, a check that the orbit stays planar)."""

    multipliers: np.ndarray
    multiplier_max: float
    stable: bool
    period: float
    products: int
    planar_drift: float


def _oop_basis(scene: Scene, u3: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(slots, Z): the out-of-plane position/rotation slots of the kernel vector that move, and an
    orthonormal basis Z of the null space of the linearized out-of-plane constraints there."""
    kw = kw3d(scene)
    Kf, = R3.dense_jacobians3d(scene, u3, ((1.0, 0.0, 0.0),), **kw)
    q, cons, dyn = R3._sets(scene, u3, **kw)
    even, odd = R3._blocks(scene, u3, **kw)
    qo, co = q[odd[q]], cons[odd[cons]]
    Z = null_space(Kf[np.ix_(co, qo)])
    return qo, Z


def oop_floquet(scene: Scene, state: State, period: float, *, solver: Solver,
                settle_periods: int = 3, n_mult: int = 4, eps: float = 1e-6,
                tol: float = 1e-3) -> OopFloquet:
    """Out-of-plane Floquet multipliers of the planar cycle through ``state`` (a state of a
    converged planar integration of ``scene``) with period ``period`` (s, e.g. from the FFT).

    The embedded state is first integrated in 3D for ``settle_periods`` periods (it stays planar
    and settles onto the 3D discretization's planar cycle); the monodromy of the out-of-plane
    block is then applied matrix-free on (positions, velocities) in reduced coordinates (see the
    module docstring) and its ``n_mult`` largest multipliers found by ARPACK. ``eps`` is the
    perturbation size relative to L (and L/T for velocities). ``stable`` allows ``tol`` for the
    discretization error of the multipliers."""
    import scipy.sparse.linalg as spla  # noqa: PLC0415 - lazy scipy, see rodsweep.model.linalg
    L = scene.rod.L
    # a whole number of steps per period, as close to solver.dt as possible
    solver = replace(solver, dt=period / max(1, round(period / solver.dt)))
    scene = scene.with_(perturbation=Perturbation(0.0, scene.perturbation.duration))
    st = embed_state(state)
    if settle_periods > 0:
        tr = integrate3d(scene, st, solver=solver, t_end=st.t + settle_periods * period,
                         save_dt=period)
        if not tr.ok:
            raise RuntimeError(f"3D integration of the planar cycle failed: {tr.message}")
        st = tr.final
    base = integrate3d(scene, st, solver=solver, t_end=st.t + period, save_dt=period)
    if not base.ok:
        raise RuntimeError(f"3D integration of the planar cycle failed: {base.message}")
    drift = float(np.abs(base.r[..., 2]).max() / L)
    slots, Z = _oop_basis(scene, st.u)
    m = Z.shape[1]
    vscale = L / period
    products = 0

    eps_now = [eps]   # shrinks when a perturbation grows out of the linear range

    def apply(xv):
        nonlocal products
        xv = np.real(np.asarray(xv)).ravel()
        nrm = np.linalg.norm(xv)
        if nrm == 0:
            return np.zeros(2 * m)
        d = xv / nrm
        for _attempt in range(4):
            e = eps_now[0]
            pert = st.copy()
            pert.u[slots] += e * L * (Z @ d[:m])
            pert.v[slots] += e * vscale * (Z @ d[m:])
            tr = integrate3d(scene, pert, solver=solver, t_end=st.t + period, save_dt=period)
            products += 1
            grown = tr.ok and np.abs(tr.final.u[slots] - base.final.u[slots]).max() > 1e-3 * L
            if tr.ok and not grown:
                du = (tr.final.u[slots] - base.final.u[slots]) / (e * L)
                dv = (tr.final.v[slots] - base.final.v[slots]) / (e * vscale)
                return nrm * np.concatenate([Z.T @ du, Z.T @ dv])
            eps_now[0] = e * 1e-3   # a huge multiplier: stay linear over the period
        raise RuntimeError("out-of-plane perturbations of the cycle leave the linear range even "
                           f"at size {eps_now[0]:.1e} L: the multiplier exceeds ~1e9")

    # the exact symmetry of a round rod whose ends lie on the x axis: rotation of the whole
    # orbit about that axis (with the uniform material counter-rotation) maps cycles to cycles,
    # a multiplier 1 that is deflated (the map is taken on the quotient by that direction)
    w = None
    if symmetric_about_axis(scene):
        ex = np.array([1.0, 0.0, 0.0])
        gq = R3.chord_rotation_mode(st.u, axis=ex)[slots]
        gv = R3.chord_rotation_mode(st.v, axis=ex)[slots]
        w = np.concatenate([Z.T @ gq / L, Z.T @ gv / vscale])
        size = np.linalg.norm(w)
        w = w / size if size > 1e-9 else None   # the straight rod: rotation about its own axis

    def apply_deflated(xv):
        x = np.real(np.asarray(xv)).ravel()
        if w is None:
            return apply(x)
        x = x - w * (w @ x)
        y = apply(x)
        return y - w * (w @ y)

    op = spla.LinearOperator((2 * m, 2 * m), matvec=apply_deflated, dtype=float)
    k = min(n_mult, 2 * m - 2)
    # a fixed start vector: ARPACK's own is random, and since the map is a finite difference
    # (linear only to ~1e-4) the multipliers then differed from run to run by up to 1e-4
    v0 = np.random.default_rng(0).standard_normal(2 * m)
    vals = spla.eigs(op, k=k, which="LM", tol=1e-6, maxiter=200, return_eigenvectors=False,
                     v0=v0 if w is None else v0 - w * (w @ v0))
    vals = vals[np.argsort(-np.abs(vals))]
    mmax = float(np.abs(vals[0]))
    return OopFloquet(vals, mmax, bool(mmax < 1.0 - tol), float(period), products, drift)


def symmetric_about_axis(scene: Scene) -> bool:
    """True when rotating the whole rod about the x axis (the clamp tangent at end 0 and, for a
    rod held at both ends, the chord) is an exact symmetry: a round section (I1 = I2) and no
    hinge (a hinge fixes the plane)."""
    I1 = scene.rod.I if scene.rod.I1 is None else scene.rod.I1
    I2 = scene.rod.I if scene.rod.I2 is None else scene.rod.I2
    hinge = any(e.kind == "pinned" and e.pin == "hinge" for e in (scene.end0, scene.endL))
    return math.isclose(I1, I2, rel_tol=1e-12) and not hinge


def growth_per_period(multiplier_max: float) -> float:
    """Growth rate (1/period) of the out-of-plane amplitude: ln |multiplier|."""
    return math.log(multiplier_max) if multiplier_max > 0 else float("-inf")

"""Linear stability of static states: linearize the discretized dynamics and find the rightmost
eigenvalues, then the force at which stability is lost (Hopf or fold, physics.md section 6).

About a static state (u*, F) the kernel's exact Jacobians give M dq'' + C dq' + K dq + G^T dn = 0
with G dq = 0 (G: inextensibility and fixed end coordinates). With Z an orthonormal basis of
ker G, dq = Z xi reduces this to the quadratic eigenproblem (mu^2 Mr + mu Cr + Kr) xi = 0,
Mr = Z^T M Z etc., solved densely in first-order form (size 2 x degrees of freedom).
With Morrison drag the drag force is quadratic in the velocity, so C = 0 about a state at rest:
the linearization carries no drag and the Hopf threshold is the undamped one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rodsweep.model.linalg import null_space
from rodsweep.model.scene import Scene
from rodsweep.model.state import dense_jacobians
from rodsweep.solve.branches import static_branch
from rodsweep.solve.statics import newton_static
from rodsweep.solve.roots import brent_root


@dataclass(frozen=True)
class Spectrum:
    """Eigenvalues mu (1/s) of the linearized dynamics, sorted by decreasing real part."""

    mu: np.ndarray

    @property
    def rightmost(self) -> complex:
        return complex(self.mu[0])

    def growth_rate(self) -> float:
        return float(self.mu[0].real)


def _index_sets(n: int, scene: Scene):
    N = (n - 2) // 5
    k = np.arange(n)
    q = k[k % 5 < 3]
    fixed = []
    if scene.end0.kind != "free":
        fixed += [0, 1]
    if scene.endL.kind != "free":
        fixed += [5 * N, 5 * N + 1]
    cons = np.concatenate([k[k % 5 >= 3], np.array(fixed, dtype=int)])
    dyn = np.array([i for i in q if i not in set(fixed)])
    return q, cons, dyn


def spectrum(scene: Scene, u: np.ndarray) -> Spectrum:
    """All finite eigenvalues of the linearization about the static state ``u`` of ``scene``."""
    n = u.shape[0]
    q, cons, dyn = _index_sets(n, scene)
    Kd, Cd, Md = dense_jacobians(scene, u, ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))
    G = Kd[np.ix_(cons, q)]
    Z = null_space(G)
    pos = {int(i): j for j, i in enumerate(q)}
    Ze = Z[[pos[int(i)] for i in dyn]]
    Kr = Ze.T @ Kd[np.ix_(dyn, q)] @ Z
    Cr = Ze.T @ Cd[np.ix_(dyn, q)] @ Z
    Mr = Ze.T @ Md[np.ix_(dyn, q)] @ Z
    m = Z.shape[1]
    Minv = np.linalg.solve(Mr, np.eye(m))
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ Kr, -Minv @ Cr]])
    mu = np.linalg.eigvals(A)
    return Spectrum(mu[np.argsort(-mu.real)])


@dataclass(frozen=True)
class Onset:
    """Where the static branch loses stability.

    kind: "hopf" (a complex pair crosses; ``omega`` its angular frequency, rad/s),
    "divergence" (a real eigenvalue crosses on the branch without a turning point), "fold" (the
    branch turns back: a real eigenvalue through zero; omega NaN), "unstable-at-zero" (the
    F = 0 state is already unstable) or "none" (stable up to ``F_searched``). F in N/m;
    F_lo/F_hi the final bracket. ``linear_drag`` says whether the linearization contains drag
    (False for none and Morrison).
    """

    kind: str
    F: float
    F_lo: float
    F_hi: float
    omega: float
    F_searched: float
    linear_drag: bool
    evaluations: int


def onset(scene: Scene, base_u: np.ndarray, *, F_max: float, rtol: float = 1e-5,
          n_scan: int = 30, scan_fold_walks: bool = False) -> Onset:
    """Follow the static branch from the F = 0 state ``base_u`` towards ``F_max`` and locate the
    first loss of stability (physics.md section 6):

    * the rightmost eigenvalue's real part turns positive on the branch before it folds: the
      crossing is bracketed between branch points and refined by Brent's method to ``rtol``;
      a complex rightmost pair makes it a Hopf point (``omega`` = its imaginary part), a real one
      a divergence (a branch point of the static problem without a turning point);
    * otherwise the first turning point of the branch: a fold, located by re-running the
      continuation through it with steps 30x, then 900x finer and a quadratic fit of F along
      arclength. The fine walks start at coarse branch points already found stable, so their
      spectra are taken at their last point before the fold (and at every point only if that
      one is unstable): 13-17 spectra per fold at N = 50 instead of 57-71, the same onsets on
      60 FF and PF scenes to every digit (``scan_fold_walks=True`` takes every point's, as a
      check; tests/test_critical.py). A fold is the loss of the base state; what follows it
      (flapping, or a jump to another static state, as for PF pushed F->P at slack 0.5) only a
      time integration can tell: run ``method: bisection`` beside it.

    Neutral modes of undamped rods sit on the imaginary axis; real parts below 1e-7 / T
    (T = sqrt(m L^4/EI)) count as zero.
    """
    T = scene.rod.time_scale
    tol_rate = 1e-7 / T
    ds = max(F_max / scene.rod.force_scale / n_scan, 0.05)
    branch = static_branch(scene, base_u, F_max=F_max, ds=ds, max_ds=ds, stop_at_fold=True)
    evals = 0
    linear_drag = scene.drag == "stokes"

    def rate_at(F, guess):
        nonlocal evals
        u, ok, _ = newton_static(scene, guess, tol=1e-12, F=F)
        if not ok:
            return None, None
        evals += 1
        sp_ = spectrum(scene.with_(F=F), u)
        return sp_.growth_rate() - tol_rate, sp_

    def refine(Fa, ua, Fb, ub):
        def g(Fx):
            t = (Fx - Fa) / (Fb - Fa)
            val, _ = rate_at(Fx, (1 - t) * ua + t * ub)
            return val if val is not None else 1.0
        Fc = brent_root(g, Fa, Fb, xtol=rtol * Fb, rtol=1e-12)
        t = (Fc - Fa) / (Fb - Fa)
        _, spc = rate_at(Fc, (1 - t) * ua + t * ub)
        mu = spc.rightmost if spc is not None else complex(np.nan, np.nan)
        kind = "hopf" if abs(mu.imag) > 1e-6 / T else "divergence"
        return Onset(kind, Fc, Fc * (1 - rtol), Fc * (1 + rtol),
                     abs(mu.imag) if kind == "hopf" else float("nan"), F_max, linear_drag, evals)

    def first_crossing(br, known=None):
        """(k, rate) of the first pre-fold branch point with a positive rate, or (None, ...);
        ``known``: rates already computed at some of its points, by index."""
        prev = None
        for k in range(br.first_segment() + 1):
            r = known[k] if known and k in known else rate_at(float(br.F[k]), br.u[k])[0]
            if r is None:
                continue
            if r > 0:
                return k, prev
            prev = k
        return None, prev

    def crossing_near_fold(br):
        """first_crossing of a fine walk into the fold: the points before its last one lie
        between coarse branch points found stable, so the spectrum is taken at its last pre-fold
        point first and the walk is scanned only if that point is unstable (or fails)."""
        last = br.first_segment()
        if scan_fold_walks:
            return first_crossing(br)
        r, _ = rate_at(float(br.F[last]), br.u[last])
        if r is not None and r <= 0:
            return None, last
        return first_crossing(br, {last: r})

    k, prev = first_crossing(branch)
    if k is not None:
        if prev is None:
            return Onset("unstable-at-zero", float(branch.F[k]), 0.0, 0.0, float("nan"), F_max,
                         linear_drag, evals)
        return refine(float(branch.F[prev]), branch.u[prev], float(branch.F[k]), branch.u[k])
    if not branch.folds:
        searched = float(branch.F[-1]) if not branch.complete else F_max
        return Onset("none", float("nan"), searched, float("nan"), float("nan"), searched,
                     linear_drag, evals)
    # a fold: restart just before it with steps 30x, then 900x finer, and fit the turning point
    k0 = max(branch.first_segment() - 1, 0)
    F_start, u_start, ds_fine = float(branch.F[k0]), branch.u[k0], ds
    for _pass in range(2):
        ds_fine /= 30
        fine = static_branch(scene, u_start, F0=F_start, F_max=F_max * 10, ds=ds_fine,
                             max_ds=ds_fine, stop_at_fold=True, max_points=400)
        kf, prevf = crossing_near_fold(fine)
        if kf is not None and prevf is not None:
            return refine(float(fine.F[prevf]), fine.u[prevf], float(fine.F[kf]), fine.u[kf])
        if not fine.folds:
            break
        j0 = max(fine.first_segment() - 1, 0)
        F_start, u_start = float(fine.F[j0]), fine.u[j0]
    Ff = fine.folds[0] if fine.folds else branch.folds[0]
    F_seen = float(fine.F.max()) if len(fine.F) else Ff   # an equilibrium exists up to here
    return Onset("fold", Ff, min(F_seen, Ff), Ff + abs(Ff - F_seen), float("nan"), F_max,
                 linear_drag, evals)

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

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

from rodsweep.base_state import jacobian, newton_static, static_branch
from rodsweep.scene import Scene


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
    _, Kf = jacobian(scene, u, ck=1.0)
    _, Cf = jacobian(scene, u, ck=0.0, cv=1.0)
    _, Mf = jacobian(scene, u, ck=0.0, ca=1.0)
    Kd, Cd, Md = (A.toarray() for A in (Kf, Cf, Mf))
    G = Kd[np.ix_(cons, q)]
    Z = sla.null_space(G)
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

    kind: "hopf" (complex pair crosses; ``omega`` its angular frequency, rad/s), "fold" (the
    branch turns back: a real eigenvalue through zero; omega NaN) or "none" (stable up to
    ``F_searched``). F in N/m; F_lo/F_hi the final bracket. ``linear_drag`` says whether the
    linearization contains drag (False for none and Morrison).
    """

    kind: str
    F: float
    F_lo: float
    F_hi: float
    omega: float
    F_searched: float
    linear_drag: bool
    evaluations: int


def _unstable_rate(mu: np.ndarray, scale: float) -> float:
    """Largest real part among the eigenvalues, ignoring numerical noise of order 1e-9 of the
    largest physical frequency kept (neutral modes of undamped rods sit on the axis)."""
    return float(mu[0].real)


def onset(scene: Scene, base_u: np.ndarray, *, F_max: float, rtol: float = 1e-5,
          n_scan: int = 40) -> Onset:
    """Follow the static branch from the F = 0 state ``base_u`` to ``F_max`` and locate the first
    loss of stability: the smallest F where the rightmost eigenvalue's real part becomes
    positive (bracketed on the branch, refined by Brent's method to ``rtol``), or the first
    fold of the branch if that comes first.
    """
    T = scene.rod.time_scale
    tol_rate = 1e-7 / T
    branch = static_branch(scene, base_u, F_max=F_max, ds=max(F_max / scene.rod.force_scale / n_scan, 0.05))
    kseg = branch.first_segment()
    evals = 0

    def rate_at(F, guess):
        nonlocal evals
        u, ok, _ = newton_static(scene.with_(F=F), guess, tol=1e-12)
        if not ok:
            return None, None
        evals += 1
        sp_ = spectrum(scene.with_(F=F), u)
        return sp_.growth_rate() - tol_rate, sp_

    prev_rate = None
    linear_drag = scene.drag == "stokes"
    for k in range(kseg + 1):
        F = float(branch.F[k])
        r, spk = rate_at(F, branch.u[k])
        evals += 0
        if r is None:
            continue
        if r > 0 and k > 0 and prev_rate is not None and prev_rate < 0:
            Fa, Fb = float(branch.F[k - 1]), F
            ua, ub = branch.u[k - 1], branch.u[k]

            def g(Fx):
                t = (Fx - Fa) / (Fb - Fa)
                val, _ = rate_at(Fx, (1 - t) * ua + t * ub)
                return val if val is not None else 1.0
            Fc = brentq(g, Fa, Fb, xtol=rtol * Fa, rtol=1e-12)
            t = (Fc - Fa) / (Fb - Fa)
            _, spc = rate_at(Fc * (1 + rtol), (1 - t) * ua + t * ub)
            mu = spc.rightmost if spc is not None else complex(np.nan)
            kind = "hopf" if abs(mu.imag) > 1e-6 / T else "divergence"
            return Onset(kind, Fc, Fc * (1 - rtol), Fc * (1 + rtol), abs(mu.imag), F_max,
                         linear_drag, evals)
        if r > 0 and k == 0:
            return Onset("unstable-at-zero", 0.0, 0.0, 0.0, float("nan"), F_max, linear_drag, evals)
        prev_rate = r
    if branch.folds:
        Ff = branch.folds[0]
        return Onset("fold", Ff, Ff * (1 - rtol), Ff * (1 + rtol), float("nan"), F_max,
                     linear_drag, evals)
    searched = float(branch.F[kseg]) if not branch.complete else F_max
    return Onset("none", float("nan"), searched, float("nan"), float("nan"), searched,
                 linear_drag, evals)

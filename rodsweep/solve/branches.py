"""Static branches under follower load by pseudo-arclength continuation in F (Keller 1977,
"Numerical solution of bifurcation and nonlinear eigenvalue problems"), which passes turning
points and locates folds; and the static state at a given F on the branch's first segment.
Every corrector is Newton on a bordered sparse Jacobian (:func:`rodsweep.model.state.jacobian`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from rodsweep.model.scene import Scene
from rodsweep.model.state import force_derivative, jacobian
from rodsweep.solve.statics import increment_error, newton_static


@dataclass
class Branch:
    """Static branch under follower load: parameter F (N/m) per point, states ``u`` (one row
    per point), ``folds``: F values where dF/ds changes sign (turning points, located by a
    quadratic fit through the three points around them), ``dF_ds``: the F component of the
    unit tangent at each point (> 0 before the first fold), ``complete``: reached ``F_max``."""

    scene: Scene
    F: np.ndarray
    u: np.ndarray
    dF_ds: np.ndarray
    folds: list
    complete: bool
    message: str = ""

    def first_segment(self) -> int:
        """Index of the last point before the first fold (all points when there is none)."""
        back = np.nonzero(self.dF_ds <= 0)[0]
        return int(back[0]) - 1 if len(back) else len(self.F) - 1


def _weights(scene: Scene, n: int) -> np.ndarray:
    k = np.arange(n) % 5
    L, EI = scene.rod.L, scene.rod.EI
    w = np.where(k < 2, 1.0 / L, np.where(k == 2, 1.0, L**2 / EI))
    return w / math.sqrt(n)


def static_branch(scene: Scene, u0: np.ndarray, *, F_max: float, F0: float = 0.0,
                  ds: float | None = None, max_points: int = 400, tol: float = 1e-10,
                  stop_at_fold: bool = False, max_ds: float = 2.0) -> Branch:
    """Pseudo-arclength continuation of static equilibria in F from (u0, F0) up to F_max.

    Arclength metric: positions / L, angles, forces / (EI/L^2) (RMS over unknowns) and
    F / (EI/L^3). Steps adapt to the Newton iteration count; the branch stops at F_max, when F
    falls back below 0 after a fold, or after ``max_points``.
    """
    Fs = scene.rod.force_scale
    n = u0.shape[0]
    w = _weights(scene, n)
    wF = 1.0 / Fs
    ds = ds or 0.5
    u, ok, _ = newton_static(scene, u0, tol=tol, F=F0)
    if not ok:
        return Branch(scene, np.array([F0]), u[None], np.array([1.0]), [], False,
                      "start point did not converge")
    Fl, Ul = [F0], [u.copy()]
    F = F0
    tau_u, tau_F = np.zeros(n), 1.0 / wF   # initial tangent: increasing F
    tau_u, tau_F = _tangent(scene, u, F, tau_u, tau_F, w, wF)
    Tl = [tau_F]
    folds = []
    message = ""
    while len(Fl) < max_points:
        for _attempt in range(12):
            up, Fp = u + ds * tau_u, F + ds * tau_F
            xu, xF, conv, its = _corrector(scene, up, Fp, tau_u, tau_F, w, wF, tol)
            if conv:
                break
            ds *= 0.5
        else:
            message = f"continuation stalled near F = {F:.6g} N/m"
            break
        new_tu, new_tF = _tangent(scene, xu, xF, tau_u, tau_F, w, wF)
        if new_tF * tau_F < 0 and len(Fl) >= 2:
            folds.append(_fold_location(Fl[-2], Fl[-1], xF))
        u, F, tau_u, tau_F = xu, xF, new_tu, new_tF
        Fl.append(F)
        Ul.append(u.copy())
        Tl.append(tau_F)
        if F >= F_max or F < 0 or (stop_at_fold and folds):
            break
        ds = min(ds * (1.5 if its <= 3 else 1.0 if its <= 6 else 0.5), max_ds)
        if F + ds * tau_F > F_max and tau_F > 0:
            ds = max((F_max - F) / tau_F, 1e-6)
    complete = Fl[-1] >= F_max * (1 - 1e-9)
    return Branch(scene, np.array(Fl), np.array(Ul), np.array(Tl), folds, complete, message)


def _fold_location(F_a, F_b, F_c):
    """Maximum (or minimum) of the parabola through three equally weighted branch samples
    (arclength positions 0, 1, 2 approximated as equispaced)."""
    denom = F_a - 2 * F_b + F_c
    if denom == 0:
        return F_b
    t = 0.5 * (F_a - F_c) / denom
    return F_b - 0.25 * (F_a - F_c) * t


def _bordered(J, RF, tau_u, tau_F, w, wF):
    return sp.bmat([[J, sp.csr_matrix(RF[:, None])],
                    [sp.csr_matrix((tau_u * w**2)[None, :]), np.array([[tau_F * wF**2]])]],
                   format="csc")


def _tangent(scene, u, F, tau_u, tau_F, w, wF):
    _, J = jacobian(scene, u, F=F)
    RF = force_derivative(scene, u)
    A = _bordered(J, RF, tau_u, tau_F, w, wF)
    rhs = np.zeros(u.shape[0] + 1)
    rhs[-1] = 1.0
    x = spla.spsolve(A, rhs)
    nrm = math.sqrt(np.sum((x[:-1] * w) ** 2) + (x[-1] * wF) ** 2)
    return x[:-1] / nrm, x[-1] / nrm


def _corrector(scene, up, Fp, tau_u, tau_F, w, wF, tol, max_it=12):
    u, F = up.copy(), Fp
    RF = None
    for it in range(1, max_it + 1):
        R, J = jacobian(scene, u, F=F)
        RF = force_derivative(scene, u)
        g = np.sum((u - up) * tau_u * w**2) + (F - Fp) * tau_F * wF**2
        A = _bordered(J, RF, tau_u, tau_F, w, wF)
        try:
            dx = spla.spsolve(A, -np.concatenate([R, [g]]))
        except RuntimeError:
            return u, F, False, it
        if not np.all(np.isfinite(dx)):
            return u, F, False, it
        u += dx[:-1]
        F += dx[-1]
        if increment_error(dx[:-1], scene.rod.L) < tol and abs(dx[-1]) < tol * scene.rod.force_scale * 1e3:
            return u, F, True, it
    return u, F, False, max_it


def state_at_force(scene: Scene, base_u: np.ndarray, F: float, *, branch: Branch | None = None,
                   tol: float = 1e-11):
    """Static state at ``F`` on the first segment of the branch through ``base_u`` (F = 0), or
    None when the branch folds back before reaching F. Uses ``branch`` for the initial guess
    when given (else computes it)."""
    if F == 0.0:
        return base_u.copy()
    if branch is None:
        branch = static_branch(scene, base_u, F_max=F, stop_at_fold=True)
    k = branch.first_segment()
    Fb = branch.F[: k + 1]
    if F > Fb[-1] * (1 + 1e-12):
        return None
    j = int(np.clip(np.searchsorted(Fb, F), 1, len(Fb) - 1))
    t = (F - Fb[j - 1]) / (Fb[j] - Fb[j - 1]) if Fb[j] != Fb[j - 1] else 0.0
    guess = (1 - t) * branch.u[j - 1] + t * branch.u[j]
    u, ok, _ = newton_static(scene, guess, tol=tol, F=F)
    return u if ok else None

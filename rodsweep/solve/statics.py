"""Static equilibria on the same discretization as the dynamics: Newton on the kernel's
residual with ``v = acc = 0`` (exact Jacobian from :func:`rodsweep.model.state.static_band`,
including the non-symmetric follower terms, solved by a banded LU), and the pre-stressed
(buckled) base states by continuation in slack from the Euler mode. Branches in F are in
:mod:`rodsweep.solve.branches`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from rodsweep.limits import SLACK_MAX
from rodsweep.model.scene import Scene
from rodsweep.model.kernels import rod2d as K
from rodsweep.model.state import (energies, from_angles, internal_forces, jacobian, kernel_arrays,
                                  layout, n_of, static_band)


class BaseStateError(RuntimeError):
    """A static solve or continuation did not converge."""


def increment_error(du: np.ndarray, L: float) -> float:
    N = (du.shape[0] - 2) // 5
    k = np.arange(du.shape[0]) % 5
    pos = np.abs(du[(k < 2)]).max() / L
    ang = np.abs(du[k == 2]).max() if N else 0.0
    return float(max(pos, ang))


def newton_static(scene: Scene, u0: np.ndarray, *, tol: float = 1e-11, max_it: int = 25,
                  F: float | None = None):
    """Static equilibrium of ``scene`` (force density ``F`` if given) near ``u0``.
    Returns (u, converged, iterations). Each step solves with the banded LU (partial pivoting
    within the band, as LAPACK's gbtrf: ``rod2d.band_factor``, 5-10x cheaper than building and
    factoring a sparse matrix); a singular or non-finite band step is redone by scipy's sparse
    LU (spsolve) of the same Jacobian."""
    u = np.array(u0, dtype=np.float64)
    n = u.shape[0]
    p, c = kernel_arrays(scene, n_of(u))
    if F is not None:
        p[K.P_FS] = scene.sigma * F
    piv = np.empty(n, dtype=np.int64)
    for it in range(1, max_it + 1):
        R, B = static_band(u, p, c)
        du = -R
        banded = K.band_factor(B, piv, n) == K.OK
        if banded:
            K.band_lu_solve(B, piv, du, n)
        if not (banded and np.all(np.isfinite(du))):
            import scipy.sparse.linalg as spla  # noqa: PLC0415 - lazy scipy, see rodsweep.model.linalg

            R, J = jacobian(scene, u, F=F)
            try:
                du = spla.spsolve(J.tocsc(), -R)
            except RuntimeError:
                return u, False, it
        if not np.all(np.isfinite(du)):
            return u, False, it
        u += du
        if increment_error(du, scene.rod.L) < tol:
            return u, True, it
    return u, False, max_it


def mode_angles(kind0: str, kindL: str, N: int) -> np.ndarray:
    """Tangent angle of the first Euler buckling mode at segment midpoints (unnormalized).

    clamped-clamped: w = 1 - cos(2 pi s/L); clamped-pinned: w = sin(k z/L) - (z/L) k cos k with
    z = L - s, tan k = k (k = 4.4934); pinned-pinned: w = sin(pi s/L).
    """
    s = (np.arange(N) + 0.5) / N
    if kind0 == "clamped" and kindL == "clamped":
        return np.sin(2 * np.pi * s)
    if {kind0, kindL} == {"clamped", "pinned"}:
        k = 4.493409457909064
        z = (1.0 - s) if kind0 == "clamped" else s
        th = -(np.cos(k * z) - np.cos(k))
        return th if kind0 == "clamped" else -th
    return np.cos(np.pi * s)


@dataclass
class Equilibrium:
    """A static state and what users read off it (SI units)."""

    scene: Scene
    u: np.ndarray
    iterations: int = 0
    info: dict = field(default_factory=dict)

    @property
    def n_elements(self) -> int:
        return n_of(self.u)

    def summary(self) -> dict:
        """x, y (N+1), theta, tension f3, shear f1 (N), kappa (N-1), reactions, E_B."""
        return describe(self.scene, self.u)


def describe(scene: Scene, u: np.ndarray) -> dict:
    """Shape, internal forces, end reactions and bending energy of configuration ``u``.

    Reactions are the forces (N) and the bending moments EI theta_s (N m) at the two ends;
    R0 = -n_0 - f_0 and RL = n_{N-1} - f_N, where f is the follower load lumped at the end node.
    """
    lay = layout(u)
    N = n_of(u)
    h = scene.rod.L / N
    th, nx, ny = lay["theta"], lay["nx"], lay["ny"]
    EI = scene.rod.EI
    E_B, _ = energies(scene, u)
    tension, shear = internal_forces(u)
    sF = scene.sigma * scene.F
    f0 = -sF * 0.5 * h * np.array([math.cos(th[0]), math.sin(th[0])])
    fL = -sF * 0.5 * h * np.array([math.cos(th[-1]), math.sin(th[-1])])
    M0 = 2 * EI * (th[0] - scene.end0.angle) / h if scene.end0.kind == "clamped" else 0.0
    ML = 2 * EI * (scene.endL.angle - th[-1]) / h if scene.endL.kind == "clamped" else 0.0
    return {
        "x": lay["x"].copy(), "y": lay["y"].copy(), "theta": th.copy(),
        "kappa": np.diff(th) / h,
        "tension": tension, "shear": shear,
        "R0x": -nx[0] - f0[0], "R0y": -ny[0] - f0[1], "M0": M0,
        "RLx": nx[-1] - fL[0], "RLy": ny[-1] - fL[1], "ML": ML,
        "E_B": E_B,
        "max_deflection": float(np.abs(lay["y"]).max()),
    }


def buckled_state(scene: Scene, n_elements: int, *, side: int = 1, max_step: float = 0.02,
                  tol: float = 1e-11) -> Equilibrium:
    """First-mode buckled equilibrium of a rod held at both ends at the scene's slack, with
    ``F = 0``, by continuation in slack from the Euler mode (``side`` = +1: deflection to +y).
    The returned scene is ``scene`` itself (with its own F); only the shape is F = 0.
    Raises BaseStateError when it cannot be built.
    """
    if "free" in (scene.end0.kind, scene.endL.kind):
        raise BaseStateError("a pre-stressed base state needs both ends pinned or clamped "
                             f"(got {scene.end0.kind}-{scene.endL.kind})")
    target = scene.slack
    if not (0.0 <= target < 1.0):
        raise BaseStateError(f"slack must lie in [0, 1) (got {target!r})")
    if target > SLACK_MAX:
        raise BaseStateError(f"slack {target:.3g} is beyond the supported range [0, {SLACK_MAX}]")
    N = int(n_elements)
    L = scene.rod.L
    sc0 = scene.with_(F=0.0)
    phi = mode_angles(scene.end0.kind, scene.endL.kind, N)
    s_first = min(target, 0.002)
    if s_first == 0.0:
        return Equilibrium(scene, from_angles(sc0, np.zeros(N)), 0, {"slack": 0.0})
    amp = side * math.sqrt(2.0 * s_first / np.mean(phi**2))
    P_euler = {"clamped": 4 * math.pi**2, "pinned": math.pi**2}[
        "clamped" if scene.end0.kind == scene.endL.kind == "clamped" else "pinned"]
    if {scene.end0.kind, scene.endL.kind} == {"clamped", "pinned"}:
        P_euler = 4.493409457909064**2
    u = from_angles(sc0, amp * phi)
    u[3:5 * N:5] = -P_euler * scene.rod.EI / L**2

    gap = math.hypot(scene.endL.x - scene.end0.x, scene.endL.y - scene.end0.y)
    ex, ey = ((scene.endL.x - scene.end0.x) / gap, (scene.endL.y - scene.end0.y) / gap) \
        if gap > 0 else (1.0, 0.0)

    def at(slack):   # the same scene with end L moved along the end-to-end line
        endL = replace(scene.endL, x=scene.end0.x + L * (1 - slack) * ex,
                       y=scene.end0.y + L * (1 - slack) * ey)
        return sc0.with_(endL=endL)

    slacks = [s_first]
    while slacks[-1] < target - 1e-15:
        slacks.append(min(target, slacks[-1] + max_step))
    prev = None
    its = 0
    for k, s in enumerate(slacks):
        guess = u if prev is None or k < 2 else u + (u - prev) * (s - slacks[k - 1]) / (slacks[k - 1] - slacks[k - 2])
        new, ok, it = newton_static(at(s), guess, tol=tol)
        its += it
        if not ok:
            raise BaseStateError(f"buckled state did not converge at slack {s:.4g}")
        prev, u = u, new
    return Equilibrium(scene, u, its, {"slack": target})


def base_state(scene: Scene, n_elements: int, *, side: int = 1) -> Equilibrium:
    """The F = 0 base state: buckled for rods held at both ends, straight along the clamp
    direction of end 0 otherwise (the paper's scenes clamp end 0)."""
    if "free" not in (scene.end0.kind, scene.endL.kind):
        return buckled_state(scene, n_elements, side=side)
    if scene.end0.kind == "free":
        raise BaseStateError("rodsweep builds rods from end 0: hold end 0 and free end L")
    u, ok, it = newton_static(scene.with_(F=0.0),
                              from_angles(scene, np.full(int(n_elements), scene.end0.angle)))
    if not ok:
        raise BaseStateError("straight base state did not converge")
    return Equilibrium(scene, u, it, {"slack": float("nan")})

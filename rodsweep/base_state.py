"""Static equilibria on the same discretization as the dynamics: pre-stressed (buckled) base
states by continuation in slack, and static branches under follower load by pseudo-arclength
continuation in F (Keller 1977), which passes turning points and locates folds.

Every solve is Newton on the kernel's residual with ``v = acc = 0``; the Jacobian comes from
:func:`rodsweep.model.kernels.rod2d.assemble` (exact, including the non-symmetric follower terms)
and is solved as a sparse matrix (bordered for arclength continuation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from rodsweep.model.kernels import rod2d as K
from rodsweep.integrate import from_angles, layout
from rodsweep.model.scene import Scene

_NO_PULSE = 1e300   # a time after any perturbation pulse


class BaseStateError(RuntimeError):
    """A static solve or continuation did not converge."""


def jacobian(scene: Scene, u: np.ndarray, v=None, acc=None, *, ck=1.0, cv=0.0, ca=0.0, F=None):
    """Residual R (n,) and sparse Jacobian ck dR/du + cv dR/dv + ca dR/dacc (CSR, n x n).
    ``F`` overrides the scene's force density (any sign: continuation may step below 0)."""
    n = u.shape[0]
    N = (n - 2) // 5
    p, c = scene.kernel_arrays(N)
    if F is not None:
        p[K.P_FS] = scene.sigma * F
    z = np.zeros(n)
    R = np.empty(n)
    B = np.empty((n, K.BW))
    K.assemble(u, z if v is None else v, z if acc is None else acc, _NO_PULSE, p, c,
               ck, cv, ca, 0, R, B)
    rows = np.repeat(np.arange(n), K.BW)
    cols = rows + np.tile(np.arange(K.BW) - K.KL, n)
    vals = B.ravel()
    keep = (cols >= 0) & (cols < n) & (vals != 0.0)
    return R, sp.csr_matrix((vals[keep], (rows[keep], cols[keep])), shape=(n, n))


def force_derivative(scene: Scene, u: np.ndarray) -> np.ndarray:
    """dR/dF at fixed u (the residual is affine in F)."""
    r1, _ = jacobian(scene, u, F=1.0)
    r0, _ = jacobian(scene, u, F=0.0)
    return r1 - r0


def _increment_error(du: np.ndarray, L: float) -> float:
    N = (du.shape[0] - 2) // 5
    k = np.arange(du.shape[0]) % 5
    pos = np.abs(du[(k < 2)]).max() / L
    ang = np.abs(du[k == 2]).max() if N else 0.0
    return float(max(pos, ang))


def newton_static(scene: Scene, u0: np.ndarray, *, tol: float = 1e-11, max_it: int = 25,
                  F: float | None = None):
    """Static equilibrium of ``scene`` (force density ``F`` if given) near ``u0``.
    Returns (u, converged, iterations)."""
    u = np.array(u0, dtype=np.float64)
    for it in range(1, max_it + 1):
        R, J = jacobian(scene, u, F=F)
        try:
            du = spla.spsolve(J.tocsc(), -R)
        except RuntimeError:
            return u, False, it
        if not np.all(np.isfinite(du)):
            return u, False, it
        u += du
        if _increment_error(du, scene.rod.L) < tol:
            return u, True, it
    return u, False, max_it


# ---------------------------------------------------------------- buckled states by slack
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
        return (self.u.shape[0] - 2) // 5

    def summary(self) -> dict:
        """x, y (N+1), theta, tension f3, shear f1 (N), kappa (N-1), reactions, E_B."""
        return describe(self.scene, self.u)


def describe(scene: Scene, u: np.ndarray) -> dict:
    """Shape, internal forces, end reactions and bending energy of configuration ``u``.

    Reactions are the forces (N) and the bending moments EI theta_s (N m) at the two ends;
    R0 = -n_0 - f_0 and RL = n_{N-1} - f_N, where f is the follower load lumped at the end node.
    """
    lay = layout(u)
    N = len(lay["theta"])
    h = scene.rod.L / N
    th, nx, ny = lay["theta"], lay["nx"], lay["ny"]
    EI = scene.rod.EI
    p, c = scene.kernel_arrays(N)
    e = np.empty(2)
    K.energies(u, np.zeros_like(u), p, c, e)
    sF = scene.sigma * scene.F
    f0 = -sF * 0.5 * h * np.array([math.cos(th[0]), math.sin(th[0])])
    fL = -sF * 0.5 * h * np.array([math.cos(th[-1]), math.sin(th[-1])])
    M0 = 2 * EI * (th[0] - scene.end0.angle) / h if scene.end0.kind == "clamped" else 0.0
    ML = 2 * EI * (scene.endL.angle - th[-1]) / h if scene.endL.kind == "clamped" else 0.0
    return {
        "x": lay["x"].copy(), "y": lay["y"].copy(), "theta": th.copy(),
        "kappa": np.diff(th) / h,
        "tension": nx * np.cos(th) + ny * np.sin(th),
        "shear": -nx * np.sin(th) + ny * np.cos(th),
        "R0x": -nx[0] - f0[0], "R0y": -ny[0] - f0[1], "M0": M0,
        "RLx": nx[-1] - fL[0], "RLy": ny[-1] - fL[1], "ML": ML,
        "E_B": float(e[0]),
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
    if target > 0.6:
        raise BaseStateError(f"slack {target:.3g} is beyond the supported range [0, 0.6]")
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


# ---------------------------------------------------------------- branch in F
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
        if _increment_error(dx[:-1], scene.rod.L) < tol and abs(dx[-1]) < tol * scene.rod.force_scale * 1e3:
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


COLUMNS = (
    ("E_B", "f8", "J", "bending energy of the base state"),
    ("P_norm", "f8", "1", "axial end load -R_Lx L^2 / EI (compression > 0)"),
    ("max_deflection", "f8", "m", "largest |y| of the centerline"),
    ("R0x", "f8", "N", "force of the support on the rod at s = 0, x"),
    ("R0y", "f8", "N", "force of the support on the rod at s = 0, y"),
    ("M0", "f8", "N m", "bending moment EI theta_s at s = 0"),
    ("RLx", "f8", "N", "force of the support on the rod at s = L, x"),
    ("RLy", "f8", "N", "force of the support on the rod at s = L, y"),
    ("ML", "f8", "N m", "bending moment EI theta_s at s = L"),
    ("fold_F", "f8", "N/m", "first fold of the static branch below the point's F (NaN: none)"),
    ("growth_rate", "f8", "1/s", "largest real part of the linearized eigenvalues"),
    ("stability", "str", "", "stable | neutral (undamped, on the imaginary axis) | unstable"),
)


def run_point(point: dict, settings: dict) -> dict:
    """One row of the ``basestate`` study: the F = 0 base state at the point's slack, continued
    in F to the point's F when F > 0. Arrays: s, x, y, theta, kappa, tension, shear."""
    from rodsweep.integrate import solver_from_settings
    from rodsweep.model.scene import scene_from_point
    scene = scene_from_point(point, settings)
    N = solver_from_settings(settings).n_elements
    eq = base_state(scene, N)
    u, fold = eq.u, float("nan")
    if scene.F > 0:
        br = static_branch(scene, eq.u, F_max=scene.F, stop_at_fold=True)
        fold = br.folds[0] if br.folds else float("nan")
        u = state_at_force(scene, eq.u, scene.F, branch=br)
        if u is None:
            raise BaseStateError(f"no static state at F = {scene.F:g} N/m: the branch folds at "
                                 f"F = {fold:.6g} N/m")
    d = describe(scene, u)
    row = {k: d[k] for k in ("E_B", "max_deflection", "R0x", "R0y", "M0", "RLx", "RLy", "ML")}
    row["P_norm"] = -d["RLx"] * scene.rod.L**2 / scene.rod.EI
    row["fold_F"] = fold
    from rodsweep.stability import spectrum
    rate = spectrum(scene, u).growth_rate()
    tol = 1e-7 / scene.rod.time_scale
    row["growth_rate"] = rate
    row["stability"] = "unstable" if rate > tol else "neutral" if rate > -tol else "stable"
    h = scene.rod.L / N
    row["_arrays"] = {"s": np.linspace(0, scene.rod.L, N + 1), "s_mid": (np.arange(N) + 0.5) * h,
                      **{k: d[k] for k in ("x", "y", "theta", "kappa", "tension", "shear")}}
    return row

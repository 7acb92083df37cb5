"""Static branches under follower load by pseudo-arclength continuation in F (Keller 1977,
"Numerical solution of bifurcation and nonlinear eigenvalue problems"), which passes turning
points and locates folds; and the static state at a given F on the branch's first segment.
Every corrector is Newton on the arclength-bordered Jacobian, solved by block elimination on
the banded LU of the Jacobian (:func:`_solve_bordered`; Keller 1977, the "bordering
algorithm"), each solution checked by its residual and re-solved with a sparse direct solver of
the whole bordered matrix when the check fails (near a fold the banded Jacobian is close to
singular).

Points of a sweep over F share their scene's F = 0 base state and its branch in F. Within one
process, :func:`cached_base_state` and :func:`branch_through` keep them in a small LRU keyed by
the scene's physics without F and by N (:func:`scene_key`). The cached branch is resumable: it
is walked in its natural steps (no step shortened to land on a requested F), so the points it
holds, and the states computed from them, do not depend on which F was asked for first or on
whether the cache was hit. :func:`static_branch` and :func:`state_at_force` without a branch
never touch the cache.
"""

from __future__ import annotations

import hashlib
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from rodsweep.model.kernels import rod2d as K
from rodsweep.model.scene import Scene
from rodsweep.model.state import jacobian, kernel_arrays, n_of, static_band
from rodsweep.solve.statics import Equilibrium, base_state, increment_error, newton_static

#: scenes (with their discretization) whose base state and first-segment walk a process keeps
CACHE_SIZE = 8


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
    walk = _Walk.start(scene, u0, F0=F0, ds=ds or 0.5, tol=tol, max_ds=max_ds)
    while walk.ok and len(walk.Fl) < max_points:
        if not walk.advance():
            break
        if walk.F >= F_max or walk.F < 0 or (stop_at_fold and walk.folds):
            break
        walk.adapt()
        if walk.F + walk.ds * walk.tau_F > F_max and walk.tau_F > 0:
            walk.ds = max((F_max - walk.F) / walk.tau_F, 1e-6)
    return walk.branch(scene, F_max)


class _Walk:
    """A continuation in progress: the points so far and what the next step needs (the last
    point, its unit tangent, the next arclength step). :func:`static_branch` runs one to an end;
    :func:`branch_through` keeps one per scene and resumes it where it stopped."""

    def __init__(self, scene, u, F, ds, tol, max_ds, ok, message=""):
        self.scene, self.tol, self.max_ds = scene, tol, max_ds
        n = u.shape[0]
        self.system = _System(scene, n)
        self.w, self.wF = _weights(scene, n), 1.0 / scene.rod.force_scale
        self.u, self.F, self.ds = u, F, ds
        self.Fl, self.Ul, self.Tl, self.folds = [F], [u.copy()], [1.0], []
        self.ok, self.started, self.message, self.its = ok, ok, message, 0
        self.lock = threading.Lock()
        self.tau_u, self.tau_F = np.zeros(n), 1.0 / self.wF   # initial tangent: increasing F
        if ok:
            self.tau_u, self.tau_F = _tangent(self.system, u, F, self.tau_u, self.tau_F, self.w,
                                              self.wF)
            self.Tl[0] = self.tau_F

    @classmethod
    def start(cls, scene, u0, *, F0, ds, tol, max_ds):
        u, ok, _ = newton_static(scene, u0, tol=tol, F=F0)
        return cls(scene, u, F0, ds, tol, max_ds, ok, "" if ok else "start point did not converge")

    def advance(self) -> bool:
        """One predictor-corrector step (the step halved up to 12 times); appends the new point
        and records a fold when dF/ds changes sign. False (and ``message``) when it stalls."""
        for _attempt in range(12):
            up, Fp = self.u + self.ds * self.tau_u, self.F + self.ds * self.tau_F
            xu, xF, conv, its = _corrector(self.system, up, Fp, self.tau_u, self.tau_F, self.w,
                                           self.wF, self.tol)
            if conv:
                break
            self.ds *= 0.5
        else:
            self.message = f"continuation stalled near F = {self.F:.6g} N/m"
            self.ok = False
            return False
        new_tu, new_tF = _tangent(self.system, xu, xF, self.tau_u, self.tau_F, self.w, self.wF)
        if new_tF * self.tau_F < 0 and len(self.Fl) >= 2:
            self.folds.append(_fold_location(self.Fl[-2], self.Fl[-1], xF))
        self.u, self.F, self.tau_u, self.tau_F, self.its = xu, xF, new_tu, new_tF, its
        self.Fl.append(xF)
        self.Ul.append(xu.copy())
        self.Tl.append(new_tF)
        return True

    def adapt(self) -> None:
        """The next step from the last corrector's iteration count."""
        self.ds = min(self.ds * (1.5 if self.its <= 3 else 1.0 if self.its <= 6 else 0.5),
                      self.max_ds)

    def branch(self, scene, F_max) -> Branch:
        complete = self.started and self.Fl[-1] >= F_max * (1 - 1e-9)
        return Branch(scene, np.array(self.Fl), np.array(self.Ul), np.array(self.Tl),
                      list(self.folds), complete, self.message)


def _fold_location(F_a, F_b, F_c):
    """Maximum (or minimum) of the parabola through three equally weighted branch samples
    (arclength positions 0, 1, 2 approximated as equispaced)."""
    denom = F_a - 2 * F_b + F_c
    if denom == 0:
        return F_b
    t = 0.5 * (F_a - F_c) / denom
    return F_b - 0.25 * (F_a - F_c) * t


#: relative residual above which a block-elimination solution is replaced by the sparse solve
BORDER_RTOL = 1e-9


class _System:
    """The static equations of one scene at one N, evaluated at (u, F): residual R, banded
    Jacobian J (rod2d's band layout) and dR/dF (the residual is affine in F). The kernel
    parameter arrays are built once per walk, not once per evaluation."""

    def __init__(self, scene: Scene, n: int):
        self.scene = scene
        self.p, self.c = kernel_arrays(scene, n_of(np.empty(n)))
        self.n = n

    def evaluate(self, u: np.ndarray, F: float):
        p = self.p.copy()
        p[K.P_FS] = self.scene.sigma * F
        R, B = static_band(u, p, self.c)
        RF = np.empty(self.n)
        K.follower_dR(u, p, self.c, RF)
        return R, B, RF * self.scene.sigma


def _solve_bordered(system: _System, u, F, ev, cu, d, rhs_u, rhs_F):
    """Solve [[J, RF], [cu^T, d]] [x; y] = [rhs_u; rhs_F] at (u, F), with ``ev`` =
    ``system.evaluate(u, F)`` -> (x, y).

    Block elimination (Keller's bordering algorithm): one banded LU of J
    (``rod2d.band_factor``), J z1 = rhs_u and J z2 = RF, y = (rhs_F - cu.z1) / (d - cu.z2),
    x = z1 - y z2. The result is accepted when the bordered system's residual is below
    :data:`BORDER_RTOL` of its right-hand side; otherwise (J nearly singular close to a fold,
    or singular) the bordered matrix is solved whole by a sparse LU (scipy's spsolve), which
    stays well conditioned through the fold. RuntimeError when both fail."""
    n = system.n
    _, B, RF = ev
    LU, piv = B.copy(), np.zeros(n, dtype=np.int64)
    if K.band_factor(LU, piv, n) == K.OK:
        z1, z2 = rhs_u.copy(), RF.copy()
        K.band_lu_solve(LU, piv, z1, n)
        K.band_lu_solve(LU, piv, z2, n)
        den = d - cu @ z2
        y = (rhs_F - cu @ z1) / den if den != 0.0 else math.nan
        x = z1 - y * z2
        if np.all(np.isfinite(x)) and math.isfinite(y):
            Jx = np.empty(n)
            K.band_matvec(B, x, Jx, n)
            res = math.sqrt(np.sum((Jx + RF * y - rhs_u) ** 2) + (cu @ x + d * y - rhs_F) ** 2)
            scale = math.sqrt(np.sum(rhs_u**2) + rhs_F**2)
            if res <= BORDER_RTOL * max(scale, 1e-300):
                return x, y
    import scipy.sparse as sp  # noqa: PLC0415 - lazy scipy, see rodsweep.model.linalg
    import scipy.sparse.linalg as spla  # noqa: PLC0415 - lazy scipy, see rodsweep.model.linalg

    _, J = jacobian(system.scene, u, F=F)
    A = sp.bmat([[J, sp.csr_matrix(RF[:, None])], [sp.csr_matrix(cu[None, :]), np.array([[d]])]],
                format="csc")
    sol = spla.spsolve(A, np.concatenate([rhs_u, [rhs_F]]))
    return sol[:-1], float(sol[-1])


def _tangent(system, u, F, tau_u, tau_F, w, wF):
    xu, xF = _solve_bordered(system, u, F, system.evaluate(u, F), tau_u * w**2, tau_F * wF**2,
                             np.zeros(u.shape[0]), 1.0)
    nrm = math.sqrt(np.sum((xu * w) ** 2) + (xF * wF) ** 2)
    return xu / nrm, xF / nrm


def _corrector(system, up, Fp, tau_u, tau_F, w, wF, tol, max_it=12):
    u, F = up.copy(), Fp
    scene = system.scene
    cu, d = tau_u * w**2, tau_F * wF**2
    for it in range(1, max_it + 1):
        g = np.sum((u - up) * cu) + (F - Fp) * d
        ev = system.evaluate(u, F)
        try:
            du, dF = _solve_bordered(system, u, F, ev, cu, d, -ev[0], -g)
        except RuntimeError:
            return u, F, False, it
        if not (np.all(np.isfinite(du)) and math.isfinite(dF)):
            return u, F, False, it
        u += du
        F += dF
        if increment_error(du, scene.rod.L) < tol and abs(dF) < tol * scene.rod.force_scale * 1e3:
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


# --- per-process cache of what the points of a sweep over F share ------------------------------

_BASE: OrderedDict = OrderedDict()
_WALKS: OrderedDict = OrderedDict()
#: hits and misses of both caches since the process started (diagnostics, tests)
CACHE_STATS = {"base_hits": 0, "base_misses": 0, "branch_hits": 0, "branch_misses": 0}


def scene_key(scene: Scene, n_elements: int) -> str:
    """Hash of everything about ``scene`` but its force F (rod, ends, direction, drag,
    perturbation), and of the number of segments."""
    text = repr(scene.with_(F=0.0)) + f"|N={int(n_elements)}"
    return hashlib.sha1(text.encode()).hexdigest()


#: largest arclength step of a :func:`branch_through` walk (the metric of :func:`static_branch`).
#: Its points only seed :func:`state_at_force`'s Newton at tol 1e-11, so they need not be dense:
#: at 4x :func:`static_branch`'s default the walk to the fold takes 3-4x fewer steps (FF / PF at
#: slack 0.3, N = 100: 112 / 86 -> 36 / 29 points, 2-3x less time; the cantilever to 20 N/m
#: 184 -> 52) and the states it gives agree with a fine walk's to 1e-9 (tests/test_frequency.py).
#: Near a fold the steps still shrink with the corrector's iteration count: the last point
#: before FF's fold at 12.058 N/m moves from 12.0529 to 12.0569 N/m, PF's (fold 9.23-9.25)
#: from 9.2205 to 9.2189 N/m.
WALK_MAX_DS = 8.0
#: most points of a :func:`branch_through` walk. A walk that ends here leaves the F beyond it
#: without a static state (``state_at_force`` None, a frequency point's start "base-at-F0" as
#: if the branch had folded), so it is far beyond any paper scene: the cantilever to 300 N/m
#: takes 684 points (0.12 s at N = 30, 0.25 s at N = 100); 400, the limit until the sixth
#: session, ended it near 44 N/m with the old steps and near 180 N/m with WALK_MAX_DS.
WALK_MAX_POINTS = 4000

#: guards every per-process cache and the keys being made (the ``threads`` backend runs
#: several points in one process)
_LOCK = threading.Lock()
_MAKING: dict = {}


def lru(cache: OrderedDict, key, make, size: int = CACHE_SIZE):
    """``(cache[key], True)``, or ``(make(), False)`` stored under ``key``; the least recently
    used entries beyond ``size`` are dropped. The per-process caches' one mechanism. Thread
    safe: a thread that asks for a key another thread is making waits for it instead of making
    it again (if the maker raises, the next one tries)."""
    while True:
        with _LOCK:
            if key in cache:
                cache.move_to_end(key)
                return cache[key], True
            busy = _MAKING.get((id(cache), key))
            if busy is None:
                mine = _MAKING[(id(cache), key)] = threading.Event()
                break
        busy.wait()
    try:
        value = make()
        with _LOCK:
            cache[key] = value
            while len(cache) > size:
                cache.popitem(last=False)
    finally:
        with _LOCK:
            del _MAKING[(id(cache), key)]
        mine.set()
    return value, False


def clear_cache() -> None:
    """Forget every cached base state and branch (and reset :data:`CACHE_STATS`)."""
    _BASE.clear()
    _WALKS.clear()
    CACHE_STATS.update(dict.fromkeys(CACHE_STATS, 0))


def cached_base_state(scene: Scene, n_elements: int) -> Equilibrium:
    """:func:`rodsweep.solve.statics.base_state` of ``scene`` at ``n_elements``, computed once
    per scene without F (a copy: callers may modify it). Raises what base_state raises (a failed
    base state is not cached)."""
    eq, hit = lru(_BASE, scene_key(scene, n_elements), lambda: base_state(scene, n_elements))
    CACHE_STATS["base_hits" if hit else "base_misses"] += 1
    return Equilibrium(scene, eq.u.copy(), eq.iterations, dict(eq.info))


def branch_through(scene: Scene, base_u: np.ndarray, F: float, *,
                   max_points: int = WALK_MAX_POINTS, cache: bool = True) -> Branch:
    """The static branch from ``base_u`` (F = 0) walked until it passes ``F``, folds (the first
    fold ends it, as ``stop_at_fold``), stalls or holds ``max_points`` points; for
    :func:`state_at_force`. Walks are cached per scene without F, N and ``base_u``, and resumed
    where they stopped when a later call asks for a larger F (``cache=False``: a walk of its
    own, with the same points)."""
    def start():
        return _Walk.start(scene.with_(F=0.0), base_u, F0=0.0, ds=0.5, tol=1e-10,
                           max_ds=WALK_MAX_DS)
    if cache:
        key = scene_key(scene, base_u.shape[0] // 5) + hashlib.sha1(
            np.ascontiguousarray(base_u, dtype=np.float64).tobytes()).hexdigest()
        walk, hit = lru(_WALKS, key, start)
        CACHE_STATS["branch_hits" if hit else "branch_misses"] += 1
    else:
        walk = start()
    with walk.lock:        # one thread at a time resumes a cached walk
        while walk.ok and not walk.folds and walk.F < F and len(walk.Fl) < max_points:
            if not walk.advance():
                break
            if walk.F < 0:     # back below F = 0 after a fold: nothing more to walk
                walk.ok = False
                break
            walk.adapt()
        return walk.branch(scene, F)

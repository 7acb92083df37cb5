"""Critical follower force F_cr: bisection over time integrations (the paper's method),
cross-checked by linear stability (:mod:`rodsweep.stability`), and the downward sweep that finds
where flapping stops (F_off, hysteresis).

One run's verdict: :func:`rodsweep.solve.classify.classify`.

Two protocols (``force.start``, docs/accuracy.md):

* ``static`` (:func:`bisect_threshold`): each run starts from the static state under F on the
  continued branch (from the F = 0 shape beyond its fold); the onset kind comes from those start
  labels (fold when the lowest flapping run had no static start). Kept for comparison: its
  threshold is the end of the branch by construction.
* ``rest`` (:func:`rest_threshold`, the paper's Fig. 4): every run starts from the F = 0 base
  state at rest with the follower force switched on at t = 0 (or ramped linearly over ``ramp``
  seconds, as a staircase of short integrations), plus the pulse. No continuation is called. A
  suddenly loaded FF or PF rod is not in equilibrium: it rings about the static state under F
  (for ever without drag). The classifier therefore measures the motion about its own *centre*
  (the mean configuration over the last window, :mod:`rodsweep.solve.classify`), not about the
  start; a stable run whose centre has moved has *snapped* to another static state.

  Onset kind of the threshold = motion of the lowest flapping run: ``hopf`` (growth) or
  ``jump`` (departure or blow-up); ``snap`` when nothing flaps up to F_max but the rod left its
  base state; ``none`` otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rodsweep.model.scene import Perturbation, Scene
from rodsweep.model.solver import Solver
from rodsweep.solve.branches import state_at_force, static_branch
from rodsweep.solve.classify import RunEvidence, classify
from rodsweep.solve.roots import brent_root
from rodsweep.solve.speculate import Speculator
from rodsweep.solve.stability import spectrum

__all__ = ["RunEvidence", "Threshold", "bisect_threshold", "classify", "crossing_force",
           "fold_force", "rest_threshold", "richardson"]


@dataclass
class Threshold:
    """Result of :func:`bisect_threshold` / :func:`rest_threshold` (forces in N/m).
    ``t_simulated``: seconds integrated over all runs. ``seed``: the prediction the bracket was
    seeded from (NaN: the wide bracket); ``seed_held``: its first two runs straddled it (the
    seeded lower end stable, the upper end flapping)."""

    F_cr: float
    F_lo: float
    F_hi: float
    onset: str
    omega: float
    F_searched: float
    runs: list
    status: str
    F_off: float = float("nan")
    F_off_lo: float = float("nan")
    seed: float = float("nan")
    seed_held: bool = False

    @property
    def t_simulated(self) -> float:
        return float(sum(r.t_integrated for r in self.runs))


#: a seeded bracket [lo, hi] has width W = 2 k rtol seed, k = SEED_K / (1 + (4 SEED_AT - 1) rtol),
#: with the seed at SEED_AT of the way up: lo = seed - SEED_AT W. Halved twice, W becomes W / 4,
#: which meets the stopping rule (width <= rtol hi) for every final hi >= lo + W / 4 when
#: k <= 2 / (1 + (4 SEED_AT - 1) rtol); SEED_K = 1.9 keeps a 5 % margin. A seed that holds thus
#: costs 4 runs: 2 ends + 2 midpoints (k = 1.5 needs the same two midpoints: one halving leaves
#: W / 2 > rtol hi; the wider bracket costs nothing more and tolerates a worse prediction).
SEED_K = 1.9
#: where the seed sits in its bracket: not at a midpoint (1/2, then 1/4 or 3/4). At the
#: predicted onset itself the growth rate is zero and a run cannot decide: the undamped
#: cantilever at N = 50 ran 320 s there for "undecided". 5/8 leaves more room below (the rest
#: threshold at a fold lies below the fold) than above (the 2N level lies above the N one).
SEED_AT = 0.625
#: upward steps W, 2W of a seeded bracket whose upper end is stable, before the wide search's
#: steps (to bracket[1], then doubling to F_max) take over
SEED_WIDEN = 2


class _Search(NamedTuple):
    lo: float
    hi: float
    ev_lo: RunEvidence | None
    ev_hi: RunEvidence | None   # None when nothing flapped
    status: str
    message: str                # "" (a bracket), "none", or why there is no bracket
    seed: float = float("nan")  # the seed used (NaN: the wide start)
    seed_held: bool = False


def _bisect(run, bracket, rtol, F_max, seed=None) -> _Search:
    """Bisection on F over classified runs ``run(F) -> RunEvidence`` (see bisect_threshold).

    Without ``seed``: the wide start, ``bracket`` halved downwards (to bracket[0]/64) while its
    lower end flaps and doubled upwards (to F_max) while its upper end is stable. With a
    predicted threshold ``seed``: the start [seed - 5/8 W, seed + 3/8 W], W = 2 k rtol seed with
    k ~ 1.9 (SEED_K, SEED_AT), moved while its ends agree by steps W, 2W, 4W, ... within the
    same limits (upwards only SEED_WIDEN such steps, then the wide start's own: bracket[1], then
    doubling to F_max). Then the same halving on the verified bracket to width <= rtol hi. A seed that
    is not a force in (0, F_max) is ignored (the wide start)."""
    floor = bracket[0] / 64
    if seed is not None and not (math.isfinite(seed) and 0 < seed < F_max):
        seed = None
    used = float("nan") if seed is None else float(seed)
    if seed is None:
        lo, hi = float(bracket[0]), float(min(bracket[1], F_max))

        def lower(x, _j):
            return x / 2

        def higher(x, _j):
            return min(2 * x, F_max)
    else:
        W = 2 * SEED_K / (1 + (4 * SEED_AT - 1) * rtol) * rtol * seed
        lo, hi = max(seed - SEED_AT * W, floor), min(seed + (1 - SEED_AT) * W, F_max)

        def lower(x, j):
            return max(x - 2 ** j * W, floor)

        def higher(x, j):
            # a threshold far above the prediction (or none: a rod that never flaps) is found
            # by the wide search's own steps after SEED_WIDEN doublings: F_max is then one run
            # away instead of log2(F_max / W)
            if j >= SEED_WIDEN:
                return min(max(2 * x, float(bracket[1])), F_max)
            return min(x + 2 ** j * W, F_max)
    ev_lo, ev_hi = run(lo), None
    j = 0
    while ev_lo.verdict == "flapping" and lo > floor:
        hi, ev_hi = lo, ev_lo
        lo, j = lower(lo, j), j + 1
        ev_lo = run(lo)
    if ev_lo.verdict == "flapping":
        return _Search(0.0, lo, None, ev_lo, "undecided",
                       "flapping already at the smallest force tried", used)
    if ev_hi is None:
        ev_hi = run(hi)
    # the seed held: its own two ends disagreed (lower stable, upper flapping)
    held = seed is not None and j == 0 and (ev_lo.verdict, ev_hi.verdict) == ("stable", "flapping")
    j = 0
    while ev_hi.verdict == "stable" and hi < F_max:
        lo, ev_lo = hi, ev_hi
        hi, j = higher(hi, j), j + 1
        ev_hi = run(hi)
    if ev_hi.verdict == "stable":
        return _Search(hi, float("nan"), ev_hi, None, "ok", "none", used)
    status = "ok"
    if ev_hi.verdict != "flapping" or ev_lo.verdict != "stable":
        status = "undecided"
    lo, hi, ev_lo, ev_hi, status = _halve(run, lo, hi, ev_lo, ev_hi, status, rtol)
    return _Search(lo, hi, ev_lo, ev_hi, status, "", used, held)


def _halve(run, lo, hi, ev_lo, ev_hi, status, rtol):
    """Halve the verified bracket [lo (stable), hi (flapping)] to hi - lo <= rtol hi. When the
    run at a midpoint is undecided, the point a quarter of the way up is tried instead; a
    second undecided run stops with status "undecided"."""
    while status == "ok" and hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        ev = run(mid)
        if ev.verdict not in ("flapping", "stable"):
            # no verdict at the midpoint: probe a quarter of the way up instead, then give up
            mid = lo + 0.25 * (hi - lo)
            ev = run(mid)
        if ev.verdict == "flapping":
            hi, ev_hi = mid, ev
        elif ev.verdict == "stable":
            lo, ev_lo = mid, ev
        else:
            status = "undecided"
    return lo, hi, ev_lo, ev_hi, status


def bisect_threshold(scene: Scene, base_u: np.ndarray, *, solver: Solver, bracket: tuple,
                     rtol: float, F_max: float, t_end: float, t_max: float, save_dt: float,
                     downward: bool = False, seed: float | None = None, spare=None) -> Threshold:
    """The ``static`` protocol: F_cr by bisection on F over classified time integrations, each
    started from the static state under F on the continued branch (see the module docstring),
    expanding ``bracket`` when it does not straddle the threshold (down by halves to
    bracket[0]/64, up by doubling to F_max). With ``seed`` (a predicted threshold, N/m) the
    search starts instead at a bracket about 3.8 rtol wide around it and moves that bracket by
    doubling steps until its ends disagree (:func:`_bisect`): 4 runs when the prediction holds. When the
    run at a midpoint is undecided, the point a quarter of the way up is tried instead; a second
    undecided run stops the bisection with status "undecided" and the bracket so far (every
    run, undecided ones included, is kept as evidence). ``spare``: idle CPU slots on which the
    runs the search may ask for next are started early (:mod:`rodsweep.solve.speculate`; the
    result does not depend on them)."""
    branch = static_branch(scene, base_u, F_max=F_max, stop_at_fold=True)
    near = None
    if branch.folds:
        # the coarse branch's last point before the fold can lie ~1 % below it: re-trace the
        # end with fine steps so that static starts exist up to the fold itself
        k0 = max(branch.first_segment() - 1, 0)
        near = static_branch(scene, branch.u[k0], F0=float(branch.F[k0]), F_max=F_max,
                             ds=0.02, max_ds=0.02, stop_at_fold=True, max_points=400)

    def evaluate(F, stop):
        br = near if near is not None and F > near.F[0] else branch
        u = state_at_force(scene, base_u, F, branch=br)
        sc = scene.with_(F=F)
        return classify(sc, u if u is not None else base_u, solver=solver, t_end=t_end,
                        t_max=t_max, save_dt=save_dt,
                        start="base-under-F" if u is not None else "base-at-F0", stop=stop)

    r, runs = _search(evaluate, bracket, rtol, F_max, seed, spare)
    if r.message:
        return _no_threshold(r, F_max, runs)
    kind = "undecided" if r.status != "ok" else (
        "fold" if r.ev_hi.start.startswith("base-at-F0") and r.ev_lo.start == "base-under-F"
        else "hopf")
    return _finish(scene, r, kind, F_max, runs, downward,
                   solver=solver, t_end=t_end, t_max=t_max, save_dt=save_dt)


def rest_threshold(scene: Scene, base_u: np.ndarray, *, solver: Solver, bracket: tuple,
                   rtol: float, F_max: float, t_end: float, t_max: float, save_dt: float,
                   ramp: float, downward: bool, seed: float | None = None,
                   spare=None) -> Threshold:
    """The ``rest`` protocol (the paper's): the bisection of :func:`bisect_threshold` (wide or
    ``seed``-ed start), every run starting from the F = 0 base state ``base_u`` at rest with the
    follower force switched on at t = 0 (``ramp`` = 0) or ramped over ``ramp`` s. Verdicts and
    the onset kind come from each run's own motion (module docstring); no continuation is
    computed (a seed from the linear method is the caller's choice). ``spare``: as in
    :func:`bisect_threshold`."""
    def evaluate(F, stop):
        return classify(scene.with_(F=F), base_u, solver=solver, t_end=t_end, t_max=t_max,
                        save_dt=save_dt, start="rest" if ramp == 0 else f"rest, ramp {ramp:g} s",
                        centre=True, ramp=ramp, stop=stop)

    r, runs = _search(evaluate, bracket, rtol, F_max, seed, spare)
    if r.message:
        th = _no_threshold(r, F_max, runs)
        if r.message == "none" and any(ev.motion == "snap" for ev in runs):
            th.onset = "snap"
        return th
    kind = "undecided" if r.status != "ok" else (
        "hopf" if r.ev_hi.motion == "growth" else "jump")
    return _finish(scene, r, kind, F_max, runs, downward,
                   solver=solver, t_end=t_end, t_max=t_max, save_dt=save_dt)


def _search(evaluate, bracket, rtol, F_max, seed, spare) -> tuple[_Search, list]:
    """:func:`_bisect` over ``evaluate(F, stop) -> RunEvidence``; returns the search and its
    runs in the order it asked for them. With ``spare`` slots the runs it may ask for next are
    computed ahead (:class:`rodsweep.solve.speculate.Speculator`), the verdict expected from
    the seed first (stable below it, flapping above)."""
    runs: list[RunEvidence] = []
    prefer = None if seed is None else (lambda F: "flapping" if F > seed else "stable")
    with Speculator(evaluate, lambda run: _bisect(run, bracket, rtol, F_max, seed), spare,
                    prefer=prefer) as spec:
        def run(F):
            ev = spec.get(F)
            runs.append(ev)
            return ev
        r = _bisect(run, bracket, rtol, F_max, seed)
    return r, runs


def _no_threshold(r: _Search, F_max, runs):
    seeded = dict(seed=r.seed, seed_held=r.seed_held)
    if r.message == "none":
        return Threshold(float("nan"), r.lo, float("nan"), "none", float("nan"), F_max, runs,
                         "ok", **seeded)
    return Threshold(float("nan"), r.lo, r.hi, "undecided", float("nan"), F_max, runs,
                     r.message, **seeded)


def _finish(scene, r: _Search, kind, F_max, runs, downward, **integration):
    # an undecided bisection reports its bracket, not a number inside it
    F_cr = 0.5 * (r.lo + r.hi) if r.status == "ok" else float("nan")
    th = Threshold(F_cr, r.lo, r.hi, kind, r.ev_hi.omega if kind == "hopf" else float("nan"),
                   F_max, runs, r.status, seed=r.seed, seed_held=r.seed_held)
    if downward and r.ev_hi.verdict == "flapping" and r.ev_hi.final is not None:
        th.F_off, th.F_off_lo = _downward(scene, r.ev_hi, runs=runs, **integration)
    return th


def _downward(scene, ev_hi, *, solver, t_end, t_max, save_dt, runs, factor=0.97, max_stages=40):
    """Lower F in steps of ``factor`` from a flapping run, each stage continuing from the last
    stage's final state; returns (lowest F still flapping, first F where it stopped)."""
    F, st = ev_hi.F, ev_hi.final
    last_flapping = F
    for _ in range(max_stages):
        F *= factor
        ev = classify(scene.with_(F=F, perturbation=Perturbation(0.0, 0.5)), None,
                      solver=solver, t_end=t_end, t_max=max(t_end, t_max / 4), save_dt=save_dt,
                      start="downward", state=st.copy())
        runs.append(ev)
        if ev.verdict != "flapping":
            return last_flapping, F
        last_flapping, st = F, ev.final
    return last_flapping, float("nan")


# --- resolution refinement of the linear onset (solver.refine: richardson, docs/accuracy.md) --

def fold_force(scene: Scene, base_u: np.ndarray, *, F_max: float, n_scan: int = 30) -> float:
    """F (N/m) of the first turning point of the static branch through the F = 0 state
    ``base_u``, by the same continuation and fine passes (steps 30x, then 900x finer, quadratic
    fit) as :func:`rodsweep.solve.stability.onset`, without spectra; NaN without a fold."""
    ds = max(F_max / scene.rod.force_scale / n_scan, 0.05)
    br = static_branch(scene, base_u, F_max=F_max, ds=ds, max_ds=ds, stop_at_fold=True)
    if not br.folds:
        return float("nan")
    k0 = max(br.first_segment() - 1, 0)
    F0, u0, fold = float(br.F[k0]), br.u[k0], br.folds[0]
    for _pass in range(2):
        ds /= 30
        fine = static_branch(scene, u0, F0=F0, F_max=F_max * 10, ds=ds, max_ds=ds,
                             stop_at_fold=True, max_points=400)
        if not fine.folds:
            break
        fold = fine.folds[0]
        j0 = max(fine.first_segment() - 1, 0)
        F0, u0 = float(fine.F[j0]), fine.u[j0]
    return float(fold)


def crossing_force(scene: Scene, base_u: np.ndarray, *, F_guess: float, rel: float = 0.02,
                   xtol: float = 1e-8) -> float:
    """F (N/m) where the rightmost eigenvalue of the static state (continued from ``base_u``)
    crosses the imaginary axis, searched by Brent's method to ``xtol`` (relative) in a bracket
    ``F_guess (1 +- rel)``, widened 4x until it straddles the crossing (at most +-30 %);
    NaN when no sign change is found.

    With linear drag the growth rate is smooth through the crossing and is the root function.
    Without it (none, Morrison about rest) the onset is flutter by coalescence: below it every
    eigenvalue is neutral (a flat rate, on which Brent degenerates to bisection), and the two
    coalescing frequencies approach as sqrt(F_cr - F), the growth rate leaves as
    sqrt(F - F_cr). The root function is then +rate^2 above and -(gap/2)^2 below (gap: the
    smallest spacing of the six lowest frequencies), linear in F on both sides."""
    T = scene.rod.time_scale
    tol = 1e-7 / T
    damped = scene.drag == "stokes"
    cache = {}
    branch = static_branch(scene, base_u, F_max=1.35 * F_guess, stop_at_fold=True)

    def g(F):
        if F not in cache:
            u = state_at_force(scene, base_u, F, branch=branch)
            if u is None:
                cache[F] = 1.0
            else:
                mu = spectrum(scene.with_(F=F), u).mu
                r = float(mu[0].real) - tol
                if damped:
                    cache[F] = r
                elif r > 0:
                    cache[F] = (r * T) ** 2
                else:
                    im = np.sort(mu.imag[mu.imag > 1e-9 / T])[:6]
                    cache[F] = -(0.5 * float(np.diff(im).min()) * T) ** 2 if len(im) > 1 else -1.0
        return cache[F]

    d = rel
    while d < 0.3 * 4:
        a, b = F_guess * (1 - min(d, 0.3)), F_guess * (1 + min(d, 0.3))
        d *= 4
        if g(a) < 0 < g(b):
            return float(brent_root(g, a, b, xtol=xtol * F_guess, rtol=1e-14))
    return float("nan")


@dataclass(frozen=True)
class Refined:
    """Richardson extrapolation of a value computed at N/2, N and 2N segments (docs/accuracy.md).

    ``value`` = F(2N) + (F(2N) - F(N)) / 3 (order 2: the scheme is second order in h);
    ``order`` the order measured from the three levels, log2((F(N) - F(N/2)) / (F(2N) - F(N)));
    ``err`` the estimated error of ``value``: |value - value'| / 15 with value' the same
    extrapolation from (N/2, N) (the next term of the expansion is h^4: measured)."""

    value: float
    err: float
    order: float
    levels: tuple


def richardson(F_half: float, F_N: float, F_2N: float) -> Refined:
    """See :class:`Refined`."""
    R = F_2N + (F_2N - F_N) / 3.0
    R_coarse = F_N + (F_N - F_half) / 3.0
    d1, d2 = F_N - F_half, F_2N - F_N
    order = math.log2(d1 / d2) if d1 * d2 > 0 else float("nan")
    return Refined(R, abs(R - R_coarse) / 15.0, order, (F_half, F_N, F_2N))

"""Critical follower force F_cr: bisection over time integrations (the paper's method),
cross-checked by linear stability (:mod:`rodsweep.stability`), and the downward sweep that finds
where flapping stops (F_off, hysteresis).

Classification of one run (:func:`classify`). The run starts from the static state under F when
it exists (else from the F = 0 base state: the static branch has folded), is kicked by the
scene's perturbation pulse, and is integrated in chunks of ``t_end`` up to ``t_max``. Two
signals: the transverse displacement a(t) of the material point s = 0.75 L from its start, and
the RMS displacement d(t) of all nodes from their start (a global measure, in which the beats
of neutral modes that fool a single point largely cancel).

* small motion (max |a| over the last quarter < 0.02 L): the envelope growth rate sigma of d is
  fitted (:func:`rodsweep.observables.growth_rate`) over the whole run after the pulse;
  *flapping* when sigma - 3 stderr > sigma_tol and the envelope has grown 4-fold since the first
  window (a beat between two neutral modes can mimic clean growth for tens of seconds, never a
  4-fold one), or at ``t_max`` when the growth is still significant with r^2 > 0.9;
  *stable* when sigma + 3 stderr < sigma_tol; else the run is extended (doubled); at ``t_max``
  a run without clean growth is *stable* when its rate is below sigma_tol or its envelope did
  not double (growth slower than ln 2 / t_max is below what the run can resolve: neutral modes
  of undamped linearizations, none and Morrison drag, beat but do not grow), else *undecided*;
* a run whose Newton iteration fails after the motion has grown beyond 0.02 L is *flapping*
  (unbounded growth, e.g. without drag); one that fails earlier is *failed* (undecided);
* large motion: *flapping* when the rod keeps moving: the peak speed over the last window is at
  least half that of the window before and the speed envelope over the second half of the run
  is not significantly decaying (rate + 3 stderr >= -sigma_tol; a snap-through to another
  static state can decay slowly for hundreds of seconds); *stable* when it has come to rest
  (speed < 1e-6 L/T) or, at ``t_max``, is still significantly decaying; else extended, and
  *undecided* at ``t_max``.

sigma_tol = 0.002 / T with T = sqrt(m L^4 / EI) (4e-4 1/s for Table 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rodsweep import observables as obs
from rodsweep.model.scene import Perturbation, Scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import rest_state
from rodsweep.solve.branches import state_at_force, static_branch
from rodsweep.solve.integrate import integrate

A_BIG = 0.02
GROWTH_FACTOR = 4.0
SIGNAL_S = 0.75

@dataclass
class RunEvidence:
    """What one classification run found."""

    F: float
    verdict: str                 # stable | flapping | undecided | failed
    growth_rate: float = float("nan")   # 1/s (small-motion runs)
    late_amplitude: float = float("nan")  # max |a| / L over the last window
    t_integrated: float = 0.0
    start: str = "base-under-F"
    omega: float = float("nan")  # rad/s of the oscillation, when measurable
    final: object = field(default=None, repr=False)

    def as_dict(self) -> dict:
        return {"F": round(self.F, 9), "verdict": self.verdict,
                "rate": None if math.isnan(self.growth_rate) else round(self.growth_rate, 9),
                "amp": None if math.isnan(self.late_amplitude) else float(f"{self.late_amplitude:.4g}"),
                "t": round(self.t_integrated, 6), "start": self.start}


def _point_index(N: int) -> int:
    return int(round(SIGNAL_S * N))


def classify(scene: Scene, u_start: np.ndarray, *, solver: Solver, t_end: float, t_max: float,
             save_dt: float, start: str = "base-under-F", state=None) -> RunEvidence:
    """Integrate and classify one run at ``scene.F`` (see the module docstring).
    ``state`` continues an earlier run (the downward sweep) instead of starting at rest."""
    T = scene.rod.time_scale
    L = scene.rod.L
    sig_tol = 0.002 / T
    v_floor = 1e-6 * L / T
    N = solver.n_elements
    j = _point_index(N)
    st = state if state is not None else rest_state(u_start)
    y_ref = st.u[5 * j + 1]
    x0, y0 = st.u[0:5 * N:5], st.u[1:5 * N:5]
    ts, ys, vs, ds = [], [], [], []
    t_goal = st.t + t_end
    first = True
    while True:
        tr = integrate(scene, st, solver=solver, t_end=t_goal, save_dt=save_dt, s_points=(SIGNAL_S,))
        sl = slice(0 if first else 1, None)
        ts.append(tr.t[sl])
        ys.append(tr.y[sl, j] - y_ref)
        vs.append(np.sqrt(np.maximum(2 * tr.E_K[sl] / (scene.rod.m * L), 0.0)))
        ds.append(np.sqrt(np.mean((tr.x[sl, :N] - x0) ** 2 + (tr.y[sl, :N] - y0) ** 2, axis=1)))
        first = False
        st = tr.final
        t_run = st.t - (ts[0][0])
        t = np.concatenate(ts)
        a = np.concatenate(ys)
        if not tr.ok:
            # a motion that grew large and then broke the step is unbounded flapping (no drag)
            grown = len(a) > 0 and np.abs(a).max() / L > A_BIG
            return RunEvidence(scene.F, "flapping" if grown else "failed", t_integrated=t_run,
                               late_amplitude=float(np.abs(a).max() / L) if len(a) else np.nan,
                               start=start + (" (run ended: Newton failed)" if grown else ""),
                               final=None if grown else st)
        v = np.concatenate(vs)
        W = max(0.25 * (t[-1] - t[0]), 10.0)
        late = t >= t[-1] - W
        prev = (t >= t[-1] - 2 * W) & ~late
        amp = float(np.abs(a[late]).max() / L)
        ev = RunEvidence(scene.F, "undecided", late_amplitude=amp, t_integrated=t_run,
                         start=start, final=st)
        at_max = t_run >= t_max - solver.dt
        if amp > A_BIG or np.abs(a).max() / L > 5 * A_BIG:
            v_late = float(v[late].max())
            v_prev = float(v[prev].max()) if prev.any() else np.inf
            half = t >= 0.5 * (t[0] + t[-1])
            gv = obs.growth_rate(t[half], v[half]) if half.sum() > 20 else None
            decaying = gv is not None and gv.rate + 3 * gv.rate_stderr < -sig_tol
            if v_late < v_floor:
                ev.verdict = "stable"
            elif prev.any() and v_late >= 0.5 * v_prev and not decaying:
                ev.verdict = "flapping"
                ev.omega = _omega(t[late], a[late])
            elif at_max:
                ev.verdict = "stable" if decaying else "undecided"
        else:
            keep = t >= t[0] + scene.perturbation.duration + 1.0
            d = np.concatenate(ds)
            if keep.sum() > 20 and d[keep].max() > 0:
                g = obs.growth_rate(t[keep], d[keep])
                ev.growth_rate = g.rate
                err = 3 * g.rate_stderr if math.isfinite(g.rate_stderr) else np.inf
                tk, ak = t[keep], d[keep]
                a_first = ak[tk <= tk[0] + min(W, 0.25 * (tk[-1] - tk[0]))].max()
                factor = float(ak[tk >= tk[-1] - W].max() / a_first) if a_first > 0 else np.inf
                growing = g.rate - err > sig_tol
                if growing and (factor >= GROWTH_FACTOR or (at_max and g.r2 > 0.9)):
                    ev.verdict = "flapping"
                    ev.omega = _omega(tk, a[keep] * np.exp(-g.rate * (tk - tk[-1])))
                elif g.rate + err < sig_tol:
                    ev.verdict = "stable"
                elif at_max:
                    # no clean growth by t_max: stable when the envelope did not even double
                    ev.verdict = "stable" if (g.rate < sig_tol or factor < 2.0) else "undecided"
            else:
                ev.verdict = "stable"   # the perturbation left no trace at all
        if ev.verdict != "undecided" or at_max:
            return ev
        t_goal = min(st.t + max(t_run, t_end), ts[0][0] + t_max)


def _omega(t, y) -> float:
    fe = obs.frequency_fft(t, y, min_cycles=2.0)
    return float(fe.omega) if math.isfinite(fe.omega) else float("nan")


@dataclass
class Threshold:
    """Result of :func:`bisect_threshold` (forces in N/m)."""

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


def bisect_threshold(scene: Scene, base_u: np.ndarray, *, solver: Solver, bracket: tuple,
                     rtol: float, F_max: float, t_end: float, t_max: float, save_dt: float,
                     downward: bool = False) -> Threshold:
    """F_cr by bisection on F over classified time integrations, expanding ``bracket`` when it
    does not straddle the threshold (down by halves to bracket[0]/64, up by doubling to F_max).
    When the run at a midpoint is undecided, the point a quarter of the way up is tried
    instead; a second undecided run stops the bisection with status "undecided" and the
    bracket so far (every run, undecided ones included, is kept as evidence)."""
    branch = static_branch(scene, base_u, F_max=F_max, stop_at_fold=True)
    runs: list[RunEvidence] = []

    def run(F):
        u = state_at_force(scene, base_u, F, branch=branch)
        sc = scene.with_(F=F)
        ev = classify(sc, u if u is not None else base_u, solver=solver, t_end=t_end,
                      t_max=t_max, save_dt=save_dt,
                      start="base-under-F" if u is not None else "base-at-F0")
        runs.append(ev)
        return ev

    lo, hi = float(bracket[0]), float(min(bracket[1], F_max))
    ev_lo, ev_hi = run(lo), None
    while ev_lo.verdict == "flapping" and lo > bracket[0] / 64:
        hi, ev_hi = lo, ev_lo
        lo /= 2
        ev_lo = run(lo)
    if ev_lo.verdict == "flapping":
        return Threshold(float("nan"), 0.0, lo, "undecided", float("nan"), F_max, runs,
                         "flapping already at the smallest force tried")
    if ev_hi is None:
        ev_hi = run(hi)
    while ev_hi.verdict == "stable" and hi < F_max:
        lo, ev_lo = hi, ev_hi
        hi = min(2 * hi, F_max)
        ev_hi = run(hi)
    if ev_hi.verdict == "stable":
        return Threshold(float("nan"), hi, float("nan"), "none", float("nan"), F_max, runs, "ok")
    status = "ok"
    if ev_hi.verdict != "flapping" or ev_lo.verdict != "stable":
        status = "undecided"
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
    kind = "undecided" if status != "ok" else (
        "fold" if ev_hi.start.startswith("base-at-F0") and ev_lo.start == "base-under-F"
        else "hopf")
    # an undecided bisection reports its bracket, not a number inside it
    F_cr = 0.5 * (lo + hi) if status == "ok" else float("nan")
    th = Threshold(F_cr, lo, hi, kind, ev_hi.omega if kind == "hopf" else float("nan"),
                   F_max, runs, status)
    if downward and ev_hi.verdict == "flapping" and ev_hi.final is not None:
        th.F_off, th.F_off_lo = _downward(scene, ev_hi, solver=solver, t_end=t_end,
                                          t_max=t_max, save_dt=save_dt, runs=runs)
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

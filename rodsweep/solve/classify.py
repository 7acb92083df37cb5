"""The verdict of one run at a follower force F: stable, flapping, undecided or failed (the
runs that the searches of :mod:`rodsweep.solve.critical` ask for).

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

About the centre (``centre=True``: the rest protocol of
:func:`rodsweep.solve.critical.rest_threshold`, whose suddenly loaded rod rings about the static
state under F instead of about its start):

- a(t), d(t) as above but about the centre; amplitude = max |a - centre| / L (last window);
- small (< A_FLAP = 0.05 L): the growth test above on d about the centre (ringing of constant
  or decaying envelope is *stable*; oscillatory growth is *flapping*, motion ``growth``,
  frequency from the de-trended signal: Hopf-like);
- large: the sustained-motion test above (motion ``departure``: the rod reached
  large-amplitude motion without a resolved small-amplitude growth: a jump);
- a stable run whose centre lies more than A_SNAP = 0.1 L (RMS over the nodes) from the start
  has *snapped* to another static state (motion ``snap``); else ``rest``/``ringing``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from rodsweep import observables as obs
from rodsweep.model.scene import Scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import rest_state
from rodsweep.solve.integrate import integrate

A_BIG = 0.02
A_FLAP = 0.05
A_SNAP = 0.1
GROWTH_FACTOR = 4.0
SIGNAL_S = 0.75
#: length of one stair of a force ramp, s (the ramp is a staircase of constant-F integrations)
RAMP_STAIR = 0.25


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
    motion: str = ""             # rest protocol: rest | ringing | snap | growth | departure | blow-up
    offset: float = float("nan")  # RMS distance of the motion's centre from the start / L

    def as_dict(self) -> dict:
        d = {"F": round(self.F, 9), "verdict": self.verdict,
             "rate": None if math.isnan(self.growth_rate) else round(self.growth_rate, 9),
             "amp": None if math.isnan(self.late_amplitude) else float(f"{self.late_amplitude:.4g}"),
             "t": round(self.t_integrated, 6), "start": self.start}
        if self.motion:
            d["motion"] = self.motion
            d["offset"] = None if math.isnan(self.offset) else float(f"{self.offset:.4g}")
            d["omega"] = None if math.isnan(self.omega) else round(self.omega, 6)
        return d


def _point_index(N: int) -> int:
    return int(round(SIGNAL_S * N))


def classify(scene: Scene, u_start: np.ndarray, *, solver: Solver, t_end: float, t_max: float,
             save_dt: float, start: str = "base-under-F", state=None, centre: bool = False,
             ramp: float = 0.0, stop=None) -> RunEvidence:
    """Integrate and classify one run at ``scene.F`` (see the module docstring).
    ``state`` continues an earlier run (the downward sweep) instead of starting at rest.
    ``centre``: measure the motion about its own centre (rest protocol) instead of the start;
    ``ramp``: raise F linearly from 0 over this many seconds (staircase of RAMP_STAIR stairs).
    ``stop``: a callable checked before each chunk; when it is True the run ends with the
    verdict "cancelled" (a speculative run nobody wants any more)."""
    T = scene.rod.time_scale
    L = scene.rod.L
    sig_tol = 0.002 / T
    v_floor = 1e-6 * L / T
    N = solver.n_elements
    j = _point_index(N)
    st = state if state is not None else rest_state(u_start)
    y_ref = st.u[5 * j + 1]
    x0, y0 = st.u[0:5 * N:5], st.u[1:5 * N:5]
    ts, ys, vs, xs, yn = [], [], [], [], []
    t_goal = st.t + t_end
    t_quiet = scene.perturbation.duration + (ramp if centre else 0.0)
    first = True

    def take(tr):
        sl = slice(0 if first else 1, None)
        ts.append(tr.t[sl])
        ys.append(tr.y[sl, j] - y_ref)
        vs.append(np.sqrt(np.maximum(2 * tr.E_K[sl] / (scene.rod.m * L), 0.0)))
        xs.append(tr.x[sl, :N])
        yn.append(tr.y[sl, :N])

    if ramp > 0 and state is None:
        n_st = max(1, int(math.ceil(ramp / RAMP_STAIR)))
        for k in range(n_st):
            sc_k = scene.with_(F=scene.F * (k + 0.5) / n_st)
            tr = integrate(sc_k, st, solver=solver, t_end=st.t + ramp / n_st, save_dt=save_dt,
                           s_points=(SIGNAL_S,), init=first)
            take(tr)
            first = False
            st = tr.final
            if not tr.ok:
                break
        t_goal = max(t_goal, st.t + solver.dt)
    while True:
        if stop is not None and stop():
            return RunEvidence(scene.F, "cancelled", start=start)
        if first or tr.ok:   # (a failed ramp goes straight to the verdict)
            tr = integrate(scene, st, solver=solver, t_end=t_goal, save_dt=save_dt,
                           s_points=(SIGNAL_S,), init=first)
            take(tr)
        first = False
        st = tr.final
        t_run = st.t - (ts[0][0])
        t = np.concatenate(ts)
        a = np.concatenate(ys)
        W = max(0.25 * (t[-1] - t[0]), 10.0)
        late = t >= t[-1] - W
        prev = (t >= t[-1] - 2 * W) & ~late
        X, Y = np.concatenate(xs), np.concatenate(yn)
        if centre:
            # the motion about its own centre: the mean configuration over the last window
            cx, cy = X[late].mean(axis=0), Y[late].mean(axis=0)
            offset = float(np.sqrt(np.mean((cx - x0) ** 2 + (cy - y0) ** 2)) / L)
            a = a - a[late].mean()
        else:
            cx, cy, offset = x0, y0, float("nan")
        if not tr.ok:
            # a motion that grew large and then broke the step is unbounded flapping (no drag)
            grown = len(a) > 0 and np.abs(a).max() / L > A_BIG
            return RunEvidence(scene.F, "flapping" if grown else "failed", t_integrated=t_run,
                               late_amplitude=float(np.abs(a).max() / L) if len(a) else np.nan,
                               start=start + (" (run ended: Newton failed)" if grown else ""),
                               final=None if grown else st,
                               motion=("blow-up" if grown else "failed") if centre else "",
                               offset=offset)
        v = np.concatenate(vs)
        amp = float(np.abs(a[late]).max() / L)
        ev = RunEvidence(scene.F, "undecided", late_amplitude=amp, t_integrated=t_run,
                         start=start, final=st, offset=offset)
        at_max = t_run >= t_max - solver.dt
        big = A_FLAP if centre else A_BIG
        if amp > big or np.abs(a).max() / L > 5 * big:
            v_late = float(v[late].max())
            v_prev = float(v[prev].max()) if prev.any() else np.inf
            half = t >= 0.5 * (t[0] + t[-1])
            gv = obs.growth_rate(t[half], v[half]) if half.sum() > 20 else None
            decaying = gv is not None and gv.rate + 3 * gv.rate_stderr < -sig_tol
            if v_late < v_floor:
                ev.verdict = "stable"
            elif prev.any() and v_late >= 0.5 * v_prev and not decaying:
                ev.verdict = "flapping"
                ev.motion = "departure" if centre else ""
                ev.omega = _omega(t[late], a[late])
            elif at_max:
                ev.verdict = "stable" if decaying else "undecided"
        else:
            keep = t >= t[0] + t_quiet + 1.0
            d = np.sqrt(np.mean((X - cx) ** 2 + (Y - cy) ** 2, axis=1))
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
                    ev.motion = "growth" if centre else ""
                    ev.omega = _omega(tk, a[keep] * np.exp(-g.rate * (tk - tk[-1])))
                elif g.rate + err < sig_tol:
                    ev.verdict = "stable"
                elif at_max:
                    # no clean growth by t_max: stable when the envelope did not even double
                    ev.verdict = "stable" if (g.rate < sig_tol or factor < 2.0) else "undecided"
            else:
                ev.verdict = "stable"   # the perturbation left no trace at all
        if centre and ev.verdict == "stable":
            ev.motion = "snap" if offset > A_SNAP else (
                "rest" if float(v[late].max()) < v_floor else "ringing")
        if ev.verdict != "undecided" or at_max:
            return ev
        t_goal = min(st.t + max(t_run, t_end), ts[0][0] + t_max)


def _omega(t, y) -> float:
    fe = obs.frequency_fft(t, y, min_cycles=2.0)
    return float(fe.omega) if math.isfinite(fe.omega) else float("nan")

"""Flapping frequency of a steady limit cycle, and the energy budget over it.

:func:`measure` starts from the base state under F (or the F = 0 base state where the branch
has folded), kicks it with the scene's perturbation, integrates ``t_end``, and looks for a
steady oscillation of the transverse position y of the material point s = 0.75 L (not a
symmetry point of any scene): :func:`rodsweep.observables.steady_state_start` (per-cycle
amplitude and period within 1% over the last 4 cycles) or, where harmonics make the cycles
ambiguous, two consecutive windows with the same FFT frequency (0.2%) and amplitude (1%); see
:func:`_steady_start`. Until the signal is steady the run is
extended by ``t_end`` at a time up to ``t_max``. The frequency is then measured by
:func:`rodsweep.observables.frequency_fft` over the steady part (at most the last ``window``
seconds; the paper used 40 s). With ``window_cycles`` the window is at most that many periods,
and a run whose period is short stops as soon as its steady part covers it (see
:func:`measure`; docs/accuracy.md). The mean zero-crossing period of the same window is reported
beside it (``period_zc``, a diagnostic of the same signal, not an independent check), and the
cycle-averaged follower power and drag dissipation are compared over whole cycles.

The base state under F comes from the per-process cache of :mod:`rodsweep.solve.branches`
(:func:`~rodsweep.solve.branches.branch_through`): the points of a sweep over F share their
scene's branch, and a point costs about its integration. :func:`refine` measures a frequency at
N and 2N (and dt / 2 where the time error is not negligible) and extrapolates (docs/accuracy.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from rodsweep import observables as obs
from rodsweep.model.scene import Scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import rest_state
from rodsweep.solve.branches import branch_through, cached_base_state, state_at_force
from rodsweep.solve.integrate import integrate

SIGNAL_S = 0.75
#: an oscillation of the signal point smaller than this fraction of L is not flapping: the kicked
#: base state of a stable scene rings at ~1e-7 L (flapping amplitudes are ~0.1 L)
MIN_AMPLITUDE = 1e-3


@dataclass
class FrequencyResult:
    """A measured limit cycle (SI units); ``trajectory`` is a dict of the whole run's saved
    channels (t, x, y, theta, tension, E_B, E_K, W_F, D, W_pert, points; see Trajectory)."""

    estimate: obs.FrequencyEstimate
    quality: str
    period_zc: float
    t_steady: float
    P_follower: float
    P_drag: float
    trajectory: object
    start: str
    window_err: float = float("nan")
    final: object = None            # the last State of the run (continues it, or lifts it to 3D)

    @property
    def power_balance(self) -> float:
        return (self.P_follower - self.P_drag) / self.P_follower if self.P_follower else float("nan")


def _concat(trs):
    keys = ("t", "y", "x", "E_B", "E_K", "W_F", "D", "W_pert", "points", "theta", "tension")
    out = {}
    for k in keys:
        parts = [getattr(tr, k) if i == 0 else getattr(tr, k)[1:] for i, tr in enumerate(trs)]
        out[k] = np.concatenate(parts)
    return out


def measure(scene: Scene, base_u: np.ndarray, *, solver: Solver, t_end: float, t_max: float,
            save_dt: float, window: float = 40.0, window_cycles: float | None = None,
            s_points=(0.25, 0.5, 0.75), cache: bool = True) -> FrequencyResult:
    """Integrate to a steady limit cycle and measure it (see the module docstring). ``cache``:
    take the static branch from the per-process cache (the result is the same without it).

    ``window_cycles`` None: the analysed window is at most ``window`` seconds and the run is
    checked every ``t_end`` (the checkpoints). A number: the window is at most
    min(``window``, ``window_cycles`` periods), and where that is shorter than ``window`` the run
    stops as soon as its steady part covers it: a first chunk of :data:`FIRST_CHUNK` s, then
    extensions to what the window still needs (plus :data:`MARGIN_CYCLES`), or doubling the
    record while not steady, never past the next checkpoint. At the checkpoints the test of
    ``window_cycles`` None still applies, so a point whose ``window`` holds fewer than
    ``window_cycles`` periods runs and is analysed exactly as with None: the chunks are whole
    save intervals, so the saved samples are the same bitwise (their times to rounding, ~1e-14
    s). A cycles window leaves out :data:`SKIP_CYCLES` periods after the steady start, and is
    only taken for an oscillation of at least :data:`MIN_AMPLITUDE` L."""
    branch = branch_through(scene, base_u, scene.F, cache=cache)
    u = state_at_force(scene, base_u, scene.F, branch=branch)
    start = "base-under-F" if u is not None else "base-at-F0"
    st = rest_state(u if u is not None else base_u)
    j = int(round(SIGNAL_S * solver.n_elements))
    q = max(1, int(round(save_dt / solver.dt))) * solver.dt    # chunks end on the save grid
    trs = []
    t_ckpt = st.t + t_end
    t_next = t_ckpt
    if window_cycles is not None and _on_grid(st.t, FIRST_CHUNK, q) < t_ckpt - 0.5 * q:
        t_next = _on_grid(st.t, FIRST_CHUNK, q)
    while True:
        tr = integrate(scene, st, solver=solver, t_end=t_next, save_dt=save_dt,
                       s_points=s_points, init=not trs)
        trs.append(tr)
        st = tr.final
        if not tr.ok:
            raise RuntimeError(tr.message)
        data = _concat(trs)
        t, y = data["t"], data["y"][:, j]
        t_start, period = _steady_start(t, y, window)
        span, steady_for = t[-1] - t[0], t[-1] - t_start      # NaN when not steady
        w = window
        if window_cycles is not None and window_cycles * period < 1.1 * window:
            w = _cycles_window(t, y, t_start, window, window_cycles, MIN_AMPLITUDE * scene.rod.L)
        if w < window and steady_for >= w * (1 + SKIP_CYCLES / window_cycles):
            break                                # the cycles window is covered: stop early
        if t_next >= t_ckpt:                     # a checkpoint: the fixed-window test
            if steady_for >= min(window, 0.5 * span) or st.t >= t_max:
                break
            t_ckpt = st.t + t_end
        t_next = t_ckpt if window_cycles is None else _next_end(
            st.t, t_start, span, w, window_cycles, t_ckpt, q, cycles_limited=w < window)
    settled = math.isfinite(t_start)
    t0 = max(t_start if settled else t[-1] - min(window, 0.5 * span), t[-1] - w)
    sel = t >= t0
    est = obs.frequency_fft(t[sel], y[sel])
    quality = est.quality if settled else ("not-steady" if est.quality == "periodic" else est.quality)
    if quality == "periodic" and est.amplitude < MIN_AMPLITUDE * scene.rod.L:
        quality = "not-oscillating"   # a static state ringing at the size of its perturbation
    zc = obs.zero_crossing_period(t[sel], y[sel])
    P_F = P_D = float("nan")
    if quality == "periodic" and zc.n_periods >= 1:
        # whole cycles between the first and last upward crossings of the window mean
        tc = obs.upward_crossings(t[sel], y[sel])
        a, b = tc[0], tc[-1]
        P_F = (np.interp(b, t, data["W_F"]) - np.interp(a, t, data["W_F"])) / (b - a)
        P_D = (np.interp(b, t, data["D"]) - np.interp(a, t, data["D"])) / (b - a)
    return FrequencyResult(est, quality, zc.mean_period, t_start,
                           float(P_F), float(P_D), data, start, _window_err(t[sel], y[sel]), st)


#: s: the first chunk of a run with a cycles window
FIRST_CHUNK = 10.0
#: periods after the detected steady start that a cycles window leaves out (the detector
#: accepts cycles within 1%: the residual transient right after it biases a short window)
SKIP_CYCLES = 3.0
#: periods integrated beyond what the cycles window needs, so that a later steady start (the
#: detector re-run on the longer record) rarely costs another extension
MARGIN_CYCLES = 1.0


def _on_grid(t0: float, length: float, q: float) -> float:
    """t0 + ``length`` rounded up to whole save intervals ``q`` (at least one)."""
    return t0 + max(1, math.ceil(length / q - 1e-9)) * q


def _next_end(t, t_start, span, w, window_cycles, t_ckpt, q, *, cycles_limited) -> float:
    """Where a run with a cycles window ``w`` is checked next (s): where that window will be
    covered (``cycles_limited``), else at the checkpoint ``t_ckpt`` once steady, else at twice
    the record so far (a few checks while not steady, not one per chunk); on the save grid
    (``q``), never past ``t_ckpt``."""
    if cycles_limited:
        need = t_start + w * (1 + (SKIP_CYCLES + MARGIN_CYCLES) / window_cycles)
    elif math.isfinite(t_start):
        return t_ckpt
    else:
        need = t + span
    end = _on_grid(t, need - t, q)
    return t_ckpt if end > t_ckpt - 0.5 * q else end


def _cycles_window(t, y, t_start, window, window_cycles, min_amplitude) -> float:
    """min(window, window_cycles / f) with f the FFT frequency of the steady part (at most the
    last ``window`` s); ``window`` when there is no cycles window or no steady periodic part of
    at least ``min_amplitude`` (a ringing base state keeps the checkpoints, so its verdict and
    run length stay those of the fixed window)."""
    if window_cycles is None or not math.isfinite(t_start):
        return window
    sel = t >= max(t_start, t[-1] - window)
    if sel.sum() < 16:
        return window
    est = obs.frequency_fft(t[sel], y[sel])
    if est.quality != "periodic" or est.amplitude < min_amplitude:
        return window
    return min(window, window_cycles / est.freq_hz)


def _window_err(t, y) -> float:
    """Half the difference of the frequencies of the two halves of the analysed window, Hz: how
    well this window pins the frequency of the computed signal (residual transient, estimator
    bias). It says nothing about the discretization error (see :func:`refine`). NaN when a
    half is not periodic."""
    h = len(t) // 2
    a, b = obs.frequency_fft(t[:h], y[:h]), obs.frequency_fft(t[h:], y[h:])
    if a.quality == b.quality == "periodic":
        return 0.5 * abs(a.freq_hz - b.freq_hz)
    return float("nan")


#: observed orders of the frequency error in h = L/N and in dt (docs/accuracy.md: fitted from
#: N = 25..200 and dt = 0.04..0.0025 of the work-precision grid, and checked by
#: tests/test_frequency.py::test_frequency_error_is_second_order_in_h)
ORDER_H = 2.0
ORDER_DT = 2.0
#: a-priori relative time error of the flapping frequency, C_DT (omega dt)^2: the largest
#: coefficient measured on the work-precision grid at dt <= 0.02 (0.16 to 0.25 for FF, 0.08 for
#: the cantilever; it grows to 0.43 at dt = 0.04, pre-asymptotic: docs/accuracy.md)
C_DT = 0.25
#: the dt / 2 run is skipped when the a-priori time error is below this fraction of the
#: measured spatial error
TIME_NEGLIGIBLE = 0.1


@dataclass
class Refined:
    """A frequency at (N, dt) and its Richardson extrapolation (Hz).

    ``base``: the measurement at (N, dt); ``f_2N``, ``f_half_dt``: the frequencies at (2N, dt)
    and (N, dt / 2) (NaN when that run was skipped or not periodic); ``err_h``, ``err_dt``: the
    estimated spatial and time errors of ``base``'s frequency (signed: f(N, dt) - f exact);
    ``extrapolated`` = f(N, dt) - err_h - err_dt; ``error`` = |err_h| + |err_dt|, the estimated
    discretization error of f(N, dt); ``runs``: which resolutions were run; ``err_dt_prior``: the
    unsigned a-priori time error used instead of ``err_dt`` when the dt / 2 run was skipped."""

    base: FrequencyResult
    f_2N: float
    f_half_dt: float
    err_h: float
    err_dt: float
    runs: str
    err_dt_prior: float = 0.0

    @property
    def extrapolated(self) -> float:
        return self.base.estimate.freq_hz - self.err_h - self.err_dt

    @property
    def error(self) -> float:
        return abs(self.err_h) + abs(self.err_dt) + self.err_dt_prior


def _freq(res: FrequencyResult) -> float:
    return res.estimate.freq_hz if res.quality == "periodic" else float("nan")


def refine(scene: Scene, *, solver: Solver, t_end: float, t_max: float, save_dt: float,
           window: float = 40.0, window_cycles: float | None = None,
           s_points=(0.25, 0.5, 0.75)) -> Refined:
    """Frequency at (N, dt), (2N, dt) and, where the time error is not negligible, (N, dt / 2),
    with Richardson extrapolation under the additive model f(h, dt) = f + a h^p + b dt^q
    (p = :data:`ORDER_H`, q = :data:`ORDER_DT`, both measured). The dt / 2 run is made when the
    a-priori time error C_DT (omega dt)^2 f exceeds :data:`TIME_NEGLIGIBLE` times the measured
    spatial error; otherwise that a-priori value (unsigned) enters ``error`` and nothing is
    extrapolated in time. Base states come from :func:`cached_base_state`. Each run picks its
    own window (``window_cycles``: see :func:`measure`)."""
    N = solver.n_elements
    kw = dict(t_end=t_end, t_max=t_max, save_dt=save_dt, window=window,
              window_cycles=window_cycles, s_points=s_points)

    def run(sol):
        return measure(scene, cached_base_state(scene, sol.n_elements).u, solver=sol, **kw)

    base = run(solver)
    f = _freq(base)
    nan = float("nan")
    if not math.isfinite(f):
        return Refined(base, nan, nan, nan, nan, "N")
    f_2N = _freq(run(replace(solver, n_elements=2 * N)))
    err_h = (f - f_2N) * 2**ORDER_H / (2**ORDER_H - 1)
    dt_prior = C_DT * (2 * math.pi * f * solver.dt) ** 2 * f
    if math.isfinite(err_h) and dt_prior < TIME_NEGLIGIBLE * abs(err_h):
        return Refined(base, f_2N, nan, err_h, 0.0, "N,2N", dt_prior)
    f_half = _freq(run(replace(solver, dt=0.5 * solver.dt)))
    err_dt = (f - f_half) * 2**ORDER_DT / (2**ORDER_DT - 1)
    return Refined(base, f_2N, f_half, err_h, err_dt, "N,2N,dt/2")


def _steady_start(t, y, window) -> tuple[float, float]:
    """(start of the steady oscillation, its approximate period), both NaN if none yet: the
    per-cycle criterion of :func:`rodsweep.observables.steady_state_start`, or, for signals
    whose harmonics make cycle splitting ambiguous, two consecutive windows (each
    min(window, span/3) long) that are both periodic with frequencies within 0.2% and
    amplitudes within 1% of each other."""
    nan = float("nan")
    ss = obs.steady_state_start(t, y)
    if ss.settled:
        return float(ss.t_start), float(ss.period)
    w = min(window, (t[-1] - t[0]) / 3)
    a = (t >= t[-1] - 2 * w) & (t < t[-1] - w)
    b = t >= t[-1] - w
    if a.sum() < 16 or b.sum() < 16:
        return nan, nan
    ea, eb = obs.frequency_fft(t[a], y[a]), obs.frequency_fft(t[b], y[b])
    if ea.quality == eb.quality == "periodic" and abs(ea.freq_hz / eb.freq_hz - 1) < 2e-3 \
            and abs(ea.amplitude / eb.amplitude - 1) < 1e-2:
        return float(t[a][0]), 1.0 / eb.freq_hz
    return nan, nan

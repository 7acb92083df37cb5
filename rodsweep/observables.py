"""Pure observables of sampled time signals: frequency, period, steady state, growth, fits.

Every function takes plain arrays (times ``t`` in s, a signal ``y`` in its own units), does no
I/O, and returns a small immutable record. Inputs that cannot be analysed at all (wrong shapes,
non-finite values, non-increasing times) raise ``ValueError``; signals that can be analysed but
do not support an answer (no oscillation, too few cycles, not periodic) are reported through a
``quality`` or ``settled`` field with NaN values, never as a confident number.

Methods (references in the function docstrings):

* :func:`frequency_fft`: Hann-windowed, zero-padded FFT peak, parabolic interpolation of the log
  power, then a least-squares harmonic fit in the frequency (variable projection), plus
  periodicity checks (harmonic spectral concentration, self-correlation over one period,
  envelope drift);
* :func:`zero_crossing_period`: upward mean-crossings, linearly interpolated (optional Schmitt
  hysteresis);
* :func:`steady_state_start`: per-cycle amplitude and period compared with the last cycles;
* :func:`growth_rate`: envelope maxima over windows of about two periods, then a log-linear fit;
* :func:`power_law_fit`: least squares in log-log coordinates;
* :func:`upward_crossings`, :func:`last_periods`: the one crossing detector that the frequency
  study and the figures share.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: window name -> (function of n returning the window, main-lobe half-width in bins of 1/T)
WINDOWS = {"hann": (np.hanning, 2.0)}
QUALITIES = ("periodic", "not-oscillating", "not-periodic", "too-few-cycles", "transient")

ZERO_PAD = 8              # FFT length = ZERO_PAD * next power of two >= n
MAX_HARMONICS = 6         # harmonics of the fundamental kept in the least-squares fit
SPREAD_HARMONICS = 10     # harmonics whose bands count as "inside" in the spectral spread
SUBHARMONIC_POWER = 0.01  # a line at f_peak/m this strong (relative) is the true fundamental
UNIFORM_RTOL = 1e-4       # tolerated relative jitter of the sample interval for the FFT


class FrequencyEstimate(NamedTuple):
    """Result of :func:`frequency_fft`. ``freq_hz`` and ``omega`` are NaN unless periodic.

    freq_hz: fundamental frequency, Hz.  omega: 2 pi freq_hz, rad/s.
    cycles: fundamental periods in the window, f * n * dt (computed whenever a spectral peak
        was found, NaN for "not-oscillating"; a diagnostic even when the quality is not
        "periodic").
    amplitude: (max(y) - min(y)) / 2 over the analysed window, units of y.
    quality: one of :data:`QUALITIES`.
    spread: fraction of the spectral power outside the main lobes of the fundamental and its
        harmonics (0 for a clean periodic signal, ~1 for broadband noise), NaN if not computed.
    peak_power: mean power of the fundamental component, A1^2 / 2 in units of y^2.
    coherence: correlation coefficient between y(t) and y(t + period) (1 when periodic).
    envelope_ratio: fitted amplitude growth over the window, amplitude(end) / amplitude(start).
    """

    freq_hz: float
    omega: float
    cycles: float
    amplitude: float
    quality: str
    spread: float
    peak_power: float
    coherence: float = math.nan
    envelope_ratio: float = math.nan


class PeriodEstimate(NamedTuple):
    """Result of :func:`zero_crossing_period`: mean and standard deviation of the periods, s."""

    mean_period: float
    std_period: float
    n_periods: int


class SteadyState(NamedTuple):
    """Result of :func:`steady_state_start`.

    t_start: time (s) from which every cycle matches the final cycles, NaN if never.
    settled: whether the last ``n_cycles`` cycles themselves agree within ``rtol``.
    n_cycles: complete cycles from ``t_start`` to the end (0 if not settled).
    period, amplitude: mean period (s) and mean peak-to-peak range (units of y) of the
        reference cycles (the last ``n_cycles``), NaN if there are not enough cycles.
    """

    t_start: float
    settled: bool
    n_cycles: int
    period: float = math.nan
    amplitude: float = math.nan


class GrowthEstimate(NamedTuple):
    """Result of :func:`growth_rate`: rate (1/s), its standard error, R^2 of the log-linear
    fit and the number of envelope points (windows) used."""

    rate: float
    rate_stderr: float
    r2: float
    n_windows: int


class PowerLaw(NamedTuple):
    """Result of :func:`power_law_fit`: y = prefactor * x**exponent, fitted on n points."""

    exponent: float
    exponent_stderr: float
    prefactor: float
    n: int
    r2: float = math.nan


# ---------------------------------------------------------------------------------- helpers


def _series(t, y, min_len: int = 4) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.ndim != 1 or t.shape != y.shape:
        raise ValueError(f"t and y must be 1-D arrays of equal length (got {t.shape}, {y.shape})")
    if t.size < min_len:
        raise ValueError(f"need at least {min_len} samples (got {t.size})")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError("t must be strictly increasing")
    return t, y


def _upward_crossings(t: np.ndarray, d: np.ndarray, hysteresis: float = 0.0) -> np.ndarray:
    """Times where ``d`` crosses 0 upwards, linearly interpolated between samples.

    With ``hysteresis = h > 0`` a crossing counts only if ``d`` went below ``-h`` since the
    previous one and reaches ``+h`` before returning below 0 (a Schmitt trigger); of several
    zero crossings inside the band the last one is kept.
    """
    i = np.flatnonzero((d[:-1] < 0.0) & (d[1:] >= 0.0))
    if h := float(hysteresis):
        idx = np.arange(d.size)
        last_below = np.maximum.accumulate(np.where(d < -h, idx, -1))
        last_above = np.maximum.accumulate(np.where(d > h, idx, -1))
        big = d.size
        next_above = np.minimum.accumulate(np.where(d > h, idx, big)[::-1])[::-1]
        next_below = np.minimum.accumulate(np.where(d < -h, idx, big)[::-1])[::-1]
        ok = (last_below[i] > last_above[i]) & (next_above[i + 1] < next_below[i + 1])
        ok &= next_above[i + 1] < big
        i = i[ok]
        # keep the last candidate before each upward excursion
        if i.size:
            keep = np.append(next_above[i[1:] + 1] != next_above[i[:-1] + 1], True)
            i = i[keep]
    frac = -d[i] / (d[i + 1] - d[i])
    return t[i] + frac * (t[i + 1] - t[i])


def _linear_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """Ordinary least squares y = a + b x -> (b, stderr of b, a, R^2)."""
    xm, ym = x.mean(), y.mean()
    sxx = float(np.sum((x - xm) ** 2))
    b = float(np.sum((x - xm) * (y - ym)) / sxx)
    a = float(ym - b * xm)
    res = y - (a + b * x)
    ssr = float(np.sum(res**2))
    sst = float(np.sum((y - ym) ** 2))
    stderr = math.sqrt(ssr / (x.size - 2) / sxx) if x.size > 2 else math.nan
    r2 = 1.0 - ssr / sst if sst > 0.0 else 1.0
    return b, stderr, a, r2


#: 1 / golden ratio
_INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0


def _golden_min(fun, lo: float, hi: float, *, xatol: float) -> float:
    """Minimum of a unimodal ``fun`` on [lo, hi] by golden-section search (Kiefer 1953): the
    bracket shrinks by 1/phi per evaluation until it is narrower than ``xatol``; returns the
    best point evaluated. (Written here so that no process imports scipy.optimize for it.)"""
    a, b = float(lo), float(hi)
    x1, x2 = b - _INV_PHI * (b - a), a + _INV_PHI * (b - a)
    f1, f2 = fun(x1), fun(x2)
    while b - a > xatol:
        if f1 <= f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - _INV_PHI * (b - a)
            f1 = fun(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + _INV_PHI * (b - a)
            f2 = fun(x2)
    return x1 if f1 <= f2 else x2


def _harmonic_design(tau: np.ndarray, f: float, n_harm: int) -> np.ndarray:
    """Columns 1, tau / tau[-1], cos(2 pi k f tau), sin(2 pi k f tau) for k = 1..n_harm; the
    harmonics by the angle-addition recurrence from k = 1 (one cos and one sin per sample instead
    of 2 n_harm; rounding grows like k eps, < 1e-14 for k <= 6)."""
    a = np.empty((tau.size, 2 + 2 * n_harm))
    a[:, 0] = 1.0
    a[:, 1] = tau / tau[-1]
    ph = 2.0 * np.pi * f * tau
    c1, s1 = np.cos(ph), np.sin(ph)
    c, s = c1, s1
    for k in range(n_harm):
        if k:
            c, s = c * c1 - s * s1, s * c1 + c * s1
        a[:, 2 + 2 * k] = c
        a[:, 3 + 2 * k] = s
    return a


def _harmonic_fit(tau, x, f, n_harm):
    """Least-squares coefficients of :func:`_harmonic_design` columns for x (normal equations:
    the columns are scaled to O(1) and nearly orthogonal over >= 1 period)."""
    a = _harmonic_design(tau, f, n_harm)
    return np.linalg.solve(a.T @ a, a.T @ x), a


def _ssr(f, tau, x, n_harm):
    coef, a = _harmonic_fit(tau, x, f, n_harm)
    return float(np.sum((x - a @ coef) ** 2))


def _parabolic_peak(logp: np.ndarray, k: int) -> float:
    """Fractional index of the vertex of the parabola through logp[k-1..k+1]."""
    if k <= 0 or k >= logp.size - 1:
        return float(k)
    a, b, c = logp[k - 1], logp[k], logp[k + 1]
    den = a - 2.0 * b + c
    return float(k) if den >= 0.0 else k + min(0.5, max(-0.5, 0.5 * (a - c) / den))


# ------------------------------------------------------------------------------- frequency


def frequency_fft(t, y, *, min_cycles: float = 3.0, window: str = "hann", atol: float | None = None,
                  max_spread: float = 0.1, min_coherence: float = 0.8,
                  max_drift: float = 0.2) -> FrequencyEstimate:
    """Fundamental frequency of a uniformly sampled signal, with a verdict on periodicity.

    Parameters: ``t`` (n,) s, uniformly spaced; ``y`` (n,) any units.

    Method (e.g. Quinn, *Estimation of frequency, amplitude and phase from the DFT of a time
    series*, IEEE TSP 45 (1997); Rife & Boorstyn, IEEE TIT 20 (1974) for the least-squares
    step):

    1. remove the least-squares line; multiply by the window (Hann by default); FFT zero-padded
       to ``8 * nextpow2(n)`` points;
    2. take the highest peak at f >= 0.5 / T (T = n dt) and refine it by a parabola through the
       log power of the three bins around it (Gaussian interpolation);
    3. if a line at f_peak / m (m = 3, 2) carries >= 1 % of the peak power and is clear of the
       main lobe, it is the fundamental (period doubling; a fundamental weaker than a harmonic);
    4. refine f by minimizing, within +- 0.5 / T, the residual of the least-squares fit of
       ``c0 + c1 t + sum_k (a_k cos 2 pi k f t + b_k sin 2 pi k f t)``, k <= 6 below Nyquist
       (the maximum-likelihood estimate for a periodic signal in white noise; it removes the
       bias of step 2 for non-integer cycle counts).

    Verdict, in this order (``freq_hz`` is finite only for "periodic"):

    * "not-oscillating": range ``max - min <= atol`` (default ``1e-9 * max(1, |mean|)``), or the
      detrended signal has range <= atol, or ``y`` is monotone (no turning point at all);
    * "too-few-cycles": fewer than one period in the window (the spectrum peaks below 1 / T);
      a random walk usually lands here, being dominated by its lowest frequencies;
    * "not-periodic": spectral ``spread > max_spread`` (power outside the main lobes, half-width
      2 / T for Hann, of the first 10 harmonics of f, over all power of the windowed detrended
      signal), or ``coherence < min_coherence`` (correlation of y(t) with y(t + 1/f)). This
      flags two incommensurate tones of comparable amplitude, chaos and noise;
    * "too-few-cycles": ``cycles = f T < min_cycles``;
    * "transient": the envelope changes by more than ``max_drift`` over the window: the
      per-period ranges, fitted by log-linear least squares, give ``envelope_ratio < 1 -
      max_drift`` or ``> 1 / (1 - max_drift)`` (growth or decay near onset);
    * "periodic" otherwise.

    Accuracy: without noise, ~1e-8 relative for any cycle count >= min_cycles. With white noise
    it is bounded by the Cramer-Rao limit ``std(f) / f ~ sqrt(6 / (SNR n)) / (pi cycles)``
    (Rife & Boorstyn), which this estimator attains: 0.1 % at 3.3 cycles and 20 dB needs about
    n >= 3000 samples. The spectral spread grows with the noise power fraction, so signals with
    SNR below ~10 dB are reported "not-periodic". A second tone at a rational but non-harmonic
    ratio (e.g. 1.5 f) is also reported "not-periodic".
    """
    t, y = _series(t, y, min_len=8)
    if window not in WINDOWS:
        raise ValueError(f"window must be one of {sorted(WINDOWS)} (got {window!r})")
    n = t.size
    dt = (t[-1] - t[0]) / (n - 1)
    if np.max(np.abs(np.diff(t) - dt)) > UNIFORM_RTOL * dt:
        raise ValueError("frequency_fft needs uniformly sampled t")
    span = n * dt
    mean = float(y.mean())
    atol = 1e-9 * max(1.0, abs(mean)) if atol is None else float(atol)
    amplitude = 0.5 * float(y.max() - y.min())
    nan = math.nan

    def verdict(quality, f=nan, spread=nan, power=0.0, coherence=nan, ratio=nan):
        cycles = float(f * span)
        if quality != "periodic":
            f = nan
        return FrequencyEstimate(f, 2.0 * np.pi * f, cycles, amplitude, quality, spread, power,
                                 coherence, ratio)

    tau = t - t[0]
    c1, c0 = np.polyfit(tau, y, 1)
    x = y - (c0 + c1 * tau)
    dy = np.diff(y)
    if 2.0 * amplitude <= atol or np.ptp(x) <= atol or np.all(dy >= 0.0) or np.all(dy <= 0.0):
        return verdict("not-oscillating")

    # 1-2: windowed, zero-padded spectrum and its interpolated peak
    wfun, half_lobe = WINDOWS[window]
    nfft = ZERO_PAD * (1 << int(math.ceil(math.log2(n))))
    power = np.abs(np.fft.rfft(x * wfun(n), nfft)) ** 2
    df = 1.0 / (nfft * dt)
    lo = int(math.ceil(0.5 / span / df))
    k = lo + int(np.argmax(power[lo:]))
    logp = np.log(np.maximum(power, power[k] * 1e-300))
    if k == lo:  # power falls off from DC: no peak above the lowest resolvable frequency
        return verdict("too-few-cycles", k * df)
    f_peak = _parabolic_peak(logp, k) * df

    # 3: a genuine line below the peak at f_peak / m is the fundamental
    lobe = half_lobe / span
    for m in (3, 2):
        fc = f_peak / m
        if fc < 2.0 * lobe or f_peak - fc < 2.0 * lobe:
            continue
        j0, j1 = int((fc - 0.5 / span) / df), int((fc + 0.5 / span) / df) + 1
        j = j0 + int(np.argmax(power[j0:j1]))
        is_line = j0 < j < j1 - 1 and power[j] >= SUBHARMONIC_POWER * power[k]
        if is_line:
            f_peak = _parabolic_peak(logp, j) * df
            break
    if f_peak * span < 1.0:
        return verdict("too-few-cycles", f_peak)

    # 4: least-squares harmonic fit in f (variable projection)
    n_harm = max(1, min(MAX_HARMONICS, int(0.45 / (f_peak * dt)), (n - 4) // 4))
    bounds = (max(f_peak - 0.5 / span, 0.5 * f_peak), f_peak + 0.5 / span)
    f = _golden_min(lambda fr: _ssr(fr, tau, y, n_harm), *bounds, xatol=1e-8 * f_peak)
    if f * span < 1.0:
        return verdict("too-few-cycles", f)
    coef, _ = _harmonic_fit(tau, y, f, n_harm)
    fund_power = 0.5 * float(coef[2] ** 2 + coef[3] ** 2)
    xd = y - (coef[0] + coef[1] * tau / tau[-1])

    # periodicity checks
    freqs = np.arange(power.size) * df
    inside = np.zeros(power.size, dtype=bool)
    for h in range(1, SPREAD_HARMONICS + 1):
        inside |= np.abs(freqs - h * f) <= lobe
    spread = float(1.0 - power[inside].sum() / power.sum())
    period = 1.0 / f
    late = tau <= tau[-1] - period
    with np.errstate(invalid="ignore", divide="ignore"):  # a flat segment gives NaN: flagged
        coherence = float(np.corrcoef(xd[late], np.interp(tau[late] + period, tau, xd))[0, 1])
    if spread > max_spread or not coherence >= min_coherence:
        return verdict("not-periodic", f, spread, fund_power, coherence)
    if f * span < min_cycles:
        return verdict("too-few-cycles", f, spread, fund_power, coherence)

    ratio = _envelope_ratio(tau, xd, f, span)
    if not (1.0 - max_drift <= ratio <= 1.0 / (1.0 - max_drift)) and not math.isnan(ratio):
        return verdict("transient", f, spread, fund_power, coherence, ratio)
    return verdict("periodic", f, spread, fund_power, coherence, ratio)


def _envelope_ratio(tau: np.ndarray, x: np.ndarray, f: float, span: float) -> float:
    """amplitude(end) / amplitude(start) over ``span`` from a log-linear fit of the ranges of
    ``x`` over consecutive whole periods 1/f (NaN with fewer than two periods)."""
    n_blocks = int(f * span)
    if n_blocks < 2:
        return math.nan
    block = np.minimum((tau * f).astype(int), n_blocks)
    ranges = np.array([np.ptp(x[block == b]) for b in range(n_blocks)])
    if not np.all(ranges > 0.0):
        return 0.0
    slope = _linear_fit((np.arange(n_blocks) + 0.5) / f, np.log(ranges))[0]
    return math.exp(slope * span)


# ------------------------------------------------------------------------ periods, steady state


def upward_crossings(t, y, *, level: float | None = None, hysteresis: float = 0.0) -> np.ndarray:
    """Times (s) at which ``y`` crosses ``level`` upwards (default: the mean of y), linearly
    interpolated between samples; ``hysteresis`` is a Schmitt band in units of y (see
    :func:`_upward_crossings`)."""
    t, y = _series(t, y, min_len=2)
    return _upward_crossings(t, y - (y.mean() if level is None else level), hysteresis)


def last_periods(t, y, n: int = 1) -> tuple[float, float]:
    """(t_a, t_b) spanning the last ``n`` full periods of the oscillating signal y(t), from its
    upward crossings of the mean of its last third; the last third of the record when there are
    too few crossings."""
    t, y = _series(t, y, min_len=2)
    tc = upward_crossings(t, y, level=float(y[2 * len(y) // 3:].mean()))
    if tc.size >= n + 1:
        return float(tc[-n - 1]), float(tc[-1])
    return float(t[2 * len(t) // 3]), float(t[-1])


def zero_crossing_period(t, y, *, hysteresis: float = 0.0) -> PeriodEstimate:
    """Mean and standard deviation (ddof=1) of the intervals between upward mean-crossings.

    ``t``, ``y``: (n,) arrays, t in s (need not be uniform). Crossing times are interpolated
    linearly between samples. ``hysteresis`` (fraction of the half range (max-min)/2) turns on
    a Schmitt trigger, so that noise or small harmonic wiggles near the mean do not count as
    extra crossings. Returns NaN periods when fewer than two crossings are found.
    """
    t, y = _series(t, y, min_len=2)
    d = y - y.mean()
    times = _upward_crossings(t, d, hysteresis * 0.5 * np.ptp(y))
    periods = np.diff(times)
    if periods.size == 0:
        return PeriodEstimate(math.nan, math.nan, 0)
    std = float(periods.std(ddof=1)) if periods.size > 1 else math.nan
    return PeriodEstimate(float(periods.mean()), std, int(periods.size))


def steady_state_start(t, y, *, rtol: float = 0.01, n_cycles: int = 4,
                       hysteresis: float = 0.1) -> SteadyState:
    """When an oscillation becomes stationary.

    Criterion: the signal is split into cycles at its upward crossings of the mean of its last
    third (linearly interpolated, Schmitt trigger of ``hysteresis`` times the half range of the
    last third). Each complete cycle i has a period P_i and a range R_i = max - min of the
    samples in it. With P_ref, R_ref the means over the last ``n_cycles`` cycles, a cycle
    matches if ``|P_i - P_ref| <= rtol P_ref`` and ``|R_i - R_ref| <= rtol R_ref``. The signal
    is ``settled`` when the last ``n_cycles`` cycles all match, and ``t_start`` is the start of
    the first cycle from which every following cycle matches.

    A growth or decay slower than ``rtol`` over ``n_cycles`` cycles cannot be told from a
    stationary state; a non-oscillating signal (fewer than ``n_cycles`` cycles) is reported as
    not settled.
    """
    t, y = _series(t, y, min_len=4)
    if n_cycles < 2:
        raise ValueError(f"n_cycles must be >= 2 (got {n_cycles})")
    tail = y[2 * y.size // 3:]
    d = y - tail.mean()
    edges = _upward_crossings(t, d, hysteresis * 0.5 * np.ptp(tail))
    if edges.size < n_cycles + 1:
        return SteadyState(math.nan, False, 0)
    periods = np.diff(edges)
    cycle = np.searchsorted(edges, t, side="right") - 1  # sample -> cycle index
    n = periods.size
    ranges = np.array([np.ptp(y[cycle == i]) if np.any(cycle == i) else 0.0 for i in range(n)])
    p_ref, r_ref = periods[-n_cycles:].mean(), ranges[-n_cycles:].mean()
    ok = (np.abs(periods - p_ref) <= rtol * p_ref) & (np.abs(ranges - r_ref) <= rtol * r_ref)
    if not np.all(ok[-n_cycles:]):
        return SteadyState(math.nan, False, 0, float(p_ref), float(r_ref))
    bad = np.flatnonzero(~ok)
    first = int(bad[-1]) + 1 if bad.size else 0
    return SteadyState(float(edges[first]), True, n - first, float(p_ref), float(r_ref))


# ------------------------------------------------------------------------------------ growth


def _envelope(t: np.ndarray, a: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    """Per window of duration ``width``: the largest interior local maximum of ``a``
    (parabolically refined), or, if there is none (monotone stretch), the largest sample."""
    win = ((t - t[0]) / width).astype(int)
    n_win = int(win[-1]) + 1
    if t[-1] - t[0] - (n_win - 1) * width < 0.5 * width:  # drop a short last window
        n_win -= 1
    peak = np.zeros(a.size, dtype=bool)
    peak[1:-1] = (a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:])
    bounds = np.searchsorted(win, np.arange(n_win + 1))
    te, ae = [], []
    for i0, i1 in zip(bounds[:-1], bounds[1:]):
        if i1 - i0 < 2:
            continue
        seg = np.arange(i0, i1)
        interior = seg[peak[seg] & (seg > i0) & (seg < i1 - 1)]
        if interior.size:
            j = int(interior[np.argmax(a[interior])])
            ya, yb, yc = a[j - 1], a[j], a[j + 1]
            den = ya - 2.0 * yb + yc
            delta = 0.5 * (ya - yc) / den if den < 0.0 else 0.0
            te.append(t[j] + delta * (t[j + 1] - t[j - 1]) / 2.0)
            ae.append(yb - 0.25 * (ya - yc) * delta)
        else:
            j = i0 + int(np.argmax(a[i0:i1]))
            te.append(t[j])
            ae.append(a[j])
    return np.asarray(te), np.asarray(ae)


def growth_rate(t, a, *, t_min: float | None = None) -> GrowthEstimate:
    """Exponential growth rate (1/s) of the envelope of an amplitude signal.

    ``t`` (n,) s; ``a`` (n,) amplitude, e.g. the distance from the base state (its absolute
    value is used, so a signed oscillation also works); samples with ``t < t_min`` are ignored.

    Method: (i) a first envelope from fixed windows of a tenth of the duration gives a rough
    rate s0; (ii) the period P is the mean spacing of upward mean-crossings (Schmitt trigger at
    10 % of the half range) of ``|a| exp(-s0 t)``, which is roughly stationary; if at least
    three periods of >= 4 samples fit in the record and the ripple of ``|a| exp(-s0 t)``
    exceeds 0.1 % of its maximum, the windows are 2 P long (at most a third of the record),
    else a tenth of the duration (monotone signals); (iii) in each window the largest interior
    local maximum, refined by a parabola through three samples (or the largest sample when
    there is none), gives a point (t_k, A_k); (iv) ordinary least squares
    ``log A_k = c + rate t_k`` with the usual standard error of the slope. Points with
    A_k <= 0 are dropped; rate is NaN with fewer than three points.
    """
    t, a = _series(t, a, min_len=8)
    if t_min is not None:
        keep = t >= t_min
        t, a = t[keep], a[keep]
        if t.size < 8:
            raise ValueError(f"fewer than 8 samples after t_min = {t_min}")
    a = np.abs(a)
    span = t[-1] - t[0]
    dt = span / (t.size - 1)

    width = span / 10.0
    te, ae = _envelope(t, a, width)
    good = ae > 0.0
    if np.count_nonzero(good) >= 3:
        s0 = _linear_fit(te[good], np.log(ae[good]))[0]
        z = a * np.exp(-s0 * (t - t[0]))
        d = z - z.mean()
        edges = _upward_crossings(t, d, 0.1 * 0.5 * np.ptp(z))
        # a ripple below 0.1 % of the signal is rounding or noise on a monotone signal
        if edges.size >= 4 and np.ptp(z) > 1e-3 * np.max(z):
            period = float(np.mean(np.diff(edges)))
            if period >= 4.0 * dt and 3.0 * period <= span:
                width = min(2.0 * period, span / 3.0)
                te, ae = _envelope(t, a, width)
    good = ae > 0.0
    n_win = int(np.count_nonzero(good))
    if n_win < 3:
        return GrowthEstimate(math.nan, math.nan, math.nan, n_win)
    rate, stderr, _, r2 = _linear_fit(te[good], np.log(ae[good]))
    return GrowthEstimate(rate, stderr, r2, n_win)


# ------------------------------------------------------------------------------- power law


def power_law_fit(x, y) -> PowerLaw:
    """Fit ``y = prefactor * x**exponent`` by least squares of ``log y = log prefactor +
    exponent log x`` (ordinary least squares); pairs with a non-finite or non-positive x or y
    are dropped. ``exponent_stderr`` is the standard error of the slope (NaN for 2 points).
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same size (got {x.size}, {y.size})")
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0.0) & (y > 0.0)
    n = int(np.count_nonzero(ok))
    if n < 2 or np.ptp(x[ok]) == 0.0:
        return PowerLaw(math.nan, math.nan, math.nan, n)
    slope, stderr, intercept, r2 = _linear_fit(np.log(x[ok]), np.log(y[ok]))
    return PowerLaw(slope, stderr, math.exp(intercept), n, r2)


# ------------------------------------------------------------------------------ 3D motion
MOTIONS = ("static", "planar-flapping", "whirling", "periodic-3d", "quasi-periodic", "chaotic")


class Motion(NamedTuple):
    """Result of :func:`classify_motion`: ``motion`` one of :data:`MOTIONS`; ``freq_hz`` the
    fundamental (Hz; for whirling the rotation frequency), ``freq2_hz`` a second, independent
    frequency (quasi-periodic only, else NaN); ``amplitude`` the largest half range of the
    transverse motion (units of the path); ``planarity`` sqrt(lambda_2 / lambda_1) of the
    transverse covariance (0: a line, 1: isotropic); ``roundness`` std / mean of the distance
    from the mean position (0: a circle)."""

    motion: str
    freq_hz: float
    freq2_hz: float
    amplitude: float
    planarity: float
    roundness: float


def classify_motion(t, path, *, atol: float, planar_tol: float = 0.02,
                    round_tol: float = 0.05) -> Motion:
    """What a material point does in 3D over a (steady) window.

    ``t`` (n,) s, uniform; ``path`` (n, 3) positions; the x axis is the rod's axis (the clamp
    tangent, or the chord), so the transverse motion is (y, z). ``atol``: below this half range
    the point is ``static``. Rules, in this order:

    * planar-flapping: the transverse motion lies on a line through the mean (planarity <
      ``planar_tol``), whatever plane that line spans with the x axis;
    * whirling: a rotating wave, the point circles the axis: the distance from the mean position
      is nearly constant (roundness < ``round_tol``) and the polar angle winds monotonically;
      the frequency is the winding rate;
    * otherwise the two principal transverse components are analysed by :func:`frequency_fft`:
      both periodic with commensurate frequencies (ratio p/q, q <= 4, within 1 %) is
      ``periodic-3d`` (e.g. an elliptic or figure-8 path out of plane), two periodic but
      incommensurate components is ``quasi-periodic``; a component that is not periodic makes
      it ``chaotic`` (or a motion that has not settled: the caller decides how long to wait).
    """
    t = np.asarray(t, float)
    path = np.asarray(path, float)
    if path.ndim != 2 or path.shape[1] != 3 or path.shape[0] != t.size:
        raise ValueError(f"path must be (n, 3) with n = len(t) (got {path.shape})")
    yz = path[:, 1:] - path[:, 1:].mean(axis=0)
    lam, vec = np.linalg.eigh(np.cov(yz.T))
    major, minor = yz @ vec[:, 1], yz @ vec[:, 0]
    amplitude = 0.5 * float(max(np.ptp(major), np.ptp(minor)))
    planarity = float(math.sqrt(max(lam[0], 0.0) / lam[1])) if lam[1] > 0 else 0.0
    rad = np.hypot(yz[:, 0], yz[:, 1])
    roundness = float(rad.std() / rad.mean()) if rad.mean() > 0 else math.inf
    nan = math.nan
    if amplitude <= atol:
        return Motion("static", nan, nan, amplitude, planarity, roundness)
    fa = frequency_fft(t, major)
    if planarity < planar_tol:
        return Motion("planar-flapping", fa.freq_hz, nan, amplitude, planarity, roundness)
    ang = np.unwrap(np.arctan2(yz[:, 1], yz[:, 0]))
    dang = np.diff(ang)
    if roundness < round_tol and (np.all(dang > 0) or np.all(dang < 0)):
        f_rot = abs(ang[-1] - ang[0]) / (2 * math.pi * (t[-1] - t[0]))
        return Motion("whirling", float(f_rot), nan, amplitude, planarity, roundness)
    fb = frequency_fft(t, minor)
    if fa.quality != "periodic" or fb.quality != "periodic":
        return Motion("chaotic", fa.freq_hz, fb.freq_hz, amplitude, planarity, roundness)
    lo, hi = sorted((fa.freq_hz, fb.freq_hz))
    ratio = hi / lo
    commensurate = any(abs(ratio * q - round(ratio * q)) < 0.01 * q for q in range(1, 5))
    if commensurate:
        return Motion("periodic-3d", lo, nan, amplitude, planarity, roundness)
    return Motion("quasi-periodic", fa.freq_hz, fb.freq_hz, amplitude, planarity, roundness)

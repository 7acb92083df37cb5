"""Observables against synthetic signals with known answers (frequency, rate, exponent)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rodsweep.observables import (
    QUALITIES,
    frequency_fft,
    growth_rate,
    last_periods,
    power_law_fit,
    steady_state_start,
    upward_crossings,
    zero_crossing_period,
)


def periodic_signal(f, cycles, dt, snr_db=None, seed=0, offset=2.0):
    """A sin(2 pi f t + phi) with 2nd and 3rd harmonics, plus white noise at snr_db."""
    rng = np.random.default_rng(seed)
    t = 3.0 + np.arange(int(round(cycles / f / dt))) * dt
    phi = rng.uniform(0.0, 2.0 * np.pi)
    w = 2.0 * np.pi * f
    y = 1.3 * np.sin(w * t + phi) + 0.4 * np.sin(2 * w * t + 0.3) + 0.2 * np.cos(3 * w * t)
    if snr_db is not None:
        y = y + rng.normal(0.0, math.sqrt(np.var(y) / 10 ** (snr_db / 10)), t.size)
    return t, y + offset


# ---------------------------------------------------------------------------- frequency_fft


@pytest.mark.parametrize("cycles", [3.3, 4.7, 8.5, 17.25, 33.3, 69.9])
def test_frequency_noisy_harmonic_signal_within_0p1_percent(cycles):
    # ~3300+ samples: the Cramer-Rao bound at 20 dB is then well below 0.1 % (docstring)
    f = 0.1 if cycles < 10 else 1.0 / 3.0
    t, y = periodic_signal(f, cycles, dt=0.01, snr_db=20.0, seed=int(10 * cycles))
    est = frequency_fft(t, y)
    assert est.quality == "periodic"
    assert est.freq_hz == pytest.approx(f, rel=1e-3)
    assert est.omega == pytest.approx(2 * np.pi * est.freq_hz)
    assert est.cycles == pytest.approx(cycles, rel=1e-3)
    assert est.amplitude == pytest.approx(0.5 * np.ptp(y))
    assert est.spread < 0.05
    assert est.peak_power == pytest.approx(0.5 * 1.3**2, rel=0.05)


@pytest.mark.parametrize("f, cycles, dt", [(2.0, 3.3, 0.1 / 3), (0.05, 3.7, 0.1), (4.0, 41.5, 0.01),
                                           (0.5, 12.25, 0.05)])
def test_frequency_clean_signal_is_exact(f, cycles, dt):
    t, y = periodic_signal(f, cycles, dt)
    est = frequency_fft(t, y)
    assert est.quality == "periodic"
    assert est.freq_hz == pytest.approx(f, rel=1e-6)


def test_frequency_weak_fundamental_below_strong_harmonic():
    t = np.arange(0.0, 40.0, 0.01)
    y = np.sin(2 * np.pi * 1.0 * t) + 0.2 * np.sin(2 * np.pi * 0.5 * t + 1.0)
    est = frequency_fft(t, y)
    assert est.quality == "periodic"
    assert est.freq_hz == pytest.approx(0.5, rel=1e-6)


def test_frequency_flat_signals_are_not_oscillating():
    t = np.arange(0.0, 40.0, 0.01)
    for y in (np.full(t.size, 3.0), 5.0 + 1e-12 * np.sin(2 * np.pi * 0.5 * t), 2.0 + 0.1 * t,
              np.exp(-t / 5.0)):
        est = frequency_fft(t, y)
        assert est.quality == "not-oscillating"
        assert math.isnan(est.freq_hz) and math.isnan(est.omega)


@pytest.mark.parametrize("ratio", [0.5, 1.0])
@pytest.mark.parametrize("tone", [(1 + 5**0.5) / 2, 2**0.5])
def test_frequency_quasi_periodic_is_flagged(ratio, tone):
    t = np.arange(0.0, 40.0, 0.01)
    y = np.sin(2 * np.pi * 0.5 * t) + ratio * np.sin(2 * np.pi * 0.5 * tone * t + 1.0)
    est = frequency_fft(t, y)
    assert est.quality == "not-periodic"
    assert math.isnan(est.freq_hz)
    assert est.spread > 0.1


def test_frequency_white_noise_and_chaos_are_not_periodic():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 40.0, 0.01)
    assert frequency_fft(t, rng.normal(size=t.size)).quality == "not-periodic"

    def lorenz(_, u):
        x, y, z = u
        return [10.0 * (y - x), x * (28.0 - z) - y, x * y - 8.0 / 3.0 * z]

    sol = solve_ivp(lorenz, (0.0, 50.0), [1.0, 1.0, 1.0], t_eval=np.arange(10.0, 50.0, 0.01),
                    rtol=1e-8, atol=1e-8)
    for channel in sol.y:
        est = frequency_fft(sol.t, channel)
        assert est.quality == "not-periodic" and math.isnan(est.freq_hz)


def test_frequency_random_walk_gives_no_frequency():
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 40.0, 0.01)
    for _ in range(6):
        est = frequency_fft(t, np.cumsum(rng.normal(size=t.size)))
        assert est.quality in ("not-periodic", "too-few-cycles")
        assert math.isnan(est.freq_hz)


@pytest.mark.parametrize("sigma", [-0.2, -0.01, 0.01, 0.2])
def test_frequency_growing_or_decaying_is_transient(sigma):
    # |sigma| T = 0.4 is a 33 % decay or a 49 % growth over the window
    t = np.arange(0.0, 40.0, 0.01)
    est = frequency_fft(t, np.exp(sigma * t) * np.sin(2 * np.pi * 0.5 * t))
    assert est.quality == "transient"
    assert math.isnan(est.freq_hz)
    assert math.log(est.envelope_ratio) == pytest.approx(sigma * 40.0, rel=0.05)


def test_frequency_slow_drift_below_threshold_is_periodic():
    t = np.arange(0.0, 40.0, 0.01)
    est = frequency_fft(t, np.exp(-0.002 * t) * np.sin(2 * np.pi * 0.5 * t))
    assert est.quality == "periodic"
    assert est.freq_hz == pytest.approx(0.5, rel=1e-4)


@pytest.mark.parametrize("cycles", [0.4, 1.5, 2.5])
def test_frequency_too_few_cycles(cycles):
    t = np.arange(0.0, 40.0, 0.01)
    est = frequency_fft(t, np.sin(2 * np.pi * cycles / 40.0 * t + 0.3))
    assert est.quality == "too-few-cycles"
    assert math.isnan(est.freq_hz)
    # the same signal passes when the caller accepts fewer cycles
    if cycles > 2:
        relaxed = frequency_fft(t, np.sin(2 * np.pi * cycles / 40.0 * t + 0.3), min_cycles=2.0)
        assert relaxed.quality == "periodic"
        assert relaxed.freq_hz == pytest.approx(cycles / 40.0, rel=1e-6)


def test_frequency_rejects_bad_input():
    t = np.arange(0.0, 10.0, 0.01)
    with pytest.raises(ValueError, match="window"):
        frequency_fft(t, np.sin(t), window="kaiser")
    with pytest.raises(ValueError, match="uniform"):
        frequency_fft(t**1.1, np.sin(t))
    with pytest.raises(ValueError, match="finite"):
        frequency_fft(t, np.full(t.size, np.nan))
    with pytest.raises(ValueError, match="equal length"):
        frequency_fft(t, np.sin(t[:-1]))
    assert set(QUALITIES) >= {"periodic", "not-oscillating", "not-periodic", "too-few-cycles"}


# ------------------------------------------------------------------------ zero crossings


def test_zero_crossing_period():
    t = np.arange(0.0, 50.0, 0.01)
    mean, std, n = zero_crossing_period(t, 2.0 + np.sin(2 * np.pi * t / 1.7))
    assert mean == pytest.approx(1.7, rel=1e-6)
    assert std < 1e-5 and n in (28, 29)  # 29.4 periods in the record
    noisy = np.sin(2 * np.pi * t / 1.7) + np.random.default_rng(0).normal(0.0, 0.05, t.size)
    est = zero_crossing_period(t, noisy, hysteresis=0.2)
    assert est.mean_period == pytest.approx(1.7, rel=2e-3) and est.n_periods in (28, 29)
    assert zero_crossing_period(t, noisy).n_periods > 40  # without hysteresis noise adds crossings
    assert zero_crossing_period(t, t).n_periods == 0


# -------------------------------------------------------------------------- steady state


def test_steady_state_after_saturating_growth():
    t = np.arange(0.0, 120.0, 0.01)
    envelope = np.tanh(np.exp(0.25 * (t - 30.0)))
    period = 1.0 / 0.7
    for y in (envelope * np.sin(2 * np.pi * t / period),
              envelope * np.sin(2 * np.pi * t / period)
              + 0.3 * envelope**2 * np.sin(4 * np.pi * t / period)):
        ss = steady_state_start(t, y, rtol=0.01)
        assert ss.settled
        t_99 = t[np.argmax(envelope > 0.99)]  # envelope within rtol of its limit
        assert t_99 - period <= ss.t_start <= t_99 + 2 * period
        assert ss.period == pytest.approx(period, rel=1e-4)
        assert ss.n_cycles == pytest.approx((t[-1] - ss.t_start) / period, abs=1.0)


def test_steady_state_stationary_growing_and_flat():
    t = np.arange(0.0, 60.0, 0.01)
    w = 2 * np.pi * 0.7
    ss = steady_state_start(t, np.sin(w * t))
    assert ss.settled and ss.t_start < 1.0 / 0.7
    for y in (np.exp(0.02 * t) * np.sin(w * t), np.exp(-0.1 * t) * np.sin(w * t), np.ones(t.size)):
        ss = steady_state_start(t, y)
        assert not ss.settled and math.isnan(ss.t_start) and ss.n_cycles == 0


# ----------------------------------------------------------------------------- growth rate


@pytest.mark.parametrize("sigma", [-0.2, -0.01, 0.0, 0.01, 0.2])
def test_growth_rate_oscillating_and_monotone(sigma):
    t = np.arange(0.0, 100.0, 0.01)
    w = 2 * np.pi * 0.7
    signals = {
        "signed": np.exp(sigma * t) * np.sin(w * t),
        "distance": np.exp(sigma * t) * np.abs(np.sin(w * t) + 0.3 * np.sin(2 * w * t + 1.0)),
        "offset": np.exp(sigma * t) * (1.5 + np.sin(w * t)),
        "monotone": 3.0 * np.exp(sigma * t),
    }
    for name, a in signals.items():
        g = growth_rate(t, a)
        if sigma == 0.0:
            assert abs(g.rate) < 2e-3, name
        else:
            assert g.rate == pytest.approx(sigma, rel=0.02), name
            assert g.r2 > 0.99
        assert g.n_windows >= 3 and g.rate_stderr < 1e-3


def test_growth_rate_noisy_long_period_and_t_min():
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 400.0, 0.1)
    a = np.exp(0.01 * t) * np.sin(2 * np.pi * t / 30.0) * (1 + 0.01 * rng.normal(size=t.size))
    g = growth_rate(t, a)
    assert g.rate == pytest.approx(0.01, rel=0.02)
    assert abs(g.rate - 0.01) < 5 * g.rate_stderr + 1e-4
    # an early transient with another rate is excluded by t_min
    t = np.arange(0.0, 100.0, 0.01)
    a = np.where(t < 40.0, np.exp(-0.1 * (t - 40.0)), np.exp(0.05 * (t - 40.0))) * np.sin(5.0 * t)
    assert growth_rate(t, a, t_min=45.0).rate == pytest.approx(0.05, rel=0.02)


# ------------------------------------------------------------------------------- power law


def test_power_law_exact_and_noisy():
    x = np.geomspace(1.0, 50.0, 12)
    fit = power_law_fit(x, 3.0 * x ** (5.0 / 6.0))
    assert fit.exponent == pytest.approx(5.0 / 6.0, abs=1e-12)
    assert round(fit.exponent, 4) == 0.8333
    assert fit.prefactor == pytest.approx(3.0) and fit.n == 12
    rng = np.random.default_rng(3)
    x = np.geomspace(1.0, 100.0, 40)
    fit = power_law_fit(x, 2.0 * x**1.5 * np.exp(0.05 * rng.normal(size=x.size)))
    assert abs(fit.exponent - 1.5) < 3.0 * fit.exponent_stderr
    assert 0.0 < fit.exponent_stderr < 0.02


def test_power_law_drops_invalid_points():
    x = [0.0, -1.0, np.nan, 1.0, 2.0, 4.0, np.inf]
    fit = power_law_fit(x, [1.0, 1.0, 1.0, 2.0, 4.0, 8.0, 3.0])
    assert fit.n == 3 and fit.exponent == pytest.approx(1.0) and fit.prefactor == pytest.approx(2.0)
    assert math.isnan(power_law_fit([1.0], [1.0]).exponent)


# ------------------------------------------------------------------------------- integrals


def test_upward_crossings_and_last_periods_of_a_sine():
    # sin(2 pi f t + phi) crosses its mean upwards at t_k = (k - phi / (2 pi)) / f
    f, phi = 0.37, 0.8
    t = np.linspace(0.0, 30.0, 30001)
    y = 2.0 + np.sin(2 * np.pi * f * t + phi)
    exact = (np.arange(1, 12) - phi / (2 * np.pi)) / f
    exact = exact[exact < t[-1]]
    got = upward_crossings(t, y, level=2.0)
    assert got.size == exact.size
    assert np.max(np.abs(got - exact)) < 1e-6
    ta, tb = last_periods(t, y, 2)   # crossings of the tail mean: spacing exact, offset small
    assert tb - ta == pytest.approx(2.0 / f, rel=1e-5)
    assert tb == pytest.approx(exact[-1], abs=0.05)


"""rodsweep.solve.roots.brent_root against closed-form roots and scipy's brentq (an independent
implementation of the same method), and observables' golden-section search against a closed-form
minimum."""

import math

import pytest
from scipy.optimize import brentq

from rodsweep.observables import _golden_min
from rodsweep.solve.roots import RootError, brent_root

CASES = [
    (lambda x: x**3 - 2 * x - 5, 2.0, 3.0),          # Wallis' cubic
    (lambda x: math.cos(x) - x, 0.0, 1.0),            # Dottie number
    (lambda x: math.exp(x) - 1e-3, -20.0, 5.0),       # root ln 1e-3
    (lambda x: math.tanh(50 * (x - 0.3)), -1.0, 1.0),  # steep: root 0.3
    (lambda x: x, -1.0, 2.0),
]
EXACT = [None, None, math.log(1e-3), 0.3, 0.0]


@pytest.mark.parametrize("k", range(len(CASES)))
def test_brent_root_finds_the_root_in_as_few_evaluations_as_scipy(k):
    f, a, b = CASES[k]
    calls = []
    r = brent_root(lambda x: calls.append(x) or f(x), a, b, xtol=1e-12)
    r_ref, info = brentq(f, a, b, xtol=1e-12, full_output=True)
    assert abs(f(r)) < 1e-10
    assert abs(r - r_ref) <= 2e-12
    if EXACT[k] is not None:
        assert abs(r - EXACT[k]) <= 2e-12
    assert len(calls) <= info.function_calls + 1


def test_brent_root_needs_a_sign_change_and_accepts_an_exact_end():
    with pytest.raises(RootError, match="opposite signs"):
        brent_root(lambda x: x * x + 1, -1.0, 1.0)
    assert brent_root(lambda x: x - 2.0, 2.0, 5.0) == 2.0


def test_golden_section_finds_a_closed_form_minimum():
    x = _golden_min(lambda x: (x - 0.123456789) ** 2, 0.0, 1.0, xatol=1e-10)
    assert abs(x - 0.123456789) < 1e-9
    # maximum of sin at pi/2 (a flat top: round-off limits x to about sqrt(eps) there)
    x = _golden_min(lambda x: -math.sin(x), 0.0, 3.0, xatol=1e-7)
    assert abs(x - math.pi / 2) < 1e-7

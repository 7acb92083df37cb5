"""Scalar root finding: Brent's method, written here so that the solve layer does not import
``scipy.optimize`` (about 0.2 s of every worker's and every CLI process's start-up, for one
function; docs/performance.md section 6.1).

Brent, R. P. (1973), *Algorithms for Minimization without Derivatives*, Prentice-Hall, ch. 4
("zero"): inverse quadratic interpolation or the secant step when it stays inside the bracket
and shrinks it fast enough, else bisection; the bracket [b, c] always holds a sign change.
"""

from __future__ import annotations

import math
from collections.abc import Callable


class RootError(ValueError):
    """The interval does not bracket a root, or the iteration did not converge."""


def brent_root(f: Callable[[float], float], a: float, b: float, *, xtol: float = 1e-12,
               rtol: float = 4 * 2.0 ** -52, maxiter: int = 100) -> float:
    """A root of ``f`` in [a, b] (``f(a)`` and ``f(b)`` of opposite signs, or one of them 0),
    to within ``xtol + rtol |x|``. Raises :class:`RootError` when [a, b] does not bracket a sign
    change or after ``maxiter`` evaluations. Same contract as ``scipy.optimize.brentq``."""
    fa, fb = float(f(a)), float(f(b))
    if fa == 0.0:
        return float(a)
    if fb == 0.0:
        return float(b)
    if not (math.isfinite(fa) and math.isfinite(fb)) or (fa > 0) == (fb > 0):
        raise RootError(f"f(a) and f(b) must have opposite signs (f({a:g}) = {fa:g}, "
                        f"f({b:g}) = {fb:g})")
    c, fc = a, fa
    d = e = b - a
    for _ in range(maxiter):
        if (fb > 0) == (fc > 0):          # keep the sign change between b and c
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):             # b is the best estimate so far
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 0.5 * (xtol + rtol * abs(b))
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return float(b)
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:                    # secant
                p, q = 2.0 * m * s, 1.0 - s
            else:                         # inverse quadratic interpolation
                q, r = fa / fc, fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e, d = d, p / q           # accept the interpolation
            else:
                d = e = m                 # bisect
        else:
            d = e = m
        a, fa = b, fb
        b += d if abs(d) > tol else math.copysign(tol, m)
        fb = float(f(b))
        if not math.isfinite(fb):
            raise RootError(f"f({b:g}) is not finite")
    raise RootError(f"no convergence in {maxiter} evaluations")

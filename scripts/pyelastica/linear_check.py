#!/usr/bin/env python
"""Independent sanity check of the PyElastica runs (not rodsweep): eigenvalues of the
linearised Leipholz cantilever with uniform normal drag,

    m w_tt + c_n w_t + EI w'''' + F (L - s) w'' = 0,
    w(0) = w'(0) = 0,  w''(L) = w'''(L) = 0,

by second-order finite differences (ghost nodes) on N intervals and Richardson
extrapolation in h. The normal drag is uniform and proportional to the mass, so with
K v = mu v the eigenvalues are lambda = -c_n/(2m) +- sqrt(c_n^2/(4 m^2) - mu/m).
Prints the least stable eigenvalue (sigma = Re, omega = |Im|) for the requested F and the
flutter threshold with and without drag.

    python scripts/pyelastica/linear_check.py --F 5 1
"""

import argparse

import numpy as np

L, M, EI, C_N = 8.0, 0.2019, 4.24e-10 * 68.95e9, 0.48


def stiffness(F, N):
    h = L / N
    s = np.arange(N + 3) * h  # nodes 0..N (+2 ghosts handled below)
    n = N  # unknowns w_1..w_N
    # full-row operator on extended vector w_{-1..N+2}; build map from unknowns
    # ghost relations: w_{-1} = w_1, w_0 = 0, w_{N+1} = 2 w_N - w_{N-1},
    # w_{N+2} = 2 w_{N+1} - 2 w_{N-1} + w_{N-2}
    def ext_map():
        P = np.zeros((N + 4, n))  # index j <-> w_{j-1}
        for i in range(1, N + 1):
            P[i + 1, i - 1] = 1.0
        P[0] = P[2]  # w_{-1} = w_1
        P[N + 2] = 2 * P[N + 1] - P[N]
        P[N + 3] = 2 * P[N + 2] - 2 * P[N] + P[N - 1]
        return P

    P = ext_map()
    K = np.zeros((n, n))
    for i in range(1, N + 1):
        j = i + 1  # position of w_i in the extended vector
        d4 = (P[j - 2] - 4 * P[j - 1] + 6 * P[j] - 4 * P[j + 1] + P[j + 2]) / h**4
        d2 = (P[j - 1] - 2 * P[j] + P[j + 1]) / h**2
        K[i - 1] = EI * d4 + F * (L - s[i]) * d2
    return K


def spectrum(F, N, c=C_N):
    mu = np.linalg.eigvals(stiffness(F, N))
    a = c / (2 * M)
    root = np.sqrt(a * a - mu / M + 0j)
    lam = np.concatenate([-a + root, -a - root])
    return lam[np.lexsort((np.abs(lam.imag), -np.round(lam.real, 6)))]


def eig(F, N, c=C_N):
    return spectrum(F, N, c)[0]


def eig_extrap(F, c=C_N, N=(200, 400)):
    l1, l2 = eig(F, N[0], c), eig(F, N[1], c)
    return l2 + (l2 - l1) / 3.0  # O(h^2) Richardson


def threshold(c, lo=30.0, hi=90.0):
    f = lambda q: eig_extrap(q * EI / L**3, c, N=(100, 200)).real
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--F", type=float, nargs="*", default=[5.0, 1.0])
    ap.add_argument("--threshold", action="store_true")
    a = ap.parse_args()
    for F in a.F:
        lam = eig_extrap(F)
        print(f"F = {F} N/m (F L^3/EI = {F * L**3 / EI:.2f}): sigma = {lam.real:.5f} 1/s, omega = {abs(lam.imag):.5f} rad/s")
        sp = spectrum(F, 400)[:6]
        print("   six least stable (N=400):", ", ".join(f"{z.real:.4f}{z.imag:+.4f}i" for z in sp))
    if a.threshold:
        print(f"F_cr L^3/EI, no drag: {threshold(1e-6):.3f}; c_n = {C_N}: {threshold(C_N):.3f}")

"""Where the integrator fails: a map over rho_inf, dt and N, and an explicit baseline.

1. Nonlinear scene: FF, slack 0.3, F = 20 N/m, Morrison drag, started at rest from the F = 0
   buckled base state (the static branch under F has folded, so the rod moves far at once),
   T_SIM seconds simulated (at most MAX_STEPS steps for the smallest dt). Each (N, rho_inf, dt)
   is classified, first match wins:
     newton-failed   the run stopped with status newton-failed (after 16 sub-steps)
     blow-up         status not-finite/singular, non-finite output or |r| > 2 L
     energy-growth   max of E_B + E_K - E(0) - (W_F - D + W_pert) > 2% of the energy scale
                     (max |W_F| + max D + max |E - E(0)|): energy created beyond the follower work
     energy-loss     the same residual < -2%: numerical dissipation beyond the drag
     spurious-damping  the free vibration of the first cantilever mode (no load, no drag)
                     loses > 1% of its amplitude over 10 periods at this (rho_inf, dt)
     ok
2. Spurious damping: the unloaded cantilever started in its first mode (tip 1e-3 L), 10
   periods simulated at N = 50 for dt >= 3e-3 (measured); for every dt the decay predicted by
   the scalar generalized-alpha recurrence of rod2d.step at Omega = omega_1 dt (theory).
3. Explicit baseline: velocity Verlet with RATTLE on the same discrete rod (node masses m w_i,
   segment lengths held exactly by multipliers solved by Newton on the tridiagonal constraint
   system, bending energy EI phi^2 / (2h) of the turning angles plus EI theta_0^2 / h at the
   clamp; no rotary inertia). Largest stable dt for N = 25..200 by bisection on the unloaded
   cantilever started in mode 1 with 1e-6 rad noise: unstable = energy > 1.5 E(0), non-finite,
   or the constraint Newton fails, within EXPLICIT_STEPS steps.

Usage: python scripts/stability_map.py [--quick]
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")   # one core: the goals are per core and the machine is shared
import argparse
import math
import sys
import time

import numpy as np
from numba import njit

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import figure, loglog_slope, md_table, provenance, save_fig, write_json, write_md  # noqa: E402

from rodsweep.model.kernels import rod2d as K  # noqa: E402
from rodsweep.solve.statics import base_state# noqa: E402
from rodsweep.model.solver import Solver# noqa: E402
from rodsweep.model.state import from_angles, rest_state# noqa: E402
from rodsweep.solve.integrate import integrate, warm_up# noqa: E402
from rodsweep.model.scene import paper_scene  # noqa: E402

T_SIM = 10.0
MAX_STEPS = 5000
EXPLICIT_STEPS = 4000
BETA1 = 1.8751  # beta_1 L, first cantilever mode
MODES = ["ok", "spurious-damping", "energy-loss", "energy-growth", "newton-failed", "blow-up"]
COLORS = {"ok": "tab:green", "spurious-damping": "gold", "energy-loss": "tab:cyan",
          "energy-growth": "tab:orange", "newton-failed": "tab:red", "blow-up": "black"}


# ------------------------------------------------------------------ implicit (rodsweep)
def nonlinear_point(N, rho, dt, eq_u):
    sc = paper_scene("FF", slack=0.3, F=20.0, drag="morrison")
    t_end = min(T_SIM, MAX_STEPS * dt)
    t0 = time.perf_counter()
    tr = integrate(sc, rest_state(eq_u), solver=Solver(n_elements=N, dt=dt, rho_inf=rho),
                   t_end=t_end, save_dt=max(dt, t_end / 300))
    wall = time.perf_counter() - t0
    L = sc.rod.L
    finite = np.all(np.isfinite(tr.x)) and np.all(np.isfinite(tr.y)) and np.all(np.isfinite(tr.E_K))
    res = tr.energy_residual if finite and len(tr.t) > 1 else np.array([np.nan])
    e = tr.E_B + tr.E_K
    scale = (np.abs(tr.W_F).max() + np.abs(tr.D).max() + np.abs(e - e[0]).max()) if finite else np.nan
    rel_max = float(np.nanmax(res) / scale) if finite else np.nan
    rel_min = float(np.nanmin(res) / scale) if finite else np.nan
    if tr.status == "newton-failed":
        mode = "newton-failed"
    elif tr.status != "ok" or not finite or max(np.abs(tr.x).max(), np.abs(tr.y).max()) > 2 * L:
        mode = "blow-up"
    elif rel_max > 0.02:
        mode = "energy-growth"
    elif rel_min < -0.02:
        mode = "energy-loss"
    else:
        mode = "ok"
    return {"N": N, "rho_inf": rho, "dt": dt, "t_end": t_end, "t_reached": float(tr.t[-1]) if len(tr.t) else 0.0,
            "status": tr.status, "energy_res_max": rel_max, "energy_res_min": rel_min,
            "iters_per_step": tr.newton_iterations / max(tr.steps, 1), "retried": tr.retried_steps,
            "wall_s": wall, "mode": mode}


def mode1_angles(N, amp_tip):
    """Segment angles of the first cantilever mode, tip deflection amp_tip * L."""
    b = BETA1
    sig = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    s = (np.arange(N) + 0.5) / N
    phi = lambda x: np.cosh(b * x) - np.cos(b * x) - sig * (np.sinh(b * x) - np.sin(b * x))
    dphi = b * (np.sinh(b * s) + np.sin(b * s) - sig * (np.cosh(b * s) - np.cos(b * s)))
    return amp_tip * dphi / phi(1.0)


def galpha_decay(rho, Omega):
    """|lambda| of the physical root of rod2d.step's recurrence for x'' = -w^2 x, Omega = w dt."""
    am, af, g, b = K.galpha_coefficients(rho)
    # unknowns at n+1: x, v, a, acc; state z = (x, v, a, acc); w = 1, dt = Omega
    dt = Omega
    A = np.zeros((4, 4))
    Bm = np.zeros((4, 4))
    # x1 - dt^2 b a1 = x0 + dt v0 + dt^2 (0.5 - b) a0
    A[0, 0], A[0, 2] = 1.0, -dt * dt * b
    Bm[0, 0], Bm[0, 1], Bm[0, 2] = 1.0, dt, dt * dt * (0.5 - b)
    # v1 - dt g a1 = v0 + dt (1 - g) a0
    A[1, 1], A[1, 2] = 1.0, -dt * g
    Bm[1, 1], Bm[1, 2] = 1.0, dt * (1 - g)
    # (1 - am) a1 - (1 - af) acc1 = af acc0 - am a0
    A[2, 2], A[2, 3] = 1 - am, -(1 - af)
    Bm[2, 3], Bm[2, 2] = af, -am
    # acc1 + x1 = 0
    A[3, 3], A[3, 0] = 1.0, 1.0
    lam = np.linalg.eigvals(np.linalg.solve(A, Bm))
    phys = lam[np.argmax(np.abs(lam.imag))] if np.any(np.abs(lam.imag) > 0) else lam[np.argmax(np.abs(lam))]
    return float(abs(phys))


def free_vibration(rho, dt, N=50, periods=10):
    sc = paper_scene("cantilever", drag="none")
    w1 = BETA1**2 / sc.rod.time_scale
    T1 = 2 * math.pi / w1
    u = from_angles(sc, mode1_angles(N, 1e-3))
    t0 = time.perf_counter()
    tr = integrate(sc, rest_state(u), solver=Solver(n_elements=N, dt=dt, rho_inf=rho),
                   t_end=periods * T1, save_dt=min(0.05, dt))
    y = tr.y[:, -1]
    A0 = abs(y[0])
    late = tr.t >= (periods - 1) * T1
    A1 = np.abs(y[late]).max() if tr.ok and late.any() else np.nan
    return {"rho_inf": rho, "dt": dt, "decay_measured": 1 - A1 / A0,
            "decay_theory": 1 - galpha_decay(rho, w1 * dt) ** (periods * T1 / dt),
            "wall_s": time.perf_counter() - t0, "status": tr.status}


# ------------------------------------------------------------------ explicit baseline
@njit(cache=True)
def _forces(X, N, h, EI, f):
    """-dE_B/dX: E_B = sum_{j>=1} EI phi_j^2/(2h) + EI theta_0^2/h (clamp along x)."""
    f[:, :] = 0.0
    g = np.zeros(N)
    for j in range(N):
        dx, dy = X[j + 1, 0] - X[j, 0], X[j + 1, 1] - X[j, 1]
        if j == 0:
            g[0] += 2.0 * EI * math.atan2(dy, dx) / h
        if j >= 1:
            ax, ay = X[j, 0] - X[j - 1, 0], X[j, 1] - X[j - 1, 1]
            phi = math.atan2(ax * dy - ay * dx, ax * dx + ay * dy)
            g[j] += EI * phi / h
            g[j - 1] -= EI * phi / h
    for j in range(N):
        dx, dy = X[j + 1, 0] - X[j, 0], X[j + 1, 1] - X[j, 1]
        l2 = dx * dx + dy * dy
        px, py = -dy / l2, dx / l2
        f[j + 1, 0] -= g[j] * px
        f[j + 1, 1] -= g[j] * py
        f[j, 0] += g[j] * px
        f[j, 1] += g[j] * py
    f[0, :] = 0.0


@njit(cache=True)
def _energy(X, V, N, h, EI, mass):
    e = 0.0
    for i in range(N + 1):
        e += 0.5 * mass[i] * (V[i, 0] ** 2 + V[i, 1] ** 2)
    for j in range(N):
        dx, dy = X[j + 1, 0] - X[j, 0], X[j + 1, 1] - X[j, 1]
        if j == 0:
            th = math.atan2(dy, dx)
            e += EI * th * th / h
        else:
            ax, ay = X[j, 0] - X[j - 1, 0], X[j, 1] - X[j - 1, 1]
            phi = math.atan2(ax * dy - ay * dx, ax * dx + ay * dy)
            e += 0.5 * EI * phi * phi / h
    return e


@njit(cache=True)
def _thomas(lo, di, up, r, n):
    """Solve the tridiagonal system (lo: sub, di: diag, up: super) in place in r."""
    c = np.empty(n)
    for k in range(n):
        den = di[k] - (lo[k] * c[k - 1] if k > 0 else 0.0)
        c[k] = up[k] / den
        r[k] = (r[k] - (lo[k] * r[k - 1] if k > 0 else 0.0)) / den
    for k in range(n - 2, -1, -1):
        r[k] -= c[k] * r[k + 1]


@njit(cache=True)
def rattle_run(X, V, N, h, EI, mass, dt, n_steps, e_limit):
    """Velocity Verlet + RATTLE. Returns (status, steps done, final energy); status 0 ok,
    1 energy above e_limit or non-finite, 2 constraint Newton failed."""
    invm = np.zeros(N + 1)
    for i in range(1, N + 1):
        invm[i] = 1.0 / mass[i]
    f = np.zeros((N + 1, 2))
    Xn = np.empty((N + 1, 2))
    d0 = np.empty((N, 2))
    lo, di, up, r = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    lam = np.empty(N)
    _forces(X, N, h, EI, f)
    for s in range(n_steps):
        for j in range(N):
            d0[j, 0], d0[j, 1] = X[j + 1, 0] - X[j, 0], X[j + 1, 1] - X[j, 1]
        for i in range(N + 1):
            Xn[i, 0] = X[i, 0] + dt * V[i, 0] + 0.5 * dt * dt * invm[i] * f[i, 0]
            Xn[i, 1] = X[i, 1] + dt * V[i, 1] + 0.5 * dt * dt * invm[i] * f[i, 1]
        lam[:] = 0.0
        ok = False
        for it in range(30):   # Newton on g(Xn - M^-1 G(X)^T lam) = 0
            err = 0.0
            for j in range(N):
                dx, dy = Xn[j + 1, 0] - Xn[j, 0], Xn[j + 1, 1] - Xn[j, 1]
                r[j] = -0.5 * (dx * dx + dy * dy - h * h)
                err = max(err, abs(r[j]) / (h * h))
                di[j] = -(invm[j] + invm[j + 1]) * (dx * d0[j, 0] + dy * d0[j, 1])
                up[j] = invm[j + 1] * (dx * d0[j + 1, 0] + dy * d0[j + 1, 1]) if j + 1 < N else 0.0
                lo[j] = invm[j] * (dx * d0[j - 1, 0] + dy * d0[j - 1, 1]) if j > 0 else 0.0
            if not math.isfinite(err):
                return 1, s, np.nan
            if err < 1e-13:
                ok = True
                break
            _thomas(lo, di, up, r, N)
            for j in range(N):   # Xn -= M^-1 G^T dlam
                lam[j] += r[j]
                Xn[j + 1, 0] -= invm[j + 1] * r[j] * d0[j, 0]
                Xn[j + 1, 1] -= invm[j + 1] * r[j] * d0[j, 1]
                Xn[j, 0] += invm[j] * r[j] * d0[j, 0]
                Xn[j, 1] += invm[j] * r[j] * d0[j, 1]
        if not ok:
            return 2, s, np.nan
        for i in range(N + 1):
            V[i, 0] = (Xn[i, 0] - X[i, 0]) / dt
            V[i, 1] = (Xn[i, 1] - X[i, 1]) / dt
            X[i, 0], X[i, 1] = Xn[i, 0], Xn[i, 1]
        _forces(X, N, h, EI, f)
        for i in range(N + 1):
            V[i, 0] += 0.5 * dt * invm[i] * f[i, 0]
            V[i, 1] += 0.5 * dt * invm[i] * f[i, 1]
        # RATTLE velocity projection: (G M^-1 G^T) mu = G v
        for j in range(N):
            dx, dy = X[j + 1, 0] - X[j, 0], X[j + 1, 1] - X[j, 1]
            d0[j, 0], d0[j, 1] = dx, dy
            r[j] = dx * (V[j + 1, 0] - V[j, 0]) + dy * (V[j + 1, 1] - V[j, 1])
        for j in range(N):
            di[j] = (invm[j] + invm[j + 1]) * (d0[j, 0] ** 2 + d0[j, 1] ** 2)
            up[j] = -invm[j + 1] * (d0[j, 0] * d0[j + 1, 0] + d0[j, 1] * d0[j + 1, 1]) if j + 1 < N else 0.0
            lo[j] = -invm[j] * (d0[j, 0] * d0[j - 1, 0] + d0[j, 1] * d0[j - 1, 1]) if j > 0 else 0.0
        _thomas(lo, di, up, r, N)
        for j in range(N):
            V[j + 1, 0] -= invm[j + 1] * r[j] * d0[j, 0]
            V[j + 1, 1] -= invm[j + 1] * r[j] * d0[j, 1]
            V[j, 0] += invm[j] * r[j] * d0[j, 0]
            V[j, 1] += invm[j] * r[j] * d0[j, 1]
        if s % 50 == 0:
            e = _energy(X, V, N, h, EI, mass)
            if not (e < e_limit):
                return 1, s, e
    return 0, n_steps, _energy(X, V, N, h, EI, mass)


def explicit_setup(N, seed=0):
    sc = paper_scene("cantilever", drag="none")
    r = sc.rod
    h = r.L / N
    th = mode1_angles(N, 1e-2) + 1e-6 * np.random.default_rng(seed).standard_normal(N)
    u = from_angles(sc, th)
    X = np.stack([u[0:5 * N:5].tolist() + [u[5 * N]], u[1:5 * N:5].tolist() + [u[5 * N + 1]]], axis=1)
    mass = np.full(N + 1, r.m * h)
    mass[0] = mass[-1] = 0.5 * r.m * h
    return X, mass, h, r.EI


def explicit_stable(N, dt, n_steps=EXPLICIT_STEPS):
    X, mass, h, EI = explicit_setup(N)
    V = np.zeros_like(X)
    e0 = _energy(X, V, N, h, EI, mass)
    st, steps, e = rattle_run(X, V, N, h, EI, mass, dt, n_steps, 1.5 * e0)
    return st == 0, st, e / e0


def explicit_dt_max(N, n_bisect=10):
    dt = 1e-7
    while explicit_stable(N, 2 * dt)[0] and dt < 1.0:
        dt *= 2
    lo, hi = dt, 2 * dt
    for _ in range(n_bisect):
        mid = math.sqrt(lo * hi)
        if explicit_stable(N, mid)[0]:
            lo = mid
        else:
            hi = mid
    return lo, hi


def explicit_frequency(N, dt):
    """omega of the explicit run (mean zero-crossing spacing of the tip over ~2 periods)."""
    sc = paper_scene("cantilever", drag="none")
    T1 = 2 * math.pi * sc.rod.time_scale / BETA1**2
    X, mass, h, EI = explicit_setup(N)
    V = np.zeros_like(X)
    n_chunk = max(1, int(0.02 / dt))
    ts, ys = [0.0], [X[-1, 1]]
    t = 0.0
    while t < 2.2 * T1:
        rattle_run(X, V, N, h, EI, mass, dt, n_chunk, 1e300)
        t += n_chunk * dt
        ts.append(t)
        ys.append(X[-1, 1])
    ts, ys = np.array(ts), np.array(ys)
    k = np.nonzero(np.diff(np.sign(ys)))[0]
    tc = ts[k] - ys[k] * (ts[k + 1] - ts[k]) / (ys[k + 1] - ys[k])
    return math.pi / np.mean(np.diff(tc)), BETA1**2 / sc.rod.time_scale


# ------------------------------------------------------------------ main
def plot(rows, expl, dts, rhos, Ns, name):
    fig, axes = figure(1, len(Ns) + 1, (4.2 * (len(Ns) + 1), 3.8))
    for ax, N in zip(axes[0], Ns):
        for r in rows:
            if r["N"] != N:
                continue
            ax.scatter([r["dt"]], [rhos.index(r["rho_inf"])], s=160, marker="s", c=COLORS[r["mode"]])
        ax.set_xscale("log")
        ax.set_yticks(range(len(rhos)), [str(x) for x in rhos])
        ax.set_xlim(min(dts) / 2, max(dts) * 2)
        ax.set_ylim(-0.6, len(rhos) - 0.4)
        ax.set_xlabel("dt (s)")
        ax.set_ylabel("rho_inf")
        ax.set_title(f"rodsweep, FF s=0.3 F=20 [M], N={N}", fontsize=9)
        e = [x for x in expl if x["N"] == N]
        if e:
            ax.axvline(e[0]["dt_max"], color="purple", ls="--", lw=1)
            ax.text(e[0]["dt_max"], len(rhos) - 0.5, " explicit dt_max", color="purple", fontsize=7)
    for m in MODES:
        axes[0][0].scatter([], [], marker="s", c=COLORS[m], label=m)
    axes[0][0].legend(fontsize=6, loc="lower left")
    ax = axes[0][-1]
    n = np.array([x["N"] for x in expl], float)
    d = np.array([x["dt_max"] for x in expl])
    ax.loglog(n, d, "o-", color="purple", label="explicit RATTLE dt_max")
    ax.loglog(n, d[0] * (n[0] / n) ** 2, "k:", label="~ h^2")
    ax.set_xlabel("N")
    ax.set_ylabel("largest stable dt (s)")
    ax.set_title("explicit baseline, unloaded cantilever", fontsize=9)
    ax.legend(fontsize=7)
    save_fig(fig, name)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 50 only, fewer dt (under ~1 minute)")
    args = ap.parse_args(argv)
    print(f"warm-up {warm_up():.2f} s")
    t_all = time.perf_counter()
    Ns = [50] if args.quick else [50, 100, 200]
    rhos = [0.0, 0.5, 0.8, 1.0]
    dts = [1e-3, 1e-2, 0.03, 0.1] if args.quick else [1e-4, 3e-4, 1e-3, 3e-3, 0.01, 0.02, 0.05, 0.1]
    # spurious damping (N = 50, independent of the nonlinear scene)
    damp = []
    for rho in rhos:
        for dt in dts:
            if dt >= 3e-3:
                damp.append(free_vibration(rho, dt))
            else:
                sc = paper_scene("cantilever")
                w1 = BETA1**2 / sc.rod.time_scale
                T1 = 2 * math.pi / w1
                damp.append({"rho_inf": rho, "dt": dt, "decay_measured": math.nan, "status": "not run",
                             "decay_theory": 1 - galpha_decay(rho, w1 * dt) ** (10 * T1 / dt), "wall_s": 0.0})
            r = damp[-1]
            print(f"damping rho={rho} dt={dt:g}: measured {r['decay_measured']:.3e}, theory {r['decay_theory']:.3e}")
    decay = {(r["rho_inf"], r["dt"]): (r["decay_measured"] if np.isfinite(r["decay_measured"])
                                       else r["decay_theory"]) for r in damp}
    rows = []
    for N in Ns:
        eq = base_state(paper_scene("FF", slack=0.3, drag="morrison"), N)
        for rho in rhos:
            for dt in dts:
                r = nonlinear_point(N, rho, dt, eq.u)
                r["decay_10_periods"] = decay[(rho, dt)]
                if r["mode"] == "ok" and decay[(rho, dt)] > 0.01:
                    r["mode"] = "spurious-damping"
                rows.append(r)
                print(f"N={N} rho={rho} dt={dt:g}: {r['mode']:<16} t={r['t_reached']:.3g}/{r['t_end']:.3g} "
                      f"res=[{r['energy_res_min']:.1e},{r['energy_res_max']:.1e}] it/step={r['iters_per_step']:.2f} "
                      f"wall={r['wall_s']:.2f}s")
    expl = []
    for N in ([25, 50] if args.quick else [25, 50, 100, 200]):
        t0 = time.perf_counter()
        lo, hi = explicit_dt_max(N, n_bisect=6 if args.quick else 10)
        row = {"N": N, "h": 8.0 / N, "dt_max": lo, "dt_unstable": hi, "wall_s": time.perf_counter() - t0}
        if N <= 50:
            w, w1 = explicit_frequency(N, 0.5 * lo)
            row["omega1_explicit"], row["omega1_exact"] = w, w1
        expl.append(row)
        print(f"explicit N={N}: dt_max in [{lo:.3e}, {hi:.3e}] s ({row['wall_s']:.1f} s)"
              + (f", omega1 {row['omega1_explicit']:.4f} vs {row['omega1_exact']:.4f} rad/s" if N <= 50 else ""))
    slope = loglog_slope([x["N"] for x in expl], [x["dt_max"] for x in expl])
    print(f"explicit dt_max ~ N^{slope:.2f}")
    wall = time.perf_counter() - t_all
    suffix = "_quick" if args.quick else ""
    out = {"provenance": provenance(sys.argv), "quick": args.quick, "wall_total_s": wall,
           "scene": "FF slack 0.3 F=20 N/m morrison, from rest at the F=0 base state",
           "T_SIM": T_SIM, "MAX_STEPS": MAX_STEPS, "map": rows, "damping": damp,
           "explicit": expl, "explicit_slope_vs_N": slope, "explicit_steps_per_test": EXPLICIT_STEPS}
    write_json(f"stability_map{suffix}.json", out)
    md = [f"# Stability map ({'quick' if args.quick else 'default'} run)\n\n",
          f"`{out['provenance']['command']}` ({out['provenance']['date']}, {wall:.0f} s total)\n\n",
          "## Failure mode per (N, rho_inf, dt)\n\n"]
    for N in Ns:
        grid = [{"rho_inf": rho, **{f"{dt:g}": next(r["mode"] for r in rows
                                                      if r["N"] == N and r["rho_inf"] == rho and r["dt"] == dt)
                                    for dt in dts}} for rho in rhos]
        md.append(f"\nN = {N} (columns: dt in s)\n\n" + md_table(grid))
    md.append("\n## All runs\n\n" + md_table(rows, ["N", "rho_inf", "dt", "mode", "status", "t_reached", "energy_res_min",
                                                   "energy_res_max", "iters_per_step", "retried", "wall_s"],
                                           {"energy_res_min": ".2e", "energy_res_max": ".2e", "wall_s": ".2f"}))
    md.append("\n## Spurious damping of mode 1 (amplitude lost over 10 periods, N = 50)\n\n" +
              md_table(damp, ["rho_inf", "dt", "decay_measured", "decay_theory", "status", "wall_s"],
                       {"decay_measured": ".2e", "decay_theory": ".2e", "wall_s": ".2f"}))
    md.append(f"\n## Explicit velocity-Verlet/RATTLE baseline (dt_max ~ N^{slope:.2f})\n\n" +
              md_table(expl, fmt={"dt_max": ".3e", "dt_unstable": ".3e"}))
    write_md(f"stability_map{suffix}.md", "".join(md))
    plot(rows, expl, dts, rhos, Ns, f"stability_map{suffix}.png")


if __name__ == "__main__":
    main()

"""Work-precision study of rodsweep: error against wall time over N, dt and rho_inf.

Observables (docs/performance.md section 2):
  freq_cant   limit-cycle frequency, cantilever, F = 5 N/m, Stokes drag (frequency.measure)
  freq_FF     limit-cycle frequency, FF, slack 0.3, F = 20 N/m, Morrison drag
  growth_ti   early exponential growth rate of the tip, cantilever F = 5 N/m Stokes, by time
              integration (least-squares fit of c + A exp(sigma t) sin(omega t + phi) to the tip y
              from t = 3 s until |y_tip| > 1% L; kick 1e-5 EI/L^3)
  growth_lin  the same growth rate from the linearization (stability.spectrum) vs N
  Fcr_lin     F_cr of the undamped cantilever by stability.onset vs N
  Fcr_bisect  F_cr by critical.bisect_threshold vs dt and N

References: Richardson extrapolation assuming order 2 in both h = L/N and dt, from the finest
grid point (N_max, dt_min) and its neighbours (N_max/2, dt_min) and (N_max, 2 dt_min), errors
assumed additive: ref = f(Nm, dm) + [f(Nm, dm) - f(Nm/2, dm)]/3 + [f(Nm, dm) - f(Nm, 2dm)]/3.
The growth-rate reference is the linear theory extrapolated in N (spectrum at N_max and
N_max/2); the F_cr reference is Leipholz's 40.05 EI/L^3 (physics.md section 7) and the
Richardson value of the linear onset.

Usage: python scripts/work_precision.py [--quick]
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

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import (figure, md_table, provenance, richardson, save_fig, write_json,  # noqa: E402
                     write_md)

from rodsweep.solve.statics import base_state# noqa: E402
from rodsweep.solve.branches import state_at_force# noqa: E402
from rodsweep.solve.critical import bisect_threshold# noqa: E402
from rodsweep.solve.frequency import measure# noqa: E402
from rodsweep.model.solver import Solver# noqa: E402
from rodsweep.solve.integrate import integrate, warm_up# noqa: E402
from rodsweep.model.state import rest_state# noqa: E402
from rodsweep.model.scene import Perturbation, paper_scene  # noqa: E402
from rodsweep.solve.stability import onset, spectrum# noqa: E402

PERT = Perturbation(1e-3, 0.5)
SCENES = {
    "freq_cant": lambda: paper_scene("cantilever", F=5.0, drag="stokes", perturbation=PERT),
    "freq_FF": lambda: paper_scene("FF", slack=0.3, F=20.0, drag="morrison", perturbation=PERT),
}
GROWTH_WINDOW = (3.0, 14.0)  # s: fit from 3 s until |y_tip| first exceeds 1% L (or 14 s)
GROWTH_PERT = Perturbation(1e-5, 0.5)   # small kick: a long linear window


def settings(quick: bool):
    Ns = [25, 50] if quick else [25, 50, 100, 200]
    dts = [0.04, 0.02, 0.01] if quick else [0.04, 0.02, 0.01, 0.005, 0.0025]
    n_rho = 50 if quick else 100
    pts = [(N, dt, 0.8) for N in Ns for dt in dts]
    pts += [(n_rho, dt, r) for r in (0.5, 1.0) for dt in dts]
    return Ns, dts, n_rho, pts


def frequency_point(name, N, dt, rho):
    sc = SCENES[name]()
    t0 = time.perf_counter()
    try:
        eq = base_state(sc, N)
        res = measure(sc, eq.u, solver=Solver(n_elements=N, dt=dt, rho_inf=rho), t_end=40.0,
                      t_max=400.0)
        f = res.estimate.freq_hz if res.quality == "periodic" else math.nan
        status, t_sim = res.quality, float(res.trajectory["t"][-1])
    except Exception as exc:   # a failed point is a recorded status, not the end of the study
        f, status, t_sim = math.nan, f"error: {exc}"[:80], math.nan
    return {"N": N, "dt": dt, "rho_inf": rho, "value": f, "status": status, "t_sim": t_sim,
            "wall_s": time.perf_counter() - t0}


def fit_growth(t, y):
    """Least-squares fit of y = c + A exp(sigma t) sin(omega t + phi) (scipy curve_fit), or of
    log|y| = c + sigma t when y keeps its sign; returns (sigma, omega)."""
    import warnings

    from scipy.optimize import curve_fit
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    from scipy.optimize import OptimizeWarning
    warnings.filterwarnings("ignore", category=OptimizeWarning)
    z = y / np.abs(y).max()   # y about the straight base state (y = 0); unit scale for curve_fit
    if np.all(z > 0) or np.all(z < 0):   # no oscillation: a real rightmost eigenvalue
        return float(np.polyfit(t, np.log(np.abs(z)), 1)[0]), 0.0
    k = np.nonzero(np.diff(np.sign(z - z.mean())))[0]
    w0 = math.pi / np.mean(np.diff(t[k])) if k.size > 2 else 1.7
    head = t <= t[0] + 0.2 * (t[-1] - t[0])
    A0 = np.abs(z[head]).max()

    def model(tt, c, A, s, w, ph):
        return c + A * np.exp(s * (tt - t[0])) * np.sin(w * tt + ph)
    best = None
    for s0 in (1.0, -0.5):
        for ph in (0.0, 1.5, 3.0, 4.5):
            try:
                p, _ = curve_fit(model, t, z, p0=(0.0, A0, s0, w0, ph), maxfev=4000)
            except RuntimeError:
                continue
            res = float(np.sum((model(t, *p) - z) ** 2))
            if best is None or res < best[0]:
                best = (res, p)
    return (best[1][2], abs(best[1][3])) if best else (math.nan, math.nan)


def growth_point(N, dt, rho, F=5.0):
    sc = paper_scene("cantilever", F=F, drag="stokes", perturbation=GROWTH_PERT)
    t0 = time.perf_counter()
    eq = base_state(sc, N)
    u = state_at_force(sc, eq.u, F)
    tr = integrate(sc, rest_state(u), solver=Solver(n_elements=N, dt=dt, rho_inf=rho),
                   t_end=GROWTH_WINDOW[1], save_dt=min(0.02, dt))
    wall = time.perf_counter() - t0   # the simulation only, not the fit
    y = tr.y[:, -1]
    big = np.nonzero(np.abs(y) > 0.01 * sc.rod.L)[0]
    stop = tr.t[big[0]] if big.size else tr.t[-1]
    sel = (tr.t >= GROWTH_WINDOW[0]) & (tr.t <= stop)
    sigma, omega = fit_growth(tr.t[sel], y[sel]) if tr.ok and sel.sum() > 20 else (math.nan, math.nan)
    return {"N": N, "dt": dt, "rho_inf": rho, "value": sigma, "omega": omega,
            "status": tr.status, "t_sim": float(tr.t[-1]), "fit_window": [GROWTH_WINDOW[0], stop],
            "wall_s": wall}


def linear_growth(N, F=5.0):
    sc = paper_scene("cantilever", F=F, drag="stokes")
    t0 = time.perf_counter()
    eq = base_state(sc, N)
    u = state_at_force(sc, eq.u, F)
    sp = spectrum(sc, u)
    return {"N": N, "value": sp.growth_rate(), "omega": abs(sp.rightmost.imag),
            "wall_s": time.perf_counter() - t0}


def linear_fcr(N):
    sc = paper_scene("cantilever", drag="none")
    t0 = time.perf_counter()
    on = onset(sc, base_state(sc, N).u, F_max=5.0)
    return {"N": N, "value": on.F / sc.rod.force_scale, "kind": on.kind,
            "Omega": on.omega * sc.rod.time_scale, "wall_s": time.perf_counter() - t0}


def bisect_fcr(N, dt, rho=0.8):
    sc = paper_scene("cantilever", drag="none", perturbation=PERT)
    t0 = time.perf_counter()
    th = bisect_threshold(sc, base_state(sc, N).u, solver=Solver(n_elements=N, dt=dt, rho_inf=rho),
                          bracket=(1.0, 4.0), rtol=0.005, F_max=10.0)
    return {"N": N, "dt": dt, "rho_inf": rho, "value": th.F_cr / sc.rod.force_scale,
            "bracket": [th.F_lo / sc.rod.force_scale, th.F_hi / sc.rod.force_scale],
            "status": th.status, "runs": len(th.runs), "wall_s": time.perf_counter() - t0}


def reference(rows, Ns, dts):
    """Richardson value from (N_max, dt_min), (N_max/2, dt_min), (N_max, 2 dt_min)."""
    at = {(r["N"], r["dt"]): r["value"] for r in rows if r["rho_inf"] == 0.8}
    Nm, dm = max(Ns), min(dts)
    f, fN, fd = at.get((Nm, dm)), at.get((Nm // 2, dm)), at.get((Nm, 2 * dm))
    if f is None or not all(np.isfinite([f, fN, fd])):
        return math.nan, {}
    corr_N, corr_dt = (f - fN) / 3.0, (f - fd) / 3.0
    return f + corr_N + corr_dt, {"finest": f, "corr_N": corr_N, "corr_dt": corr_dt}


def add_errors(rows, ref):
    for r in rows:
        r["rel_error"] = abs(r["value"] - ref) / abs(ref) if np.isfinite(r["value"]) else math.nan


def plot(results, Ns, n_rho, name="work_precision.png"):
    panels = [("freq_cant", "cantilever F=5 [S]: frequency"), ("freq_FF", "FF s=0.3 F=20 [M]: frequency"),
              ("growth_ti", "cantilever F=5 [S]: growth rate (time int.)"),
              ("Fcr", "cantilever, no drag: F_cr")]
    fig, axes = figure(2, 2, (11, 8))
    for ax, (key, title) in zip(axes.ravel(), panels):
        if key == "Fcr":
            lin = results["Fcr_lin"]["rows"]
            ax.loglog([r["wall_s"] for r in lin], [r["rel_error"] for r in lin], "o-k",
                      label="onset (linear) vs N")
            for N in sorted({r["N"] for r in results["Fcr_bisect"]["rows"]}):
                rr = [r for r in results["Fcr_bisect"]["rows"] if r["N"] == N]
                ax.loglog([r["wall_s"] for r in rr], [max(r["rel_error"], 1e-5) for r in rr], "s--",
                          label=f"bisection N={N} (dt varies)")
        else:
            rows = results[key]["rows"]
            for N in Ns:
                rr = sorted([r for r in rows if r["N"] == N and r["rho_inf"] == 0.8], key=lambda r: -r["dt"])
                ax.loglog([r["wall_s"] for r in rr], [r["rel_error"] for r in rr], "o-",
                          label=f"N={N}, rho=0.8 (dt 0.04 -> finest)")
            for rho in (0.5, 1.0):
                rr = sorted([r for r in rows if r["N"] == n_rho and r["rho_inf"] == rho], key=lambda r: -r["dt"])
                ax.loglog([r["wall_s"] for r in rr], [r["rel_error"] for r in rr], "x--",
                          label=f"N={n_rho}, rho={rho}")
            d = [r for r in rows if r["N"] == 50 and r["dt"] == 0.01 and r["rho_inf"] == 0.8]
            if d:
                ax.loglog([d[0]["wall_s"]], [d[0]["rel_error"]], "*", ms=16, mfc="none", mec="r",
                          label="defaults N=50 dt=0.01 rho=0.8")
        ax.axhline(0.01, color="grey", lw=0.8, ls=":")
        from matplotlib.ticker import NullFormatter
        ax.xaxis.set_minor_formatter(NullFormatter())   # minor labels overlap on short ranges
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("wall time per point (s)")
        ax.set_ylabel("relative error vs reference")
        ax.legend(fontsize=6)
    save_fig(fig, name)


def knee(results, budget=0.01):
    """Cheapest (N, dt, rho) whose frequency errors (both scenes) and growth-rate error are all
    <= budget, with the wall time of the two frequency points."""
    keys = ("freq_cant", "freq_FF", "growth_ti")
    tabs = {k: {(r["N"], r["dt"], r["rho_inf"]): r for r in results[k]["rows"]} for k in keys}
    best = None
    for s in tabs["freq_FF"]:
        rs = [tabs[k].get(s) for k in keys]
        if any(r is None or not np.isfinite(r["rel_error"]) for r in rs):
            continue
        err = max(r["rel_error"] for r in rs)
        wall = sum(r["wall_s"] for r in rs[:2])
        if err <= budget and (best is None or wall < best["wall_s"]):
            best = {"N": s[0], "dt": s[1], "rho_inf": s[2], "max_rel_error": err, "wall_s": wall,
                    **{f"err_{k}": r["rel_error"] for k, r in zip(keys, rs)}}
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarser grid (under ~1 minute)")
    args = ap.parse_args(argv)
    Ns, dts, n_rho, pts = settings(args.quick)
    print(f"warm-up {warm_up():.2f} s")
    t_all = time.perf_counter()
    results = {}
    for key in ("freq_cant", "freq_FF"):
        rows = [frequency_point(key, *p) for p in pts]
        ref, info = reference(rows, Ns, dts)
        add_errors(rows, ref)
        results[key] = {"reference": ref, "reference_parts": info, "rows": rows}
        for r in rows:
            print(f"{key} N={r['N']:4d} dt={r['dt']:<7g} rho={r['rho_inf']:.1f} f={r['value']:.6f} Hz "
                  f"err={r['rel_error']:.2e} wall={r['wall_s']:.2f}s {r['status']}")
    # growth rate: linear theory vs N (reference), then time integration
    lin = [linear_growth(N) for N in Ns]
    g_ref = richardson(lin[-1]["value"], lin[-2]["value"])
    for r in lin:
        r["rel_error"] = abs(r["value"] - g_ref) / g_ref
        print(f"growth_lin N={r['N']} sigma={r['value']:.6f} 1/s err={r['rel_error']:.2e} wall={r['wall_s']:.2f}s")
    results["growth_lin"] = {"reference": g_ref, "rows": lin}
    rows = [growth_point(*p) for p in pts]
    add_errors(rows, g_ref)
    for r in rows:
        print(f"growth_ti N={r['N']:4d} dt={r['dt']:<7g} rho={r['rho_inf']:.1f} sigma={r['value']:.5f} "
              f"err={r['rel_error']:.2e} wall={r['wall_s']:.2f}s")
    results["growth_ti"] = {"reference": g_ref, "reference_note": "linear theory, Richardson in N",
                            "window_s": GROWTH_WINDOW, "rows": rows}
    # F_cr: linear onset vs N; bisection vs dt (N=50) and vs N (dt=0.01)
    lin = [linear_fcr(N) for N in Ns]
    fcr_rich = richardson(lin[-1]["value"], lin[-2]["value"])
    for r in lin:
        r["rel_error"] = abs(r["value"] - 40.05) / 40.05
        print(f"Fcr_lin N={r['N']} F_cr L^3/EI={r['value']:.4f} ({r['kind']}) err={r['rel_error']:.2e} wall={r['wall_s']:.2f}s")
    results["Fcr_lin"] = {"reference": 40.05, "richardson": fcr_rich, "rows": lin}
    bis_pts = [(50, dt) for dt in ([0.02] if args.quick else [0.04, 0.02, 0.01, 0.005])]
    bis_pts += [] if args.quick else [(25, 0.01), (100, 0.01)]
    rows = [bisect_fcr(N, dt) for N, dt in bis_pts]
    for r in rows:
        r["rel_error"] = abs(r["value"] - 40.05) / 40.05
        print(f"Fcr_bisect N={r['N']} dt={r['dt']} F_cr L^3/EI={r['value']:.4f} "
              f"[{r['bracket'][0]:.3f}, {r['bracket'][1]:.3f}] err={r['rel_error']:.2e} wall={r['wall_s']:.2f}s")
    results["Fcr_bisect"] = {"reference": 40.05, "rtol": 0.005, "rows": rows}
    kn = knee(results)
    defaults = {k: next((r["rel_error"] for r in results[k]["rows"]
                         if (r["N"], r["dt"], r["rho_inf"]) == (50, 0.01, 0.8)), math.nan)
                for k in ("freq_cant", "freq_FF", "growth_ti")}
    print("knee (cheapest with all errors <= 1%):", kn)
    print("defaults N=50 dt=0.01 rho=0.8 errors:", defaults)
    wall = time.perf_counter() - t_all
    out = {"provenance": provenance(sys.argv), "quick": args.quick, "wall_total_s": wall,
           "grid": {"N": Ns, "dt": dts, "rho_inf_N": n_rho}, "results": results, "knee_1pct": kn,
           "defaults_error": defaults}
    write_json("work_precision_quick.json" if args.quick else "work_precision.json", out)
    md = [f"# Work-precision tables ({'quick' if args.quick else 'default'} run)\n",
          f"`{out['provenance']['command']}` ({out['provenance']['date']}, {wall:.0f} s total)\n"]
    cols = ["N", "dt", "rho_inf", "value", "rel_error", "wall_s", "status"]
    for key, unit in (("freq_cant", "Hz"), ("freq_FF", "Hz"), ("growth_ti", "1/s")):
        md.append(f"\n## {key} (value in {unit}; reference {results[key]['reference']:.6g})\n")
        md.append(md_table(results[key]["rows"], cols, {"value": ".6g", "rel_error": ".2e", "wall_s": ".2f"}))
    md.append(f"\n## growth_lin (reference {results['growth_lin']['reference']:.6g} 1/s)\n")
    md.append(md_table(results["growth_lin"]["rows"], ["N", "value", "omega", "rel_error", "wall_s"],
                       {"value": ".6g", "rel_error": ".2e"}))
    md.append("\n## Fcr_lin (F_cr L^3/EI; reference 40.05)\n")
    md.append(md_table(results["Fcr_lin"]["rows"], ["N", "value", "kind", "Omega", "rel_error", "wall_s"],
                       {"value": ".5g", "rel_error": ".2e"}))
    md.append("\n## Fcr_bisect (F_cr L^3/EI, rtol 0.005; reference 40.05)\n")
    md.append(md_table(results["Fcr_bisect"]["rows"], ["N", "dt", "value", "bracket", "rel_error", "runs", "wall_s", "status"],
                       {"value": ".5g", "rel_error": ".2e"}))
    md.append(f"\nknee (cheapest setting with every error <= 1%): {kn}\n\n"
              f"defaults N=50 dt=0.01 rho=0.8: {defaults}\n")
    write_md("work_precision_quick.md" if args.quick else "work_precision.md", "".join(md))
    plot(results, Ns, n_rho, "work_precision_quick.png" if args.quick else "work_precision.png")


if __name__ == "__main__":
    main()

"""Core speed benchmark of rodsweep against goals, in one process (one core).

1. Kernel costs vs N = 25..400 on the production scene (FF, slack 0.3, F = 20 N/m, Morrison,
   a state 2 s into the motion from rest at the F = 0 base state): microseconds per step of
   rod2d.run (the production loop: step + velocity projection + powers + bookkeeping), per
   Newton iteration, per assemble, per rod2d.band_solve and per rod2d.project_velocity (the
   post-step projection onto the constraint tangent space; numba loops calling the kernels, no Python overhead), and
   in the same run one LAPACK banded solve of the same matrix (scipy.linalg.lapack.dgbsv,
   kl = ku = 5, n = 5N + 2; its f2py call overhead is measured at n = 12 and reported).
2. The 40 s FF run at N = 100 at dt = 0.01 and at the largest dt of the work-precision grid
   with <= 1% frequency error at N = 100 (read from docs/perf/work_precision.json; falls back to
   0.02 if absent), and one frequency point (frequency.measure).
3. One linear-stability point (stability.onset) and one bisection point
   (critical.bisect_threshold), both at N = 50.
4. PyElastica comparison (when scripts/pyelastica/results_F5.json exists): growth rates at F = 5
   and 1 N/m (cantilever, Stokes) from PyElastica, rodsweep's linear theory and rodsweep's time
   integration; wall time per simulated second, with a short PyElastica run timed in this
   process's session when /work/venv-elastica exists.

Usage: python scripts/bench_core.py [--quick]
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")   # one core: the goals are per core and the machine is shared
import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from numba import njit
from scipy.linalg import lapack

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import PERF, ROOT, best_time, loglog_slope, md_table, provenance, write_json, write_md  # noqa: E402

from rodsweep.model.kernels import rod2d as K  # noqa: E402
from rodsweep.solve.statics import base_state# noqa: E402
from rodsweep.solve.branches import state_at_force# noqa: E402
from rodsweep.solve.critical import bisect_threshold# noqa: E402
from rodsweep.solve.frequency import measure# noqa: E402
from rodsweep.model.solver import Solver# noqa: E402
from rodsweep.solve.integrate import integrate, warm_up# noqa: E402
from rodsweep.model.state import kernel_arrays, rest_state  # noqa: E402
from rodsweep.model.scene import Perturbation, paper_scene  # noqa: E402
from rodsweep.solve.stability import onset, spectrum# noqa: E402

PERT = Perturbation(1e-3, 0.5)
GOALS = {"run40_s": 1.0, "frequency_point_s": 2.0, "linear_point_s": 2.0, "bisection_point_s": 60.0,
         "step_over_lapack": 3.0}


def ff_scene():
    return paper_scene("FF", slack=0.3, F=20.0, drag="morrison", perturbation=PERT)


@njit(cache=True)
def _assemble_loop(u, v, acc, t, p, c, ck, cv, ca, R, B, reps):
    for _ in range(reps):
        K.assemble(u, v, acc, t, p, c, ck, cv, ca, 0, R, B)


@njit(cache=True)
def _solve_loop(B0, R0, Bw, Rw, n, reps):
    for _ in range(reps):
        Bw[:, :] = B0
        Rw[:] = R0
        K.band_solve(Bw, Rw, n)


@njit(cache=True)
def _factor_loop(B0, Bw, piv, n, reps):
    for _ in range(reps):
        Bw[:, :] = B0
        K.band_factor(Bw, piv, n)


@njit(cache=True)
def _lu_solve_loop(F, piv, R0, Rw, n, reps):
    for _ in range(reps):
        Rw[:] = R0
        K.band_lu_solve(F, piv, Rw, n)


@njit(cache=True)
def _project_loop(u, v, p, c, B, R, reps):
    for _ in range(reps):
        K.project_velocity(u, v, p, c, B, R)


@njit(cache=True)
def _copy_loop(B0, R0, Bw, Rw, reps):
    for _ in range(reps):
        Bw[:, :] = B0
        Rw[:] = R0


def moving_state(sc, N, dt=0.01):
    """A state 2 s into the FF motion (the production regime: large, fast motion)."""
    eq = base_state(sc, N)
    tr = integrate(sc, rest_state(eq.u), solver=Solver(n_elements=N, dt=dt), t_end=2.0, save_dt=1.0)
    return tr.final


def to_lapack(B, n):
    """rod2d band (A[r, c] at B[r, c - r + KL]) -> LAPACK dgbsv layout ab (2kl+ku+1, n)."""
    kl, ku = K.KL, K.KU
    ab = np.zeros((2 * kl + ku + 1, n))
    for off in range(-kl, ku + 1):    # off = c - r
        r = np.arange(max(0, -off), min(n, n - off))
        ab[kl + ku - off, r + off] = B[r, off + kl]
    return ab


def kernel_costs(N, reps_target=0.25):
    sc = ff_scene()
    st = moving_state(sc, N)
    p, c = kernel_arrays(sc, N)
    n = st.u.shape[0]
    dt = 0.01
    ctrl = np.array([0.8, 1e-9, 12, 4], dtype=np.float64)
    dummy_t, dummy_u, dummy_e = np.empty(1), np.empty((1, n)), np.empty((1, 5))
    stats = np.zeros(6, dtype=np.int64)

    def run(steps):
        s = st.copy()
        t0 = time.perf_counter()
        K.run(K.Dynamic(s.u, s.v, s.a, s.acc, s.work), K.Model(p, c, ctrl), s.t, dt, steps, 0,
              K.Record(dummy_t, dummy_u, dummy_u, dummy_e, stats))
        return time.perf_counter() - t0, int(stats[1]), int(stats[2]), int(stats[0])

    w, _, _, _ = run(20)
    steps = max(20, int(reps_target / (w / 20)))
    best = None
    for _ in range(3):
        w, ns, its, status = run(steps)
        if best is None or w < best[0]:
            best = (w, ns, its, status)
    w, ns, its, status = best
    # assemble and band_solve at this state with the step's coefficients
    am, af, gamma, beta = K.galpha_coefficients(0.8)
    cvv, caa = gamma / (beta * dt), (1 - am) / ((1 - af) * beta * dt * dt)
    R, B = np.empty(n), np.empty((n, K.BW))
    K.assemble(st.u, st.v, st.acc, st.t, p, c, 1.0, cvv, caa, 0, R, B)
    reps = max(100, int(2e6 / n))
    t_asm = best_time(lambda: _assemble_loop(st.u, st.v, st.acc, st.t, p, c, 1.0, cvv, caa, R, B, reps), 3) / reps
    K.assemble(st.u, st.v, st.acc, st.t, p, c, 1.0, cvv, caa, 0, R, B)
    B0, R0 = B.copy(), -R
    Bw, Rw = np.empty_like(B0), np.empty_like(R0)
    t_sol = best_time(lambda: _solve_loop(B0, R0, Bw, Rw, n, reps), 3) / reps
    t_cpy = best_time(lambda: _copy_loop(B0, R0, Bw, Rw, reps), 3) / reps
    # the chord iteration's parts: one factorization per step, then two triangular solves
    piv = np.empty(n, dtype=np.int64)
    t_fac = best_time(lambda: _factor_loop(B0, Bw, piv, n, reps), 3) / reps
    K.band_factor(Bw, piv, n)
    t_lus = best_time(lambda: _lu_solve_loop(Bw, piv, R0, Rw, n, reps), 3) / reps
    # the velocity projection done after every step (one banded solve of size 2N)
    vp, Bp, Rp = st.v.copy(), np.empty((n, K.BW)), np.empty(n)
    t_proj = best_time(lambda: _project_loop(st.u, vp, p, c, Bp, Rp, reps), 3) / reps
    # LAPACK on the same matrix
    ab = to_lapack(B0, n)
    lu, piv, x_lapack, info = lapack.dgbsv(K.KL, K.KU, ab, R0)
    x_own = R0.copy()
    K.band_solve(B0.copy(), x_own, n)
    agree = float(np.abs(x_lapack - x_own).max() / np.abs(x_lapack).max())
    lreps = max(200, int(3e5 / n))
    t_lap = best_time(lambda: [lapack.dgbsv(K.KL, K.KU, ab, R0) for _ in range(lreps)], 3) / lreps
    abc = ab[K.KL:]   # solve_banded wants (kl + ku + 1, n)
    t_sb = best_time(lambda: [sla.solve_banded((K.KL, K.KU), abc, R0, check_finite=False)
                              for _ in range(lreps)], 3) / lreps
    return {"N": N, "n": n, "status": status, "steps": ns, "iterations": its,
            "iters_per_step": its / ns, "us_step": 1e6 * w / ns, "us_iteration": 1e6 * w / its,
            "us_assemble": 1e6 * t_asm, "us_band_solve": 1e6 * (t_sol - t_cpy),
            "us_band_copy": 1e6 * t_cpy, "us_band_factor": 1e6 * (t_fac - t_cpy),
            "us_lu_solve": 1e6 * t_lus, "us_project_velocity": 1e6 * t_proj, "us_lapack_dgbsv": 1e6 * t_lap, "us_solve_banded": 1e6 * t_sb,
            "lapack_vs_own_rel_diff": agree, "lapack_info": int(info)}


def lapack_overhead():
    n = 12
    ab = np.zeros((2 * K.KL + K.KU + 1, n))
    ab[K.KL + K.KU] = 4.0
    ab[K.KL + K.KU - 1, 1:] = 1.0
    ab[K.KL + K.KU + 1, :-1] = 1.0
    b = np.ones(n)
    return 1e6 * best_time(lambda: [lapack.dgbsv(K.KL, K.KU, ab, b) for _ in range(2000)], 3) / 2000


def run40(dt, repeat=3):
    sc = ff_scene()
    eq = base_state(sc, 100)
    u = state_at_force(sc, eq.u, sc.F)
    st = rest_state(u if u is not None else eq.u)
    best = None
    for _ in range(repeat):
        tr = integrate(sc, st, solver=Solver(n_elements=100, dt=dt), t_end=40.0, save_dt=0.05)
        if best is None or tr.wall_s < best.wall_s:
            best = tr
    return {"dt": dt, "wall_s": best.wall_s, "steps": best.steps, "iterations": best.newton_iterations,
            "status": best.status, "us_step": 1e6 * best.wall_s / best.steps}


def dt_1pct():
    path = PERF / "work_precision.json"
    if not path.exists():
        return 0.02, "work_precision.json absent: fallback 0.02"
    d = json.loads(path.read_text())
    rows = [r for r in d["results"]["freq_FF"]["rows"]
            if r["N"] == 100 and r["rho_inf"] == 0.8 and r["rel_error"] is not None]
    good = [r["dt"] for r in rows if r["rel_error"] <= 0.01]
    if not good:
        return 0.01, "no dt reaches 1% at N = 100: using 0.01"
    return max(good), (f"largest dt with freq_FF error <= 1% at N=100 in work_precision.json "
                       f"({'quick' if d.get('quick') else 'default'} run of {d['provenance']['date']})")


def fit_growth(t, y):
    from work_precision import fit_growth as f
    return f(t, y)


def rodsweep_growth(F, N, dt, t_end=14.0):
    sc = paper_scene("cantilever", F=F, drag="stokes", perturbation=Perturbation(1e-5, 0.5))
    eq = base_state(sc, N)
    u = state_at_force(sc, eq.u, F)
    tr = integrate(sc, rest_state(u), solver=Solver(n_elements=N, dt=dt), t_end=t_end, save_dt=0.02)
    y = tr.y[:, -1]
    big = np.nonzero(np.abs(y) > 0.01 * sc.rod.L)[0]
    stop = tr.t[big[0]] if big.size else tr.t[-1]
    sel = (tr.t >= 3.0) & (tr.t <= stop)
    sigma, omega = fit_growth(tr.t[sel], y[sel])
    return sigma, omega


def linear_growth(F, N):
    sc = paper_scene("cantilever", F=F, drag="stokes")
    u = state_at_force(sc, base_state(sc, N).u, F)
    sp = spectrum(sc, u)
    return sp.growth_rate(), abs(sp.rightmost.imag)


def pyelastica_section(quick):
    out = {}
    files = {F: ROOT / "scripts" / "pyelastica" / f"results_F{F}.json" for F in (5, 1)}
    if not files[5].exists():
        return {"available": False}
    rows = []
    for F, path in files.items():
        if not path.exists():
            continue
        d = json.loads(path.read_text())
        lin50, w50 = linear_growth(float(F), 50)
        lin200, _ = linear_growth(float(F), 200) if not quick else (math.nan, math.nan)
        lin100, _ = linear_growth(float(F), 100) if not quick else (math.nan, math.nan)
        ref = lin200 + (lin200 - lin100) / 3 if not quick else lin50
        ti, wti = rodsweep_growth(float(F), 50, 0.01)
        rows.append({"F": F, "pyelastica_sigma": d.get("sigma"), "pyelastica_omega": d.get("omega"),
                     "pyelastica_n": d.get("n"), "pyelastica_dt": d.get("dt"),
                     "pyelastica_wall_per_sim_s": d.get("wall_per_sim_s"),
                     "rodsweep_linear_N50": lin50, "rodsweep_linear_omega_N50": w50,
                     "rodsweep_linear_ref": ref, "rodsweep_time_int_N50_dt0.01": ti,
                     "rodsweep_time_int_omega": wti,
                     "pyelastica_rel_err": abs(d["sigma"] - ref) / abs(ref) if d.get("sigma") is not None else None,
                     "rodsweep_ti_rel_err": abs(ti - ref) / abs(ref)})
        print(f"PyElastica F={F}: sigma {d.get('sigma')} vs rodsweep linear {ref:.5f} (N=50 {lin50:.5f}), "
              f"rodsweep time-int {ti:.5f}")
    out["growth"] = rows
    # rodsweep wall per simulated second, same scene (F = 5, N = 50, t_end 30 s like PyElastica)
    sc = paper_scene("cantilever", F=5.0, drag="stokes", perturbation=PERT)
    eq = base_state(sc, 50)
    u = state_at_force(sc, eq.u, 5.0)
    speeds = []
    for dt in (0.01, 0.04):
        tr = min((integrate(sc, rest_state(u), solver=Solver(n_elements=50, dt=dt), t_end=30.0)
                  for _ in range(2)), key=lambda x: x.wall_s)
        speeds.append({"dt": dt, "wall_s": tr.wall_s, "wall_per_sim_s": tr.wall_s / 30.0, "status": tr.status})
    out["rodsweep_speed"] = speeds
    # a short PyElastica run now, on this machine, right after rodsweep's
    py = Path("/work/venv-elastica/bin/python")
    if py.exists():
        t_pe = 0.05 if quick else 0.3
        tmp = Path("/tmp/bench_core_pyelastica.json")
        try:
            subprocess.run([str(py), str(ROOT / "scripts/pyelastica/cantilever_follower.py"), "--F", "5",
                            "--n", "50", "--dt", "1.5e-6", "--t-end", str(t_pe), "--fit-start", "0",
                            "--out", str(tmp)], check=True, capture_output=True, timeout=120)
            d = json.loads(tmp.read_text())
            out["pyelastica_now"] = {"t_end": t_pe, "wall_s": d.get("wall_s"),
                                     "wall_per_sim_s": d.get("wall_per_sim_s"), "status": d.get("status")}
        except Exception as exc:
            out["pyelastica_now"] = {"error": str(exc)[:200]}
    pe_now = out.get("pyelastica_now", {}).get("wall_per_sim_s")
    pe_file = json.loads(files[5].read_text()).get("wall_per_sim_s")
    for s in speeds:
        s["ratio_pyelastica_now"] = pe_now / s["wall_per_sim_s"] if pe_now else None
        s["ratio_pyelastica_file"] = pe_file / s["wall_per_sim_s"] if pe_file else None
    print("rodsweep speed:", speeds, "pyelastica now:", out.get("pyelastica_now"))
    out["available"] = True
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer N, single repeats (under ~1 minute)")
    args = ap.parse_args(argv)
    print(f"warm-up {warm_up():.2f} s")
    t_all = time.perf_counter()
    Ns = [25, 100, 400] if args.quick else [25, 50, 100, 200, 400]
    kern = []
    for N in Ns:
        r = kernel_costs(N, 0.1 if args.quick else 0.4)
        kern.append(r)
        print(f"N={N:4d}: {r['us_step']:8.1f} us/step {r['us_iteration']:7.1f} us/iter "
              f"({r['iters_per_step']:.2f} it/step)  assemble {r['us_assemble']:6.1f}  band_solve "
              f"{r['us_band_solve']:6.1f}  project {r['us_project_velocity']:6.1f}  dgbsv {r['us_lapack_dgbsv']:6.1f}  solve_banded "
              f"{r['us_solve_banded']:6.1f} us")
    ovh = lapack_overhead()
    for r in kern:
        r["step_over_dgbsv"] = r["us_step"] / r["us_lapack_dgbsv"]
        r["iteration_over_dgbsv"] = r["us_iteration"] / r["us_lapack_dgbsv"]
        r["band_solve_over_dgbsv"] = r["us_band_solve"] / r["us_lapack_dgbsv"]
        r["iteration_over_dgbsv_net"] = r["us_iteration"] / max(r["us_lapack_dgbsv"] - ovh, 1e-9)
    big = [r for r in kern if r["N"] >= 50] or kern
    expo = {k: loglog_slope([r["N"] for r in big], [r[k] for r in big])
            for k in ("us_step", "us_iteration", "us_assemble", "us_band_solve", "us_project_velocity",
                      "us_lapack_dgbsv")}
    print(f"dgbsv call overhead (n = 12): {ovh:.1f} us; exponents (N >= 50): {expo}")
    dt1, dt1_note = dt_1pct()
    runs = [run40(0.01, 1 if args.quick else 3)]
    if dt1 != 0.01:
        runs.append(run40(dt1, 1 if args.quick else 3))
    for r in runs:
        print(f"40 s FF run N=100 dt={r['dt']}: {r['wall_s']:.3f} s ({r['status']}, {r['steps']} steps, "
              f"{r['iterations'] / r['steps']:.2f} it/step)")
    sc = ff_scene()
    from rodsweep.solve.branches import static_branch
    eq100 = base_state(sc, 100).u
    t0 = time.perf_counter()
    br = static_branch(sc, eq100, F_max=sc.F, stop_at_fold=True)
    u_f = state_at_force(sc, eq100, sc.F, branch=br)
    t_branch = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = measure(sc, base_state(sc, 100).u, solver=Solver(n_elements=100, dt=dt1), t_end=40.0,
                  t_max=400.0, save_dt=0.05, cache=False)   # computes its own branch
    freq = {"N": 100, "dt": dt1, "wall_s": time.perf_counter() - t0, "freq_hz": res.estimate.freq_hz,
            "quality": res.quality, "t_total": float(res.trajectory["t"][-1]),
            "static_branch_s": t_branch, "branch_folds": list(br.folds),
            "start": "base-under-F" if u_f is not None else "base-at-F0"}
    print(f"frequency point FF N=100 dt={dt1}: {freq['wall_s']:.2f} s, f = {freq['freq_hz']:.5f} Hz "
          f"({freq['quality']}, {freq['t_total']:.0f} s simulated; static branch + state_at_force "
          f"{t_branch:.2f} s, folds {freq['branch_folds']}, start {freq['start']})")
    lin = []
    for name, scn, F_max in (("cantilever none", paper_scene("cantilever", drag="none"), 5.0),
                             ("FF s=0.3 morrison", paper_scene("FF", slack=0.3, drag="morrison"), 30.0)):
        t0 = time.perf_counter()
        eq = base_state(scn, 50)
        on = onset(scn, eq.u, F_max=F_max)
        lin.append({"scene": name, "N": 50, "kind": on.kind, "F_cr": on.F, "evaluations": on.evaluations,
                    "wall_s": time.perf_counter() - t0})
        print(f"linear point {name} N=50: {lin[-1]['wall_s']:.2f} s ({on.kind}, F = {on.F:.4f} N/m, "
              f"{on.evaluations} eigen-solves)")
    sc0 = paper_scene("cantilever", drag="none", perturbation=PERT)
    t0 = time.perf_counter()
    th = bisect_threshold(sc0, base_state(sc0, 50).u, solver=Solver(n_elements=50, dt=0.01),
                          bracket=(1.0, 4.0), rtol=0.005, F_max=10.0, t_end=40.0, t_max=320.0,
                          save_dt=0.05)
    bis = {"scene": "cantilever none", "N": 50, "dt": 0.01, "F_cr": th.F_cr, "runs": len(th.runs),
           "status": th.status, "wall_s": time.perf_counter() - t0,
           "t_simulated": sum(r.t_integrated for r in th.runs)}
    print(f"bisection point cantilever N=50 dt=0.01: {bis['wall_s']:.2f} s ({bis['runs']} runs, "
          f"{bis['t_simulated']:.0f} s simulated, F_cr = {th.F_cr:.4f} N/m)")
    pe = pyelastica_section(args.quick)
    r100 = next(r for r in kern if r["N"] == 100)
    goals = [
        {"goal": "40 s FF run, N=100, dt for 1% frequency", "target": "< 1 s",
         "measured": f"{runs[-1]['wall_s']:.3f} s (dt={runs[-1]['dt']})", "met": runs[-1]["wall_s"] < 1.0},
        {"goal": "40 s FF run, N=100, dt=0.01", "target": "< 1 s", "measured": f"{runs[0]['wall_s']:.3f} s",
         "met": runs[0]["wall_s"] < 1.0},
        {"goal": "one frequency point (measure, N=100)", "target": "< 2 s", "measured": f"{freq['wall_s']:.2f} s",
         "met": freq["wall_s"] < 2.0},
        *({"goal": f"one linear-stability point (onset, {x['scene']}, N=50)", "target": "< 2 s",
           "measured": f"{x['wall_s']:.2f} s", "met": x["wall_s"] < 2.0} for x in lin),
        {"goal": "one bisection point (cantilever, N=50, dt=0.01)", "target": "< 60 s",
         "measured": f"{bis['wall_s']:.1f} s", "met": bis["wall_s"] < 60.0},
        {"goal": "step within 3x of one banded LAPACK solve (N=100)", "target": "<= 3",
         "measured": f"step/dgbsv = {r100['step_over_dgbsv']:.1f}, iteration/dgbsv = {r100['iteration_over_dgbsv']:.1f}",
         "met": r100["step_over_dgbsv"] <= 3.0},
    ]
    wall = time.perf_counter() - t_all
    out = {"provenance": provenance(sys.argv), "quick": args.quick, "wall_total_s": wall,
           "kernel": kern, "exponents_N_ge_50": expo, "dgbsv_overhead_us_n12": ovh, "run40": runs,
           "dt_1pct": dt1, "dt_1pct_source": dt1_note, "frequency_point": freq, "linear_points": lin,
           "bisection_point": bis, "pyelastica": pe, "goals": goals}
    suffix = "_quick" if args.quick else ""
    write_json(f"bench_core{suffix}.json", out)
    md = [f"# Core benchmark ({'quick' if args.quick else 'default'} run)\n\n",
          f"`{out['provenance']['command']}` ({out['provenance']['date']}, {wall:.0f} s total; "
          f"numba {out['provenance']['numba']}, scipy {out['provenance']['scipy']})\n\n",
          "## Kernel costs (FF s=0.3 F=20 [M], dt=0.01, rho_inf=0.8; microseconds)\n\n",
          md_table(kern, ["N", "n", "us_step", "iters_per_step", "us_iteration", "us_assemble", "us_band_solve",
                          "us_band_factor", "us_lu_solve", "us_project_velocity",
                          "us_lapack_dgbsv", "us_solve_banded", "step_over_dgbsv", "iteration_over_dgbsv",
                          "band_solve_over_dgbsv"], {"iters_per_step": ".2f", "step_over_dgbsv": ".2f",
                                                     "iteration_over_dgbsv": ".2f", "band_solve_over_dgbsv": ".2f"}),
          f"\nFitted exponents of time vs N (N >= 50): {', '.join(f'{k} {v:.2f}' for k, v in expo.items())}. "
          f"dgbsv f2py call overhead (n = 12): {ovh:.1f} us.\n\n",
          "## 40 s FF run (N = 100)\n\n", md_table(runs), f"\ndt for 1%: {dt1} ({dt1_note})\n\n",
          "## Goals\n\n", md_table(goals)]
    if pe.get("available"):
        md += ["\n## PyElastica comparison\n\n", md_table(pe["growth"], fmt={"pyelastica_rel_err": ".2e",
                                                                            "rodsweep_ti_rel_err": ".2e"}),
               "\n", md_table(pe["rodsweep_speed"]), f"\nPyElastica timed now: {pe.get('pyelastica_now')}\n"]
    write_md(f"bench_core{suffix}.md", "".join(md))


if __name__ == "__main__":
    main()

"""Sweep-level costs of rodsweep (docs/performance.md, "Sweeps"): fixed costs (compile, cache
load, CLI import, worker start), parallel scaling (-j 2 against -j 1, a Dask LocalCluster of
2 workers), peak memory per worker, the cost of a frequency point against its integration alone
(the per-process branch cache), Richardson refinement, and how a sweep's cost grows with N,
t_end and the number of points (fitted exponents).

    python scripts/bench_sweep.py            # ~15 min on 2 idle cores -> docs/perf/bench_sweep.json
    python scripts/bench_sweep.py --quick    # one repeat, configs/paper/quick/fig5a.yaml -> bench_sweep_quick.json
    options: --fig5a PATH (the third scaling sweep), --repeat R

The machine is shared and noisy: every speed is also reported as a ratio against a baseline
measured in the same run (``baseline_s``: one 20 s FF integration at N = 50 in this process,
timed before each group), and -j 1 / -j 2 / dask runs are interleaved, with medians over the
repeats. CLI runs are subprocesses of ``rodsweep run`` (what a user times); their numba cache is
a directory of this run (NUMBA_CACHE_DIR), cold for the first-run numbers.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
import argparse
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import ROOT, loglog_slope, provenance, write_json  # noqa: E402

from rodsweep.config import load_study  # noqa: E402
from rodsweep.model.scene import paper_scene  # noqa: E402
from rodsweep.model.solver import Solver  # noqa: E402
from rodsweep.model.state import rest_state  # noqa: E402
from rodsweep.solve import branches  # noqa: E402
from rodsweep.solve.frequency import measure, refine  # noqa: E402
from rodsweep.solve.integrate import integrate, warm_up  # noqa: E402
from rodsweep.sweep import run_study  # noqa: E402

CFG = ROOT / "configs"
TMP = Path(tempfile.mkdtemp(prefix="bench_sweep_"))


def baseline() -> float:
    """One 20 s FF integration (slack 0.3, F = 20 N/m, Morrison, N = 50, dt = 0.01), s."""
    sc = paper_scene("FF", slack=0.3, F=20.0, drag="morrison")
    u0 = branches.cached_base_state(sc, 50).u
    t0 = time.perf_counter()
    integrate(sc, rest_state(u0), solver=Solver(n_elements=50), t_end=20.0, save_dt=0.05)
    return time.perf_counter() - t0


def _spin(n: int = 5_000_000) -> None:
    s = 0
    for i in range(n):
        s += i


def capacity(repeat: int = 3) -> dict:
    """How much parallelism the machine gives right now: wall of one CPU-bound process against
    two at once (each the same pure-Python loop). ``capacity`` = 2 T(1) / T(2): 2 on two idle
    cores, 1 when the machine gives us one core's worth. An -j 2 speed-up cannot exceed it."""
    from multiprocessing import Process
    t = {1: [], 2: []}
    for _ in range(repeat):
        for k in (1, 2):
            ps = [Process(target=_spin) for _ in range(k)]
            t0 = time.perf_counter()
            for q in ps:
                q.start()
            for q in ps:
                q.join()
            t[k].append(time.perf_counter() - t0)
    one, two = statistics.median(t[1]), statistics.median(t[2])
    return {"one_process_s": one, "two_processes_s": two, "capacity": 2 * one / two}


def cli_run(cfg: Path, jobs: int, cache_dir: Path, backend: str = "loky") -> dict:
    """``rodsweep run`` in a subprocess: its wall time and the results file's attributes."""
    out = TMP / f"{cfg.stem}-{backend}-{jobs}-{time.monotonic_ns()}.h5"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    t0 = time.perf_counter()
    p = subprocess.run(["rodsweep", "run", str(cfg), "-o", str(out), "-j", str(jobs), "--quiet",
                        "--backend", backend], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode not in (0, 3, 4):
        raise RuntimeError(f"{cfg}: exit {p.returncode}: {p.stderr[-2000:]}")
    with h5py.File(out, "r") as f:
        g = f[[k for k in f if k != "provenance"][0]]
        attrs = {("sweep_wall_s" if k == "wall_s" else k): (v.item() if hasattr(v, "item") else v)
                 for k, v in g.attrs.items()
                 if k.startswith(("warm_up", "worker", "backend", "points_wall")) or k == "wall_s"}
        attrs["point_wall_s"] = [float(x) for x in g["wall_s"][:]]
    out.unlink()
    return {"wall_s": wall, **attrs}


def fixed_costs(cache: Path) -> dict:
    """First run (cold cache) and warm runs of the quick start; CLI import; warm-up parts."""
    # the README's command: default backend (auto), -j 2
    res = {"quickstart_first_run": cli_run(CFG / "quickstart.yaml", 2, cache, backend="auto")}
    res["quickstart_warm"] = [cli_run(CFG / "quickstart.yaml", j, cache, backend="auto")
                              for j in (2, 1, 2, 1)]
    res["quickstart_warm_median_s"] = {
        f"j{j}": statistics.median(r["wall_s"] for r in res["quickstart_warm"][j % 2 == 1::2]
                                   ) for j in (2, 1)}
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import rodsweep.cli"], check=True)
    res["cli_import_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import sys"], check=True)
    res["python_start_s"] = time.perf_counter() - t0
    code = ("import json; from rodsweep.solve.integrate import warm_up; w = warm_up(); "
            "print(json.dumps(dict(seconds=w.seconds, compile_s=w.compile_s, compiled=w.compiled, "
            "loaded=w.loaded)))")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    runs = []
    for _ in range(2):   # the first compiles the dynamics (the quick start did not), the second loads
        p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                           check=True)
        runs.append(json.loads(p.stdout.strip().splitlines()[-1]))
    res["warm_up_dynamics_cold"], res["warm_up_all_warm"] = runs
    return res


OLD_KERNEL_CODE = """
import importlib.util, json, sys
import rodsweep.model.kernels
spec = importlib.util.spec_from_file_location("rodsweep.model.kernels.rod2d", sys.argv[1])
mod = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = mod
spec.loader.exec_module(mod)
rodsweep.model.kernels.rod2d = mod
from rodsweep.solve.integrate import warm_up
w = warm_up()
print(json.dumps(dict(seconds=w.seconds, compile_s=w.compile_s, compiled=w.compiled)))
"""


def compile_ab(rev: str = "94c7d7c") -> dict:
    """Cold compile of the planar kernels (statics + dynamics), this tree's rod2d.py against the
    one of ``rev`` (integer literals as ``mode`` / save index: ``assemble`` compiled 3 times,
    ``_save`` twice), each in a fresh process with an empty cache, interleaved twice."""
    old = TMP / "rod2d_old.py"
    old.write_text(subprocess.run(["git", "show", f"{rev}:rodsweep/model/kernels/rod2d.py"],
                                  cwd=ROOT, capture_output=True, text=True, check=True).stdout)
    new = ROOT / "rodsweep" / "model" / "kernels" / "rod2d.py"
    out = {"rev": rev, "old": [], "new": []}
    for k in range(2):
        for name, path in (("old", old), ("new", new)):
            env = dict(os.environ, NUMBA_CACHE_DIR=str(TMP / f"ab-{name}-{k}"))
            p = subprocess.run([sys.executable, "-c", OLD_KERNEL_CODE, str(path)], env=env,
                               capture_output=True, text=True)
            if p.returncode:   # the rest of the tree no longer runs on the old kernel
                last = (p.stderr.strip().splitlines() or ["?"])[-1]
                print(f"cold compile A/B against {rev}: skipped ({last[:160]})", flush=True)
                return {"rev": rev, "skipped": last}
            out[name].append(json.loads(p.stdout.strip().splitlines()[-1]))
    o = statistics.median(r["compile_s"] for r in out["old"])
    n = statistics.median(r["compile_s"] for r in out["new"])
    out.update(old_compile_s=o, new_compile_s=n, ratio=o / n)
    print(f"cold compile of the planar kernels: {rev} {o:.1f} s, now {n:.1f} s ({o / n:.2f}x)",
          flush=True)
    return out


def continuation_ab(repeat: int = 3) -> dict:
    """A static branch (FF, slack 0.3, Morrison, N = 50, up to its fold) with the banded block
    elimination against the sparse solve of the whole bordered matrix (the previous method,
    forced by a negative acceptance tolerance); both give the same branch."""
    sc = paper_scene("FF", slack=0.3, drag="morrison")
    u0 = branches.cached_base_state(sc, 50).u
    out = {}
    keep = branches.BORDER_RTOL
    for name, rtol in (("banded", keep), ("sparse", -1.0)):
        branches.BORDER_RTOL = rtol
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            br = branches.static_branch(sc, u0, F_max=60.0, stop_at_fold=True)
            times.append(time.perf_counter() - t0)
        out[name] = {"s": min(times), "points": len(br.F), "fold": br.folds[0]}
    branches.BORDER_RTOL = keep
    out["ratio"] = out["sparse"]["s"] / out["banded"]["s"]
    print(f"static branch to the fold: banded {out['banded']['s']:.3f} s, sparse "
          f"{out['sparse']['s']:.3f} s ({out['ratio']:.1f}x), folds {out['banded']['fold']:.9f} / "
          f"{out['sparse']['fold']:.9f}", flush=True)
    return out


def new_studies(repeat: int, cache: Path) -> dict:
    """The second wave's studies measured like the smoke sweeps: the 3D smoke (frequency with
    model: auto) and the cycles smoke, -j 1 against -j 2, and their cold compile (3D kernels)."""
    out = {}
    cold = TMP / "numba-cache-3d"
    out["smoke-3d_first_run"] = cli_run(CFG / "smoke-3d.yaml", 2, cold, backend="auto")
    print(f"smoke-3d first run (cold cache): {out['smoke-3d_first_run']['wall_s']:.1f} s, compile "
          f"{out['smoke-3d_first_run'].get('warm_up_compile_s', math.nan):.1f} s", flush=True)
    for name in ("smoke-3d", "cycles-smoke"):   # the 3D and orbit kernels into this cache first
        cli_run(CFG / f"{name}.yaml", 1, cache, backend="sequential")
    out.update(scaling([CFG / "smoke-3d.yaml", CFG / "cycles-smoke.yaml"], repeat, cache,
                       dask=False))
    return out


def worker_start() -> dict:
    """Seconds from a fresh loky pool of 2 to two finished import-only tasks (spawn + the
    imports a sweep's worker makes), and the same on the reused pool."""
    code = """
import json, time
t0 = time.perf_counter()
from joblib import Parallel, delayed
def job():
    import importlib, time
    t = time.process_time()
    importlib.import_module("rodsweep.sweep"); importlib.import_module("rodsweep.studies.frequency")
    return time.process_time() - t
cpu = Parallel(n_jobs=2)(delayed(job)() for _ in range(2))
t1 = time.perf_counter()
Parallel(n_jobs=2)(delayed(job)() for _ in range(2))
print(json.dumps({"fresh_pool_s": t1 - t0, "reused_pool_s": time.perf_counter() - t1,
                  "import_cpu_s_per_worker": cpu}))
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])


def scaling(cfgs, repeat: int, cache: Path, dask: bool = True) -> dict:
    out = {}
    for cfg in cfgs:
        runs = {"j1": [], "j2": [], "j2auto": [], "j2threads": [], "dask2": [], "baseline_s": [],
                "capacity": []}
        for _ in range(repeat):
            runs["baseline_s"].append(baseline())
            runs["capacity"].append(capacity(1)["capacity"])
            runs["j1"].append(cli_run(cfg, 1, cache))
            runs["j2"].append(cli_run(cfg, 2, cache))                    # --backend loky: workers
            runs["j2auto"].append(cli_run(cfg, 2, cache, backend="auto"))  # what a user gets
            runs["j2threads"].append(cli_run(cfg, 2, cache, backend="threads"))
            if dask:
                runs["dask2"].append(cli_run(cfg, 2, cache, backend="dask"))
            else:
                runs["dask2"].append({"wall_s": math.nan, "sweep_wall_s": math.nan})
        med = {k: statistics.median(r["wall_s"] for r in runs[k])
               for k in ("j1", "j2", "j2auto", "j2threads", "dask2")}
        sweep = {k: statistics.median(r["sweep_wall_s"] for r in runs[k]) for k in ("j1", "j2", "dask2")}
        points = {k: statistics.median(r.get("points_wall_s", math.nan) for r in runs[k])
                  for k in ("j1", "j2", "j2auto", "j2threads")}
        work = statistics.median(sum(r["point_wall_s"]) for r in runs["j1"])
        longest = statistics.median(max(r["point_wall_s"]) for r in runs["j1"])
        fixed = med["j1"] - work     # what a second core cannot share: start-up, file, table
        out[cfg.stem] = {
            "runs": runs, "median_wall_s": med,
            "speedup_j2_over_j1": med["j1"] / med["j2"],
            "speedup_j2auto_over_j1": med["j1"] / med["j2auto"],
            "speedup_j2threads_over_j1": med["j1"] / med["j2threads"],
            "backend_used_auto": runs["j2auto"][0].get("backend_used", ""),
            "dask2_efficiency": med["j1"] / (2 * med["dask2"]),
            "points": len(runs["j1"][0]["point_wall_s"]),
            "point_work_s_j1": work, "longest_point_s_j1": longest,
            "ideal_speedup_2_workers": work / max(longest, work / 2),
            "fixed_s_j1": fixed,
            # Amdahl: the fixed part once, the points on 2 cores at best (speculation can split
            # a long bisection point, so the bound takes half the work, not the longest point)
            "bound_speedup_2_cores_with_fixed": med["j1"] / (fixed + work / 2),
            "median_capacity": statistics.median(runs["capacity"]),
            "median_baseline_s": statistics.median(runs["baseline_s"]),
            "j1_wall_in_baselines": med["j1"] / statistics.median(runs["baseline_s"]),
            "median_sweep_wall_s": sweep, "speedup_j2_over_j1_sweep_only": sweep["j1"] / sweep["j2"],
            # the points alone (after start-up and warm-up, the file's points_wall_s): what
            # --jobs can share; its bound on 2 cores is the work over max(work / 2, the longest
            # point) without speculation, work / (work / 2) = 2 with it
            "median_points_wall_s": points,
            "speedup_points_only": {k: points["j1"] / points[k] for k in points}}
        print(f"{cfg.stem}: -j1 {med['j1']:.1f} s, -j2 {med['j2']:.1f} s "
              f"(speed-up {med['j1'] / med['j2']:.2f}, ideal {out[cfg.stem]['ideal_speedup_2_workers']:.2f}), "
              f"-j2 auto {med['j2auto']:.1f} s ({out[cfg.stem]['backend_used_auto']}), "
              f"-j2 threads {med['j2threads']:.1f} s (speed-up {med['j1'] / med['j2threads']:.2f}; "
              f"bound with the fixed {fixed:.1f} s: {out[cfg.stem]['bound_speedup_2_cores_with_fixed']:.2f}), "
              f"dask 2 workers {med['dask2']:.1f} s (efficiency {out[cfg.stem]['dask2_efficiency']:.2f}); "
              f"the points alone: -j1 {points['j1']:.2f} s, -j2 auto {points['j2auto']:.2f} s "
              f"({points['j1'] / points['j2auto']:.2f}x), threads {points['j1'] / points['j2threads']:.2f}x, "
              f"loky {points['j1'] / points['j2']:.2f}x; "
              f"machine capacity {out[cfg.stem]['median_capacity']:.2f}",
              flush=True)
    return out


def worker_memory() -> dict:
    """Peak resident memory (VmHWM) of each loky worker after the smoke frequency sweep run in
    this process (workers kept alive), and of this process, MiB."""
    from joblib.externals.loky import reusable_executor
    run_study(load_study(CFG / "smoke-frequency.yaml"), out=TMP / "mem.h5", jobs=2, quiet=True)
    ex = reusable_executor._executor   # the pool the sweep used, still alive
    peaks = []
    for pid in list(getattr(ex, "_processes", None) or {}):
        try:
            for line in Path(f"/proc/{pid}/status").read_text().splitlines():
                if line.startswith("VmHWM:"):
                    peaks.append(int(line.split()[1]) / 1024)
        except OSError:
            pass
    own = next(int(line.split()[1]) / 1024 for line in Path("/proc/self/status").read_text().splitlines()
               if line.startswith("VmHWM:"))
    return {"worker_peak_rss_mib": peaks, "parent_peak_rss_mib": own}


def frequency_point(repeat: int) -> dict:
    """A sweep over F at one scene (FF, slack 0.3, Morrison, N = 100, dt = 0.04, 40 s): each
    point with the branch cache, without it (the previous path), and its integration alone."""
    sc0 = paper_scene("FF", slack=0.3, F=20.0, drag="morrison")
    sol = Solver(n_elements=100, dt=0.04)
    branches.clear_cache()
    rows = []
    for F in (16.0, 20.0, 24.0, 28.0, 10.0):
        sc = sc0.with_(F=F)
        r = {"F": F, "cached_s": [], "uncached_s": [], "integration_s": []}
        for _ in range(repeat):
            t0 = time.perf_counter()
            u0 = branches.cached_base_state(sc, 100).u
            res = measure(sc, u0, solver=sol, t_end=40.0, t_max=40.0, save_dt=0.05)
            r["cached_s"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            measure(sc, u0, solver=sol, t_end=40.0, t_max=40.0, save_dt=0.05, cache=False)
            r["uncached_s"].append(time.perf_counter() - t0)
            start = branches.state_at_force(sc, u0, F, branch=branches.branch_through(sc, u0, F))
            t0 = time.perf_counter()
            integrate(sc, rest_state(u0 if start is None else start), solver=sol, t_end=40.0,
                      save_dt=0.05)
            r["integration_s"].append(time.perf_counter() - t0)
        r["start"] = res.start
        r["first_point_cached_s"] = r["cached_s"][0] if not rows else None
        c = min(r["cached_s"][1:] or r["cached_s"]) if not rows else min(r["cached_s"])
        r["point_over_integration"] = c / min(r["integration_s"])
        r["uncached_over_integration"] = min(r["uncached_s"]) / min(r["integration_s"])
        rows.append(r)
        print(f"frequency point F = {F:g}: cached {c:.3f} s, uncached {min(r['uncached_s']):.3f} s, "
              f"integration {min(r['integration_s']):.3f} s -> {r['point_over_integration']:.2f}x",
              flush=True)
    return {"rows": rows, "cache_stats": dict(branches.CACHE_STATS)}


def refine_cost() -> dict:
    sc = paper_scene("FF", slack=0.3, F=20.0, drag="morrison")
    out = {}
    for N, dt in ((30, 0.01), (50, 0.01)):
        sol = Solver(n_elements=N, dt=dt)
        for n in (N, 2 * N):
            branches.cached_base_state(sc, n)
        t0 = time.perf_counter()
        base = measure(sc, branches.cached_base_state(sc, N).u, solver=sol, t_end=40.0, t_max=80.0,
                       save_dt=0.05)
        t_none = time.perf_counter() - t0
        t0 = time.perf_counter()
        ref = refine(sc, solver=sol, t_end=40.0, t_max=80.0, save_dt=0.05)
        t_rich = time.perf_counter() - t0
        out[f"N{N}_dt{dt}"] = {"none_s": t_none, "richardson_s": t_rich, "ratio": t_rich / t_none,
                               "f_N": base.estimate.freq_hz, "f_2N": ref.f_2N,
                               "f_half_dt": ref.f_half_dt, "extrapolated": ref.extrapolated,
                               "error": ref.error, "runs": ref.runs,
                               "window_err": base.window_err, "reference": 0.549919}
        print(f"refine N={N}: none {t_none:.2f} s, richardson {t_rich:.2f} s ({ref.runs}); "
              f"f = {base.estimate.freq_hz:.6f}, extrapolated {ref.extrapolated:.6f} "
              f"+- {ref.error:.2g} (reference 0.549919), window err {base.window_err:.2g}", flush=True)
    return out


YAML = """study: frequency
sweep: {{bc: FF, slack: 0.3, drag: morrison, F: {{start: 16.0, stop: 28.0, num: {n}}}}}
solver: {{n_elements: {N}, dt: 0.02, t_end: {t}, t_max: {t}}}
"""


def growth(quick: bool) -> dict:
    """Sequential sweeps over F in this process (no worker noise): wall against N, t_end and the
    number of points, each varied about (N = 50, t_end = 40 s, 4 points); log-log slopes."""
    def sweep(N, t, n):
        path = TMP / f"g-{N}-{t}-{n}.yaml"
        path.write_text(YAML.format(N=N, t=t, n=n))
        branches.clear_cache()   # each sweep pays its own branch, as in a fresh worker
        t0 = time.perf_counter()
        run_study(load_study(path), out=TMP / f"g-{N}-{t}-{n}.h5", jobs=1, backend="sequential",
                  quiet=True)
        wall = time.perf_counter() - t0
        with h5py.File(TMP / f"g-{N}-{t}-{n}.h5", "r") as f:
            pts = f["frequency"]["wall_s"][:]
        return wall, float(pts.sum()), float(np.median(pts[1:]))
    grids = {"N": [25, 50, 100] + ([] if quick else [200]), "t_end": [20.0, 40.0, 80.0],
             "points": [2, 4, 8]}
    out = {}
    for axis, values in grids.items():
        r = [sweep(v if axis == "N" else 50, v if axis == "t_end" else 40.0,
                   v if axis == "points" else 4) for v in values]
        walls, pts, later = ([x[i] for x in r] for i in range(3))
        out[axis] = {"values": values, "wall_s": walls, "exponent": loglog_slope(values, walls),
                     "points_s": pts, "points_exponent": loglog_slope(values, pts),
                     "later_point_s": later, "later_point_exponent": loglog_slope(values, later)}
        print(f"sweep cost vs {axis}: wall {[round(w, 2) for w in walls]} s (exponent "
              f"{out[axis]['exponent']:.2f}), points {[round(w, 2) for w in pts]} s (exponent "
              f"{out[axis]['points_exponent']:.2f}), a point after the first "
              f"{[round(w, 3) for w in later]} s (exponent {out[axis]['later_point_exponent']:.2f})",
              flush=True)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--fig5a", type=Path, default=None)
    ap.add_argument("--repeat", type=int, default=None)
    args = ap.parse_args(argv)
    repeat = args.repeat or (1 if args.quick else 3)
    fig5a = args.fig5a or CFG / "paper" / ("quick" if args.quick else "") / "fig5a.yaml"
    t_all = time.perf_counter()
    cache = TMP / "numba-cache"
    warm_up()
    res = {"provenance": provenance(sys.argv), "quick": args.quick}
    res["baseline_s_start"] = baseline()
    res["capacity_start"] = capacity()
    print(f"machine capacity (2 T1 / T2 of a CPU-bound loop): {res['capacity_start']['capacity']:.2f}",
          flush=True)
    res["fixed_costs"] = fixed_costs(cache)
    fc = res["fixed_costs"]
    warm = [r["wall_s"] for r in fc["quickstart_warm"]]
    print(f"quick start: first run (cold cache, -j 2) {fc['quickstart_first_run']['wall_s']:.1f} s "
          f"(warm-up {fc['quickstart_first_run'].get('warm_up_s', math.nan):.1f} s, compile "
          f"{fc['quickstart_first_run'].get('warm_up_compile_s', math.nan):.1f} s); warm -j2 "
          f"{warm[0]:.1f}/{warm[2]:.1f} s, -j1 {warm[1]:.1f}/{warm[3]:.1f} s; CLI import "
          f"{fc['cli_import_s']:.2f} s (python alone {fc['python_start_s']:.2f} s); dynamics "
          f"compile {fc['warm_up_dynamics_cold']['compile_s']:.1f} s", flush=True)
    res["compile_ab"] = compile_ab()
    res["continuation_ab"] = continuation_ab()
    res["worker_start"] = worker_start()
    print(f"worker start: fresh pool of 2 {res['worker_start']['fresh_pool_s']:.2f} s, reused "
          f"{res['worker_start']['reused_pool_s']:.2f} s", flush=True)
    res["scaling"] = scaling([CFG / "smoke-critical.yaml", CFG / "smoke-frequency.yaml"], repeat,
                             cache)
    res["scaling"]["fig5a"] = scaling([fig5a], 1, cache, dask=False)[fig5a.stem]
    res["scaling"]["fig5a"]["config"] = str(fig5a.relative_to(ROOT))
    res["new_studies"] = new_studies(1 if args.quick else 2, cache)
    res["memory"] = worker_memory()
    print(f"peak RSS per worker {res['memory']['worker_peak_rss_mib']} MiB, parent "
          f"{res['memory']['parent_peak_rss_mib']:.0f} MiB", flush=True)
    res["frequency_point"] = frequency_point(max(repeat, 3))
    res["refine"] = refine_cost()
    res["growth"] = growth(args.quick)
    res["baseline_s_end"] = baseline()
    res["capacity_end"] = capacity()
    res["wall_total_s"] = time.perf_counter() - t_all
    write_json("bench_sweep_quick.json" if args.quick else "bench_sweep.json", res)
    print(json.dumps({k: v for k, v in res.items() if k in ("baseline_s_start", "baseline_s_end",
                                                            "wall_total_s")}))


if __name__ == "__main__":
    main()

"""Benchmark of periodic-orbit shooting and continuation (docs/cycles.md): FF slack 0.3 with
Morrison drag at N = 50, dt = 0.01, one process. Prints the numbers and writes them to
docs/perf/bench_cycles.json.

    python scripts/bench_cycles.py [--points 40]
"""

import argparse
import json
import platform
import time
from pathlib import Path

from rodsweep.model.scene import Perturbation, paper_scene
from rodsweep.model.solver import Solver
from rodsweep.model.state import rest_state
from rodsweep.solve import orbits as O
from rodsweep.solve.integrate import integrate
from rodsweep.solve.statics import base_state

ap = argparse.ArgumentParser()
ap.add_argument("--points", type=int, default=40)
ap.add_argument("--N", type=int, default=50)
args = ap.parse_args()
N, F = args.N, 12.5
sc = paper_scene("FF", slack=0.3, F=F, drag="morrison", perturbation=Perturbation(1e-3, 0.5))
solver = Solver(n_elements=N, dt=0.01)
eq = base_state(sc, N)
st, T, _ = O.from_integration(sc, rest_state(eq.u), solver=solver, t_settle=60.0)
st.t = 0.0
O.shoot(sc, st, T, solver=solver)                      # compile / warm
n = int(round(T / solver.dt))
sc0 = sc.with_(perturbation=Perturbation(0.0, 0.5))
t0 = time.perf_counter()
for _ in range(5):
    integrate(sc0, st, solver=Solver(n_elements=N, dt=T / n), t_end=T, init=False)
t_period = (time.perf_counter() - t0) / 5
om = O.make_map(sc, solver, n)
t0 = time.perf_counter()
ev = O.evaluate(om, st, T, F)
t_eval = time.perf_counter() - t0
t0 = time.perf_counter()
for _ in range(5):
    O.jvp(om, ev, O.pack(om, st))
t_jvp = (time.perf_counter() - t0) / 5
t0 = time.perf_counter()
orb = O.shoot(sc, st, T, solver=solver, multipliers=0)
t_shoot = time.perf_counter() - t0
t0 = time.perf_counter()
O.floquet(om, orb, k=8)
t_floquet = time.perf_counter() - t0
t0 = time.perf_counter()
br = O.continue_branch(sc, orb, solver=solver, F_min=5.0, F_max=30.0, ds=0.1,
                       max_points=args.points // 2, T_max=2.5 * orb.T)
t_branch = time.perf_counter() - t0
out = {
    "case": f"FF slack 0.3 morrison F = {F} N/m, N = {N}, dt = T/n = {T / n:.5f} s, n = {n}",
    "machine": platform.processor() or platform.machine(),
    "plain_period_s": t_period, "map_evaluation_s": t_eval, "jvp_s": t_jvp,
    "shoot_s": t_shoot, "shoot_iterations": orb.iterations, "shoot_products": orb.products,
    "newton_iteration_s": t_shoot / orb.iterations,
    "newton_iteration_in_periods": t_shoot / orb.iterations / t_period,
    "floquet_s": t_floquet, "branch_points": len(br.orbits), "branch_s": t_branch,
    "branch_s_per_point": t_branch / len(br.orbits), "branch_ends": [br.end_down, br.end_up],
    "trivial_multiplier_error": abs(orb.trivial - 1), "period_s": orb.T,
}
for k, v in out.items():
    print(f"{k:28s} {v}")
path = Path(__file__).resolve().parents[1] / "docs" / "perf" / "bench_cycles.json"
path.parent.mkdir(parents=True, exist_ok=True)
path.write_text(json.dumps(out, indent=1, default=str) + "\n")
print("wrote", path)

"""What the engine can do: one constant per physical or numerical limit, used both by the
study-file validator (:mod:`rodsweep.schema`, :mod:`rodsweep.config`) and by the code that would
fail beyond it, so that anything the engine cannot do is refused when the study file is read
(exit 2), never as a failed point. A leaf: imports nothing of rodsweep.

Two kinds: *engine limits* (the engine cannot do it; always refused) and *machine limits*
(the machine probably should not: refused unless the user passes ``--allow-large``).
"""

#: slack 1 - L_ee/L of a pre-stressed rod: the continuation from the Euler mode is tested up to
#: 0.6 (physics.md studies 0.05..0.5; beyond ~0.6 the first-mode shape approaches self-contact)
SLACK_MAX = 0.6
#: segments of the discretization
N_MIN = 2
#: spectral radius of generalized-alpha
RHO_INF_MIN, RHO_INF_MAX = 0.0, 1.0
#: a failed step is retried as up to 2**MAX_HALVINGS_MAX sub-steps
MAX_HALVINGS_MAX = 10
#: a run must span at least this many time steps (t_end / dt): with fewer, the perturbation and
#: the energy balance are not resolved (dt = 1, t_end = 0.5 gave one step and a residual of 1 J)
STEPS_MIN = 10

# ---------------------------------------------------------------- machine limits (--allow-large)
#: largest number of segments without --allow-large (memory and time grow linearly; 2000 is 40x
#: the default and ~0.5 s per simulated second)
N_MAX = 2000
#: time steps of one run (t_max / dt; t_end / dt for simulate): 1e7 steps at N = 50 are ~20 min
STEPS_PER_RUN_MAX = 10_000_000
#: time steps of the whole sweep (estimated): 1e9 steps at N = 50 are ~28 h on one core
STEPS_TOTAL_MAX = 1_000_000_000
#: points of one sweep (the product of the axes' lengths, before collapse)
POINTS_MAX = 10_000
#: bytes of the trajectory one run holds in memory (saved samples x state size)
RUN_MEMORY_MAX = 2 * 1024**3
#: bytes of per-point arrays (traces, shapes) stored in the results file
STORED_BYTES_MAX = 4 * 1024**3

# ---------------------------------------------------------------- quality of a finished point
#: energy residual |E_B + E_K - E(0) - (W_F - D + W_pert)| allowed, relative to the follower
#: work |W_F|, plus an absolute floor in J (defaults give 1e-4 relative; dt = 1 gave 1.0 J)
ENERGY_RTOL, ENERGY_ATOL = 1e-2, 1e-9
#: Newton iterations per step, as a fraction of solver.max_newton, that count as "near the cap"
NEWTON_NEAR_CAP = 0.75

# ---------------------------------------------------------------- cost model of the estimate
#: seconds per time step per segment of rod2d.run on one core: 102 us per step at N = 50 and
#: 186 us at N = 100 (scripts/bench_core.py, docs/perf/bench_core.md: exponent 0.97 in N)
STEP_S_PER_SEGMENT = 2.0e-6
#: a bisection run's time step costs this fraction of the flapping step above: most runs stay
#: near rest, where the chord iteration keeps its factors from step to step (measured from the
#: t_simulated, n_runs and wall_s columns of the paper's runs at N = 50: 45 us per step over
#: fig5a's 20 seeded rows, 19 us over fig5a-cantilever's 3 rows, against 102 us for a flapping
#: step; the estimate of smoke-critical's work went from 3.3x to 1.5x the measured, Fig. 5a's
#: from 3.9x to 2.5x)
BISECTION_STEP_FACTOR = 0.4
#: seconds of one point of a periodic-orbit branch (cycles study: Newton-Krylov shooting and
#: the Floquet multipliers) at N = 50, dt = 0.01 (scripts/bench_cycles.py, docs/perf/
#: bench_cycles.json: 2.11 s per point over a 41-point branch of FF slack 0.3 [M])
CYCLE_POINT_S = 2.1
#: seconds per time step per segment of rod3d.run (measured with the chord iteration: 140 us per
#: step at N = 20 and 341 us at N = 50, FF slack 0.3 [M], F = 20 N/m, 40 s; Newton took 199 and
#: 508 us)
STEP3D_S_PER_SEGMENT = 7.0e-6
#: seconds of the out-of-plane onset along the static branch (model auto / 3d, a linear critical
#: row) at N = 50, and its exponent in N (measured 0.48 s at N = 30, 1.35 s at N = 50)
OOP_POINT_S, OOP_EXPONENT = 1.35, 2.0
#: seconds of one linear-stability point (FF / PF, slack 0.1-0.3, Morrison) at N = 50 and the
#: exponent of its growth with N (0.46-0.60 s per quick-start point after the banded
#: continuation; 0.67x that with the QR null space, the dense Jacobians from the band and the
#: banded static Newton, docs/performance.md section 6.10; 0.14-0.30 s, median 0.24 s, since a
#: fold's fine walks take the spectrum at their end only, section 6.11)
LINEAR_POINT_S, LINEAR_EXPONENT = 0.24, 1.0
#: seconds of one basestate point at N = 200 and the exponent in N (measured: 0.40 s at N = 200,
#: 0.145 s at N = 100)
BASESTATE_POINT_S, BASESTATE_EXPONENT = 0.4, 1.5
#: seconds of the static part of a dynamic point (base state, continuation) at N = 50
STATIC_POINT_S = 0.1
#: seconds a parallel worker needs before its first point (imports, loading numba's cache;
#: measured 0.7 s idle to 1.4 s at load 2 per loky worker: the workers_started / worker_* attributes
#: of a results file)
WORKER_START_S = 1.5
#: a sweep whose estimated work is below this many seconds per worker that would start runs in
#: the parent process under ``--backend auto`` (rodsweep.sweep.in_process): a worker's start-up
#: (imports, loading the kernels) costs about this much, so workers would not pay for themselves
IN_PROCESS_S = WORKER_START_S
#: ``--backend auto`` runs a sweep in threads of its process (no worker start-up, one cache)
#: when at most this share of its estimated work is Python holding the GIL (statics, linear
#: stability: rodsweep.sweep.threads_pay); measured, threads against loky -j 2: 1.1-1.5x faster
#: at estimated shares of 2-17 % (smoke-3d, fig6-high, fig6, smoke-critical, fig5a-cantilever),
#: 0.85-1.0x at 48-50 % (fig5a-n100, fig5a; docs/performance.md section 6.5)
THREADS_GIL_SHARE = 1.0 / 3.0
#: first-run numba compilation, seconds, of the parts a warm-up compiles (WarmUp.parts: statics,
#: +dynamics, +3d, +orbits); measured on the idle 2-core machine: statics 2.3 s, dynamics 6.2 s,
#: 3D 15 s, orbits 2.6 s (docs/performance.md section 6.1)
COMPILE_PARTS_S = {"statics": 3, "dynamics": 7, "3d": 16, "orbits": 3}
#: the largest of them (kept for the estimate's wording)
COMPILE_S = sum(COMPILE_PARTS_S.values())


def warm_up_parts(points, model: str, extra: str = "") -> str:
    """What a sweep's warm-up compiles, as "+"-joined parts (the one rule, used by
    ``rodsweep.solve.integrate.warm_up`` and by the sweep's compile notice): the planar statics
    always; the planar dynamics unless every point (the sweep's point dicts; None: unknown) has
    ``method: linear``; the 3D kernels unless ``model`` is ``planar``; then a study's ``extra``
    kernels (e.g. "orbits")."""
    dynamics = points is None or any(p.get("method") != "linear" for p in points)
    return "+".join(["statics"] + ["dynamics"] * dynamics + ["3d"] * (model != "planar")
                    + ([extra] if extra else []))


def compile_s(parts: str) -> int:
    """Estimated first-run compile time of a warm-up of ``parts`` ("statics+dynamics+3d")."""
    return sum(COMPILE_PARTS_S.get(p, 0) for p in parts.split("+"))

# ---------------------------------------------------------------- study files (YAML)
#: nodes of a study file after alias expansion ("billion laughs" guard) and nesting depth
YAML_NODES_MAX = 20_000
YAML_DEPTH_MAX = 32
#: bytes of a study file
YAML_BYTES_MAX = 1024**2

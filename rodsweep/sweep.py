"""Fan-out of a study's points; every point becomes a row, a status and a quality.

On workers (loky, Dask) one joblib task per point (``batch_size=1``), results streamed back as
they finish (``return_as="generator_unordered"``); in this process one point after another, or
``--jobs`` threads (:func:`in_threads`); joblib is imported only for workers. Every result is
written by the parent alone (:mod:`rodsweep.store`).
The study's ``warm_up`` runs in the parent first (and on every Dask worker), so the numba cache
is filled before the workers start. A point that raises becomes ``status="failed"`` with the
message ``"Type: text"``. Results do not depend on ``jobs`` or the backend: each point is
computed from its own parameters only.

Honest outcomes: a finished point also gets a ``quality`` ("ok", or what is wrong with its
numerical evidence), returned by the study or derived from its columns (:func:`quality_of`);
the summary counts them.

Signals: SIGINT and SIGTERM stop the sweep alike. Rows already written stay as they are; the
others are marked ``interrupted``; exit 130 (SIGINT) or 143 (SIGTERM). A row's write runs with
both signals deferred, so a signal can never leave a finished row half written or mislabelled;
the interruption marks only rows the file still holds as ``pending``.

Backends: ``loky`` (local processes, ``jobs`` of them; -1 = all cores), ``threads`` (``jobs``
threads of this process: no start-up, one numba cache load, caches shared by all points; the
kernels release the GIL, so the integrations of different points run on different cores),
``sequential`` (in-process, one point at a time, for debugging), ``dask`` (with ``scheduler``
an existing cluster's address, else a ``LocalCluster(n_workers=jobs, threads_per_worker=1)``
started for the sweep; needs the extra ``rodsweep[dask]``).

Idle cores: once fewer points are left than workers (in-process: always, ``jobs`` - 1 of
them), the sweep lends the idle ones as tokens (:func:`lender`, :mod:`rodsweep.slots`); a
point's bisection runs its likely next runs on them (:mod:`rodsweep.solve.speculate`), which
changes when its results are ready, not what they are. The file records ``speculative_runs``
and ``speculative_wasted``.
"""

from __future__ import annotations

import importlib.util
import math
import os
import queue
import signal
import sys
import threading
import time
import warnings
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import rodsweep
from rich.console import Console
from rich.text import Text

from rodsweep import limits, slots, studies
from rodsweep.progress import describe, results_table
from rodsweep.progress import progress as show_progress
from rodsweep.config import Study
from rodsweep.schema import StudyFile
from rodsweep.store import StoreError, SweepWriter

BACKENDS = ("auto", "loky", "threads", "dask", "sequential")
#: the quality column the sweep adds to studies that declare none
QUALITY_COLUMN = studies.Column("quality", "str", "", "ok, or why the numerical evidence is poor")
#: quality values that count as "ok" (the frequency study's own column says "periodic")
OK_QUALITIES = ("ok", "periodic")


class SweepError(Exception):
    """Unusable sweep options (backend, jobs, scheduler) or an unusable backend."""


@dataclass(frozen=True)
class Summary:
    """Outcome of :func:`run_study`. ``exit_code``: 0 all done and ok (or poor quality without
    ``strict``), 3 some failed, 4 (``strict`` only) some poor, 130 SIGINT, 143 SIGTERM."""

    path: Path
    study: str
    n_points: int
    n_done: int
    n_failed: int
    n_skipped: int
    n_interrupted: int
    wall_s: float
    qualities: dict = field(default_factory=dict)
    signal: int | None = None
    strict: bool = False

    @property
    def n_poor(self) -> int:
        return sum(n for q, n in self.qualities.items() if q not in OK_QUALITIES)

    @property
    def exit_code(self) -> int:
        if self.n_interrupted or self.signal is not None:
            return 143 if self.signal == signal.SIGTERM else 130
        if self.n_failed:
            return 3
        return 4 if self.strict and self.n_poor else 0

    def quality_text(self) -> str:
        ok = sum(n for q, n in self.qualities.items() if q in OK_QUALITIES)
        parts = [f"{ok} ok"] + [f"{n} {q}" for q, n in sorted(self.qualities.items(),
                                                              key=lambda kv: (-kv[1], kv[0]))
                                if q not in OK_QUALITIES]
        return ", ".join(parts)

    def line(self) -> str:
        extra = f", {self.n_skipped} already done" if self.n_skipped else ""
        extra += f", {self.n_interrupted} interrupted" if self.n_interrupted else ""
        quality = f"; done points: {self.quality_text()}" if self.n_done else ""
        return (f"{self.path}: {self.study}: {self.n_done}/{self.n_points} done, "
                f"{self.n_failed} failed{extra}{quality} ({self.wall_s:.1f} s)")


# --------------------------------------------------------------------------- quality
def quality_of(name: str, row: dict, model: StudyFile) -> str:
    """"ok" or a short label of what is wrong with a done point's numerical evidence.

    A ``quality`` the study returned wins. Else, from the columns present: critical
    ``onset == "undecided"``; simulate energy residual beyond ``limits.ENERGY_RTOL`` of the
    follower work, retried steps, or Newton iterations per step near ``solver.max_newton``.
    """
    q = row.get("quality")
    if isinstance(q, str) and q:
        return q
    if name == "critical" and row.get("onset") == "undecided":
        return "undecided"
    if name == "simulate" and "energy_residual" in row:
        res, work = abs(row.get("energy_residual") or 0.0), abs(row.get("W_F_end") or 0.0)
        if not math.isfinite(res) or res > limits.ENERGY_RTOL * work + limits.ENERGY_ATOL:
            return "energy-residual"
        if (row.get("retried_steps") or 0) > 0:
            return "retried-steps"
        steps = row.get("steps") or 0
        if steps and row.get("newton_iterations", 0) / steps >= limits.NEWTON_NEAR_CAP * model.solver.max_newton:
            return "newton-near-cap"
    return "ok"


# --------------------------------------------------------------------------- signals
class _Signals:
    """SIGINT and SIGTERM raise KeyboardInterrupt once (the first one; later ones are noted and
    ignored while the sweep cleans up), except inside :meth:`deferred`, where the signal waits
    for the block's end. Installed only in the main thread."""

    def __init__(self, ignore_after: bool = False):
        self.received: int | None = None
        self.stopping, self.ignore_after = False, ignore_after
        self._depth, self._pending, self._old = 0, False, {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc):
        for sig, handler in self._old.items():
            signal.signal(sig, signal.SIG_IGN if self.ignore_after else handler)
        return False

    def _handler(self, signum, frame):
        if self.received is not None or self.stopping:
            self.received = self.received or signum
            return
        self.received = signum
        if self._depth:
            self._pending = True
            return
        raise KeyboardInterrupt

    def stop_raising(self):
        """From now on every signal is only noted (the sweep is cleaning up)."""
        self.stopping = True

    @contextmanager
    def deferred(self):
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
            if not self._depth and self._pending:
                self._pending = False
                if not self.stopping:
                    raise KeyboardInterrupt


# --------------------------------------------------------------------------- workers and backends
def n_workers(jobs: int) -> int:
    """``jobs`` with -1 meaning all cores; SweepError for 0 or < -1."""
    if jobs == -1:
        return os.cpu_count() or 1
    if jobs < 1:
        raise SweepError(f"--jobs must be >= 1 or -1 for all cores (got {jobs})")
    return jobs


def check_options(backend: str, jobs: int, scheduler: str | None) -> int:
    """Validate the sweep options before any work; returns the number of workers."""
    if backend not in BACKENDS:
        raise SweepError(f"--backend must be one of {', '.join(BACKENDS)} (got {backend!r})")
    if scheduler and backend != "dask":
        raise SweepError("--scheduler needs --backend dask")
    if backend == "dask" and importlib.util.find_spec("distributed") is None:
        raise SweepError("--backend dask needs dask.distributed, which is not installed: "
                         "pip install 'rodsweep[dask]'")
    return n_workers(jobs)


def connect_timeout() -> float:
    """Seconds to wait for a Dask scheduler (env RODSWEEP_CONNECT_TIMEOUT, default 10)."""
    try:
        return float(os.environ.get("RODSWEEP_CONNECT_TIMEOUT", "10"))
    except ValueError:
        return 10.0


@contextmanager
def _backend(backend: str, jobs: int, scheduler: str | None):
    """Connect the backend (before any file is touched) and yield ``warm_workers(warm_up)``, a
    function that warms every worker once the parent has filled numba's cache."""
    if backend in ("sequential", "threads"):   # no joblib: its import costs about 0.05 s
        yield lambda warm_up: None
    elif backend == "loky":
        from joblib import parallel_config  # noqa: PLC0415 - only the loky and dask backends
        with parallel_config(backend="loky", n_jobs=jobs):
            yield lambda warm_up: None
    else:
        from joblib import parallel_config  # noqa: PLC0415 - only the loky and dask backends
        from dask.distributed import Client, LocalCluster  # noqa: PLC0415 - optional dependency
        cluster = client = None
        try:
            if scheduler:
                try:
                    client = Client(scheduler, timeout=connect_timeout())
                except (OSError, TimeoutError) as exc:
                    raise SweepError(f"--scheduler {scheduler}: cannot connect within "
                                     f"{connect_timeout():g} s ({type(exc).__name__}: "
                                     f"{str(exc).splitlines()[0][:120] if str(exc) else 'timed out'})") from None
            else:
                cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, dashboard_address=None)
                client = Client(cluster)
            with parallel_config(backend="dask", n_jobs=-1):
                yield client.run   # fill each worker's numba cache before the first task
        finally:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()


def shutdown_workers() -> None:
    """Stop the reusable loky pool now (not at interpreter exit, where a signal would end in
    "Exception ignored" messages). Without a pool, nothing: ``get_reusable_executor()`` would
    create one (and start loky's resource-tracker process) only to stop it."""
    reusable = sys.modules.get("joblib.externals.loky.reusable_executor")
    if reusable is None or getattr(reusable, "_executor", True) is None:   # loky's private state
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reusable.get_reusable_executor().shutdown(wait=True, kill_workers=True)


def kernels_cold(parts: str = "statics+dynamics") -> bool:
    """Whether numba's cache lacks a kernel that a warm-up of ``parts`` (:class:`WarmUp.parts
    <rodsweep.solve.integrate.WarmUp>`: ``statics``, ``+dynamics``, ``+3d``, ``+orbits``) compiles, i.e.
    whether this run will compile: looks for the kernels' index files next to the source, in
    ``NUMBA_CACHE_DIR`` (numba >= 0.60 names the folder ``kernels_<hash of the path>``) and in
    the user-wide cache, newer than their source."""
    kernels = Path(rodsweep.__file__).resolve().parent / "model" / "kernels"
    wanted = [("rod2d", "assemble")]
    if "dynamics" in parts:
        wanted.append(("rod2d", "run"))
    if "3d" in parts:
        wanted += [("rod3d", "assemble"), ("rod3d", "run")]
    if "orbits" in parts:
        wanted.append(("rod2d", "orbit_run"))
    custom = os.environ.get("NUMBA_CACHE_DIR")   # when set, numba looks nowhere else
    roots = [Path(custom)] if custom else [Path.home() / ".cache" / "numba"]
    for module, function in wanted:
        src, pattern = kernels / f"{module}.py", f"{module}.{function}-*.nbi"
        found = [] if custom else list((kernels / "__pycache__").glob(pattern))
        for base in roots:
            found += list(base.glob(f"{kernels.name}_*/{pattern}"))
            found += list((base / kernels.relative_to(kernels.anchor)).glob(pattern))
        try:
            mtime = src.stat().st_mtime
            if not any(p.stat().st_mtime >= mtime for p in found):
                return True
        except OSError:
            return True
    return False


def in_process(study: Study, backend: str, jobs: int, n_todo: int) -> str:
    """Why the sweep runs in the parent process instead of on workers ("" when it does not).
    Backend ``auto``: when workers cannot pay for their start-up: one point to run, or the cost
    model's work (:meth:`rodsweep.config.Study.work`) under ``limits.IN_PROCESS_S`` per worker
    that would start. ``loky`` with one job runs in-process too (joblib's own rule)."""
    if backend != "auto" or jobs < 2:
        return ""
    if n_todo <= 1:
        return "one point to run"
    cpu = study.work().cpu_s
    if cpu is not None and cpu < limits.IN_PROCESS_S * min(jobs, n_todo):
        return (f"estimated work {cpu:.1f} s is below what {min(jobs, n_todo)} worker start-ups "
                "would cost")
    return ""


def threads_pay(study: Study, jobs: int) -> str:
    """Why ``auto`` runs a sweep in ``jobs`` threads of this process rather than on loky workers
    ("" when it does not): the points' work is mostly in the integration kernels, which release
    the GIL, so threads save the workers' start-up and share one cache. From the cost model: the
    Python part of the work (``Work.gil_s``: statics, linear stability, which in threads run one
    point at a time, :func:`in_threads`, and slow the others' Python between kernel calls) is at
    most ``limits.THREADS_GIL_SHARE`` of it. Unknown costs (a plug-in study): workers."""
    w = study.work()
    if jobs < 2 or w.cpu_s is None or w.gil_s is None or pool_running(jobs):
        return ""
    if w.gil_s <= limits.THREADS_GIL_SHARE * w.cpu_s:
        return (f"estimated work {w.cpu_s:.0f} s, of which {w.gil_s:.0f} s in Python (holding the "
                "GIL): threads need no worker start-up and share the caches")
    return ""


def pool_running(jobs: int) -> bool:
    """Whether this process already has loky's reusable pool of ``jobs`` live workers (a
    script that runs several studies, e.g. scripts/reproduce_paper.sh): their start-up is paid
    and their caches are warm, so threads would save nothing (measured there: fig6 13 s on the
    pool, 14 s in threads)."""
    reusable = sys.modules.get("joblib.externals.loky.reusable_executor")   # never imported: no pool
    ex = getattr(reusable, "_executor", None)   # loky's private state, guarded
    flags = getattr(ex, "_flags", None)
    try:
        return (ex is not None and not flags.broken and not flags.shutdown
                and getattr(ex, "_max_workers", 0) == jobs and len(ex._processes or {}) == jobs)
    except AttributeError:   # another loky version: assume no pool
        return False


def cost_order(points: list[dict], todo: list[int]) -> list[int]:
    """``todo`` with the longest points first (bisections, then integrations, then linear
    points), so that the last point to finish is a short one; stable within a class."""
    rank = {"bisection": 0, None: 1, "linear": 2}
    return sorted(todo, key=lambda i: rank.get(points[i].get("method"), 1))


# --------------------------------------------------------------------------- the sweep
def choose_backend(study: Study, backend: str, jobs: int, n_todo: int) -> tuple[str, str]:
    """(the backend to use, why it runs in this process or ""): ``auto`` with one job is
    sequential; with more, threads when :func:`in_process` or :func:`threads_pay` gives a
    reason, else loky; any other backend stays (with :func:`in_process`'s reason, "" unless
    ``auto``)."""
    here = in_process(study, backend, jobs, n_todo)
    if backend == "auto":
        here = here or threads_pay(study, jobs)
        backend = "sequential" if jobs < 2 else "threads" if here else "loky"
    return backend, here


def plan(study: Study, jobs: int, backend: str = "auto") -> str:
    """One line: points and the estimated work (limits' cost model) on the backend ``auto``
    (or ``backend``) picks: threads of this process start nothing."""
    chosen, _ = choose_backend(study, backend, jobs, len(study.points()))
    return f"{study.name}: {study.work().line(jobs, threads=chosen in ('threads', 'sequential'))}"


def run_study(study: Study, *, out: str | Path | None = None, jobs: int = 2, backend: str = "loky",
              scheduler: str | None = None, resume: bool = False, quiet: bool = False,
              argv: list[str] | None = None, force: bool = False, strict: bool = False,
              shutdown: bool = False, console: Console | None = None) -> Summary:
    """Run every point of ``study`` and write the results file ``out`` (default: the study's
    ``output.path``). ``resume`` keeps the rows already done in an existing file of the same
    configuration; ``force`` replaces a file of another study or configuration; ``strict``
    makes poor-quality rows exit 4; ``shutdown`` (the CLI's process, which exits next) stops the
    loky pool before returning and leaves SIGINT/SIGTERM ignored.
    Raises SweepError for bad options or an unusable backend, store.StoreError for an unusable
    file. Progress, the plan and the results table go to ``console`` (stderr)."""
    jobs = check_options(backend, jobs, scheduler)
    console = console or Console(stderr=True, log_path=False, quiet=quiet, soft_wrap=True)
    t0 = time.perf_counter()
    spec = studies.get(study.name)
    points, settings, run_ids = study.points(), study.settings(), study.run_ids()
    path = Path(out) if out is not None else study.output_path()
    settings["output"]["path"] = str(path)
    columns = spec.table_columns()
    if "quality" not in {c.name for c in columns}:
        columns = (*columns[:-len(studies.STATUS_COLUMNS)], QUALITY_COLUMN,
                   *columns[-len(studies.STATUS_COLUMNS):])
    rows = [{"run_id": rid, **p} for rid, p in zip(run_ids, points)]
    warm_up = studies.resolve(spec.warm_up)
    sig = _Signals(ignore_after=shutdown)   # the CLI's process exits next: no late tracebacks
    writer, todo, reason = None, [], None
    backend, here = choose_backend(study, backend, jobs, len(points))
    console.print(plan(study, jobs, backend), highlight=False)   # a chosen backend stays as is
    if here:
        console.print(f"running in this process{f' ({jobs} threads)' if jobs > 1 else ''}: {here} "
                      "(--backend loky forces workers)", highlight=False)
    with ExitStack() as stack, sig, warnings.catch_warnings():
        warnings.filterwarnings("ignore", module="joblib")
        warnings.filterwarnings("ignore", message=".*leaked.*")
        try:
            warm_workers = stack.enter_context(_backend(backend, jobs, scheduler))
            with sig.deferred():
                writer = SweepWriter(path, study=study.name, columns=columns, rows=rows,
                                     config_text=study.text, config_resolved=study.resolved(),
                                     resume=resume, argv=argv, force=force,
                                     on_wait=lambda m: console.print(m, style="yellow", highlight=False))
            todo = [i for i, s in enumerate(writer.statuses()) if s != "done"]
            writer.release()
            if len(todo) < len(points):
                console.print(f"{study.name}: {len(points) - len(todo)} points already done, "
                              f"{len(todo)} to run", highlight=False)
            if todo:
                parts = limits.warm_up_parts(points, study.model.model, spec.warm_parts)
                if spec.warm_up.startswith("rodsweep.") and kernels_cold(parts):
                    console.print(f"compiling kernels ({parts}; first run only, up to about "
                                  f"{limits.compile_s(parts)} s; later runs load them from numba's "
                                  "cache)", highlight=False)
                tw = time.perf_counter()   # the built-in warm-up compiles only what the points use
                info = studies.call_warm_up(warm_up, points, study.model.model)
                if getattr(info, "compiled", 0):
                    console.print(f"kernels compiled in {info.compile_s:.0f} s", highlight=False)
                with sig.deferred():
                    writer.set_attrs(warm_up_s=time.perf_counter() - tw, backend_used=(
                                         "in-process" if backend == "sequential" or jobs == 1
                                         else backend),   # "threads": jobs threads, in-process
                                     **(info.attrs() if hasattr(info, "attrs") else {}))
                warm_workers(partial(studies.call_warm_up, warm_up, points, study.model.model))
                tp = time.perf_counter()   # the points alone: what --jobs can share
                _sweep(writer, spec, study, cost_order(points, todo), points, console, quiet, sig,
                       lend=lender(backend, jobs), threads=jobs if backend == "threads" else 0,
                       serial=backend == "sequential" or (backend == "loky" and jobs == 1))
                with sig.deferred():
                    writer.set_attrs(points_wall_s=time.perf_counter() - tp)
        except KeyboardInterrupt:
            sig.stop_raising()
        except BaseException as exc:
            sig.stop_raising()
            if sig.received is None or isinstance(exc, (SweepError, StoreError)):
                reason = f"the sweep stopped: {exc}"
                raise
            # a worker killed by the same signal (Ctrl-C reaches the whole process group): an
            # interruption like any other
        finally:
            sig.stop_raising()
            if writer is not None:
                _finish(writer, sig, t0, reason)
            if shutdown and backend == "loky":
                shutdown_workers()
        if writer is None:     # interrupted before the results file was opened: nothing ran
            return Summary(path, study.name, len(points), 0, 0, 0, len(points),
                           time.perf_counter() - t0, {}, sig.received or signal.SIGINT, strict)
        table = writer.table_after
        status = list(table["status"])
        done = [i for i, s in enumerate(status) if s == "done"]
        qualities: dict[str, int] = {}
        for i in done:
            q = (table["quality"][i] if "quality" in table else "") or "ok"
            qualities[q] = qualities.get(q, 0) + 1
        summary = Summary(path, study.name, len(points), len(done), status.count("failed"),
                          len(points) - len(todo) if todo or writer is not None else 0,
                          status.count("interrupted"), time.perf_counter() - t0, qualities,
                          sig.received, strict)
        if not quiet:
            results_table(console, study.name, spec, table)
            if summary.n_poor:
                console.print(f"warning: {summary.n_poor} point(s) finished with poor numerical "
                              f"evidence ({summary.quality_text()}); see the 'quality' column"
                              + ("" if strict else " (--strict makes this exit 4)"),
                              style="yellow", highlight=False)
    return summary


def _finish(writer: SweepWriter, sig: _Signals, t0: float, reason: str | None) -> None:
    """Mark rows still pending as interrupted (only those: finished rows are never relabelled),
    with the signal or ``reason`` as message; close the file; keep the table for the summary."""
    try:
        with sig.deferred():
            g = writer.acquire(wait_s=10.0)[writer.study]
            status = writer.statuses()
            for i, s in enumerate(status):
                if s == "pending":
                    g["status"][i] = "interrupted"
                    g["message"][i] = (reason or "interrupted by SIGTERM" if sig.received == signal.SIGTERM
                                       else reason or "interrupted by the user")
            writer.table_after = writer.table()
            writer.close(time.perf_counter() - t0)
    finally:
        writer.close()


def lender(backend: str, jobs: int):
    """``lend(running) -> folder or None``: the sweep's idle-slot tokens (:mod:`rodsweep.slots`)
    for ``running`` points still to finish: ``jobs`` - ``running`` of them on local workers,
    ``jobs`` - 1 in-process (the parent runs one point at a time), none on Dask (workers on
    other machines) or with one job. ``lend.close()`` removes the folder."""
    if jobs < 2 or backend == "dask":
        lend = lambda running: None   # noqa: E731
        lend.close = lambda: None
        return lend
    pool = slots.SlotPool()

    def lend(running: int) -> str:
        pool.lend(jobs - 1 if backend == "sequential" else max(0, jobs - running))
        return str(pool.root)
    lend.close = pool.close
    return lend


def in_threads(calls: list, n_threads: int, gil: frozenset = frozenset()):
    """The results of ``calls`` (functions of no argument) in the order they finish, computed
    by ``n_threads`` daemon threads of this process (the ``threads`` backend), each taking the
    next call in list order. The calls whose index is in ``gil`` (points whose work holds the
    GIL, :func:`holds_gil`) run one at a time, beside the others: two of them at once would
    only take turns; a thread that finds one running takes the next other call instead, or
    waits. A call that raises re-raises here. Closing the generator (an interruption) stops the
    threads from starting new calls; the calls already running end in the background and their
    results are dropped (daemon threads: the process does not wait for them when it exits)."""
    done: queue.SimpleQueue = queue.SimpleQueue()
    todo = list(range(len(calls)))
    state = {"gil_busy": False, "closed": False}
    cond = threading.Condition()

    def take():
        with cond:
            while not state["closed"] and todo:
                k = next((k for k in todo if k not in gil or not state["gil_busy"]), None)
                if k is not None:
                    todo.remove(k)
                    state["gil_busy"] |= k in gil
                    return k
                cond.wait()
            return None

    def work():
        while (k := take()) is not None:
            try:
                done.put((True, calls[k]()))
            except BaseException as exc:  # noqa: BLE001 - handed to the consumer
                done.put((False, exc))
            finally:
                if k in gil:
                    with cond:
                        state["gil_busy"] = False
                        cond.notify_all()
    for _ in range(min(n_threads, len(calls))):
        threading.Thread(target=work, daemon=True, name="rodsweep-point").start()
    try:
        for _ in range(len(calls)):
            while True:
                try:
                    ok, value = done.get(timeout=0.1)   # a timeout: signals reach this thread
                    break
                except queue.Empty:
                    continue
            if not ok:
                raise value
            yield value
    finally:
        with cond:
            state["closed"] = True
            cond.notify_all()


def holds_gil(study_name: str, point: dict) -> bool:
    """Whether a point's work is mostly Python holding the GIL, not the nogil kernels: a
    linear-stability point (the continuation and the dense eigenvalues driven from Python) or a
    base state. Measured with --backend threads -j 2 without this rule: the quick start's 4
    linear points took 2.8-3.1 s against 2.7-2.8 s one at a time, Fig. 5a (20 linear rows)
    14.4-15.5 s against 12.7 s on loky, Fig. 1's 12 base states 2.5 s as one at a time; with it
    2.8 s and 12.6 s (docs/performance.md section 6.5). A cycles point is not: two of them ran
    in 2.7 s in threads, 3.8 s one at a time (shooting spends its time in the tangent kernels)."""
    return point.get("method") == "linear" or study_name == "basestate"


def _sweep(writer, spec, study, todo, points, console, quiet, sig, lend, threads=0, serial=False):
    flat = spec.name == "simulate" and len(points) == 1
    known = set(writer.columns) - {"run_id", *spec.point_axes, "status", "message", "wall_s"}
    left = len(todo)
    slot_dir = lend(left)
    spec_runs = [0, 0]
    with show_progress(console, spec.name, len(todo), quiet) as progress:
        calls = [partial(studies.run_one, i, spec.run_point, points[i], study.model, spec.warm_up,
                         os.getpid(), slot_dir) for i in todo]
        gil = frozenset(k for k, i in enumerate(todo) if holds_gil(spec.name, points[i]))
        if threads:
            results = in_threads(calls, threads, gil)
        elif serial:   # one point after another in this process: joblib would only call them
            results = (c() for c in calls)
        else:
            from joblib import Parallel, delayed  # noqa: PLC0415 - only the loky and dask backends
            results = Parallel(return_as="generator_unordered", batch_size=1)(
                delayed(c.func)(*c.args) for c in calls)
        starts: dict[int, dict] = {}
        try:
            for idx, row, arrays in results:
                left -= 1
                lend(left)
                note, units = row.pop("_log", None), row.pop("_units", None)
                start = row.pop("_start", None)
                spec_row = row.pop("_spec", None)
                if spec_row is not None:
                    spec_runs[0] += spec_row[0]
                    spec_runs[1] += spec_row[1]
                    with sig.deferred():
                        writer.set_attrs(speculative_runs=spec_runs[0],
                                         speculative_wasted=spec_runs[1])
                if start is not None:
                    starts[start.pop("pid")] = start
                    with sig.deferred():
                        writer.set_attrs(**worker_start_attrs(starts))
                unknown = sorted(set(row) - known - {"status", "message", "wall_s"})
                if unknown and row["status"] == "done":
                    row = {"status": "failed", "wall_s": row["wall_s"],
                           "message": f"run_point returned unknown columns {unknown}"}
                    arrays = None
                if row["status"] == "done" and "quality" in writer.columns:
                    row["quality"] = quality_of(spec.name, row, study.model)
                writer.acquire()          # may wait for a reader: interruptible
                with sig.deferred():      # the row and its status are written whole or not at all
                    writer.write_row(idx, row, arrays, units, flat=flat)
                    progress.advance(row["status"] == "failed")
                if note and not quiet:
                    console.log(Text(f"{describe(points[idx])}: {note}"))
                if row["status"] == "failed" and not quiet:
                    console.log(Text(f"failed: {describe(points[idx])}: {row['message']}",
                                     style="yellow"))
        finally:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    results.close()
                except Exception:  # noqa: BLE001 - closing the generator after an interruption
                    pass
            lend.close()


def worker_start_attrs(starts: dict[int, dict]) -> dict:
    """Provenance attributes of the workers' start-up (see :func:`rodsweep.studies.run_one`):
    the number of worker processes that started for this sweep (the workers of a reused loky
    pool, e.g. in scripts/reproduce_paper.sh after its first study, started before and are not
    counted; without new workers the attributes are absent), and the largest of each of their
    start-up times (``worker_import_cpu_s``, ``worker_study_import_s``, ``worker_kernels_s``)."""
    out = {"workers_started": len(starts)}
    for key in ("import_cpu_s", "study_import_s", "kernels_s"):
        out[f"worker_{key}"] = max(s[key] for s in starts.values())
    return out

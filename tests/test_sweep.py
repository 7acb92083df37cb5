"""Sweeps of the toy study (tests/_toy_study.py, infrastructure only): results independent of
jobs and backend, failures recorded, interruption, resume after SIGKILL."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from typer.testing import CliRunner

import _toy_study
from rodsweep import store, sweep
from rodsweep.cli import app
from rodsweep.config import parse_study

TOY = ("study: toy\nsweep:\n  bc: [FF, cantilever, PF]\n  slack: [0.1, 0.2]\n  F: [1, 13, 2.5]\n"
       "  direction: [towards-fixed, away-from-fixed]\n")
runner = CliRunner()


def _table(path):
    table, _ = store.read_table(path, "toy")
    table.pop("wall_s")
    return table


def _assert_same(a, b):
    assert list(a) == list(b)
    for name in a:
        if a[name].dtype == object:
            assert list(a[name]) == list(b[name]), name
        else:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def _run(tmp_path, name, *options):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(TOY)
    out = tmp_path / f"{name}.h5"
    result = runner.invoke(app, ["run", str(cfg), "-o", str(out), *options])
    return result, out


def test_jobs_do_not_change_results_and_failures_give_exit_3(tmp_path):
    _toy_study.WARMED.clear()
    one, p1 = _run(tmp_path, "one", "-j", "1")
    two, p2 = _run(tmp_path, "two", "-j", "2")
    assert one.exit_code == two.exit_code == 3, one.output
    assert os.getpid() in _toy_study.WARMED          # warm-up ran in the parent
    assert "16/24 done, 8 failed" in two.stdout
    _assert_same(_table(p1), _table(p2))
    table = _table(p2)
    assert sorted(set(table["status"])) == ["done", "failed"]
    assert all(m.startswith("ValueError: unlucky") for m in table["message"][table["F"] == 13.0])
    assert set(table["status"][table["F"] != 13.0]) == {"done"}
    assert "failed: " in two.stderr                   # per-point message above the progress bar
    threads, p3 = _run(tmp_path, "threads", "-j", "2", "--backend", "threads")
    assert threads.exit_code == 3, threads.output
    _assert_same(_table(p1), _table(p3))


def test_quiet_prints_nothing_on_stderr(tmp_path):
    result, _ = _run(tmp_path, "quiet", "--backend", "sequential", "--quiet")
    assert result.exit_code == 3 and result.stderr == ""


@pytest.mark.parametrize("backend, jobs", [("sequential", 1), ("threads", 2), ("auto", 1)])
def test_in_process_backends_start_no_loky_and_import_no_joblib(tmp_path, backend, jobs):
    """A sweep in this process (sequential, threads) never needs joblib: a fresh interpreter
    that runs one through the CLI entry point (with the CLI's shutdown of the loky pool) has not
    imported joblib, and so created no loky pool and started no resource-tracker process. (The
    entry point ends the process itself after the atexit handlers, which print the modules.)"""
    cfg = tmp_path / "ok.yaml"
    cfg.write_text("study: toy\nsweep: {F: [1, 2, 3]}\n")
    code = ("import atexit, sys\nfrom rodsweep.cli import main\n"
            "atexit.register(lambda: print(sorted(m for m in sys.modules "
            "if m.split('.')[0] == 'joblib')))\n"
            f"sys.argv = ['rodsweep', 'run', {str(cfg)!r}, '-o', {str(tmp_path / 'ok.h5')!r}, "
            f"'-j', '{jobs}', '--backend', '{backend}', '-q']\n"
            "main()\n")
    env = {k: v for k, v in os.environ.items() if k != "RODSWEEP_KEEP_WORKERS"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-1] == "[]"


@pytest.mark.parametrize("study, text", [
    ("critical", "study: critical\nsweep: {bc: cantilever, drag: stokes, method: [linear, bisection]}\n"
                 "force: {bracket: [1.0, 8.0], F_max: 20.0, rtol: 0.05}\nsolver: {n_elements: 8}\n"),
    ("frequency", "study: frequency\nsweep: {bc: [cantilever, FF], slack: 0.3, drag: morrison, "
                  "F: 20.0}\nsolver: {n_elements: 10, t_end: 10.0, t_max: 10.0}\n")])
def test_planar_studies_import_no_scipy_sparse(tmp_path, study, text):
    """scipy.sparse is imported lazily (rodsweep.model.linalg): a planar critical study
    (linear and bisection) and a frequency study with a folded branch, run through the entry
    point in a fresh interpreter, finish without importing it."""
    cfg = tmp_path / "s.yaml"
    cfg.write_text(text)
    code = ("import atexit, sys\nfrom rodsweep.cli import main\n"
            "atexit.register(lambda: print(sorted(m for m in sys.modules "
            "if m.startswith('scipy.sparse'))))\n"
            f"sys.argv = ['rodsweep', {study!r}, {str(cfg)!r}, '-o', {str(tmp_path / 's.h5')!r}, "
            "'-j', '1', '-q']\nmain()\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-1] == "[]"


def test_all_done_gives_exit_0(tmp_path):
    cfg = tmp_path / "ok.yaml"
    cfg.write_text("study: toy\nsweep: {F: [1, 2]}\n")
    result = runner.invoke(app, ["run", str(cfg), "-o", str(tmp_path / "ok.h5"), "-j", "1"])
    assert result.exit_code == 0 and "2/2 done, 0 failed" in result.stdout


def test_dask_cluster_matches_loky(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    loky, p_loky = _run(tmp_path, "loky", "-j", "2")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        dask, p_dask = _run(tmp_path, "dask", "--backend", "dask", "--scheduler",
                            cluster.scheduler_address)
    assert dask.exit_code == loky.exit_code == 3, dask.output
    _assert_same(_table(p_loky), _table(p_dask))


@pytest.mark.parametrize("backend, jobs", [("sequential", 1), ("threads", 2)])
def test_interrupt_marks_remaining_points(tmp_path, backend, jobs):
    """A KeyboardInterrupt inside a point (in threads: re-raised in the sweep's thread) stops
    the sweep and marks every row interrupted."""
    study = parse_study("study: toy_interrupt\nsweep: {F: [1, 2, 3]}\n", "int.yaml")
    summary = sweep.run_study(study, out=tmp_path / "int.h5", backend=backend, jobs=jobs,
                              quiet=True)
    assert summary.exit_code == 130 and summary.n_interrupted == 3
    table, _ = store.read_table(tmp_path / "int.h5")
    assert list(table["status"]) == ["interrupted"] * 3


def test_in_threads_runs_every_call_concurrently_and_closing_stops_new_ones():
    """The threads backend's pool: results in finishing order, two calls at once, a raising
    call re-raised, and no call started after the consumer closed the generator."""
    import threading
    import time
    running, most, started = [0], [0], []
    lock = threading.Lock()

    def call(k):
        with lock:
            running[0] += 1
            most[0] = max(most[0], running[0])
            started.append(k)
        time.sleep(0.05 * (3 - k % 3))
        with lock:
            running[0] -= 1
        return k
    calls = [lambda k=k: call(k) for k in range(6)]
    assert sorted(sweep.in_threads(calls, 2)) == list(range(6)) and most[0] == 2
    started.clear()
    gen = sweep.in_threads(calls, 2)
    next(gen)
    gen.close()
    time.sleep(0.4)
    assert len(started) <= 3          # the two running when closed, at most one more before
    with pytest.raises(ZeroDivisionError):
        list(sweep.in_threads([lambda: 1, lambda: 1 / 0], 2))
    # calls that hold the GIL run one at a time, beside the others
    running[0] = most[0] = 0
    gil_running, gil_most = [0], [0]

    def gil_call(k):
        with lock:
            gil_running[0] += 1
            gil_most[0] = max(gil_most[0], gil_running[0])
        out = call(k)
        with lock:
            gil_running[0] -= 1
        return out
    calls = [lambda k=k: gil_call(k) if k < 3 else call(k) for k in range(6)]
    assert sorted(sweep.in_threads(calls, 2, frozenset({0, 1, 2}))) == list(range(6))
    assert gil_most[0] == 1 and most[0] == 2


def test_bad_options_exit_2(tmp_path):
    assert _run(tmp_path, "a", "-j", "0")[0].exit_code == 2
    result, _ = _run(tmp_path, "b", "--scheduler", "tcp://nowhere:1")
    assert result.exit_code == 2 and "--scheduler needs --backend dask" in result.stderr


def _sweep_cmd(cfg, out, *extra):
    return [sys.executable, "-m", "rodsweep", "run", str(cfg), "-o", str(out), "--backend",
            "sequential", "-q", *extra]


def test_resume_after_sigkill_equals_straight_run(tmp_path):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text("study: toy\nsweep:\n  bc: [FF, PF]\n  slack: [0.1, 0.2]\n  F: [1, 13, 3]\n")
    markers = tmp_path / "markers"
    markers.mkdir()
    env = {**os.environ, "TOY_SLEEP": "0.15", "TOY_MARKERS": str(markers)}
    proc = subprocess.Popen(_sweep_cmd(cfg, tmp_path / "killed.h5"), env=env)
    deadline = time.monotonic() + 30
    while len(list(markers.iterdir())) < 5 and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)              # the 5th point started: 4 rows are flushed
    proc.wait()
    started = len(list(markers.iterdir()))
    status = store.read_table(tmp_path / "killed.h5")[0]["status"]
    assert 4 <= int(np.sum(status != "pending")) < 18   # the file survived with the flushed rows
    resumed = subprocess.run(_sweep_cmd(cfg, tmp_path / "killed.h5", "--resume"), env=env,
                             capture_output=True, text=True)
    assert resumed.returncode == 3, resumed.stderr
    assert len(list(markers.iterdir())) - started == int(np.sum(status != "done"))  # done rows skipped
    straight = subprocess.run(_sweep_cmd(cfg, tmp_path / "straight.h5"),
                              env={**os.environ}, capture_output=True, text=True)
    assert straight.returncode == 3, straight.stderr
    _assert_same(_table(tmp_path / "killed.h5"), _table(tmp_path / "straight.h5"))


# --------------------------------------------------------------------------- honest outcomes
def test_summary_counts_qualities_and_strict_exits_4(tmp_path):
    cfg = tmp_path / "q.yaml"
    cfg.write_text("study: toy\nsweep: {F: [1, 2, 7, 8, 8]}\n")
    result = runner.invoke(app, ["run", str(cfg), "-o", str(tmp_path / "q.h5"), "-j", "1"])
    assert result.exit_code == 0, result.output      # poor quality warns, it does not fail
    assert "4/4 done, 0 failed; done points: 2 ok, 1 not-periodic, 1 not-steady" in result.stdout
    assert "warning: 2 point(s) finished with poor numerical evidence" in result.stderr
    assert "key results" in result.stderr and "not-periodic" in result.stderr   # the table
    table, _ = store.read_table(tmp_path / "q.h5")
    assert list(table["quality"]) == ["ok", "ok", "not-steady", "not-periodic"]
    strict = runner.invoke(app, ["run", str(cfg), "-o", str(tmp_path / "q.h5"), "-j", "1",
                                 "--strict", "-q"])
    assert strict.exit_code == 4 and strict.stderr == ""


def test_quality_derived_from_columns():
    from rodsweep.config import parse_study as ps
    model = ps("study: simulate\n").model
    ok = {"energy_residual": 1e-6, "W_F_end": 1.0, "retried_steps": 0, "steps": 100,
          "newton_iterations": 300}
    assert sweep.quality_of("simulate", ok, model) == "ok"
    assert sweep.quality_of("simulate", {**ok, "energy_residual": 1.02}, model) == "energy-residual"
    assert sweep.quality_of("simulate", {**ok, "retried_steps": 1}, model) == "retried-steps"
    assert sweep.quality_of("simulate", {**ok, "newton_iterations": 1100}, model) == "newton-near-cap"
    assert sweep.quality_of("critical", {"onset": "undecided"}, model) == "undecided"
    assert sweep.quality_of("frequency", {"quality": "not-steady"}, model) == "not-steady"


def test_dry_run_prints_points_and_estimate_and_writes_nothing(tmp_path):
    cfg = tmp_path / "d.yaml"
    cfg.write_text("study: simulate\nsweep: {F: [1, 2, 3], bc: [FF, PF]}\nsolver: {t_end: 10}\n")
    result = runner.invoke(app, ["simulate", str(cfg), "-o", str(tmp_path / "d.h5"), "--dry-run"])
    assert result.exit_code == 0, result.output
    lines = result.stdout.strip().splitlines()
    assert lines[0].split() == ["#", "bc", "direction", "slack", "drag", "F"] and len(lines) == 8
    assert "6 points, 1e+03 time steps per point" in lines[-1] and "estimate about" in lines[-1]
    assert not (tmp_path / "d.h5").exists()
    # the estimate is for the backend the run would use: threads start nothing, workers do
    # (limits.WORKER_START_S)
    from rodsweep import limits
    study = parse_study(cfg.read_text(), str(cfg))
    w = study.work()
    assert w.gil_s <= w.cpu_s / 2 and w.wall_s(2, threads=True) == pytest.approx(w.cpu_s / 2)
    assert w.wall_s(2) == pytest.approx(w.cpu_s / 2 + limits.WORKER_START_S)
    # linear points hold the GIL and run one at a time in threads: their whole cost
    lin = parse_study("study: critical\nsweep: {bc: [FF, PF], slack: [0.1, 0.3], method: linear}\n",
                      "lin.yaml").work()
    assert lin.gil_s == pytest.approx(lin.cpu_s) and lin.wall_s(2, threads=True) == pytest.approx(lin.cpu_s)
    assert sweep.choose_backend(study, "auto", 2, 6)[0] == "threads" and "on 2 threads" in lines[-1]
    loky = runner.invoke(app, ["simulate", str(cfg), "--dry-run", "--backend", "loky"])
    assert "on 2 workers" in loky.stdout.strip().splitlines()[-1]


def test_plain_progress_lines_when_stderr_is_not_a_terminal(tmp_path, monkeypatch):
    monkeypatch.setenv("TOY_SLEEP", "0.15")
    monkeypatch.setenv("RODSWEEP_PROGRESS_S", "0.1")
    cfg = tmp_path / "p.yaml"
    cfg.write_text("study: toy\nsweep: {F: [1, 2, 3, 4]}\n")
    result = runner.invoke(app, ["run", str(cfg), "-o", str(tmp_path / "p.h5"), "--backend",
                                 "sequential"])
    assert result.exit_code == 0
    lines = [x for x in result.stderr.splitlines() if "points finished" in x]
    assert len(lines) >= 3 and "toy: 4/4 points finished, 0 failed" in lines[-1]
    assert result.stderr.splitlines()[0].startswith("toy: 4 points")     # the plan comes first


def test_missing_dask_and_unreachable_scheduler_exit_2_before_any_work(tmp_path, monkeypatch):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text("study: toy\nsweep: {F: [1, 2]}\n")
    out = tmp_path / "x.h5"
    real = sweep.importlib.util.find_spec
    monkeypatch.setattr(sweep.importlib.util, "find_spec",
                        lambda name, *a: None if name == "distributed" else real(name, *a))
    _toy_study.WARMED.clear()
    result = runner.invoke(app, ["run", str(cfg), "-o", str(out), "--backend", "dask"])
    assert result.exit_code == 2 and "pip install 'rodsweep[dask]'" in result.stderr
    assert "Traceback" not in result.output and not _toy_study.WARMED and not out.exists()
    monkeypatch.setattr(sweep.importlib.util, "find_spec", real)
    pytest.importorskip("dask.distributed")
    monkeypatch.setenv("RODSWEEP_CONNECT_TIMEOUT", "1")
    t0 = time.monotonic()
    result = runner.invoke(app, ["run", str(cfg), "-o", str(out), "--backend", "dask",
                                 "--scheduler", "tcp://127.0.0.1:9"])
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines()[-1].startswith("--scheduler tcp://127.0.0.1:9: cannot connect")
    assert time.monotonic() - t0 < 10 and not out.exists() and not _toy_study.WARMED


def test_workers_record_their_start_up_and_points_run_longest_first(tmp_path):
    """A -j 2 loky sweep on fresh workers stores how they started (one record per worker
    process that started for it; a reused pool's workers have started before and add none);
    the order puts bisections first."""
    sweep.shutdown_workers()     # the test session keeps a pool alive between sweeps
    one, path = _run(tmp_path, "starts", "-j", "2", "--backend", "loky")
    assert one.exit_code == 3, one.output
    import h5py
    with h5py.File(path, "r") as f:
        a = dict(f["toy"].attrs)
    assert 1 <= a["workers_started"] <= 2
    for key in ("worker_import_cpu_s", "worker_study_import_s", "worker_kernels_s"):
        assert 0.0 <= a[key] < 60.0, key
    assert a["backend_used"] == "loky"
    pts = [{"method": m} for m in ("linear", "bisection", None, "linear", "bisection")]
    assert sweep.cost_order(pts, [0, 1, 2, 3, 4]) == [1, 4, 2, 0, 3]


def test_auto_backend_runs_small_sweeps_in_process_and_loky_forces_workers(tmp_path):
    """--backend auto (the default) runs a sweep whose estimated work is below what starting
    the workers costs in threads of the calling process, and says so; --backend loky starts
    workers; both give the same table."""
    cfg = tmp_path / "small.yaml"
    cfg.write_text("study: critical\nsweep: {bc: [FF, PF], slack: 0.2, drag: morrison, "
                   "method: linear}\nforce: {bracket: [0.5, 30.0], F_max: 30.0}\nsolver: {n_elements: 10}\n")
    study = parse_study(cfg.read_text(), str(cfg))
    assert sweep.in_process(study, "auto", 2, 2).startswith("estimated work")
    assert sweep.in_process(study, "loky", 2, 2) == ""
    assert sweep.in_process(study, "auto", 2, 1) == "one point to run"
    # beyond that: threads when the Python part of the estimate is small, else workers
    lin = parse_study("study: critical\nsweep: {bc: FF, slack: {start: 0.1, stop: 0.5, num: 9}, "
                      "drag: morrison, method: linear}\n", "lin.yaml")
    bis = parse_study("study: critical\nsweep: {bc: cantilever, drag: [none, stokes], "
                      "method: bisection}\n", "bis.yaml")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sweep, "pool_running", lambda jobs: False)
        assert sweep.threads_pay(lin, 2) == "" and sweep.threads_pay(bis, 2).startswith("estimated")
        assert sweep.threads_pay(bis, 1) == ""
        mp.setattr(sweep, "pool_running", lambda jobs: True)   # a live pool of the same size
        assert sweep.threads_pay(bis, 2) == ""
    tables = {}
    for backend in ("auto", "loky"):
        out = tmp_path / f"{backend}.h5"
        res = runner.invoke(app, ["critical", str(cfg), "-o", str(out), "-j", "2",
                                  "--backend", backend])
        assert res.exit_code == 0, res.output
        assert ("running in this process" in res.stderr) == (backend == "auto")
        import h5py
        with h5py.File(out, "r") as f:
            assert f["critical"].attrs["backend_used"] == ("threads" if backend == "auto"
                                                           else "loky")
        tables[backend] = store.read_table(out)[0]
    for name in ("run_id", "F_cr", "onset", "n_runs"):
        assert list(tables["auto"][name]) == list(tables["loky"][name]), name

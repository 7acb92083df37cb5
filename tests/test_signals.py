"""SIGINT and SIGTERM at random moments of a 6-point toy sweep (tests/_toy_study.py): finished
rows are never lost or relabelled, the others are `interrupted`, the exit code says which signal
(130 / 143), nothing but our own lines reaches stderr, and `--resume` completes the file to the
straight run's table. The default run tries a few moments; `-m slow` tries 20."""

import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from rodsweep import store

TOY = "study: toy\nsweep:\n  bc: [FF, PF]\n  F: [1, 2, 3]\n"
NOISE = ("Traceback", "Warning", "leaked", "Exception ignored", "KeyboardInterrupt")


def _cmd(cfg, out, backend, *extra):
    jobs = ["-j", "2"] if backend in ("loky", "threads") else []
    return [sys.executable, "-m", "rodsweep", "run", str(cfg), "-o", str(out), "--backend",
            backend, *jobs, *extra]


def _table(path):
    table, _ = store.read_table(path, "toy")
    return {k: v for k, v in table.items() if k != "wall_s"}


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("straight")
    cfg = tmp / "toy.yaml"
    cfg.write_text(TOY)
    res = subprocess.run(_cmd(cfg, tmp / "straight.h5", "sequential", "-q"), capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    return _table(tmp / "straight.h5")


def _interrupt_and_resume(tmp_path, straight, sig, backend, delay, k):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(TOY)
    markers = tmp_path / f"m{k}"
    markers.mkdir()
    out = tmp_path / f"run{k}.h5"
    env = {**os.environ, "TOY_SLEEP": "0.25", "TOY_MARKERS": str(markers),
           "RODSWEEP_PROGRESS_S": "0.2"}
    proc = subprocess.Popen(_cmd(cfg, out, backend), env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not any(markers.iterdir()) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.01)             # the first point started: the sweep is under way
    time.sleep(delay)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=30)
    for noise in NOISE:
        assert noise not in stderr, (noise, stderr)
    table = _table(out)
    status = list(table["status"])
    assert set(status) <= {"done", "interrupted"}, status
    if "interrupted" in status:
        assert proc.returncode == (143 if sig == signal.SIGTERM else 130), (proc.returncode, stderr)
    else:                            # the signal came after the last row: nothing to interrupt
        assert proc.returncode in (0, 130, 143), stderr
    for i, s in enumerate(status):   # every done row holds exactly the straight run's values
        if s == "done":
            for name, col in table.items():
                if name not in ("status", "message"):
                    assert col[i] == straight[name][i] or (
                        isinstance(col[i], float) and np.isnan(col[i]) and np.isnan(straight[name][i])), name
    n_done = status.count("done")
    resumed = subprocess.run(_cmd(cfg, out, "sequential", "--resume", "-q"), capture_output=True,
                             text=True, env={**os.environ, "TOY_MARKERS": str(markers)}, timeout=60)
    assert resumed.returncode == 0, resumed.stderr
    final = _table(out)
    for name in straight:
        assert list(final[name]) == list(straight[name]) or np.allclose(
            final[name].astype(float), straight[name].astype(float), equal_nan=True), name
    return n_done


@pytest.mark.parametrize("sig, backend, delay", [(signal.SIGTERM, "loky", 0.3),
                                                 (signal.SIGINT, "sequential", 0.4),
                                                 (signal.SIGINT, "threads", 0.4)])
def test_signal_keeps_finished_rows_and_resume_completes(tmp_path, straight, sig, backend, delay):
    n_done = _interrupt_and_resume(tmp_path, straight, sig, backend, delay, 0)
    assert n_done < 6                # the signal did land inside the sweep


@pytest.mark.slow
def test_signals_at_random_moments(tmp_path, straight):
    rng = random.Random(12)
    for k in range(20):
        sig = rng.choice([signal.SIGINT, signal.SIGTERM])
        backend = rng.choice(["loky", "sequential", "threads"])
        _interrupt_and_resume(tmp_path, straight, sig, backend, rng.uniform(0.0, 1.2), k)


def test_a_signal_inside_a_row_write_waits_for_its_end():
    """The guard around a row write: the signal is held until the write is whole, then raised
    once; while the sweep cleans up (stop_raising) further signals are only noted."""
    from rodsweep.sweep import _Signals
    written = []
    with _Signals() as sig:
        with pytest.raises(KeyboardInterrupt):
            with sig.deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.05)
                written.append("row")          # still runs: the write is not cut short
        assert written == ["row"] and sig.received == signal.SIGTERM
        sig.stop_raising()
        os.kill(os.getpid(), signal.SIGINT)    # ignored while cleaning up
        time.sleep(0.05)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

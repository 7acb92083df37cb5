"""Results files: layout, provenance, readers (plain h5py and xarray), trajectories, resume guard.

Uses the toy study of tests/_toy_study.py (infrastructure only, no physics)."""

import os
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from rodsweep import store, sweep
from rodsweep.cli import app
from rodsweep.config import parse_study

TOY = "study: toy\nsweep:\n  bc: [FF, cantilever]\n  slack: [0.1, 0.2]\n  F: [1, 13]\n"


@pytest.fixture
def results(tmp_path):
    path = tmp_path / "toy.h5"
    summary = sweep.run_study(parse_study(TOY, "toy.yaml"), out=path, backend="sequential", quiet=True)
    return path, summary


def test_table_columns_units_and_status(results):
    path, summary = results
    table, attrs = store.read_table(path, "toy")
    assert list(table)[:6] == ["run_id", "bc", "direction", "slack", "drag", "F"]
    assert list(table)[-3:] == ["status", "message", "wall_s"]
    assert attrs["n_points"] == 6 and attrs["n_done"] == 3 and attrs["n_failed"] == 3
    assert summary.n_done == 3 and summary.n_failed == 3
    cant = table["bc"] == "cantilever"
    assert np.isnan(table["slack"][cant]).all() and (table["direction"][table["bc"] == "FF"] == "").all()
    failed = table["status"] == "failed"
    assert (table["F"][failed] == 13.0).all()
    assert all(m == "ValueError: unlucky force 13 N/m" for m in table["message"][failed])
    assert np.isnan(table["value"][failed]).all() and (table["n_calls"][failed] == -1).all()
    assert isinstance(table["run_id"][0], str) and len(set(table["run_id"])) == 6
    with h5py.File(path) as f:
        assert f["toy/value"].attrs["units"] == "N/m" and f["toy/wall_s"].attrs["units"] == "s"
        assert f["toy/F"].attrs["units"] == "N/m"


def test_provenance(results, tmp_path):
    path, _ = results
    prov = store.read_provenance(path)
    assert prov["config_yaml"] == TOY
    assert prov["schema"] == "rodsweep-results/1"
    for key in ("rodsweep_version", "numpy_version", "numba_version", "h5py_version",
                "hdf5_version", "python_version", "created_utc", "hostname", "argv"):
        assert prov[key], key
    assert "git_commit" in prov and "git_dirty" in prov
    assert prov["config_resolved"]["settings"]["solver"]["n_elements"] == 50
    assert len(prov["config_resolved"]["run_ids"]) == 6
    with h5py.File(path) as f:
        assert f["toy"].attrs["started_utc"] and f["toy"].attrs["finished_utc"]
        assert f["toy"].attrs["wall_s"] > 0


def test_xarray_reads_the_group(results):
    xr = pytest.importorskip("xarray")
    path, _ = results
    with xr.open_dataset(path, group="toy", engine="h5netcdf") as ds:
        assert ds.sizes == {"run": 6}
        assert all(ds[v].dims == ("run",) for v in ds.data_vars)
        assert ds["value"].attrs["units"] == "N/m"
        assert set(ds["status"].values) == {"done", "failed"}


def test_point_arrays(results):
    path, _ = results
    table, _ = store.read_table(path)
    done = np.flatnonzero(table["status"] == "done")[0]
    arrays = store.read_arrays(path, "toy", table["run_id"][done])
    assert np.allclose(arrays["curve"], table["value"][done]) and arrays["t"].shape == (4,)
    failed = np.flatnonzero(table["status"] == "failed")[0]
    assert store.read_arrays(path, "toy", table["run_id"][failed]) == {}


def test_trajectory_datasets_are_xarray_readable(tmp_path):
    xr = pytest.importorskip("xarray")
    path = tmp_path / "traj.h5"
    t = np.linspace(0, 1, 5)
    arrays = {"t": t, "E_B": t**2, "x": np.ones((5, 3)), "points": np.zeros((5, 2, 2))}
    store.write_trajectory(path, "simulate", arrays, {"t": {"units": "s"}, "E_B": {"units": "J"}})
    with xr.open_dataset(path, group="simulate", engine="h5netcdf") as ds:
        assert ds["E_B"].dims == ("t",) and ds["x"].dims == ("t", "x_dim1")
        assert ds["E_B"].attrs["units"] == "J"
        np.testing.assert_allclose(ds["t"].values, t)


def test_resume_refuses_another_configuration(results):
    path, _ = results
    other = parse_study(TOY.replace("[1, 13]", "[1, 2]"), "toy.yaml")
    with pytest.raises(store.StoreError, match="different study configuration"):
        sweep.run_study(other, out=path, backend="sequential", resume=True, quiet=True)


def test_readers_reject_foreign_files(tmp_path):
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(store.StoreError, match="not a rodsweep results file"):
        store.read_table(tmp_path / "other.h5")
    with pytest.raises(store.StoreError, match="no such file"):
        store.read_table(tmp_path / "missing.h5")


# --------------------------------------------------------------------------- every failure a message
runner = CliRunner()


def _sweep(tmp_path, out, *extra, text=TOY):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text(text)
    return runner.invoke(app, ["run", str(cfg), "-o", str(out), "--backend", "sequential", "-q",
                               *extra])


def test_unusable_output_paths_exit_2_with_one_line(tmp_path):
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("x")
    cases = {tmp_path / "adir": "is a directory", tmp_path / "afile" / "x.h5": "is not a directory",
             "/proc/rodsweep-test.h5": "cannot write"}
    for out, expected in cases.items():
        result = _sweep(tmp_path, out)
        assert result.exit_code == 2, (out, result.output)
        assert "Traceback" not in result.output and expected in result.stderr, (out, result.stderr)
        assert len(result.stderr.strip().splitlines()) == 1


def test_a_file_of_another_study_or_configuration_needs_force(tmp_path):
    out = tmp_path / "r.h5"
    assert _sweep(tmp_path, out).exit_code == 3
    assert _sweep(tmp_path, out).exit_code == 3                         # the same configuration
    other = _sweep(tmp_path, out, text=TOY.replace("[1, 13]", "[1, 2]"))
    assert other.exit_code == 2 and "another 'toy' configuration" in other.stderr
    assert "--force" in other.stderr
    assert _sweep(tmp_path, out, "--force", text=TOY.replace("[1, 13]", "[1, 2]")).exit_code == 0
    foreign = tmp_path / "notes.h5"
    foreign.write_text("my notes")
    result = _sweep(tmp_path, foreign)
    assert result.exit_code == 2 and "not a rodsweep results file" in result.stderr
    assert foreign.read_text() == "my notes"


def _running(tmp_path, out, sleep="0.4"):
    cfg = tmp_path / "slow.yaml"
    cfg.write_text("study: toy\nsweep: {F: [1, 2, 3, 4, 5, 6]}\n")
    env = {**os.environ, "TOY_SLEEP": sleep}
    proc = subprocess.Popen([sys.executable, "-m", "rodsweep", "run", str(cfg), "-o", str(out),
                             "--backend", "sequential", "-q"], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        if store.lock_path(out).exists() and out.exists():
            try:
                if "done" in set(store.read_table(out)[0]["status"]):
                    return proc
            except store.StoreError:
                pass
        time.sleep(0.05)
    raise AssertionError("the sweep did not start")


def test_live_reading_and_a_second_writer_while_a_sweep_runs(tmp_path):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "live.h5"
    proc = _running(tmp_path, out)
    try:
        table, _ = store.read_table(out)                      # a reader between two rows
        assert "done" in set(table["status"]) and "pending" in set(table["status"])
        status = runner.invoke(app, ["status", str(out)])
        assert status.exit_code == 0 and "being written by a running sweep (pid" in status.stdout
        assert "6 points:" in status.stdout
        exported = runner.invoke(app, ["export", str(out)])
        assert exported.exit_code == 0 and len(exported.stdout.splitlines()) == 7
        with xr.open_dataset(out, group="toy", engine="h5netcdf") as ds:
            assert ds.sizes == {"run": 6}
        second = _sweep(tmp_path, out, text="study: toy\nsweep: {F: [1, 2, 3, 4, 5, 6]}\n")
        assert second.exit_code == 2 and "a running sweep is writing this file (pid" in second.stderr
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == 0, proc.stderr.read()
    assert list(store.read_table(out)[0]["status"]) == ["done"] * 6
    assert not store.lock_path(out).exists()
    status = runner.invoke(app, ["status", str(out)])
    assert "no sweep is writing it" in status.stdout and "6 done" in status.stdout


def test_a_reader_blocked_by_a_foreign_writer_is_told_why(tmp_path, monkeypatch):
    out = tmp_path / "held.h5"
    assert _sweep(tmp_path, out).exit_code == 3
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time, h5py; f = h5py.File(sys.argv[1], 'a');"
                               " print('open', flush=True); time.sleep(30)", str(out)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "open"
        monkeypatch.setattr(store, "READ_WAIT_S", 0.3)
        result = runner.invoke(app, ["export", str(out)])
        assert result.exit_code == 2 and "Traceback" not in result.output
        assert "locked: another program has it open for writing" in result.stderr
        again = _sweep(tmp_path, out)
        assert again.exit_code == 2 and "another program has the file open" in again.stderr
    finally:
        holder.kill()
        holder.wait()

"""Every physics command end to end through the CLI on tiny studies; the numbers in the
tables are checked against literature values or exact solutions."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk
from typer.testing import CliRunner

from rodsweep import store
from rodsweep.cli import app
from rodsweep.model.scene import Rod

runner = CliRunner()
ROD = Rod()


def _run(tmp_path, command, text, *extra):
    cfg = tmp_path / f"{command}.yaml"
    cfg.write_text(text)
    out = tmp_path / f"{command}.h5"
    res = runner.invoke(app, [command, str(cfg), "-o", str(out), "-j", "1", "-q", *extra])
    assert res.exit_code == 0, res.stdout + res.stderr
    table, _ = store.read_table(out)
    return out, table


def test_critical_command_leipholz(tmp_path):
    _, t = _run(tmp_path, "critical", """
study: critical
sweep: {bc: cantilever, drag: [none, stokes], method: linear}
solver: {n_elements: 40}
""")
    assert list(t["status"]) == ["done", "done"]
    assert t["F_cr_norm"][0] == pytest.approx(40.05, rel=5e-3)
    assert t["F_cr_norm"][1] == pytest.approx(52.0, rel=1e-2)
    assert list(t["onset"]) == ["hopf", "hopf"]
    assert t["Omega_onset"][0] == pytest.approx(11.03, rel=1e-2)


def test_critical_no_onset_is_reported_as_none(tmp_path):
    _, t = _run(tmp_path, "critical", """
study: critical
sweep: {bc: PF, direction: away-from-fixed, slack: 0.3, drag: morrison, method: linear}
force: {bracket: [0.5, 20.0], F_max: 20.0}
solver: {n_elements: 30}
""")
    assert t["onset"][0] == "none" and math.isnan(t["F_cr"][0]) and t["F_searched"][0] >= 20.0


def test_frequency_command(tmp_path):
    out, t = _run(tmp_path, "frequency", """
study: frequency
sweep: {bc: cantilever, drag: stokes, F: [5.0]}
solver: {n_elements: 30, t_end: 40.0, t_max: 80.0}
output: {traces: true}
""")
    assert t["quality"][0] == "periodic"
    assert t["frequency_hz"][0] * t["period_zc"][0] == pytest.approx(1.0, rel=5e-3)
    assert abs(t["power_balance"][0]) < 0.01
    arrays = store.read_arrays(out, "frequency", t["run_id"][0])
    assert "E_K" in arrays and len(arrays["t"]) > 100


def test_basestate_command_matches_elastica(tmp_path):
    out, t = _run(tmp_path, "basestate", """
study: basestate
sweep: {bc: [FF, PF], slack: [0.1, 0.3]}
""")
    ff = t["bc"] == "FF"
    for slack, P in zip(t["slack"][ff], t["P_norm"][ff]):
        p = brentq(lambda p: 2 * (1 - ellipe(p * p) / ellipk(p * p)) - slack, 1e-12, 1 - 1e-12)
        assert P == pytest.approx(16 * ellipk(p * p) ** 2, rel=1e-4)
    assert np.all(t["E_B"][ff] > t["E_B"][~ff])
    arrays = store.read_arrays(out, "basestate", t["run_id"][0])
    assert arrays["x"].shape == (201,) and arrays["tension"].shape == (200,)
    res = runner.invoke(app, ["plot", str(out), "-o", str(tmp_path / "fig")])
    assert res.exit_code == 0 and list((tmp_path / "fig").glob("*.png"))


def test_simulate_command_energy_balance(tmp_path):
    out, t = _run(tmp_path, "simulate", """
study: simulate
sweep: {bc: cantilever, drag: stokes, F: 5.0}
solver: {n_elements: 30, t_end: 20.0}
perturbation: {amplitude: 1.0e-2}
""")
    import h5py
    with h5py.File(out) as f:
        g = f["simulate"]
        for name in ("t", "E_B", "E_K", "W_F", "D", "x", "y", "theta", "tension", "points"):
            assert name in g, name
        E = g["E_B"][:] + g["E_K"][:]
        resid = E - E[0] - (g["W_F"][:] - g["D"][:] + g["W_pert"][:])
        assert np.abs(resid).max() < 5e-3 * g["W_F"][-1]
        assert g["points"].shape[1:] == (3, 2)
        assert g["t"].attrs["units"] == "s"


def test_physics_results_do_not_depend_on_jobs(tmp_path):
    text = """
study: critical
sweep: {bc: [FF, PF], slack: 0.2, drag: morrison, method: [linear, bisection]}
force: {bracket: [2.0, 16.0], F_max: 30.0, rtol: 0.02}
solver: {n_elements: 20, t_end: 20.0, t_max: 80.0}
"""
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    tables = []
    for jobs in ("1", "2"):
        out = tmp_path / f"j{jobs}.h5"
        res = runner.invoke(app, ["critical", str(cfg), "-o", str(out), "-j", jobs, "-q",
                                  "--backend", "loky"])   # workers even for a sweep this small
        assert res.exit_code == 0, res.stdout + res.stderr
        tables.append(store.read_table(out)[0])
    for name in ("run_id", "F_cr", "F_cr_lo", "F_cr_hi", "onset", "n_runs", "evidence"):
        assert list(tables[0][name]) == list(tables[1][name]), name
    linear = tables[0]["method"] == "linear"
    assert set(tables[0]["onset"][linear]) == {"fold"}
    # the rest-protocol bisection names the same onset by the motion it sees (solve/critical.py)
    assert set(tables[0]["onset"][~linear]) <= {"fold", "jump"}


def test_basestate_beyond_the_fold_is_a_failed_point_with_a_reason(tmp_path):
    """PF pushed P->F past its fold (about 9.2 N/m at slack 0.3) has no static state: that point
    fails with the fold in its message, the others are done, exit code 3."""
    cfg = tmp_path / "b.yaml"
    cfg.write_text("study: basestate\nsweep: {bc: PF, slack: 0.3, F: [5.0, 15.0]}\n"
                   "solver: {n_elements: 30}\n")
    out = tmp_path / "b.h5"
    res = runner.invoke(app, ["basestate", str(cfg), "-o", str(out), "-j", "1", "-q"])
    assert res.exit_code == 3
    t, _ = store.read_table(out)
    assert list(t["status"]) == ["done", "failed"]
    assert "folds at F = 9." in t["message"][1]

"""Limit cycles: the FFT frequency against the zero-crossing period, convergence in dt and h,
and the cycle-averaged power balance of a steady state."""

import pytest

from rodsweep.solve.statics import base_state
from rodsweep.solve.frequency import measure
from rodsweep.schema import StudyFile
from rodsweep.studies.frequency import run_point
from rodsweep.model.solver import Solver
from rodsweep.model.scene import Perturbation, paper_scene


def _measure(bc, slack, F, drag, N=50, dt=0.01):
    sc = paper_scene(bc, slack=slack, F=F, drag=drag, perturbation=Perturbation(1e-3, 0.5))
    return measure(sc, base_state(sc, N).u, solver=Solver(n_elements=N, dt=dt), t_end=40.0,
                   t_max=200.0, save_dt=0.05)


@pytest.mark.parametrize("bc, slack, F, drag", [("cantilever", 0.0, 5.0, "stokes"),
                                                ("FF", 0.3, 20.0, "morrison"),
                                                ("PF", 0.3, 20.0, "morrison")])
def test_fft_agrees_with_zero_crossings_and_power_balances(bc, slack, F, drag):
    r = _measure(bc, slack, F, drag)
    assert r.quality == "periodic" and r.estimate.cycles >= 8
    assert r.estimate.freq_hz * r.period_zc == pytest.approx(1.0, rel=5e-3)
    assert r.P_follower > 0
    assert abs(r.power_balance) < 0.01


def test_frequency_converges_in_dt_and_h():
    f = {key: _measure("FF", 0.3, 20.0, "morrison", N=N, dt=dt).estimate.freq_hz
         for key, (N, dt) in {"coarse": (25, 0.02), "mid": (50, 0.01), "fine": (100, 0.005)}.items()}
    assert abs(f["mid"] - f["fine"]) < 0.5 * abs(f["coarse"] - f["fine"])
    assert f["mid"] == pytest.approx(f["fine"], rel=0.01)


def test_no_oscillation_below_onset_is_flagged():
    """Below F_cr the kicked rod returns to rest: no frequency is reported."""
    row = run_point({"bc": "cantilever", "direction": "towards-fixed", "slack": None,
                     "drag": "stokes", "F": 1.0},
                    StudyFile(study="frequency",
                              solver={"n_elements": 30, "t_end": 40.0, "t_max": 80.0},
                              perturbation={"amplitude": 1e-3, "duration": 0.5}))
    assert row["quality"] != "periodic" and row["frequency_hz"] != row["frequency_hz"]


def test_power_law_fit_recovers_a_known_exponent():
    """power_laws groups a frequency table by curve and fits each in log-log."""
    import numpy as np

    from rodsweep.studies.frequency import power_laws
    F = np.array([10.0, 20.0, 40.0, 80.0] * 2)
    table = {"bc": np.array(["FF"] * 4 + ["cantilever"] * 4), "direction": np.array([""] * 8),
             "slack": np.array([0.3] * 4 + [np.nan] * 4), "drag": np.array(["morrison"] * 8),
             "F": F, "quality": np.array(["periodic"] * 8),
             "frequency_hz": np.r_[0.1 * F[:4] ** (5 / 6), 0.2 * F[4:] ** (4 / 3)]}
    rows = power_laws(table, F_min=15.0)
    assert len(rows) == 2 and rows[0]["n"] == 3
    assert rows[0]["exponent"] == pytest.approx(5 / 6, rel=1e-9)
    assert rows[1]["exponent"] == pytest.approx(4 / 3, rel=1e-9) and rows[1]["slack"] is None

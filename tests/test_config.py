"""Study files: bad input gives exit 2 with located messages; sweep expansion and run ids."""

import pytest
from typer.testing import CliRunner

from rodsweep import schema
from rodsweep.cli import app
from rodsweep.config import ConfigError, parse_study

runner = CliRunner()


def _invoke(path, command="critical"):
    return runner.invoke(app, [command, str(path), "-o", str(path.with_suffix(".h5")), "-q"])


BAD = {
    "unknown key": ("study: critical\nsolver:\n  tolerance: 3\n",
                    ["bad.yaml:3:3:", "solver.tolerance", "unknown key", "n_elements", "(got 3)"]),
    "wrong type": ("study: critical\nsolver:\n  n_elements: fifty\n",
                   ["bad.yaml:3:15:", "solver.n_elements", "valid integer", "(got 'fifty')"]),
    "slack >= 1": ("study: critical\nsweep:\n  slack: [0.1, 1.0]\n",
                   ["bad.yaml:3:16:", "sweep.slack.1", "less than or equal to 0.6", "(got 1.0)"]),
    "slack < 0": ("study: critical\nsweep:\n  slack: {start: -0.1, stop: 0.2, num: 3}\n",
                  ["bad.yaml:3:18:", "sweep.slack.start", "greater than or equal to 0", "(got -0.1)"]),
    "negative force": ("study: frequency\nsweep:\n  F: -5\n",
                       ["bad.yaml:3:6:", "sweep.F", "greater than or equal to 0", "(got -5)"]),
    "negative size": ("study: critical\nrod:\n  L: -8\n",
                      ["bad.yaml:3:6:", "rod.L", "greater than 0", "(got -8)"]),
    "rho_inf > 1": ("study: critical\nsolver: {rho_inf: 1.2}\n",
                    ["bad.yaml:2:19:", "solver.rho_inf", "less than or equal to 1", "(got 1.2)"]),
    "reversed bracket": ("study: critical\nforce:\n  bracket: [40, 0.5]\n",
                         ["bad.yaml:3:12:", "force.bracket", "lo < hi", "(got [40, 0.5])"]),
    "unknown bc": ("study: critical\nsweep:\n  bc: hinged\n",
                   ["bad.yaml:3:7:", "sweep.bc", "'clamped-free'", "(got 'hinged')"]),
    "unknown drag": ("study: critical\nsweep:\n  drag: [stokes, viscous]\n",
                     ["bad.yaml:3:18:", "sweep.drag.1", "'morrison'", "(got 'viscous')"]),
    "unknown study": ("study: flutter\n", ["bad.yaml:1:8:", "study", "critical", "(got 'flutter')"]),
    "duplicate key": ("study: critical\nsweep:\n  slack: 0.1\n  slack: 0.2\n",
                      ["bad.yaml:4:3:", "sweep.slack", "duplicate key", "first at line 3"]),
    "empty file": ("", ["bad.yaml:", "empty"]),
    "not YAML": ("study: [critical\nrod: {\n", ["bad.yaml:", "not valid YAML"]),
    "not a mapping": ("just some words\n", ["bad.yaml:1:1:", "mapping", "(got the scalar 'just some words')"]),
    "axis of another study": ("study: critical\nsweep:\n  F: 3\n",
                              ["bad.yaml:3:6:", "sweep.F", "not an axis of study 'critical'", "(got 3.0)"]),
    "missing study": ("sweep: {slack: 0.1}\n", ["bad.yaml:1:1:", "study", "required"]),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_exits_2_with_located_message(tmp_path, case):
    text, expected = BAD[case]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    result = _invoke(path)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    message = result.stderr.replace(str(tmp_path) + "/", "")
    for piece in expected:
        assert piece in message, (piece, message)
    assert not (tmp_path / "bad.h5").exists()


def test_missing_and_binary_files(tmp_path):
    result = _invoke(tmp_path / "nowhere.yaml")
    assert result.exit_code == 2 and "no such file" in result.stderr and "Traceback" not in result.output
    binary = tmp_path / "image.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    result = _invoke(binary)
    assert result.exit_code == 2 and "not a UTF-8 text file" in result.stderr


def test_every_problem_gets_its_own_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("study: critical\nrod: {L: -1, d: 0}\nsolver: {dt: 0}\n")
    lines = _invoke(path).stderr.strip().splitlines()
    assert [line.split(": ")[1] for line in lines] == ["rod.L", "rod.d", "solver.dt"]


def test_study_must_match_command(tmp_path):
    path = tmp_path / "freq.yaml"
    path.write_text("study: frequency\n")
    result = _invoke(path, "critical")
    assert result.exit_code == 2 and "'frequency' study" in result.stderr


def test_yaml11_exponent_strings_are_numbers():
    study = parse_study("study: critical\nsolver: {dt: 1e-3, newton_tol: 1e-12}\n")
    assert study.settings()["solver"]["dt"] == 0.001
    assert study.settings()["solver"]["newton_tol"] == 1e-12
    with pytest.raises(ConfigError, match="solver.dt: Input should be a number"):
        parse_study("study: critical\nsolver: {dt: fast}\n")


def _axes(text):
    return parse_study(text).axes()


def test_axis_forms():
    assert _axes("study: frequency\nsweep: {F: [1, 2, 4]}")["F"] == [1.0, 2.0, 4.0]
    assert _axes("study: frequency\nsweep: {F: 3}")["F"] == [3.0]
    assert _axes("study: frequency\nsweep: {slack: {start: 0, stop: 0.2, num: 3}}")["slack"] == [0.0, 0.1, 0.2]
    logs = _axes("study: frequency\nsweep: {F: {start: 1, stop: 100, num: 3, spacing: log}}")["F"]
    assert logs == [1.0, 10.0, 100.0]
    defaults = _axes("study: frequency\n")
    assert defaults == {"bc": ["FF"], "direction": ["towards-fixed"], "slack": [0.3],
                        "drag": ["morrison"], "F": [20.0]}
    assert _axes("study: basestate\n")["F"] == [0.0]
    assert _axes("study: critical\n")["method"] == ["linear"]


def test_aliases_resolve_to_canonical_names():
    axes = _axes("study: frequency\nsweep: {bc: [clamped-free, clamped-clamped, clamped-pinned],"
                 " direction: [P-to-F, F-to-P]}")
    assert axes["bc"] == ["cantilever", "FF", "PF"]
    assert axes["direction"] == ["towards-fixed", "away-from-fixed"]


def test_cartesian_product_and_collapse():
    text = ("study: frequency\nsweep:\n  bc: PF\n  direction: [towards-fixed, away-from-fixed]\n"
            "  slack: [0.1, 0.2, 0.3]\n  drag: [none, stokes]\n  F: [5, 10]\n")
    assert len(parse_study(text).points()) == 2 * 3 * 2 * 2
    cant = parse_study("study: critical\nsweep: {bc: cantilever, slack: [0.1, 0.2, 0.3]}").points()
    assert cant == [{"bc": "cantilever", "direction": "towards-fixed", "slack": None,
                     "drag": "morrison", "method": "linear"}]
    ff = parse_study("study: critical\nsweep: {bc: FF, direction: [towards-fixed, away-from-fixed]}").points()
    assert len(ff) == 1 and ff[0]["direction"] is None
    mixed = parse_study("study: critical\nsweep: {bc: [cantilever, FF, PF], slack: [0.1, 0.2],"
                        " direction: [P-to-F, F-to-P]}").points()
    assert len(mixed) == 2 + 2 + 4   # cantilever: 2 directions; FF: 2 slacks; PF: 2 x 2


def test_run_ids_stable_and_independent_of_key_order():
    a = parse_study("study: critical\nsweep: {slack: [0.1, 0.2], drag: [none, stokes]}\n"
                    "solver: {dt: 0.02, n_elements: 20}\n")
    b = parse_study("solver:\n  n_elements: 20\n  dt: 0.02\nsweep:\n  drag: [none, stokes]\n"
                    "  slack: [0.1, 0.2]\nstudy: critical\n")
    assert a.run_ids() == parse_study(a.text).run_ids()
    assert sorted(a.run_ids()) == sorted(b.run_ids())
    assert len(set(a.run_ids())) == 4
    moved = parse_study(a.text + "output: {path: elsewhere.h5}\n")
    assert moved.run_ids() == a.run_ids()
    finer = parse_study(a.text.replace("dt: 0.02", "dt: 0.01"))
    assert not set(finer.run_ids()) & set(a.run_ids())


def test_cross_field_checks():
    with pytest.raises(ConfigError, match="solver.t_max: t_max must be >= solver.t_end"):
        parse_study("study: critical\nsolver: {t_end: 50, t_max: 10}\n")
    with pytest.raises(ConfigError, match="force.F_max"):
        parse_study("study: critical\nforce: {bracket: [1, 50], F_max: 20}\n")
    with pytest.raises(ConfigError, match="spacing: log needs start > 0"):
        parse_study("study: frequency\nsweep: {F: {start: 0, stop: 10, num: 3, spacing: log}}\n")


def test_mirrored_scene_names_and_defaults_agree():
    scene = pytest.importorskip("rodsweep.model.scene")
    assert schema.RodModel().model_dump() == vars(scene.Rod())
    assert set(schema.DRAG_NAMES) == set(scene.DRAG_LAWS)
    assert set(scene.DIRECTION_TO_END.values()) == set(scene.DIRECTIONS)


# --------------------------------------------------------------------------- guard rails
ABSURD = {   # measured before the limits: 16 GB in 40 s; 4e10 steps at 0/1; 90 s of silence...
    "N": ("study: critical\nsolver: {n_elements: 10000000}\n",
          ["bad.yaml:2:22:", "solver.n_elements", "limit of 2000", "--allow-large"]),
    "steps": ("study: simulate\nsolver: {dt: 1e-9, t_end: 40}\n",
              ["bad.yaml:2:14:", "solver.dt", "4e+10 time steps", "--allow-large"]),
    "points": ("study: critical\nsweep:\n  slack: {start: 0.1, stop: 0.5, num: 1000000}\n",
               ["bad.yaml:3:10:", "sweep.slack", "1000000 points", "limit of 10000"]),
    "memory": ("study: simulate\nsolver: {n_elements: 1500, t_end: 2000, t_max: 2000}\n"
               "output: {save_dt: 0.01}\n",
               ["bad.yaml:3:19:", "output.save_dt", "GB", "RUN_MEMORY_MAX"]),
    "one step": ("study: simulate\nsolver: {dt: 1.0, t_end: 0.5}\n",
                 ["bad.yaml:2:14:", "solver.dt", "at least 10 time steps"]),
    "slack 0.99": ("study: critical\nsweep: {slack: 0.99}\n",
                   ["bad.yaml:2:16:", "sweep.slack", "less than or equal to 0.6"]),
    "recursive alias": ("study: critical\nsweep: &a [*a]\n",
                        ["bad.yaml:2:12:", "recursive alias"]),
    "billion laughs": ("study: critical\na0: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]\n" for i in range(1, 10)),
        ["bad.yaml:1:1:", "aliases expand to", "YAML_NODES_MAX"]),
    "deep nesting": ("study: critical\nx: " + "[" * 3000 + "]" * 3000 + "\n",
                     ["bad.yaml:2:", "nested deeper than 32"]),
    "NUL byte": ("study: critical\nsolver:\n  dt: 0.01\x00\n", ["bad.yaml:3:11:", "NUL byte"]),
}


@pytest.mark.parametrize("case", list(ABSURD))
def test_absurd_inputs_exit_2_fast_and_located(tmp_path, case):
    import time
    text, expected = ABSURD[case]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    t0 = time.monotonic()
    result = runner.invoke(app, ["run", str(path), "-o", str(tmp_path / "bad.h5")])
    assert time.monotonic() - t0 < 5
    assert result.exit_code == 2 and "Traceback" not in result.output, result.output
    message = result.stderr.replace(str(tmp_path) + "/", "")
    assert all(line.startswith("bad.yaml:") for line in message.strip().splitlines()), message
    for piece in expected:
        assert piece in message, (piece, message)
    assert not (tmp_path / "bad.h5").exists()


def test_absurd_inputs_stay_small_in_a_process_of_their_own(tmp_path):
    """The installed command on the three worst inputs: exit 2 within 5 s, < 500 MB peak."""
    import resource
    import subprocess
    import sys
    import time
    for case in ("N", "points", "billion laughs"):
        path = tmp_path / "bad.yaml"
        path.write_text(ABSURD[case][0])
        t0 = time.monotonic()
        res = subprocess.run([sys.executable, "-m", "rodsweep", "run", str(path)],
                             capture_output=True, text=True, timeout=30)
        assert res.returncode == 2 and time.monotonic() - t0 < 5, (case, res.stderr)
    assert resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss < 500 * 1024   # KiB


def test_allow_large_lifts_the_machine_limits_only():
    text = "study: critical\nsolver: {n_elements: 3000}\n"
    with pytest.raises(ConfigError, match="limit of 2000"):
        parse_study(text)
    assert parse_study(text, allow_large=True).model.solver.n_elements == 3000
    with pytest.raises(ConfigError, match="at least 10 time steps"):   # an engine limit stays
        parse_study("study: simulate\nsolver: {dt: 1.0, t_end: 0.5}\n", allow_large=True)


def test_work_estimate_counts_steps_and_points():
    sim = parse_study("study: simulate\nsweep: {F: [1, 2, 3]}\nsolver: {dt: 0.01, t_end: 10}\n")
    work = sim.work()
    assert work.n_points == 3 and work.steps_per_point == 1000 and work.cpu_s > 0
    assert work.line(2).startswith("3 points, 1e+03 time steps per point")
    freq = parse_study("study: frequency\nsolver: {t_end: 40, t_max: 400}\n").work()
    assert freq.steps_per_point == 4000 and freq.steps_worst == 40000
    cyc = parse_study("study: cycles\ncontinuation: {max_points: 10}\n").work()
    big = parse_study("study: cycles\ncontinuation: {max_points: 20}\n").work()
    assert 0 < cyc.gil_s < cyc.cpu_s < big.cpu_s             # mostly the orbit kernels
    lin = parse_study("study: critical\nsweep: {slack: [0.1, 0.2]}\n").work()
    assert lin.steps_per_point == 0 and lin.cpu_s > 0       # eigenvalues, no time steps


def test_plan_line_durations_keep_two_digits_below_ten_seconds():
    """Estimates below 10 s keep two digits (a 1.48 s estimate used to read "about 1 s")."""
    from rodsweep.config import _duration
    assert [_duration(s) for s in (0.04, 1.48, 9.9, 10.4, 89.0, 200.0, 7200.0)] == \
        ["0.04 s", "1.5 s", "9.9 s", "10 s", "89 s", "3 min", "2.0 h"]

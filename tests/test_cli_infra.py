"""CLI surface (help, version, export, plot) and figures from results files.

The results files here are synthetic tables written through store.SweepWriter (no physics): they
check that the plots read the documented columns and arrays, not any physical result."""

import csv
import io
import json
import subprocess
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from rodsweep import __version__, plots, store
from rodsweep.cli import app
from rodsweep.plots.common import fit_power_law
from rodsweep.studies import AXIS_COLUMNS, RUN_ID_COLUMN, STATUS_COLUMNS, Column

runner = CliRunner()
COMMANDS = ["critical", "frequency", "simulate", "basestate", "run", "plot", "export", "fit",
            "status"]


@pytest.mark.parametrize("command", COMMANDS)
def test_help_is_complete(command):
    result = runner.invoke(app, [command, "--help"], env={"TERMINAL_WIDTH": "200"})
    assert result.exit_code == 0
    assert "Example: rodsweep " in result.stdout
    expected = {"plot": ["--out"], "export": ["--format", "--study", "--units"],
                "fit": ["--F-min", "--F-max"], "status": []}.get(
        command, ["--out", "--jobs", "--resume", "--quiet", "--backend", "--scheduler", "--dry-run",
                  "--allow-large", "--force", "--strict"])
    for option in expected:
        assert option in result.stdout, option
    usage = result.stdout.splitlines()[0]
    assert "{" not in usage and "<bool>" not in result.stdout, usage   # plain usage and options


def test_help_shows_defaults_in_brackets_and_completion_is_offered():
    result = runner.invoke(app, ["critical", "--help"], env={"TERMINAL_WIDTH": "200"})
    text = " ".join(result.stdout.split())
    assert "[default: output.path, else <config stem>.h5]" in text
    assert "critical [OPTIONS] CONFIG" in text and "-j, --jobs N" in text
    root = runner.invoke(app, ["--help"])
    assert "--install-completion" in root.stdout and "status" in root.stdout


def test_version_and_module_entry_point():
    assert runner.invoke(app, ["--version"]).stdout.strip() == f"rodsweep {__version__}"
    out = subprocess.run([sys.executable, "-m", "rodsweep", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "critical" in out.stdout and "export" in out.stdout
    light = subprocess.run([sys.executable, "-c", "import sys, rodsweep.config; "
                            "print(sorted({'numba', 'h5py', 'matplotlib'} & set(sys.modules)))"],
                           capture_output=True, text=True)
    assert light.stdout.strip() == "[]"     # reading a study file stays light
    cli = subprocess.run([sys.executable, "-c", "import sys, rodsweep.cli; "
                          "print('matplotlib' in sys.modules)"], capture_output=True, text=True)
    assert cli.stdout.strip() == "False"    # matplotlib only when a figure is drawn


def _toy_results(tmp_path):
    cfg = tmp_path / "toy.yaml"
    cfg.write_text("study: toy\nsweep: {F: [1, 13, 2.5], bc: [FF, cantilever]}\n")
    result = runner.invoke(app, ["run", str(cfg), "-o", str(tmp_path / "toy.h5"), "-j", "1", "-q"])
    assert result.exit_code == 3
    return tmp_path / "toy.h5"


def test_export_csv_and_json(tmp_path):
    path = _toy_results(tmp_path)
    table, _ = store.read_table(path)
    rows = list(csv.DictReader(io.StringIO(runner.invoke(app, ["export", str(path)]).stdout)))
    assert len(rows) == 6 and list(rows[0]) == list(table)
    assert [r["run_id"] for r in rows] == list(table["run_id"])
    assert float(rows[0]["value"]) == table["value"][0]
    data = json.loads(runner.invoke(app, ["export", str(path), "--format", "json"]).stdout)
    assert [d["status"] for d in data] == list(table["status"])
    failed = [d for d in data if d["status"] == "failed"]
    assert failed and all(d["value"] is None and d["F"] == 13.0 for d in failed)


def test_entry_point_exit_codes_and_flushed_output(tmp_path):
    """The real entry point ends the process itself (no interpreter teardown): its exit codes
    are still the documented ones and stdout reaches a pipe whole."""
    path = _toy_results(tmp_path)
    table, _ = store.read_table(path)
    cmd = [sys.executable, "-m", "rodsweep"]
    out = subprocess.run([*cmd, "export", str(path)], capture_output=True, text=True)
    assert out.returncode == 0 and len(list(csv.DictReader(io.StringIO(out.stdout)))) == len(table["run_id"])
    bad = subprocess.run([*cmd, "critical", str(tmp_path / "missing.yaml")], capture_output=True,
                         text=True)
    assert bad.returncode == 2 and "missing.yaml" in bad.stderr and "Traceback" not in bad.stderr
    cfg = tmp_path / "toy.yaml"   # F = 13 N/m fails: exit 3, the summary on stdout
    run = subprocess.run([*cmd, "run", str(cfg), "-o", str(tmp_path / "again.h5"), "-j", "1", "-q"],
                         capture_output=True, text=True)
    assert run.returncode == 3 and "4/6 done, 2 failed" in run.stdout   # F = 13 on both ends


def test_export_units_and_status(tmp_path):
    path = _toy_results(tmp_path)
    lines = runner.invoke(app, ["export", str(path), "--units"]).stdout.splitlines()
    header, units = lines[0].split(","), lines[1].split(",")
    assert units[header.index("value")] == "N/m" and units[header.index("wall_s")] == "s"
    assert len(lines) == 2 + 6
    data = json.loads(runner.invoke(app, ["export", str(path), "-f", "json", "--units"]).stdout)
    assert data["units"]["F"] == "N/m" and len(data["rows"]) == 6
    status = runner.invoke(app, ["status", str(path)])
    assert status.exit_code == 0 and "toy: 6 points: 4 done, 2 failed" in status.stdout
    assert "quality of the done points: 4 ok" in status.stdout


def test_export_and_plot_errors_exit_2(tmp_path):
    result = runner.invoke(app, ["export", str(tmp_path / "none.h5")])
    assert result.exit_code == 2 and "no such file" in result.stderr
    assert runner.invoke(app, ["export", str(tmp_path / "none.h5"), "--format", "xml"]).exit_code == 2
    result = runner.invoke(app, ["plot", str(_toy_results(tmp_path))])
    assert result.exit_code == 2 and "no study group with something to plot" in result.stderr


def _synthetic(tmp_path, study, axes, columns, values, arrays=None, flat=False):
    """A results file with a hand-made table (for the plotting code only)."""
    cols = (RUN_ID_COLUMN, *(AXIS_COLUMNS[a] for a in axes), *(Column(*c) for c in columns),
            *STATUS_COLUMNS)
    n = len(values)
    rows = [{"run_id": f"r{i}", **{a: v[a] for a in axes}} for i, v in enumerate(values)]
    path = tmp_path / f"{study}.h5"
    w = store.SweepWriter(path, study=study, columns=cols, rows=rows, config_text="synthetic",
                          config_resolved={})
    for i in range(n):
        w.write_row(i, {**values[i], "status": "done"}, (arrays or [None] * n)[i], flat=flat)
    w.close()
    return path


def test_critical_and_frequency_figures(tmp_path):
    crit = [{"bc": bc, "direction": "", "slack": s, "drag": d, "method": "linear",
             "F_cr": 10 + s, "F_cr_lo": 9.9 + s, "F_cr_hi": 10.1 + s}
            for bc in ("FF", "PF") for s in (0.1, 0.2) for d in ("none", "morrison")]
    crit.append({"bc": "cantilever", "direction": "towards-fixed", "slack": np.nan, "drag": "none",
                 "method": "linear", "F_cr": 5.0, "F_cr_lo": 4.9, "F_cr_hi": 5.1})
    path = _synthetic(tmp_path, "critical", ("bc", "direction", "slack", "drag", "method"),
                      [("F_cr", "f8", "N/m", ""), ("F_cr_lo", "f8", "N/m", ""),
                       ("F_cr_hi", "f8", "N/m", "")], crit)
    fig = plots.critical_figure(store.read_table(path)[0])
    assert [ax.get_title() for ax in fig.axes] == ["drag: none", "drag: morrison"]
    F = np.geomspace(10, 100, 6)
    freq = [{"bc": "FF", "direction": "", "slack": 0.1, "drag": "none", "F": x, "frequency_hz": 2 * x**0.8,
             "quality": "periodic" if x < 90 else "chaotic"} for x in F]
    freq[-1]["frequency_hz"] = 1e3      # an outlier excluded from the fit by its quality
    path = _synthetic(tmp_path, "frequency", ("bc", "direction", "slack", "drag", "F"),
                      [("frequency_hz", "f8", "Hz", ""), ("quality", "str", "", "")], freq)
    fig = plots.frequency_figure(store.read_table(path)[0])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("b = 0.800 ± 0.000" in lab for lab in labels) and "slope 5/6" in labels
    assert fig.axes[0].get_xscale() == "log" and fig.axes[0].get_yscale() == "log"
    result = runner.invoke(app, ["plot", str(path), "-o", str(tmp_path / "figs")])
    assert result.exit_code == 0 and (tmp_path / "figs" / "frequency-vs-F.png").stat().st_size > 0


def test_fit_power_law_slope_and_error():
    F = np.array([1.0, 2.0, 4.0, 8.0])
    f = 3 * F**1.5 * np.array([1.0, 1.01, 0.99, 1.0])
    a, b, se = fit_power_law(F, f)
    assert abs(b - 1.5) < 0.02 and 0 < se < 0.02
    with pytest.raises(ValueError):
        fit_power_law([1.0, 2.0], [1.0, 2.0])


def test_basestate_and_simulate_figures_via_cli(tmp_path):
    s = np.linspace(0, 8, 11)
    base = [{"bc": "FF", "slack": sl, "direction": "", "drag": "none", "F": 0.0, "E_B": sl}
            for sl in (0.1, 0.2)]
    arrays = [{"x": s * (1 - sl), "y": np.sin(np.pi * s / 8), "tension": -s, "s": s}
              for sl in (0.1, 0.2)]
    path = _synthetic(tmp_path, "basestate", ("bc", "slack", "direction", "drag", "F"),
                      [("E_B", "f8", "J", "")], base, arrays)
    result = runner.invoke(app, ["plot", str(path), "-o", str(tmp_path / "b")])
    assert result.exit_code == 0 and (tmp_path / "b" / "basestate.png").exists()
    t = np.linspace(0, 1, 50)
    traj = {"t": t, "E_B": t, "E_K": 1 - t, "W_F": t, "D": t, "points": np.zeros((50, 3, 2))}
    path = _synthetic(tmp_path, "simulate", ("bc", "direction", "slack", "drag", "F"),
                      [("E_end", "f8", "J", "")],
                      [{"bc": "FF", "direction": "", "slack": 0.1, "drag": "none", "F": 20.0,
                        "E_end": 1.0}], [traj], flat=True)
    assert set(store.read_arrays(path, "simulate")) == set(traj)
    result = runner.invoke(app, ["plot", str(path), "-o", str(tmp_path / "s")])
    assert result.exit_code == 0 and list((tmp_path / "s").glob("simulate*.png"))


def test_readme_command_table_lists_every_command():
    import re
    from pathlib import Path

    import typer
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    listed = set(re.findall(r"^\| `rodsweep (\w+)", readme, flags=re.M))
    commands = set(typer.main.get_command(app).commands) - {"toy", "toy_interrupt"}  # test plug-ins
    assert listed == commands, listed ^ commands

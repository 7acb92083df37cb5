"""Figures from a results file alone (headless). :mod:`common` holds the shared pieces,
:mod:`studies` one figure per study, :mod:`paper` the seed paper's figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodsweep import store
from rodsweep.plots.common import arrays_by_run, done, read_runs, save_figures, series_key
from rodsweep.plots.paper import (_oscillates, _paper_ok, critical_energy_figure,
                                  energy_exchange_figure, paper_frequency_figure,
                                  period_shapes_figure, static_shapes_figure)
from rodsweep.plots.studies import (basestate_figure, critical_figure, frequency_figure,
                                    simulate_figure)


def plot_results(path: str | Path, outdir: str | Path) -> list[Path]:
    """Write the figures the file's groups allow into ``outdir``; returns the PNG paths."""
    path, outdir = Path(path), Path(outdir)
    figures = []
    for study in store.studies_in(path):
        table, _ = store.read_table(path, study)
        if study == "critical" and "F_cr" in table:
            figures.append(("critical-Fcr-vs-slack", critical_figure(table)))
            if "E_B0" in table and np.isfinite(np.asarray(table["E_B0"], float)).any() \
                    and np.isfinite(np.asarray(table["slack"], float)).any():
                figures.append(("critical-EB0-vs-slack", critical_energy_figure(table)))
        elif study == "frequency" and "frequency_hz" in table:
            figures.append(("frequency-vs-F", frequency_figure(table)))
            if _paper_ok(lambda table=table: paper_frequency_figure([table])):
                figures.append(("frequency-paper", paper_frequency_figure([table])))
        elif study == "basestate":
            arrays = arrays_by_run(path, study, table)
            figures.append(("basestate", basestate_figure(table, arrays)))
            ok = done(table)
            if "F" in table and len(set(np.asarray(table["F"], float)[ok])) > 1 \
                    and len(set(table["bc"][ok])) == 1:
                figures.append(("static-shapes-vs-F", static_shapes_figure(table, arrays)))
        elif study == "simulate":
            flat = store.read_arrays(path, study)
            if "t" in flat:
                figures.append(("simulate", simulate_figure(flat)))
            for i, rid in enumerate(table["run_id"]):
                traj = store.read_arrays(path, study, rid)
                if "t" in traj:
                    figures.append((f"simulate-{rid}", simulate_figure(traj, series_key(table, i))))
            _, runs = read_runs(path, study)
            runs = [r for r in runs if _oscillates(r[1])]
            if runs and all(k in runs[0][1] for k in ("x", "y")):
                figures.append(("shapes-over-period", period_shapes_figure(runs)))
                for n, (label, traj) in enumerate(runs):
                    if all(k in traj for k in ("E_B", "E_K", "W_F", "D", "points")):
                        suffix = "" if len(runs) == 1 else f"-{n}"
                        figures.append((f"energy-exchange{suffix}", energy_exchange_figure(traj, label)))
    return save_figures(figures, outdir, dpi=120)



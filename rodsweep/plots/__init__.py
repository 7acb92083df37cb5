"""Figures from a results file alone (headless). :mod:`common` holds the shared pieces,
:mod:`studies` one figure per study, :mod:`paper` the seed paper's figures, :mod:`animate` the
animation of one simulated run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodsweep import store
from rodsweep.plots.common import (FORMATS, NothingToPlot, arrays_by_run, done, read_named_runs,
                                   s_points, save_figures)
from rodsweep.plots.bifurcation import bifurcation_figure
from rodsweep.plots.paper import (_oscillates, _paper_ok, critical_energy_figure,
                                  energy_exchange_figure, paper_frequency_figure,
                                  period_shapes_figure, static_shapes_figure)
from rodsweep.plots.three_d import simulate3d_figure
from rodsweep.plots.studies import (basestate_figure, critical_figure, frequency_figure,
                                    simulate_figure)

__all__ = ["FORMATS", "NothingToPlot", "basestate_figure", "critical_figure", "frequency_figure",
           "plot_results", "simulate_figure"]

#: studies whose figures plot_results draws (a file of one of them with no figure is an error)
PLOTTED = ("critical", "frequency", "basestate", "simulate", "cycles")


def _finite(table: dict, name: str, positive: bool = False) -> np.ndarray:
    """Rows that are done and hold a finite (and, with ``positive``, > 0) value of ``name``."""
    if name not in table:
        return np.zeros(len(table["status"]), bool)
    v = np.asarray(table[name], float)
    return done(table) & np.isfinite(v) & ((v > 0) if positive else True)


def plot_results(path: str | Path, outdir: str | Path, fmt: str = "png", dpi: int = 120) -> list[Path]:
    """Write the figures the file's groups allow into ``outdir`` as ``<name>.<fmt>`` (png, pdf,
    svg); returns the paths ([] for a file of studies that have no figures). Raises
    :class:`NothingToPlot` when a plotted study holds no drawable row (all failed or pending)."""
    path, outdir = Path(path), Path(outdir)
    figures = []
    empty = []
    for study in store.studies_in(path):
        table, _ = store.read_table(path, study)
        n_before = len(figures)
        if study == "critical" and _finite(table, "F_cr").any():
            figures.append(("critical-Fcr-vs-slack", critical_figure(table)))
            if (_finite(table, "E_B0") & _finite(table, "slack")).any():
                figures.append(("critical-EB0-vs-slack", critical_energy_figure(table)))
        elif study == "frequency" and _finite(table, "frequency_hz", positive=True).any():
            figures.append(("frequency-vs-F", frequency_figure(table)))
            if _paper_ok(lambda table=table: paper_frequency_figure([table])):
                figures.append(("frequency-paper", paper_frequency_figure([table])))
        elif study == "basestate" and done(table).any():
            arrays = arrays_by_run(path, study, table)
            figures.append(("basestate", basestate_figure(table, arrays)))
            ok = done(table)
            if "F" in table and len(set(np.asarray(table["F"], float)[ok])) > 1 \
                    and len(set(table["bc"][ok])) == 1:
                figures.append(("static-shapes-vs-F", static_shapes_figure(table, arrays)))
        elif study == "cycles" and done(table).any():
            figures.append(("cycles-bifurcation",
                            bifurcation_figure(table, arrays_by_run(path, study, table))))
        elif study == "simulate":
            points = s_points(path)
            _, runs = read_named_runs(path, study)
            for label, slug, traj in runs:
                if "z" in traj and "twist" in traj:   # a 3D run (model: 3d)
                    figures.append((f"simulate3d-{slug}", simulate3d_figure(traj, label)))
                figures.append((f"simulate-{slug}", simulate_figure(traj, label, points=points)))
            moving = [r for r in runs if _oscillates(r[2])]
            if moving and all(k in moving[0][2] for k in ("x", "y")):
                figures.append(("shapes-over-period",
                                period_shapes_figure([(lab, traj) for lab, _, traj in moving])))
                for label, slug, traj in moving:
                    if all(k in traj for k in ("E_B", "E_K", "W_F", "D", "points")):
                        figures.append((f"energy-exchange-{slug}",
                                        energy_exchange_figure(traj, label, points=points)))
        if study in PLOTTED and len(figures) == n_before:
            status = list(table["status"]) if "status" in table else []
            empty.append(f"{study}: {status.count('done')} of {len(status)} rows done "
                         f"({status.count('failed')} failed), none with values to draw")
    if not figures and empty:
        raise NothingToPlot(f"{path}: nothing to plot; " + "; ".join(empty))
    return save_figures(figures, outdir, dpi=dpi, fmt=fmt, source=path)

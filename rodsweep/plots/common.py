"""Shared pieces of the figures: headless figure creation (matplotlib.figure.Figure, no pyplot;
matplotlib is imported on first use, it costs ~1.5 s), row selection, labels, reading runs and
tables through :mod:`rodsweep.store` (the only module that opens HDF5), and writing files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodsweep import __version__, store
from rodsweep import observables as obs

#: reference exponents of f ~ F^b far above onset (physics.md section 7): Morrison drag 5/6,
#: linear drag 4/3
REFERENCE_SLOPE = 5.0 / 6.0
LINEAR_DRAG_SLOPE = 4.0 / 3.0


def figure(ncols: int = 1, nrows: int = 1, width: float = 5.0, height: float = 3.8):
    from matplotlib.figure import Figure  # noqa: PLC0415 - lazy: ~1.5 s, only when drawing
    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    return fig, np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()


def done(table: dict) -> np.ndarray:
    return np.asarray(table["status"] == "done")


def series_key(table: dict, i: int) -> str:
    direction = table["direction"][i] if "direction" in table else ""
    return table["bc"][i] + (f" ({direction})" if direction else "")


def signal(traj: dict) -> np.ndarray:
    """Transverse position of the material point s = 0.75 L (the frequency study's signal)."""
    if "points" in traj and np.ndim(traj["points"]) == 3:
        return traj["points"][:, -1, 1]
    y = traj["y"]
    return y[:, int(round(0.75 * (y.shape[1] - 1)))]


def read_runs(path, study="simulate"):
    table, _ = store.read_table(path, study)
    runs = []
    flat = store.read_arrays(path, study)
    if "t" in flat:
        runs.append((series_key(table, 0), flat))
    for i, rid in enumerate(table["run_id"]):
        traj = store.read_arrays(path, study, rid)
        if "t" in traj:
            label = series_key(table, i)
            if np.isfinite(table["slack"][i]):
                label += f", slack {table['slack'][i]:g}"
            runs.append((label + f", F = {table['F'][i]:g} N/m", traj))
    return table, runs


def save_figures(figures: list[tuple[str, object]], outdir: str | Path, dpi: int = 120) -> list[Path]:
    """Write (name, Figure) pairs as ``outdir/name.png`` stamped with the rodsweep version;
    returns the paths (the directory is created only when there is something to write)."""
    outdir = Path(outdir)
    if figures:
        outdir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, fig in figures:
        target = outdir / f"{name}.png"
        fig.savefig(target, dpi=dpi, metadata={"Software": f"rodsweep {__version__}"})
        written.append(target)
    return written


def arrays_by_run(path, study: str, table: dict) -> dict[str, dict]:
    """Per-point arrays of every row of a study's table: run_id -> {name: array}."""
    return {rid: store.read_arrays(path, study, rid) for rid in table["run_id"]}
def read_tables(paths, study):
    out = []
    for p in paths:
        p = Path(p)
        if p.exists() and study in store.studies_in(p):
            out.append((p, store.read_table(p, study)[0]))
    return out


def n_elements(path) -> int | None:
    """Segments N of the study that wrote ``path`` (from its resolved configuration)."""
    prov = store.read_provenance(path)
    return (prov["config_resolved"].get("settings", {}).get("solver", {}) or {}).get("n_elements")


def crossings_of_tail(t, y):
    """Upward crossings of the mean of the last third of y (the figures' period marks)."""
    y = np.asarray(y, float)
    return obs.upward_crossings(t, y, level=float(y[2 * len(y) // 3:].mean()))


def fit_power_law(F, f) -> tuple[float, float, float]:
    """(log prefactor a, exponent b, standard error of b) of f = exp(a) F^b
    (:func:`rodsweep.observables.power_law_fit`); ValueError with fewer than 3 usable points."""
    fit = obs.power_law_fit(F, f)
    if fit.n < 3 or not np.isfinite(fit.exponent):
        raise ValueError("a power-law fit needs at least 3 distinct positive points")
    return float(np.log(fit.prefactor)), float(fit.exponent), float(fit.exponent_stderr)



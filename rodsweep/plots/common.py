"""Shared pieces of the figures: headless figure creation (matplotlib.figure.Figure, no pyplot;
matplotlib is imported on first use, it costs ~1.5 s), colours and legends that keep off the
data, labelled log decades, row selection and labels, descriptive file names, reading runs and
tables through :mod:`rodsweep.store` (the only module that opens HDF5), and writing files.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from rodsweep import __version__, store
from rodsweep import observables as obs

#: reference exponents of f ~ F^b far above onset (physics.md section 7): Morrison drag 5/6,
#: linear drag 4/3
REFERENCE_SLOPE = 5.0 / 6.0
LINEAR_DRAG_SLOPE = 4.0 / 3.0
#: output formats of the figures (``rodsweep plot --format``)
FORMATS = ("png", "pdf", "svg")
#: a rod whose flapping amplitude is not above this (m) is at rest, whatever its FFT says
MIN_AMPLITUDE = 0.01
#: fixed colours of the energy channels, the same in every figure
ENERGY_COLORS = {"E_B": "C0", "E_K": "C1", "W_F": "C2", "D": "C3", "residual": "0.15"}
ENERGY_NAMES = {"E_B": "E_B (bending)", "E_K": "E_K (kinetic)", "W_F": "W_F (follower work)",
                "D": "D (drag loss)"}


class NothingToPlot(Exception):
    """A results file whose study groups hold no row that can be drawn (all failed, pending)."""


def figure(ncols: int = 1, nrows: int = 1, width: float = 5.0, height: float = 3.8):
    """A headless Figure with ``nrows x ncols`` axes (constrained layout) and the flat axes."""
    from matplotlib.figure import Figure  # noqa: PLC0415 - lazy: ~1.5 s, only when drawing
    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    return fig, np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()


def colors(n: int) -> list:
    """``n`` distinct colours: the tab10 cycle up to 10, tab20 up to 20, else a viridis ramp."""
    from matplotlib import colormaps  # noqa: PLC0415 - lazy, see figure()
    if n <= 10:
        return [f"C{k}" for k in range(n)]
    if n <= 20:
        return [colormaps["tab20"](k) for k in range(n)]
    return [colormaps["viridis"](v) for v in np.linspace(0.0, 0.9, n)]


MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h")


def shades(family: str, n: int) -> list:
    """``n`` distinct shades of one colour family ("Blues", "Oranges", ...), dark to light."""
    from matplotlib import colormaps  # noqa: PLC0415 - lazy, see figure()
    return [colormaps[family](v) for v in (np.linspace(0.9, 0.45, n) if n > 1 else [0.75])]


#: colour family of each end condition in the figures that shade rows by slack or F
BC_FAMILIES = {"FF": "Blues", "PF": "Oranges", "cantilever": "Greens"}


def _tuple_handler():
    from matplotlib.legend_handler import HandlerTuple  # noqa: PLC0415 - lazy, see figure()
    return {tuple: HandlerTuple(ndivide=None)}


def legend_right(ax, handles=None, labels=None, **kw):
    """The axes' legend beside it, right of the frame (constrained layout makes room). A
    handle may be a tuple (marker, fit line): both are drawn side by side in one entry."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    opts = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0,
            "fontsize": "small", "frameon": False, "handler_map": _tuple_handler()}
    return ax.legend(handles, labels, **{**opts, **kw})


def legend_below(fig, handles=None, labels=None, ncols: int = 2, **kw):
    """One figure legend under all axes (for series shared by several panels)."""
    if handles is None:
        handles, labels = [], []
        for ax in fig.axes:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                if lab not in labels:
                    handles.append(h)
                    labels.append(lab)
    if not handles:
        return None
    opts = {"loc": "outside lower center", "ncols": ncols, "fontsize": "small", "frameon": False,
            "handler_map": _tuple_handler()}
    return fig.legend(handles, labels, **{**opts, **kw})


def log_ticks(ax, axis: str = "both") -> None:
    """Label every decade of a log axis at 1, 2, 5 x 10^k in plain numbers (``12``, ``0.5``),
    so that an axis spanning less than a decade still carries labels."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter  # noqa: PLC0415

    def fmt(v, _pos):
        return f"{v:g}"
    for name in ("x", "y") if axis == "both" else (axis,):
        a = ax.xaxis if name == "x" else ax.yaxis
        if a.get_scale() != "log":
            continue
        lo, hi = sorted(ax.get_xlim() if name == "x" else ax.get_ylim())
        span = hi / lo if lo > 0 else np.inf
        subs = ((1.0,) if span > 1e3 else (1.0, 2.0, 5.0) if span > 30
                else (1.0, 1.5, 2.0, 3.0, 5.0, 7.0) if span > 10
                else (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0) if span > 2.5
                else tuple(np.arange(1.0, 10.0, 0.25)))
        a.set_major_locator(LogLocator(base=10, subs=subs))
        a.set_major_formatter(FuncFormatter(fmt))
        a.set_minor_formatter(NullFormatter())


def done(table: dict) -> np.ndarray:
    return np.asarray(table["status"] == "done")


def series_key(table: dict, i: int) -> str:
    """``FF``, ``PF (towards-fixed)``: the end condition, with the force direction where it
    tells something (PF rods, and any rod pushed away from its fixed end)."""
    direction = table["direction"][i] if "direction" in table else ""
    show = direction and (table["bc"][i] == "PF" or direction == "away-from-fixed")
    return table["bc"][i] + (f" ({direction})" if show else "")


def run_label(table: dict, i: int) -> str:
    """A row as a reader names it: ``PF (towards-fixed), slack 0.3, F = 9.4 N/m``."""
    label = series_key(table, i)
    if "slack" in table and np.isfinite(table["slack"][i]):
        label += f", slack {table['slack'][i]:g}"
    if "F" in table and np.isfinite(table["F"][i]):
        label += f", F = {table['F'][i]:g} N/m"
    return label


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]+", "-", text).strip("-")


def run_slug(table: dict, i: int) -> str:
    """File-name part of a row: ``FF-slack0.3-F20``; ``away`` marks a PF rod pushed away from
    its fixed end, and the drag is added when it varies across the table
    (``PF-away-slack0.3-stokes-F20``)."""
    def varies(name):
        return name in table and len(set(table[name])) > 1
    parts = [str(table["bc"][i])]
    if "direction" in table and table["direction"][i] == "away-from-fixed":
        parts.append("away")
    if "slack" in table and np.isfinite(table["slack"][i]):
        parts.append(f"slack{table['slack'][i]:g}")
    if varies("drag"):
        parts.append(str(table["drag"][i]))
    if "F" in table and np.isfinite(table["F"][i]):
        parts.append(f"F{table['F'][i]:g}")
    return _slug("-".join(parts))


def unique_names(names: list[str]) -> list[str]:
    """Append -2, -3 ... to repeated names (two rows that differ only in an unnamed column)."""
    seen: dict[str, int] = {}
    out = []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}-{seen[n]}")
    return out


def s_points(path) -> list[float] | None:
    """Arc-length fractions s/L of the tracked material points (``output.points`` of the
    study that wrote ``path``, from its stored resolved configuration), or None."""
    try:
        prov = store.read_provenance(path)
    except (store.StoreError, KeyError):
        return None
    points = ((prov.get("config_resolved") or {}).get("settings", {}).get("output", {}) or {}).get("points")
    return [float(p) for p in points] if points else None


def point_labels(n: int, points: list[float] | None) -> list[str]:
    """Legend labels of ``n`` tracked points: ``s/L = 0.25`` (``point k`` if unknown)."""
    if points is not None and len(points) == n:
        return [f"s/L = {p:g}" for p in points]
    return [f"point {k}" for k in range(n)]


def signal(traj: dict) -> np.ndarray:
    """Transverse position of the material point s = 0.75 L (the frequency study's signal)."""
    if "points" in traj and np.ndim(traj["points"]) == 3:
        return traj["points"][:, -1, 1]
    y = traj["y"]
    return y[:, int(round(0.75 * (y.shape[1] - 1)))]


def read_runs(path, study="simulate"):
    """(table, [(label, trajectory)]) of every stored trajectory of a study: the one written
    directly under ``/<study>/`` (one-point simulate), then those under ``arrays/<run_id>``."""
    table, runs = read_named_runs(path, study)
    return table, [(label, traj) for label, _, traj in runs]


def read_named_runs(path, study="simulate"):
    """Like :func:`read_runs` with a file-name slug per run: (table, [(label, slug, traj)])."""
    table, _ = store.read_table(path, study)
    runs = []
    flat = store.read_arrays(path, study)
    if "t" in flat:
        runs.append((run_label(table, 0), run_slug(table, 0), flat))
    for i, rid in enumerate(table["run_id"]):
        traj = store.read_arrays(path, study, rid)
        if "t" in traj:
            runs.append((run_label(table, i), run_slug(table, i), traj))
    slugs = unique_names([s for _, s, _ in runs])
    return table, [(lab, slug, traj) for (lab, _, traj), slug in zip(runs, slugs)]


def save_figures(figures: list[tuple[str, object]], outdir: str | Path, dpi: int = 120,
                 fmt: str = "png", source: str | Path | None = None) -> list[Path]:
    """Write (name, Figure) pairs as ``outdir/name.<fmt>`` (png, pdf or svg) stamped with the
    rodsweep version and the source file; returns the paths (the directory is created only
    when there is something to write)."""
    if fmt not in FORMATS:
        raise ValueError(f"format {fmt!r}: choose one of {', '.join(FORMATS)}")
    outdir = Path(outdir)
    if figures:
        outdir.mkdir(parents=True, exist_ok=True)
    stamp = f"rodsweep {__version__}" + (f" from {Path(source).name}" if source else "")
    meta = {"png": {"Software": stamp}, "pdf": {"Creator": stamp}, "svg": {"Creator": stamp}}[fmt]
    written = []
    for name, fig in figures:
        target = outdir / f"{name}.{fmt}"
        fig.savefig(target, dpi=dpi, metadata=meta)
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


def fit_label(b: float, se: float, F_lo: float, F_hi: float, n: int) -> str:
    """The legend text of a fit: exponent, its error, and the F range and points it used."""
    return f"fit b = {b:.3f} ± {se:.3f} over F = {F_lo:.3g}–{F_hi:.3g} N/m ({n} pts)"


def draw_fit(ax, F_fit, a: float, b: float, color, compensate: float | None = None):
    """The fitted line f = exp(a) F^b over exactly the fitted F range (optionally divided by
    F^compensate), in the series' colour, dashed so its markers stay visible."""
    grid = np.geomspace(float(np.min(F_fit)), float(np.max(F_fit)), 30)
    f = np.exp(a) * grid**b
    if compensate is not None:
        f = f / grid**compensate
    return ax.plot(grid, f, "--", color=color, lw=1.4)[0]

"""Figures from a results file alone (headless: matplotlib.figure.Figure, no pyplot).

Column and array names the figures read (the physics modules must produce them):

* ``critical``: columns ``F_cr``, ``F_cr_lo``, ``F_cr_hi`` (N/m);
* ``frequency``: a frequency column ``f`` (Hz; ``frequency``/``freq`` also accepted) and
  ``quality`` (the power-law fit uses rows with quality == "periodic");
* ``basestate``: column ``E_B`` (J) and per-point arrays ``x``, ``y`` (m) and ``tension`` (N),
  optionally ``s`` (m) for the tension's abscissa;
* ``simulate``: arrays ``t`` (s), ``E_B``, ``E_K``, ``W_F``, ``D`` (J) and ``points`` of shape
  (n_t, n_points, 2) (m), directly under ``/simulate`` or per point.

matplotlib is imported inside the functions (it costs ~1.5 s).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodsweep import store

FREQ_COLUMNS = ("frequency_hz", "f", "frequency", "freq")
REFERENCE_SLOPE = 5.0 / 6.0


def _figure(ncols: int = 1, nrows: int = 1, width: float = 5.0, height: float = 3.8):
    from matplotlib.figure import Figure  # noqa: PLC0415 - lazy, see module docstring
    fig = Figure(figsize=(width * ncols, height * nrows), layout="constrained")
    return fig, np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()


def _done(table: dict) -> np.ndarray:
    return np.asarray(table["status"] == "done")


def _series_key(table: dict, i: int) -> str:
    direction = table["direction"][i] if "direction" in table else ""
    return table["bc"][i] + (f" ({direction})" if direction else "")


def fit_power_law(F, f) -> tuple[float, float, float]:
    """Least squares fit of log f = a + b log F; returns (a, b, standard error of b)."""
    from scipy.stats import linregress  # noqa: PLC0415
    F, f = np.asarray(F, float), np.asarray(f, float)
    ok = (F > 0) & (f > 0) & np.isfinite(F) & np.isfinite(f)
    if ok.sum() < 3 or np.ptp(np.log(F[ok])) == 0:
        raise ValueError("a power-law fit needs at least 3 distinct positive points")
    fit = linregress(np.log(F[ok]), np.log(f[ok]))
    return float(fit.intercept), float(fit.slope), float(fit.stderr)


def critical_figure(table: dict):
    """F_cr against slack, one line per end condition and direction, one panel per drag;
    error bars span the bracket F_cr_lo..F_cr_hi. The cantilever (no slack) is a dashed level."""
    drags = list(dict.fromkeys(table["drag"]))
    fig, axes = _figure(len(drags))
    ok = _done(table) & np.isfinite(table["F_cr"])
    methods = len(set(table["method"])) > 1 if "method" in table else False

    def key_of(i):
        return _series_key(table, i) + (f" [{table['method'][i]}]" if methods else "")

    for ax, drag in zip(axes, drags):
        rows = np.flatnonzero(ok & (table["drag"] == drag))
        for key in dict.fromkeys(key_of(i) for i in rows):
            sel = np.array([i for i in rows if key_of(i) == key])
            F, lo, hi = table["F_cr"][sel], table["F_cr_lo"][sel], table["F_cr_hi"][sel]
            slack = table["slack"][sel]
            if np.isnan(slack).all():
                ax.axhline(F[0], ls="--", color="0.4", label=f"{key}: {F[0]:.3g} N/m")
                continue
            order = np.argsort(slack)
            yerr = np.vstack([F - lo, hi - F])[:, order]
            ax.errorbar(slack[order], F[order], yerr=np.where(np.isfinite(yerr), yerr, 0),
                        marker="o", capsize=3, label=key)
        ax.set(title=f"drag: {drag}", xlabel="slack 1 - L_ee/L", ylabel="F_cr (N/m)")
        ax.legend(fontsize="small")
    return fig


def frequency_figure(table: dict):
    """Frequency against F on log-log axes per series, with the fitted slope b ± se over the
    periodic rows and a reference line of slope 5/6."""
    name = next((c for c in FREQ_COLUMNS if c in table), None)
    if name is None:
        raise KeyError(f"no frequency column (looked for {FREQ_COLUMNS})")
    fig, (ax,) = _figure()
    ok = _done(table) & np.isfinite(table[name]) & (table[name] > 0)
    periodic = ok & (table["quality"] == "periodic") if "quality" in table else ok
    keys = {i: f"{_series_key(table, i)}, {table['drag'][i]}"
               + (f", slack {table['slack'][i]:g}" if np.isfinite(table["slack"][i]) else "")
            for i in np.flatnonzero(ok)}
    for key in dict.fromkeys(keys.values()):
        sel = np.array([i for i, k in keys.items() if k == key])
        F, f = table["F"][sel], table[name][sel]
        label = key
        fit_rows = sel[periodic[sel]]
        try:
            a, b, se = fit_power_law(table["F"][fit_rows], table[name][fit_rows])
            grid = np.geomspace(F.min(), F.max(), 20)
            ax.plot(grid, np.exp(a) * grid**b, lw=1)
            label += f": b = {b:.3f} ± {se:.3f}"
        except ValueError:
            pass
        ax.loglog(F, f, "o", label=label)
    if ok.any():
        F, f = table["F"][ok], table[name][ok]
        F0, f0 = np.exp(np.mean(np.log(F))), np.exp(np.mean(np.log(f)))
        grid = np.geomspace(F.min(), F.max(), 20)
        ax.plot(grid, f0 * (grid / F0) ** REFERENCE_SLOPE, "k:", label="slope 5/6")
    ax.set(xscale="log", yscale="log", xlabel="F (N/m)", ylabel="frequency (Hz)")
    ax.legend(fontsize="small")
    return fig


def basestate_figure(table: dict, arrays: dict[str, dict]):
    """Base-state shapes (x, y per slack), tension along s, and E_B against slack."""
    fig, (shape, tension, energy) = _figure(3)
    for i in np.flatnonzero(_done(table)):
        a = arrays.get(table["run_id"][i], {})
        label = f"{_series_key(table, i)}, slack {table['slack'][i]:g}"
        if "x" in a and "y" in a:
            shape.plot(a["x"], a["y"], label=label)
        if "tension" in a:
            T = np.ravel(a["tension"])
            s = next((np.ravel(a[k]) for k in ("s_mid", "s") if k in a and np.size(a[k]) == len(T)),
                     np.linspace(0, 1, len(T)))
            tension.plot(s, T, label=label)
    shape.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="base-state shapes")
    tension.set(xlabel="s (m)" if any("s" in a for a in arrays.values()) else "s/L",
                ylabel="tension (N)", title="tension along the rod")
    ok = _done(table) & np.isfinite(table["E_B"]) if "E_B" in table else np.zeros(0, bool)
    for key in dict.fromkeys(_series_key(table, i) for i in np.flatnonzero(ok)):
        sel = np.array([i for i in np.flatnonzero(ok) if _series_key(table, i) == key])
        order = np.argsort(table["slack"][sel])
        energy.plot(table["slack"][sel][order], table["E_B"][sel][order], "o-", label=key)
    energy.set(xlabel="slack 1 - L_ee/L", ylabel="E_B (J)", title="bending energy")
    for ax in (shape, tension, energy):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize="small")
    return fig


def simulate_figure(traj: dict, title: str = ""):
    """Energies E_B, E_K, W_F, D and |balance residual| against t; point trajectories."""
    fig, (energy, residual, paths) = _figure(3)
    t = traj["t"]
    for name in ("E_B", "E_K", "W_F", "D"):
        if name in traj:
            energy.plot(t, traj[name], label=name)
    if all(k in traj for k in ("E_B", "E_K", "W_F", "D")):
        balance = traj["E_B"] + traj["E_K"] + traj["D"] - traj["W_F"] - traj.get("W_pert", 0.0)
        residual.semilogy(t, np.abs(balance - balance[0]) + np.finfo(float).tiny)
    if "points" in traj and np.ndim(traj["points"]) == 3:
        for k in range(traj["points"].shape[1]):
            paths.plot(traj["points"][:, k, 0], traj["points"][:, k, 1], lw=0.8, label=f"point {k}")
        paths.legend(fontsize="small")
    energy.set(xlabel="t (s)", ylabel="energy (J)", title=title or "energies")
    energy.legend(fontsize="small")
    residual.set(xlabel="t (s)", ylabel="|E_B + E_K + D - W_F - initial| (J)", title="energy balance")
    paths.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="point trajectories")
    return fig


def plot_results(path: str | Path, outdir: str | Path) -> list[Path]:
    """Write the figures the file's groups allow into ``outdir``; returns the PNG paths."""
    path, outdir = Path(path), Path(outdir)
    figures = []
    for study in store.studies_in(path):
        table, _ = store.read_table(path, study)
        if study == "critical" and "F_cr" in table:
            figures.append(("critical-Fcr-vs-slack", critical_figure(table)))
        elif study == "frequency" and any(c in table for c in FREQ_COLUMNS):
            figures.append(("frequency-vs-F", frequency_figure(table)))
        elif study == "basestate":
            arrays = {rid: store.read_arrays(path, study, rid) for rid in table["run_id"]}
            figures.append(("basestate", basestate_figure(table, arrays)))
        elif study == "simulate":
            flat = store.read_arrays(path, study)
            if "t" in flat:
                figures.append(("simulate", simulate_figure(flat)))
            for i, rid in enumerate(table["run_id"]):
                traj = store.read_arrays(path, study, rid)
                if "t" in traj:
                    figures.append((f"simulate-{rid}", simulate_figure(traj, _series_key(table, i))))
    if figures:
        outdir.mkdir(parents=True, exist_ok=True)
    from rodsweep import __version__  # noqa: PLC0415
    written = []
    for name, fig in figures:
        target = outdir / f"{name}.png"
        fig.savefig(target, dpi=120, metadata={"Software": f"rodsweep {__version__}"})
        written.append(target)
    return written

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


# ------------------------------------------------------------------ paper figures (docs/paper.md)

LINEAR_DRAG_SLOPE = 4.0 / 3.0


def _crossing_times(t, y):
    """Upward crossings of the mean of the last third of y (linear interpolation)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    d = y - y[2 * len(y) // 3:].mean()
    k = np.nonzero((d[:-1] < 0) & (d[1:] >= 0))[0]
    return t[k] - d[k] * (t[k + 1] - t[k]) / (d[k + 1] - d[k])


def last_periods(t, y, n: int = 1) -> tuple[float, float]:
    """(t_a, t_b) spanning the last ``n`` full periods of the oscillating signal y(t), from its
    upward mean crossings; the last third of the record when there are too few crossings."""
    tc = _crossing_times(t, y)
    if tc.size >= n + 1:
        return float(tc[-n - 1]), float(tc[-1])
    return float(t[2 * len(t) // 3]), float(t[-1])


def _signal(traj: dict) -> np.ndarray:
    """Transverse position of the material point s = 0.75 L (the frequency study's signal)."""
    if "points" in traj and np.ndim(traj["points"]) == 3:
        return traj["points"][:, -1, 1]
    y = traj["y"]
    return y[:, int(round(0.75 * (y.shape[1] - 1)))]


def period_shapes_figure(runs: list[tuple[str, dict]], n_snapshots: int = 8):
    """Fig. 2: centreline snapshots over the last full period of each run (colour = phase
    t/T in [0, 1)), equal aspect, one panel per run; material-point paths in grey."""
    from matplotlib import cm  # noqa: PLC0415
    from matplotlib.colors import Normalize  # noqa: PLC0415
    fig, axes = _figure(len(runs), width=4.2, height=4.0)
    norm = Normalize(0.0, 1.0)
    for ax, (label, traj) in zip(axes, runs):
        t = np.asarray(traj["t"])
        ta, tb = last_periods(t, _signal(traj), 1)
        period = tb - ta
        for phase in np.arange(n_snapshots) / n_snapshots:
            k = int(np.argmin(np.abs(t - (ta + phase * period))))
            ax.plot(traj["x"][k], traj["y"][k], color=cm.viridis(norm(phase)), lw=1.4)
        sel = (t >= ta) & (t <= tb)
        if "points" in traj and np.ndim(traj["points"]) == 3:
            for j in range(traj["points"].shape[1]):
                ax.plot(traj["points"][sel, j, 0], traj["points"][sel, j, 1], color="0.6", lw=0.7)
        ax.plot([0], [0], "ks", ms=5)
        ax.set(aspect="equal", xlabel="x (m)", ylabel="y (m)",
               title=f"{label}\nT = {period:.3g} s (f = {1 / period:.3g} Hz)")
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap="viridis"), ax=list(axes), label="phase t/T",
                 shrink=0.7)
    return fig


def energy_exchange_figure(traj: dict, title: str = "", n_periods: int = 3):
    """Fig. 4: E_B, E_K, W_F, D against t (whole run and the last ``n_periods`` periods, the
    works taken from the window start), and the paths of the tracked material points over the
    last ``n_periods`` periods with the shapes at the extrema of E_B in the last period
    (A, C, E: minima; B, D: maxima)."""
    fig, (whole, zoom, paths) = _figure(3, width=4.8, height=4.0)
    t = np.asarray(traj["t"])
    names = ("E_B", "E_K", "W_F", "D")
    for name in names:
        whole.plot(t, traj[name], label=name, lw=1)
    whole.set(xlabel="t (s)", ylabel="energy (J)", title=title or "energies")
    whole.legend(fontsize="small")
    ta, tb = last_periods(t, _signal(traj), n_periods)
    sel = (t >= ta) & (t <= tb)
    k0 = int(np.flatnonzero(sel)[0])
    for name in names:
        v = np.asarray(traj[name])
        shift = v[k0] if name in ("W_F", "D") else 0.0
        zoom.plot(t[sel], v[sel] - shift, label=name + (" - value at window start" if shift else ""))
    zoom.set(xlabel="t (s)", ylabel="energy (J)", title=f"last {n_periods} periods")
    zoom.legend(fontsize="x-small")
    # shapes at the extrema of E_B over the last period
    t1a, t1b = last_periods(t, _signal(traj), 1)
    one = np.flatnonzero((t >= t1a) & (t <= t1b))
    if "x" in traj and one.size > 4:
        eb = np.asarray(traj["E_B"])[one]
        ext = [i for i in range(1, len(eb) - 1)
               if (eb[i] - eb[i - 1]) * (eb[i + 1] - eb[i]) < 0]
        for n, i in enumerate(ext[:6]):
            k = one[i]
            paths.plot(traj["x"][k], traj["y"][k], color="0.75", lw=1)
            j = int(np.argmax(np.abs(traj["y"][k])))
            paths.annotate(f"{chr(65 + n)} ({'max' if eb[i] > eb[i - 1] else 'min'} E_B)",
                           (traj["x"][k][j], traj["y"][k][j]), fontsize="x-small", color="0.4")
    if "points" in traj and np.ndim(traj["points"]) == 3:
        for j in range(traj["points"].shape[1]):
            paths.plot(traj["points"][sel, j, 0], traj["points"][sel, j, 1], lw=1.2,
                       label=f"point {j}")
        paths.legend(fontsize="small")
    paths.set(aspect="equal", xlabel="x (m)", ylabel="y (m)",
              title="material-point paths (last periods)")
    return fig


def static_shapes_figure(table: dict, arrays: dict[str, dict]):
    """Fig. 3: static shapes for increasing F (colour = F) and their E_B and maximum
    deflection against F."""
    from matplotlib import cm  # noqa: PLC0415
    from matplotlib.colors import Normalize  # noqa: PLC0415
    fig, (shape, curve) = _figure(2, width=5.0, height=4.0)
    ok = np.flatnonzero(_done(table))
    F = table["F"][ok]
    norm = Normalize(float(F.min()), float(F.max()) if F.max() > F.min() else float(F.min()) + 1)
    for i in ok[np.argsort(F)]:
        a = arrays.get(table["run_id"][i], {})
        if "x" in a:
            shape.plot(a["x"], a["y"], color=cm.plasma(norm(table["F"][i])),
                       label=f"F = {table['F'][i]:g} N/m")
    shape.set(aspect="equal", xlabel="x (m)", ylabel="y (m)",
              title=f"{_series_key(table, ok[0])}, slack {table['slack'][ok[0]]:g}")
    shape.legend(fontsize="x-small")
    order = ok[np.argsort(F)]
    curve.plot(table["F"][order], table["E_B"][order], "o-", label="E_B (J)")
    if "max_deflection" in table:
        ax2 = curve.twinx()
        ax2.plot(table["F"][order], table["max_deflection"][order], "s--", color="C1")
        ax2.set_ylabel("max deflection (m)", color="C1")
    curve.set(xlabel="F (N/m)", ylabel="E_B (J)", title="bending energy and deflection")
    return fig


def base_shapes_figure(table: dict, arrays: dict[str, dict]):
    """Fig. 1: base shapes (top) and tension along s (bottom), one column per end condition;
    the dashed line is the unbuckled rod L_ee/L = 1."""
    bcs = list(dict.fromkeys(table["bc"][_done(table)]))
    fig, axes = _figure(len(bcs), 2, width=5.0, height=3.2)
    for c, bc in enumerate(bcs):
        shape, tension = axes[c], axes[len(bcs) + c]
        rows = [i for i in np.flatnonzero(_done(table)) if table["bc"][i] == bc]
        L = None
        for i in sorted(rows, key=lambda i: table["slack"][i]):
            a = arrays.get(table["run_id"][i], {})
            lab = f"L_ee/L = {1 - table['slack'][i]:.2f}"
            if "x" in a:
                shape.plot(a["x"], a["y"], label=lab)
                L = float(a["s"][-1]) if "s" in a else L
            if "tension" in a:
                T = np.ravel(a["tension"])
                s = a["s_mid"] if "s_mid" in a and np.size(a["s_mid"]) == T.size else np.linspace(0, 1, T.size)
                tension.plot(s, T, label=lab)
        if L:
            shape.plot([0, L], [0, 0], "k--", lw=0.8, label="L_ee/L = 1")
        shape.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title=f"{bc} base states")
        tension.legend(fontsize="x-small", ncols=2)
        tension.set(xlabel="s (m)", ylabel="tension f_3 (N)", title=f"{bc}: tension along the rod")
    return fig


def critical_energy_figure(table: dict):
    """Fig. 5b from a critical table: the base-state bending energy E_B0 against slack."""
    fig, (ax,) = _figure()
    ok = _done(table) & np.isfinite(table["E_B0"]) & np.isfinite(table["slack"])
    for key in dict.fromkeys(_series_key(table, i) for i in np.flatnonzero(ok)):
        sel = np.array([i for i in np.flatnonzero(ok) if _series_key(table, i) == key])
        slack, E = table["slack"][sel], table["E_B0"][sel]
        _, first = np.unique(slack, return_index=True)
        ax.plot(slack[first], E[first], "o-", label=key)
    ax.set(xlabel="slack 1 - L_ee/L", ylabel="E_B of the base state (J)", title="base-state bending energy")
    ax.legend(fontsize="small")
    return fig


def frequency_series(tables, min_amplitude: float = 0.01) -> dict[str, dict]:
    """Merge frequency tables into series keyed ``"bc, slack s"`` (the cantilever has none):
    each {F, f, quality, F_onset}: F_onset is the smallest F of the series whose row is
    periodic (an upper estimate of the onset on the F grid). Rows whose ``amplitude`` is not
    above ``min_amplitude`` (m) are marked ``at-rest`` whatever their quality (a rod at rest
    under an undamped linearization can ring at 1e-6 m and pass the periodicity test)."""
    name = None
    series: dict[str, dict] = {}
    for table in tables:
        name = next((c for c in FREQ_COLUMNS if c in table), None)
        if name is None:
            continue
        amp = np.asarray(table["amplitude"], float) if "amplitude" in table else None
        for i in np.flatnonzero(_done(table)):
            sl = table["slack"][i]
            at_rest = amp is not None and not amp[i] > min_amplitude
            key = table["bc"][i] + (f", slack {sl:g}" if np.isfinite(sl) else "")
            if table["direction"][i] == "away-from-fixed":
                key += " (F->P)"
            s = series.setdefault(key, {"F": [], "f": [], "quality": []})
            s["F"].append(float(table["F"][i]))
            s["f"].append(float(table[name][i]))
            s["quality"].append("at-rest" if at_rest else str(table["quality"][i]))
    for s in series.values():
        order = np.argsort(s["F"])
        for k in ("F", "f", "quality"):
            s[k] = np.asarray(s[k], dtype=object if k == "quality" else float)[order]
        per = s["quality"] == "periodic"
        s["F_onset"] = float(s["F"][per].min()) if per.any() else float("nan")
    return series


def frequency_fits(series: dict[str, dict], fit_factor: float = 3.0) -> dict[str, dict]:
    """Per series: the power-law fit log f = a + b log F over the periodic rows with
    F >= fit_factor * F_onset (``rodsweep.observables.power_law_fit`` when it exists)."""
    fits = {}
    for key, s in series.items():
        per = (s["quality"] == "periodic") & np.isfinite(s["f"])
        sel = per & (s["F"] >= fit_factor * s["F_onset"])
        try:
            a, b, se = fit_power_law(s["F"][sel], s["f"][sel])
        except ValueError:
            continue
        fits[key] = {"a": a, "b": b, "se": se, "n": int(sel.sum()), "F_min": float(s["F"][sel].min()),
                     "F_max": float(s["F"][sel].max())}
    return fits


def paper_frequency_figure(tables, fit_factor: float = 3.0):
    """Fig. 6: frequency against F on log-log axes for every series of the given frequency
    tables (periodic rows filled, other rows at their zero-crossing-free positions omitted),
    the fitted slopes over F >= fit_factor * F_onset, and reference slopes 5/6 and 4/3."""
    series = frequency_series(tables)
    fits = frequency_fits(series, fit_factor)
    fig, (ax, rel) = _figure(2, width=5.4, height=4.4)
    for n, (key, s) in enumerate(series.items()):
        per = (s["quality"] == "periodic") & np.isfinite(s["f"])
        c = f"C{n % 10}"
        lab = key
        if key in fits:
            ft = fits[key]
            grid = np.geomspace(ft["F_min"], ft["F_max"], 10)
            ax.plot(grid, np.exp(ft["a"]) * grid ** ft["b"], color=c, lw=0.8)
            lab += f": b = {ft['b']:.3f} ± {ft['se']:.3f}"
        ax.plot(s["F"][per], s["f"][per], "o-", color=c, ms=3.5, lw=0.6, label=lab)
        rel.plot(s["F"][per], s["f"][per] / s["F"][per] ** REFERENCE_SLOPE, "o-", color=c, ms=3, lw=0.6,
                 label=key)
    allF = np.concatenate([s["F"] for s in series.values()]) if series else np.array([1.0, 10.0])
    allf = np.concatenate([s["f"] for s in series.values()]) if series else np.array([1.0, 10.0])
    ok = np.isfinite(allf) & (allf > 0)
    if ok.any():
        F0, f0 = float(np.max(allF[ok])), float(np.nanmedian(allf[ok][allF[ok] == np.max(allF[ok])]))
        grid = np.geomspace(np.min(allF[ok]), F0, 20)
        ax.plot(grid, f0 * (grid / F0) ** REFERENCE_SLOPE, "k--", lw=1.2, label="slope 5/6")
        ax.plot(grid, f0 * (grid / F0) ** LINEAR_DRAG_SLOPE, "k:", lw=1.0, label="slope 4/3 (linear drag)")
    ax.set(xscale="log", yscale="log", xlabel="F (N/m)", ylabel="frequency (Hz)",
           title=f"Fig. 6: [M] drag; fits over F >= {fit_factor:g} F_onset")
    ax.legend(fontsize="xx-small")
    rel.set(xscale="log", xlabel="F (N/m)", ylabel="f / F^(5/6)", title="compensated by F^(5/6)")
    rel.legend(fontsize="xx-small")
    return fig


def _read_runs(path, study="simulate"):
    table, _ = store.read_table(path, study)
    runs = []
    flat = store.read_arrays(path, study)
    if "t" in flat:
        runs.append((_series_key(table, 0), flat))
    for i, rid in enumerate(table["run_id"]):
        traj = store.read_arrays(path, study, rid)
        if "t" in traj:
            label = _series_key(table, i)
            if np.isfinite(table["slack"][i]):
                label += f", slack {table['slack'][i]:g}"
            runs.append((label + f", F = {table['F'][i]:g} N/m", traj))
    return table, runs


def _paper_ok(make) -> bool:
    try:
        make()
        return True
    except (ValueError, KeyError, IndexError):
        return False


def _oscillates(traj: dict) -> bool:
    """True when the s = 0.75 L signal of a run has at least 3 full periods of visible size."""
    try:
        y = _signal(traj)
    except (KeyError, IndexError, TypeError):
        return False
    tail = np.asarray(y)[len(y) // 2:]
    return bool(np.ptp(tail) > 1e-3 and _crossing_times(traj["t"], y).size >= 4)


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
        elif study == "frequency" and any(c in table for c in FREQ_COLUMNS):
            figures.append(("frequency-vs-F", frequency_figure(table)))
            if _paper_ok(lambda: paper_frequency_figure([table])):
                figures.append(("frequency-paper", paper_frequency_figure([table])))
        elif study == "basestate":
            arrays = arrays_by_run(path, study, table)
            figures.append(("basestate", basestate_figure(table, arrays)))
            done = _done(table)
            if "F" in table and len(set(np.asarray(table["F"], float)[done])) > 1 \
                    and len(set(table["bc"][done])) == 1:
                figures.append(("static-shapes-vs-F", static_shapes_figure(table, arrays)))
        elif study == "simulate":
            flat = store.read_arrays(path, study)
            if "t" in flat:
                figures.append(("simulate", simulate_figure(flat)))
            for i, rid in enumerate(table["run_id"]):
                traj = store.read_arrays(path, study, rid)
                if "t" in traj:
                    figures.append((f"simulate-{rid}", simulate_figure(traj, _series_key(table, i))))
            _, runs = _read_runs(path, study)
            runs = [r for r in runs if _oscillates(r[1])]
            if runs and all(k in runs[0][1] for k in ("x", "y")):
                figures.append(("shapes-over-period", period_shapes_figure(runs)))
                for n, (label, traj) in enumerate(runs):
                    if all(k in traj for k in ("E_B", "E_K", "W_F", "D", "points")):
                        suffix = "" if len(runs) == 1 else f"-{n}"
                        figures.append((f"energy-exchange{suffix}", energy_exchange_figure(traj, label)))
    return save_figures(figures, outdir, dpi=120)


def save_figures(figures: list[tuple[str, object]], outdir: str | Path, dpi: int = 120) -> list[Path]:
    """Write (name, Figure) pairs as ``outdir/name.png`` stamped with the rodsweep version;
    returns the paths (the directory is created only when there is something to write)."""
    from rodsweep import __version__  # noqa: PLC0415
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

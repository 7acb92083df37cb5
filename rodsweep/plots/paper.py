"""The seed paper's figures (docs/paper.md): Fig. 1-4 from single files, Fig. 5 from the
critical and basestate studies, Fig. 6 from several frequency sweeps, and the driver
:func:`paper_figures` that ``scripts/reproduce_paper.sh`` calls.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodsweep import observables as obs
from rodsweep import store
from rodsweep.plots.common import (LINEAR_DRAG_SLOPE, REFERENCE_SLOPE, arrays_by_run,
                                   crossings_of_tail, done, figure, fit_power_law, n_elements,
                                   read_runs, save_figures, series_key, signal, read_tables)


def period_shapes_figure(runs: list[tuple[str, dict]], n_snapshots: int = 8):
    """Fig. 2: centreline snapshots over the last full period of each run (colour = phase
    t/T in [0, 1)), equal aspect, one panel per run; material-point paths in grey."""
    from matplotlib import cm  # noqa: PLC0415
    from matplotlib.colors import Normalize  # noqa: PLC0415
    fig, axes = figure(len(runs), width=4.2, height=4.0)
    norm = Normalize(0.0, 1.0)
    for ax, (label, traj) in zip(axes, runs):
        t = np.asarray(traj["t"])
        ta, tb = obs.last_periods(t, signal(traj), 1)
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
    fig, (whole, zoom, paths) = figure(3, width=4.8, height=4.0)
    t = np.asarray(traj["t"])
    names = ("E_B", "E_K", "W_F", "D")
    for name in names:
        whole.plot(t, traj[name], label=name, lw=1)
    whole.set(xlabel="t (s)", ylabel="energy (J)", title=title or "energies")
    whole.legend(fontsize="small")
    ta, tb = obs.last_periods(t, signal(traj), n_periods)
    sel = (t >= ta) & (t <= tb)
    k0 = int(np.flatnonzero(sel)[0])
    for name in names:
        v = np.asarray(traj[name])
        shift = v[k0] if name in ("W_F", "D") else 0.0
        zoom.plot(t[sel], v[sel] - shift, label=name + (" - value at window start" if shift else ""))
    zoom.set(xlabel="t (s)", ylabel="energy (J)", title=f"last {n_periods} periods")
    zoom.legend(fontsize="x-small")
    # shapes at the extrema of E_B over the last period
    t1a, t1b = obs.last_periods(t, signal(traj), 1)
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
    fig, (shape, curve) = figure(2, width=5.0, height=4.0)
    ok = np.flatnonzero(done(table))
    F = table["F"][ok]
    norm = Normalize(float(F.min()), float(F.max()) if F.max() > F.min() else float(F.min()) + 1)
    for i in ok[np.argsort(F)]:
        a = arrays.get(table["run_id"][i], {})
        if "x" in a:
            shape.plot(a["x"], a["y"], color=cm.plasma(norm(table["F"][i])),
                       label=f"F = {table['F'][i]:g} N/m")
    shape.set(aspect="equal", xlabel="x (m)", ylabel="y (m)",
              title=f"{series_key(table, ok[0])}, slack {table['slack'][ok[0]]:g}")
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
    bcs = list(dict.fromkeys(table["bc"][done(table)]))
    fig, axes = figure(len(bcs), 2, width=5.0, height=3.2)
    for c, bc in enumerate(bcs):
        shape, tension = axes[c], axes[len(bcs) + c]
        rows = [i for i in np.flatnonzero(done(table)) if table["bc"][i] == bc]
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
    fig, (ax,) = figure()
    ok = done(table) & np.isfinite(table["E_B0"]) & np.isfinite(table["slack"])
    for key in dict.fromkeys(series_key(table, i) for i in np.flatnonzero(ok)):
        sel = np.array([i for i in np.flatnonzero(ok) if series_key(table, i) == key])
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
        name = "frequency_hz" if "frequency_hz" in table else None
        if name is None:
            continue
        amp = np.asarray(table["amplitude"], float) if "amplitude" in table else None
        for i in np.flatnonzero(done(table)):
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
    fig, (ax, rel) = figure(2, width=5.4, height=4.4)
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


def _paper_ok(make) -> bool:
    try:
        make()
        return True
    except (ValueError, KeyError, IndexError):
        return False


def _oscillates(traj: dict) -> bool:
    """True when the s = 0.75 L signal of a run has at least 3 full periods of visible size."""
    try:
        y = signal(traj)
    except (KeyError, IndexError, TypeError):
        return False
    tail = np.asarray(y)[len(y) // 2:]
    return bool(np.ptp(tail) > 1e-3 and crossings_of_tail(traj["t"], y).size >= 4)


def paper_critical_figure(critical_paths, basestate_paths=()):
    """Fig. 5a/5b from several files: (a) F_cr against slack per end condition: lines for the
    linear method, open markers with bracket error bars for bisection, per drag law and
    n_elements (from the file's resolved settings); cantilever levels dashed; (b) E_B of the
    base state against slack (basestate files, and E_B0 of the critical files)."""
    fig, (a, b) = figure(2, width=6.4, height=4.6)
    markers = {"morrison": "o", "stokes": "s", "none": "^"}
    colors = {"FF": "C0", "PF": "C1", "cantilever": "k"}
    seen_cant = set()
    cant_text: list[str] = []
    for path, table in read_tables(critical_paths, "critical"):
        N = n_elements(path)
        ok = np.flatnonzero(done(table) & np.isfinite(table["F_cr"]))
        groups = dict.fromkeys((table["bc"][i], table["direction"][i], table["drag"][i], table["method"][i])
                               for i in ok)
        for bc, direction, drag, method in groups:
            sel = np.array([i for i in ok if (table["bc"][i], table["direction"][i], table["drag"][i],
                                              table["method"][i]) == (bc, direction, drag, method)])
            lab = f"{bc}{' ' + direction if direction and bc == 'PF' else ''}, [{drag}], {method}, N={N}"
            if bc == "cantilever":
                key = (drag, method)
                if key not in seen_cant:
                    seen_cant.add(key)
                    a.axhline(table["F_cr"][sel][0], color="0.5", ls="--" if method == "linear" else ":",
                              lw=0.8)
                    cant_text.append(f"[{drag}] {method}: {table['F_cr'][sel][0]:.3g}")
                continue
            sl = table["slack"][sel]
            order = np.argsort(sl)
            F = table["F_cr"][sel][order]
            c = colors.get(bc, "C2") if direction != "away-from-fixed" else "C3"
            if method == "linear":
                a.plot(sl[order], F, "-" if N == 50 else ":", color=c, marker=markers.get(drag, "x"),
                       ms=3 if drag == "morrison" and N == 50 else 5, mfc="none" if N != 50 else c,
                       lw=1.2 if N == 50 else 0.8, label=lab)
            else:
                lo, hi = table["F_cr_lo"][sel][order], table["F_cr_hi"][sel][order]
                yerr = np.vstack([F - lo, hi - F])
                a.errorbar(sl[order], F, yerr=np.where(np.isfinite(yerr), yerr, 0), ls="none",
                           marker=markers.get(drag, "x"), mfc="none", ms=8 if N == 50 else 11,
                           color=c, capsize=2, label=lab)
    if cant_text:
        a.text(0.98, 0.04, "cantilever (dashed/dotted levels), N/m:\n" + "\n".join(cant_text),
               transform=a.transAxes, ha="right", va="bottom", fontsize="xx-small", color="0.3",
               bbox={"fc": "white", "ec": "0.8"})
    a.set(xlabel="slack 1 - L_ee/L", ylabel="F_cr (N/m)", title="(a) critical follower force")
    a.legend(fontsize="xx-small", ncols=1, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    for path, table in read_tables(basestate_paths, "basestate"):
        N = n_elements(path)
        ok = np.flatnonzero(done(table) & np.isfinite(table["E_B"]))
        for bc in dict.fromkeys(table["bc"][ok]):
            sel = np.array([i for i in ok if table["bc"][i] == bc])
            order = np.argsort(table["slack"][sel])
            b.plot(table["slack"][sel][order], table["E_B"][sel][order], "o-", color=colors.get(bc),
                   label=f"{bc}, basestate N={N}")
    for path, table in read_tables(critical_paths, "critical"):
        N = n_elements(path)
        ok = np.flatnonzero(done(table) & np.isfinite(table["E_B0"]) & np.isfinite(table["slack"])
                            & (table["drag"] == "morrison") & (table["direction"] != "away-from-fixed"))
        if not ok.size or N == 100:
            continue
        for bc in dict.fromkeys(table["bc"][ok]):
            sel = np.array([i for i in ok if table["bc"][i] == bc])
            sl, first = np.unique(table["slack"][sel], return_index=True)
            b.plot(sl, table["E_B0"][sel][first], "x", color=colors.get(bc), ms=7,
                   label=f"{bc}, E_B0 of {path.stem} (N={N})")
    b.set(xlabel="slack 1 - L_ee/L", ylabel="E_B (J)", title="(b) base-state bending energy")
    if b.get_legend_handles_labels()[0]:
        b.legend(fontsize="x-small")
    return fig


def settling_figure(runs: list[tuple[str, dict]]):
    """Transverse position of s = 0.75 L against t per run (does the motion die out?) and the
    last shape of each run (equal aspect)."""
    fig, (sig, shape) = figure(2, width=5.4, height=4.0)
    for n, (label, traj) in enumerate(runs):
        sig.plot(traj["t"], signal(traj), lw=0.8, color=f"C{n}", label=label)
        if "x" in traj:
            shape.plot(traj["x"][-1], traj["y"][-1], color=f"C{n}", label=f"{label}, t = {traj['t'][-1]:g} s")
            shape.plot(traj["x"][0], traj["y"][0], color=f"C{n}", ls=":", lw=0.8)
    sig.set(xlabel="t (s)", ylabel="y(s = 0.75 L) (m)", title="signal")
    sig.legend(fontsize="x-small")
    shape.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title="last shapes (dotted: start)")
    shape.legend(fontsize="x-small")
    return fig


def paper_figures(results_dir: str | Path, outdir: str | Path) -> list[Path]:
    """The paper's figures fig1 .. fig6 (docs/paper.md) from the HDF5 files that
    ``scripts/reproduce_paper.sh`` writes into ``results_dir`` (fig1.h5, fig2.h5, ...). Figures
    whose files are missing are skipped. Returns the PNG paths."""
    rd, outdir = Path(results_dir), Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    figs = []
    if (rd / "fig1.h5").exists():
        table, _ = store.read_table(rd / "fig1.h5", "basestate")
        arrays = arrays_by_run(rd / "fig1.h5", "basestate", table)
        figs.append(("fig1", base_shapes_figure(table, arrays)))
    if (rd / "fig2.h5").exists():
        _, runs = read_runs(rd / "fig2.h5")
        figs.append(("fig2", period_shapes_figure(runs)))
    if (rd / "fig3.h5").exists():
        table, _ = store.read_table(rd / "fig3.h5", "basestate")
        arrays = arrays_by_run(rd / "fig3.h5", "basestate", table)
        figs.append(("fig3", static_shapes_figure(table, arrays)))
    if (rd / "fig4.h5").exists():
        _, runs = read_runs(rd / "fig4.h5")
        if runs:
            figs.append(("fig4", energy_exchange_figure(runs[0][1], runs[0][0])))
    if (rd / "fig3-reverse-sim.h5").exists():
        _, runs = read_runs(rd / "fig3-reverse-sim.h5")
        if runs:
            figs.append(("fig3-reverse-sim", settling_figure(runs)))
    crit = [rd / f"{n}.h5" for n in ("fig5a", "fig5a-drag", "fig5a-cantilever", "fig5a-reverse",
                                     "fig5a-n25", "fig5a-n100") if (rd / f"{n}.h5").exists()]
    if crit:
        figs.append(("fig5", paper_critical_figure(crit, [rd / "fig5b.h5"])))
    freq = [rd / f"{n}.h5" for n in ("fig6", "fig6-high", "fig6-cantilever") if (rd / f"{n}.h5").exists()]
    if freq:
        figs.append(("fig6", paper_frequency_figure([t for _, t in read_tables(freq, "frequency")])))
    if (rd / "fig6-onset.h5").exists():
        onset = [t for _, t in read_tables([rd / "fig6-onset.h5"], "frequency")]
        figs.append(("fig6-onset", onset_frequency_figure(onset[0])))
    return save_figures(figs, outdir, dpi=110)


def onset_frequency_figure(table: dict):
    """Frequency (FFT where periodic, else 1 / zero-crossing period) against F near onset, per
    series; the not-periodic rows are marked with open symbols."""
    fig, (ax,) = figure()
    name = "frequency_hz"
    ok = np.flatnonzero(done(table))
    for n, key in enumerate(dict.fromkeys(series_key(table, i) for i in ok)):
        sel = np.array([i for i in ok if series_key(table, i) == key])
        sel = sel[np.argsort(table["F"][sel])]
        f = np.where(table["quality"][sel] == "periodic", table[name][sel], 1.0 / table["period_zc"][sel])
        per = (table["quality"][sel] == "periodic") & (table["amplitude"][sel] > 0.01)
        f = np.where(table["amplitude"][sel] > 0.01, f, 0.0)
        ax.plot(table["F"][sel][per], f[per], "o-", color=f"C{n}", label=f"{key} (periodic)")
        ax.plot(table["F"][sel][~per], f[~per], "o", mfc="none", color=f"C{n}", label=f"{key} (other)")
    ax.set(xlabel="F (N/m)", ylabel="frequency (Hz)",
           title="frequency near onset (0 = at rest: amplitude < 1 cm)")
    ax.legend(fontsize="x-small")
    return fig

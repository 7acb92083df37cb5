"""The seed paper's figures (docs/paper.md): Fig. 1-4 from single files, Fig. 5 from the
critical and basestate studies, Fig. 6 from several frequency sweeps, and the driver
:func:`paper_figures` that ``scripts/reproduce_paper.sh`` calls.

As in :mod:`rodsweep.plots.studies`: legends beside or below the axes, one colour per series
(its fit line in the same colour, the fit range in the legend), labelled log decades.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodsweep import observables as obs
from rodsweep import store
from rodsweep.plots.common import (ENERGY_COLORS, ENERGY_NAMES, LINEAR_DRAG_SLOPE, MARKERS,
                                   REFERENCE_SLOPE, arrays_by_run, colors, crossings_of_tail, done,
                                   draw_fit, figure, fit_label, fit_power_law, legend_below,
                                   legend_right, log_ticks, n_elements, read_runs, read_tables,
                                   s_points, save_figures, series_key, shades, signal)
from rodsweep.plots.studies import draw_points


def period_shapes_figure(runs: list[tuple[str, dict]], n_snapshots: int = 8):
    """Fig. 2: centreline snapshots over the last full period of each run (colour = phase
    t/T in [0, 1)), equal aspect, one panel per run; material-point paths in grey."""
    from matplotlib import cm  # noqa: PLC0415 - lazy, see common.figure
    from matplotlib.colors import Normalize  # noqa: PLC0415 - lazy, see common.figure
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
               title=f"{label.replace(', slack', chr(10) + 'slack')}\nT = {period:.3g} s (f = {1 / period:.3g} Hz)")
        ax.title.set_fontsize("medium")
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap="viridis"), ax=list(axes),
                 label="phase t/T in the last period", shrink=0.7)
    fig.suptitle("centreline over the last full period; grey: paths of the tracked material "
                 "points; square: clamped end", fontsize="small", color="0.3")
    return fig


def _extrema(v: np.ndarray, min_swing: float = 0.1) -> list[int]:
    """Indices of the local extrema of v (sign changes of its increments), without the small
    wiggles: adjacent extrema closer than ``min_swing`` of the range of v are dropped in pairs."""
    d = np.diff(v)
    ext = [i for i in range(1, len(v) - 1) if d[i - 1] * d[i] < 0]
    tol = min_swing * float(np.ptp(v))
    changed = True
    while changed and len(ext) > 1:
        changed = False
        for n in range(len(ext) - 1):
            if abs(v[ext[n + 1]] - v[ext[n]]) < tol:
                del ext[n:n + 2]
                changed = True
                break
    return ext


def energy_exchange_figure(traj: dict, title: str = "", n_periods: int = 3,
                           points: list[float] | None = None):
    """Fig. 4: (a) work of the follower force W_F and drag dissipation D over the whole run;
    (b) the stored energies E_B and E_K over the last ``n_periods`` periods on their own axis,
    with the extrema of E_B in the last period marked A, B, ... (minima and maxima); (c) the
    increments of W_F and D over the same window; (d) the paths of the tracked material points
    (labelled s/L from ``points``) over those periods and the shapes at the marked instants."""
    fig, (whole, stored, works, paths) = figure(2, 2, width=5.6, height=3.5)
    t = np.asarray(traj["t"])
    for name in ("W_F", "D"):
        whole.plot(t, traj[name], color=ENERGY_COLORS[name], lw=1.1, label=ENERGY_NAMES[name])
    whole.set(xlabel="t (s)", ylabel="energy (J)", title="(a) energy in and out, whole run")
    legend_right(whole)
    ta, tb = obs.last_periods(t, signal(traj), n_periods)
    sel = (t >= ta) & (t <= tb)
    k0 = int(np.flatnonzero(sel)[0])
    for name in ("E_B", "E_K"):
        stored.plot(t[sel], np.asarray(traj[name])[sel], color=ENERGY_COLORS[name], lw=1.3,
                    label=ENERGY_NAMES[name])
    stored.set(xlabel="t (s)", ylabel="energy (J)", title=f"(b) stored energy, last {n_periods} periods")
    for name in ("W_F", "D"):
        v = np.asarray(traj[name])
        works.plot(t[sel], v[sel] - v[k0], color=ENERGY_COLORS[name], lw=1.3,
                   label=f"{name}(t) - {name}(t = {t[k0]:.3g} s)")
    works.set(xlabel="t (s)", ylabel="energy (J)", title=f"(c) work done, last {n_periods} periods")
    legend_right(works)
    # shapes at the extrema of E_B over the last period, marked in (b) and drawn in (d)
    t1a, t1b = obs.last_periods(t, signal(traj), 1)
    one = np.flatnonzero((t >= t1a) & (t <= t1b))
    kinds = {"min": [], "max": []}
    if "x" in traj and one.size > 4:
        eb = np.asarray(traj["E_B"])[one]
        for n, i in enumerate(_extrema(eb)[:6]):
            k, letter = one[i], chr(65 + n)
            kinds["max" if eb[i] > eb[i - 1] else "min"].append(letter)
            paths.plot(traj["x"][k], traj["y"][k], color="0.78", lw=1.0,
                       label="shapes at the marked instants" if n == 0 else "_nolegend_")
            j = int(np.argmax(np.abs(traj["y"][k])))
            paths.annotate(letter, (traj["x"][k][j], traj["y"][k][j]), fontsize="small", color="0.3",
                           ha="center", va="bottom" if traj["y"][k][j] >= 0 else "top")
            stored.axvline(t[k], color="0.8", lw=0.8, zorder=0)
            stored.annotate(letter, (t[k], 1.0), xycoords=("data", "axes fraction"),
                            fontsize="small", color="0.3", ha="center", va="bottom")
        stored.set_title(stored.get_title(), pad=14)
    if kinds["min"] or kinds["max"]:
        stored.plot([], [], color="0.8", lw=0.8,
                    label=f"E_B min: {', '.join(kinds['min']) or '-'}; max: {', '.join(kinds['max']) or '-'}")
    legend_right(stored)
    draw_points(paths, traj, points, sel=sel, lw=1.2)
    paths.plot([0], [0], "ks", ms=4, label="clamped end")
    paths.set(aspect="equal", xlabel="x (m)", ylabel="y (m)",
              title="(d) material-point paths, last periods")
    legend_right(paths)
    if title:
        fig.suptitle(title)
    return fig


def static_shapes_figure(table: dict, arrays: dict[str, dict]):
    """Fig. 3: static shapes for increasing F (colour = F, dark to light) and their E_B and
    maximum deflection against F (E_B left axis, deflection right axis)."""
    from matplotlib import cm  # noqa: PLC0415 - lazy, see common.figure
    from matplotlib.colors import Normalize  # noqa: PLC0415 - lazy, see common.figure
    fig, (shape, curve) = figure(2, width=5.0, height=4.0)
    ok = np.flatnonzero(done(table))
    F = table["F"][ok]
    norm = Normalize(float(F.min()), float(F.max()) if F.max() > F.min() else float(F.min()) + 1)
    for i in ok[np.argsort(F)]:
        a = arrays.get(table["run_id"][i], {})
        if "x" in a:
            shape.plot(a["x"], a["y"], color=cm.plasma(0.85 * norm(table["F"][i])),
                       label=f"F = {table['F'][i]:g} N/m")
    shape.set(aspect="equal", xlabel="x (m)", ylabel="y (m)",
              title=f"{series_key(table, ok[0])}, slack {table['slack'][ok[0]]:g}")
    legend_right(shape, fontsize="x-small")
    order = ok[np.argsort(F)]
    curve.plot(table["F"][order], table["E_B"][order], "o-", color="C0")
    curve.set_ylabel("E_B (J), circles", color="C0")
    if "max_deflection" in table:
        ax2 = curve.twinx()
        ax2.plot(table["F"][order], table["max_deflection"][order], "s--", color="C1")
        ax2.set_ylabel("max deflection (m), squares", color="C1")
    curve.set(xlabel="F (N/m)", title="bending energy and deflection")
    return fig


def base_shapes_figure(table: dict, arrays: dict[str, dict]):
    """Fig. 1: base shapes (top) and tension along s (bottom), one column per end condition,
    one colour per L_ee/L (the same in every panel, legend below); the dashed line is the
    unbuckled rod L_ee/L = 1."""
    bcs = list(dict.fromkeys(table["bc"][done(table)]))
    fig, axes = figure(len(bcs), 2, width=5.0, height=3.2)
    slacks = sorted(set(np.asarray(table["slack"], float)[done(table)]))
    color = dict(zip(slacks, colors(len(slacks))))
    for c, bc in enumerate(bcs):
        shape, tension = axes[c], axes[len(bcs) + c]
        rows = [i for i in np.flatnonzero(done(table)) if table["bc"][i] == bc]
        L = None
        for i in sorted(rows, key=lambda i: table["slack"][i]):
            a = arrays.get(table["run_id"][i], {})
            lab = f"L_ee/L = {1 - table['slack'][i]:.2f}"
            col = color[float(table["slack"][i])]
            if "x" in a:
                shape.plot(a["x"], a["y"], color=col, label=lab)
                L = float(a["s"][-1]) if "s" in a else L
            if "tension" in a:
                T = np.ravel(a["tension"])
                s = a["s_mid"] if "s_mid" in a and np.size(a["s_mid"]) == T.size else None
                tension.plot(np.linspace(0, 1, T.size) if s is None else s, T, color=col, label=lab)
        if L:
            shape.plot([0, L], [0, 0], "k--", lw=0.8, label="L_ee/L = 1")
        shape.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title=f"{bc} base states")
        tension.set(xlabel="s (m)", ylabel="tension f_3 (N)", title=f"{bc}: tension along the rod")
    legend_below(fig, ncols=min(len(slacks) + 1, 6))
    return fig


def critical_energy_figure(table: dict):
    """Fig. 5b from a critical table: the base-state bending energy E_B0 against slack."""
    fig, (ax,) = figure(width=6.4)
    ok = done(table) & np.isfinite(table["E_B0"]) & np.isfinite(table["slack"])
    keys = list(dict.fromkeys(series_key(table, i) for i in np.flatnonzero(ok)))
    for key, c in zip(keys, colors(len(keys))):
        sel = np.array([i for i in np.flatnonzero(ok) if series_key(table, i) == key])
        slack, E = table["slack"][sel], table["E_B0"][sel]
        _, first = np.unique(slack, return_index=True)
        ax.plot(slack[first], E[first], "o-", color=c, label=key)
    ax.set(xlabel="slack 1 - L_ee/L", ylabel="E_B of the base state (J)", title="base-state bending energy")
    legend_right(ax)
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
    tables (filled: periodic rows; open: done rows that are not periodic, rows at rest left
    out), the power-law fit over the periodic rows with F >= fit_factor * F_onset dashed in the
    series' colour over exactly that range (b ± se, range and count in the legend; a series
    with fewer than 3 such rows says so), reference slopes 5/6 and 4/3; right: f / F^(5/6)."""
    series = frequency_series(tables)
    fits = frequency_fits(series, fit_factor)
    fig, (ax, rel) = figure(2, width=5.0, height=4.2)
    handles, labels = [], []
    any_open = False
    for (key, s), c in zip(series.items(), colors(len(series))):
        per = (s["quality"] == "periodic") & np.isfinite(s["f"])
        other = (s["quality"] != "periodic") & (s["quality"] != "at-rest") & np.isfinite(s["f"]) & (s["f"] > 0)
        m = MARKERS[len(handles) % len(MARKERS)]
        h = ax.plot(s["F"][per], s["f"][per], m, color=c, ms=5, alpha=0.85)[0]
        rel.plot(s["F"][per], s["f"][per] / s["F"][per] ** REFERENCE_SLOPE, m, color=c, ms=5, alpha=0.85)
        if other.any():
            any_open = True
            h_open = ax.plot(s["F"][other], s["f"][other], m, mfc="none", color=c, ms=5)[0]
            h = h if per.any() else h_open
            rel.plot(s["F"][other], s["f"][other] / s["F"][other] ** REFERENCE_SLOPE, m, mfc="none",
                     color=c, ms=5)
        if key in fits:
            ft = fits[key]
            F_fit = np.array([ft["F_min"], ft["F_max"]])
            handles.append((h, draw_fit(ax, F_fit, ft["a"], ft["b"], c)))
            draw_fit(rel, F_fit, ft["a"], ft["b"], c, compensate=REFERENCE_SLOPE)
            labels.append(f"{key}: " + fit_label(ft["b"], ft["se"], ft["F_min"], ft["F_max"], ft["n"]))
        else:
            handles.append(h)
            labels.append(f"{key}: no fit (fewer than 3 periodic rows at F >= {fit_factor:g} F_onset)")
    allF = np.concatenate([s["F"] for s in series.values()]) if series else np.array([1.0, 10.0])
    allf = np.concatenate([s["f"] for s in series.values()]) if series else np.array([1.0, 10.0])
    ok = np.isfinite(allf) & (allf > 0)
    if ok.any() and np.ptp(allF[ok]) > 0:
        F0, f0 = float(np.max(allF[ok])), float(np.nanmedian(allf[ok][allF[ok] == np.max(allF[ok])]))
        grid = np.geomspace(np.min(allF[ok]), F0, 20)
        handles.append(ax.plot(grid, f0 * (grid / F0) ** REFERENCE_SLOPE, "k:", lw=1.2)[0])
        labels.append("slope 5/6 (Morrison drag)")
        handles.append(ax.plot(grid, f0 * (grid / F0) ** LINEAR_DRAG_SLOPE, color="0.55", ls="-.", lw=1.0)[0])
        labels.append("slope 4/3 (linear drag)")
    if any_open:
        handles.append(ax.plot([], [], "o", mfc="none", color="0.4")[0])
        labels.append("open: not periodic (not fitted)")
    drags = sorted({str(d) for t in tables if "drag" in t for d in t["drag"]})
    ax.set(xscale="log", yscale="log", xlabel="F (N/m)", ylabel="frequency (Hz)",
           title=f"Fig. 6: flapping frequency ({', '.join(drags) or 'drag'})")
    rel.set(xscale="log", xlabel="F (N/m)", ylabel="f / F^(5/6)", title="compensated by F^(5/6)")
    log_ticks(ax)
    log_ticks(rel, "x")
    rule = f"F >= {fit_factor:g} F_onset (F_onset = smallest periodic F of the series)"
    legend_below(fig, handles, labels, ncols=1 if len(series) > 1 else 2,
                 title=f"dashed: fits over the periodic rows with {rule}" if fits
                 else f"no fits: no series has 3 periodic rows with {rule}")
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
    n_elements (from the file's resolved settings); one colour family per end condition (FF
    blue, PF orange, PF away from the fixed end red), one shade per series; cantilever levels
    grey, dashed (linear) or dotted (bisection), in the legend; (b) E_B of the base state
    against slack (basestate files, and E_B0 of the critical files)."""
    fig, (a, b) = figure(2, width=5.6, height=4.6)
    markers = {"morrison": "o", "stokes": "s", "none": "^"}
    families = {"FF": "Blues", "PF": "Oranges", "PF away": "Reds", "cantilever": "Greys"}
    groups = []     # (family, label, path table, rows, bc, direction, drag, method, N)
    for path, table in read_tables(critical_paths, "critical"):
        N = n_elements(path)
        ok = np.flatnonzero(done(table) & np.isfinite(table["F_cr"]))
        keys = dict.fromkeys((table["bc"][i], table["direction"][i], table["drag"][i], table["method"][i])
                             for i in ok)
        for bc, direction, drag, method in keys:
            sel = np.array([i for i in ok if (table["bc"][i], table["direction"][i], table["drag"][i],
                                              table["method"][i]) == (bc, direction, drag, method)])
            fam = "PF away" if bc == "PF" and direction == "away-from-fixed" else bc
            lab = f"{bc}{' ' + direction if direction and bc == 'PF' else ''}, [{drag}], {method}, N={N}"
            groups.append((fam, lab, table, sel, bc, drag, method, N))
    cantilever = {}     # one level per (drag, method): the first file that has it
    for g in groups:
        if g[4] == "cantilever":
            cantilever.setdefault((g[5], g[6]), g)
    groups = [g for g in groups if g[4] != "cantilever" or cantilever[(g[5], g[6])] is g]
    shade = {}
    for fam in dict.fromkeys(g[0] for g in groups):
        members = [g[1] for g in groups if g[0] == fam]
        shade.update(zip(members, shades(families.get(fam, "Purples"), len(members))))
    for _fam, lab, table, sel, bc, drag, method, N in groups:
        c = shade[lab]
        if bc == "cantilever":
            F0 = table["F_cr"][sel][0]
            a.axhline(F0, color=c, ls="--" if method == "linear" else ":", lw=1.0,
                      label=f"cantilever, [{drag}], {method}: {F0:.3g} N/m")
            continue
        sl = table["slack"][sel]
        order = np.argsort(sl)
        F = table["F_cr"][sel][order]
        if method == "linear":
            a.plot(sl[order], F, "-" if N == 50 else ":", color=c, marker=markers.get(drag, "x"),
                   ms=4, lw=1.2 if N == 50 else 0.9, label=lab)
        else:
            lo, hi = table["F_cr_lo"][sel][order], table["F_cr_hi"][sel][order]
            yerr = np.vstack([F - lo, hi - F])
            a.errorbar(sl[order], F, yerr=np.clip(np.nan_to_num(yerr), 0, None), ls="none",
                       marker=markers.get(drag, "x"), mfc="none", ms=8 if N == 50 else 11,
                       color=c, capsize=2, label=lab)
    a.set(xlabel="slack 1 - L_ee/L", ylabel="F_cr (N/m)", title="(a) critical follower force")
    bc_color = {"FF": shades("Blues", 3)[1], "PF": shades("Oranges", 3)[1]}
    for path, table in read_tables(basestate_paths, "basestate"):
        N = n_elements(path)
        ok = np.flatnonzero(done(table) & np.isfinite(table["E_B"]))
        for bc in dict.fromkeys(table["bc"][ok]):
            sel = np.array([i for i in ok if table["bc"][i] == bc])
            order = np.argsort(table["slack"][sel])
            b.plot(table["slack"][sel][order], table["E_B"][sel][order], "o-", color=bc_color.get(bc, "C2"),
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
            b.plot(sl, table["E_B0"][sel][first], "x", color="k" if bc == "FF" else "0.5", ms=7,
                   label=f"{bc}, E_B0 of {path.stem} (N={N})")
    b.set(xlabel="slack 1 - L_ee/L", ylabel="E_B (J)", title="(b) base-state bending energy")
    legend_right(a, fontsize="xx-small")
    legend_right(b, fontsize="x-small")
    return fig


def settling_figure(runs: list[tuple[str, dict]]):
    """Transverse position of s = 0.75 L against t per run (does the motion die out?) and the
    last shape of each run (equal aspect; dotted: the start)."""
    fig, (sig, shape) = figure(2, width=5.4, height=4.0)
    for (label, traj), c in zip(runs, colors(len(runs))):
        sig.plot(traj["t"], signal(traj), lw=0.8, color=c, label=label)
        if "x" in traj:
            shape.plot(traj["x"][-1], traj["y"][-1], color=c)
            shape.plot(traj["x"][0], traj["y"][0], color=c, ls=":", lw=0.8)
    sig.set(xlabel="t (s)", ylabel="y(s = 0.75 L) (m)", title="signal")
    shape.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title="last shapes (dotted: start)")
    legend_below(fig, ncols=1)
    return fig


def paper_figures(results_dir: str | Path, outdir: str | Path, fmt: str = "png") -> list[Path]:
    """The paper's figures fig1 .. fig6 (docs/paper.md) from the HDF5 files that
    ``scripts/reproduce_paper.sh`` writes into ``results_dir`` (fig1.h5, fig2.h5, ...). Figures
    whose files are missing are skipped. Returns the paths (``fmt``: png, pdf or svg)."""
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
            figs.append(("fig4", energy_exchange_figure(runs[0][1], runs[0][0],
                                                        points=s_points(rd / "fig4.h5"))))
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
    return save_figures(figs, outdir, dpi=110, fmt=fmt)


def onset_frequency_figure(table: dict):
    """Frequency (FFT where periodic, else 1 / zero-crossing period) against F near onset, per
    series; filled: periodic and moving, open: the other rows (0 = at rest)."""
    fig, (ax,) = figure(width=7.0)
    name = "frequency_hz"
    ok = np.flatnonzero(done(table))
    keys = list(dict.fromkeys(series_key(table, i) for i in ok))
    for key, c in zip(keys, colors(len(keys))):
        sel = np.array([i for i in ok if series_key(table, i) == key])
        sel = sel[np.argsort(table["F"][sel])]
        f = np.where(table["quality"][sel] == "periodic", table[name][sel], 1.0 / table["period_zc"][sel])
        per = (table["quality"][sel] == "periodic") & (table["amplitude"][sel] > 0.01)
        f = np.where(table["amplitude"][sel] > 0.01, f, 0.0)
        ax.plot(table["F"][sel][per], f[per], "o-", color=c, label=key if per.any() else "_nolegend_")
        ax.plot(table["F"][sel][~per], f[~per], "o", mfc="none", color=c,
                label="_nolegend_" if per.any() else key)
    ax.plot([], [], "o", mfc="none", color="0.4", label="open: not periodic, or at rest (f = 0)")
    ax.set(xlabel="F (N/m)", ylabel="frequency (Hz)",
           title="frequency near onset (0 = at rest: amplitude < 1 cm)")
    legend_right(ax, fontsize="x-small")
    return fig

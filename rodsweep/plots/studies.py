"""One figure per study, drawn from its table (and per-point arrays) alone:

* ``critical``: F_cr with its bracket against slack (columns ``F_cr``, ``F_cr_lo``, ``F_cr_hi``);
* ``frequency``: ``frequency_hz`` against F with power-law fits over the rows whose ``quality``
  is "periodic" (and whose ``amplitude``, when stored, shows a moving rod);
* ``basestate``: shapes, tension and E_B (arrays ``x``, ``y``, ``tension``, ``s``);
* ``simulate``: work and dissipation, stored energies, the energy-balance residual and the
  material-point paths (arrays ``t``, ``E_B``, ``E_K``, ``W_F``, ``D``, ``W_pert``, ``points``).

Legends sit beside or below the axes, never on the data; each series has one colour, shared by
its fit line; the fit range is written in the legend.
"""

from __future__ import annotations

import numpy as np

from rodsweep.plots.common import (BC_FAMILIES, ENERGY_COLORS, ENERGY_NAMES, MARKERS, MIN_AMPLITUDE,
                                   REFERENCE_SLOPE, colors, done, draw_fit, figure, fit_label,
                                   fit_power_law, legend_below, legend_right, log_ticks,
                                   point_labels, series_key, shades)


def critical_figure(table: dict):
    """F_cr against slack, one line per end condition and direction, one panel per drag;
    error bars span the bracket F_cr_lo..F_cr_hi. The cantilever (no slack) is a dashed level."""
    drags = list(dict.fromkeys(table["drag"]))
    fig, axes = figure(len(drags), width=4.6, height=3.8)
    ok = done(table) & np.isfinite(table["F_cr"])
    methods = len(set(table["method"])) > 1 if "method" in table else False

    def key_of(i):
        return series_key(table, i) + (f" [{table['method'][i]}]" if methods else "")

    keys = list(dict.fromkeys(key_of(i) for i in np.flatnonzero(ok)))
    color = dict(zip(keys, colors(len(keys))))
    for ax, drag in zip(axes, drags):
        rows = np.flatnonzero(ok & (table["drag"] == drag))
        for key in dict.fromkeys(key_of(i) for i in rows):
            sel = np.array([i for i in rows if key_of(i) == key])
            F, lo, hi = table["F_cr"][sel], table["F_cr_lo"][sel], table["F_cr_hi"][sel]
            slack = table["slack"][sel]
            if np.isnan(slack).all():
                ax.axhline(F[0], ls="--", color=color[key], lw=1.2, label=f"{key}: {F[0]:.3g} N/m")
                continue
            order = np.argsort(slack)
            yerr = np.vstack([F - lo, hi - F])[:, order]
            ax.errorbar(slack[order], F[order], yerr=np.clip(np.nan_to_num(yerr), 0, None),
                        marker="o", ms=4, capsize=3, color=color[key], label=key)
        ax.set(title=f"drag: {drag}", xlabel="slack 1 - L_ee/L", ylabel="F_cr (N/m)")
    if len(axes) == 1:
        legend_right(axes[0], title="error bars: bracket F_cr_lo..F_cr_hi")
    else:
        legend_below(fig, ncols=min(3, max(1, len(keys))), title="error bars: bracket F_cr_lo..F_cr_hi")
    return fig


def _frequency_rows(table: dict):
    """(drawable, fitted) row masks of a frequency table: drawable rows are done with a
    positive frequency; fitted ones are also periodic and, when ``amplitude`` is stored, move
    by more than MIN_AMPLITUDE (a rod at rest can ring at 1e-6 m and look periodic)."""
    f = np.asarray(table["frequency_hz"], float)
    ok = done(table) & np.isfinite(f) & (f > 0)
    fitted = ok & (table["quality"] == "periodic") if "quality" in table else ok.copy()
    if "amplitude" in table:
        fitted &= np.asarray(table["amplitude"], float) > MIN_AMPLITUDE
    return ok, fitted


def frequency_figure(table: dict):
    """Frequency against F on log-log axes, one colour per series (end condition, drag,
    slack): filled markers are fitted rows, open ones are not periodic (or at rest) and left
    out of the fit; the dashed line of the same colour is the power-law fit over all fitted
    rows, its range and exponent b ± se in the legend; dotted black: slope 5/6."""
    name = "frequency_hz"
    if name not in table:
        raise KeyError("no frequency_hz column")
    fig, (ax,) = figure(width=8.2, height=4.4)
    ok, fitted = _frequency_rows(table)
    keys = {i: f"{series_key(table, i)}, {table['drag'][i]}"
               + (f", slack {table['slack'][i]:g}" if np.isfinite(table["slack"][i]) else "")
            for i in np.flatnonzero(ok)}
    series = list(dict.fromkeys(keys.values()))
    any_open = False
    for n, (key, c) in enumerate(zip(series, colors(len(series)))):
        sel = np.array([i for i, k in keys.items() if k == key])
        sel = sel[np.argsort(table["F"][sel])]
        fit_rows = sel[fitted[sel]]
        other = sel[~fitted[sel]]
        m = MARKERS[n % len(MARKERS)]
        ax.plot(table["F"][fit_rows], table[name][fit_rows], m, color=c, ms=6, alpha=0.85, label=key)
        if other.size:
            any_open = True
            ax.plot(table["F"][other], table[name][other], m, mfc="none", color=c, ms=6,
                    label="_nolegend_" if fit_rows.size else key)
        try:
            a, b, se = fit_power_law(table["F"][fit_rows], table[name][fit_rows])
        except ValueError:
            continue
        F = table["F"][fit_rows]
        line = draw_fit(ax, F, a, b, c)
        line.set_label("  " + fit_label(b, se, F.min(), F.max(), fit_rows.size))
    if fitted.any() and np.ptp(table["F"][ok]) > 0:
        F, f = table["F"][fitted], table[name][fitted]
        F0, f0 = np.exp(np.mean(np.log(F))), np.exp(np.mean(np.log(f)))
        grid = np.geomspace(table["F"][ok].min(), table["F"][ok].max(), 20)
        ax.plot(grid, f0 * (grid / F0) ** REFERENCE_SLOPE, "k:", lw=1.2, label="slope 5/6")
    if any_open:
        ax.plot([], [], "o", mfc="none", color="0.4", label="open: not periodic or at rest (not fitted)")
    ax.set(xscale="log", yscale="log", xlabel="F (N/m)", ylabel="frequency (Hz)",
           title="flapping frequency (fits: all periodic rows of a series)")
    log_ticks(ax)
    legend_right(ax)
    return fig


def basestate_figure(table: dict, arrays: dict[str, dict]):
    """Base-state shapes (x, y per row), tension along s, and E_B against slack. One colour
    family per end condition (FF blue, PF orange, cantilever green), darker for smaller slack;
    the rows' legend is under the shape and tension panels."""
    fig, (shape, tension, energy) = figure(3, width=4.4, height=3.6)
    rows = np.flatnonzero(done(table))
    color = {}
    for bc in dict.fromkeys(table["bc"][rows]):
        sel = sorted((i for i in rows if table["bc"][i] == bc), key=lambda i: table["slack"][i])
        color.update(zip(sel, shades(BC_FAMILIES.get(bc, "Greys"), len(sel))))
    handles, labels = [], []
    with_s = False
    for i in sorted(rows, key=lambda i: (table["bc"][i], table["slack"][i])):
        a = arrays.get(table["run_id"][i], {})
        label = f"{series_key(table, i)}, slack {table['slack'][i]:g}"
        if "x" in a and "y" in a:
            handles.append(shape.plot(a["x"], a["y"], color=color[i])[0])
            labels.append(label)
        if "tension" in a:
            T = np.ravel(a["tension"])
            s = next((np.ravel(a[k]) for k in ("s_mid", "s") if k in a and np.size(a[k]) == len(T)), None)
            with_s |= s is not None
            tension.plot(np.linspace(0, 1, len(T)) if s is None else s, T, color=color[i])
    shape.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="base-state shapes")
    tension.set(xlabel="s (m)" if with_s else "s/L", ylabel="tension (N)", title="tension along the rod")
    ok = done(table) & np.isfinite(table["E_B"]) if "E_B" in table else np.zeros(0, bool)
    for key in dict.fromkeys(series_key(table, i) for i in np.flatnonzero(ok)):
        sel = np.array([i for i in np.flatnonzero(ok) if series_key(table, i) == key])
        order = np.argsort(table["slack"][sel])
        fam = BC_FAMILIES.get(table["bc"][sel[0]], "Greys")
        energy.plot(table["slack"][sel][order], table["E_B"][sel][order], "o-",
                    color=shades(fam, 3)[1], label=key)
    energy.set(xlabel="slack 1 - L_ee/L", ylabel="E_B (J)", title="bending energy")
    legend_right(energy)
    if handles:
        per_bc = max(list(table["bc"][rows]).count(bc) for bc in set(table["bc"][rows]))
        fig.legend(handles, labels, loc="outside lower center", ncols=min(per_bc, 6),
                   fontsize="small", frameon=False)
    return fig


def energy_residual(traj: dict) -> np.ndarray:
    """Energy-balance residual r(t) = E_B + E_K - E(0) - (W_F - D + W_pert) in J (0 for an
    exact integration; W_F, D and W_pert are the works done since t = 0)."""
    E = np.asarray(traj["E_B"], float) + np.asarray(traj["E_K"], float)
    work = np.asarray(traj["W_F"], float) - np.asarray(traj["D"], float)
    work = work + np.asarray(traj.get("W_pert", 0.0), float)
    r = E - work
    return r - r[0]


def draw_points(ax, traj: dict, points: list[float] | None = None, sel=slice(None), lw: float = 1.0):
    """The paths of the tracked material points (one colour each, labelled s/L)."""
    if "points" not in traj or np.ndim(traj["points"]) != 3:
        return
    P = np.asarray(traj["points"])
    for j, (label, c) in enumerate(zip(point_labels(P.shape[1], points), colors(P.shape[1]))):
        ax.plot(P[sel, j, 0], P[sel, j, 1], lw=lw, color=c, label=label)


def simulate_figure(traj: dict, title: str = "", points: list[float] | None = None):
    """One run: (a) work of the follower force W_F and drag dissipation D against t; (b) the
    stored energies E_B and E_K on their own axis; (c) the energy-balance residual on a linear
    scale, its largest value also relative to W_F at the end; (d) the paths of the tracked
    material points (labelled by s/L from ``points``) with the rod at the start and end."""
    fig, (work, stored, residual, paths) = figure(2, 2, width=5.6, height=3.4)
    t = np.asarray(traj["t"])
    for ax, names in ((work, ("W_F", "D")), (stored, ("E_B", "E_K"))):
        for name in names:
            if name in traj:
                ax.plot(t, traj[name], color=ENERGY_COLORS[name], lw=1.1, label=ENERGY_NAMES[name])
        ax.set(xlabel="t (s)", ylabel="energy (J)")
        legend_right(ax)
    work.set_title("energy in and out")
    stored.set_title("energy stored in the rod")
    if all(k in traj for k in ("E_B", "E_K", "W_F", "D")):
        r = energy_residual(traj)
        residual.plot(t, r, color=ENERGY_COLORS["residual"], lw=1.0)
        residual.axhline(0.0, color="0.6", lw=0.6)
        k = int(np.argmax(np.abs(r)))
        wf = float(np.max(np.abs(traj["W_F"])))
        rel = f" = {abs(r[k]) / wf:.1e} of max W_F" if wf > 0 else ""
        residual.set_title(f"energy balance r = E_B + E_K - E(0) - (W_F - D + W_pert)\n"
                           f"max |r| = {abs(r[k]):.3g} J{rel}", fontsize="medium")
    else:
        residual.set_title("energy balance: channels missing")
    residual.set(xlabel="t (s)", ylabel="residual r (J)")
    if "x" in traj and "y" in traj:
        paths.plot(traj["x"][0], traj["y"][0], color="0.75", lw=1.0, ls=":", label=f"rod, t = {t[0]:g} s")
        paths.plot(traj["x"][-1], traj["y"][-1], color="0.55", lw=1.2, label=f"rod, t = {t[-1]:g} s")
    draw_points(paths, traj, points, lw=0.8)
    paths.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="material-point paths")
    if not paths.get_lines():       # a run that stored energies only: say so, no empty frame
        paths.set_axis_off()
        paths.text(0.5, 0.5, "no positions stored\n(arrays x, y, points)", ha="center", va="center",
                   transform=paths.transAxes, color="0.4")
    legend_right(paths)
    if title:
        fig.suptitle(title)
    return fig

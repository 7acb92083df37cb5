"""One figure per study, drawn from its table (and per-point arrays) alone:

* ``critical``: F_cr with its bracket against slack (columns ``F_cr``, ``F_cr_lo``, ``F_cr_hi``);
* ``frequency``: ``frequency_hz`` against F with power-law fits over the rows whose ``quality``
  is "periodic";
* ``basestate``: shapes, tension and E_B (arrays ``x``, ``y``, ``tension``, ``s``);
* ``simulate``: energies, energy balance and material-point paths (arrays ``t``, ``E_B``,
  ``E_K``, ``W_F``, ``D``, ``points``).
"""

from __future__ import annotations

import numpy as np

from rodsweep.plots.common import REFERENCE_SLOPE, done, figure, fit_power_law, series_key


def critical_figure(table: dict):
    """F_cr against slack, one line per end condition and direction, one panel per drag;
    error bars span the bracket F_cr_lo..F_cr_hi. The cantilever (no slack) is a dashed level."""
    drags = list(dict.fromkeys(table["drag"]))
    fig, axes = figure(len(drags))
    ok = done(table) & np.isfinite(table["F_cr"])
    methods = len(set(table["method"])) > 1 if "method" in table else False

    def key_of(i):
        return series_key(table, i) + (f" [{table['method'][i]}]" if methods else "")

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
    name = "frequency_hz" if "frequency_hz" in table else None
    if name is None:
        raise KeyError("no frequency_hz column")
    fig, (ax,) = figure()
    ok = done(table) & np.isfinite(table[name]) & (table[name] > 0)
    periodic = ok & (table["quality"] == "periodic") if "quality" in table else ok
    keys = {i: f"{series_key(table, i)}, {table['drag'][i]}"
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
    fig, (shape, tension, energy) = figure(3)
    for i in np.flatnonzero(done(table)):
        a = arrays.get(table["run_id"][i], {})
        label = f"{series_key(table, i)}, slack {table['slack'][i]:g}"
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
    ok = done(table) & np.isfinite(table["E_B"]) if "E_B" in table else np.zeros(0, bool)
    for key in dict.fromkeys(series_key(table, i) for i in np.flatnonzero(ok)):
        sel = np.array([i for i in np.flatnonzero(ok) if series_key(table, i) == key])
        order = np.argsort(table["slack"][sel])
        energy.plot(table["slack"][sel][order], table["E_B"][sel][order], "o-", label=key)
    energy.set(xlabel="slack 1 - L_ee/L", ylabel="E_B (J)", title="bending energy")
    for ax in (shape, tension, energy):
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize="small")
    return fig


def simulate_figure(traj: dict, title: str = ""):
    """Energies E_B, E_K, W_F, D and |balance residual| against t; point trajectories."""
    fig, (energy, residual, paths) = figure(3)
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


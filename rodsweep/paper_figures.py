"""The seed paper's figures (docs/paper.md) from the HDF5 files of ``configs/paper/``: the
figures that combine several results files (Fig. 5 from the critical and basestate studies,
Fig. 6 from several frequency sweeps) and the driver :func:`paper_figures` that
``scripts/reproduce_paper.sh`` calls. Single-file figures live in :mod:`rodsweep.plots`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodsweep import store
from rodsweep.plots import (FREQ_COLUMNS, _done, _figure, _read_runs, _series_key, _signal,
                            arrays_by_run, base_shapes_figure, energy_exchange_figure,
                            paper_frequency_figure, period_shapes_figure, save_figures,
                            static_shapes_figure)


def _tables(paths, study):
    out = []
    for p in paths:
        p = Path(p)
        if p.exists() and study in store.studies_in(p):
            out.append((p, store.read_table(p, study)[0]))
    return out


def paper_critical_figure(critical_paths, basestate_paths=()):
    """Fig. 5a/5b from several files: (a) F_cr against slack per end condition: lines for the
    linear method, open markers with bracket error bars for bisection, per drag law and
    n_elements (from the file's resolved settings); cantilever levels dashed; (b) E_B of the
    base state against slack (basestate files, and E_B0 of the critical files)."""
    fig, (a, b) = _figure(2, width=6.4, height=4.6)
    markers = {"morrison": "o", "stokes": "s", "none": "^"}
    colors = {"FF": "C0", "PF": "C1", "cantilever": "k"}
    seen_cant = set()
    cant_text: list[str] = []
    for path, table in _tables(critical_paths, "critical"):
        N = _n_elements(path)
        ok = np.flatnonzero(_done(table) & np.isfinite(table["F_cr"]))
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
    for path, table in _tables(basestate_paths, "basestate"):
        N = _n_elements(path)
        ok = np.flatnonzero(_done(table) & np.isfinite(table["E_B"]))
        for bc in dict.fromkeys(table["bc"][ok]):
            sel = np.array([i for i in ok if table["bc"][i] == bc])
            order = np.argsort(table["slack"][sel])
            b.plot(table["slack"][sel][order], table["E_B"][sel][order], "o-", color=colors.get(bc),
                   label=f"{bc}, basestate N={N}")
    for path, table in _tables(critical_paths, "critical"):
        N = _n_elements(path)
        ok = np.flatnonzero(_done(table) & np.isfinite(table["E_B0"]) & np.isfinite(table["slack"])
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


def _n_elements(path) -> int | None:
    """n_elements from the resolved study stored in a results file."""
    import json  # noqa: PLC0415
    import h5py  # noqa: PLC0415
    try:
        with h5py.File(path, "r") as f:
            raw = f["provenance/config_resolved_json"][()]
        cfg = json.loads(raw.decode() if isinstance(raw, bytes) else raw)
        return int(cfg.get("settings", cfg).get("solver", {}).get("n_elements"))
    except (KeyError, OSError, TypeError, ValueError):
        return None


def settling_figure(runs: list[tuple[str, dict]]):
    """Transverse position of s = 0.75 L against t per run (does the motion die out?) and the
    last shape of each run (equal aspect)."""
    fig, (sig, shape) = _figure(2, width=5.4, height=4.0)
    for n, (label, traj) in enumerate(runs):
        sig.plot(traj["t"], _signal(traj), lw=0.8, color=f"C{n}", label=label)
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
        _, runs = _read_runs(rd / "fig2.h5")
        figs.append(("fig2", period_shapes_figure(runs)))
    if (rd / "fig3.h5").exists():
        table, _ = store.read_table(rd / "fig3.h5", "basestate")
        arrays = arrays_by_run(rd / "fig3.h5", "basestate", table)
        figs.append(("fig3", static_shapes_figure(table, arrays)))
    if (rd / "fig4.h5").exists():
        _, runs = _read_runs(rd / "fig4.h5")
        if runs:
            figs.append(("fig4", energy_exchange_figure(runs[0][1], runs[0][0])))
    if (rd / "fig3-reverse-sim.h5").exists():
        _, runs = _read_runs(rd / "fig3-reverse-sim.h5")
        if runs:
            figs.append(("fig3-reverse-sim", settling_figure(runs)))
    crit = [rd / f"{n}.h5" for n in ("fig5a", "fig5a-drag", "fig5a-cantilever", "fig5a-reverse",
                                     "fig5a-n25", "fig5a-n100") if (rd / f"{n}.h5").exists()]
    if crit:
        figs.append(("fig5", paper_critical_figure(crit, [rd / "fig5b.h5"])))
    freq = [rd / f"{n}.h5" for n in ("fig6", "fig6-high", "fig6-cantilever") if (rd / f"{n}.h5").exists()]
    if freq:
        tables = [t for _, t in _tables(freq, "frequency")]
        figs.append(("fig6", paper_frequency_figure(tables)))
    if (rd / "fig6-onset.h5").exists():
        tables = [t for _, t in _tables([rd / "fig6-onset.h5"], "frequency")]
        figs.append(("fig6-onset", onset_frequency_figure(tables[0])))
    return save_figures(figs, outdir, dpi=110)


def onset_frequency_figure(table: dict):
    """Frequency (FFT where periodic, else 1 / zero-crossing period) against F - F_onset_est
    near onset, per series; the not-periodic rows are marked with open symbols."""
    fig, (ax,) = _figure()
    name = next(c for c in FREQ_COLUMNS if c in table)
    ok = np.flatnonzero(_done(table))
    for n, key in enumerate(dict.fromkeys(_series_key(table, i) for i in ok)):
        sel = np.array([i for i in ok if _series_key(table, i) == key])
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

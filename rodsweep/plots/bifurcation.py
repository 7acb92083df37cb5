"""Bifurcation diagram of the ``cycles`` study, from the results file alone: amplitude (half
peak-to-peak transverse displacement of s = 0.75 L) against F, one panel per branch (sweep
point). The static branch is the amplitude-0 line (solid where it exists and is stable, i.e.
below the onset F_onset; dashed above); periodic orbits stable solid, unstable dashed,
undetermined stability grey crosses; located events marked (fold of cycles, period doubling,
torus, Hopf and homoclinic ends) from the ``events`` column; the start of the continuation as
an open circle. A second row shows the period against F."""

from __future__ import annotations

import json

import numpy as np

from rodsweep.plots.common import done, figure, series_key

MARKERS = {"fold": ("s", "fold of cycles"), "pd": ("D", "period doubling"),
           "torus": ("^", "torus"), "hopf": ("*", "Hopf end"), "homoclinic": ("v", "homoclinic end")}


def _segments(mask):
    """(start, stop) index ranges of runs of equal values in a boolean array."""
    out, start = [], 0
    for i in range(1, len(mask) + 1):
        if i == len(mask) or mask[i] != mask[start]:
            out.append((start, i, bool(mask[start])))
            start = i
    return out


def bifurcation_figure(table: dict, arrays: dict[str, dict]):
    """One column per done row of a ``cycles`` table; ``arrays``: run_id -> per-point arrays."""
    rows = [i for i in np.flatnonzero(done(table)) if "F" in arrays.get(table["run_id"][i], {})]
    fig, axes = figure(max(1, len(rows)), 2, width=5.0, height=3.4)
    axes = np.asarray(axes).reshape(2, -1)
    for col, i in enumerate(rows):
        a = arrays[table["run_id"][i]]
        ax, axT = axes[0, col], axes[1, col]
        F, amp, T = (np.asarray(a[k], float) for k in ("F", "amplitude", "period_s"))
        code = np.asarray(a["stable"]).astype(int)
        for kind in (1, 0):      # stable solid, unstable dashed; undetermined: markers only
            for lo, hi, on in _segments(code == kind):
                if not on:
                    continue
                sl = slice(lo, hi) if kind == 1 else slice(max(lo - 1, 0), min(hi + 1, len(F)))
                kw = dict(color="C0", ls="-" if kind == 1 else "--", lw=1.6)
                ax.plot(F[sl], amp[sl], **kw, label="stable cycles" if kind == 1 else "unstable cycles")
                axT.plot(F[sl], T[sl], **kw)
        und = code == -1
        if und.any():
            ax.plot(F[und], amp[und], "x", color="0.5", ms=4, label="stability undetermined")
            axT.plot(F[und], T[und], "x", color="0.5", ms=4)
        Fon = float(table["F_onset"][i]) if "F_onset" in table else float("nan")
        Flo, Fhi = float(np.nanmin(F)), float(np.nanmax(F))
        if np.isfinite(Fon):
            ax.plot([min(Flo, Fon) * 0.98, Fon], [0, 0], "k-", lw=1.6, label="static (stable)")
            ax.plot([Fon, max(Fhi, Fon) * 1.02], [0, 0], "k--", lw=1.0, label="static (unstable / none)")
            ax.axvline(Fon, color="0.6", lw=0.6)
        codes = np.asarray(a.get("event_code", np.zeros(len(F), int)))
        k0 = np.flatnonzero(codes == 1)
        if len(k0):
            ax.plot(F[k0], amp[k0], "o", mfc="none", color="C0", label="start")
        try:
            events = json.loads(table["events"][i]) if table["events"][i] else []
        except (ValueError, KeyError):
            events = []
        seen = set()
        for e in events:
            m, name = MARKERS.get(e["kind"], ("x", e["kind"]))
            ax.plot(e["F"], e["amplitude"], m, color="C3", ms=7,
                    label=None if e["kind"] in seen else f"{name}: F = {e['F']:.4g} N/m")
            seen.add(e["kind"])
        title = series_key(table, i) + f", {table['drag'][i]}"
        if np.isfinite(table["slack"][i]):
            title += f", slack {table['slack'][i]:g}"
        ax.set(title=title, xlabel="F (N/m)", ylabel="amplitude at s = 0.75 L (m)")
        axT.set(xlabel="F (N/m)", ylabel="period (s)")
        handles, labels = ax.get_legend_handles_labels()
        keep = dict(zip(labels, handles))     # one entry per label
        ax.legend(keep.values(), keep.keys(), fontsize="x-small")
    return fig

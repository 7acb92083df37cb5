#!/usr/bin/env python
"""Numbers for docs/paper.md from the HDF5 files of scripts/reproduce_paper.sh.

    python scripts/paper_report.py out/paper [--csv docs/paper] [--md docs/paper/report.md]

Prints a Markdown report (and writes it to --md); with --csv also writes each results table
as CSV (per-point arrays are not exported). Everything is read with rodsweep.store only.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

import numpy as np

from rodsweep import store
from rodsweep.observables import power_law_fit
from rodsweep.plots.paper import frequency_series
from rodsweep.observables import last_periods

EI_L3 = 68.95e9 * 4.24e-10 / 8.0**3  # N/m


def table(path: Path, study: str):
    if not path.exists() or study not in store.studies_in(path):
        return None
    return store.read_table(path, study)[0]


def n_elements(path: Path):
    from rodsweep.plots.common import n_elements as _n_elements  # noqa: PLC0415
    return _n_elements(path)


def fmt(x, nd=4):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{nd}g}"


def rows(t, **eq):
    idx = np.arange(len(t["run_id"]))
    for k, v in eq.items():
        col = t[k]
        if isinstance(v, float):
            idx = idx[np.isclose(np.asarray(col[idx], float), v)]
        else:
            idx = idx[col[idx] == v]
    return idx


def crit_section(rd: Path, out: list[str]):
    t = table(rd / "fig5a.h5", "critical")
    if t is None:
        return
    out += ["## Fig. 5a: F_cr against slack ([M], N = %s)" % n_elements(rd / "fig5a.h5"), "",
            "| slack | FF linear | FF bisection [lo, hi] | PF linear | PF bisection [lo, hi] | onset (FF/PF) | E_B0 FF (J) | E_B0 PF (J) |",
            "|---|---|---|---|---|---|---|---|"]
    for sl in sorted(set(np.round(t["slack"], 10))):
        cells = [f"{sl:g}"]
        onsets, eb = [], []
        for bc in ("FF", "PF"):
            lin = rows(t, bc=bc, method="linear", slack=float(sl))
            bis = rows(t, bc=bc, method="bisection", slack=float(sl))
            cells.append(fmt(t["F_cr"][lin[0]]) if lin.size else "-")
            if bis.size:
                i = bis[0]
                cells.append(f"{fmt(t['F_cr'][i])} [{fmt(t['F_cr_lo'][i])}, {fmt(t['F_cr_hi'][i])}]")
            else:
                cells.append("-")
            onsets.append("/".join(sorted({t["onset"][i] for i in np.r_[lin, bis]})))
            eb.append(fmt(t["E_B0"][lin[0]] if lin.size else float("nan")))
        out.append("| " + " | ".join(cells + [" ; ".join(onsets)] + eb) + " |")
    # slopes
    for bc in ("FF", "PF"):
        lin = rows(t, bc=bc, method="linear")
        if lin.size > 2:
            p = np.polyfit(t["slack"][lin], t["F_cr"][lin], 1)
            out.append(f"\n{bc}: linear fit dF_cr/dslack = {p[0]:.3g} N/m per unit slack")
    lin = rows(t, method="linear")
    ff, pf = rows(t, bc="FF", method="linear"), rows(t, bc="PF", method="linear")
    if ff.size and pf.size:
        out.append(f"\nFF - PF (linear): min {np.min(t['F_cr'][ff] - t['F_cr'][pf]):.3g}, "
                   f"max {np.max(t['F_cr'][ff] - t['F_cr'][pf]):.3g} N/m")
    d = []
    for bc in ("FF", "PF"):
        for sl in sorted(set(t["slack"])):
            a, b = rows(t, bc=bc, method="linear", slack=float(sl)), rows(t, bc=bc, method="bisection", slack=float(sl))
            if a.size and b.size:
                d.append(abs(t["F_cr"][b[0]] / t["F_cr"][a[0]] - 1))
    if d:
        out.append(f"\nbisection vs linear: max |relative difference| = {100 * max(d):.2f} %")
    out.append("")


def drag_section(rd: Path, out: list[str]):
    base = table(rd / "fig5a.h5", "critical")
    t = table(rd / "fig5a-drag.h5", "critical")
    if t is None or base is None:
        return
    out += ["## Claim (iii): F_cr for none / [S] / [M]", "",
            "| bc | slack | method | none | [S] | [M] | max spread |", "|---|---|---|---|---|---|---|"]
    for bc in ("FF", "PF"):
        for sl in sorted(set(t["slack"])):
            for m in ("linear", "bisection"):
                vals = []
                for drag, tab in (("none", t), ("stokes", t), ("morrison", base)):
                    r = rows(tab, bc=bc, method=m, drag=drag, slack=float(sl))
                    vals.append(float(tab["F_cr"][r[0]]) if r.size else float("nan"))
                v = np.array(vals)
                spread = (np.nanmax(v) - np.nanmin(v)) / np.nanmin(v) if np.isfinite(v).sum() > 1 else float("nan")
                out.append(f"| {bc} | {sl:g} | {m} | " + " | ".join(fmt(x) for x in vals)
                           + f" | {fmt(100 * spread, 3)} % |")
    out.append("")


def cantilever_section(rd: Path, out: list[str]):
    t = table(rd / "fig5a-cantilever.h5", "critical")
    if t is None:
        return
    out += ["## Cantilever (stress-free) F_cr", "",
            "| drag | method | onset | F_cr (N/m) | F_cr L^3/EI | F_cr L^3/(4 pi^2 EI) | Omega_onset |",
            "|---|---|---|---|---|---|---|"]
    for i in range(len(t["run_id"])):
        out.append(f"| {t['drag'][i]} | {t['method'][i]} | {t['onset'][i]} | {fmt(t['F_cr'][i])} "
                   f"[{fmt(t['F_cr_lo'][i])}, {fmt(t['F_cr_hi'][i])}] | {fmt(t['F_cr_norm'][i])} | "
                   f"{fmt(t['F_cr_norm'][i] / (4 * math.pi**2))} | {fmt(t['Omega_onset'][i])} |")
    out.append("\nLeipholz: 40.05 (1.0146 in the paper's normalization); paper: 0.0916 "
               f"(= {0.0916 * 4 * math.pi**2 * EI_L3:.3g} N/m).\n")


def reverse_section(rd: Path, out: list[str]):
    t = table(rd / "fig5a-reverse.h5", "critical")
    if t is None:
        return
    out += ["## PF with F->P (away-from-fixed)", "",
            "| slack | method | onset | F_cr | searched up to | verdicts of the runs (F: verdict, start) |",
            "|---|---|---|---|---|---|"]
    for i in range(len(t["run_id"])):
        ev = ""
        if t["method"][i] == "bisection" and t["evidence"][i].startswith("["):
            runs = json.loads(t["evidence"][i])
            ev = "; ".join(f"{r['F']:.4g}: {r['verdict']} ({r.get('start', '')}, amp {r.get('amp')})"
                           for r in sorted(runs, key=lambda r: r["F"]))
        else:
            ev = t["evidence"][i][:160]
        out.append(f"| {t['slack'][i]:g} | {t['method'][i]} | {t['onset'][i]} | {fmt(t['F_cr'][i])} | "
                   f"{fmt(t['F_searched'][i])} | {ev} |")
    out.append("")


def hysteresis_section(rd: Path, out: list[str]):
    t = table(rd / "fig5a-hysteresis.h5", "critical")
    if t is None:
        return
    out += ["## Hysteresis of the fold onset (downward sweep, slack 0.3, [M])", "",
            "| bc | F_cr (bisection) | F_off (flapping persists down to) | F_off_lo (flapping stopped) |", "|---|---|---|---|"]
    for i in range(len(t["run_id"])):
        out.append(f"| {t['bc'][i]} | {fmt(t['F_cr'][i])} | {fmt(t['F_off'][i])} | {fmt(t['F_off_lo'][i])} |")
    out.append("")


def reverse_sim_section(rd: Path, out: list[str]):
    p = rd / "fig3-reverse-sim.h5"
    t = table(p, "simulate")
    if t is None:
        return
    out += ["## PF F->P, slack 0.5, past the fold: long runs from the F = 0 base state", "",
            "| F | y(0.75L) range, t = 20..40 s (m) | range, last 20 s (m) | max E_K, last 20 s (J) | E_B at the end (J) | E_B of the base state (J) |",
            "|---|---|---|---|---|---|"]
    for i, rid in enumerate(t["run_id"]):
        a = store.read_arrays(p, "simulate", rid)
        tt, y = a["t"], a["points"][:, -1, 1]
        early, late = (tt >= 20) & (tt <= 40), tt >= tt[-1] - 20
        out.append(f"| {t['F'][i]:g} | {fmt(np.ptp(y[early]))} | {fmt(np.ptp(y[late]))} | {fmt(a['E_K'][late].max())} | "
                   f"{fmt(a['E_B'][-1])} | {fmt(a['E_B'][0])} |")
    out.append("")


def resolution_section(rd: Path, out: list[str]):
    files = [(n_elements(p), table(p, "critical")) for p in
             (rd / "fig5a-n25.h5", rd / "fig5a.h5", rd / "fig5a-n100.h5")]
    files = [(n, t) for n, t in files if t is not None]
    if len(files) < 2:
        return
    out += ["## Resolution study of F_cr ([M])", "",
            "| bc | slack | method | " + " | ".join(f"N = {n}" for n, _ in files) + " | Richardson (last two, order 2) |",
            "|---|---|---|" + "---|" * (len(files) + 1)]
    for bc in ("FF", "PF"):
        for sl in (0.05, 0.3, 0.5):
            for m in ("linear", "bisection"):
                vals = []
                for n, t in files:
                    r = rows(t, bc=bc, method=m, slack=sl)
                    vals.append(float(t["F_cr"][r[0]]) if r.size else float("nan"))
                if np.isfinite(vals).sum() >= 1:
                    rich = vals[-1] + (vals[-1] - vals[-2]) / 3 if len(vals) >= 2 else float("nan")
                    out.append(f"| {bc} | {sl:g} | {m} | " + " | ".join(fmt(v, 5) for v in vals)
                               + f" | {fmt(rich, 5)} |")
    out.append("")


def basestate_section(rd: Path, out: list[str]):
    t = table(rd / "fig1.h5", "basestate")
    if t is not None:
        out += [f"## Fig. 1: base states (N = {n_elements(rd / 'fig1.h5')})", "",
                "| bc | slack | E_B (J) | P_norm | max deflection (m) | R_x at s=0 (N) |", "|---|---|---|---|---|---|"]
        for i in np.argsort([f"{b}{s:.3f}" for b, s in zip(t["bc"], t["slack"])]):
            out.append(f"| {t['bc'][i]} | {t['slack'][i]:g} | {fmt(t['E_B'][i])} | {fmt(t['P_norm'][i])} | "
                       f"{fmt(t['max_deflection'][i])} | {fmt(t['R0x'][i])} |")
        out.append("")
    t = table(rd / "fig3.h5", "basestate")
    if t is not None:
        out += ["## Fig. 3: PF static states under F->P (slack 0.3)", "",
                "| F (N/m) | status | E_B (J) | max deflection (m) | fold_F | M0 (N m) |", "|---|---|---|---|---|---|"]
        for i in np.argsort(t["F"]):
            out.append(f"| {t['F'][i]:g} | {t['status'][i]} | {fmt(t['E_B'][i])} | {fmt(t['max_deflection'][i])} | "
                       f"{fmt(t['fold_F'][i])} | {fmt(t['M0'][i])} |")
        out.append("")


def _dominant(t, v):
    v = np.asarray(v, float) - np.mean(v)
    dt = np.median(np.diff(t))
    spec = np.abs(np.fft.rfft(v * np.hanning(v.size)))
    f = np.fft.rfftfreq(v.size, dt)
    k = int(np.argmax(spec[1:]) + 1)
    return float(f[k])


def simulate_section(rd: Path, out: list[str]):
    p = rd / "fig2.h5"
    t = table(p, "simulate")
    if t is not None:
        out += ["## Fig. 2: one period at F = 20 N/m ([M])", "", "| run | period of last cycle (s) | f (Hz) |", "|---|---|---|"]
        for i, rid in enumerate(t["run_id"]):
            a = store.read_arrays(p, "simulate", rid)
            ta, tb = last_periods(a["t"], a["points"][:, -1, 1], 4)
            out.append(f"| {t['bc'][i]} {t['direction'][i]} slack {t['slack'][i]:g} | {fmt((tb - ta) / 4)} | {fmt(4 / (tb - ta))} |")
        out.append("")
    p = rd / "fig4.h5"
    t = table(p, "simulate")
    if t is not None:
        a = store.read_arrays(p, "simulate") or store.read_arrays(p, "simulate", t["run_id"][0])
        tt = a["t"]
        ta, tb = last_periods(tt, a["points"][:, -1, 1], 3)
        sel = (tt >= ta) & (tt <= tb)
        period = (tb - ta) / 3
        PF = (np.interp(tb, tt, a["W_F"]) - np.interp(ta, tt, a["W_F"])) / (tb - ta)
        PD = (np.interp(tb, tt, a["D"]) - np.interp(ta, tt, a["D"])) / (tb - ta)
        bal = a["E_B"] + a["E_K"] + a["D"] - a["W_F"] - a["W_pert"]
        dEB = np.gradient(a["E_B"], tt)[sel]
        pw = np.gradient(a["W_F"], tt)[sel]
        agree = float(np.mean(np.sign(pw - pw.mean()) == np.sign(dEB)))
        out += [f"## Fig. 4: energy exchange, PF slack {t['slack'][0]:g}, F = {t['F'][0]:g} N/m ({t['start'][0]})", "",
                f"- period {period:.4g} s (f = {1 / period:.4g} Hz); E_B over the last periods "
                f"{a['E_B'][sel].min():.4g} .. {a['E_B'][sel].max():.4g} J, E_K max {a['E_K'][sel].max():.4g} J",
                f"- mean follower power {PF:.4g} W, mean drag dissipation {PD:.4g} W (over 3 whole periods); "
                f"energy-balance residual max |E_B + E_K + D - W_F - W_pert - initial| = {np.max(np.abs(bal - bal[0])):.3g} J "
                f"(vs W_F(end) = {a['W_F'][-1]:.4g} J)",
                f"- follower power dW_F/dt is negative for {100 * np.mean(pw < 0):.0f} % of the time; "
                f"dW_F/dt above its mean and dE_B/dt > 0 (or both below/negative) for {100 * agree:.0f} % of the last periods; "
                f"corr(dW_F/dt, dE_B/dt) = {np.corrcoef(pw, dEB)[0, 1]:.2f}",
                f"- kinetic energy vs dissipation rate: corr(E_K, dD/dt) = {np.corrcoef(a['E_K'][sel], np.gradient(a['D'], tt)[sel])[0, 1]:.2f}; "
                f"E_B peaks per period: {_peaks(a['E_B'][sel]) / 3:.3g}, E_K peaks per period: {_peaks(a['E_K'][sel]) / 3:.3g}",
                "- material-point paths (dominant frequency of x(t) / of y(t): 2 = figure-8, 1 = ellipse or arc):"]
        for j, s in enumerate((0.25, 0.5, 0.75)):
            fx, fy = _dominant(tt[sel], a["points"][sel, j, 0]), _dominant(tt[sel], a["points"][sel, j, 1])
            xr = np.ptp(a["points"][sel, j, 0])
            yr = np.ptp(a["points"][sel, j, 1])
            out.append(f"  - s = {s} L: f_x/f_y = {fx / fy:.2f}, x range {xr:.3g} m, y range {yr:.3g} m, "
                       f"self-crossings in one period: {_self_crossings(a['points'][:, j, :], tt, *last_periods(tt, a['points'][:, -1, 1], 1))}")
        out.append("")


def _peaks(v):
    v = np.asarray(v)
    thr = v.min() + 0.5 * np.ptp(v)
    return int(np.sum((v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:]) & (v[1:-1] > thr)))


def _lag(tt, a, ta, tb):
    sel = (tt >= ta) & (tt <= tb)
    dD = np.gradient(a["D"], tt)
    return float(abs(tt[sel][np.argmax(dD[sel])] - tt[sel][np.argmax(a["E_K"][sel])]))


def _self_crossings(P, tt, ta, tb):
    Q = P[(tt >= ta) & (tt <= tb)]
    n = 0
    for i in range(len(Q) - 1):
        p, r = Q[i], Q[i + 1] - Q[i]
        for j in range(i + 2, len(Q) - 1):
            if i == 0 and j == len(Q) - 2:
                continue
            q, s = Q[j], Q[j + 1] - Q[j]
            den = r[0] * s[1] - r[1] * s[0]
            if den == 0:
                continue
            u = ((q - p)[0] * s[1] - (q - p)[1] * s[0]) / den
            v = ((q - p)[0] * r[1] - (q - p)[1] * r[0]) / den
            if 0 <= u < 1 and 0 <= v < 1:
                n += 1
    return n


def frequency_section(rd: Path, out: list[str]):
    files = [rd / f"{n}.h5" for n in ("fig6", "fig6-high", "fig6-cantilever")]
    tabs = [table(p, "frequency") for p in files]
    tabs = [t for t in tabs if t is not None]
    if not tabs:
        return
    series = frequency_series(tabs)
    out += ["## Fig. 6: frequency against F ([M])", "",
            "| series | F_onset on grid | f at 20 N/m (Hz) | f at 300 N/m | b (F >= 3 F_onset) | b (F >= 50) | b (F >= 100) | b (F <= 40, above onset) | non-periodic rows |",
            "|---|---|---|---|---|---|---|---|---|"]
    for key, s in series.items():
        per = (s["quality"] == "periodic") & np.isfinite(s["f"])
        F, f = s["F"], s["f"]

        def fit(m):
            pl = power_law_fit(F[m & per], f[m & per])
            return f"{pl.exponent:.3f} ± {pl.exponent_stderr:.3f} (n={pl.n})" if pl.n > 2 else "-"

        at = lambda F0: fmt(float(f[np.isclose(F, F0)][0])) if np.isclose(F, F0).any() else "-"  # noqa: E731
        bad = ", ".join(f"{F[i]:g}: {s['quality'][i]}" for i in np.flatnonzero(~per))
        out.append(f"| {key} | {fmt(s['F_onset'])} | {at(20.0)} | {at(300.0)} | {fit(F >= 3 * s['F_onset'])} | "
                   f"{fit(F >= 50)} | {fit(F >= 100)} | {fit(F <= 40)} | {bad} |")
    # spread between series at each common F
    common = sorted(set.intersection(*[set(s["F"][s["quality"] == "periodic"]) for s in series.values()]))
    if common:
        out.append("\nSpread between all series, (max - min)/mean of f: " + ", ".join(
            f"F = {F0:g}: {100 * _spread(series, F0):.1f} %" for F0 in common))
    t = table(rd / "fig6-dtcheck.h5", "frequency")
    if t is not None:
        out += ["", "Time-step check at F = 300 N/m (dt 0.0025 -> 0.00125 s):", ""]
        for i in range(len(t["run_id"])):
            key = t["bc"][i] + (f", slack {t['slack'][i]:g}" if np.isfinite(t["slack"][i]) else "")
            f_half = t["frequency_hz"][i]
            f_ref = series.get(key, {}).get("f")
            Fs = series.get(key, {}).get("F")
            ref = float(f_ref[np.isclose(Fs, 300.0)][0]) if f_ref is not None and np.isclose(Fs, 300.0).any() else float("nan")
            out.append(f"- {key}: f = {fmt(ref, 6)} Hz (dt 0.0025) vs {fmt(f_half, 6)} Hz (dt 0.00125): "
                       f"change {fmt(100 * (f_half / ref - 1), 3)} %")
    ref = {k: s for k, s in series.items()}
    for n in ("fig6-n100", "fig6-n200"):
        t = table(rd / f"{n}.h5", "frequency")
        if t is None:
            continue
        out += ["", f"Resolution check {n} (N = {n_elements(rd / (n + '.h5'))}) against N = 50:", ""]
        for i in range(len(t["run_id"])):
            key = t["bc"][i] + (f", slack {t['slack'][i]:g}" if np.isfinite(t["slack"][i]) else "")
            s = ref.get(key)
            f50 = float(s["f"][np.isclose(s["F"], t["F"][i])][0]) if s is not None and np.isclose(s["F"], t["F"][i]).any() else float("nan")
            out.append(f"- {key}, F = {t['F'][i]:g}: f = {fmt(t['frequency_hz'][i], 6)} Hz vs {fmt(f50, 6)} Hz at N = 50 "
                       f"({fmt(100 * (t['frequency_hz'][i] / f50 - 1), 3)} %)")

    t = table(rd / "fig6-n100.h5", "frequency")
    if t is not None:
        for bc in ("cantilever", "PF"):
            sel = t["bc"] == bc
            pl = power_law_fit(t["F"][sel], t["frequency_hz"][sel])
            out.append(f"- N = 100 exponent over F = 50..300, {bc}: b = {pl.exponent:.3f} ± {pl.exponent_stderr:.3f}")
    t = table(rd / "fig6-onset.h5", "frequency")
    if t is not None:
        out += ["", "## Frequency near onset (slack 0.3, dt 0.01)", "",
                "| bc | F | quality | f FFT (Hz) | 1/period_zc (Hz) | amplitude (m) | t_steady (s) | start |", "|---|---|---|---|---|---|---|---|"]
        for i in np.lexsort((t["F"], t["bc"])):
            out.append(f"| {t['bc'][i]} | {t['F'][i]:g} | {t['quality'][i]} | {fmt(t['frequency_hz'][i])} | "
                       f"{fmt(1 / t['period_zc'][i] if t['period_zc'][i] > 0 else float('nan'))} | {fmt(t['amplitude'][i])} | "
                       f"{fmt(t['t_steady'][i])} | {t['start'][i]} |")
    out.append("")


def _spread(series, F0):
    v = np.array([float(s["f"][np.isclose(s["F"], F0)][0]) for s in series.values()])
    return (v.max() - v.min()) / v.mean()


def write_csv(rd: Path, outdir: Path):
    outdir.mkdir(parents=True, exist_ok=True)
    for p in sorted(rd.glob("*.h5")):
        for study in store.studies_in(p):
            t = store.read_table(p, study)[0]
            cols = list(t)
            with open(outdir / f"{p.stem}.csv", "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(cols)
                for i in range(len(t["run_id"])):
                    w.writerow([t[c][i] for c in cols])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path)
    ap.add_argument("--csv", type=Path)
    ap.add_argument("--md", type=Path)
    args = ap.parse_args()
    out = [f"# rodsweep paper-reproduction numbers ({args.results})", ""]
    for section in (basestate_section, simulate_section, crit_section, drag_section, cantilever_section,
                    reverse_section, reverse_sim_section, hysteresis_section, resolution_section,
                    frequency_section):
        try:
            section(args.results, out)
        except Exception as exc:  # noqa: BLE001 - a missing piece must not hide the others
            out += [f"({section.__name__} failed: {exc!r})", ""]
    text = "\n".join(out)
    print(text)
    if args.md:
        args.md.parent.mkdir(parents=True, exist_ok=True)
        args.md.write_text(text + "\n")
    if args.csv:
        write_csv(args.results, args.csv)


if __name__ == "__main__":
    main()

"""Figures a reader can use: every figure type drawn from a small synthetic results file (written
through store.SweepWriter, no physics) keeps its legends off the data, gives each series its own
colour (a fit line shares the colour of its series), labels its log decades, names its files
after the run, and writes PNG, PDF or SVG; ``plot`` exits 3 for a file with nothing to draw;
``animate`` writes a GIF of several frames."""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from PIL import Image
from typer.testing import CliRunner

from rodsweep import plots, store
from rodsweep.cli import app
from rodsweep.plots import paper
from rodsweep.plots.animate import frame_indices
from rodsweep.plots.studies import energy_residual
from rodsweep.studies import AXIS_COLUMNS, RUN_ID_COLUMN, STATUS_COLUMNS, Column

runner = CliRunner()
POINTS = [0.25, 0.5, 0.75]
AXES5 = ("bc", "direction", "slack", "drag", "F")


def _write(tmp_path, study, axes, columns, values, arrays=None, flat=False, status="done",
           name=None, resolved=None):
    cols = (RUN_ID_COLUMN, *(AXIS_COLUMNS[a] for a in axes), *(Column(*c) for c in columns),
            *STATUS_COLUMNS)
    rows = [{"run_id": f"r{i}", **{a: v[a] for a in axes}} for i, v in enumerate(values)]
    path = tmp_path / f"{name or study}.h5"
    w = store.SweepWriter(path, study=study, columns=cols, rows=rows, config_text="synthetic",
                          config_resolved=resolved or {"settings": {"output": {"points": POINTS}}})
    for i, v in enumerate(values):
        row = {**v, "status": status} if status == "done" else {"status": status, "message": "boom"}
        w.write_row(i, row, (arrays or [None] * len(values))[i] if status == "done" else None, flat=flat)
    w.close()
    return path


def _trajectory(n_t=400, t_end=10.0, f=0.5, F=20.0):
    """A flapping rod: y = A sin(pi s/L) sin(2 pi f t), three tracked points, energies that
    balance exactly (so the residual is 0)."""
    t = np.linspace(0.0, t_end, n_t)
    s = np.linspace(0.0, 8.0, 17)
    ph = np.sin(2 * np.pi * f * t)[:, None]
    x = np.broadcast_to(0.7 * s, (n_t, s.size)).copy()
    y = 2.0 * np.sin(np.pi * s / 8.0)[None, :] * ph
    idx = [4, 8, 12]
    points = np.stack([x[:, idx], y[:, idx]], axis=-1)
    E_B = 30 + 20 * np.sin(2 * np.pi * 2 * f * t) ** 2
    E_K = 10 * np.cos(2 * np.pi * 2 * f * t) ** 2
    W_F = F * 3 * t + E_B + E_K - (E_B[0] + E_K[0])
    D = F * 3 * t
    return {"t": t, "E_B": E_B, "E_K": E_K, "W_F": W_F, "D": D, "W_pert": 0 * t, "x": x, "y": y,
            "points": points}


def _simulate_file(tmp_path, n=1, **kw):
    values = [{"bc": bc, "direction": "towards-fixed" if bc == "PF" else "", "slack": 0.3,
               "drag": "morrison", "F": 20.0 + 5 * i, "t_end": 10.0}
              for i, bc in enumerate(("FF", "PF", "PF")[:n])]
    return _write(tmp_path, "simulate", AXES5, [("t_end", "f8", "s", "")], values,
                  [_trajectory(**kw) for _ in values], flat=n == 1)


def _frequency_table_values(amplitude=True):
    values = []
    for bc, b in (("FF", 0.8), ("PF", 0.85)):
        for F in (12.0, 16.0, 24.0, 36.0, 54.0, 80.0, 120.0):
            v = {"bc": bc, "direction": "" if bc == "FF" else "towards-fixed", "slack": 0.3,
                 "drag": "morrison", "F": F, "frequency_hz": 0.05 * F**b,
                 "quality": "periodic" if F > 12 else "not-periodic"}
            if amplitude:
                v["amplitude"] = 1.5 if F > 12 else 1e-6
                v["period_zc"] = 1.0 / v["frequency_hz"]
            values.append(v)
    return values


FREQ_COLUMNS = [("frequency_hz", "f8", "Hz", ""), ("quality", "str", "", ""), ("amplitude", "f8", "m", ""),
                ("period_zc", "f8", "s", "")]


# ----------------------------------------------------------------------------- checks
def _drawn(fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _legends(fig):
    return [ax.get_legend() for ax in fig.axes if ax.get_legend()] + list(fig.legends)


def _data_points(ax):
    """Display coordinates of every drawn data point of the axes (lines, markers, error bars)
    that falls inside the axes frame."""
    pts = []
    for line in ax.get_lines():
        xy = np.column_stack([np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)])
        if len(xy) and line.get_visible():
            pts.append(line.get_transform().transform(xy[np.isfinite(xy).all(axis=1)]))
    for coll in ax.collections:
        for p in coll.get_paths():
            if len(p.vertices):
                pts.append(coll.get_transform().transform(p.vertices))
    if not pts:
        return np.zeros((0, 2))
    pts = np.concatenate(pts)
    box = ax.get_window_extent()
    inside = (pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1) & (pts[:, 1] >= box.y0) & (pts[:, 1] <= box.y1)
    return pts[inside]


def check_legends_off_data(fig):
    renderer = _drawn(fig)
    legends = _legends(fig)
    for leg in legends:
        box = leg.get_window_extent(renderer)
        for ax in fig.axes:
            pts = _data_points(ax)
            hit = (pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)
            first = [t.get_text() for t in leg.get_texts()][:2]
            assert not hit.any(), f"legend {first} covers data of '{ax.get_title()}'"
    return legends


def _entry_color(handle):
    for getter in ("get_color", "get_markerfacecolor", "get_facecolor", "get_edgecolor"):
        if hasattr(handle, getter):
            c = getattr(handle, getter)()
            c = c[0] if isinstance(c, np.ndarray) and c.ndim == 2 else c
            if not (isinstance(c, str) and c == "none"):
                return to_rgba(c)
    raise AssertionError(f"no colour for {handle}")


def check_distinct_colors(fig):
    """In every legend, series entries have distinct colours; an entry that is a fit (its text
    says 'fit b =' and it follows its series) has the colour of the series before it."""
    for leg in _legends(fig):
        seen = {}
        previous = None
        for handle, text in zip(leg.legend_handles, leg.get_texts()):
            label, color = text.get_text(), _entry_color(handle)
            if label.lstrip().startswith("fit b ="):
                assert color == previous, f"fit '{label}' is not in its series' colour"
                continue
            assert color not in seen, f"'{label}' and '{seen.get(color)}' share a colour"
            seen[color], previous = label, color


def check_figure(fig):
    legends = check_legends_off_data(fig)
    check_distinct_colors(fig)
    return legends


def _labels(fig):
    return [t.get_text() for leg in _legends(fig) for t in leg.get_texts()]


# ----------------------------------------------------------------------------- figures
def test_frequency_figures_fit_in_series_colour_with_range(tmp_path):
    path = _write(tmp_path, "frequency", AXES5, FREQ_COLUMNS, _frequency_table_values())
    table = store.read_table(path)[0]
    fig = plots.frequency_figure(table)
    check_figure(fig)
    labels = _labels(fig)
    assert any("b = 0.800 ± 0.000 over F = 16–120 N/m (6 pts)" in lab for lab in labels), labels
    assert any("b = 0.850" in lab for lab in labels)
    ax = fig.axes[0]
    lo = ax.get_xlim()[0]
    shown = [tick.get_loc() for tick in ax.xaxis.get_major_ticks()
             if tick.label1.get_text() and ax.get_xlim()[0] <= tick.get_loc() <= ax.get_xlim()[1]]
    assert min(shown) < 1.6 * lo and len(shown) >= 4     # the left decade is labelled too
    fig = paper.paper_frequency_figure([table])
    check_figure(fig)
    labels = _labels(fig)
    # F_onset = 16, so the paper fit uses F >= 48 and says so
    assert any("FF, slack 0.3: fit b = 0.800 ± 0.000 over F = 54–120 N/m (3 pts)" in lab for lab in labels)
    assert "F >= 3 F_onset" in fig.legends[0].get_title().get_text()
    check_figure(paper.onset_frequency_figure(table))


def test_paper_frequency_figure_says_when_it_cannot_fit(tmp_path):
    values = [v for v in _frequency_table_values() if v["F"] <= 36]
    path = _write(tmp_path, "frequency", AXES5, FREQ_COLUMNS, values)
    fig = paper.paper_frequency_figure([store.read_table(path)[0]])
    check_figure(fig)
    assert sum("no fit" in lab for lab in _labels(fig)) == 2
    assert not any("fit b =" in lab for lab in _labels(fig))
    assert fig.legends[0].get_title().get_text().startswith("no fits")
    assert not [line for line in fig.axes[0].get_lines() if line.get_linestyle() == "--"]


def test_critical_figure(tmp_path):
    crit = [{"bc": bc, "direction": "", "slack": s, "drag": d, "method": "linear",
             "F_cr": 10 + s + (bc == "PF"), "F_cr_lo": 9.9 + s + (bc == "PF"),
             "F_cr_hi": 10.1 + s + (bc == "PF"), "E_B0": 20 * s}
            for bc in ("FF", "PF") for s in (0.1, 0.2, 0.3) for d in ("none", "morrison")]
    crit.append({"bc": "cantilever", "direction": "towards-fixed", "slack": np.nan, "drag": "none",
                 "method": "linear", "F_cr": 10.5, "F_cr_lo": 10.4, "F_cr_hi": 10.6, "E_B0": np.nan})
    path = _write(tmp_path, "critical", ("bc", "direction", "slack", "drag", "method"),
                  [("F_cr", "f8", "N/m", ""), ("F_cr_lo", "f8", "N/m", ""), ("F_cr_hi", "f8", "N/m", ""),
                   ("E_B0", "f8", "J", "")], crit)
    table = store.read_table(path)[0]
    check_figure(plots.critical_figure(table))
    check_figure(paper.critical_energy_figure(table))
    check_figure(paper.paper_critical_figure([path]))


def test_basestate_and_static_shapes(tmp_path):
    s = np.linspace(0, 8, 21)
    values, arrays = [], []
    for bc in ("FF", "PF"):
        for sl in (0.1, 0.3, 0.5):
            values.append({"bc": bc, "slack": sl, "direction": "", "drag": "none", "F": 0.0,
                           "E_B": 50 * sl + (bc == "PF"), "max_deflection": sl})
            arrays.append({"x": s * (1 - sl), "y": (1 + sl) * np.sin(np.pi * s / 8), "tension": -s * sl, "s": s})
    path = _write(tmp_path, "basestate", AXES5, [("E_B", "f8", "J", ""), ("max_deflection", "f8", "m", "")],
                  values, arrays)
    table = store.read_table(path)[0]
    by_run = {f"r{i}": a for i, a in enumerate(arrays)}
    check_figure(plots.basestate_figure(table, by_run))
    check_figure(paper.base_shapes_figure(table, by_run))
    values = [{**v, "bc": "PF", "slack": 0.3, "F": F} for v, F in zip(values[:5], (0, 5, 10, 20, 30))]
    path = _write(tmp_path, "basestate", AXES5, [("E_B", "f8", "J", ""), ("max_deflection", "f8", "m", "")],
                  values, arrays[:5], name="static")
    check_figure(paper.static_shapes_figure(store.read_table(path)[0], by_run))


def test_simulate_figures_name_points_by_s_over_L(tmp_path):
    path = _simulate_file(tmp_path)
    _, runs = plots.common.read_runs(path)
    (label, traj), = runs
    assert label == "FF, slack 0.3, F = 20 N/m"
    fig = plots.simulate_figure(traj, label, points=plots.common.s_points(path))
    check_figure(fig)
    labels = _labels(fig)
    assert {"s/L = 0.25", "s/L = 0.5", "s/L = 0.75"} <= set(labels)
    work, stored, residual, _ = fig.axes[:4]
    assert {"E_B (bending)", "E_K (kinetic)"} == {t.get_text() for t in stored.get_legend().get_texts()}
    assert residual.get_yscale() == "linear"
    assert np.abs(energy_residual(traj)).max() < 1e-9
    for fig in (paper.energy_exchange_figure(traj, label, points=POINTS),
                paper.period_shapes_figure(runs), paper.settling_figure(runs)):
        check_figure(fig)


# ----------------------------------------------------------------------------- CLI
def test_plot_names_files_after_the_run_and_writes_pdf(tmp_path):
    path = _simulate_file(tmp_path, n=2, n_t=200)
    result = runner.invoke(app, ["plot", str(path), "-o", str(tmp_path / "figs"), "--format", "pdf"])
    assert result.exit_code == 0, result.stderr
    names = sorted(p.name for p in (tmp_path / "figs").iterdir())
    assert names == ["energy-exchange-FF-slack0.3-F20.pdf", "energy-exchange-PF-slack0.3-F25.pdf",
                     "shapes-over-period.pdf", "simulate-FF-slack0.3-F20.pdf",
                     "simulate-PF-slack0.3-F25.pdf"], names
    assert all(n.endswith(".pdf") for n in names)
    assert (tmp_path / "figs" / names[0]).read_bytes()[:5] == b"%PDF-"
    freq = _write(tmp_path, "frequency", AXES5, FREQ_COLUMNS, _frequency_table_values())
    result = runner.invoke(app, ["plot", str(freq), "-o", str(tmp_path / "svg"), "-f", "svg"])
    assert result.exit_code == 0
    assert sorted(p.name for p in (tmp_path / "svg").iterdir()) == ["frequency-paper.svg", "frequency-vs-F.svg"]


@pytest.mark.parametrize("study", ["frequency", "simulate"])
def test_plot_exits_3_when_every_row_failed(tmp_path, study):
    values = [{"bc": "FF", "direction": "", "slack": 0.3, "drag": "morrison", "F": F} for F in (10.0, 20.0)]
    path = _write(tmp_path, study, AXES5, FREQ_COLUMNS, values, status="failed")
    result = runner.invoke(app, ["plot", str(path), "-o", str(tmp_path / "figs")])
    assert result.exit_code == 3
    assert "nothing to plot" in result.stderr and f"{study}: 0 of 2 rows done (2 failed)" in result.stderr
    assert not (tmp_path / "figs").exists()
    result = runner.invoke(app, ["plot", str(path), "--format", "jpg"])
    assert result.exit_code == 2


def test_animate_writes_a_gif(tmp_path):
    path = _simulate_file(tmp_path, n=3, n_t=120)
    out = tmp_path / "run.gif"
    result = runner.invoke(app, ["animate", str(path), "--point", "1", "-o", str(out), "--fps", "10",
                                 "--max-frames", "12"])
    assert result.exit_code == 0, result.stderr
    with Image.open(out) as im:
        assert im.n_frames == 12 and im.size[0] <= 600
    result = runner.invoke(app, ["animate", str(path), "--point", "r2", "--max-frames", "5"])
    assert result.exit_code == 0 and result.stdout.strip().endswith("simulate-PF-slack0.3-F30.gif")
    assert (tmp_path / "simulate-PF-slack0.3-F30.gif").exists()
    assert runner.invoke(app, ["animate", str(path), "--point", "7"]).exit_code == 2
    assert runner.invoke(app, ["animate", str(path), "-o", str(tmp_path / "x.avi")]).exit_code == 2
    failed = _write(tmp_path, "simulate", AXES5, [], [{"bc": "FF", "direction": "", "slack": 0.3,
                                                       "drag": "none", "F": 1.0}], status="failed",
                    name="failed")
    result = runner.invoke(app, ["animate", str(failed)])
    assert result.exit_code == 3 and "trajectory" in result.stderr


def test_frame_indices_decimate_evenly():
    assert list(frame_indices(5, 200)) == [0, 1, 2, 3, 4]
    idx = frame_indices(2501, 200)
    assert len(idx) == 200 and idx[0] == 0 and idx[-1] == 2500
    assert np.ptp(np.diff(idx)) <= 1


def test_the_checks_catch_a_legend_on_the_data_and_a_shared_colour():
    fig, (ax,) = plots.common.figure()
    x = np.linspace(0, 1, 50)
    ax.plot(x, x, color="C0", label="a")
    ax.plot(x, 1 - x, color="C0", label="b")
    ax.legend(loc="center")
    with pytest.raises(AssertionError, match="covers data"):
        check_legends_off_data(fig)
    with pytest.raises(AssertionError, match="share a colour"):
        check_distinct_colors(fig)

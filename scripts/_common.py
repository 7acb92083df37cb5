"""Shared helpers of the benchmark scripts (not part of rodsweep): output files, timing,
provenance, and the reference scenes of docs/performance.md."""

from __future__ import annotations

import json
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PERF = ROOT / "docs" / "perf"


def provenance(argv) -> dict:
    """Machine and library versions, the command line and the date of a run."""
    import numba
    import scipy
    return {"command": "python " + " ".join(argv), "date": time.strftime("%Y-%m-%d %H:%M:%S"),
            "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__,
            "cpu": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "numba_threads": numba.config.NUMBA_NUM_THREADS,
            "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
            "load_average_1_5_15min": os.getloadavg()}


def _clean(x):
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    return x


def write_json(name: str, data: dict) -> Path:
    PERF.mkdir(parents=True, exist_ok=True)
    path = PERF / name
    path.write_text(json.dumps(_clean(data), indent=1) + "\n")
    print(f"wrote {path.relative_to(ROOT)}")
    return path


def md_table(rows: list[dict], columns: list[str] | None = None, fmt: dict | None = None) -> str:
    """A GitHub markdown table of ``rows`` (dicts); floats to 4 significant digits unless
    ``fmt[column]`` gives a format."""
    if not rows:
        return "(no rows)\n"
    columns = columns or list(rows[0])
    fmt = fmt or {}

    def cell(c, v):
        if v is None:
            return ""
        if isinstance(v, float):
            if not math.isfinite(v):
                return "nan"
            return format(v, fmt.get(c, ".4g"))
        return str(v)

    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    out += ["| " + " | ".join(cell(c, r.get(c)) for c in columns) + " |" for r in rows]
    return "\n".join(out) + "\n"


def write_md(name: str, text: str) -> Path:
    PERF.mkdir(parents=True, exist_ok=True)
    path = PERF / name
    path.write_text(text)
    print(f"wrote {path.relative_to(ROOT)}")
    return path


def best_time(fn, repeat: int = 5, number: int = 1) -> float:
    """Smallest wall time (s) of ``number`` calls of ``fn`` over ``repeat`` trials, per call."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def loglog_slope(x, y) -> float:
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def richardson(f_fine: float, f_coarse: float, ratio: float = 2.0, order: float = 2.0) -> float:
    """Extrapolated limit from two values at steps h and ratio*h, assuming error ~ h^order."""
    return f_fine + (f_fine - f_coarse) / (ratio**order - 1.0)


def figure(nrows=1, ncols=1, size=(7, 4.5)):
    from matplotlib.figure import Figure
    fig = Figure(figsize=size, constrained_layout=True)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def save_fig(fig, name: str) -> Path:
    PERF.mkdir(parents=True, exist_ok=True)
    path = PERF / name
    fig.savefig(path, dpi=110)
    print(f"wrote {path.relative_to(ROOT)}")
    return path

"""What a sweep shows on stderr: progress while it runs (a rich bar on a terminal, plain lines
every few seconds otherwise, nothing with ``--quiet``) and the table of key results at the end."""

from __future__ import annotations

import math
import os
import threading
import time

import numpy as np
from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)
from rich.table import Table

#: the result columns shown in the end-of-sweep table, per study
KEY_COLUMNS = {"critical": ("F_cr", "onset"), "frequency": ("frequency_hz", "amplitude"),
               "basestate": ("E_B", "P_norm", "stability"), "simulate": ("steps", "energy_residual")}
TABLE_ROWS = 40

class _Plain:
    """Progress for a stderr that is not a terminal (batch jobs, pipes): a plain line every
    ``interval`` seconds (env RODSWEEP_PROGRESS_S, default 5) and one at the end."""

    def __init__(self, console: Console, name: str, total: int, interval: float):
        self.console, self.name, self.total, self.interval = console, name, total, interval
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._tick, daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(timeout=1)
        self.report()
        return False

    def _tick(self):
        while not self._stop.wait(self.interval):
            self.report()

    def report(self):
        elapsed = time.monotonic() - self.t0
        left = (f", about {elapsed / self.done * (self.total - self.done):.0f} s left"
                if 0 < self.done < self.total else "")
        self.console.print(f"{self.name}: {self.done}/{self.total} points finished, "
                           f"{self.failed} failed, {elapsed:.0f} s elapsed{left}", highlight=False)

    def advance(self, failed: bool):
        self.done += 1
        self.failed += int(failed)


class _Rich:
    def __init__(self, console: Console, name: str, total: int):
        self.progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), TimeRemainingColumn(), console=console)
        self.name, self.total = name, total

    def __enter__(self):
        self.progress.__enter__()
        self.task = self.progress.add_task(self.name, total=self.total)
        return self

    def __exit__(self, *exc):
        return self.progress.__exit__(*exc)

    def advance(self, failed: bool):
        self.progress.advance(self.task)


class _Silent:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def advance(self, failed: bool):
        pass


def progress(console: Console, name: str, total: int, quiet: bool):
    if quiet:
        return _Silent()
    if console.is_terminal:
        return _Rich(console, name, total)
    try:
        interval = float(os.environ.get("RODSWEEP_PROGRESS_S", "5"))
    except ValueError:
        interval = 5.0
    return _Plain(console, name, total, interval)


def describe(point: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in point.items() if v is not None)


def _fmt(value) -> str:
    if isinstance(value, (float, np.floating)):
        return "" if math.isnan(float(value)) else f"{float(value):.4g}"
    if isinstance(value, np.integer):
        return "" if int(value) == -1 else str(int(value))
    return str(value)


def results_table(console: Console, name: str, spec, table: dict) -> None:
    """A short table of the key results on stderr (axes that vary, key columns, quality)."""
    n = len(table["status"])
    if not n:
        return
    axes = [a for a in spec.point_axes if a in table and len({_fmt(v) for v in table[a]}) > 1]
    keys = [c for c in KEY_COLUMNS.get(name, ()) if c in table]
    if not keys:
        keys = [c for c in table if c not in ("run_id", *spec.point_axes, "status", "message",
                                               "wall_s", "quality")][:2]
    cols = [*axes, *keys, *(["quality"] if "quality" in table else []), "status"]
    t = Table(title=f"{name}: key results", title_justify="left", show_edge=False, pad_edge=False)
    for c in cols:
        t.add_column(c, justify="right" if c in keys else "left")
    for i in range(min(n, TABLE_ROWS)):
        t.add_row(*[_fmt(table[c][i]) for c in cols])
    console.print(t)
    if n > TABLE_ROWS:
        console.print(f"... {n - TABLE_ROWS} more rows: rodsweep export FILE", highlight=False)

"""Fan-out of a study's points with joblib; every point becomes a row and a status.

One joblib task per point (``batch_size=1``), results streamed back as they finish
(``return_as="generator_unordered"``) and written by the parent alone (:mod:`rodsweep.store`).
The study's ``warm_up`` runs in the parent first (and on every Dask worker), so the numba cache
is filled before the workers start. A point that raises becomes ``status="failed"`` with the
message ``"Type: text"``; Ctrl-C marks the points not yet finished ``interrupted`` and keeps
everything written. Results do not depend on ``jobs`` or the backend: each point is computed from
its own parameters only.

Backends: ``loky`` (local processes, ``jobs`` of them; -1 = all cores), ``sequential``
(in-process, for debugging), ``dask`` (with ``scheduler`` an existing cluster's address, else a
``LocalCluster(n_workers=jobs, threads_per_worker=1)`` started for the sweep).
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed, parallel_config
from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)
from rich.text import Text

from rodsweep import studies
from rodsweep.config import Study
from rodsweep.schema import StudyFile
from rodsweep.store import SweepWriter

BACKENDS = ("loky", "dask", "sequential")


class SweepError(Exception):
    """Unusable sweep options (backend, jobs, scheduler)."""


@dataclass(frozen=True)
class Summary:
    """Outcome of :func:`run_study`; ``exit_code`` 0 all done, 3 some failed, 130 interrupted."""

    path: Path
    study: str
    n_points: int
    n_done: int
    n_failed: int
    n_skipped: int
    n_interrupted: int
    wall_s: float

    @property
    def exit_code(self) -> int:
        if self.n_interrupted:
            return 130
        return 3 if self.n_failed else 0

    def line(self) -> str:
        extra = f", {self.n_skipped} already done" if self.n_skipped else ""
        extra += f", {self.n_interrupted} interrupted" if self.n_interrupted else ""
        return (f"{self.path}: {self.study}: {self.n_done}/{self.n_points} done, "
                f"{self.n_failed} failed{extra} ({self.wall_s:.1f} s)")


def _run_one(idx: int, run_point: str, point: dict, model: StudyFile):
    """Worker side: run one point; never raises an Exception. Returns (idx, row, arrays)."""
    t0 = time.perf_counter()
    arrays = None
    try:
        out = studies.resolve(run_point)(dict(point), model)
        if not isinstance(out, dict):
            raise TypeError(f"run_point returned {type(out).__name__}, expected a dict")
        out = dict(out)
        arrays = {k: np.asarray(v) for k, v in (out.pop("_arrays", None) or {}).items()}
        row = {**out, "status": "done", "message": ""}
    except Exception as exc:  # noqa: BLE001 - a failing point is a recorded status, by design
        row = {"status": "failed", "message": f"{type(exc).__name__}: {exc}"}
        arrays = None
    row["wall_s"] = time.perf_counter() - t0
    return idx, row, arrays


def n_workers(jobs: int) -> int:
    """``jobs`` with -1 meaning all cores; SweepError for 0 or < -1."""
    if jobs == -1:
        return os.cpu_count() or 1
    if jobs < 1:
        raise SweepError(f"--jobs must be >= 1 or -1 for all cores (got {jobs})")
    return jobs


@contextmanager
def _backend(backend: str, jobs: int, scheduler: str | None, warm_up):
    if backend == "sequential":
        with parallel_config(backend="sequential"):
            yield
    elif backend == "loky":
        with parallel_config(backend="loky", n_jobs=jobs):
            yield
    else:
        from dask.distributed import Client, LocalCluster  # noqa: PLC0415 - optional dependency
        cluster = None if scheduler else LocalCluster(n_workers=jobs, threads_per_worker=1)
        client = Client(scheduler or cluster)
        try:
            client.run(warm_up)  # fill each worker's numba cache before the first task
            with parallel_config(backend="dask", n_jobs=-1):
                yield
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def _describe(point: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in point.items() if v is not None)


def run_study(study: Study, *, out: str | Path | None = None, jobs: int = 2, backend: str = "loky",
              scheduler: str | None = None, resume: bool = False, quiet: bool = False,
              argv: list[str] | None = None) -> Summary:
    """Run every point of ``study`` and write the results file ``out`` (default: the study's
    ``output.path``). ``resume`` keeps the rows already done in an existing file of the same
    configuration. Raises SweepError for bad options, store.StoreError for an unusable file."""
    if backend not in BACKENDS:
        raise SweepError(f"--backend must be one of {', '.join(BACKENDS)} (got {backend!r})")
    if scheduler and backend != "dask":
        raise SweepError("--scheduler needs --backend dask")
    jobs = n_workers(jobs)
    t0 = time.perf_counter()
    spec = studies.get(study.name)
    points, settings, run_ids = study.points(), study.settings(), study.run_ids()
    path = Path(out) if out is not None else study.output_path()
    settings["output"]["path"] = str(path)
    rows = [{"run_id": rid, **p} for rid, p in zip(run_ids, points)]
    writer = SweepWriter(path, study=study.name, columns=spec.table_columns(), rows=rows,
                         config_text=study.text, config_resolved=study.resolved(), resume=resume,
                         argv=argv)
    todo = [i for i, s in enumerate(writer.statuses()) if s != "done"]
    counts = {"done": 0, "failed": 0}
    finished: set[int] = set()
    try:
        if todo:
            warm_up = studies.resolve(spec.warm_up)
            tw = time.perf_counter()
            warm_up()
            writer.set_attrs(warm_up_s=time.perf_counter() - tw)
            _sweep(writer, spec, todo, points, study.model, jobs, backend, scheduler, warm_up,
                   quiet, counts, finished)
    except KeyboardInterrupt:
        for i in todo:
            if i not in finished:
                writer.write_row(i, {"status": "interrupted", "message": "interrupted by the user"})
    finally:
        wall = time.perf_counter() - t0
        writer.close(wall)
    return Summary(path, study.name, len(points), counts["done"] + len(points) - len(todo),
                   counts["failed"], len(points) - len(todo), len(todo) - len(finished), wall)


def _sweep(writer, spec, todo, points, model, jobs, backend, scheduler, warm_up, quiet, counts,
           finished):
    flat = spec.name == "simulate" and len(points) == 1
    known = set(writer.columns) - {"run_id", *spec.point_axes, "status", "message", "wall_s"}
    progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                        TimeElapsedColumn(), TimeRemainingColumn(),
                        console=Console(stderr=True, log_path=False, quiet=quiet), disable=quiet)
    with progress, _backend(backend, jobs, scheduler, warm_up):
        task = progress.add_task(spec.name, total=len(todo))
        results = Parallel(return_as="generator_unordered", batch_size=1)(
            delayed(_run_one)(i, spec.run_point, points[i], model) for i in todo)
        for idx, row, arrays in results:
            note, units = row.pop("_log", None), row.pop("_units", None)
            unknown = sorted(set(row) - known - {"status", "message", "wall_s"})
            if unknown and row["status"] == "done":
                row = {"status": "failed", "wall_s": row["wall_s"],
                       "message": f"run_point returned unknown columns {unknown}"}
                arrays = None
            writer.write_row(idx, row, arrays, units, flat=flat)
            finished.add(idx)
            counts[row["status"]] += 1
            if note:
                progress.console.log(Text(f"{_describe(points[idx])}: {note}"))
            if row["status"] == "failed":
                progress.console.log(Text(f"failed: {_describe(points[idx])}: {row['message']}",
                                          style="yellow"))
            progress.advance(task)

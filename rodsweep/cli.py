"""Command line: parse, call one library function, print a one-line summary.

Exit codes: 0 every point done, 3 some points failed, 2 bad input (study file, options, results
file), 130 interrupted. Progress and per-point messages go to stderr, summaries and exports to
stdout. One command per registered study (:mod:`rodsweep.studies`), generated from the registry;
matplotlib is imported only when a figure is drawn.
"""

from __future__ import annotations

import csv
import json
import math
import sys
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import typer

from rodsweep import __version__, studies, sweep
from rodsweep.config import ConfigError, load_study
from rodsweep.store import StoreError, read_table
from rodsweep.plots import plot_results
from rodsweep.studies.frequency import power_laws

app = typer.Typer(no_args_is_help=True, add_completion=False,
                  help="Parameter sweeps of a planar elastic rod driven by follower forces.")


class Backend(str, Enum):
    loky = "loky"
    dask = "dask"
    sequential = "sequential"


class Format(str, Enum):
    csv = "csv"
    json = "json"


ConfigArg = Annotated[Path, typer.Argument(help="YAML study file (reference: configs/schema.md).",
                                           show_default=False)]
OutOpt = Annotated[Optional[Path], typer.Option(
    "--out", "-o", help="HDF5 results file. [default: output.path, else <config stem>.h5]",
    show_default=False)]
JobsOpt = Annotated[int, typer.Option("--jobs", "-j", envvar="RODSWEEP_JOBS",
                                      help="Parallel workers (-1 = all cores).",
                                      rich_help_panel="Parallelism")]
BackendOpt = Annotated[Backend, typer.Option(
    "--backend", help="loky: local processes; dask: a Dask cluster; sequential: in-process.",
    rich_help_panel="Parallelism")]
SchedulerOpt = Annotated[Optional[str], typer.Option(
    "--scheduler", help="Address of an existing Dask scheduler, e.g. tcp://head:8786 (with "
    "--backend dask; without it a local cluster of --jobs workers is started).",
    rich_help_panel="Parallelism", show_default=False)]
ResumeOpt = Annotated[bool, typer.Option(
    "--resume", help="Continue OUT: keep the points already done, rerun the others.")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar, no per-point messages.")]


def _fail(lines: list[str]) -> None:
    for line in lines:
        typer.echo(line, err=True)
    raise typer.Exit(2)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"rodsweep {__version__}")
        raise typer.Exit()


@app.callback()
def main(version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                               help="Print the version and exit.")] = False):
    """Parameter sweeps of a planar elastic rod driven by follower forces.

    Each study command reads a YAML study file, runs its points in parallel and writes one HDF5
    results file. Exit codes: 0 all points done, 3 some failed, 2 bad input, 130 interrupted.
    """


def _run(expected: str | None, config: Path, out, jobs, backend, scheduler, resume, quiet):
    try:
        study = load_study(config)
    except ConfigError as exc:
        _fail(exc.problems)
    if expected is not None and study.name != expected:
        _fail([f"{config}: study: this is a '{study.name}' study; run it with "
               f"'rodsweep {study.name} {config}' (got 'rodsweep {expected}')"])
    try:
        summary = sweep.run_study(study, out=out, jobs=jobs, backend=backend.value,
                                  scheduler=scheduler, resume=resume, quiet=quiet, argv=sys.argv)
    except (sweep.SweepError, StoreError) as exc:
        _fail([str(exc)])
    typer.echo(summary.line())
    raise typer.Exit(summary.exit_code)


def _study_command(name: str):
    def command(config: ConfigArg, out: OutOpt = None, jobs: JobsOpt = 2,
                backend: BackendOpt = Backend.loky, scheduler: SchedulerOpt = None,
                resume: ResumeOpt = False, quiet: QuietOpt = False):
        _run(name, config, out, jobs, backend, scheduler, resume, quiet)
    command.__name__ = name
    return command


for _name in studies.names():
    _spec = studies.get(_name)
    app.command(name=_name, help=_spec.help or f"Run a '{_name}' study file.",
                epilog=f"Example: {_spec.example}" if _spec.example else None)(_study_command(_name))


@app.command(epilog="Example: rodsweep run my-study.yaml --backend dask --scheduler tcp://head:8786")
def run(config: ConfigArg, out: OutOpt = None, jobs: JobsOpt = 2,
        backend: BackendOpt = Backend.loky, scheduler: SchedulerOpt = None,
        resume: ResumeOpt = False, quiet: QuietOpt = False):
    """Run whichever study the file names in 'study:'."""
    _run(None, config, out, jobs, backend, scheduler, resume, quiet)


def _cell(value):
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


@app.command(epilog="Example: rodsweep export crit.h5 --format csv > crit.csv")
def export(results: Annotated[Path, typer.Argument(help="HDF5 results file.", show_default=False)],
           format: Annotated[Format, typer.Option("--format", "-f", help="Output format.")] = Format.csv,
           study: Annotated[Optional[str], typer.Option(
               "--study", help="Study group, when the file holds several.")] = None):
    """Print the result table to stdout: CSV (header + rows) or JSON (list of row objects)."""
    try:
        table, _ = read_table(results, study)
    except StoreError as exc:
        _fail([str(exc)])
    names = list(table)
    rows = [[_cell(table[n][i].item() if hasattr(table[n][i], "item") else table[n][i])
             for n in names] for i in range(len(table[names[0]]) if names else 0)]
    if format is Format.json:
        typer.echo(json.dumps([dict(zip(names, r)) for r in rows], indent=1))
        return
    writer = csv.writer(sys.stdout, lineterminator="\n")
    writer.writerow(names)
    writer.writerows([["nan" if v is None else v for v in r] for r in rows])


@app.command(epilog="Example: rodsweep fit freq.h5 --F-min 60")
def fit(results: Annotated[Path, typer.Argument(help="HDF5 results file of a frequency study.",
                                                show_default=False)],
        F_min: Annotated[float, typer.Option("--F-min", help="Smallest F fitted, N/m.")] = 0.0,
        F_max: Annotated[float, typer.Option("--F-max", help="Largest F fitted, N/m.")] = math.inf):
    """Fit frequency ~ F^b per end condition, slack and drag over an F range (periodic rows only);
    prints exponent b +- its standard error beside 5/6 (Morrison scaling) and 4/3 (linear drag)."""
    try:
        table, _ = read_table(results, "frequency")
    except StoreError as exc:
        _fail([str(exc)])
    rows = power_laws(table, F_min=F_min, F_max=F_max)
    if not rows:
        _fail([f"{results}: no curve has two periodic points with {F_min} <= F <= {F_max}"])
    typer.echo("bc          direction         slack  drag      n   F range (N/m)     exponent b")
    for r in rows:
        slack = "" if r["slack"] is None else f"{r['slack']:.3g}"
        typer.echo(f"{r['bc']:11s} {r['direction'] or '':17s} {slack:6s} {r['drag']:9s} {r['n']:2d}"
                   f"   {r['F_lo']:7.3g} - {r['F_hi']:<7.3g}  {r['exponent']:.4f} +- "
                   f"{r['exponent_stderr']:.4f}   (5/6 = 0.8333, 4/3 = 1.3333)")


@app.command(epilog="Example: rodsweep plot crit.h5 -o figures/")
def plot(results: Annotated[Path, typer.Argument(help="HDF5 results file.", show_default=False)],
         out: Annotated[Optional[Path], typer.Option(
             "--out", "-o", help="Directory for the PNG files. [default: <results stem>-plots]",
             show_default=False)] = None):
    """Draw the figures that the file's study groups allow (PNG, headless)."""
    try:
        written = plot_results(results, out or results.with_name(results.stem + "-plots"))
    except StoreError as exc:
        _fail([str(exc)])
    except ImportError as exc:
        _fail([f"plotting needs matplotlib: pip install 'rodsweep[plot]' ({exc})"])
    for path in written:
        typer.echo(str(path))
    if not written:
        _fail([f"{results}: no study group with something to plot"])

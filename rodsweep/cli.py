"""Command line: parse, call one library function, print a one-line summary.

Exit codes: 0 every point done (poor-quality points only warn, unless ``--strict``: 4), 3 some
points failed, 2 bad input (study file, limits, options, results file, missing extra), 1 an
internal error of the backend, 130 interrupted by SIGINT, 143 by SIGTERM (finished rows kept).
Every error is one line on stderr, never a traceback. Progress, the plan, per-point messages
and the table of key results go to stderr; summaries and exports to stdout. One command per
registered study (:mod:`rodsweep.studies`), generated from the registry; matplotlib is
imported only when a figure is drawn.
"""

from __future__ import annotations

import atexit
import csv
import json
import math
import os
import signal
import sys
import threading
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import typer
from typer.core import TyperCommand

from rodsweep import __version__, studies, sweep
from rodsweep.config import ConfigError, load_study
from rodsweep.store import StoreError, read_status, read_table, read_units


class _Command(TyperCommand):
    """Usage line with plain argument names (typer 0.29 writes required ones as ``{name}``)."""

    def collect_usage_pieces(self, ctx):
        return [p[1:-1] if p.startswith("{") and p.endswith("}") else p
                for p in super().collect_usage_pieces(ctx)]


# rich_markup_mode=None: help texts are plain text, so "[default: ...]" is shown, not eaten
app = typer.Typer(no_args_is_help=True, rich_markup_mode=None,
                  help="Parameter sweeps of a planar elastic rod driven by follower forces.")


class Backend(str, Enum):
    auto = "auto"
    loky = "loky"
    threads = "threads"
    dask = "dask"
    sequential = "sequential"


class Format(str, Enum):
    csv = "csv"
    json = "json"


ConfigArg = Annotated[Path, typer.Argument(help="YAML study file (reference: configs/schema.md).",
                                           show_default=False, metavar="CONFIG")]
OutOpt = Annotated[Optional[Path], typer.Option(
    "--out", "-o", help="HDF5 results file. [default: output.path, else <config stem>.h5]",
    show_default=False, metavar="PATH")]
JobsOpt = Annotated[int, typer.Option("--jobs", "-j", envvar="RODSWEEP_JOBS", metavar="N",
                                      help="Parallel workers (-1 = all cores).",
                                      rich_help_panel="Parallelism")]
BackendOpt = Annotated[Backend, typer.Option(
    "--backend", help="auto: loky, or threads of this process when the estimated work would "
    "not pay for starting workers; loky: local processes; threads: --jobs threads of this "
    "process; dask: a Dask cluster; sequential: in-process, one point at a time.",
    rich_help_panel="Parallelism")]
SchedulerOpt = Annotated[Optional[str], typer.Option(
    "--scheduler", help="Address of an existing Dask scheduler, e.g. tcp://head:8786 (with "
    "--backend dask; without it a local cluster of --jobs workers is started).",
    rich_help_panel="Parallelism", show_default=False, metavar="ADDRESS")]
ResumeOpt = Annotated[bool, typer.Option(
    "--resume", help="Continue OUT: keep the points already done, rerun the others.")]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="No plan, progress, per-point "
                                        "messages or results table on stderr.")]
DryRunOpt = Annotated[bool, typer.Option("--dry-run", help="Print the points and the estimated "
                                         "work, then exit 0 without running anything.")]
AllowLargeOpt = Annotated[bool, typer.Option(
    "--allow-large", help="Lift the machine limits (segments, time steps, points, memory; "
    "rodsweep/limits.py) for a study that means them.")]
ForceOpt = Annotated[bool, typer.Option(
    "--force", help="Replace OUT even if it holds another study or configuration, or is not a "
    "results file.")]
StrictOpt = Annotated[bool, typer.Option(
    "--strict", help="Exit 4 when a point finished with poor numerical evidence (quality not ok).")]


#: True in the ``rodsweep`` process itself (:func:`main`), False under a test runner
_STANDALONE = False


def main() -> None:
    """The ``rodsweep`` entry point: the typer app, no signal tracebacks while it exits, and
    no teardown of the interpreter (:func:`_exit_now`). An exception that is not an exit (a
    bug) propagates as usual, with its traceback."""
    global _STANDALONE
    _STANDALONE = True
    try:
        app(prog_name="rodsweep")
        code = 0
    except SystemExit as exc:
        code = exc.code
    finally:
        _ignore_signals()
    _exit_now(code)


def _exit_now(code) -> None:
    """End the process with ``code`` (SystemExit's rules: None is 0, an int itself, anything
    else is printed on stderr and gives 1) the way the interpreter's finalization begins (join
    the non-daemon threads and run the threading exit hooks, which stop loky's executor
    threads; then the atexit handlers, which join multiprocessing's children; then flush stdout
    and stderr), but without its teardown of the modules: once the kernels are loaded, that
    teardown (numba's and LLVM's objects) takes 0.25-0.3 s, a fifth of a small sweep's fixed
    cost (docs/performance.md section 6.10). Whatever a command writes is closed before it
    returns (the results file by the store, figures by savefig and PIL). Without CPython's
    ``threading._shutdown`` / ``atexit._run_exitfuncs``: a normal exit."""
    if code is None:
        code = 0
    elif not isinstance(code, int):
        print(code, file=sys.stderr)
        code = 1
    shutdown_threads = getattr(threading, "_shutdown", None)
    run_atexit = getattr(atexit, "_run_exitfuncs", None)
    if shutdown_threads is None or run_atexit is None:
        sys.exit(code)
    try:
        shutdown_threads()   # CPython's finalization order: threads, then atexit
        run_atexit()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):   # closed or broken pipe: nothing more to write
                pass
        os._exit(code)


def _ignore_signals() -> None:
    """The work is done and written: a late SIGINT/SIGTERM must not print a traceback from the
    interpreter's shutdown (joining loky's threads). Only in the real process."""
    if _STANDALONE:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _fail(lines: list[str]) -> None:
    for line in lines:
        typer.echo(line, err=True)
    raise typer.Exit(2)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"rodsweep {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                               help="Print the version and exit.")] = False):
    """Parameter sweeps of a planar elastic rod driven by follower forces.

    Each study command reads a YAML study file, runs its points in parallel and writes one HDF5
    results file. Exit codes: 0 all points done, 3 some failed, 2 bad input, 4 poor quality
    with --strict, 130 interrupted (SIGINT), 143 terminated (SIGTERM).
    """


def _dry_run(study, jobs: int, backend: str) -> None:
    """The points (one line each, "-" where an axis collapsed) and the plan, on stdout."""
    axes = list(study.spec.point_axes)
    cells = [["#", *axes]] + [[str(i), *("-" if p[a] is None else str(p[a]) for a in axes)]
                              for i, p in enumerate(study.points())]
    widths = [max(len(r[k]) for r in cells) for k in range(len(cells[0]))]
    for r in cells:
        typer.echo("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    typer.echo(sweep.plan(study, jobs, backend))


def _run(expected: str | None, config: Path, out, jobs, backend, scheduler, resume, quiet,
         dry_run=False, allow_large=False, force=False, strict=False):
    try:
        study = load_study(config, allow_large=allow_large)
    except ConfigError as exc:
        _fail(exc.problems)
    if expected is not None and study.name != expected:
        _fail([f"{config}: study: this is a '{study.name}' study; run it with "
               f"'rodsweep {study.name} {config}' (got 'rodsweep {expected}')"])
    try:
        workers = sweep.check_options(backend.value, jobs, scheduler)
        if dry_run:
            _dry_run(study, workers, backend.value)
            return
        summary = sweep.run_study(study, out=out, jobs=jobs, backend=backend.value,
                                  scheduler=scheduler, resume=resume, quiet=quiet, argv=sys.argv,
                                  force=force, strict=strict,
                                  shutdown=not os.environ.get("RODSWEEP_KEEP_WORKERS"))
        _ignore_signals()
    except (sweep.SweepError, StoreError) as exc:
        _fail([str(exc)])
    except Exception as exc:  # noqa: BLE001 - a backend's own failure: one line, exit 1
        typer.echo(f"rodsweep: the sweep stopped: {type(exc).__name__}: {exc}", err=True)
        raise typer.Exit(1) from None
    typer.echo(summary.line())
    raise typer.Exit(summary.exit_code)


def _study_command(name: str):
    def command(config: ConfigArg, out: OutOpt = None, jobs: JobsOpt = 2,
                backend: BackendOpt = Backend.auto, scheduler: SchedulerOpt = None,
                resume: ResumeOpt = False, quiet: QuietOpt = False, dry_run: DryRunOpt = False,
                allow_large: AllowLargeOpt = False, force: ForceOpt = False,
                strict: StrictOpt = False):
        _run(name, config, out, jobs, backend, scheduler, resume, quiet, dry_run, allow_large,
             force, strict)
    command.__name__ = name
    return command


for _name in studies.names():
    _spec = studies.get(_name)
    app.command(name=_name, help=_spec.help or f"Run a '{_name}' study file.", cls=_Command,
                epilog=f"Example: {_spec.example}" if _spec.example else None)(_study_command(_name))


@app.command(cls=_Command,
             epilog="Example: rodsweep run my-study.yaml --backend dask --scheduler tcp://head:8786")
def run(config: ConfigArg, out: OutOpt = None, jobs: JobsOpt = 2,
        backend: BackendOpt = Backend.auto, scheduler: SchedulerOpt = None,
        resume: ResumeOpt = False, quiet: QuietOpt = False, dry_run: DryRunOpt = False,
        allow_large: AllowLargeOpt = False, force: ForceOpt = False, strict: StrictOpt = False):
    """Run whichever study the file names in 'study:'."""
    _run(None, config, out, jobs, backend, scheduler, resume, quiet, dry_run, allow_large, force,
         strict)


ResultsArg = Annotated[Path, typer.Argument(help="HDF5 results file.", show_default=False,
                                            metavar="RESULTS")]


@app.command(cls=_Command, epilog="Example: rodsweep status crit.h5")
def status(results: ResultsArg):
    """Counts by status (and quality) of a results file, also while its sweep runs."""
    try:
        info = read_status(results)
    except StoreError as exc:
        _fail([str(exc)])
    typer.echo(f"{results}: " + (f"being written by a running sweep ({info['writer']})"
                                  if info["writer"] else "no sweep is writing it"))
    for name, s in info["studies"].items():
        counts = ", ".join(f"{n} {k}" for k, n in s["status"].items())
        typer.echo(f"{name}: {s['n_points']} points: {counts}")
        if s.get("quality"):
            typer.echo(f"{name}: quality of the done points: "
                       + ", ".join(f"{n} {k}" for k, n in s["quality"].items()))
        finished = s["finished_utc"] or ("running" if info["writer"] else "not finished "
                                         "(interrupted or killed: --resume continues it)")
        typer.echo(f"{name}: started {s['started_utc']}, finished {finished}")


def _cell(value):
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


@app.command(cls=_Command, epilog="Example: rodsweep export crit.h5 --format csv --units > crit.csv")
def export(results: ResultsArg,
           format: Annotated[Format, typer.Option("--format", "-f", help="Output format.")] = Format.csv,
           study: Annotated[Optional[str], typer.Option(
               "--study", help="Study group, when the file holds several.")] = None,
           units: Annotated[bool, typer.Option(
               "--units", help="CSV: a second header row with each column's units; JSON: an "
               "object {units, rows}.")] = False):
    """Print the result table to stdout: CSV (header + rows) or JSON (list of row objects).
    Works while the sweep runs (the rows finished so far)."""
    try:
        table, _ = read_table(results, study)
        meta = read_units(results, study) if units else {}
    except StoreError as exc:
        _fail([str(exc)])
    names = list(table)
    rows = [[_cell(table[n][i].item() if hasattr(table[n][i], "item") else table[n][i])
             for n in names] for i in range(len(table[names[0]]) if names else 0)]
    if format is Format.json:
        records = [dict(zip(names, r)) for r in rows]
        data = {"units": {n: meta[n][0] for n in names}, "rows": records} if units else records
        typer.echo(json.dumps(data, indent=1))
        return
    writer = csv.writer(sys.stdout, lineterminator="\n")
    writer.writerow(names)
    if units:
        writer.writerow([meta[n][0] for n in names])
    writer.writerows([["nan" if v is None else v for v in r] for r in rows])


@app.command(cls=_Command, epilog="Example: rodsweep fit freq.h5 --F-min 60")
def fit(results: Annotated[Path, typer.Argument(help="HDF5 results file of a frequency study.",
                                                show_default=False, metavar="RESULTS")],
        F_min: Annotated[float, typer.Option("--F-min", help="Smallest F fitted, N/m.")] = 0.0,
        F_max: Annotated[float, typer.Option("--F-max", help="Largest F fitted, N/m.")] = math.inf):
    """Fit frequency ~ F^b per end condition, slack and drag over an F range (periodic rows only);
    prints exponent b +- its standard error beside 5/6 (Morrison scaling) and 4/3 (linear drag)."""
    try:
        table, _ = read_table(results, "frequency")
    except StoreError as exc:
        _fail([str(exc)])
    from rodsweep.studies.frequency import power_laws  # noqa: PLC0415 - numba/scipy: ~1 s per CLI start
    rows = power_laws(table, F_min=F_min, F_max=F_max)
    if not rows:
        _fail([f"{results}: no curve has two periodic points with {F_min} <= F <= {F_max}"])
    typer.echo("bc          direction         slack  drag      n   F range (N/m)     exponent b")
    for r in rows:
        slack = "" if r["slack"] is None else f"{r['slack']:.3g}"
        typer.echo(f"{r['bc']:11s} {r['direction'] or '':17s} {slack:6s} {r['drag']:9s} {r['n']:2d}"
                   f"   {r['F_lo']:7.3g} - {r['F_hi']:<7.3g}  {r['exponent']:.4f} +- "
                   f"{r['exponent_stderr']:.4f}   (5/6 = 0.8333, 4/3 = 1.3333)")


class FigureFormat(str, Enum):
    png = "png"
    pdf = "pdf"
    svg = "svg"


@app.command(cls=_Command, epilog="Example: rodsweep plot crit.h5 -o figures/ --format pdf")
def plot(results: ResultsArg,
         out: Annotated[Optional[Path], typer.Option(
             "--out", "-o", help="Directory for the figure files. [default: <results stem>-plots]",
             show_default=False, metavar="DIR")] = None,
         format: Annotated[FigureFormat, typer.Option(
             "--format", "-f", help="File format of the figures.")] = FigureFormat.png,
         dpi: Annotated[int, typer.Option("--dpi", min=30, max=600,
                                          help="Resolution of PNG files (and of images in PDF/SVG).")] = 120):
    """Draw the figures that the file's study groups allow (PNG, PDF or SVG, headless).
    Exits 3 when the file's studies hold no row to draw (all failed or pending)."""
    from rodsweep.plots import NothingToPlot, plot_results  # noqa: PLC0415 - matplotlib/scipy: ~1.3 s per CLI start
    try:
        written = plot_results(results, out or results.with_name(results.stem + "-plots"),
                               fmt=format.value, dpi=dpi)
    except NothingToPlot as exc:
        typer.echo(str(exc), err=True)
        raise typer.Exit(3) from None
    except StoreError as exc:
        _fail([str(exc)])
    except ImportError as exc:
        _fail([f"plotting needs matplotlib, which is not installed: pip install matplotlib ({exc})"])
    for path in written:
        typer.echo(str(path))
    if not written:
        _fail([f"{results}: no study group with something to plot"])


@app.command(cls=_Command, epilog="Example: rodsweep animate fig4.h5 -o fig4.gif --fps 25")
def animate(results: ResultsArg,
            point: Annotated[Optional[str], typer.Option(
                "--point", "-p", help="Run id or row index of the run. [default: the first run "
                "with a stored trajectory]", show_default=False, metavar="RUN_ID_OR_INDEX")] = None,
            out: Annotated[Optional[Path], typer.Option(
                "--out", "-o", help=".gif (pillow) or .mp4 (needs ffmpeg). "
                "[default: <results stem>-<run>.gif]", show_default=False, metavar="PATH")] = None,
            fps: Annotated[int, typer.Option("--fps", min=1, max=60, help="Frames per second.")] = 20,
            max_frames: Annotated[int, typer.Option(
                "--max-frames", min=2, max=2000, help="Frames at most (the run is decimated evenly).")] = 200,
            trail: Annotated[Optional[float], typer.Option(
                "--trail", min=0.0, help="Show the point paths over the last TRAIL seconds only. "
                "[default: the whole run so far]", show_default=False)] = None,
            dpi: Annotated[int, typer.Option("--dpi", min=30, max=300, help="Resolution.")] = 80):
    """Animate one run of a simulate file: the rod over time with the paths of its tracked
    material points. Exits 3 when no run has a stored trajectory (all failed)."""
    from rodsweep.plots import NothingToPlot  # noqa: PLC0415 - matplotlib only when drawing
    from rodsweep.plots.animate import AnimationError, animate_run  # noqa: PLC0415
    try:
        written = animate_run(results, out, point=point, fps=fps, max_frames=max_frames, trail=trail,
                              dpi=dpi)
    except NothingToPlot as exc:
        typer.echo(str(exc), err=True)
        raise typer.Exit(3) from None
    except (StoreError, AnimationError) as exc:
        _fail([str(exc)])
    except ImportError as exc:
        _fail([f"animating needs matplotlib and pillow: pip install matplotlib pillow ({exc})"])
    typer.echo(str(written))

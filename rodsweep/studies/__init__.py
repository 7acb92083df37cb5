"""Studies: one module per study in this package, and the registry: study name ->
:class:`StudySpec`.

A study is a point function plus the list of sweep axes that define one of its points. Each study
module (``critical``, ``frequency``, ``basestate``, ``simulate``) is the only place that turns a
validated study file into Scene / Solver objects, calls the solve layer and declares its
``COLUMNS``. The registry names them by dotted path and imports them on first use, so that
reading a study file never imports numba (a registry entry is a plug-in point, not an arrow up).

Contract for a point function (``run_point(point, study) -> dict``):

* ``point``: a dict whose keys are exactly ``spec.point_axes``, canonical values after alias
  resolution and collapse (``bc`` in cantilever | FF | PF; ``direction`` towards-fixed |
  away-from-fixed or ``None`` for FF; ``slack`` float or ``None`` for the cantilever; ``drag``
  none | stokes | morrison; ``F`` float N/m; ``method`` linear | bisection);
* ``study``: the frozen, validated :class:`rodsweep.schema.StudyFile` (typed sections ``rod``,
  ``force``, ``solver``, ``perturbation``, ``output``; every default already filled in);
* returns a dict ``{column name: float | int | str}`` covering (a subset of) the module's
  ``COLUMNS``; missing columns stay NaN / -1 / ""; an unknown key fails the point. The optional
  key ``"_arrays"`` maps names to numpy arrays stored per point (``store.write_arrays``);
* may raise any ``Exception``: the sweep records the point as failed with the message.

``COLUMNS`` is a tuple of ``(name, kind, units, long_name)`` with kind in f8 | i8 | str.

Extra studies (used by the test suite's toy study) come from modules named in the environment
variable ``RODSWEEP_STUDY_PLUGINS`` (comma separated); each is imported on first registry access
and calls :func:`register`.
"""

from __future__ import annotations

import importlib
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rodsweep import shared, slots

KINDS = ("f8", "i8", "str")
CATEGORICAL_AXES = ("bc", "direction", "drag", "method")
NUMERIC_AXES = ("slack", "F")


@dataclass(frozen=True)
class Column:
    """One column of a results table: dtype kind (f8 | i8 | str), units (SI, "1" = dimensionless)."""

    name: str
    kind: str
    units: str = ""
    long_name: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"column {self.name!r}: kind must be one of {KINDS} (got {self.kind!r})")


#: point-axis columns the sweep adds in front of the study's own columns
AXIS_COLUMNS = {
    "bc": Column("bc", "str", "", "end conditions (cantilever | FF | PF)"),
    "direction": Column("direction", "str", "", "follower force direction ('' when collapsed)"),
    "slack": Column("slack", "f8", "1", "slack 1 - L_ee/L (NaN for the cantilever)"),
    "drag": Column("drag", "str", "", "drag law"),
    "F": Column("F", "f8", "N/m", "follower force per length"),
    "method": Column("method", "str", "", "critical-force method"),
}
#: bookkeeping columns: run_id first, then the axes, the study columns, then these
STATUS_COLUMNS = (
    Column("status", "str", "", "pending | done | failed | interrupted"),
    Column("message", "str", "", "error message of a failed point"),
    Column("wall_s", "f8", "s", "wall-clock time of the point"),
)
RUN_ID_COLUMN = Column("run_id", "str", "", "hash of the point and the settings")


def call_warm_up(warm_up, points: list[dict], model: str):
    """Call a study's warm-up with what it accepts of ``points`` (the sweep's point dicts) and
    ``model`` (the study file's ``model`` key); returns what it returns."""
    accepts = getattr(warm_up, "__kwdefaults__", None) or {}
    kw = {k: v for k, v in (("points", points), ("model", model)) if k in accepts}
    return warm_up(**kw)


#: whether this process has run a point yet (the first one measures the worker's start-up)
_started = False


def run_one(idx: int, run_point: str, point: dict, study, warm_up: str, parent_pid: int,
            slot_dir: str | None = None):
    """Run one point (in a worker process or in the sweep's own); never raises an Exception.
    Returns ``(idx, row, arrays)``.

    This function is what a worker unpickles, so it lives in this light module: a worker imports
    this package, the schema and the study's own modules, never the sweep, the store (h5py) or
    the progress display (rich). The first point a worker process runs also measures its
    start-up, returned as ``row["_start"]``: ``import_cpu_s`` (CPU seconds of the process before
    the task: interpreter, joblib, the pickled study), ``study_import_s`` (importing the study
    module: numpy/scipy/numba and the kernels' modules) and ``kernels_s`` (loading the compiled
    kernels from numba's cache, by the study's warm-up). ``slot_dir``: the sweep's idle-slot
    tokens (:mod:`rodsweep.slots`), which the point's searches may use, and its shared results
    (:mod:`rodsweep.shared`, in ``slot_dir/shared``); the point's speculative runs are returned
    as ``row["_spec"]`` = (started, wasted)."""
    global _started
    t0 = time.perf_counter()
    start = None
    if not _started and os.getpid() != parent_pid:
        cpu = time.process_time()
        t1 = t0
        try:
            resolve(run_point)
            t1 = time.perf_counter()
            call_warm_up(resolve(warm_up), [point], getattr(study, "model", "planar"))
        except Exception:  # noqa: BLE001 - the point itself will report what is wrong
            pass
        start = {"pid": os.getpid(), "import_cpu_s": cpu, "study_import_s": t1 - t0,
                 "kernels_s": time.perf_counter() - t1}
        t0 = time.perf_counter()
    _started = True
    arrays = None
    spare = slots.Slots(slot_dir) if slot_dir else None
    slots.set_current(spare)
    shared.set_current(shared.Shared(Path(slot_dir) / "shared") if slot_dir else None)
    try:
        out = resolve(run_point)(dict(point), study)
        if not isinstance(out, dict):
            raise TypeError(f"run_point returned {type(out).__name__}, expected a dict")
        out = dict(out)
        arrays = {k: np.asarray(v) for k, v in (out.pop("_arrays", None) or {}).items()}
        row = {**out, "status": "done", "message": ""}
    except Exception as exc:  # noqa: BLE001 - a failing point is a recorded status, by design
        row = {"status": "failed", "message": f"{type(exc).__name__}: {exc}"}
        arrays = None
    finally:
        slots.set_current(None)
        shared.set_current(None)
    row["wall_s"] = time.perf_counter() - t0
    if spare is not None and spare.speculated:
        row["_spec"] = (spare.speculated, spare.wasted)
    if start is not None:
        row["_start"] = start
    return idx, row, arrays


def resolve(dotted: str):
    """Import ``"package.module:attribute"`` and return the attribute."""
    module, _, attr = dotted.partition(":")
    if not attr:
        raise ValueError(f"dotted path must look like 'module:attribute' (got {dotted!r})")
    return getattr(importlib.import_module(module), attr)


@dataclass(frozen=True)
class StudySpec:
    """How to run one study.

    ``run_point``, ``warm_up`` and ``columns_from`` are dotted paths ``"module:attr"``;
    ``axis_defaults`` holds the study-specific defaults of sweep axes as ``(axis, value)`` pairs.
    """

    name: str
    point_axes: tuple[str, ...]
    run_point: str
    columns_from: str
    warm_up: str = "rodsweep.solve.integrate:warm_up"
    #: kernels the study's own warm-up adds to the built-in parts (e.g. "orbits")
    warm_parts: str = ""
    help: str = ""
    example: str = ""
    axis_defaults: tuple[tuple[str, object], ...] = ()

    def __post_init__(self):
        unknown = set(self.point_axes) - set(AXIS_COLUMNS)
        if unknown:
            raise ValueError(f"study {self.name!r}: unknown point axes {sorted(unknown)}")

    def columns(self) -> tuple[Column, ...]:
        """The study's own result columns (imports the physics module)."""
        return tuple(Column(*c) for c in resolve(self.columns_from))

    def table_columns(self) -> tuple[Column, ...]:
        """All columns of the results table: run_id, axes, study columns, status columns."""
        axes = tuple(AXIS_COLUMNS[a] for a in self.point_axes)
        cols = (RUN_ID_COLUMN, *axes, *self.columns(), *STATUS_COLUMNS)
        names = [c.name for c in cols]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"study {self.name!r}: duplicate column names {dup}")
        return cols


_AXES5 = ("bc", "direction", "slack", "drag", "F")
_REGISTRY: dict[str, StudySpec] = {}
_plugins_loaded = False


def register(spec: StudySpec) -> StudySpec:
    """Add (or replace) a study in the registry."""
    _REGISTRY[spec.name] = spec
    return spec


def _load_plugins() -> None:
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for name in filter(None, (m.strip() for m in os.environ.get("RODSWEEP_STUDY_PLUGINS", "").split(","))):
        importlib.import_module(name)


def names() -> tuple[str, ...]:
    """Registered study names, built-ins first."""
    _load_plugins()
    return tuple(_REGISTRY)


def get(name: str) -> StudySpec:
    """The spec of a registered study; KeyError with the allowed names otherwise."""
    _load_plugins()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown study {name!r}; allowed: {', '.join(_REGISTRY)}") from None


register(StudySpec(
    "critical", ("bc", "direction", "slack", "drag", "method"),
    "rodsweep.studies.critical:run_point", "rodsweep.studies.critical:COLUMNS",
    help="Critical follower force F_cr (N/m) per end condition, slack, direction and drag.",
    example="rodsweep critical configs/quickstart.yaml -j 2 -o crit.h5"))
register(StudySpec(
    "frequency", _AXES5, "rodsweep.studies.frequency:run_point",
    "rodsweep.studies.frequency:COLUMNS", axis_defaults=(("F", 20.0),),
    help="Flapping frequency (Hz) against the follower force F above threshold.",
    example="rodsweep frequency configs/smoke-frequency.yaml -j 2 -o freq.h5"))
register(StudySpec(
    "basestate", ("bc", "slack", "direction", "drag", "F"),
    "rodsweep.studies.basestate:run_point", "rodsweep.studies.basestate:COLUMNS",
    axis_defaults=(("F", 0.0),),
    help="Pre-stressed equilibrium shapes (x, y, tension along s) and bending energy per slack.",
    example="rodsweep basestate configs/paper/fig1.yaml -o base.h5"))
register(StudySpec(
    "simulate", _AXES5, "rodsweep.studies.simulate:run_point",
    "rodsweep.studies.simulate:COLUMNS", axis_defaults=(("F", 20.0),),
    help="Time integration of single scenes: energies, shapes and point trajectories.",
    example="rodsweep simulate configs/paper/fig4.yaml -o run.h5"))
register(StudySpec(
    "cycles", ("bc", "direction", "slack", "drag"), "rodsweep.studies.cycles:run_point",
    "rodsweep.studies.cycles:COLUMNS", warm_up="rodsweep.studies.cycles:warm_up",
    warm_parts="orbits",
    help="Branch of periodic orbits (flapping) by shooting and continuation in F, with Floquet "
         "stability: F_off, folds of cycles, Hopf and homoclinic ends (docs/cycles.md).",
    example="rodsweep cycles configs/cycles-smoke.yaml -o cycles.h5"))

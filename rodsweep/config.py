"""Study files: YAML -> a frozen, validated :class:`Study`; sweep expansion and run ids.

The schema (sections, defaults, limits) is :mod:`rodsweep.schema`; this module reads the YAML,
maps every validation error back to its place in the file, checks what needs the registry or
several fields at once, and expands the sweep. The key reference is ``configs/schema.md``.

Every problem is reported as one line ``FILE:LINE:COL: key.path: message (got VALUE)``, collected
in a :class:`ConfigError`. The YAML reader refuses recursive aliases, alias expansion beyond
``limits.YAML_NODES_MAX`` nodes ("billion laughs") and nesting deeper than
``limits.YAML_DEPTH_MAX``; the machine limits of :mod:`rodsweep.limits` (segments, time steps,
points, memory) are checked before the sweep is expanded, unless ``allow_large``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from rodsweep import limits, studies
from rodsweep.names import BC_ALIASES, DIRECTION_ALIASES
from rodsweep.schema import AXIS_DEFAULTS, SECTION_MODELS, TAGS, Range, StudyFile, SweepModel


class ConfigError(Exception):
    """Invalid study file; ``problems`` holds one formatted line per problem."""

    def __init__(self, problems: list[str]):
        super().__init__("\n".join(problems))
        self.problems = list(problems)


# --------------------------------------------------------------------------- the loaded study
def run_id(study: str, point: dict, settings: dict) -> str:
    """16 hex digits of sha256 over the study name, the sorted point and the settings that affect
    the result (everything but ``output.path``)."""
    relevant = {k: v for k, v in settings.items() if k != "output"}
    relevant["output"] = {k: v for k, v in settings["output"].items() if k != "path"}
    blob = json.dumps({"study": study, "point": point, "settings": relevant}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _canonical(axis: str, value: Any) -> Any:
    if axis == "bc":
        return BC_ALIASES[value]
    if axis == "direction":
        return DIRECTION_ALIASES[value]
    if axis in ("slack", "F"):
        return float(value)
    return value


@dataclass(frozen=True)
class Study:
    """A validated study file: ``name``, the source ``text`` and the parsed ``model``."""

    model: StudyFile
    text: str
    source: str = "<string>"

    @property
    def name(self) -> str:
        return self.model.study

    @property
    def spec(self) -> studies.StudySpec:
        return studies.get(self.name)

    def axes(self) -> dict[str, list]:
        """Canonical values per point axis (defaults filled in), in the study's axis order."""
        defaults = {**AXIS_DEFAULTS, **dict(self.spec.axis_defaults)}
        out = {}
        for axis in self.spec.point_axes:
            given = getattr(self.model.sweep, axis)
            given = defaults[axis] if given is None else given
            values = given.values() if isinstance(given, Range) else given
            values = values if isinstance(values, list) else [values]
            out[axis] = [_canonical(axis, v) for v in values]
        return out

    def settings(self) -> dict:
        """The resolved, JSON-able sections passed to every point."""
        m = self.model
        sections = {s: getattr(m, s).model_dump(mode="json") for s in
                    ("rod", "ends", "force", "solver", "perturbation", "output")}
        sections["model"] = m.model
        sections["output"]["path"] = str(self.output_path())
        return sections

    def output_path(self) -> Path:
        """``output.path`` or ``<config stem>.h5``, relative to the working directory."""
        if self.model.output.path:
            return Path(self.model.output.path)
        return Path(Path(self.source).stem + ".h5") if self.source != "<string>" else Path("results.h5")

    def points(self) -> list[dict]:
        """Cartesian product of the axes, collapsed (cantilever: slack None; FF: direction None),
        de-duplicated by run id, in first-occurrence order."""
        axes = self.axes()
        settings = self.settings()
        seen, out = set(), []
        for combo in itertools.product(*axes.values()):
            point = dict(zip(axes, combo))
            if point.get("bc") == "cantilever" and "slack" in point:
                point["slack"] = None
            if point.get("bc") == "FF" and "direction" in point:
                point["direction"] = None
            rid = run_id(self.name, point, settings)
            if rid not in seen:
                seen.add(rid)
                out.append(point)
        return out

    def run_ids(self) -> list[str]:
        settings = self.settings()
        return [run_id(self.name, p, settings) for p in self.points()]

    def axes_given(self, axis: str) -> list:
        """Values of a categorical axis as given (defaults filled in), without expansion."""
        given = getattr(self.model.sweep, axis)
        given = {**AXIS_DEFAULTS, **dict(self.spec.axis_defaults)}.get(axis) if given is None else given
        return given if isinstance(given, list) else [given]

    def work(self) -> Work:
        """The estimated cost of the sweep, from the cost model of :mod:`rodsweep.limits`
        (seconds per step per segment measured by scripts/bench_core.py)."""
        m, name = self.model, self.name
        N, dt, t_end, t_max = m.solver.n_elements, m.solver.dt, m.solver.t_end, m.solver.t_max
        points = self.points()
        n = len(points)
        step_s = limits.STEP_S_PER_SEGMENT * N
        static_s = limits.STATIC_POINT_S * (N / 50)
        linear_s = limits.LINEAR_POINT_S * (N / 50) ** limits.LINEAR_EXPONENT
        state = 5 * N + 2                        # unknowns of the planar rod
        sample = 8 * (2 * state + 9 * (N + 1))   # bytes per saved sample: u, v and derived arrays
        per, worst, run_steps, key, cpu, run_bytes, stored = 0.0, 0.0, 0.0, "t_end", None, 0.0, 0.0
        gil = None    # the part of cpu spent in Python (holding the GIL), not in the kernels
        save = max(m.output.save_dt, dt)
        if name == "simulate":
            per = worst = run_steps = math.ceil(t_end / dt)
            cpu, gil = n * (per * step_s + static_s), n * static_s
            run_bytes = (t_end / save + 1) * sample
            stored = n * (t_end / save + 1) * 8 * (4 * (N + 1) + 3 * len(m.output.points) + 6)
        elif name == "frequency":
            per, worst, run_steps, key = t_end / dt, t_max / dt, t_max / dt, "t_max"
            step3d_s = limits.STEP3D_S_PER_SEGMENT * N
            # model 3d: the run is 3D; auto: the planar run plus (counted always: the common case
            # at slack >= 0.3) the 3D rerun of a planar cycle that fails its out-of-plane check
            # (3D motion settles slowly: its runs are counted to t_max)
            three = worst * step3d_s
            cpu = n * ({"planar": per * step_s, "3d": three}.get(m.model, per * step_s + three)
                       + static_s)
            gil = n * static_s
            run_bytes = (t_max / save + 1) * sample
            stored = n * 4000 * 6 * 8 if m.output.traces else 0.0
        elif name == "critical":
            f = m.force
            # a seeded search (force.seed: linear) takes 4 runs when the prediction holds
            runs = 4 if f.seed == "linear" else 2 + math.ceil(math.log2(max(
                2.0, (f.bracket[1] - f.bracket[0]) / (f.rtol * f.bracket[1]))))
            runs += 10 if f.downward else 0
            n_bis = sum(p.get("method") == "bisection" for p in points)
            if n_bis:
                per_bis, worst_bis = runs * 2 * t_end / dt, runs * t_max / dt
                per, worst, run_steps, key = n_bis * per_bis / n, worst_bis, t_max / dt, "t_max"
                run_bytes = (t_max / save + 1) * sample
            bis_step_s = limits.BISECTION_STEP_FACTOR * step_s
            cpu = n_bis * (runs * 2 * t_end / dt * bis_step_s + static_s) + (n - n_bis) * linear_s
            gil = n_bis * static_s + (n - n_bis) * linear_s
            if f.seed == "linear":    # a seeded row computes its scene's linear onset first
                cpu, gil = cpu + n_bis * linear_s, gil + n_bis * linear_s
            if m.model != "planar":   # the out-of-plane onset of every linear row
                oop = (n - n_bis) * limits.OOP_POINT_S * (N / 50) ** limits.OOP_EXPONENT
                cpu, gil = cpu + oop, gil + oop
        elif name == "cycles":
            c = m.continuation
            # a branch point (shooting, then the Floquet multipliers) at N = 50, dt = 0.01, scaled
            # with the steps of a period; max_points of the 2 x max_points a branch may reach (the
            # smoke configs reach 0.6 max_points); the settle run; the linear onset of the start
            branch_s = limits.CYCLE_POINT_S * (N / 50) * (0.01 / dt)
            onset_s = linear_s if c.F_start is None else 0.0
            cpu = n * (c.max_points * branch_s + c.t_settle / dt * step_s + onset_s)
            gil = n * onset_s
        elif name == "basestate":
            cpu = gil = n * limits.BASESTATE_POINT_S * (N / 200) ** limits.BASESTATE_EXPONENT
            stored = n * 8 * 8 * (N + 1)
        return Work(n_points=n, steps_per_point=float(per), steps_worst=float(worst),
                    steps_per_run=float(run_steps), run_key=key, cpu_s=cpu, run_bytes=float(run_bytes),
                    stored_bytes=float(stored), gil_s=gil)

    def resolved(self) -> dict:
        """Everything the sweep will use, for provenance."""
        return {"study": self.name, "description": self.model.description, "axes": self.axes(),
                "settings": self.settings(), "points": self.points(), "run_ids": self.run_ids()}


# --------------------------------------------------------------------------- loading and errors
def load_study(path: str | Path, *, allow_large: bool = False) -> Study:
    """Read and validate a study file; raise :class:`ConfigError` listing every problem.
    ``allow_large`` lifts the machine limits (not the engine limits)."""
    path = Path(path)
    try:
        if path.is_file() and path.stat().st_size > limits.YAML_BYTES_MAX:
            raise ConfigError([f"{path}: {path.stat().st_size} bytes; a study file may have at most "
                               f"{limits.YAML_BYTES_MAX} (rodsweep.limits.YAML_BYTES_MAX)"])
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError([f"{path}: no such file"]) from None
    except IsADirectoryError:
        raise ConfigError([f"{path}: is a directory, expected a YAML study file"]) from None
    except UnicodeDecodeError:
        raise ConfigError([f"{path}: not a UTF-8 text file, expected a YAML study file"]) from None
    except OSError as exc:
        raise ConfigError([f"{path}: cannot read ({exc.strerror})"]) from None
    return parse_study(text, source=str(path), allow_large=allow_large)


class _Loader(yaml.SafeLoader):
    """SafeLoader whose composer refuses recursive aliases and deep nesting (both would end in
    a RecursionError) and counts the nodes an alias expands to."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth, self._open = 0, []

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open:
                raise yaml.composer.ComposerError(
                    None, None, f"alias *{event.anchor} refers to its own anchor &{event.anchor} "
                    "(a recursive alias)", event.start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > limits.YAML_DEPTH_MAX:
            raise yaml.composer.ComposerError(
                None, None, f"nested deeper than {limits.YAML_DEPTH_MAX} levels "
                "(rodsweep.limits.YAML_DEPTH_MAX)", event.start_mark)
        anchor = getattr(event, "anchor", None)
        self._open.append(anchor)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1
            self._open.pop()


def _expanded_size(node, memo: dict) -> int:
    """Nodes of ``node`` with every alias expanded (memoized: linear in the composed graph)."""
    key = id(node)
    if key not in memo:
        memo[key] = 0   # the loader refused cycles; this guards the recursion anyway
        if isinstance(node, yaml.MappingNode):
            memo[key] = 1 + sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in node.value)
        elif isinstance(node, yaml.SequenceNode):
            memo[key] = 1 + sum(_expanded_size(v, memo) for v in node.value)
        else:
            memo[key] = 1
    return memo[key]


def _compose(text: str, source: str):
    """The YAML node tree of ``text`` and its Python data; ConfigError with FILE:LINE:COL."""
    loader = None
    try:
        loader = _Loader(text)
        root = loader.get_single_node()
        if root is not None:
            size = _expanded_size(root, {})
            if size > limits.YAML_NODES_MAX:
                raise ConfigError([f"{source}:{root.start_mark.line + 1}:{root.start_mark.column + 1}: "
                                   f"<top>: aliases expand to {size} nodes; a study file may have at "
                                   f"most {limits.YAML_NODES_MAX} (rodsweep.limits.YAML_NODES_MAX)"])
        return root, (None if root is None else loader.construct_document(root))
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        raise ConfigError([f"{where}: not valid YAML: {exc.problem or exc}"]) from None
    except yaml.reader.ReaderError as exc:
        before = text[:exc.position]
        line, col = before.count("\n") + 1, len(before) - (before.rfind("\n") + 1) + 1
        char = "NUL byte" if exc.character in (0, "\0") else f"character {exc.character!r}"
        raise ConfigError([f"{source}:{line}:{col}: not valid YAML: {char} is not allowed in a "
                           "YAML file"]) from None
    except yaml.YAMLError as exc:
        raise ConfigError([f"{source}: not valid YAML: {exc}"]) from None
    except RecursionError:
        raise ConfigError([f"{source}: not valid YAML: nested too deeply"]) from None
    finally:
        if loader is not None:
            loader.dispose()


def parse_study(text: str, source: str = "<string>", *, allow_large: bool = False) -> Study:
    """Validate study-file text; ``source`` names it in messages and gives the default output.
    ``allow_large`` lifts the machine limits of :mod:`rodsweep.limits`."""
    root, data = _compose(text, source)
    if root is None:
        raise ConfigError([f"{source}: file is empty; expected a mapping with at least 'study:'"])
    if not isinstance(root, yaml.MappingNode):
        kind = "a list" if isinstance(root, yaml.SequenceNode) else f"the scalar {root.value!r}"
        raise ConfigError([f"{source}:{root.start_mark.line + 1}:{root.start_mark.column + 1}: "
                           f"top level must be a mapping of keys such as 'study:' (got {kind})"])
    problems = _duplicates(root, (), source)
    if problems:
        raise ConfigError(problems)
    try:
        model = StudyFile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError([_format(root, source, e) for e in exc.errors()]) from None
    study = Study(model=model, text=text, source=source)
    problems = [_format(root, source, e) for e in _semantic(study)]
    if not problems:
        problems = [_format(root, source, e) for e in _machine(study, allow_large)]
    if problems:
        raise ConfigError(problems)
    return study


def _semantic(study: Study) -> list[dict]:
    """Cross-field checks pydantic cannot express per field, as pydantic-like error dicts."""
    m = study.model
    if m.study not in studies.names():
        return [{"loc": ("study",), "type": "value", "input": m.study,
                 "msg": f"unknown study; allowed: {', '.join(studies.names())}"}]
    axes = study.spec.point_axes
    errs = []
    for axis in SweepModel.model_fields:
        value = getattr(m.sweep, axis)
        if value is not None and axis not in axes:
            errs.append({"loc": ("sweep", axis), "type": "axis",
                         "msg": f"not an axis of study '{m.study}' (axes: {', '.join(axes)})",
                         "input": _plain(value)})
    if m.force.bracket[1] > m.force.F_max:
        errs.append({"loc": ("force", "F_max"), "type": "value", "input": m.force.F_max,
                     "msg": f"F_max must be >= the upper end of force.bracket ({m.force.bracket[1]})"})
    if m.solver.t_max < m.solver.t_end:
        errs.append({"loc": ("solver", "t_max"), "type": "value", "input": m.solver.t_max,
                     "msg": f"t_max must be >= solver.t_end ({m.solver.t_end} s)"})
    if m.model != "planar" and m.study in ("critical", "basestate") and \
            "bisection" in study.axes().get("method", []):
        errs.append({"loc": ("model",), "type": "value", "input": m.model,
                     "msg": "the 3D checks of the critical study use the linear method (the "
                            "out-of-plane onset along the planar branch); bisection runs the "
                            "planar model only: use model: planar for method: bisection"})
    if m.model != "planar" and m.study not in ("critical", "frequency", "simulate", "basestate"):
        errs.append({"loc": ("model",), "type": "value", "input": m.model,
                     "msg": f"study '{m.study}' runs the planar model only (model: planar)"})
    if _integrates(study) and m.solver.dt * limits.STEPS_MIN > m.solver.t_end * (1 + 1e-9):
        errs.append({"loc": ("solver", "dt"), "type": "value", "input": m.solver.dt,
                     "msg": f"dt must be <= solver.t_end / {limits.STEPS_MIN} = "
                            f"{m.solver.t_end / limits.STEPS_MIN:g} s: a run needs at least "
                            f"{limits.STEPS_MIN} time steps (rodsweep.limits.STEPS_MIN)"})
    return errs


def _integrates(study: Study) -> bool:
    """Whether the study's points run time integrations (so dt and t_end matter)."""
    if study.name in ("simulate", "frequency"):
        return True
    if study.name == "critical":
        return "bisection" in study.axes_given("method")
    return False


def _axis_lengths(study: Study) -> dict[str, int]:
    """Values per point axis, counted without expanding ranges."""
    defaults = {**AXIS_DEFAULTS, **dict(study.spec.axis_defaults)}
    out = {}
    for axis in study.spec.point_axes:
        given = getattr(study.model.sweep, axis)
        given = defaults[axis] if given is None else given
        out[axis] = given.num if isinstance(given, Range) else len(given) if isinstance(given, list) else 1
    return out


def _machine(study: Study, allow_large: bool) -> list[dict]:
    """Machine limits (rodsweep.limits), as pydantic-like errors; none with ``allow_large``."""
    if allow_large:
        return []
    hint = "; pass --allow-large to run it anyway"
    m, errs = study.model, []
    lengths = _axis_lengths(study)
    n_points = math.prod(lengths.values())
    if n_points > limits.POINTS_MAX:
        axis = max(lengths, key=lengths.get)
        errs.append({"loc": ("sweep", axis), "type": "limit", "input": lengths[axis],
                     "msg": f"the sweep has {n_points} points (product of the axes' lengths), more "
                            f"than the limit of {limits.POINTS_MAX} (rodsweep.limits.POINTS_MAX){hint}"})
    N = m.solver.n_elements
    if N > limits.N_MAX:
        errs.append({"loc": ("solver", "n_elements"), "type": "limit", "input": N,
                     "msg": f"more segments than the limit of {limits.N_MAX} "
                            f"(rodsweep.limits.N_MAX; memory and time grow with N){hint}"})
    if errs:     # the sweep is too big to expand, or N makes every estimate meaningless
        return errs
    work = study.work()
    if work.steps_per_run > limits.STEPS_PER_RUN_MAX:
        errs.append({"loc": ("solver", "dt"), "type": "limit", "input": m.solver.dt,
                     "msg": f"one run would take {work.steps_per_run:.3g} time steps "
                            f"({work.run_key} / dt), more than the limit of "
                            f"{limits.STEPS_PER_RUN_MAX:.3g} (rodsweep.limits.STEPS_PER_RUN_MAX){hint}"})
    elif work.steps_total > limits.STEPS_TOTAL_MAX:
        errs.append({"loc": ("sweep",), "type": "limit", "input": work.n_points,
                     "msg": f"the sweep would take about {work.steps_total:.3g} time steps, more "
                            f"than the limit of {limits.STEPS_TOTAL_MAX:.3g} "
                            f"(rodsweep.limits.STEPS_TOTAL_MAX){hint}"})
    if work.run_bytes > limits.RUN_MEMORY_MAX:
        errs.append({"loc": ("output", "save_dt"), "type": "limit", "input": m.output.save_dt,
                     "msg": f"one run would hold {_gb(work.run_bytes)} of saved samples in memory, "
                            f"more than the limit of {_gb(limits.RUN_MEMORY_MAX)} "
                            f"(rodsweep.limits.RUN_MEMORY_MAX); raise save_dt{hint}"})
    if work.stored_bytes > limits.STORED_BYTES_MAX:
        errs.append({"loc": ("output", "save_dt"), "type": "limit", "input": m.output.save_dt,
                     "msg": f"the results file would hold {_gb(work.stored_bytes)} of arrays, more "
                            f"than the limit of {_gb(limits.STORED_BYTES_MAX)} "
                            f"(rodsweep.limits.STORED_BYTES_MAX); raise save_dt{hint}"})
    return errs


def _gb(n: float) -> str:
    return f"{n / 1024**3:.3g} GB"


@dataclass(frozen=True)
class Work:
    """Estimated cost of a sweep (see :meth:`Study.work`): points after collapse; time steps
    per point (typical and worst case); CPU seconds (typical; None when the study is not one of
    the built-ins); bytes one run holds and bytes the file will store; ``gil_s`` the part of
    ``cpu_s`` spent in Python holding the GIL (statics, linear stability), not in the kernels
    (None: unknown)."""

    n_points: int
    steps_per_point: float
    steps_worst: float
    steps_per_run: float
    run_key: str
    cpu_s: float | None
    run_bytes: float
    stored_bytes: float
    gil_s: float | None = None

    @property
    def steps_total(self) -> float:
        return self.n_points * self.steps_per_point

    def wall_s(self, workers: int, threads: bool = False) -> float | None:
        """Typical wall time on ``workers`` parallel workers (points are whole tasks), plus
        their start-up unless they are ``threads`` of the sweep's process. In threads the points
        whose work is Python holding the GIL run one at a time (:func:`rodsweep.sweep.in_threads`),
        so the wall is at least ``gil_s``."""
        if self.cpu_s is None:
            return None
        share = self.cpu_s / max(1, min(workers, self.n_points))
        if threads or workers <= 1:
            return max(share, self.gil_s or 0.0)
        return limits.WORKER_START_S + share

    def line(self, workers: int, threads: bool = False) -> str:
        wall = self.wall_s(workers, threads)
        steps = (f", {self.steps_per_point:.3g} time steps per point (up to {self.steps_worst:.3g})"
                 if self.steps_worst else "")
        n = min(workers, self.n_points)
        where = "on 1 core" if n <= 1 else f"on {n} {'threads' if threads else 'workers'}"
        when = "unknown" if wall is None else f"about {_duration(wall)} {where}"
        return f"{self.n_points} point{'s' * (self.n_points != 1)}{steps}; estimate {when}"


def _duration(s: float) -> str:
    """A duration for the plan line, two significant digits below 10 s: 0.37 s, 1.5 s, 42 s,
    3 min, 2.5 h."""
    if s < 9.95:
        return f"{s:.2g} s"
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def _plain(value):
    return value.model_dump() if isinstance(value, BaseModel) else value


def _duplicates(node, path: tuple, source: str) -> list[str]:
    out = []
    if isinstance(node, yaml.MappingNode):
        first = {}
        for key, value in node.value:
            name = key.value if isinstance(key, yaml.ScalarNode) else str(key.value)
            if name in first:
                where = f"{source}:{key.start_mark.line + 1}:{key.start_mark.column + 1}"
                out.append(f"{where}: {'.'.join(map(str, path + (name,)))}: duplicate key "
                           f"(first at line {first[name] + 1}); each key may appear once")
            else:
                first[name] = key.start_mark.line
            out += _duplicates(value, path + (name,), source)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            out += _duplicates(item, path + (i,), source)
    return out


def _format(root, source: str, err: dict) -> str:
    """``FILE:LINE:COL: key.path: message (got VALUE)`` for one pydantic(-like) error."""
    node, mark, path = root, root.start_mark, []
    for part in err["loc"]:
        if isinstance(node, yaml.MappingNode) and isinstance(part, str):
            hit = [(k, v) for k, v in node.value if k.value == part]
            if hit:
                key, node = hit[0]
                mark = key.start_mark if err["type"] == "extra_forbidden" else node.start_mark
                path.append(part)
                continue
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value):
            node = node.value[part]
            mark, path = node.start_mark, path + [part]
            continue
        if isinstance(part, str) and part not in TAGS and "[" not in part:
            path.append(part)
            break
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        parent = tuple(p for p in path[:-1] if not isinstance(p, int))
        model = SECTION_MODELS.get(parent)
        msg = "unknown key" + (f"; allowed: {', '.join(model.model_fields)}" if model else "")
    elif err["type"] == "missing":
        msg = "required key is missing"
    got = "" if err["type"] == "missing" else f" (got {_show(err.get('input'))})"
    return f"{source}:{mark.line + 1}:{mark.column + 1}: {'.'.join(map(str, path)) or '<top>'}: {msg}{got}"


def _show(value) -> str:
    text = repr(value)
    return text if len(text) <= 70 else text[:67] + "..."

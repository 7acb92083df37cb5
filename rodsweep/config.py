"""Study files: YAML -> frozen, validated :class:`Study`; sweep expansion and run ids.

The complete key reference is ``configs/schema.md``. Loading never imports numba: the rod
defaults and the name aliases below mirror :mod:`rodsweep.model.scene` (``tests/test_config.py``
checks that they agree once the scene module is importable).

Every problem is reported as one line ``FILE:LINE:COL: key.path: message (got VALUE)``, collected
in a :class:`ConfigError`. PyYAML reads YAML 1.1, where ``1e-3`` (no dot) is a *string*: number
fields therefore accept strings that ``float()`` understands.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
import yaml
from pydantic import (BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, StrictBool,
                      Tag, ValidationError, field_validator, model_validator)

from rodsweep import studies
from rodsweep.names import BC_ALIASES, DIRECTION_ALIASES, DRAG_NAMES, METHOD_NAMES

AXIS_DEFAULTS = {"bc": "FF", "direction": "towards-fixed", "slack": 0.3, "drag": "morrison",
                 "F": 20.0, "method": "linear"}
_TAGS = ("scalar", "list", "range")


class ConfigError(Exception):
    """Invalid study file; ``problems`` holds one formatted line per problem."""

    def __init__(self, problems: list[str]):
        super().__init__("\n".join(problems))
        self.problems = list(problems)


def _number(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("Input should be a number, not a boolean")
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            raise ValueError("Input should be a number") from None
    return value


Num = Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False)]
Pos = Annotated[Num, Field(gt=0)]
NonNeg = Annotated[Num, Field(ge=0)]
Fraction = Annotated[Num, Field(ge=0, le=1)]
Slack = Annotated[Num, Field(ge=0, lt=1)]
Int = Annotated[int, Field(strict=True)]
BCName = Literal[tuple(BC_ALIASES)]
DirectionName = Literal[tuple(DIRECTION_ALIASES)]
DragName = Literal[DRAG_NAMES]
MethodName = Literal[METHOD_NAMES]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class _Range(_Model):
    num: Annotated[Int, Field(ge=1)]
    spacing: Literal["linear", "log"] = "linear"

    @model_validator(mode="after")
    def _log_needs_positive(self):
        if self.spacing == "log" and not (self.start > 0 and self.stop > 0):
            raise ValueError("spacing: log needs start > 0 and stop > 0")
        return self

    def values(self) -> list[float]:
        space = np.geomspace if self.spacing == "log" else np.linspace
        return [float(f"{v:.12g}") for v in space(self.start, self.stop, self.num)]


class SlackRange(_Range):
    start: Slack
    stop: Slack


class ForceRange(_Range):
    start: NonNeg
    stop: NonNeg


def _kind(value: Any) -> str:
    return "list" if isinstance(value, list) else "range" if isinstance(value, dict) else "scalar"


def _axis(elem, rng=None):
    parts = [Annotated[elem, Tag("scalar")], Annotated[list[elem], Field(min_length=1), Tag("list")]]
    if rng is not None:
        parts.append(Annotated[rng, Tag("range")])
        return Optional[Annotated[Union[tuple(parts)], Discriminator(_kind)]]
    return Optional[Annotated[Union[tuple(parts)], Discriminator(lambda v: _kind(v) if isinstance(v, list) else "scalar")]]


DEFAULT_N_ELEMENTS = {"basestate": 200}


class RodModel(_Model):
    """Overrides of the paper's Table 1, SI units (mirrors rodsweep.model.scene.Rod)."""

    L: Pos = 8.0
    d: Pos = 0.0096
    m: Pos = 0.2019
    E: Pos = 68.95e9
    G: Pos = 27.58e9
    I: Pos = 4.24e-10
    I3: Pos = 8.48e-10
    Cn: NonNeg = 0.1
    Ct: NonNeg = 0.01
    rho_f: Pos = 1000.0
    rotary_inertia: StrictBool = True


class SweepModel(_Model):
    """Sweep axes; ``None`` means the study default. The sweep is their Cartesian product."""

    bc: _axis(BCName) = None
    direction: _axis(DirectionName) = None
    slack: _axis(Slack, SlackRange) = None
    drag: _axis(DragName) = None
    F: _axis(NonNeg, ForceRange) = None
    method: _axis(MethodName) = None


class ForceModel(_Model):
    bracket: tuple[NonNeg, NonNeg] = (0.5, 40.0)
    rtol: Annotated[Num, Field(gt=0, lt=0.5)] = 0.005
    F_max: Pos = 100.0
    downward: StrictBool = False

    @field_validator("bracket")
    @classmethod
    def _ordered(cls, value):
        if not value[0] < value[1]:
            raise ValueError("bracket must be [lo, hi] with lo < hi (N/m)")
        return value


class SolverModel(_Model):
    #: None: the study's default (basestate 200, which meets 1e-4 against the exact elastica;
    #: 50 for dynamic studies, the knee of the work-precision chart, docs/performance.md)
    n_elements: Optional[Annotated[Int, Field(ge=2)]] = None
    dt: Pos = 0.01
    rho_inf: Fraction = 0.8
    t_end: Pos = 40.0
    t_max: Pos = 400.0
    newton_tol: Pos = 1e-9
    max_newton: Annotated[Int, Field(ge=1)] = 12


class PerturbationModel(_Model):
    amplitude: Num = 1e-3
    duration: Pos = 0.5


class OutputModel(_Model):
    path: Optional[str] = None
    save_dt: Pos = 0.05
    points: Annotated[list[Fraction], Field(min_length=1)] = [0.25, 0.5, 0.75]
    traces: StrictBool = False


class StudyFile(_Model):
    """The whole study file."""

    study: str
    description: str = ""
    rod: RodModel = RodModel()
    sweep: SweepModel = SweepModel()
    force: ForceModel = ForceModel()
    solver: SolverModel = SolverModel()
    perturbation: PerturbationModel = PerturbationModel()
    output: OutputModel = OutputModel()

    @field_validator("study")
    @classmethod
    def _known_study(cls, value):
        if value not in studies.names():
            raise ValueError(f"unknown study; allowed: {', '.join(studies.names())}")
        return value


_SECTION_MODELS = {(): StudyFile, ("rod",): RodModel, ("sweep",): SweepModel,
                   ("force",): ForceModel, ("solver",): SolverModel,
                   ("perturbation",): PerturbationModel, ("output",): OutputModel,
                   ("sweep", "slack"): SlackRange, ("sweep", "F"): ForceRange}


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
            values = given.values() if isinstance(given, _Range) else given
            values = values if isinstance(values, list) else [values]
            out[axis] = [_canonical(axis, v) for v in values]
        return out

    def settings(self) -> dict:
        """The resolved, JSON-able sections passed to every point."""
        m = self.model
        sections = {s: getattr(m, s).model_dump(mode="json") for s in
                    ("rod", "force", "solver", "perturbation", "output")}
        sections["output"]["path"] = str(self.output_path())
        if sections["solver"]["n_elements"] is None:
            sections["solver"]["n_elements"] = DEFAULT_N_ELEMENTS.get(m.study, 50)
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

    def resolved(self) -> dict:
        """Everything the sweep will use, for provenance."""
        return {"study": self.name, "description": self.model.description, "axes": self.axes(),
                "settings": self.settings(), "points": self.points(), "run_ids": self.run_ids()}


# --------------------------------------------------------------------------- loading and errors
def load_study(path: str | Path) -> Study:
    """Read and validate a study file; raise :class:`ConfigError` listing every problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError([f"{path}: no such file"]) from None
    except IsADirectoryError:
        raise ConfigError([f"{path}: is a directory, expected a YAML study file"]) from None
    except UnicodeDecodeError:
        raise ConfigError([f"{path}: not a UTF-8 text file, expected a YAML study file"]) from None
    except OSError as exc:
        raise ConfigError([f"{path}: cannot read ({exc.strerror})"]) from None
    return parse_study(text, source=str(path))


def parse_study(text: str, source: str = "<string>") -> Study:
    """Validate study-file text; ``source`` names it in messages and gives the default output."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark else source
        raise ConfigError([f"{where}: not valid YAML: {exc.problem or exc}"]) from None
    except yaml.YAMLError as exc:
        raise ConfigError([f"{source}: not valid YAML: {exc}"]) from None
    if root is None:
        raise ConfigError([f"{source}: file is empty; expected a mapping with at least 'study:'"])
    if not isinstance(root, yaml.MappingNode):
        kind = "a list" if isinstance(root, yaml.SequenceNode) else f"the scalar {root.value!r}"
        raise ConfigError([f"{source}:{root.start_mark.line + 1}:{root.start_mark.column + 1}: "
                           f"top level must be a mapping of keys such as 'study:' (got {kind})"])
    problems = _duplicates(root, (), source)
    if problems:
        raise ConfigError(problems)
    data = yaml.load(text, Loader=yaml.SafeLoader)
    try:
        model = StudyFile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError([_format(root, source, e) for e in exc.errors()]) from None
    study = Study(model=model, text=text, source=source)
    problems = [_format(root, source, e) for e in _semantic(study)]
    if problems:
        raise ConfigError(problems)
    return study


def _semantic(study: Study) -> list[dict]:
    """Cross-field checks pydantic cannot express per field, as pydantic-like error dicts."""
    m, axes = study.model, study.spec.point_axes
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
    return errs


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
        if isinstance(part, str) and part not in _TAGS and "[" not in part:
            path.append(part)
            break
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        parent = tuple(p for p in path[:-1] if not isinstance(p, int))
        model = _SECTION_MODELS.get(parent)
        msg = "unknown key" + (f"; allowed: {', '.join(model.model_fields)}" if model else "")
    elif err["type"] == "missing":
        msg = "required key is missing"
    got = "" if err["type"] == "missing" else f" (got {_show(err.get('input'))})"
    return f"{source}:{mark.line + 1}:{mark.column + 1}: {'.'.join(map(str, path)) or '<top>'}: {msg}{got}"


def _show(value) -> str:
    text = repr(value)
    return text if len(text) <= 70 else text[:67] + "..."

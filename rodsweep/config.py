"""Study files: YAML -> a frozen, validated :class:`Study`; sweep expansion and run ids.

The schema (sections, defaults, limits) is :mod:`rodsweep.schema`; this module reads the YAML,
maps every validation error back to its place in the file, checks what needs the registry or
several fields at once, and expands the sweep. The key reference is ``configs/schema.md``.

Every problem is reported as one line ``FILE:LINE:COL: key.path: message (got VALUE)``, collected
in a :class:`ConfigError`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from rodsweep import studies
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
                    ("rod", "force", "solver", "perturbation", "output")}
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

"""configs/schema.md cannot drift from the schema: every documented key exists with the
documented default, and every key of every section is documented."""

import math
import re
from pathlib import Path

from rodsweep import schema

DOC = Path(__file__).resolve().parents[1] / "configs" / "schema.md"
SECTIONS = {"rod": schema.RodModel, "force": schema.ForceModel, "solver": schema.SolverModel,
            "perturbation": schema.PerturbationModel, "output": schema.OutputModel,
            "ends": schema.EndsModel}


def _tables() -> dict[str, dict[str, str]]:
    """section -> {key: default text} from the markdown tables under '## `section`' headings."""
    out, section = {}, None
    for line in DOC.read_text().splitlines():
        head = re.match(r"## `(\w+)`", line)
        if head:
            section = head.group(1)
            out.setdefault(section, {})
            continue
        row = re.match(r"\| `(\w+)` \| [^|]* \| ([^|]*) \|", line)
        if section and row:
            out[section][row.group(1)] = row.group(2).strip()
    return out


def _matches(text: str, value) -> bool:
    if isinstance(value, bool):
        return text == str(value).lower()
    if value is None:
        return True   # documented in words (e.g. `<config stem>.h5`)
    if isinstance(value, (int, float)):
        nums = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", text)]
        return any(math.isclose(n, value, rel_tol=1e-12) for n in nums)
    if isinstance(value, (list, tuple)):
        return all(_matches(text, v) for v in value)
    return str(value) in text


def test_every_key_documented_with_its_default():
    doc = _tables()
    for name, model in SECTIONS.items():
        assert name in doc, f"schema.md has no section `{name}`"
        fields = model.model_fields
        assert set(doc[name]) == set(fields), (
            f"{name}: documented {sorted(doc[name])}, schema has {sorted(fields)}")
        for key, field in fields.items():
            default = field.default
            assert _matches(doc[name][key], default), (
                f"{name}.{key}: schema.md says {doc[name][key]!r}, the schema's default is {default!r}")

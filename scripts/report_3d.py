"""Print the tables docs/3d.md quotes, from the HDF5 files of scripts/reproduce_3d.sh alone.

    python scripts/report_3d.py out/3d > /tmp/report_3d.md
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from rodsweep import store


def _fmt(v, nd=4):
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.{nd}g}"
    return str(v)


def _table(path: Path, study: str, cols: list[str]) -> list[str]:
    if not path.exists():
        return [f"({path.name}: not run)"]
    t, _ = store.read_table(path, study)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for i in range(len(t["run_id"])):
        lines.append("| " + " | ".join(_fmt(t[c][i].item() if hasattr(t[c][i], "item") else t[c][i])
                                       for c in cols) + " |")
    return lines


def main(out: Path) -> None:
    freq = ["bc", "direction", "slack", "drag", "F", "model_used", "planar_stable",
            "oop_multiplier_max", "motion", "frequency_hz", "frequency_planar_hz", "frequency2_hz", "amplitude",
            "z_amplitude", "quality", "status"]
    sections = [
        ("critical", "critical", ["bc", "direction", "slack", "drag", "F_cr", "onset", "F_cr_oop",
                                  "onset_oop", "omega_oop", "F_cr_3d", "status"]),
        ("critical-hinge", "critical", ["bc", "slack", "F_cr", "onset", "F_cr_oop", "onset_oop",
                                        "F_cr_3d", "status"]),
        ("fig3-reverse", "basestate", ["bc", "direction", "slack", "F", "max_deflection",
                                       "growth_rate", "oop_growth", "planar_stable", "status"]),
        ("cantilever-onset", "frequency", freq),
        ("cantilever-I1-0.8", "frequency", freq),
        ("cantilever-I1-1.25", "frequency", freq),
        ("prestressed", "frequency", freq),
        ("prestressed-hinge", "frequency", freq),
    ]
    for name, study, cols in sections:
        print(f"\n### {name}\n")
        print("\n".join(_table(out / f"{name}.h5", study, cols)))


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/3d"))

"""Toy study for the infrastructure tests only (no physics).

Registered as study ``toy`` when this module is imported, which happens through
``RODSWEEP_STUDY_PLUGINS=_toy_study`` (see tests/conftest.py). The point function is
deterministic; ``F == 13`` raises; ``F == 7`` / ``F == 8`` finish with quality ``not-steady`` /
``not-periodic`` (the sweep adds the quality column); ``TOY_SLEEP`` (s) slows every point; ``TOY_MARKERS`` names a
directory where each call leaves a file (to count how often points ran).
"""

import os
import time
import uuid
from pathlib import Path

import numpy as np

from rodsweep.studies import StudySpec, register

COLUMNS = (
    ("value", "f8", "N/m", "toy value F (1 + slack) + bc code"),
    ("n_calls", "i8", "1", "toy integer column"),
    ("label", "str", "", "toy string column"),
)
WARMED = []
_BC = {"cantilever": 0.0, "FF": 1.0, "PF": 2.0}


def warm_up():
    WARMED.append(os.getpid())


def run_point(point: dict, study) -> dict:
    if os.environ.get("TOY_MARKERS"):
        Path(os.environ["TOY_MARKERS"], uuid.uuid4().hex).write_text(repr(point))
    time.sleep(float(os.environ.get("TOY_SLEEP", "0")))
    F = point["F"]
    if F == 13.0:
        raise ValueError("unlucky force 13 N/m")
    slack = 0.0 if point["slack"] is None else point["slack"]
    value = F * (1.0 + slack) + _BC[point["bc"]] + study.solver.dt
    quality = {7.0: "not-steady", 8.0: "not-periodic"}.get(F, "ok")
    return {"value": value, "n_calls": int(F), "label": f"{point['bc']}/{point['drag']}",
            "quality": quality,
            "_arrays": {"t": np.linspace(0.0, 1.0, 4), "curve": np.full((4, 2), value)},
            "_units": {"t": "s", "curve": "m"}}


def fail_everything(point: dict, study) -> dict:
    raise KeyboardInterrupt


register(StudySpec("toy", ("bc", "direction", "slack", "drag", "F"), "_toy_study:run_point",
                   "_toy_study:COLUMNS", warm_up="_toy_study:warm_up", axis_defaults=(("F", 1.0),)))
register(StudySpec("toy_interrupt", ("bc", "F"), "_toy_study:fail_everything",
                   "_toy_study:COLUMNS", warm_up="_toy_study:warm_up"))

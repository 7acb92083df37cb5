"""Make the infrastructure tests' toy study (tests/_toy_study.py) available to the registry,
to loky workers and to subprocesses, through RODSWEEP_STUDY_PLUGINS and PYTHONPATH; keep the
loky pool alive between the CLI invocations of one test session (RODSWEEP_KEEP_WORKERS)."""

import os
import sys
from pathlib import Path

TESTS = str(Path(__file__).resolve().parent)
os.environ["RODSWEEP_STUDY_PLUGINS"] = "_toy_study"
os.environ["RODSWEEP_KEEP_WORKERS"] = "1"     # the CLI would stop the loky pool after each sweep
os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [TESTS, os.environ.get("PYTHONPATH")]))
if TESTS not in sys.path:
    sys.path.insert(0, TESTS)


def pytest_configure(config):
    """Fill numba's cache once, in the controlling process, before pytest-xdist starts its
    workers (a cold cache would otherwise be compiled by every worker at once): the planar
    statics and dynamics and the 3D kernels, as a sweep's warm-up does. About 0.5 s when the
    cache is warm, 25-30 s on a fresh checkout."""
    if hasattr(config, "workerinput"):
        return
    from rodsweep.solve.integrate import warm_up
    warm_up(model="3d")

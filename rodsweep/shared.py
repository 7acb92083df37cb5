"""Results that the workers of one sweep share through a folder (standard library only).

Two points of a sweep can need the same expensive intermediate result: a seeded bisection row
and the linear row of the same scene need the same linear onset. Within one process a dictionary
serves (:mod:`rodsweep.studies.critical`); the workers of a local pool are separate processes,
so the sweep gives every task a folder (beside its idle-core tokens, :mod:`rodsweep.slots`) where
a worker that computed such a result leaves it and another worker picks it up. A result is
written under a temporary name and renamed, so a reader never sees half of one. Results are
pure functions of their keys: whether one was computed here or read changes no number. The
folder goes with the sweep; Dask workers on other machines get none.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
import threading
from pathlib import Path

_local = threading.local()


def current() -> "Shared | None":
    """The shared results of the sweep whose point this thread runs (set by
    :func:`rodsweep.studies.run_one`; per thread, as :func:`rodsweep.slots.current`), or None."""
    return getattr(_local, "shared", None)


def set_current(value: "Shared | None") -> None:
    _local.shared = value


class Shared:
    """A folder of pickled results by key (a string); ``hits`` counts the results read."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.hits = 0

    def _path(self, key: str) -> Path:
        return self.root / (hashlib.sha1(key.encode()).hexdigest() + ".pkl")

    def get(self, key: str):
        """The result stored under ``key``, or None."""
        try:
            with open(self._path(key), "rb") as f:
                value = pickle.load(f)
        except (OSError, EOFError, pickle.UnpicklingError):
            return None
        self.hits += 1
        return value

    def put(self, key: str, value) -> None:
        """Store ``value`` under ``key`` (nothing when the folder is gone: the sweep ended)."""
        try:
            self.root.mkdir(exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=self.root, suffix=".tmp")
            with os.fdopen(fd, "wb") as f:
                pickle.dump(value, f)
            os.replace(tmp, self._path(key))
        except OSError:
            pass

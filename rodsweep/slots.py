"""Idle CPU slots that a sweep lends to the points still running (standard library only).

A sweep over ``jobs`` workers has idle cores once fewer points than workers are left: at the end
of every sweep, and all along in a sweep of one long point. The sweep then puts one *token* per
idle worker into a folder (:class:`SlotPool`); a point's search that can use a second core
(:class:`rodsweep.solve.speculate.Speculator`) takes a token before it starts a run on it and
puts it back after (:class:`Slots`). A token is a file; taking one is an atomic rename, so the
workers of a loky pool (separate processes on this machine) share the tokens without a server.
Tokens only ever become more: a sweep never starts a point again once it has lent a slot.
Dask workers on other machines get no folder, so they never speculate.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import threading
from pathlib import Path

_local = threading.local()


def current() -> "Slots | None":
    """The slots of the point this thread runs (set by :func:`rodsweep.studies.run_one`; per
    thread, since the ``threads`` backend runs several points in one process), or None."""
    return getattr(_local, "slots", None)


def set_current(value: "Slots | None") -> None:
    _local.slots = value


class Slots:
    """The tokens in ``root``: :meth:`acquire` never blocks."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        #: runs started on a token, and those of them the search never used
        self.speculated = 0
        self.wasted = 0

    def record(self, speculated: int, wasted: int) -> None:
        """Count one search's speculative runs (called by the Speculator when it closes)."""
        self.speculated += speculated
        self.wasted += wasted

    def acquire(self) -> Path | None:
        """A token (the path it was renamed to), or None when none is free."""
        try:
            names = sorted(n for n in os.listdir(self.root) if n.startswith("free-"))
        except OSError:
            return None
        for name in names:
            busy = self.root / f"busy-{name[5:]}-{os.getpid()}-{threading.get_ident()}"
            try:
                os.rename(self.root / name, busy)
            except OSError:
                continue          # another thread or process took it first
            return busy
        return None

    def release(self, token: Path) -> None:
        """Put a token back (nothing when its sweep has ended and removed the folder)."""
        try:
            os.rename(token, self.root / f"free-{token.name.split('-')[1]}")
        except OSError:
            pass


class SlotPool:
    """The sweep's side: a fresh folder of tokens, :meth:`lend` to add tokens up to a count,
    :meth:`close` to remove it all."""

    def __init__(self):
        self.root = Path(tempfile.mkdtemp(prefix="rodsweep-slots-"))
        self.lent = 0

    def lend(self, n: int) -> None:
        """Make ``n`` tokens exist in all (never fewer than already lent)."""
        for k in range(self.lent, n):
            (self.root / f"free-{k}").touch()
        self.lent = max(self.lent, n)

    def close(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)

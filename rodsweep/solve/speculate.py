"""Speculative execution of a deterministic search over expensive runs, on idle CPU slots.

A search such as the bisection of :mod:`rodsweep.solve.critical` asks for one run at a time
(``run(F) -> evidence``), and which force it asks for next depends only on the verdicts of the
runs so far. While one run is in progress, an idle slot can already compute a run the search
may ask for next. Which forces those are is found by *replaying* the search from its start with
the verdicts known so far and assumed verdicts for the runs not yet finished: the first force the
replay asks for and that nobody has computed is a candidate. Candidates are taken shallowest
first (one assumed verdict before two), the more likely verdict first (``prefer``).

The search consumes only the runs it asks for, in its own order (:meth:`Speculator.get`), and a
run is a pure function of its force, so the search's result, its evidence and its run count are
the same with or without speculation and with any number of slots: speculation changes only
*when* a run's result is ready. Runs computed for a branch the search did not take are wasted
CPU (counted in :attr:`Speculator.wasted`) and are told to stop at their next check.

Slots (``spare``) are an object with ``acquire() -> token | None`` (never blocks) and
``release(token)``: the sweep lends a slot while it has fewer points running than workers
(:mod:`rodsweep.slots`). Without ``spare`` every run happens in the caller's thread, as a plain
call. Runs happen in threads: the integration kernels release the GIL (``nogil``), so threads
use separate cores. (A k-section search, k forces per stage for k slots, would use the slots
as well, but it tries other forces with other slot counts, and so gives other results.)
"""

from __future__ import annotations

import threading
from typing import Callable

#: how often (s) a waiting search looks for a newly idle slot
POLL_S = 0.05


class _Replay(Exception):
    """The replayed search asked for a force with no known or assumed verdict."""

    def __init__(self, F: float):
        super().__init__(F)
        self.F = F


class _Assumed:
    """Evidence with an assumed verdict, for replays only."""

    __slots__ = ("F", "verdict")

    def __init__(self, F: float, verdict: str):
        self.F, self.verdict = F, verdict


class Speculator:
    """Runs of ``evaluate(F, stop) -> evidence`` for a search ``search(run)``.

    ``evaluate`` must be deterministic in F; ``stop`` is a callable that turns True when the
    run is no longer wanted (the evaluation may return anything then). ``verdicts``: the
    outcomes a run can have that steer the search; ``prefer(F)``: the verdict to assume first
    for F (default: ``verdicts`` in order); ``depth``: how many verdicts a replay may assume.
    Use as a context manager (leaving it stops the speculative runs still going)."""

    def __init__(self, evaluate: Callable, search: Callable, spare=None, *,
                 verdicts=("stable", "flapping"), prefer: Callable | None = None, depth: int = 3):
        self.evaluate, self.search, self.spare = evaluate, search, spare
        self.verdicts, self.prefer, self.depth = tuple(verdicts), prefer, depth
        self._done: dict[float, object] = {}
        self._errors: dict[float, BaseException] = {}
        self._running: dict[float, threading.Event] = {}   # force -> its stop flag
        self._own: float | None = None     # the force running on the search's own slot
        self._asked: set[float] = set()
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self._closed = False
        self._speculative: set[float] = set()
        #: runs started on a spare slot, and those the search never asked for
        self.speculated = 0
        self.wasted = 0

    def __enter__(self) -> "Speculator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Stop every run still going (they return at their next check) and count the
        speculative runs the search never asked for."""
        with self._lock:
            self._closed = True
            for ev in self._running.values():
                ev.set()
            self.wasted = self.speculated - len(self._asked & self._speculative)
        if self.spare is not None and hasattr(self.spare, "record"):
            self.spare.record(self.speculated, self.wasted)

    # ----------------------------------------------------------------------------- the search
    def get(self, F: float):
        """The run at F, computed here or taken from a slot that computed (or is computing) it.
        What the search calls as its ``run``."""
        F = float(F)
        if self.spare is None:
            self._asked.add(F)
            return self.evaluate(F, _never)
        with self._lock:
            self._asked.add(F)
        while True:
            with self._lock:
                if F in self._done:
                    return self._done[F]
                if F in self._errors:
                    raise self._errors[F]
                if F not in self._running and self._own is None:
                    self._start(F, token=None)
            if F not in self._running:
                # the own slot runs a guess: F takes a spare slot, else runs beside it
                token = self.spare.acquire()
                with self._lock:
                    if F in self._running or F in self._done or F in self._errors:
                        if token is not None:
                            self.spare.release(token)
                    else:
                        self._start(F, token=token, own=False)
            self._fill()
            with self._lock:
                if F not in self._done and F not in self._errors and F in self._running:
                    self._changed.wait(POLL_S)

    # ----------------------------------------------------------------------------- internals
    def _start(self, F: float, token, own: bool = True) -> None:
        """(lock held) run F in a thread, on the spare slot ``token`` or (None) the search's own
        slot (``own`` False: beside it, holding no slot)."""
        stop = threading.Event()
        self._running[F] = stop
        if token is None and own:
            self._own = F
        if F not in self._asked:
            self.speculated += 1
            self._speculative.add(F)
        threading.Thread(target=self._work, args=(F, stop, token), daemon=True).start()

    def _work(self, F: float, stop: threading.Event, token) -> None:
        try:
            result, error = self.evaluate(F, stop.is_set), None
        except BaseException as exc:  # noqa: BLE001 - handed to the search when it asks for F
            result, error = None, exc
        finally:
            if token is not None:
                self.spare.release(token)
        with self._lock:
            self._running.pop(F, None)
            if self._own == F:
                self._own = None
            if not stop.is_set():
                if error is None:
                    self._done[F] = result
                else:
                    self._errors[F] = error
            self._changed.notify_all()

    def _fill(self) -> None:
        """Stop the runs the search can no longer ask for, then give the search's own slot (when
        the search waits for a run on a spare one) and every idle spare slot the best candidate."""
        while not self._closed:
            with self._lock:
                tree = list(self._walk())          # one replay of the tree per round
                for F, stop in self._running.items():
                    if F not in tree and F not in self._asked:
                        stop.set()
                F = next((G for G in tree if G not in self._done and G not in self._running
                          and G not in self._errors), None)   # the shallowest nobody computed
                if F is None:
                    return
                if self._own is None:
                    self._start(F, token=None)
                    continue
            token = self.spare.acquire()
            if token is None:
                return
            with self._lock:
                if self._closed or F in self._done or F in self._running:
                    self.spare.release(token)
                    continue
                self._start(F, token)

    def _next_query(self, assumed: tuple) -> float | None:
        """(lock held) the first force a replay of the search asks for beyond the known runs
        and the ``assumed`` verdicts (None: the search ends first)."""
        it = iter(assumed)

        def run(F):
            F = float(F)
            if F in self._done:
                return self._done[F]
            v = next(it, None)
            if v is None:
                raise _Replay(F)
            return _Assumed(F, v)
        try:
            self.search(run)
        except _Replay as r:
            return r.F
        except Exception:  # noqa: BLE001 - a replay that fails on assumed evidence: no candidate
            return None
        return None

    def _order(self, F: float) -> tuple:
        if self.prefer is None:
            return self.verdicts
        first = self.prefer(F)
        return (first, *[v for v in self.verdicts if v != first])

    def _walk(self):
        """(lock held) the forces of the search tree beyond the known runs, shallowest first,
        the preferred verdict first: the next query, then those after each assumed verdict."""
        frontier = [()]
        for _ in range(self.depth + 1):
            nxt = []
            for assumed in frontier:
                F = self._next_query(assumed)
                if F is None:
                    continue
                yield F
                nxt += [(*assumed, v) for v in self._order(F)]
            frontier = nxt


def _never() -> bool:
    return False

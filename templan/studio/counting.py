"""Counting a domain's valid plans for the studio, in background threads.

The number of valid plans of a domain with state preconditions can take
long to count (:meth:`templan.domain.Domain.count` is exponential in the
worst case).  The studio never waits for it: a :class:`Counter` counts in
a daemon thread with a time budget, one count per model (cached), and
says ``counting`` meanwhile, then ``exact``, or ``at_least`` with a proven
lower bound when the budget ran out.

The thread counts on its own copy of the domain, so no search state is
shared with the planner's questions; it tries with growing budgets, each
keeping what the previous attempts computed, and stops between two if the
model it counts for is no longer the studio's (it resumes if the model
comes back).  A daemon thread never keeps the process alive, so Ctrl+C
stops the server at once even while a count runs.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..errors import BudgetExceededError

if TYPE_CHECKING:  # pragma: no cover
    from ..domain import Domain

__all__ = ["Counter", "Count", "count_fields"]

#: Time budgets of the attempts, in seconds (each keeps what the ones before computed).
STEPS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)

#: Counts kept (one per model seen), the most recent last.
CACHE = 32

#: Counts with more digits than this are sent as text only (``count`` is null).
MAX_DIGITS = 4000


def _digits(count: int) -> str | None:
    """`count` in decimal, or None when it is too long to send."""
    return str(count) if count.bit_length() <= MAX_DIGITS * 3 else None


def count_fields(count: int) -> dict[str, Any]:
    """``count`` (a decimal string, None when huge), ``count_text``, ``status``, ``lower_bound``.

    Examples
    --------
    >>> count_fields(24)
    {'count': '24', 'count_text': '24 valid plans', 'status': 'exact', 'lower_bound': None}
    """
    from ..explain import plan_count_text

    return {
        "count": _digits(count),
        "count_text": plan_count_text(count),
        "status": "exact",
        "lower_bound": None,
    }


class Count:
    """One count of valid plans: exact, under way, or only bounded.

    Attributes
    ----------
    status : str
        ``"exact"`` (`value` is the count), ``"counting"`` (a thread is at
        it; `lower` is a proven lower bound or None), ``"at_least"`` (the
        budget ran out; `lower`), or ``"error"`` (`message` says why).
    """

    __slots__ = ("done", "lower", "message", "seconds", "started", "status", "thread", "value")

    def __init__(self) -> None:
        self.status = "counting"
        self.value: int | None = None
        self.lower: int | None = None
        self.message = ""
        self.seconds = 0.0
        self.thread: threading.Thread | None = None
        self.done = threading.Event()  # set when the thread is over, whatever the outcome
        self.started = 0.0  # time.monotonic() when the thread counting now started

    def wait(self, timeout: float | None) -> bool:
        """Wait for the thread counting now to be over; True if it is (or none runs)."""
        if self.thread is None:
            return True
        return self.done.wait(timeout)

    def fields(self) -> dict[str, Any]:
        """``count``, ``count_text``, ``status`` and ``lower_bound``, as the state sends them."""
        from ..explain import plan_count_text

        status = self.status
        if status == "exact":
            assert self.value is not None
            return count_fields(self.value)
        lower = self.lower
        if status == "counting":
            text = "counting…"
            if lower:
                text = f"counting… at least {plan_count_text(lower)} so far"
        elif status == "at_least":
            text = f"at least {plan_count_text(lower)}" if lower else "too many plans to count"
            text += f" (not counted to the end in {self.seconds:.0f} s)"
        else:
            text = f"not counted: {self.message}"
        return {
            "count": None,
            "count_text": text,
            "status": status,
            "lower_bound": None if lower is None else _digits(lower),
        }


class Counter:
    """Counts valid plans in daemon threads, one count per key (a model), cached.

    Parameters
    ----------
    seconds : float
        The budget of one count, over all its attempts.

    Examples
    --------
    >>> from templan.domain import Domain
    >>> counter = Counter(seconds=5)
    >>> data = {"actions": {"a": {}, "b": {}, "c": {"after": ["a"]}}}
    >>> entry = counter.get("<any>", lambda: Domain.from_dict(data))
    >>> entry.wait(5), entry.status, entry.value
    (True, 'exact', 3)
    """

    def __init__(self, seconds: float):
        self._seconds = seconds
        self._lock = threading.Lock()
        self._cache: OrderedDict[str, Count] = OrderedDict()
        self._wanted: str | None = None
        self._closed = False

    def get(self, key: str, domain: Callable[[], Domain]) -> Count:
        """The count for `key`, started in the background if it is not known yet.

        `domain` makes the domain to count (a copy, built in the thread).
        `key` becomes the one wanted: a count for another key stops at its
        next attempt.
        """
        with self._lock:
            self._wanted = key
            entry = self._cache.get(key)
            if entry is None:
                entry = Count()
                self._cache[key] = entry
                while len(self._cache) > CACHE:
                    self._cache.popitem(last=False)
            else:
                self._cache.move_to_end(key)
            if entry.status == "counting" and entry.thread is None and not self._closed:
                entry.done = threading.Event()
                entry.started = time.monotonic()
                entry.thread = threading.Thread(
                    target=self._run,
                    args=(key, entry, domain, entry.done),
                    name="templan-studio-count",
                    daemon=True,  # never keeps the process alive: Ctrl+C stops at once
                )
                entry.thread.start()
            return entry

    def want(self, key: str | None) -> None:
        """Say which key the studio shows now (counts for others stop)."""
        self._wanted = key

    def close(self) -> None:
        """Stop every count at its next attempt."""
        self._closed = True

    def _run(
        self, key: str, entry: Count, make: Callable[[], Domain], done: threading.Event
    ) -> None:
        """Count with growing budgets until done, out of budget, or no longer wanted."""
        started = time.monotonic()
        try:
            domain = make()
            stopped = True
            for step in STEPS:
                left = self._seconds - (time.monotonic() - started)
                if self._closed or self._wanted != key:
                    break
                if left <= 0:
                    stopped = False
                    break
                try:
                    value = domain.count(max_seconds=min(step, left))
                except BudgetExceededError as err:
                    if err.lower_bound is not None:
                        entry.lower = max(entry.lower or 0, err.lower_bound)
                    continue
                entry.value = value
                entry.seconds = time.monotonic() - started
                entry.status = "exact"
                return
            else:
                stopped = False
            entry.seconds = time.monotonic() - started
            if not stopped:  # out of budget; a count stopped for another model resumes later
                entry.status = "at_least"
        except Exception as err:  # never die silently: the page shows why
            entry.message = f"{type(err).__name__}: {err}"
            entry.status = "error"
        finally:
            with self._lock:
                entry.thread = None
            done.set()

"""Work budgets for the searches of a domain: states explored, seconds spent.

Every search that can grow exponentially (counting, enumerating, sampling
and planning with state preconditions, teaching under a domain) takes a
:class:`Budget` and calls :meth:`Budget.spend` once per search state; when
the budget runs out it raises :class:`~templan.errors.BudgetExceededError`,
which says how far the search got.
"""

from __future__ import annotations

import time

from ..errors import BudgetExceededError

__all__ = ["Budget", "check_budget_args"]

_CLOCK_EVERY = 512  # states between two looks at the clock


def check_budget_args(max_states: object, max_seconds: object) -> None:
    """Raise TypeError/ValueError for a bad `max_states` or `max_seconds` (at the call)."""
    if max_states is not None:
        if isinstance(max_states, bool) or not isinstance(max_states, int):
            raise TypeError(f"max_states must be an int or None, not {type(max_states).__name__}")
        if max_states < 1:
            raise ValueError(f"max_states must be >= 1, not {max_states}")
    if max_seconds is not None:
        if isinstance(max_seconds, bool) or not isinstance(max_seconds, (int, float)):
            raise TypeError(
                f"max_seconds must be a number or None, not {type(max_seconds).__name__}"
            )
        if not max_seconds > 0:
            raise ValueError(f"max_seconds must be > 0, not {max_seconds}")


class Budget:
    """A countdown of search states and seconds (internal).

    Parameters
    ----------
    operation : str
        What is being computed, for the error message (``"count"``).
    max_states : int, optional
        States the search may explore; None for no limit.
    max_seconds : float, optional
        Seconds it may take; None for no limit.  The clock is read every
        512 states, so the overrun is a fraction of a millisecond.

    Examples
    --------
    >>> b = Budget("count", max_states=2)
    >>> b.spend(); b.spend()
    >>> b.spend()  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    templan.errors.BudgetExceededError: count stopped after 3 states ... (raise max_states=2)
    """

    __slots__ = (
        "_next_clock",
        "deadline",
        "max_seconds",
        "max_states",
        "operation",
        "start",
        "states",
    )

    def __init__(
        self, operation: str, max_states: int | None = None, max_seconds: float | None = None
    ):
        check_budget_args(max_states, max_seconds)
        self.operation = operation
        self.max_states = max_states
        self.max_seconds = max_seconds
        self.states = 0
        self.start = time.perf_counter()
        self.deadline = None if max_seconds is None else self.start + max_seconds
        self._next_clock = _CLOCK_EVERY

    @property
    def unlimited(self) -> bool:
        """True when neither states nor seconds are limited."""
        return self.max_states is None and self.max_seconds is None

    def spend(self, states: int = 1) -> None:
        """Count `states` more explored states; raise when the budget is gone."""
        self.states += states
        if self.max_states is not None and self.states > self.max_states:
            raise self.error()
        if self.deadline is not None and self.states >= self._next_clock:
            self._next_clock = self.states + _CLOCK_EVERY
            if time.perf_counter() > self.deadline:
                raise self.error()

    def error(self, lower_bound: int | None = None) -> BudgetExceededError:
        """The error that says how far the search got."""
        return BudgetExceededError(
            self.operation,
            states=self.states,
            seconds=time.perf_counter() - self.start,
            max_states=self.max_states,
            max_seconds=self.max_seconds,
            lower_bound=lower_bound,
        )

"""What a plan costs: action costs, travel between locations, transitions.

A domain file may give each action a ``cost:`` and a ``location:``, a
``distances:`` table between locations (symmetric), a ``start:`` location,
and ``transitions:``, an extra cost when one action directly follows
another.  The cost of a plan is

* the sum of its actions' costs,
* plus the travel: the robot starts at ``start`` (or, without it, at the
  first location it needs), and before each action with a location it moves
  there, paying the distance; an action without a location happens wherever
  the robot is,
* plus ``transitions[a][b]`` for every ``a`` directly followed by ``b``.

Costs are exact: numbers are kept as fractions of their decimal text, so
``0.1 + 0.2`` is ``0.3`` and ties are real ties.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:  # pragma: no cover
    from .core import Action

__all__ = ["Costs", "CostedPlan", "exact", "as_number"]


class CostedPlan(NamedTuple):
    """A plan and what it costs (see :meth:`templan.domain.Domain.best_plans`)."""

    cost: int | float
    plan: tuple[str, ...]


def exact(value: Any) -> Fraction:
    """A number as an exact fraction (a float by its shortest decimal text)."""
    if isinstance(value, Fraction):
        return value
    if isinstance(value, float):
        return Fraction(repr(value))
    return Fraction(value)


def as_number(value: Fraction) -> int | float:
    """An exact cost for people and JSON: an int when whole, else a float."""
    if value.denominator == 1:
        return int(value)
    return float(value)


@dataclass(frozen=True)
class Costs:
    """The cost keys of a domain (internal; read through :class:`Domain`).

    Attributes
    ----------
    distances : dict
        ``(a, b)`` with ``a <= b`` -> distance between locations a and b.
    start : str or None
        Where the robot starts.
    transitions : dict
        ``(first, then)`` -> extra cost when `then` directly follows `first`.
    """

    distances: Mapping[tuple[str, str], Any] = field(default_factory=dict)
    start: str | None = None
    transitions: Mapping[tuple[str, str], Any] = field(default_factory=dict)

    def distance(self, a: str | None, b: str | None) -> Fraction:
        """Travel from location `a` to `b` (0 if either is unknown or they are the same)."""
        if a is None or b is None or a == b:
            return Fraction(0)
        pair = (a, b) if a <= b else (b, a)
        return exact(self.distances[pair])

    def plan_cost(self, actions: Mapping[str, Action], plan: Sequence[str]) -> Fraction:
        """The exact cost of `plan` (its actions must be in `actions`)."""
        total = Fraction(0)
        here = self.start
        previous: str | None = None
        transitions = self.transitions
        for name in plan:
            action = actions[name]
            total += exact(action.cost)
            if action.location is not None:
                total += self.distance(here, action.location)
                here = action.location
            if previous is not None:
                extra = transitions.get((previous, name))
                if extra is not None:
                    total += exact(extra)
            previous = name
        return total

    def to_dict(self) -> dict[str, Any]:
        """The top-level keys of a domain file (empty ones left out)."""
        out: dict[str, Any] = {}
        if self.distances:
            table: dict[str, dict[str, Any]] = {}
            for (a, b), d in sorted(self.distances.items()):
                table.setdefault(a, {})[b] = d
            out["distances"] = table
        if self.start is not None:
            out["start"] = self.start
        if self.transitions:
            rows: dict[str, dict[str, Any]] = {}
            for (a, b), c in self.transitions.items():
                rows.setdefault(a, {})[b] = c
            out["transitions"] = rows
        return out

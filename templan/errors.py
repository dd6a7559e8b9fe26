"""The exception hierarchy of templan.

Every error raised on purpose by templan derives from :class:`TemplanError`
and also from the builtin exception that fits it, so ``except ValueError``
keeps working for callers who do not know templan::

    TemplanError(Exception)
    ├── NotationError(TemplanError, ValueError)        text, position
    ├── DemoError(TemplanError, ValueError)            demo, position, action
    ├── UnknownActionError(TemplanError, LookupError)  action, close matches
    ├── UnknownExampleError(TemplanError, LookupError) name, close matches
    ├── PlanError(TemplanError, ValueError)            action, valid ones
    ├── DomainError(TemplanError, ValueError)          path, line, column
    │   └── InconsistentDomainError(DomainError)
    └── BudgetExceededError(TemplanError, RuntimeError) operation, states, seconds, lower_bound

Errors carry their facts as attributes and build their own message.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence

from ._names import INVISIBLE

__all__ = [
    "TemplanError",
    "NotationError",
    "DemoError",
    "UnknownActionError",
    "UnknownExampleError",
    "PlanError",
    "DomainError",
    "InconsistentDomainError",
    "ModelFormatError",
    "BudgetExceededError",
]


#: Longest name or text quoted whole in a message; longer ones are shortened.
SHOWN = 80


def shorten(text: str, limit: int = SHOWN) -> str:
    """`text`, or its start and end around ``...`` when longer than `limit`.

    Names in messages go through this, so that a name of a million
    characters does not make a message of a million characters.

    Examples
    --------
    >>> shorten("pick_up_the_cup", 10)
    'pick...cup'
    >>> shorten("short")
    'short'
    """
    if len(text) <= limit:
        return text
    keep = max(limit - 3, 2)
    head = (keep + 1) // 2
    return text[:head] + "..." + text[len(text) - (keep - head) :]


def short_repr(value: object, limit: int = SHOWN) -> str:
    """``repr(value)``, shortened like :func:`shorten`; never raises.

    Examples
    --------
    >>> short_repr("a" * 100, 12)
    "'aaaa...aaa'"
    >>> short_repr(10**5000)
    'an integer of 5001 digits'
    """
    if isinstance(value, str):
        return repr(shorten(value, max(limit - 2, 3)))
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 256:
        from ._numbers import decimal_digits

        return f"an integer of {decimal_digits(value)} digits"
    try:
        text = repr(value)
    except Exception:  # a broken __repr__, or too many digits
        return f"a {type(value).__name__}"
    return shorten(text, limit)


class TemplanError(Exception):
    """Base class of every error templan raises on purpose."""


class NotationError(TemplanError, ValueError):
    """A model written in bracket notation could not be read.

    Attributes
    ----------
    text : str
        The text that was being parsed.
    position : int or None
        0-based character offset of the problem in `text`.
    reason : str
        What is wrong, in plain words.
    """

    def __init__(self, reason: str, text: str = "", position: int | None = None):
        self.reason = reason
        self.text = text
        self.position = position
        if position is None:
            message = reason
        else:
            message = f"{reason} at position {position}"
            if text:
                snippet = text if len(text) <= 60 else text[max(0, position - 25) : position + 25]
                # an invisible character shows as a visible one, so the caret stays in place
                snippet = INVISIBLE.sub("\ufffd", snippet)
                offset = position if len(text) <= 60 else position - max(0, position - 25)
                message += f"\n  {snippet}\n  {' ' * offset}^"
        super().__init__(message)


class DemoError(TemplanError, ValueError):
    """A demonstration (or plan given as one) is not a valid permutation.

    Attributes
    ----------
    reason : str
        What is wrong ("repeated action", "unknown action", ...).
    demo : int or None
        0-based index of the demo in the input, when known.  Messages
        number demos from 1, as people do: ``demo=0`` reads "demo 1".
    position : int or None
        0-based position of the offending action in the demo.
    action : str or None
        The offending action (``repr`` of it if it is not a string).
    """

    def __init__(
        self,
        reason: str,
        *,
        demo: int | None = None,
        position: int | None = None,
        action: object = None,
        hint: str = "",
    ):
        self.reason = reason
        self.demo = demo
        self.position = position
        self.action = action
        self.hint = hint
        parts = []
        if demo is not None:
            parts.append(f"demo {demo + 1}")
        if position is not None:
            parts.append(f"position {position}")
        where = (", ".join(parts) + ": ") if parts else ""
        what = reason
        if action is not None:
            # The action right after what is wrong: "repeated action 'a' (first at position 0)".
            head, paren, tail = reason.partition(" (")
            if not head.endswith(("action", "name")):
                head, paren, tail = reason, "", ""
            what = f"{head} {short_repr(action)}" + (paren + tail if paren else "")
        message = where + what
        if hint:
            message += f" ({hint})"
        super().__init__(message)


def close_matches(name: object, candidates: Iterable[str], n: int = 3) -> list[str]:
    """Return up to `n` names from `candidates` that look like `name`."""
    if not isinstance(name, str) or len(name) > 200:  # nothing to suggest for a huge name
        return []
    # A ratio of 0.6 needs len(candidate) <= (2 / 0.6 - 1) * len(name): skip longer ones.
    longest = 7 * len(name) // 3 + 1
    return difflib.get_close_matches(
        name, [c for c in candidates if len(c) <= longest], n=n, cutoff=0.6
    )


class UnknownActionError(TemplanError, LookupError):
    """An action name is not one of the model's actions.

    Subclasses :class:`LookupError` rather than :class:`KeyError` so that the
    message is not shown in quotes.
    """

    def __init__(self, action: object, known: Sequence[str] = ()):
        self.action = action
        self.suggestions = close_matches(action, known)
        message = f"unknown action {short_repr(action)}"
        if self.suggestions:
            message += (
                " (did you mean " + " or ".join(short_repr(s) for s in self.suggestions) + "?)"
            )
        super().__init__(message)

    def __str__(self) -> str:  # LookupError would otherwise be fine; keep it plain
        return str(self.args[0])


class UnknownExampleError(TemplanError, LookupError):
    """A name is not one of the shipped examples (:mod:`templan.examples`).

    Attributes
    ----------
    name : str
    suggestions : list of str
        Close example names.
    """

    def __init__(self, name: str, known: Sequence[str] = ()):
        self.name = name
        self.suggestions = close_matches(name, known)
        message = f"no shipped example {name!r}"
        if self.suggestions:
            message += " (did you mean " + " or ".join(repr(s) for s in self.suggestions) + "?)"
        elif known:
            message += f" (the examples are {', '.join(known)})"
        super().__init__(message)

    def __str__(self) -> str:
        return str(self.args[0])


class PlanError(TemplanError, ValueError):
    """An action cannot be executed now (by an executor or planner).

    Attributes
    ----------
    action : str
        The action that was refused.
    position : int
        0-based position it would have had in the plan.
    reason : str
        Why it is not valid here.
    valid : tuple of str
        The actions that are valid at this point.
    """

    def __init__(self, action: object, position: int, reason: str, valid: Sequence[str] = ()):
        self.action = action
        self.position = position
        self.reason = reason
        self.valid = tuple(valid)
        message = f"position {position}: {short_repr(action)} is not valid here: {reason}"
        if self.valid:
            shown = ", ".join(shorten(a) for a in self.valid[:10])
            if len(self.valid) > 10:
                shown += f", ... ({len(self.valid)} in all)"
            message += f"; valid next: {shown}"
        elif reason != "the plan is complete":
            message += "; no action is valid here"
        super().__init__(message)


class ModelFormatError(TemplanError, ValueError):
    """A serialised model (dict or JSON) is malformed.

    Attributes
    ----------
    key : str or None
        The key (or path of keys) where the problem is.
    """

    def __init__(self, reason: str, key: str | None = None):
        self.reason = reason
        self.key = key
        message = f"{key}: {reason}" if key else reason
        super().__init__(message)


class DomainError(TemplanError, ValueError):
    """A domain file or dict is malformed.

    The message starts with ``file:line:column:`` when those are known,
    like a compiler's.

    Attributes
    ----------
    reason : str
    path : str or None
    line, column : int or None
        1-based line and column in the file.
    problems : list of DomainError
        Every problem found when several were collected at once (this
        error is the first of them).
    """

    def __init__(
        self,
        reason: str,
        *,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
        action: str | None = None,
        key: str | None = None,
        problems: Sequence[DomainError] = (),
    ):
        self.reason = reason
        self.path = path
        self.line = line
        self.column = column
        self.action = action
        self.key = key
        self.problems = list(problems)
        super().__init__(self._message())

    def location(self) -> str:
        """Return ``file:line:column`` (the parts that are known)."""
        parts = [self.path or "<domain>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.column is not None:
                parts.append(str(self.column))
        return ":".join(parts)

    def _message(self) -> str:
        first = f"{self.location()}: {self.reason}"
        if len(self.problems) > 1:
            shown = self.problems[1:_SHOWN_PROBLEMS]
            rest = "\n".join(f"{p.location()}: {p.reason}" for p in shown)
            hidden = len(self.problems) - 1 - len(shown)
            if hidden:  # a hostile file can hold 100,000 problems: not 100,000 lines
                rest += (
                    f"\n{self.path or '<domain>'}: ... and {hidden:,} more problems "
                    "(DomainError.problems lists them all)"
                )
            return first + "\n" + rest
        return first


#: Problems a :class:`DomainError`'s message lists; ``problems`` holds them all.
_SHOWN_PROBLEMS = 20


class InconsistentDomainError(DomainError):
    """The domain's preconditions contradict its task model."""


class BudgetExceededError(TemplanError, RuntimeError):
    """A search ran out of its work budget before it could answer.

    Raised by :meth:`templan.Domain.count`, :meth:`~templan.Domain.plans`,
    :meth:`~templan.Domain.sample`, :meth:`~templan.Domain.teaching_set` and
    the :class:`~templan.Planner` when they were given ``max_states`` or
    ``max_seconds`` and needed more.  Nothing is half changed: the domain
    stays usable, and what was computed is kept for the next call.

    Attributes
    ----------
    operation : str
        What stopped (``"count"``, ``"plans"``, ``"sample"``, ...).
    states : int
        Search states explored before stopping.
    seconds : float
        Time spent before stopping.
    max_states : int or None
    max_seconds : float or None
        The budget that ran out.
    lower_bound : int or None
        For ``count``: a proven lower bound on the number of valid plans
        (plans certainly valid, counted exactly, a subset of all).
    hint : str
        How to raise the budget (an option on the command line, a keyword
        in Python); callers may replace it.

    Examples
    --------
    >>> err = BudgetExceededError("count", states=1000, seconds=0.2, max_states=1000,
    ...                           lower_bound=24)
    >>> print(err)  # doctest: +NORMALIZE_WHITESPACE
    count stopped after 1,000 states (0.20 s), its budget; at least 24 valid plans
    (raise max_states=1000)
    """

    def __init__(
        self,
        operation: str,
        *,
        states: int = 0,
        seconds: float = 0.0,
        max_states: int | None = None,
        max_seconds: float | None = None,
        lower_bound: int | None = None,
        hint: str | None = None,
    ):
        self.operation = operation
        self.states = states
        self.seconds = seconds
        self.max_states = max_states
        self.max_seconds = max_seconds
        self.lower_bound = lower_bound
        if hint is None:
            parts = []
            if max_states is not None:
                parts.append(f"max_states={max_states}")
            if max_seconds is not None:
                parts.append(f"max_seconds={max_seconds:g}")
            hint = "raise " + " or ".join(parts) if parts else ""
        self.hint = hint
        super().__init__(self._message())

    def _message(self) -> str:
        text = (
            f"{self.operation} stopped after {self.states:,} states "
            f"({self.seconds:.2f} s), its budget"
        )
        if self.lower_bound is not None:
            bound = self.lower_bound
            if bound == 0:
                text += "; no valid plan counted yet"
            else:
                digits = bound.bit_length() * 0.30103
                shown = f"{bound:,}" if bound < 10**30 else f"about 10^{int(digits)}"
                text += f"; at least {shown} valid plan{'s' * (bound != 1)}"
        if self.hint:
            text += f" ({self.hint})"
        return text

    def with_hint(self, hint: str) -> BudgetExceededError:
        """The same error with another `hint` (the CLI names its own options)."""
        return BudgetExceededError(
            self.operation,
            states=self.states,
            seconds=self.seconds,
            max_states=self.max_states,
            max_seconds=self.max_seconds,
            lower_bound=self.lower_bound,
            hint=hint,
        )

"""Reading domain files: YAML with line and column marks, schema checks.

The YAML is composed (``yaml.compose`` with the safe loader, never
``yaml.load``) into nodes that keep their marks, so every problem, also a
semantic one such as an unknown action under ``after:``, is reported as
``file:line:column: message``.  All problems are collected and raised at
once in one :class:`~templan.errors.DomainError` (its ``problems`` list
holds one error per problem, in file order).

Text input is named ``<string>``; a dict given to
:meth:`Domain.from_dict` is named ``<domain>`` and, having no lines, its
messages name the key path (``actions.pour.after[0]``) instead.
"""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from .._names import escape_invisible, invisible
from .._names import rule as invisible_rule
from .._numbers import decimal_digits
from ..errors import (
    _SHOWN_PROBLEMS,
    DomainError,
    InconsistentDomainError,
    NotationError,
    close_matches,
    short_repr,
    shorten,
)
from .core import Action, Domain
from .costs import Costs

__all__ = ["load_domain"]

TOP_KEYS = (
    "name",
    "description",
    "initial",
    "goal",
    "actions",
    "demonstrations",
    "model",
    "distances",
    "start",
    "transitions",
)
ACTION_KEYS = ("description", "requires", "adds", "deletes", "after", "cost", "location")
_BAD_NAME = re.compile("^#|[\\s<>{}\\[\\],\ud800-\udfff]")
_BAD_FACT = re.compile("[\\s\ud800-\udfff]")
_SEPARATED = re.compile(r"[\s,]+")
_TEXT_NAME = "<string>"
_q = short_repr  # a name quoted for a message, shortened when long


class _V:
    """A value with its place in the source: a composed YAML node or a dict item.

    The key path (``actions.pour.after[0]``, for messages without lines) is
    kept as a link to the parent and one segment, and spelled out only when
    a message needs it: building every path eagerly costs O(depth^2) on
    deeply nested input.
    """

    __slots__ = ("column", "kind", "line", "parent", "raw", "segment", "style", "value")

    def __init__(
        self,
        kind: str,
        value: Any,
        parent: _V | None = None,
        segment: str | int = "",
        line: int | None = None,
        column: int | None = None,
        raw: str | None = None,
    ):
        self.kind = kind  # "map" | "seq" | "scalar"
        self.value = value  # list of (key _V, value _V) | list of _V | python scalar
        self.parent = parent
        self.segment = segment  # a key name, or an int: the index in a list
        self.line = line  # 1-based
        self.column = column
        self.raw = raw  # YAML source text of a plain or quoted scalar
        self.style: str | None = None  # YAML scalar style: None (plain), '"', "'", '|', '>'

    @property
    def key(self) -> str:
        """The dotted key path of this value (shortened when deep or long)."""
        segments: list[str | int] = []
        v: _V | None = self
        while v is not None and v.parent is not None:
            segments.append(v.segment)
            v = v.parent
        segments.reverse()
        if len(segments) > _PATH_SHOWN:
            head = segments[: _PATH_SHOWN // 2]
            tail = segments[-(_PATH_SHOWN // 2) :]
            hidden = len(segments) - len(head) - len(tail)
            return _join_path(head) + f"...({hidden} levels)..." + _join_path(tail, True)
        return _join_path(segments)

    def moved(self, line: int | None, column: int | None) -> _V:
        """An empty value at the same key path, at another place in the file."""
        return _V("scalar", None, self.parent, self.segment, line, column)

    def what(self) -> str:
        """The kind of value, in words, for "found a ..." messages."""
        if self.kind == "map":
            return "a mapping"
        if self.kind == "seq":
            return "a list"
        v = self.value
        if v is None:
            return "nothing"
        if isinstance(v, bool):
            return "a boolean"
        if isinstance(v, (int, float)):
            return "a number"
        if isinstance(v, str):
            return "a string"
        return f"a {type(v).__name__}"


#: Key path segments shown in a message (the first and last halves of a deeper path).
_PATH_SHOWN = 12


def _join_path(segments: list[str | int], inner: bool = False) -> str:
    out = []
    for s in segments:
        if isinstance(s, int):
            out.append(f"[{s}]")
        else:
            name = shorten(escape_invisible(s), 40)
            out.append(f".{name}" if (out or inner) else name)
    return "".join(out)


#: Problems of a domain file that look for a close name ("did you mean"): those
#: the message of the DomainError shows.
_SUGGESTED = _SHOWN_PROBLEMS


class _Problems:
    """Collects DomainErrors; raises them together."""

    def __init__(self, path: str | None):
        self.path = path
        self.items: list[DomainError] = []
        #: A name and the known names, for "did you mean" on an item (looked up at the end).
        self.suggest: dict[int, tuple[str, Any]] = {}

    def add(
        self,
        at: _V | None,
        reason: str,
        *,
        action: str | None = None,
        suggest: tuple[str, Any] | None = None,
    ) -> None:
        """Record a problem; `suggest` is ``(name, known names)`` for a close name."""
        line = at.line if at is not None else None
        column = at.column if at is not None else None
        key = at.key if at is not None else None
        if line is None and key:
            reason = f"{key}: {reason}"
        if suggest is not None:
            self.suggest[len(self.items)] = suggest
        self.items.append(
            DomainError(
                reason, path=self.path, line=line, column=column, action=action, key=key or None
            )
        )

    def raise_if_any(self) -> None:
        """Raise every problem at once, in file order, with "did you mean" for the first ones.

        Only the first :data:`_SUGGESTED` problems (those the message shows)
        look for a close name: each look-up compares a name with every
        known one, and thousands of unknown names in a file of thousands of
        actions took minutes.
        """
        if not self.items:
            return
        order = sorted(range(len(self.items)), key=lambda i: (
            self.items[i].line or 0, self.items[i].column or 0))  # fmt: skip
        items = [self.items[i] for i in order]
        for k, i in enumerate(order[:_SUGGESTED]):
            if i in self.suggest:
                hint = _suggest(*self.suggest[i])
                if hint:
                    e = items[k]
                    items[k] = DomainError(
                        e.reason + hint,
                        path=e.path,
                        line=e.line,
                        column=e.column,
                        action=e.action,
                        key=e.key,
                    )
        first = items[0]
        raise DomainError(
            first.reason,
            path=first.path,
            line=first.line,
            column=first.column,
            action=first.action,
            key=first.key,
            problems=items,
        )


def _single(reason: str, **where: Any) -> DomainError:
    """A DomainError whose ``problems`` lists (a twin of) itself."""
    return DomainError(reason, problems=[DomainError(reason, **where)], **where)


# -- YAML -> _V ---------------------------------------------------------------
_STD = "tag:yaml.org,2002:"
_SCALAR_TAGS = frozenset(_STD + t for t in ("str", "int", "float", "bool", "null", "timestamp"))
_NULLS = ("", "~", "null", "Null", "NULL")
#: Deepest nesting of lists and mappings read from YAML.  A domain needs 4
#: (actions, an action, after, a name); PyYAML's scanner is quadratic in the
#: depth of flow collections, so deeper input is refused early.
_MAX_DEPTH = 100


def _compose(text: str, path: str) -> _V | None:
    """YAML text -> _V tree, straight from the parser's events.

    PyYAML's composer recurses on nesting (a ``RecursionError`` at ~500
    levels) and expands aliases into a graph that may be cyclic (``x: &a
    [*a]``) or exponentially large (billion laughs).  Domain files have no
    use for anchors and aliases, so they are refused with their place, and
    the tree is built from the event stream with an explicit stack, O(size
    of the text).  Nesting deeper than :data:`_MAX_DEPTH` is refused.
    """
    import yaml
    from yaml.events import (
        AliasEvent,
        CollectionEndEvent,
        DocumentStartEvent,
        MappingStartEvent,
        ScalarEvent,
        SequenceStartEvent,
        StreamEndEvent,
    )

    loader: Any = None
    problems = _Problems(path)
    top: _V | None = None
    # One frame per open collection: [value, pending key (or _BAD_KEY), tag refused].
    stack: list[list[Any]] = []
    documents = 0
    first_document: Any = None

    def attach(child: _V) -> None:
        nonlocal top
        if not stack:
            top = child
            return
        frame = stack[-1]
        parent = frame[0]
        if parent.kind == "seq":
            parent.value.append(child)
        elif frame[1] is None:  # a key
            if child.kind != "scalar":
                problems.add(child, "keys must be plain names, not lists or mappings")
                frame[1] = _BAD_KEY
            else:
                frame[1] = child
        else:
            key = frame[1]
            frame[1] = None
            if key is not _BAD_KEY:
                parent.value.append((key, child))

    try:
        loader = yaml.SafeLoader(text)  # checks the characters at once
        resolve = loader.resolve
        constructors = loader.yaml_constructors
        while True:
            event = loader.get_event()
            if isinstance(event, StreamEndEvent):
                break
            if isinstance(event, DocumentStartEvent):
                documents += 1
                if documents == 1:
                    first_document = event
                else:
                    raise yaml.composer.ComposerError(
                        "expected a single document in the stream",
                        first_document.start_mark,
                        "but found another document",
                        event.start_mark,
                    )
                continue
            if isinstance(event, CollectionEndEvent):
                v, _pending, refused = stack.pop()
                attach(v.moved(v.line, v.column) if refused else v)
                continue
            if not isinstance(
                event, (ScalarEvent, SequenceStartEvent, MappingStartEvent, AliasEvent)
            ):
                continue  # stream start, document end
            # A node: where it goes.
            parent: _V | None = None
            segment: str | int = ""
            if stack:
                frame = stack[-1]
                parent = frame[0]
                if parent.kind == "seq":
                    segment = len(parent.value)
                elif frame[1] is None:  # this node is a key
                    segment = event.value if isinstance(event, ScalarEvent) else "?"
                elif frame[1] is not _BAD_KEY:
                    segment = frame[1].segment
            mark = event.start_mark
            line, column = mark.line + 1, mark.column + 1
            anchor = event.anchor
            if isinstance(event, AliasEvent):
                v = _V("scalar", None, parent, segment, line, column)
                problems.add(
                    v,
                    f"YAML alias *{shorten(anchor or '', 40)} is not allowed in a domain file "
                    "(anchors and aliases are refused: write the value out)",
                )
                attach(v)
                continue
            if anchor is not None:
                problems.add(
                    _V("scalar", None, parent, segment, line, column),
                    f"YAML anchor &{shorten(anchor, 40)} is not allowed in a domain file "
                    "(anchors and aliases are refused: write the value out)",
                )
            tag = event.tag
            explicit = tag is not None and tag != "!"
            if isinstance(event, ScalarEvent):
                if not explicit:
                    tag = resolve(yaml.ScalarNode, event.value, event.implicit)
                v = _V("scalar", None, parent, segment, line, column, raw=event.value)
                v.style = event.style
                if tag not in _SCALAR_TAGS:
                    problems.add(v, _tag_problem(tag, "a scalar"))
                    attach(v.moved(line, column))
                    continue
                node = yaml.ScalarNode(
                    tag, event.value, event.start_mark, event.end_mark, style=event.style
                )
                try:
                    v.value = constructors[tag](loader, node)
                except Exception:  # ValueError, KeyError, ... from PyYAML's constructors
                    if explicit:
                        problems.add(
                            v,
                            f"{shorten(event.value, 40)!r} is not a valid YAML "
                            f"!!{tag[len(_STD) :]}",
                        )
                        attach(v.moved(line, column))
                        continue
                    v.value = event.value  # looks like a date or a number, is not: text
                if tag == _STD + "null" and event.value in _NULLS:
                    v.raw = None
                attach(v)
                continue
            kind = "seq" if isinstance(event, SequenceStartEvent) else "map"
            v = _V(kind, [], parent, segment, line, column)
            refused = False
            if explicit and tag != _STD + kind:
                problems.add(v, _tag_problem(tag, "a list" if kind == "seq" else "a mapping"))
                refused = True
            if len(stack) >= _MAX_DEPTH:
                raise _single(
                    f"YAML nested deeper than {_MAX_DEPTH} levels (a domain file needs 4)",
                    path=path,
                    line=line,
                    column=column,
                )
            stack.append([v, None, refused])
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        reason = "YAML syntax error: " + (err.problem or "cannot parse").removeprefix("but ")
        if err.context:
            reason += f" ({err.context}"
            if err.context_mark is not None and err.context_mark is not mark:
                reason += f" at line {err.context_mark.line + 1}"
            reason += ")"
        raise _single(
            reason,
            path=path,
            line=mark.line + 1 if mark is not None else None,
            column=mark.column + 1 if mark is not None else None,
        ) from None
    except yaml.reader.ReaderError as err:  # a character YAML does not allow
        line = text.count("\n", 0, err.position) + 1
        column = err.position - (text.rfind("\n", 0, err.position) + 1) + 1
        code = err.character if isinstance(err.character, int) else -1
        raise _single(
            f"the character U+{code:04X} is not allowed in YAML text",
            path=path,
            line=line,
            column=column,
        ) from None
    except yaml.YAMLError as err:  # pragma: no cover - other errors without marks
        raise _single(f"YAML error: {shorten(str(err), 200)}", path=path) from None
    finally:
        if loader is not None:
            loader.dispose()
    problems.raise_if_any()
    return top


#: Marks a mapping entry whose key was refused (its value is then dropped).
_BAD_KEY = _V("scalar", None)


def _tag_problem(tag: str, what: str) -> str:
    if tag in _SCALAR_TAGS or tag in (_STD + "seq", _STD + "map"):
        return f"YAML tag !!{tag[len(_STD) :]} does not fit {what}"
    return f"YAML tag {shorten(tag, 60)!r} is not allowed in a domain file"


#: With shared lists or dicts, a dict can stand for a tree exponentially
#: larger than itself: at most this many values under shared containers.
_MAX_SHARED = 10**5


def _from_python(data: Any) -> _V:
    """A dict (and its lists) -> _V tree without marks, iteratively.

    Refuses a cycle (a dict or list inside itself) and a tree that sharing
    blows up beyond :data:`_MAX_SHARED` values, naming the key path.
    """

    def make(value: Any, parent: _V | None, segment: str | int) -> _V:
        t = type(value)
        if t is str:
            return _V("scalar", value, parent, segment)
        if t is list or t is tuple:
            return _V("seq", [], parent, segment)
        if t is dict or isinstance(value, Mapping):
            return _V("map", [], parent, segment)
        if isinstance(value, (list, tuple)):
            return _V("seq", [], parent, segment)
        return _V("scalar", value, parent, segment)

    top = make(data, None, "")
    # (value, its _V, under a shared container?); None marks leaving the value on top.
    stack: list[tuple[Any, _V, bool] | None] = [(data, top, False)]
    push = stack.append
    pop = stack.pop
    open_ids: list[int] = []  # the containers on the current path
    on_path: set[int] = set()
    seen: set[int] = set()
    shared_values = 0
    while stack:
        entry = pop()
        if entry is None:
            on_path.discard(open_ids.pop())
            continue
        value, v, shared = entry
        ident = id(value)
        if ident in on_path:
            raise _single(
                f"{v.key or 'the domain'}: this value contains itself (a cycle of dicts or "
                "lists); a domain is a tree",
                key=v.key or None,
            )
        if ident in seen:
            shared = True
        else:
            seen.add(ident)
        if shared:
            shared_values += len(value)
            if shared_values > _MAX_SHARED:
                raise _single(
                    f"{v.key or 'the domain'}: the dict shares its lists or dicts so much that "
                    f"it stands for more than {_MAX_SHARED:,} values; give a plain tree",
                    key=v.key or None,
                )
        on_path.add(ident)
        open_ids.append(ident)
        push(None)
        out = v.value
        if v.kind == "map":
            for k, item in value.items():
                name = k if isinstance(k, str) else short_repr(k)
                iv = make(item, v, name)
                out.append((_V("scalar", k, v, name), iv))
                if iv.kind != "scalar":
                    push((item, iv, shared))
        else:
            for i, item in enumerate(value):
                iv = make(item, v, i)
                out.append(iv)
                if iv.kind != "scalar":
                    push((item, iv, shared))
    return top


# -- schema -------------------------------------------------------------------
def _text(v: _V) -> str | None:
    """The string in a scalar: YAML scalars by their source text."""
    if v.kind != "scalar":
        return None
    if isinstance(v.value, str):
        return v.value
    if v.raw is not None and not isinstance(v.value, (bytes, bytearray)):
        return v.raw  # a plain 18 or on in a name position is the name '18' / 'on'
    return None


#: Words people write for a key, and the key they mean (for "did you mean").
_KEY_ALIASES = {
    "demos": "demonstrations",
    "demo": "demonstrations",
    "demonstration": "demonstrations",
    "examples": "demonstrations",
    "traces": "demonstrations",
    "init": "initial",
    "goals": "goal",
    "action": "actions",
    "pre": "requires",
    "precondition": "requires",
    "preconditions": "requires",
    "needs": "requires",
    "add": "adds",
    "effects": "adds",
    "delete": "deletes",
    "del": "deletes",
    "removes": "deletes",
    "desc": "description",
}


def _suggest(name: str, known: Any) -> str:
    """`` (did you mean 'x'?)`` for `name`, or ``""``.

    Each look-up compares `name` with every known name (difflib): call it
    through ``_Problems.add(..., suggest=...)``, which looks up only the
    problems a message shows.
    """
    matches = close_matches(name, known)
    alias = _KEY_ALIASES.get(name.lower()) if isinstance(name, str) else None
    if not matches and alias is not None and alias in known:
        matches = [alias]
    if not matches:
        return ""
    return " (did you mean " + " or ".join(_q(m) for m in matches) + "?)"


def _mapping(v: _V, problems: _Problems, what: str) -> list[tuple[str, _V, _V]]:
    """The items of a mapping, checking duplicate and non-string keys."""
    if v.kind != "map":
        problems.add(v, f"{what} must be a mapping, found {v.what()}")
        return []
    out = []
    seen: dict[str, _V] = {}
    for kv, vv in v.value:
        key = _text(kv)
        if key is None or key == "":
            problems.add(kv, f"keys must be names, found {kv.what()}")
            continue
        if key in seen:
            first = seen[key]
            where = f" (first at line {first.line})" if first.line is not None else ""
            problems.add(kv, f"duplicate key {_q(key)}{where}")
            continue
        seen[key] = kv
        out.append((key, kv, vv))
    return out


def _names(
    v: _V, problems: _Problems, what: str, *, facts: bool, action: str | None = None
) -> list[tuple[str, _V]]:
    """A list of action or fact names (None/empty means an empty list)."""
    if v.kind == "scalar" and v.value is None and v.raw is None:
        return []
    if v.kind != "seq":
        hint = ""
        text = _text(v)
        if text is not None:
            hint = f" (write [{text}])"
        problems.add(v, f"{what} must be a list of names, found {v.what()}{hint}", action=action)
        return []
    out = []
    seen: set[str] = set()
    bad = _BAD_FACT if facts else _BAD_NAME
    for item in v.value:
        name = _text(item)
        if name is None:
            problems.add(item, f"{what} lists {item.what()}, expected a name", action=action)
            continue
        if not name or bad.search(name) or invisible(name) is not None:
            rule = _name_rule(name, facts)
            problems.add(item, f"bad name {_q(name)} in {what} ({rule})")
            continue
        if name in seen:
            problems.add(item, f"{_q(name)} is listed twice in {what}", action=action)
            continue
        seen.add(name)
        out.append((name, item))
    return out


def _name_rule(name: str, facts: bool) -> str:
    """The rule that `name` breaks, for a "bad name" message."""
    if name.startswith("#") and not facts:
        return "a name cannot start with '#', which starts a comment in templan's text files"
    if re.search("[\ud800-\udfff]", name):
        return "it holds a lone surrogate, which is not text"
    hidden = invisible(name)
    if hidden is not None:
        return invisible_rule(name, hidden)
    if facts:
        return "names are non-empty, without whitespace"
    return "names are non-empty, without whitespace or any of <>{}[],"


def _string(v: _V, problems: _Problems, what: str) -> str:
    text = _text(v)
    if text is None:
        if v.kind == "scalar" and v.value is None:
            return ""
        problems.add(v, f"{what} must be a string, found {v.what()}")
        return ""
    return text


#: The largest cost, distance or transition: the largest float (about 1.8e308),
#: so that a sum of a million of them still prints (Python's str() of an int
#: stops at 4,300 digits).
_MAX_COST = sys.float_info.max
#: Plain YAML text that reads as a whole number (YAML 1.1: ``1_000`` too).
_INT_TEXT = re.compile(r"[-+]?[0-9][0-9_]*")
#: Plain YAML text that YAML 1.2 and JSON read as a number but YAML 1.1 (PyYAML)
#: as text: an exponent without a ``.`` in the mantissa or without a sign.
_FLOAT_TEXT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)[eE][-+]?[0-9]+")


def _number(v: _V, problems: _Problems, what: str, *, action: str | None = None) -> Any:
    """A cost: a non-negative int or float (exact: a float is read as its decimal text).

    A number beyond :data:`_MAX_COST` is refused, saying how many digits it
    has (printing it could fail); plain text that looks like a number but
    is not one in YAML 1.1 says so and how to write it.
    """
    value = v.value if v.kind == "scalar" else None
    if isinstance(value, str) and v.raw is not None and v.style is None:
        text = value.strip()
        if _INT_TEXT.fullmatch(text):  # a whole number PyYAML would not convert
            digits = len(text.lstrip("+-").replace("_", "").lstrip("0")) or 1
            problems.add(
                v,
                f"{what} must be a number from 0 to {_MAX_COST:.1e}, found a whole number "
                f"of {digits:,} digits",
                action=action,
            )
            return 0
        if _FLOAT_TEXT.fullmatch(text) and float(text) > _MAX_COST:
            problems.add(
                v,
                f"{what} must be a number from 0 to {_MAX_COST:.1e}, found {_q(text)}",
                action=action,
            )
            return 0
        if _FLOAT_TEXT.fullmatch(text):
            mantissa, exponent = re.split("[eE]", text)
            if "." not in mantissa:
                mantissa += ".0"
            if exponent[:1] not in "+-":
                exponent = "+" + exponent
            problems.add(
                v,
                f"{what} must be a number, found the text {_q(text)} (YAML reads a number "
                f"with an exponent only with a '.' and a signed exponent: write "
                f"{mantissa}e{exponent})",
                action=action,
            )
            return 0
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        problems.add(v, f"{what} must be a number, found {v.what()}", action=action)
        return 0
    if value != value or value in (float("inf"), float("-inf")) or value < 0:
        if isinstance(value, int) and decimal_digits(value) > 40:
            shown = f"a negative whole number of {decimal_digits(value):,} digits"
        else:
            shown = _q(value)
        problems.add(v, f"{what} must be a finite number >= 0, found {shown}", action=action)
        return 0
    if value > _MAX_COST:  # an int: a float this large is inf
        problems.add(
            v,
            f"{what} must be a number from 0 to {_MAX_COST:.1e}, found a whole number of "
            f"{decimal_digits(value):,} digits",
            action=action,
        )
        return 0
    return value


def _location(v: _V, problems: _Problems, what: str) -> str:
    name = _text(v)
    if name is None or not name.strip() or _BAD_FACT.search(name) or invisible(name) is not None:
        problems.add(v, f"{what} must be a name (no whitespace), found {v.what()}")
        return ""
    return name


def _costs(
    entries: dict[str, tuple[_V, _V]],
    actions: dict[str, Action],
    raw_actions: list[tuple[str, _V, dict[str, Any]]],
    problems: _Problems,
) -> Costs | None:
    """The cost keys: action costs, locations, distances, start, transitions."""
    located = {a.location for a in actions.values() if a.location}
    any_cost = any(a.cost for a in actions.values())
    if not (located or any_cost or {"distances", "start", "transitions"} & set(entries)):
        return None
    distances: dict[tuple[str, str], Any] = {}
    if "distances" in entries:
        dv = entries["distances"][1]
        for here, _kv, row in _mapping(dv, problems, "distances"):
            for there, tkv, cell in _mapping(row, problems, f"distances of {_q(here)}"):
                value = _number(cell, problems, f"distance from {_q(here)} to {_q(there)}")
                pair = (here, there) if here <= there else (there, here)
                if pair in distances and distances[pair] != value:
                    problems.add(
                        tkv,
                        f"two distances between {_q(here)} and {_q(there)}: "
                        f"{_q(distances[pair])} and {_q(value)}",
                    )
                distances[pair] = value
    start = None
    if "start" in entries:
        start = _location(entries["start"][1], problems, "start") or None
        if start is not None:
            located_all = located | {start}
        else:
            located_all = located
    else:
        located_all = located
    # Every pair of places the robot can move between needs a distance.
    places = sorted(located_all)
    missing = [
        (a, b) for i, a in enumerate(places) for b in places[i + 1 :] if (a, b) not in distances
    ]
    if missing:
        a, b = missing[0]
        where = entries["distances"][0] if "distances" in entries else None
        more = f" ({len(missing)} pairs in all)" if len(missing) > 1 else ""
        text = f"no distance between {_q(a)} and {_q(b)}{more}: distances must give every pair"
        if where is None:
            for aname, kv, fields in raw_actions:
                if fields.get("location") in (a, b):
                    problems.add(kv, text + " of locations", action=aname)
                    break
        else:
            problems.add(where, text + " of locations")
    transitions: dict[tuple[str, str], Any] = {}
    if "transitions" in entries:
        tv = entries["transitions"][1]
        for first, fkv, row in _mapping(tv, problems, "transitions"):
            if first not in actions:
                problems.add(
                    fkv,
                    f"unknown action {_q(first)} in transitions",
                    suggest=(first, actions),
                )
                continue
            for then, skv, cell in _mapping(row, problems, f"transitions of {_q(first)}"):
                if then not in actions:
                    problems.add(
                        skv,
                        f"unknown action {_q(then)} in transitions of {_q(first)}",
                        suggest=(then, actions),
                    )
                    continue
                transitions[(first, then)] = _number(
                    cell, problems, f"transition cost from {_q(first)} to {_q(then)}"
                )
    return Costs(distances=distances, start=start, transitions=transitions)


def _build(top: _V | None, path: str | None, default_name: str, strict: bool) -> Domain:
    from ..learn import learn
    from ..model import TEM
    from ..notation import parse

    problems = _Problems(path)
    if top is None:
        problems.items.append(
            DomainError(
                "empty domain file: expected a mapping with an 'actions' key",
                path=path,
                line=1 if path is not None else None,
                column=1 if path is not None else None,
            )
        )
        problems.raise_if_any()
    assert top is not None
    if top.kind != "map":
        problems.add(top, f"a domain must be a mapping with an 'actions' key, found {top.what()}")
        problems.raise_if_any()
    entries: dict[str, tuple[_V, _V]] = {}
    for key, kv, vv in _mapping(top, problems, "the domain"):
        if key not in TOP_KEYS:
            expected = ", ".join(TOP_KEYS)
            problems.add(
                kv,
                f"unknown key {_q(key)}; expected one of: {expected}{_suggest(key, TOP_KEYS)}",
            )
            continue
        entries[key] = (kv, vv)

    name = default_name
    if "name" in entries:
        name = _string(entries["name"][1], problems, "name") or default_name
    description = ""
    if "description" in entries:
        description = _string(entries["description"][1], problems, "description")
    initial = (
        [f for f, _ in _names(entries["initial"][1], problems, "initial", facts=True)]
        if ("initial" in entries)
        else []
    )
    goal = (
        [f for f, _ in _names(entries["goal"][1], problems, "goal", facts=True)]
        if ("goal" in entries)
        else []
    )

    # Actions.
    marks: dict[object, tuple[int, int]] = {}
    raw_actions: list[tuple[str, _V, dict[str, Any]]] = []
    if "actions" not in entries:
        problems.add(top, "missing key 'actions' (every domain lists its actions)")
    else:
        avalue = entries["actions"][1]
        items = _mapping(avalue, problems, "actions")
        if avalue.kind == "map" and not avalue.value:
            problems.add(avalue, "actions must list at least one action")
        for aname, kv, vv in items:
            if _BAD_NAME.search(aname) or invisible(aname) is not None:
                problems.add(kv, f"bad action name {_q(aname)} ({_name_rule(aname, False)})")
                continue
            if kv.line is not None:
                marks[aname] = (kv.line, kv.column or 1)
            fields: dict[str, Any] = {}
            if vv.kind == "scalar" and vv.value is None and vv.raw is None:
                pass
            elif vv.kind != "map":
                problems.add(
                    vv,
                    f"action {_q(aname)} must map to its keys ({', '.join(ACTION_KEYS)}) or be "
                    f"empty, found {vv.what()}",
                    action=aname,
                )
            else:
                for key, kkv, kvv in _mapping(vv, problems, f"action {_q(aname)}"):
                    if key not in ACTION_KEYS:
                        problems.add(
                            kkv,
                            f"unknown key {_q(key)} in action {_q(aname)}; expected one of: "
                            f"{', '.join(ACTION_KEYS)}{_suggest(key, ACTION_KEYS)}",
                            action=aname,
                        )
                    elif key == "description":
                        fields[key] = _string(kvv, problems, f"description of {_q(aname)}")
                    elif key == "cost":
                        fields[key] = _number(kvv, problems, f"cost of {_q(aname)}", action=aname)
                    elif key == "location":
                        fields[key] = _location(kvv, problems, f"location of {_q(aname)}")
                    else:
                        fields[key] = _names(
                            kvv,
                            problems,
                            f"{key} of {_q(aname)}",
                            facts=key != "after",
                            action=aname,
                        )
            raw_actions.append((aname, kv, fields))
    declared = [a for a, _, _ in raw_actions]
    known = set(declared)

    # Precedences: names must be actions.
    actions: dict[str, Action] = {}
    for aname, _kv, fields in raw_actions:
        after = []
        for other, item in fields.get("after", []):
            if other not in known:
                problems.add(
                    item,
                    f"unknown action {_q(other)} in after of {_q(aname)}",
                    action=aname,
                    suggest=(other, declared),
                )
            elif other == aname:
                problems.add(item, f"action {_q(aname)} cannot come after itself", action=aname)
            else:
                after.append(other)
                if item.line is not None:
                    marks[(other, aname)] = (item.line, item.column or 1)
        requires = [f for f, _ in fields.get("requires", [])]
        adds = [f for f, _ in fields.get("adds", [])]
        deletes = [f for f, _ in fields.get("deletes", [])]
        actions[aname] = Action(
            aname,
            tuple(requires),
            tuple(adds),
            tuple(deletes),
            tuple(after),
            fields.get("description", ""),
            fields.get("cost") or 0,
            fields.get("location") or None,
        )
    costs = _costs(entries, actions, raw_actions, problems)

    # A requirement that names an action and that nothing produces is a mix-up
    # of requires (facts) and after (actions).
    produced = set(initial)
    for _, _, fields in raw_actions:
        produced.update(f for f, _ in fields.get("adds", []))
    for aname, _, fields in raw_actions:
        for fact, item in fields.get("requires", []):
            if fact in known and fact not in produced:
                problems.add(
                    item,
                    f"requires of {_q(aname)} names the action {_q(fact)}, which is not a fact "
                    f"(no action adds it); to run {_q(aname)} only after {_q(fact)}, write "
                    f"after: [{fact}]",
                    action=aname,
                )

    # Demonstrations.
    demos: list[list[str]] = []
    demo_nodes: list[_V] = []
    if "demonstrations" in entries:
        dv = entries["demonstrations"][1]
        if dv.kind == "scalar" and dv.value is None and dv.raw is None:
            pass
        elif dv.kind != "seq":
            problems.add(dv, f"demonstrations must be a list of demonstrations, found {dv.what()}")
        elif dv.value and all(_text(item) is not None for item in dv.value):
            texts = [_text(item) or "" for item in dv.value]
            spaced = [t for t in texts if _SEPARATED.search(t.strip())]
            if spaced:  # each demonstration written as one string: "a b c"
                names = [n for n in _SEPARATED.split(spaced[0].strip()) if n]
                found = (
                    f"the string {_q(spaced[0])}"
                    if len(texts) == 1
                    else f"{len(texts)} strings, such as {_q(spaced[0])}"
                )
                problems.add(
                    dv,
                    f"demonstrations must each be a list of action names; found {found} "
                    f"(write - [{', '.join(names)}] for each demonstration)",
                )
            else:
                problems.add(
                    dv,
                    "demonstrations must be a list of demonstrations, each a list of action "
                    "names; found one list of names (write [[a, b, c]] for a single "
                    "demonstration)",
                )
        else:
            for number, item in enumerate(dv.value, 1):
                if item.kind != "seq":
                    hint = ""
                    text = _text(item)
                    if text is not None:
                        names = [n for n in _SEPARATED.split(text.strip()) if n]
                        shown = ", ".join(names) if len(names) > 1 else "a, b, c"
                        hint = f" (write [{shown}] or a block list)"
                    problems.add(
                        item,
                        f"demonstration {number} must be a list of action names, found "
                        f"{item.what()}{hint}",
                    )
                    continue
                demo: list[str] = []
                ok = True
                seen: dict[str, int] = {}
                for p, step in enumerate(item.value):
                    step_name = _text(step)
                    if step_name is None:
                        problems.add(
                            step,
                            f"demonstration {number} lists {step.what()} at "
                            f"position {p}, expected an action name",
                        )
                        ok = False
                        continue
                    if step_name not in known:
                        problems.add(
                            step,
                            f"unknown action {_q(step_name)} in demonstration {number} at position "
                            f"{p}",
                            action=step_name,
                            suggest=(step_name, declared),
                        )
                        ok = False
                        continue
                    if step_name in seen:
                        problems.add(
                            step,
                            f"demonstration {number} repeats {_q(step_name)} at position {p} "
                            f"(first at position {seen[step_name]})",
                            action=step_name,
                        )
                        ok = False
                        continue
                    seen[step_name] = p
                    demo.append(step_name)
                missing = [a for a in declared if a not in seen]
                if missing and known:
                    shown = ", ".join(repr(a) for a in missing[:6])
                    if len(missing) > 6:
                        shown += f", ... ({len(missing)} in all)"
                    problems.add(
                        item,
                        f"demonstration {number} lacks {shown} (a demonstration lists every "
                        "action once)",
                        action=missing[0],
                    )
                    ok = False
                if ok:
                    demos.append(demo)
                    demo_nodes.append(item)
                    if item.line is not None:  # ("demonstration", number[, position])
                        marks[("demonstration", number)] = (item.line, item.column or 1)
                        for p, step in enumerate(item.value):
                            if step.line is not None:
                                marks[("demonstration", number, p)] = (step.line, step.column or 1)

    # The model.
    model: TEM | None = None
    model_node: _V | None = None
    if "model" in entries:
        model_node = entries["model"][1]
        given = model_node.value if model_node.kind == "scalar" else None
        if isinstance(given, TEM):
            if given._tree is None:
                problems.add(model_node, "model is empty")
            else:
                model = given.copy()
        else:
            text = _text(model_node)
            if text is None or not text.strip():
                problems.add(
                    model_node,
                    f"model must be a string in bracket notation, found {model_node.what()}",
                )
            else:
                try:
                    model = parse(text)
                except NotationError as err:
                    at = model_node
                    if (
                        err.position is not None
                        and model_node.line is not None
                        and ("\n" not in text)
                    ):
                        shift = 1 if model_node.style in ('"', "'") else 0
                        at = model_node.moved(
                            model_node.line, (model_node.column or 1) + err.position + shift
                        )
                    problems.add(
                        at,
                        f"bad model notation: {err.reason}"
                        + (f" at position {err.position}" if err.position is not None else ""),
                    )
        if model is not None and known:
            in_model = set(model.actions)
            for a in model.actions:
                if a not in known:
                    problems.add(
                        model_node,
                        f"unknown action {_q(a)} in model",
                        action=a,
                        suggest=(a, declared),
                    )
            lacking = [a for a in declared if a not in in_model]
            if lacking:
                shown = ", ".join(repr(a) for a in lacking[:6])
                problems.add(
                    model_node,
                    f"model lacks {shown} (the model must have every action of 'actions')",
                    action=lacking[0],
                )
            if lacking or in_model - known:
                model = None
    problems.raise_if_any()

    # Agreement: the model is the TEM; every demonstration must be one of its plans.
    if model is not None:
        for number, (demo, node) in enumerate(zip(demos, demo_nodes), 1):
            verdict = model.check(demo)
            if not verdict:
                problems.add(
                    node,
                    f"demonstration {number} is not a plan of the model: {verdict.problems[0]}",
                )
        problems.raise_if_any()
    elif demos:
        model = learn(demos)
    else:
        model = parse("[" + " ".join(declared) + "]") if len(declared) > 1 else parse(declared[0])
    domain = Domain(
        name=name,
        model=model,
        actions=actions,
        initial=initial,
        goal=goal,
        demonstrations=[tuple(d) for d in demos],
        description=description,
        path=path,
        marks=marks,
        costs=costs,
    )
    if strict:
        _raise_if_inconsistent(domain)
    return domain


def _raise_if_inconsistent(domain: Domain) -> None:
    errors = [d for d in domain.diagnose() if d.severity == "error"]
    if not errors:
        return
    items = [
        InconsistentDomainError(
            d.message,
            path=domain.path,
            line=d.line,
            column=d.column,
            action=d.actions[0] if d.actions else None,
            key=d.kind,
        )
        for d in errors
    ]
    first = items[0]
    raise InconsistentDomainError(
        first.reason,
        path=first.path,
        line=first.line,
        column=first.column,
        action=first.action,
        key=first.key,
        problems=items,
    )


# -- entry points -----------------------------------------------------------------
def _default_name(path: str) -> str:
    stem = Path(path).stem
    return stem or "domain"


def load_domain(source: str | os.PathLike[str] | IO[str], *, strict: bool = False) -> Domain:
    """Read a domain from a YAML file, a YAML text or an open file.

    Parameters
    ----------
    source : str, path-like or file object
        A :class:`pathlib.Path` or a string without a line break is a file
        name, a folder holding ``domain.yaml``, or the name of a shipped
        example (``"tea"``, see :mod:`templan.examples`; a file of that name
        wins); a string with a line break is the YAML text itself (named
        ``<string>`` in messages); an object with ``read()`` is read (named
        by its ``name`` attribute, if any).
    strict : bool, default False
        Also raise :class:`~templan.errors.InconsistentDomainError` when
        :meth:`Domain.diagnose` finds an error (a precedence cycle, a
        precedence against an s-group or both directions of an r-group, a
        fact nothing produces, no valid plan at all).  By default such a
        domain loads, so that you can inspect it.

    Returns
    -------
    Domain

    Raises
    ------
    DomainError
        For a missing or unreadable file, a YAML syntax error, or any
        schema problem: unknown keys, wrong types, duplicate keys, unknown
        actions under ``after``, in ``demonstrations`` or in ``model``,
        demonstrations that repeat or lack an action or that the ``model``
        does not accept, bad notation in ``model``.  Every problem is
        collected; the message has one ``file:line:column: reason`` line per
        problem and ``.problems`` lists them.
    InconsistentDomainError
        With ``strict=True``, as above.

    Notes
    -----
    Safe YAML only (no tags outside the YAML core schema).  O(size of the
    file) plus learning the model from the demonstrations.

    Examples
    --------
    >>> from templan.domain import load_domain
    >>> domain = load_domain('''
    ... name: tea
    ... actions:
    ...   boil: {}
    ...   get_cup: {}
    ...   pour: {after: [boil, get_cup]}
    ... demonstrations:
    ...   - [boil, get_cup, pour]
    ...   - [get_cup, boil, pour]
    ... ''')
    >>> print(domain.model)
    <{boil get_cup} pour>
    >>> load_domain("tea").count()          # a shipped example, by name
    24
    >>> load_domain("name: x\\nactions: {a: {after: [b]}}\\n")
    Traceback (most recent call last):
    ...
    templan.errors.DomainError: <string>:2:23: unknown action 'b' in after of 'a'
    """
    if hasattr(source, "read"):
        text = source.read()  # type: ignore[union-attr]
        if isinstance(text, bytes):
            text = _decode(text, getattr(source, "name", "<stream>"))
        name = getattr(source, "name", None)
        path = str(name) if isinstance(name, str) else "<stream>"
        return _build(_compose(text, path), path, _default_name(path), strict)
    if isinstance(source, bytes):
        return _build(
            _compose(_decode(source, _TEXT_NAME), _TEXT_NAME), _TEXT_NAME, "domain", strict
        )
    if isinstance(source, str) and "\n" in source:
        return _build(_compose(source, _TEXT_NAME), _TEXT_NAME, "domain", strict)
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError(
            f"load_domain() takes a path, YAML text or a file object, not {type(source).__name__}"
        )
    from ..examples import hint, resolve
    from ..readers import MAX_MODEL_FILE

    given = os.fspath(source)
    if isinstance(given, str) and "\0" in given:  # open() would say "embedded null byte"
        raise _single(
            "cannot read the domain file: a file name cannot hold a NUL character",
            path=given.replace("\0", "\\0"),
        )
    path = resolve(given)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_MODEL_FILE + 1)  # not f.read(): /dev/zero never ends
    except OSError as err:
        reason = f"cannot read the domain file: {err.strerror or err}"
        if isinstance(source, str) and ":" in source:
            reason += " (to load YAML text, pass a string with a line break)"
        elif isinstance(err, FileNotFoundError) and hint(given, "domain"):
            reason += f" ({hint(given, 'domain')})"
        raise _single(reason, path=path) from err
    if len(data) > MAX_MODEL_FILE:
        raise _single(
            f"the file is longer than {MAX_MODEL_FILE >> 20} MiB ({MAX_MODEL_FILE:,} bytes), "
            "the most templan reads as a domain",
            path=path,
        )
    text = _decode(data, path)
    return _build(_compose(text, path), path, _default_name(path), strict)


def _decode(data: bytes, path: str) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        # The line and column go in the "path:line:column:" prefix; the text
        # names the byte's value.
        start = data.rfind(b"\n", 0, err.start) + 1
        line, column = data.count(b"\n", 0, err.start) + 1, err.start - start + 1
        raise _single(
            f"not UTF-8 text (byte {data[err.start]:#04x})",
            path=path,
            line=line,
            column=column,
        ) from None


def from_dict(data: Mapping[str, Any], *, strict: bool = False) -> Domain:
    """See :meth:`Domain.from_dict`."""
    if not isinstance(data, Mapping):
        raise _single(f"a domain must be a mapping (dict), found {type(data).__name__}")
    return _build(_from_python(data), None, "domain", strict)

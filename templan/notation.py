"""Bracket notation: :func:`parse` text into a model, :func:`format_tree` back.

``<...>`` is an s-group, ``{...}`` an r-group and ``[...]`` a u-group.  The
canonical text separates action names by one space,
``{<[a b c d] e f g> {h i j <k l>}}``; the compact thesis form has no
separators, ``{<[abcd]efg>{hij<kl>}}``, and needs single-character actions.

Parsing normalises: a one-child group is its child, a two-child u-group is
an r-group (``[a b]`` is ``{a b}``), and an s-group directly inside an
s-group is merged into it (``<a <b c>>`` is ``<a b c>``).  Both directions
are iterative, so nesting depth is limited only by memory.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any

from ._names import INVISIBLE, invisible
from ._names import rule as invisible_rule
from ._tree import CLOSE, LEAF, OPEN, R, S, Tree, U

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM

__all__ = ["parse", "format_tree", "FORBIDDEN"]

#: Characters that may not appear in an action name.
FORBIDDEN = frozenset("<>{}[],")
_OPENERS = {"<": S, "{": R, "[": U}
_CLOSERS = {">": "<", "}": "{", "]": "["}
_SURROGATE = re.compile("[\ud800-\udfff]")
#: The tokens of notation: a bracket, a comma, or a name (a run of anything
#: else but whitespace; ``\s`` is ``str.isspace``, both Py_UNICODE_ISSPACE).
_TOKENS = re.compile(r"[<>{}\[\],]|[^\s<>{}\[\],]+")
#: In compact notation every character but whitespace is a token.
_COMPACT_TOKENS = re.compile(r"\S")


def parse(text: str, compact: bool = False) -> TEM:
    """Read a model from bracket notation.

    Parameters
    ----------
    text : str
        A single action or a single group, e.g. ``"<{a b} c d>"``.  Action
        names are separated by whitespace or commas.
    compact : bool
        Read every character other than brackets, whitespace and commas as
        an action of its own (the thesis style ``"{<[abcd]efg>{hij<kl>}}"``).

    Returns
    -------
    TEM
        The model; ``str`` of it is the normalised canonical text, with
        children in the order written.

    Raises
    ------
    NotationError
        For unbalanced or mismatched brackets, empty groups, repeated
        actions, text outside the single top-level group, no action at
        all, a comma with no name on one side (``<a,,b>``), or a name that
        starts with ``#``, holds a lone surrogate or an invisible character
        (a control character, a zero-width space, a direction override: see
        ``docs/concepts.md``); the message gives the character position.

    Notes
    -----
    O(length of `text`), no recursion; s-groups nested in s-groups are
    merged once, at the end (``<a0 <a1 <a2 ... z>>>`` 10^5 deep is linear).

    Examples
    --------
    >>> from templan import parse
    >>> print(parse("[a b]"))
    {a b}
    >>> print(parse("<a <b c>>"))
    <a b c>
    >>> print(parse("<a,b, c>"))
    <a b c>
    >>> print(parse("{<[abcd]efg>{hij<kl>}}", compact=True))
    {<[a b c d] e f g> {h i j <k l>}}
    """
    from ._intervals import gc_paused

    # The temporary nested lists are not cyclic; with a big heap alive, the
    # collections their allocation triggers would cost several times the parse.
    with gc_paused():
        return _parse(text, compact)


def _parse(text: str, compact: bool) -> TEM:
    """:func:`parse`, with the garbage collector paused by the caller."""
    from .errors import NotationError, short_repr
    from .model import TEM

    if not isinstance(text, str):
        raise NotationError(f"expected notation text (str), got {type(text).__name__}")
    names: list[str] = []
    seen: dict[str, int] = {}
    hidden = INVISIBLE.search(text) is not None  # one scan; names are checked only if so
    surrogates = _SURROGATE.search(text) is not None
    # Temporary nodes: ints >= 0 are leaves; an internal node is a list
    # [kind, children].
    frames: list[tuple[int, int, list[object]]] = []  # (kind, open position, items)
    top: list[object] = []
    top_pos: list[int] = []

    def add_item(item: object, position: int) -> None:
        if frames:
            frames[-1][2].append(item)
        else:
            top.append(item)
            top_pos.append(position)

    def add_name(name: str, position: int) -> None:
        if name[0] == "#":
            raise NotationError(
                "an action name cannot start with '#' (it starts a comment in files)",
                text,
                position,
            )
        if surrogates and _SURROGATE.search(name):
            raise NotationError(
                "an action name cannot hold a lone surrogate (not text)", text, position
            )
        if hidden:
            bad = invisible(name)
            if bad is not None:
                raise NotationError(
                    f"bad action name {short_repr(name)} ({invisible_rule(name, bad)})",
                    text,
                    position + bad,
                )
        if name in seen:
            raise NotationError(
                f"action {short_repr(name)} appears twice (first at position {seen[name]})",
                text,
                position,
            )
        seen[name] = position
        names.append(name)
        add_item(len(names) - 1, position)

    comma = -1  # position of a comma that still waits for the item after it
    after_item = False  # is the last thing read a name or a closed group?
    # One step per token (a bracket, a comma, a name; whitespace is skipped by
    # the regular expression, in C): a loop over characters cost ~1 us each.
    for match in (_COMPACT_TOKENS if compact else _TOKENS).finditer(text):
        i = match.start()
        ch = match.group()
        if ch in _OPENERS:
            frames.append((_OPENERS[ch], i, []))
            comma, after_item = -1, False
        elif ch in _CLOSERS:
            if not frames:
                raise NotationError(f"unbalanced {ch!r}: no group is open", text, i)
            if comma >= 0:
                raise NotationError("',' with no name after it", text, comma)
            kind, opened, items = frames.pop()
            if text[opened] != _CLOSERS[ch]:
                raise NotationError(
                    f"{ch!r} closes the {text[opened]!r} opened at position {opened}", text, i
                )
            if not items:
                raise NotationError("empty group", text, opened)
            add_item(_normalise(kind, items), opened)
            after_item = True
        elif ch == ",":
            if comma >= 0:
                raise NotationError("empty name between commas", text, i)
            if not after_item:
                raise NotationError("',' with no name before it", text, i)
            comma, after_item = i, False
        else:  # a name (compact: one character)
            add_name(ch, i)
            comma, after_item = -1, True
    if comma >= 0:
        raise NotationError("',' with no name after it", text, comma)
    if frames:
        kind, opened, _ = frames[-1]
        raise NotationError(f"unbalanced {text[opened]!r}: never closed", text, opened)
    if not top:
        raise NotationError("no action in the text", text, 0 if text else None)
    if len(top) > 1:
        raise NotationError(
            "more than one top-level item (wrap the whole model in one group)", text, top_pos[1]
        )
    tree = _build(names, seen, top[0])
    return TEM._from_tree(tree)


def _normalise(kind: int, items: list[object]) -> object:
    """Apply the normalisation rules to a group that has just been closed.

    An s-group inside an s-group is merged into it later, by :func:`_build`
    (:func:`_flat_s`): merging here would copy the inner children at every
    level, O(n^2) for ``<a0 <a1 <a2 ... z>>>``.
    """
    if len(items) == 1:
        return items[0]
    if kind == U and len(items) == 2:
        kind = R
    return [kind, items]


def _flat_s(items: list[object]) -> list[object]:
    """The children of an s-group, s-group children merged in (at any depth).

    Each merged group is walked once, by the one s-group it merges into, so
    all merging costs O(n) in all.
    """
    for item in items:
        if isinstance(item, list) and item[0] == S:
            break
    else:
        return items
    flat: list[object] = []
    append = flat.append
    walks = [iter(items)]
    while walks:
        for item in walks[-1]:
            if isinstance(item, list) and item[0] == S:
                walks.append(iter(item[1]))  # type: ignore[call-overload]
                break
            append(item)
        else:
            walks.pop()
    return flat


def _build(names: list[str], seen: dict[str, int], root: object) -> Tree:
    """Turn the temporary nested lists into a :class:`Tree` (iteratively)."""
    n = len(names)
    kind = [LEAF] * n
    children: list[Any] = [None] * n
    start = list(range(n))
    end = list(range(n))
    if isinstance(root, int):
        return Tree(names, kind, children, start, end, root)
    # Post-order: assign ids to children before parents.
    ids: dict[int, int] = {}
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        if not expanded:
            if node[0] == S:
                node[1] = _flat_s(node[1])
            stack.append((node, True))
            for item in node[1]:
                if isinstance(item, list):
                    stack.append((item, False))
            continue
        kids = [item if isinstance(item, int) else ids[id(item)] for item in node[1]]
        v = len(kind)
        ids[id(node)] = v
        kind.append(node[0])
        children.append(tuple(kids))
        start.append(start[kids[0]])
        end.append(end[kids[-1]])
    return Tree(names, kind, children, start, end, ids[id(root)])


def format_tree(tree: Tree, compact: bool = False, node: int | None = None) -> str:
    """Write `tree` (or the subtree at `node`) in bracket notation.

    Raises
    ------
    NotationError
        If `compact` is asked for a model with a multi-character action.
    """
    names = tree.names
    kind = tree.kind
    children = tree.children
    root = tree.root if node is None else node
    if compact:
        lo, hi = tree.start[root], tree.end[root]
        for a in names[lo : hi + 1]:
            if len(a) != 1:
                from .errors import NotationError, short_repr

                raise NotationError(
                    f"compact notation needs one-character actions, not {short_repr(a)}"
                )
    out: list[str] = []
    append = out.append
    stack: list[int | str] = [root]
    pop = stack.pop
    sep = "" if compact else " "
    need_sep = False
    while stack:
        x = pop()
        if isinstance(x, str):  # a closing bracket
            append(x)
            need_sep = True
            continue
        k = kind[x]
        if need_sep and sep:
            append(sep)
        if k == LEAF:
            append(names[x])
            need_sep = True
        else:
            append(OPEN[k])
            stack.append(CLOSE[k])
            stack.extend(reversed(children[x] or ()))
            need_sep = False
    return "".join(out)

"""Shared pieces of the drawing and explanation code (internal).

Kind names and colours, turning a model-or-domain argument into a model
plus precedence pairs, and short names for groups.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

from .._tree import LEAF, R, S, Tree, U

if TYPE_CHECKING:  # pragma: no cover
    from ..model import TEM

__all__: list[str] = []  # internal module

#: Kind letter of each group kind.
LETTER = {S: "s", R: "r", U: "u"}
#: What a kind lets its children do, in words.
MEANING = {S: "in this order", R: "in this order or reversed", U: "in any order"}
#: Okabe-Ito colours (safe for colour-blind readers): stroke, fill.
STROKE = {S: "#0072B2", R: "#D55E00", U: "#009E73"}
FILL = {S: "#DCEBF7", R: "#FBE3D3", U: "#D5F0E7"}
ACTION_STROKE = "#4D4D4D"
PRECEDENCE = "#6A3D9A"
HIGHLIGHT = {"added": "#CC0077", "changed": "#CC0077", "removed": "#555555", "marked": "#CC0077"}


def resolve(obj: object, caller: str = "draw") -> tuple[TEM, list[tuple[str, str]]]:
    """Return ``(model, precedences)`` for a TEM or anything with a ``.model``.

    A domain is recognised by duck typing: an object whose ``model``
    attribute is a TEM.  Its precedences ("b only after a") are read by
    :func:`precedences`.

    Raises
    ------
    TypeError
        If `obj` is neither.
    """
    from ..model import TEM

    if isinstance(obj, TEM):
        return obj, []
    model = getattr(obj, "model", None)
    if isinstance(model, TEM):
        return model, precedences(obj, model)
    raise TypeError(
        f"{caller}() needs a templan.TEM or a domain with a .model, not {type(obj).__name__}"
    )


def _after_list(spec: object) -> Iterable[str]:
    if isinstance(spec, Mapping):
        after = spec.get("after")
    else:
        after = getattr(spec, "after", None)
    if after is None:
        return ()
    if isinstance(after, str):
        return (after,)
    return after  # type: ignore[no-any-return]


def precedences(domain: object, model: TEM) -> list[tuple[str, str]]:
    """The ``(before, after)`` action pairs a domain states, in its order.

    Looks, in turn, for ``domain.precedences`` (pairs, or a method returning
    pairs) and for ``domain.actions`` as a mapping from action name to a spec
    with an ``after`` list (attribute or key).  Duplicates are dropped.

    Raises
    ------
    UnknownActionError
        If a pair names an action the model does not have.
    """
    found: Any = getattr(domain, "precedences", None)
    if callable(found):
        found = found()
    pairs: list[tuple[str, str]] = []
    if found is not None:
        for pair in found:
            before, after = pair
            pairs.append((before, after))
    else:
        actions = getattr(domain, "actions", None)
        if isinstance(actions, Mapping):
            for name, spec in actions.items():
                for before in _after_list(spec):
                    pairs.append((before, name))
    tree = model._require()
    index = tree.index
    seen = set()
    result = []
    for pair in pairs:
        for a in pair:
            if not isinstance(a, str) or a not in index:
                from ..errors import UnknownActionError

                raise UnknownActionError(a, tree.names)
        if pair not in seen:
            seen.add(pair)
            result.append(pair)
    return result


_FACT_KEYS = ("requires", "adds", "deletes")


def facts(domain: object, caller: str = "draw") -> dict[str, dict[str, tuple[str, ...]]]:
    """The facts each action of a domain needs, adds and deletes.

    Reads ``domain.actions``, a mapping from action name to a spec with
    ``requires``, ``adds`` and ``deletes`` (attributes or keys; missing
    means none).  Returns ``{name: {"requires": (...), ...}}``.

    Raises
    ------
    TypeError
        If `domain` has no such mapping (a plain model has no facts).
    """
    actions = getattr(domain, "actions", None)
    if not isinstance(actions, Mapping):
        raise TypeError(
            f"{caller}(show_facts=True) needs a domain (its actions' requires/adds), "
            f"not {type(domain).__name__}"
        )
    out: dict[str, dict[str, tuple[str, ...]]] = {}
    for name, spec in actions.items():
        row = {}
        for key in _FACT_KEYS:
            value = spec.get(key) if isinstance(spec, Mapping) else getattr(spec, key, None)
            if isinstance(value, str):
                value = (value,)
            row[key] = tuple(value or ())
        out[name] = row
    return out


def split_point(tree: Tree, a: int, b: int) -> tuple[int, int, int]:
    """The lowest group holding leaves `a` and `b`, and its children holding each.

    Returns ``(group, child_with_a, child_with_b)``.  O(depth).
    """
    parent = tree.parent
    ancestors = {}
    x = a
    below = a
    while x != -1:
        ancestors[x] = below
        below = x
        x = parent[x]
    below = b
    x = parent[b]
    while x not in ancestors:
        below = x
        x = parent[x]
    return x, ancestors[x], below


def short_name(tree: Tree, v: int, *, limit: int = 3) -> str:
    """A short name for node `v`: the action, or its actions when few.

    ``pick``; ``(k l)``; ``(7 actions: a … g)`` when the group has more than
    `limit` actions (first and last in canonical order).
    """
    names = tree.names
    if tree.kind[v] == LEAF:
        return names[v]
    lo, hi = tree.start[v], tree.end[v]
    size = hi - lo + 1
    if size <= limit:
        return "(" + " ".join(names[lo : hi + 1]) + ")"
    return f"({size} actions: {names[lo]} … {names[hi]})"


def notation_preview(tree: Tree, v: int, limit: int = 60) -> str:
    """Bracket notation of the subtree at `v`, cut to about `limit` characters.

    Stops writing as soon as the limit is passed, so it costs O(limit) even
    for a huge subtree.
    """
    from .._tree import CLOSE, OPEN

    kind, children, names = tree.kind, tree.children, tree.names
    out: list[str] = []
    length = 0
    stack: list[int | str] = [v]
    need_sep = False
    while stack:
        x = stack.pop()
        if isinstance(x, str):
            piece = x
            need_sep = True
        elif kind[x] == LEAF:
            piece = (" " if need_sep else "") + names[x]
            need_sep = True
        else:
            kids = children[x]
            assert kids is not None
            piece = (" " if need_sep else "") + OPEN[kind[x]]
            stack.append(CLOSE[kind[x]])
            stack.extend(reversed(kids))
            need_sep = False
        out.append(piece)
        length += len(piece)
        if length > limit:
            return "".join(out)[: limit - 3] + "..."
    return "".join(out)


def group_index(tree: Tree) -> dict[tuple[int, int], int]:
    """Map ``(start, end)`` of every group of `tree` to its node id. O(groups)."""
    start, end = tree.start, tree.end
    return {(start[v], end[v]): v for v in tree.preorder}


def locate(tree: Tree, item: object, cache: dict[str, Any]) -> int | None:
    """The node of `tree` with the same actions as `item`, or None.

    `item` is a :class:`~templan.Node` (of this tree or of another model's)
    or a collection of action names.  `cache` keeps the interval index
    between calls.  O(1) for a node of the same tree or of a tree with the
    same canonical order, otherwise O(size of the group).
    """
    from ..model import Node

    if isinstance(item, Node):
        other: Tree = item._tree
        v = item._id
        if other is tree:
            return v
        if other.kind[v] == LEAF:
            return tree.index.get(other.names[v])
        if other.names == tree.names:
            lo, hi = other.start[v], other.end[v]
        else:
            names: Iterable[str] = other.names[other.start[v] : other.end[v] + 1]
            return _locate_names(tree, names, cache)
    else:
        if isinstance(item, str):
            return tree.index.get(item)
        return _locate_names(tree, item, cache)  # type: ignore[arg-type]
    index = cache.get("groups")
    if index is None:
        index = cache["groups"] = group_index(tree)
    return index.get((lo, hi))  # type: ignore[no-any-return]


def _locate_names(tree: Tree, names: Iterable[str], cache: dict[str, Any]) -> int | None:
    index = tree.index
    positions = []
    for a in names:
        i = index.get(a)
        if i is None:
            return None
        positions.append(i)
    if not positions:
        return None
    if len(positions) == 1:
        return positions[0]
    lo, hi = min(positions), max(positions)
    if hi - lo + 1 != len(set(positions)) or len(set(positions)) != len(positions):
        return None
    groups = cache.get("groups")
    if groups is None:
        groups = cache["groups"] = group_index(tree)
    return groups.get((lo, hi))  # type: ignore[no-any-return]

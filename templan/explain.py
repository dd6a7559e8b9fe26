"""Say what a model means in plain English, and what changed between two.

:func:`explain` writes one line per group, naming the group by its
actions ("pickup_cup and place_cup always happen together, in this
order"), plus the number of valid plans; for a domain it adds one line per
precedence and the plans it removes.  :func:`diff` compares two models over
the same actions (say, before and after a new demonstration) and lists the
groups that appear, disappear or change kind or order, as a
:class:`ModelDiff` with a text form; ``templan.draw(model, highlight=diff)``
marks them in the picture.

Like :mod:`templan.draw`, the module is callable: ``templan.explain(model)``
is :func:`explain`.
"""

from __future__ import annotations

import sys
import types
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from ._numbers import short_count
from ._tree import LEAF, R, S, Tree, U
from .draw._common import LETTER, notation_preview, resolve, short_name, split_point

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM, Node

__all__ = ["explain", "diff", "ModelDiff", "GroupChange", "plan_count_text"]


def plan_count_text(count: int) -> str:
    """A plan count for people: exact with separators, or roughly when huge.

    Examples
    --------
    >>> plan_count_text(1)
    '1 valid plan'
    >>> plan_count_text(23040)
    '23,040 valid plans'
    >>> plan_count_text(2**200)
    'about 1.6 × 10^60 valid plans'
    """  # noqa: RUF002
    if count == 1:
        return "1 valid plan"
    return f"{short_count(count)} valid plans"


def _join(items: list[str], max_items: int) -> str:
    """``a``, ``a and b``, ``a, b and c``; long lists keep their ends."""
    if len(items) > max_items:
        items = [*items[: max_items - 2], "…", items[-1]]
        return ", ".join(items[:-1]) + " and " + items[-1]
    if len(items) == 1:
        return items[0]
    return ", ".join(items[:-1]) + " and " + items[-1]


def _group_line(tree: Tree, v: int, max_items: int) -> str:
    kids = tree.children[v]
    assert kids is not None
    k = tree.kind[v]
    names = [short_name(tree, c) for c in kids]
    listed = _join(names, max_items)
    root = v == tree.root
    many = len(kids) > 4
    if k == U:
        if many:
            head = f"these {len(kids)} subtasks"
            if root:
                return f"{head} can be done in any order: {listed}"
            return f"{head} always happen together and can be done in any order: {listed}"
        if root:
            return f"{listed} can be done in any order"
        return f"{listed} always happen together, in any order"
    if len(kids) > max_items:
        subject = f"these {len(kids)} subtasks"
        listed = ": " + listed
    else:
        subject, listed = listed, ""
    if root:
        text = f"{subject} happen in this order{listed}"
        if k == R:
            text += "; the whole task can also run backwards"
        return text
    text = f"{subject} always happen together, in this order{listed}"
    if k == R:
        text += "; this block can also run backwards"
    return text


def explain(model_or_domain: object, *, max_items: int = 6) -> str:
    """The constraints of a model (or domain) in plain English.

    The first line gives the number of actions, groups and valid plans;
    then one line per group, parents before children, naming each child
    by its action (``pour``), its actions when few (``(k l)``), or its size and
    first and last action (``(7 actions: a … g)``).  For a domain, one
    more line per precedence says what it does to the model and how many
    plans it removes on its own, and the domain's own count of plans is
    given when it has a ``count()``.

    Parameters
    ----------
    model_or_domain : TEM or domain
        A model, or any object whose ``.model`` is a TEM.
    max_items : int
        Groups with more children list the first ``max_items - 2``, an
        ellipsis and the last one.

    Returns
    -------
    str
        Lines ending with a newline.

    Raises
    ------
    TemplanError
        If the model is empty.
    UnknownActionError
        If a domain's precedence names an action the model lacks.
    TypeError
        If `model_or_domain` is neither a model nor a domain.

    Notes
    -----
    O(n) overall (O(depth) more per precedence); no recursion.

    Examples
    --------
    >>> import templan
    >>> model = templan.parse("[<pickup_cup place_cup> <pickup_plate place_plate> napkin]")
    >>> print(templan.explain.explain(model), end="")
    5 actions in 3 groups (2 in order, 1 in any order); 6 valid plans.
    - (pickup_cup place_cup), (pickup_plate place_plate) and napkin can be done in any order
    - pickup_cup and place_cup always happen together, in this order
    - pickup_plate and place_plate always happen together, in this order
    >>> print(templan.parse("{[a b c] <d e>}").explain(), end="")
    5 actions in 3 groups (1 in order, 1 reversible, 1 in any order); 12 valid plans.
    - (a b c) and (d e) happen in this order; the whole task can also run backwards
    - a, b and c always happen together, in any order
    - d and e always happen together, in this order
    """
    if max_items < 3:
        raise ValueError(f"max_items must be at least 3, not {max_items!r}")
    model, pairs = resolve(model_or_domain, "explain")
    tree = model._require()
    kinds = {S: 0, R: 0, U: 0}
    for v in tree.preorder:
        kinds[tree.kind[v]] += 1
    groups = len(tree.preorder)
    parts = []
    for k, word in ((S, "in order"), (R, "reversible"), (U, "in any order")):
        if kinds[k]:
            parts.append(f"{kinds[k]} {word}")
    total = model.count()
    n = tree.n
    head = f"{n} action{'s' if n != 1 else ''} in {groups} group{'s' if groups != 1 else ''}"
    if parts:
        head += " (" + ", ".join(parts) + ")"
    lines = [f"{head}; {plan_count_text(total)}."]
    for v in tree.preorder:
        lines.append("- " + _group_line(tree, v, max_items))
    if pairs or model_or_domain is not model:
        lines.extend(_precedence_lines(tree, pairs, total, model_or_domain))
    return "\n".join(lines) + "\n"


def _precedence_lines(
    tree: Tree, pairs: list[tuple[str, str]], total: int, domain: object
) -> list[str]:
    lines = []
    if pairs:
        lines.append(f"Preconditions ({len(pairs)}):")
    index = tree.index
    children = tree.children
    for before, after in pairs:
        a, b = index[before], index[after]
        head = f"- {after} only after {before}: "
        if a == b:
            lines.append(head + "an action cannot come after itself, so no plan is valid")
            continue
        group, ca, cb = split_point(tree, a, b)
        kids = children[group]
        assert kids is not None
        k = tree.kind[group]
        where = "the whole task" if group == tree.root else short_name(tree, group)
        forward = kids.index(ca) < kids.index(cb)
        part_a, part_b = short_name(tree, ca), short_name(tree, cb)
        if k == S:
            if forward:
                lines.append(head + f"always true: the model already orders {where} this way")
            else:
                lines.append(
                    head + f"contradicts the model, where {part_b} comes before {part_a} "
                    f"in {where}; it removes all {short_count(total)} plans"
                )
        elif k == R:
            lines.append(
                head + f"{where} may only run {'forwards' if forward else 'backwards'}; "
                f"on its own this removes half of the plans "
                f"({short_count(total // 2)} of {short_count(total)})"
            )
        else:
            lines.append(
                head + f"in {where}, {part_a} must come before {part_b}; on its own this "
                f"removes half of the plans ({short_count(total // 2)} of {short_count(total)})"
            )
    lines.extend(_state_lines(domain))
    counter = getattr(domain, "count", None)
    if callable(counter):
        valid = counter()
        if isinstance(valid, int):
            lines.append(
                f"With the preconditions: {plan_count_text(valid)} (the model alone allows "
                f"{total:,})."
                if total.bit_length() <= 100
                else f"With the preconditions: {plan_count_text(valid)}."
            )
    return lines


def _state_lines(domain: object) -> list[str]:
    """One line per action that requires facts, naming what makes them true."""
    actions = getattr(domain, "actions", None)
    if not isinstance(actions, Mapping):
        return []
    initial = set(getattr(domain, "initial", ()) or ())
    adders: dict[str, list[str]] = {}
    for name, spec in actions.items():
        for fact in getattr(spec, "adds", ()) or ():
            adders.setdefault(fact, []).append(name)
    lines = []
    for name, spec in actions.items():
        needs = getattr(spec, "requires", ()) or ()
        if not needs:
            continue
        parts = []
        for fact in needs:
            sources = [a for a in adders.get(fact, []) if a != name]
            if fact in initial:
                sources = ["the start", *sources]
            made = _join(sources, 4) if sources else "nothing: it can never run"
            parts.append(f"{fact} (made true by {made})")
        lines.append(f"- {name} requires " + _join(parts, 8))
    if lines:
        lines.insert(0, f"State preconditions ({len(lines)}):")
    return lines


# -- diff ------------------------------------------------------------------

_WORD = {S: "s-group", R: "r-group", U: "u-group"}
_A = {S: "an s-group", R: "an r-group", U: "a u-group"}


class GroupChange:
    """One group that appears, disappears or changes between two models.

    Attributes
    ----------
    change : str
        ``"added"`` (a group only of the second model), ``"removed"`` (only
        of the first), ``"kind"`` (same actions, another kind) or
        ``"order"`` (same kind and children, children in another order).
    before, after : Node or None
        The group in the first and in the second model (None where it is
        not a group).
    """

    __slots__ = ("after", "before", "change")

    def __init__(self, change: str, before: Node | None, after: Node | None):
        self.change = change
        self.before = before
        self.after = after

    @property
    def node(self) -> Node:
        """The group in the second model, or in the first when it was removed."""
        node = self.after if self.after is not None else self.before
        assert node is not None
        return node

    @property
    def actions(self) -> tuple[str, ...]:
        """The group's actions, in the canonical order of :attr:`node`'s model. O(size)."""
        return self.node.actions

    @property
    def size(self) -> int:
        """Number of actions in the group. O(1)."""
        return self.node.size

    @property
    def kind_before(self) -> str | None:
        """``"s"``, ``"r"``, ``"u"`` in the first model, None if not a group there."""
        return None if self.before is None else self.before.kind

    @property
    def kind_after(self) -> str | None:
        """``"s"``, ``"r"``, ``"u"`` in the second model, None if not a group there."""
        return None if self.after is None else self.after.kind

    def __str__(self) -> str:
        node = self.node
        text = notation_preview(node._tree, node._id)
        if self.change == "added":
            return f"+ new {_WORD[node._tree.kind[node._id]]} {text}"
        if self.change == "removed":
            return f"- gone: {_WORD[node._tree.kind[node._id]]} {text}"
        assert self.before is not None and self.after is not None
        old = self.before._tree.kind[self.before._id]
        new = self.after._tree.kind[self.after._id]
        if self.change == "kind":
            effect = {
                R: "it can now also run backwards",
                S: "it now runs in one order only",
                U: "its parts can now come in any order",
            }[new]
            return f"~ {text} was {_A[old]}, now {_A[new]}: {effect}"
        was = notation_preview(self.before._tree, self.before._id)
        return f"~ {text} keeps its parts in a new order (was {was})"

    def __repr__(self) -> str:
        return f"<GroupChange {self.change} {str(self)[2:]!r}>"


class ModelDiff:
    """What changed from one model to another over the same actions.

    ``str(diff)`` is the text form; ``bool(diff)`` is False when the models
    accept the same plans.  Pass it to :func:`templan.draw.draw` as
    ``highlight=`` to mark the changes in the picture of either model.

    Attributes
    ----------
    before, after : TEM
        The two models compared.
    added : tuple of GroupChange
        Groups of `after` that are not groups of `before` (preorder).
    removed : tuple of GroupChange
        Groups of `before` that are not groups of `after` (preorder).
    changed : tuple of GroupChange
        Groups of both with another kind or another order of the same
        children (in `after`'s preorder).
    """

    __slots__ = ("added", "after", "before", "changed", "removed")

    def __init__(
        self,
        before: TEM,
        after: TEM,
        added: tuple[GroupChange, ...],
        removed: tuple[GroupChange, ...],
        changed: tuple[GroupChange, ...],
    ):
        self.before = before
        self.after = after
        self.added = added
        self.removed = removed
        self.changed = changed

    def __bool__(self) -> bool:
        return bool(self.added or self.removed or self.changed)

    def __len__(self) -> int:
        return len(self.added) + len(self.removed) + len(self.changed)

    def __iter__(self) -> Any:
        yield from self.removed
        yield from self.added
        yield from self.changed

    def text(self) -> str:
        """The changes, one line each, after a line of plan counts.

        Removed groups come first (``-``), then new ones (``+``), then
        changed ones (``~``).
        """
        old, new = self.before.count(), self.after.count()
        if not self:
            return f"no difference: both models allow {plan_count_text(old)}\n"
        parts = []
        for items, word in ((self.removed, "gone"), (self.added, "new"), (self.changed, "changed")):
            if items:
                parts.append(f"{len(items)} {word}")
        lines = [
            f"{', '.join(parts)}; {plan_count_text(old)} before, {plan_count_text(new)} after."
        ]
        lines.extend(str(change) for change in self)
        return "\n".join(lines) + "\n"

    def __str__(self) -> str:
        return self.text()

    def __repr__(self) -> str:
        return (
            f"<ModelDiff: {len(self.removed)} removed, {len(self.added)} added, "
            f"{len(self.changed)} changed>"
        )


def diff(before: object, after: object) -> ModelDiff:
    """Compare two models over the same actions, group by group.

    A group is matched by its set of actions.  It is *added* when only
    `after` has it, *removed* when only `before` has it, and *changed* when
    both have it with another kind (``<...>`` became ``{...}``) or, with
    the same kind and children, the children in another order.  Groups
    whose only change is in their children (because a child group came or
    went) are not listed: that child is.

    Parameters
    ----------
    before, after : TEM or domain
        The models (a domain stands for its model), e.g. a model before and
        after :meth:`TEM.add`.

    Returns
    -------
    ModelDiff

    Raises
    ------
    UnknownActionError
        If the models do not have the same actions; the message names one
        that only one of them has.
    TemplanError
        If a model is empty.

    Notes
    -----
    O(n): every group of `after` is mapped to an interval of `before`'s
    canonical order bottom-up (as in the equality test), and looked up
    among `before`'s groups.  No recursion.

    Examples
    --------
    >>> import templan
    >>> old = templan.parse("<a b c d>")
    >>> new = old.copy()
    >>> new.add(["b", "a", "c", "d"])
    True
    >>> print(templan.explain.diff(old, new), end="")
    1 new; 1 valid plan before, 2 valid plans after.
    + new r-group {a b}
    """
    a_model, _ = resolve(before, "diff")
    b_model, _ = resolve(after, "diff")
    ta, tb = a_model._require(), b_model._require()
    _same_actions(ta, tb)
    from .model import Node

    n = ta.n
    index = ta.index
    amap = [index[name] for name in tb.names]
    a_groups = {(ta.start[v], ta.end[v]): v for v in ta.preorder}
    size = len(tb.kind)
    lo = amap + [0] * (size - n)
    hi = list(lo)
    matched = set()
    added: list[GroupChange] = []
    changed: list[GroupChange] = []
    b_kind, b_children, b_start, b_end = tb.kind, tb.children, tb.start, tb.end
    a_kind, a_children, a_start = ta.kind, ta.children, ta.start
    found: dict[int, int] = {}
    for v in reversed(tb.preorder):
        kids = b_children[v]
        assert kids is not None
        low = min(lo[c] for c in kids)
        high = max(hi[c] for c in kids)
        lo[v], hi[v] = low, high
        if high - low == b_end[v] - b_start[v]:
            w = a_groups.get((low, high))
            if w is not None:
                found[v] = w
    for v in tb.preorder:
        w = found.get(v)
        if w is None:
            added.append(GroupChange("added", None, Node(tb, v)))
            continue
        matched.add(w)
        if a_kind[w] != b_kind[v]:
            changed.append(GroupChange("kind", Node(ta, w), Node(tb, v)))
            continue
        if b_kind[v] == U:
            continue
        order = [lo[c] for c in b_children[v]]  # type: ignore[union-attr]
        starts = [a_start[c] for c in a_children[w]]  # type: ignore[union-attr]
        if order == starts or sorted(order) != starts:
            continue  # same order, or other children (listed by themselves)
        if b_kind[v] == R and order[::-1] == starts:
            continue
        changed.append(GroupChange("order", Node(ta, w), Node(tb, v)))
    removed = [GroupChange("removed", Node(ta, w), None) for w in ta.preorder if w not in matched]
    return ModelDiff(a_model, b_model, tuple(added), tuple(removed), tuple(changed))


def _same_actions(ta: Tree, tb: Tree) -> None:
    from .errors import UnknownActionError

    for first, second, where in ((tb, ta, "second"), (ta, tb, "first")):
        index = second.index
        for name in first.names:
            if name not in index:
                err = UnknownActionError(name, second.names)
                err.args = (
                    f"{err.args[0]}: only the {where} model has it "
                    "(diff compares models over the same actions)",
                )
                raise err


class _CallableModule(types.ModuleType):
    """The module forwards calls to :func:`explain` (``templan.explain(model)``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> str:
        return explain(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

_ = LEAF, LETTER  # re-exported names used by the doctests of siblings

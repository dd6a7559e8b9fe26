"""Models as py_trees behaviour trees.

:func:`to_py_trees` turns a model into a behaviour tree that executes the
actions in an order the model accepts and, given a domain, in which every
precondition holds:

=======================  ====================================================
model                    behaviour tree
=======================  ====================================================
action                   the action's behaviour, under a guard
s-group ``<C1 .. Ck>``   ``Sequence(C1, .., Ck)``
r-group ``{C1 .. Ck}``   ``Selector(Sequence(C1, .., Ck), Sequence(Ck, .., C1))``;
                         ``Reversible(C1, .., Ck)`` if it holds r-groups of 3+
                         children (one copy of them, not two per level)
u-group ``[C1 .. Ck]``   :class:`AnyOrder` ``(C1, .., Ck)``
r-group ``{C1 C2}``      :class:`AnyOrder` ``(C1, C2)`` (the same model)
=======================  ====================================================

Every composite has ``memory=True``: a running child is resumed, never
re-checked.  :class:`AnyOrder` runs its children one at a time, each to
completion (so each stays contiguous), choosing the next among those that
still contain a valid next action.

The **guard** of an action asks an executor (the model's, or the domain's
planner, which never offers a dead end) whether the action may run now; if
not, the guard fails without starting the action, which makes a Selector
try the r-group's other direction.  When the action's behaviour succeeds,
the guard steps the executor.  :func:`progress` returns that executor, so
``progress(root).prefix`` is what has been executed.

With stub actions that succeed, the tree always runs to ``SUCCESS`` and
executes a valid plan; pass ``rng`` to draw the choices (u-group order,
r-group direction) at random.  A tree runs once: build a new one for the
next run.

These functions need the ``interop`` extra: ``pip install "templan[interop]"``.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Iterator, Mapping
from typing import TYPE_CHECKING, Any

from .._tree import LEAF, R, S, Tree
from . import _require

if TYPE_CHECKING:  # pragma: no cover
    from ..execute import Executor
    from ..model import TEM

__all__ = ["to_py_trees", "progress"]

_TRACKER = "_templan_executor"


def _classes() -> dict[str, Any]:
    """Define the py_trees subclasses on first use (py_trees is optional)."""
    if _CLASSES:
        return _CLASSES
    py_trees = _require("py_trees", "to_py_trees()")
    Status = py_trees.common.Status  # type: ignore[attr-defined]
    Composite = py_trees.composites.Composite  # type: ignore[attr-defined]
    Selector = py_trees.composites.Selector  # type: ignore[attr-defined]
    Decorator = py_trees.decorators.Decorator  # type: ignore[attr-defined]

    class Guard(Decorator):  # type: ignore[misc, valid-type]
        """Run an action only when the executor allows it; then step the executor."""

        def __init__(self, action: str, child: Any, tracker: Executor):
            super().__init__(name=action, child=child)
            self.action = action
            self.tracker = tracker

        def tick(self) -> Iterator[Any]:
            if self.status != Status.RUNNING and not self.tracker.is_valid(self.action):
                self.feedback_message = "not valid now"
                self.stop(Status.FAILURE)
                yield self
                return
            yield from super().tick()

        def update(self) -> Any:
            status = self.decorated.status
            if status == Status.SUCCESS:
                self.tracker.step(self.action)
                self.feedback_message = f"done ({len(self.tracker.prefix)})"
            return status

    class EitherWay(Selector):  # type: ignore[misc, valid-type]
        """A Selector over an r-group's two Sequences; `rng` picks which to try first.

        The second Sequence is tried only when the first failed before any
        action of the group ran (else the group has started one way).
        """

        def __init__(
            self, name: str, children: list[Any], tracker: Executor, rng: random.Random | None
        ):
            super().__init__(name=name, memory=True, children=children)
            self.tracker = tracker
            self.rng = rng
            self.before = 0

        def tick(self) -> Iterator[Any]:
            if self.status != Status.RUNNING:
                if self.rng is not None and self.rng.random() < 0.5:
                    self.children.reverse()
                self.before = len(self.tracker)
            first = self.children[0]
            for node in super().tick():
                if (
                    node is first
                    and node.status == Status.FAILURE
                    and len(self.tracker) != self.before
                ):
                    self.stop(Status.FAILURE)
                    yield self
                    return
                yield node

    class AnyOrderImpl(Composite):  # type: ignore[misc, valid-type]
        __doc__ = _ANY_ORDER_DOC

        def __init__(
            self,
            name: str,
            children: list[Any],
            tracker: Executor,
            spans: list[tuple[int, int]],
            rng: random.Random | None = None,
        ):
            super().__init__(name=name, children=children)
            self.tracker = tracker
            self.spans = spans
            self.rng = rng
            self.finished: set[int] = set()

        def choices(self) -> list[Any]:
            """The unfinished children that contain a valid next action."""
            index = self.tracker._tree.index
            valid = sorted(index[a] for a in self.tracker.valid_next())
            out = []
            for i, child in enumerate(self.children):
                if i in self.finished:
                    continue
                lo, hi = self.spans[i]
                if any(lo <= v <= hi for v in valid):
                    out.append(child)
            return out

        def begin(self) -> None:
            """Called when the composite starts (not when it resumes)."""

        def retries(self, child: Any) -> bool:
            """May another child be tried after `child` failed?  Never here."""
            return False

        def tick(self) -> Iterator[Any]:
            status: Any = self.status  # type: ignore[has-type]
            if status != Status.RUNNING:
                for child in self.children:
                    if child.status != Status.INVALID:
                        child.stop(Status.INVALID)
                self.current_child = None
                self.finished = set()
                self.tried: set[int] = set()
                self.begin()
                self.initialise()
            while True:
                if self.current_child is None:
                    if len(self.finished) == len(self.children):
                        self.stop(Status.SUCCESS)
                        yield self
                        return
                    options = self.choices()
                    if not options:
                        self.stop(Status.FAILURE)
                        yield self
                        return
                    pick = self.rng.choice(options) if self.rng is not None else options[0]
                    self.current_child = pick
                child = self.current_child
                retry = False
                for node in child.tick():
                    yield node
                    if node is child and node.status != Status.SUCCESS:
                        if node.status == Status.RUNNING:
                            self.status = Status.RUNNING
                        elif self.retries(child):
                            retry = True
                            break
                        else:
                            self.stop(node.status)
                        yield self
                        return
                if retry:
                    self.tried.add(self.children.index(child))
                else:
                    self.finished.add(self.children.index(child))
                self.current_child = None

        def stop(self, new_status: Any = Status.INVALID) -> None:
            Composite.stop(self, new_status)

    class ReversibleImpl(AnyOrderImpl):  # type: ignore[misc, valid-type]
        """Run an r-group's children once each, forwards or backwards.

        For an r-group that holds other r-groups of three or more children,
        where two copies of the children (a Selector over two Sequences)
        would double the tree at every level.  The next child is chosen
        like :class:`AnyOrder`'s (the executor lets only the first or the
        last child start an r-group, and then only the next one in that
        direction), so it runs exactly the orders of the Selector form; and
        like the Selector, when the first child fails before any action of
        the group has run, it tries the other direction once.
        """

        def begin(self) -> None:
            self.before = len(self.tracker)

        def retries(self, child: Any) -> bool:
            # Nothing of the group ran: the other way (each first child once).
            return not self.finished and len(self.tracker) == self.before

        def choices(self) -> list[Any]:
            options = super().choices()
            if self.finished:
                return options
            return [c for c in options if self.children.index(c) not in self.tried]

    _CLASSES.update(
        Guard=Guard,
        EitherWay=EitherWay,
        AnyOrder=AnyOrderImpl,
        Reversible=ReversibleImpl,
        py_trees=py_trees,
    )
    return _CLASSES


_CLASSES: dict[str, Any] = {}

_ANY_ORDER_DOC = """Run every child once, one at a time, in any order the executor allows.

The py_trees composite for a u-group: a child, once started, runs until
it succeeds (so it stays contiguous) or fails (then the composite fails).
The next child is chosen among the unfinished ones that contain one of
the executor's valid next actions: the first such in canonical order, or
one drawn with `rng`.  When none remains, the composite fails; when all
have succeeded, it succeeds.
"""


def __getattr__(name: str) -> Any:
    if name in ("AnyOrder", "Reversible"):
        return _classes()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _factory(actions: Any, py_trees: Any) -> Callable[[str], Any]:
    behaviour_class = py_trees.behaviour.Behaviour

    def stub(name: str) -> Any:
        return py_trees.behaviours.Success(name=name)

    if actions is None:
        return stub
    if isinstance(actions, Mapping):
        table = actions

        def make(name: str) -> Any:
            maker = table.get(name)
            if maker is None:
                return stub(name)
            if isinstance(maker, behaviour_class) or not callable(maker):
                raise TypeError(
                    f"actions[{name!r}] must be a callable that returns a new behaviour "
                    f"(a behaviour can sit in one place only), not {type(maker).__name__}"
                )
            return maker()

        return _checked(make, behaviour_class)
    if callable(actions):
        return _checked(actions, behaviour_class)
    raise TypeError(
        "actions must be a mapping from action name to a behaviour factory, or a callable "
        f"that takes an action name and returns a behaviour, not {type(actions).__name__}"
    )


def _checked(make: Callable[[str], Any], behaviour_class: Any) -> Callable[[str], Any]:
    seen: set[int] = set()

    def call(name: str) -> Any:
        b: Any = make(name)
        if not isinstance(b, behaviour_class):
            raise TypeError(
                f"the factory for {name!r} returned {type(b).__name__}, not a behaviour"
            )
        if id(b) in seen or b.parent is not None:
            raise TypeError(f"the factory for {name!r} returned a behaviour already in use")
        seen.add(id(b))
        return b

    return call


def to_py_trees(
    model: TEM,
    actions: Mapping[str, Callable[[], Any]] | Callable[[str], Any] | None = None,
    domain: Any = None,
    *,
    rng: random.Random | None = None,
) -> Any:
    """A py_trees behaviour tree that runs the model's actions in a valid order.

    Parameters
    ----------
    model : TEM
        The task model (for a domain, ``domain.model``).
    actions : mapping or callable, optional
        How to build each action's behaviour: a mapping from action name to
        a factory (a callable with no argument returning a new
        ``py_trees.behaviour.Behaviour``), or one callable taking the action
        name.  A factory may be called twice for one action, since an
        r-group of three or more children may hold its children twice
        (once per direction).  Actions without a factory get a stub that succeeds at
        once (``py_trees.behaviours.Success``).
    domain : templan.domain.Domain, optional
        Guard the actions by the domain's preconditions too: the guards ask
        ``domain.planner()``, which offers only actions after which the
        whole task can still be completed.
    rng : random.Random, optional
        Draw the u-groups' order and the r-groups' direction at random;
        without it the tree takes the first valid option in canonical
        order (forwards first).

    Returns
    -------
    py_trees.behaviour.Behaviour
        The root.  Tick it (``root.tick_once()`` or a
        ``py_trees.trees.BehaviourTree``) until its status is ``SUCCESS``;
        :func:`progress` tells what has run.

    Raises
    ------
    ImportError
        If py_trees is not installed (``pip install "templan[interop]"``).
    TemplanError
        If the model is empty, or is not the domain's model.
    UnknownActionError
        If `actions` is a mapping with a key that is not one of the
        model's actions (a typo would otherwise leave a stub in its place).
    TypeError
        If `actions` is neither a mapping nor a callable, or a factory does
        not return a new behaviour.

    Notes
    -----
    Built without recursion: one behaviour per group and two per action
    (the guard and the action), times two below an r-group of three or
    more children, which becomes a Selector over its two Sequences.  An
    r-group that holds such r-groups itself becomes a ``Reversible``
    composite instead (its children once, run forwards or backwards as the
    executor allows), so nothing is copied more than once and the tree has
    O(n) behaviours however the r-groups nest.  py_trees ticks
    recursively (one generator per level), so a model nested deeper than
    the recursion limit can be built but not ticked.  Each guard costs an
    O(depth) executor check per start; each :class:`AnyOrder` (or
    ``Reversible``) choice asks for the valid next actions.

    Examples
    --------
    >>> import py_trees
    >>> from templan import parse
    >>> from templan.interop.py_trees import progress, to_py_trees
    >>> root = to_py_trees(parse("<[a b c] {d e}>"))
    >>> print(py_trees.display.unicode_tree(root).strip())  # doctest: +SKIP
    >>> while root.status != py_trees.common.Status.SUCCESS:
    ...     root.tick_once()
    >>> progress(root).prefix
    ('a', 'b', 'c', 'd', 'e')
    """
    from ..errors import TemplanError

    classes = _classes()
    py_trees = classes["py_trees"]
    tree = model._require()
    if domain is not None:
        if domain.model != model:
            raise TemplanError(
                "the model is not the domain's model: pass domain.model "
                f"({domain.model}) or leave domain out"
            )
        tracker: Executor = domain.planner()
    else:
        tracker = model.executor()
    if isinstance(actions, Mapping):
        from ..errors import UnknownActionError

        for name in actions:
            if name not in tree.index:
                raise UnknownActionError(name, tree.names)
    make = _factory(actions, py_trees)
    root = _build(tree, tracker, make, classes, py_trees, rng)
    setattr(root, _TRACKER, tracker)
    return root


def _group_name(tree: Tree, v: int) -> str:
    """The group in notation, or its kind, ends and size when long (O(1) then)."""
    from .._tree import CLOSE, OPEN
    from ..notation import format_tree

    size = tree.end[v] - tree.start[v] + 1
    if size <= 8:
        return format_tree(tree, node=v)
    k, names = tree.kind[v], tree.names
    return f"{OPEN[k]}{names[tree.start[v]]} ... {names[tree.end[v]]}{CLOSE[k]} ({size} actions)"


def _build(
    tree: Tree,
    tracker: Executor,
    make: Callable[[str], Any],
    classes: dict[str, Any],
    py_trees: Any,
    rng: random.Random | None,
) -> Any:
    """Build bottom-up with an explicit stack (no recursion on depth).

    A task ``(v, slots, i, built)`` builds node `v` into ``slots[i]``: first
    (``built`` is None) it queues its children into a fresh list, then,
    popped again with that list filled, it makes the group's behaviour.
    Below an innermost r-group of three or more children every child is
    built twice; an r-group holding such groups is a ``Reversible``.
    """
    kind, children, names, start, end = tree.kind, tree.children, tree.names, tree.start, tree.end
    guard, either, any_order = classes["Guard"], classes["EitherWay"], classes["AnyOrder"]
    reversible = classes["Reversible"]
    # holds_r3[v]: the subtree of v has an r-group of three or more children.
    holds_r3 = [False] * len(kind)
    for v in reversed(tree.preorder):
        kids = children[v]
        if kids is not None:
            below = any(holds_r3[c] for c in kids)
            holds_r3[v] = below or (kind[v] == R and len(kids) > 2)
    sequence = py_trees.composites.Sequence
    result: list[Any] = [None]
    stack: list[tuple[int, list[Any], int, list[Any] | None]] = [(tree.root, result, 0, None)]
    while stack:
        v, slots, i, built = stack.pop()
        if kind[v] == LEAF:
            slots[i] = guard(names[v], make(names[v]), tracker)
            continue
        kids = children[v]
        assert kids is not None
        k = kind[v]
        m = len(kids)
        twice = k == R and m > 2 and not any(holds_r3[c] for c in kids)
        if built is None:
            built = [None] * (2 * m if twice else m)
            stack.append((v, slots, i, built))
            for copy in (1, 0) if twice else (0,):
                for j in range(m - 1, -1, -1):
                    stack.append((kids[j], built, copy * m + j, None))
            continue
        name = _group_name(tree, v)
        if k == S:
            node = sequence(name=name, memory=True, children=built)
        elif twice:
            node = either(
                name,
                [
                    sequence(name="forward", memory=True, children=built[:m]),
                    sequence(name="backward", memory=True, children=built[m:][::-1]),
                ],
                tracker,
                rng,
            )
        elif k == R and m > 2:
            node = reversible(name, built, tracker, [(start[c], end[c]) for c in kids], rng)
        else:
            node = any_order(name, built, tracker, [(start[c], end[c]) for c in kids], rng)
        slots[i] = node
    return result[0]


def progress(root: Any) -> Executor:
    """The executor that guards a tree made by :func:`to_py_trees`.

    Its ``prefix`` is the actions executed so far, in order; ``done`` says
    whether the task is complete.  With a domain it is the domain's
    planner (it also has ``facts``).  Do not step it yourself: the tree's
    guards do.

    Raises
    ------
    TypeError
        If `root` was not made by :func:`to_py_trees`.
    """
    tracker = getattr(root, _TRACKER, None)
    if tracker is None:
        raise TypeError("progress() takes the root returned by to_py_trees()")
    return tracker  # type: ignore[no-any-return]

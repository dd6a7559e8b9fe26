"""The :class:`TEM` (Task Execution Model) and its read-only :class:`Node` views.

A TEM is a tree whose leaves are actions and whose internal nodes (groups)
say how their children may be ordered: ``<...>`` an s-group (this order),
``{...}`` an r-group (this order or its reverse) and ``[...]`` a u-group
(any order), every group contiguous in every plan.  See
``docs/concepts.md`` and the contract in ``semantics.md``.

Internally a model is a flat :class:`~templan._tree.Tree` (parallel lists,
no object per node) plus the *generator* of its groups, which is what makes
:meth:`TEM.add` cost O(n).  The methods here delegate to one module per
family of algorithms (``learn``, ``notation``, ``check``, ``orders``,
``execute``, ``teach``, ``serialize``), each tested and benchmarked alone.
"""

from __future__ import annotations

import random
import threading
from collections.abc import Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from ._tree import KIND_CHAR, LEAF, S, Tree, U

if TYPE_CHECKING:  # pragma: no cover
    from .check import PlanCheck
    from .constraints import Constraint
    from .execute import Executor
    from .explain import ModelDiff

__all__ = ["TEM", "Node"]

#: Guards the one-time creation of each model's lock (see ``TEM._mutex``).
_LOCK_CREATION = threading.Lock()


class Node:
    """A read-only view of one node (group or action) of a model.

    Nodes are snapshots: after :meth:`TEM.add` changes the model, views
    taken before keep describing the old tree.

    Attributes
    ----------
    kind : str
        ``"s"``, ``"r"`` or ``"u"`` for a group, ``"action"`` for a leaf.
    name : str or None
        The action name of a leaf, ``None`` for a group.

    Examples
    --------
    >>> from templan import parse
    >>> root = parse("<{a b} c>").root
    >>> root.kind, [str(c) for c in root.children]
    ('s', ['{a b}', 'c'])
    >>> root.children[0].children[1].name
    'b'
    """

    __slots__ = ("_id", "_tree")

    def __init__(self, tree: Tree, node_id: int):
        self._tree = tree
        self._id = node_id

    @property
    def kind(self) -> str:
        """``"s"``, ``"r"``, ``"u"``, or ``"action"`` for a leaf."""
        k = self._tree.kind[self._id]
        return "action" if k == LEAF else KIND_CHAR[k]

    @property
    def is_leaf(self) -> bool:
        """True for an action."""
        return self._tree.kind[self._id] == LEAF

    @property
    def name(self) -> str | None:
        """The action's name, or ``None`` for a group."""
        if self._tree.kind[self._id] == LEAF:
            return self._tree.names[self._id]
        return None

    @property
    def children(self) -> tuple[Node, ...]:
        """Child nodes in canonical order (empty for an action). O(k)."""
        kids = self._tree.children[self._id]
        if kids is None:
            return ()
        tree = self._tree
        return tuple(Node(tree, c) for c in kids)

    @property
    def parent(self) -> Node | None:
        """The enclosing group, ``None`` for the root. O(1)."""
        p = self._tree.parent[self._id]
        return None if p < 0 else Node(self._tree, p)

    @property
    def actions(self) -> tuple[str, ...]:
        """The actions under this node, in canonical order. O(size)."""
        t = self._tree
        return t.names[t.start[self._id] : t.end[self._id] + 1]

    @property
    def size(self) -> int:
        """Number of actions under this node. O(1)."""
        return self._tree.end[self._id] - self._tree.start[self._id] + 1

    def notation(self, compact: bool = False) -> str:
        """This subtree in bracket notation (see :meth:`TEM.notation`)."""
        from .notation import format_tree

        return format_tree(self._tree, compact=compact, node=self._id)

    def __str__(self) -> str:
        return self.notation()

    def __repr__(self) -> str:
        if self.is_leaf:
            return f"<Node action {self.name!r}>"
        text = self.notation()
        if len(text) > 60:
            text = text[:57] + "..."
        return f"<Node {self.kind}-group {text}>"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Node):
            return NotImplemented
        return self._tree is other._tree and self._id == other._id

    def __hash__(self) -> int:
        return hash((id(self._tree), self._id))


class TEM:
    """A Task Execution Model: the groups every demonstration kept together.

    Build one with :func:`templan.learn` (from demos), :func:`templan.parse`
    (from bracket notation), :meth:`TEM.from_dict` / :meth:`TEM.from_json`,
    or start empty and :meth:`add` demos one at a time.

    Parameters
    ----------
    demos : iterable of sequence of str, optional
        Demonstrations to learn from, as with :func:`templan.learn`.  With
        none, the model is empty until the first :meth:`add`.

    Notes
    -----
    Two models are equal when they accept exactly the same plans, whatever
    the demos or the text they came from; ``hash`` follows ``==``.  A model
    used as a dict key or set member must not then be changed by
    :meth:`add`.

    Threads: a model may be shared.  :meth:`add` holds the model's own lock
    while it reads and replaces the tree, so concurrent adds lose nothing
    (the result equals learning every demo, in any order); questions
    (:meth:`accepts`, :meth:`count`, :meth:`plans`, ...) read the immutable
    tree of the moment without locking and see the model before or after a
    concurrent :meth:`add`, never half of one.  An :class:`~templan.Executor`
    (or a :class:`~templan.Planner`) holds a position and is for one thread;
    make one per thread (:meth:`executor` is O(1)).

    Examples
    --------
    >>> from templan import TEM
    >>> model = TEM()
    >>> model.add(["a", "b", "c", "d"])
    True
    >>> model.add(["b", "a", "c", "d"])
    True
    >>> model.add(["a", "b", "c", "d"])   # nothing new
    False
    >>> print(model)
    <{a b} c d>
    >>> model.n_demos
    3
    """

    __slots__ = ("__weakref__", "_hash", "_lock", "_n_demos", "_summary", "_tree")

    def __init__(self, demos: Iterable[Sequence[str]] | None = None):
        self._tree: Tree | None = None
        self._summary: tuple[list[int], list[int], list[bool]] | None = None
        self._n_demos = 0
        self._hash: int | None = None
        self._lock: threading.Lock | None = None  # made on the first add (see _mutex)
        if demos is not None:
            from .learn import learn

            other = learn(demos)
            self._set(other._tree, other._summary, other._n_demos)

    # -- construction helpers (internal) ---------------------------------
    @classmethod
    def _from_tree(
        cls,
        tree: Tree,
        summary: tuple[list[int], list[int], list[bool]] | None = None,
        n_demos: int = 0,
    ) -> TEM:
        model = cls.__new__(cls)
        model._tree = tree
        model._summary = summary
        model._n_demos = n_demos
        model._hash = None
        model._lock = None
        return model

    def _set(
        self,
        tree: Tree | None,
        summary: tuple[list[int], list[int], list[bool]] | None,
        n_demos: int,
    ) -> None:
        self._tree = tree
        self._summary = summary
        self._n_demos = n_demos
        self._hash = None

    def _mutex(self) -> threading.Lock:
        """This model's lock, serialising :meth:`add` (made once, thread-safely)."""
        lock = getattr(self, "_lock", None)  # unset on a model made by __new__
        if lock is None:
            with _LOCK_CREATION:
                lock = getattr(self, "_lock", None)
                if lock is None:
                    lock = self._lock = threading.Lock()
        return lock

    def _generator(self) -> tuple[list[int], list[int], list[bool]]:
        """The ``(R, L, flips)`` summary of the groups, built on demand."""
        if self._summary is None:
            from ._intervals import tree_generator

            assert self._tree is not None
            self._summary = tree_generator(self._tree)
        return self._summary

    def _require(self) -> Tree:
        if self._tree is None:
            from .errors import TemplanError

            raise TemplanError("the model is empty: add a demonstration first")
        return self._tree

    # -- learning ---------------------------------------------------------
    def add(self, demo: Sequence[str]) -> bool:
        """Learn from one more demonstration (TEM++).

        The result equals :func:`templan.learn` of every demo seen so far,
        in any order.

        Parameters
        ----------
        demo : sequence of str
            Every action of the model exactly once (the first demo of an
            empty model defines the actions and the canonical order).

        Returns
        -------
        bool
            True if the model changed (the demo was not accepted before).

        Raises
        ------
        DemoError
            If `demo` is a bare string, is empty, or repeats, lacks or adds
            an action; the message names the position and the action.  The
            model is then unchanged.

        Notes
        -----
        O(n): the demo's generator of common intervals with the first demo
        is computed with monotone stacks, combined elementwise with the
        model's, and the tree is rebuilt from the result.  A demo the
        model already accepts costs one O(n) check.  Safe from several
        threads at once: adds to one model take turns (its lock).

        Examples
        --------
        >>> from templan import learn
        >>> model = learn(["a b c d".split()])
        >>> model.add("b d a c".split())
        True
        >>> print(model)
        [a b c d]
        """
        from .learn import add_demo

        with self._mutex():  # concurrent adds would otherwise lose updates
            return add_demo(self, demo)

    @property
    def n_demos(self) -> int:
        """Number of demonstrations learned from (0 for a parsed model)."""
        return self._n_demos

    # -- structure --------------------------------------------------------
    @property
    def actions(self) -> tuple[str, ...]:
        """Every action, in canonical order (first demo order). O(1)."""
        return () if self._tree is None else self._tree.names

    @property
    def root(self) -> Node:
        """The root node (a group, or the single action of a 1-action model)."""
        tree = self._require()
        return Node(tree, tree.root)

    def groups(self) -> Iterator[Node]:
        """Yield every group (internal node), parents before children.

        Examples
        --------
        >>> from templan import parse
        >>> [str(g) for g in parse("<{a b} c>").groups()]
        ['<{a b} c>', '{a b}']
        """
        tree = self._tree
        if tree is None:
            return iter(())
        return (Node(tree, v) for v in tree.preorder)

    def node(self, action: str) -> Node:
        """The leaf node of `action`.

        Raises
        ------
        UnknownActionError
            If `action` is not one of the model's actions.
        """
        tree = self._require()
        i = tree.index.get(action) if isinstance(action, str) else None
        if i is None:
            from .errors import UnknownActionError

            raise UnknownActionError(action, tree.names)
        return Node(tree, i)

    def notation(self, compact: bool = False) -> str:
        """The model in bracket notation.

        Parameters
        ----------
        compact : bool
            Thesis style with no separators, e.g. ``{<[abcd]efg>{hij<kl>}}``;
            only for models whose actions are single characters.

        Raises
        ------
        NotationError
            If `compact` is set and some action is longer than one character.

        Examples
        --------
        >>> from templan import parse
        >>> m = parse("{<[a b c d] e f g> {h i j <k l>}}")
        >>> m.notation(compact=True)
        '{<[abcd]efg>{hij<kl>}}'
        """
        if self._tree is None:
            return ""
        from .notation import format_tree

        return format_tree(self._tree, compact=compact)

    def __str__(self) -> str:
        return self.notation()

    def __repr__(self) -> str:
        if self._tree is None:
            return "templan.TEM()"
        return f"templan.parse({self.notation()!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, TEM):
            return NotImplemented
        if self._tree is None or other._tree is None:
            return self._tree is None and other._tree is None
        if self is other:
            return True
        from .compare import trees_equal

        return trees_equal(self._tree, other._tree)

    def __hash__(self) -> int:
        if self._hash is None:
            from .compare import canonical_text

            self._hash = hash(canonical_text(self._tree)) if self._tree is not None else 0
        return self._hash

    def copy(self) -> TEM:
        """An independent copy (adding to one does not change the other). O(1)."""
        # Trees and summaries are never mutated in place, so sharing is safe.
        return TEM._from_tree(self._tree, self._summary, self._n_demos) if self._tree else TEM()

    def __copy__(self) -> TEM:
        return self.copy()

    def __deepcopy__(self, memo: dict[int, Any]) -> TEM:
        return self.copy()

    def __getstate__(self) -> dict[str, Any]:
        return self.to_dict()

    def __setstate__(self, state: dict[str, Any]) -> None:
        other = TEM.from_dict(state)
        self._set(other._tree, other._summary, other._n_demos)

    # -- questions ----------------------------------------------------------
    def accepts(self, plan: Sequence[str]) -> bool:
        """Is `plan` one of the model's valid execution orders?

        Every group must be contiguous in `plan`, s-groups in order and
        r-groups in order or exactly reversed.  O(n).

        Raises
        ------
        DemoError
            If `plan` is a bare string (use ``.split()`` or ``list()``).

        Examples
        --------
        >>> from templan import parse
        >>> m = parse("<{a b} c>")
        >>> m.accepts(["b", "a", "c"]), m.accepts(["a", "c", "b"])
        (True, False)
        """
        from .check import accepts

        return accepts(self, plan)

    def check(self, plan: Sequence[str]) -> PlanCheck:
        """Check `plan` and explain what is wrong with it. O(n).

        Returns
        -------
        PlanCheck
            Truthy when the plan is valid; otherwise ``.problems`` lists the
            unknown, repeated and missing actions, or the first position
            where the plan leaves the model, the group it breaks and how.
            An unknown action that stands for a missing one (a close name,
            or the only one left) says "did you mean" it (in ``expected``),
            and ``str()`` then prints that action's "missing" problem no
            more: one typo, one line; the other missing actions share one
            line.  An action repeated (or an unknown one written) many
            times is one problem at its first repeat, with ``count``.

        Examples
        --------
        >>> from templan import parse
        >>> result = parse("<{a b} c>").check(["a", "c", "b"])
        >>> bool(result)
        False
        >>> print(result.problems[0])
        position 1: 'c' splits apart {a b} (expected 'b')
        >>> print(parse("<pick place pour>").check(["pick", "plaec", "pour"]))
        position 1: unknown action 'plaec' (did you mean 'place'?)
        """
        from .check import check

        return check(self, plan)

    def count(self) -> int:
        """Number of valid plans, exactly.

        The product over groups of 1 (s), 2 (r) and k! (u with k children).
        O(number of groups): one pass over the groups in C, then a few
        big-integer products (the factorials as prime exponents); the
        answer is cached per model.

        Examples
        --------
        >>> from templan import parse
        >>> parse("{<[a b c d] e f g> {h i j <k l>}}").count()
        96
        """
        from .orders import count

        return count(self)

    def plans(self) -> Iterator[tuple[str, ...]]:
        """Yield every valid plan once, lazily, as tuples.

        The first plan is the canonical order. O(n) per plan.

        Examples
        --------
        >>> from templan import parse
        >>> list(parse("<{a b} c>").plans())
        [('a', 'b', 'c'), ('b', 'a', 'c')]
        """
        from .orders import plans

        return plans(self)

    def sample(self, rng: random.Random | None = None) -> tuple[str, ...]:
        """Draw a plan uniformly at random from all valid plans. O(n).

        Parameters
        ----------
        rng : random.Random, optional
            Source of randomness; a fresh unseeded one if omitted.

        Raises
        ------
        TypeError
            If `rng` is not a random generator (a seed: ``random.Random(7)``).

        Examples
        --------
        >>> import random
        >>> from templan import parse
        >>> parse("<{a b} c>").sample(random.Random(0)) in {("a", "b", "c"), ("b", "a", "c")}
        True
        """
        from .orders import sample

        return sample(self, rng)

    def executor(self) -> Executor:
        """A step-by-step executor (lazy traversal) starting from no action.

        Examples
        --------
        >>> from templan import parse
        >>> ex = parse("<{a b} c>").executor()
        >>> ex.valid_next()
        ('a', 'b')
        >>> ex.step("b").valid_next()
        ('a',)
        """
        from .execute import Executor

        return Executor(self)

    def teaching_set(self) -> list[tuple[str, ...]]:
        """A smallest list of demos from which :func:`learn` gives this model.

        One demo for a single s-group, otherwise two, or three when some
        r-group has an r-group child or some u-group has exactly three
        children (see ``docs/teaching.md`` for the proof).  O(n).

        Examples
        --------
        >>> from templan import learn, parse
        >>> m = parse("{[a b c] <d e f g> {h <j k> l}}")
        >>> demos = m.teaching_set()
        >>> len(demos), learn(demos) == m
        (3, True)
        """
        from .teach import teaching_set

        return teaching_set(self)

    # -- serialisation -------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: format tag, actions, notation and demo count.

        Examples
        --------
        >>> from templan import parse
        >>> parse("<{a b} c>").to_dict()["model"]
        '<{a b} c>'
        """
        from .serialize import to_dict

        return to_dict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TEM:
        """Rebuild a model from :meth:`to_dict` output.

        Raises
        ------
        ModelFormatError
            If a key is missing or of the wrong type, or the notation does
            not match the listed actions.
        """
        from .serialize import from_dict

        return from_dict(data)

    def to_json(self, **kwargs: Any) -> str:
        """:meth:`to_dict` as a JSON string (keyword arguments go to ``json.dumps``)."""
        from .serialize import to_json

        return to_json(self, **kwargs)

    @classmethod
    def from_json(cls, text: str | bytes) -> TEM:
        """Rebuild a model from :meth:`to_json` output.

        Raises
        ------
        ModelFormatError
            If `text` is not JSON or not a serialised model.
        """
        from .serialize import from_json

        return from_json(text)

    # -- display and explanation (templan.draw, templan.explain) ---------------
    def _repr_svg_(self) -> str | None:
        """The model as an SVG picture, for Jupyter (see :func:`templan.draw.to_svg`).

        Returns None (no picture) for an empty model or one with more than
        ``templan.draw.REPR_LIMIT`` actions.  O(n).

        Examples
        --------
        >>> from templan import parse
        >>> parse("<{a b} c>")._repr_svg_().count('class="action"')
        3
        """
        from .draw import _repr_svg

        return _repr_svg(self)

    def _repr_html_(self) -> str:
        """The notation, the plan count and the picture, for Jupyter notebooks.

        Large models show the text only.  O(n).

        Examples
        --------
        >>> from templan import parse
        >>> html = parse("<{a b} c>")._repr_html_()
        >>> "2 valid plans" in html and "<svg" in html
        True
        """
        from .draw import _repr_html

        return _repr_html(self)

    def to_dot(self, **options: Any) -> str:
        """The model as Graphviz DOT text (see :func:`templan.draw.to_dot`).

        Parameters
        ----------
        **options
            ``name`` (the graph's name) and ``legend`` (a key of the kinds).

        Returns
        -------
        str
            A digraph: groups as coloured pills, actions in one row, the
            edges of s- and r-groups numbered in order.  O(n).

        Raises
        ------
        TemplanError
            If the model is empty.

        Examples
        --------
        >>> from templan import parse
        >>> dot = parse("<{a b} c>").to_dot()
        >>> dot.startswith('digraph "TEM" {'), dot.count(" -> ")
        (True, 4)
        """
        from .draw import to_dot

        return to_dot(self, **options)

    def to_mermaid(self, **options: Any) -> str:
        """The model as a Mermaid flowchart (see :func:`templan.draw.to_mermaid`).

        Parameters
        ----------
        **options
            ``direction``: ``"TD"`` (top-down, the default) or ``"LR"``.

        Returns
        -------
        str
            Flowchart text that GitHub renders in a ```` ```mermaid ```` block. O(n).

        Raises
        ------
        TemplanError
            If the model is empty.

        Examples
        --------
        >>> from templan import parse
        >>> parse("<{a b} c>").to_mermaid().splitlines()[0]
        'flowchart TD'
        """
        from .draw import to_mermaid

        return to_mermaid(self, **options)

    def to_tree_text(self, **options: Any) -> str:
        """The model as an indented terminal tree (see :func:`templan.draw.to_tree_text`).

        Parameters
        ----------
        **options
            ``max_indent`` (guides shown per line) and ``ascii`` (no
            box-drawing characters).

        Returns
        -------
        str
            One line per node, kinds spelled out. O(n) for trees up to
            `max_indent` deep.

        Raises
        ------
        TemplanError
            If the model is empty.

        Examples
        --------
        >>> from templan import parse
        >>> print(parse("<{a b} c>").to_tree_text(), end="")
        s-group (in this order)
        ├── r-group (in this order or reversed)
        │   ├── a
        │   └── b
        └── c
        """
        from .draw import to_tree_text

        return to_tree_text(self, **options)

    def explain(self, **options: Any) -> str:
        """The model's constraints in plain English (see :func:`templan.explain.explain`).

        Parameters
        ----------
        **options
            ``max_items``: how many children a line lists before it
            abbreviates.

        Returns
        -------
        str
            The numbers of actions, groups and valid plans, then one line
            per group naming it by its actions. O(n).

        Raises
        ------
        TemplanError
            If the model is empty.

        Examples
        --------
        >>> from templan import parse
        >>> print(parse("<pickup_cup place_cup>").explain(), end="")
        2 actions in 1 group (1 in order); 1 valid plan.
        - pickup_cup and place_cup happen in this order
        """
        from .explain import explain

        return explain(self, **options)

    def diff(self, other: TEM) -> ModelDiff:
        """What changes from this model to `other` (see :func:`templan.explain.diff`).

        Parameters
        ----------
        other : TEM
            A model over the same actions, e.g. this one after another demo.

        Returns
        -------
        ModelDiff
            The groups that appear, disappear or change kind or order; its
            ``str()`` is a text report and ``templan.draw(other,
            highlight=diff)`` marks them in a picture. O(n).

        Raises
        ------
        UnknownActionError
            If the models do not have the same actions.
        TemplanError
            If a model is empty.

        Examples
        --------
        >>> from templan import parse
        >>> before = parse("<a b c>")
        >>> after = before.copy()
        >>> after.add(["a", "c", "b"])
        True
        >>> print(before.diff(after), end="")
        1 new; 1 valid plan before, 2 valid plans after.
        + new r-group {b c}
        """
        from .explain import diff

        return diff(self, other)

    # -- planners and toolkits (templan.interop) ---------------------------------
    def constraints(self) -> Iterator[Constraint]:
        """Yield the model's explicit ordering and contiguity constraints.

        One per group, parents first: an :class:`~templan.constraints.Order`
        of the children for an s-group, an :class:`~templan.constraints.Either`
        of the two orders for an r-group, and a
        :class:`~templan.constraints.Contiguous` for each child group of a
        u-group.  A plan satisfies them all exactly when the model accepts
        it.

        Yields
        ------
        Contiguous, Order or Either
            Small frozen dataclasses with a ``holds(plan)`` method.

        Raises
        ------
        TemplanError
            If the model is empty.

        See Also
        --------
        templan.constraints.constraints, allows

        Notes
        -----
        Lazy; the output lists each group's actions, O(n * depth) in all.
        No recursion.

        Examples
        --------
        >>> from templan import parse
        >>> [str(c) for c in parse("<{a b} [c d e]>").constraints()]
        ['(a b) < (c d e)', '(a) < (b)  or  (b) < (a)']
        """
        from .constraints import constraints

        return constraints(self)

    def allows(self, prefix: Sequence[str] | Executor, action: str) -> bool:
        """May `action` come next after `prefix` (and still complete a plan)?

        Parameters
        ----------
        prefix : sequence of str, or Executor
            The actions executed so far (an invalid prefix allows nothing).
        action : str
            The candidate next action.

        Returns
        -------
        bool

        Raises
        ------
        UnknownActionError
            If `action` or an action of `prefix` is not one of the model's.
        DemoError
            If `prefix` is a bare string.

        See Also
        --------
        templan.constraints.allows, executor

        Notes
        -----
        O(depth) when successive calls extend or backtrack the previous
        prefix by a few actions (one executor per thread is reused);
        O(n) for an unrelated prefix.

        Examples
        --------
        >>> from templan import parse
        >>> m = parse("<{a b} c>")
        >>> m.allows(["b"], "a"), m.allows(["b"], "c")
        (True, False)
        """
        from .constraints import allows

        return allows(self, prefix, action)

    # -- robust learning (templan.robust) ------------------------------------------
    def check_prefix(self, prefix: Sequence[str]) -> Any:
        """Is `prefix` the start of a valid plan, and where does it leave the model?

        Parameters
        ----------
        prefix : sequence of str
            The actions done so far (possibly none, possibly all).

        Returns
        -------
        PrefixCheck
            Truthy when some valid plan starts with `prefix`; ``.open_groups``
            (outermost first), ``.valid_next``, ``.remaining`` and the exact
            number of ways to finish, ``.completions``.  For an invalid
            prefix, ``.problems`` (unknown or repeated actions, or the first
            position where it leaves the model) and ``.valid_length``.

        Raises
        ------
        DemoError
            If `prefix` is a bare string.
        TemplanError
            If the model is empty.

        See Also
        --------
        templan.robust.check_prefix, executor

        Notes
        -----
        O(n + depth * len(prefix)); the number of completions is a product
        over the groups (an unstarted group counts 1, 2 or k!, a started
        u-group the factorial of its unstarted children).  No recursion.

        Examples
        --------
        >>> from templan import parse
        >>> result = parse("<[a b c] {d e}>").check_prefix(["b", "a"])
        >>> bool(result), result.valid_next, result.completions
        (True, ('c',), 2)
        >>> result.open_groups
        ('<[a b c] {d e}>', '[a b c]')
        """
        from .robust import check_prefix

        return check_prefix(self, prefix)

    # -- invariants ------------------------------------------------------------
    def _check(self) -> None:
        """Assert every structural rule of semantics.md (tests call this)."""
        tree = self._tree
        if tree is None:
            assert self._summary is None
            return
        n = tree.n
        kind, children, start, end, parent = (
            tree.kind,
            tree.children,
            tree.start,
            tree.end,
            tree.parent,
        )
        assert len(set(tree.names)) == n
        assert all(tree.index[a] == i for i, a in enumerate(tree.names))
        for i in range(n):
            assert kind[i] == LEAF and children[i] is None and start[i] == end[i] == i
        seen = set()
        for v in tree.preorder:
            kids = children[v]
            assert kids is not None and len(kids) >= 2, "groups have two or more children"
            assert kind[v] in KIND_CHAR
            if kind[v] == U:
                assert len(kids) >= 3, "a two-child group is linear"
            assert start[kids[0]] == start[v] and end[kids[-1]] == end[v]
            for a, b in zip(kids, kids[1:]):
                assert end[a] + 1 == start[b], "children are consecutive intervals"
            for c in kids:
                assert parent[c] == v
                if kind[v] == S:
                    assert kind[c] != S, "nested s-groups are absorbed"
                seen.add(c)
        assert start[tree.root] == 0 and end[tree.root] == n - 1
        assert parent[tree.root] == -1
        assert len(seen) + 1 == len(kind), "every node but the root has one parent"

"""A TEM plus *free* actions: floating (required) and optional actions.

A free action ``f`` is not part of the tree.  It has a *scope*: either the
whole plan ("anywhere"), or a group ``G`` of the core model, in which case
``f`` must come strictly inside ``G``: after the first and before the last
of ``G``'s actions.  A floating action occurs exactly once; an optional
action at most once.

Counting.  Insert the present free actions into a core plan one at a time,
innermost scope first (ties in a fixed order).  When ``f`` with scope ``G``
is inserted, the span of ``G`` holds ``|G|`` core actions plus the ``c``
free actions already inserted whose scope lies inside ``G``, so ``f`` has
``|G| + c - 1`` places strictly inside it (``n + c + 1`` places anywhere,
``n`` the number of core actions).  Different choices give different plans
and every valid plan arises once (take the free actions out again, outermost
first), and the number of places does not depend on the core plan.  Hence
``count = core.count() * prod(|G_f| + c_f - 1)`` for floating actions, and a
sum over the present subsets (a small dynamic programme over the laminar
family of scopes) when some are optional.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from .._tree import CLOSE, LEAF, OPEN, Tree, U
from ..check import PlanCheck, Problem, accepts_positions, scan_plan
from ..errors import ModelFormatError, PlanError, UnknownActionError
from ..learn import check_sequence

if TYPE_CHECKING:  # pragma: no cover
    from ..execute import Executor
    from ..model import TEM
    from ._partial import PrefixCheck
    from ._report import RobustReport

__all__ = ["RobustTEM", "RobustExecutor"]


def short(tree: Tree, node: int, limit: int = 12) -> str:
    """A node in notation, shortened to its first and last actions when long.

    O(limit) for a long node (unlike slicing every name out of it), so that
    listing every group of a 100,000-deep chain stays linear.
    """
    start, end = tree.start[node], tree.end[node]
    size = end - start + 1
    if size <= limit or tree.kind[node] == LEAF:
        from ..notation import format_tree

        return format_tree(tree, node=node)
    names = tree.names
    k = tree.kind[node]
    head = " ".join(names[start : start + 3])
    tail = " ".join(names[end - 1 : end + 1])
    return f"{OPEN[k]}{head} ... {tail}{CLOSE[k]} ({size} actions)"


def group_text(tree: Tree, lo: int, hi: int) -> str:
    """Notation of the core group covering reference indices ``lo..hi``."""
    v = _group_node(tree, lo, hi)
    if v is None:  # pragma: no cover - scopes are validated groups
        return "(" + " ".join(tree.names[lo : hi + 1]) + ")"
    node, first, last = v
    if first is None:
        return short(tree, node)
    kids = tree.children[node]
    assert kids is not None
    from ..notation import format_tree

    if hi - lo + 1 > 12:
        names = tree.names
        return (
            f"{OPEN[tree.kind[node]]}{' '.join(names[lo : lo + 3])} ..."
            f" {' '.join(names[hi - 1 : hi + 1])}{CLOSE[tree.kind[node]]} ({hi - lo + 1} actions)"
        )
    assert last is not None
    inner = " ".join(format_tree(tree, node=c) for c in kids[first : last + 1])
    return f"{OPEN[tree.kind[node]]}{inner}{CLOSE[tree.kind[node]]}"


def _group_node(tree: Tree, lo: int, hi: int) -> tuple[int, int | None, int | None] | None:
    """Locate the group ``lo..hi``: ``(node, None, None)`` if it is a node,
    ``(node, i, j)`` if it is the run of children ``i..j`` of a linear node,
    ``None`` if it is not a group of the tree."""
    n = tree.n
    if not 0 <= lo < hi < n:
        return None
    parent, start, end, kind = tree.parent, tree.start, tree.end, tree.kind
    v = lo
    while v >= 0 and end[v] < hi:
        v = parent[v]
    # v: the smallest node starting at or before lo that reaches hi ... climb
    # from leaf lo to the first ancestor covering hi.
    if v < 0:  # pragma: no cover - the root covers everything
        return None
    if start[v] == lo and end[v] == hi:
        return v, None, None
    if kind[v] == U or kind[v] == LEAF:
        return None
    kids = tree.children[v]
    assert kids is not None
    first = last = None
    for i, c in enumerate(kids):
        if start[c] == lo:
            first = i
        if end[c] == hi:
            last = i
    if first is None or last is None:
        return None
    return v, first, last


class _Free:
    __slots__ = ("hi", "lo", "name", "required", "size")

    def __init__(self, name: str, lo: int | None, hi: int | None, required: bool):
        self.name = name
        self.lo = lo
        self.hi = hi
        self.required = required
        self.size = -1 if lo is None else hi - lo + 1  # type: ignore[operator]


class RobustTEM:
    """A core TEM plus floating and optional actions.

    A *floating* action occurs exactly once, anywhere in the plan or strictly
    inside one group of the core (its *scope*); an *optional* action is the
    same but may be left out.  Everything else is the core model's business.
    Returned by :func:`templan.learn` with `floating` or `outliers`, by
    :func:`templan.robust.learn_robust`, and for variants with optional
    actions by :func:`templan.robust.learn_variants`.

    Parameters
    ----------
    core : TEM
        The model of the other actions (not empty).
    floating : mapping or iterable of str, optional
        Floating actions, each mapped to its scope: ``None`` for anywhere,
        or the actions of a group of `core` (a node, or consecutive children
        of an s- or r-group).  A plain list means "anywhere" for each.
        Scopes of different free actions must be nested or disjoint.
    optional : mapping or iterable of str, optional
        Optional actions, in the same form.
    report : RobustReport, optional
        What learning set aside (filled in by the learners).

    Raises
    ------
    ModelFormatError
        If a free action is also a core action or listed twice, a scope is
        not a group of `core`, or two scopes overlap.
    UnknownActionError
        If a scope names an action that is not in `core`.

    Notes
    -----
    A plan is valid when its core actions, in order, form a plan of `core`,
    every floating action occurs once and every optional one at most once,
    and each of them lies strictly inside its scope (after the scope's first
    core action and before its last).  Counting and enumerating are exact;
    see ``docs/robust.md``.

    Examples
    --------
    >>> from templan import parse
    >>> from templan.robust import RobustTEM
    >>> m = RobustTEM(parse("<a {b c} d>"), floating={"x": ["b", "c"]})
    >>> print(m)
    <a {b c} d> + floating x inside {b c}
    >>> m.accepts(["a", "c", "x", "b", "d"]), m.accepts(["a", "x", "b", "c", "d"])
    (True, False)
    >>> m.count()                 # 2 orders of {b c}, one place inside it
    2
    """

    __slots__ = ("_free", "_index", "_order", "core", "report")

    def __init__(
        self,
        core: TEM,
        floating: Mapping[str, Iterable[str] | None] | Iterable[str] | None = None,
        optional: Mapping[str, Iterable[str] | None] | Iterable[str] | None = None,
        report: RobustReport | None = None,
    ):
        from ..model import TEM

        if not isinstance(core, TEM):
            raise TypeError(
                f"RobustTEM() needs a templan.TEM as its core, not {type(core).__name__}"
            )
        tree = core._require()
        self.core = core
        self.report = report
        free: list[_Free] = []
        seen: set[str] = set()
        for spec, required in ((floating, True), (optional, False)):
            if spec is None:
                continue
            if isinstance(spec, (str, bytes)):
                raise ModelFormatError(
                    "free actions must be a list or a mapping, not a bare string",
                    key="floating" if required else "optional",
                )
            items = spec.items() if isinstance(spec, Mapping) else ((a, None) for a in spec)
            for name, scope in items:
                key = f"{'floating' if required else 'optional'}[{name!r}]"
                if not isinstance(name, str) or not name:
                    raise ModelFormatError("an action name must be a non-empty string", key=key)
                if name in tree.index:
                    raise ModelFormatError("is a core action, so it cannot also be free", key=key)
                if name in seen:
                    raise ModelFormatError("listed twice", key=key)
                seen.add(name)
                lo, hi = _scope_interval(tree, scope, key)
                free.append(_Free(name, lo, hi, required))
        for a in free:
            for b in free:
                if a.lo is not None and b.lo is not None and a.lo < b.lo <= a.hi < b.hi:  # type: ignore[operator]
                    raise ModelFormatError(
                        f"the scopes of {a.name!r} and {b.name!r} overlap"
                        " (scopes must be nested or disjoint)",
                        key=f"floating[{b.name!r}]" if b.required else f"optional[{b.name!r}]",
                    )
        self._set_free(free)

    # -- construction helpers ---------------------------------------------------
    def _set_free(self, free: list[_Free]) -> None:
        self._free = tuple(free)
        n = self.core._require().n
        # Insertion order: innermost scope first, "anywhere" last, ties by listing.
        self._order = tuple(
            sorted(
                range(len(free)),
                key=lambda j: (free[j].size if free[j].lo is not None else n + 1, j),
            )
        )
        self._index = {f.name: j for j, f in enumerate(free)}

    @classmethod
    def _from_free(
        cls, core: TEM, free: list[_Free], report: RobustReport | None = None
    ) -> RobustTEM:
        model = cls.__new__(cls)
        model.core = core
        model.report = report
        model._set_free(free)
        return model

    # -- structure -----------------------------------------------------------------
    @property
    def floating(self) -> tuple[str, ...]:
        """The floating actions (each occurs exactly once)."""
        return tuple(f.name for f in self._free if f.required)

    @property
    def optional(self) -> tuple[str, ...]:
        """The optional actions (each occurs at most once)."""
        return tuple(f.name for f in self._free if not f.required)

    @property
    def actions(self) -> tuple[str, ...]:
        """Core actions in canonical order, then the free actions."""
        return self.core.actions + tuple(f.name for f in self._free)

    def scope(self, action: str) -> tuple[str, ...] | None:
        """The actions of `action`'s scope, or ``None`` for anywhere.

        Raises
        ------
        UnknownActionError
            If `action` is not a free action of the model.

        Examples
        --------
        >>> from templan import parse
        >>> from templan.robust import RobustTEM
        >>> m = RobustTEM(parse("<a [b c d] e>"), floating={"x": ["b", "c", "d"], "y": None})
        >>> m.scope("x"), m.scope("y")
        (('b', 'c', 'd'), None)
        """
        j = self._index.get(action) if isinstance(action, str) else None
        if j is None:
            raise UnknownActionError(action, [f.name for f in self._free])
        f = self._free[j]
        if f.lo is None:
            return None
        return self.core._require().names[f.lo : f.hi + 1]  # type: ignore[operator]

    def scope_text(self, action: str) -> str:
        """``"anywhere"`` or ``"inside <group>"`` for a free action."""
        j = self._index.get(action) if isinstance(action, str) else None
        if j is None:
            raise UnknownActionError(action, [f.name for f in self._free])
        f = self._free[j]
        if f.lo is None:
            return "anywhere"
        return "inside " + group_text(self.core._require(), f.lo, f.hi)  # type: ignore[arg-type]

    def notation(self, compact: bool = False) -> str:
        """The core in bracket notation, then the free actions and scopes.

        Parameters
        ----------
        compact : bool
            The core in the thesis' compact form (single-character actions).
        """
        text = self.core.notation(compact=compact)
        parts = []
        for kind, required in (("floating", True), ("optional", False)):
            names = [f.name for f in self._free if f.required is required]
            if names:
                parts.append(f"{kind} " + ", ".join(f"{a} {self.scope_text(a)}" for a in names))
        return " + ".join([text, *parts])

    def __str__(self) -> str:
        return self.notation()

    def __repr__(self) -> str:
        def spec(required: bool) -> str:
            items = []
            for f in self._free:
                if f.required is required:
                    scope = self.scope(f.name)
                    items.append(f"{f.name!r}: {None if scope is None else list(scope)!r}")
            return "{" + ", ".join(items) + "}"

        args = [repr(self.core)]
        if self.floating:
            args.append(f"floating={spec(True)}")
        if self.optional:
            args.append(f"optional={spec(False)}")
        return f"templan.robust.RobustTEM({', '.join(args)})"

    def _key(self) -> tuple[Any, ...]:
        names = self.core._require().names
        return tuple(
            sorted(
                (f.name, f.required, None if f.lo is None else frozenset(names[f.lo : f.hi + 1]))  # type: ignore[operator]
                for f in self._free
            )
        )

    def __eq__(self, other: object) -> bool:
        from ..model import TEM

        if isinstance(other, TEM):
            return not self._free and self.core == other
        if not isinstance(other, RobustTEM):
            return NotImplemented
        return self.core == other.core and self._key() == other._key()

    def __hash__(self) -> int:
        if not self._free:
            return hash(self.core)
        return hash((hash(self.core), self._key()))

    def copy(self) -> RobustTEM:
        """An independent copy (the core is copied too). O(1)."""
        return RobustTEM._from_free(self.core.copy(), list(self._free), self.report)

    # -- questions -------------------------------------------------------------
    def accepts(self, plan: Sequence[str]) -> bool:
        """Is `plan` valid: a core plan with every free action inside its scope? O(n).

        Raises
        ------
        DemoError
            If `plan` is a bare string.

        Examples
        --------
        >>> from templan import parse
        >>> from templan.robust import RobustTEM
        >>> m = RobustTEM(parse("<a b>"), floating=["x"])
        >>> [m.accepts(p) for p in (["x", "a", "b"], ["a", "b", "x"], ["a", "b"])]
        [True, True, False]
        """
        seq = check_sequence(plan, None, "plan")
        tree = self.core._require()
        index = tree.index
        findex = self._index
        n = tree.n
        pos = [-1] * n
        slot: list[int] = [-1] * len(self._free)
        core_seen = 0
        for a in seq:
            if not isinstance(a, str):
                return False
            i = index.get(a)
            if i is not None:
                if pos[i] >= 0:
                    return False
                pos[i] = core_seen
                core_seen += 1
                continue
            j = findex.get(a)
            if j is None or slot[j] >= 0:
                return False
            slot[j] = core_seen
        if core_seen != n:
            return False
        if tree.kind[tree.root] != LEAF and not accepts_positions(tree, pos):
            return False
        for j, f in enumerate(self._free):
            s = slot[j]
            if s < 0:
                if f.required:
                    return False
                continue
            if f.lo is None:
                continue
            span = pos[f.lo : f.hi + 1]  # type: ignore[operator]
            if not min(span) < s <= max(span):
                return False
        return True

    def check(self, plan: Sequence[str]) -> PlanCheck:
        """Check `plan` and explain what is wrong with it. O(n * free actions).

        Problems name positions in `plan`.  Besides the core's reasons a free
        action can be ``"outside its scope"`` and a core action can
        ``"close a scope early"`` (it would end a scope before a floating
        action that must come inside it).

        Examples
        --------
        >>> from templan import parse
        >>> from templan.robust import RobustTEM
        >>> m = RobustTEM(parse("<a [b c d] e>"), floating={"x": ["b", "c", "d"]})
        >>> print(m.check(["a", "x", "b", "c", "d", "e"]))
        position 1: 'x': outside its scope (may only come inside [b c d])
        >>> print(m.check(["a", "b", "c", "d", "x", "e"]))
        position 3: 'd': closes a scope early (ends [b c d] before floating 'x')
        """
        seq = tuple(check_sequence(plan, None, "plan"))
        tree = self.core._require()
        problems, seen = scan_plan(seq, tree.index.keys() | self._index.keys())
        for a in tree.names:
            if a not in seen:
                problems.append(Problem(None, a, "missing"))
        for f in self._free:
            if f.required and f.name not in seen:
                problems.append(Problem(None, f.name, "missing"))
        if problems:
            return PlanCheck(False, tuple(problems), seq)  # type: ignore[arg-type]
        ex = RobustExecutor(self)
        for p, a in enumerate(seq):
            failure = ex._diagnose(a)  # type: ignore[arg-type]
            if failure is not None:
                reason, group, detail = failure
                problem = Problem(p, a, reason, group, ex.valid_next(), detail)  # type: ignore[arg-type]
                return PlanCheck(False, (problem,), seq)  # type: ignore[arg-type]
            ex._advance(a)  # type: ignore[arg-type]
        return PlanCheck(True, (), seq)  # type: ignore[arg-type]

    def check_prefix(self, prefix: Sequence[str]) -> PrefixCheck:
        """Is `prefix` the start of a valid plan, and where does it leave the model?

        See :func:`templan.robust.check_prefix`; the number of ways to finish
        counts the places left for the free actions too.

        Examples
        --------
        >>> from templan import parse
        >>> from templan.robust import RobustTEM
        >>> m = RobustTEM(parse("<a b c>"), floating={"x": ["a", "b", "c"]})
        >>> result = m.check_prefix(["a"])
        >>> result.valid_next, result.completions
        (('b', 'x'), 2)
        """
        from ._partial import check_prefix

        return check_prefix(self, prefix)

    def executor(self) -> RobustExecutor:
        """A step-by-step executor that honours the free actions.

        Examples
        --------
        >>> from templan import parse
        >>> from templan.robust import RobustTEM
        >>> ex = RobustTEM(parse("<a b c>"), floating={"x": ["a", "b", "c"]}).executor()
        >>> ex.valid_next()
        ('a',)
        >>> ex.step("a").valid_next()
        ('b', 'x')
        """
        return RobustExecutor(self)

    def count(self) -> int:
        """Number of valid plans, exactly.

        ``core.count()`` times the number of ways to place the free actions;
        for floating actions alone that is the product, innermost scope
        first, of ``|G| + c - 1`` places inside a scope ``G`` of ``|G|`` core
        actions holding ``c`` free actions already placed (``n + c + 1``
        places anywhere).  O(groups + free actions squared).

        Examples
        --------
        >>> from templan import parse
        >>> from templan.robust import RobustTEM
        >>> RobustTEM(parse("<a b c>"), floating=["x", "y"]).count()  # 4 places, then 5
        20
        >>> RobustTEM(parse("<a b c>"), optional=["x"]).count()        # absent, or 4 places
        5
        """
        return self.core.count() * _placements(self)

    def plans(self) -> Iterator[tuple[str, ...]]:
        """Yield every valid plan once, lazily (core plans in order, then placements).

        Examples
        --------
        >>> from templan import parse
        >>> from templan.robust import RobustTEM
        >>> list(RobustTEM(parse("<a b>"), floating=["x"]).plans())
        [('x', 'a', 'b'), ('a', 'x', 'b'), ('a', 'b', 'x')]
        """
        return _plans(self)

    def sample(self, rng: random.Random | None = None) -> tuple[str, ...]:
        """Draw a plan uniformly at random from all valid plans. O(n + free actions).

        Examples
        --------
        >>> import random
        >>> from templan import parse
        >>> from templan.robust import RobustTEM
        >>> m = RobustTEM(parse("<a b>"), optional=["x"])
        >>> m.accepts(m.sample(random.Random(1)))
        True
        """
        return _sample(self, rng or random.Random())

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: the core's :meth:`TEM.to_dict` plus the free actions."""
        return {
            "format": "templan-robust",
            "version": 1,
            "core": self.core.to_dict(),
            "floating": {
                a: None if self.scope(a) is None else list(self.scope(a) or ())
                for a in self.floating
            },
            "optional": {
                a: None if self.scope(a) is None else list(self.scope(a) or ())
                for a in self.optional
            },
        }

    def to_json(self, **kwargs: Any) -> str:
        """:meth:`to_dict` as a JSON string (keyword arguments go to ``json.dumps``)."""
        import json

        return json.dumps(self.to_dict(), **kwargs)

    @classmethod
    def from_json(cls, text: str | bytes) -> RobustTEM:
        """Rebuild a model from :meth:`to_json` output.

        Raises
        ------
        ModelFormatError
            If `text` is not JSON or not a serialised robust model.
        """
        import json

        try:
            data = json.loads(text)
        except ValueError as err:
            raise ModelFormatError(f"not JSON: {err}") from None
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RobustTEM:
        """Rebuild a model from :meth:`to_dict` output.

        Raises
        ------
        ModelFormatError
            If a key is missing or malformed.
        """
        from ..model import TEM

        if not isinstance(data, Mapping) or data.get("format") != "templan-robust":
            raise ModelFormatError("not a serialised robust model", key="format")
        for key in ("core", "floating", "optional"):
            if key not in data:
                raise ModelFormatError("missing", key=key)
        return cls(TEM.from_dict(data["core"]), data["floating"], data["optional"])


def _scope_interval(
    tree: Tree, scope: Iterable[str] | None, key: str
) -> tuple[int | None, int | None]:
    if scope is None:
        return None, None
    if isinstance(scope, (str, bytes)):
        raise ModelFormatError(
            "a scope is a list of the group's actions, not a bare string", key=key
        )
    ids = []
    for a in scope:
        i = tree.index.get(a) if isinstance(a, str) else None
        if i is None:
            raise UnknownActionError(a, tree.names)
        ids.append(i)
    if len(set(ids)) != len(ids) or len(ids) < 2:
        raise ModelFormatError("a scope lists the two or more distinct actions of a group", key=key)
    lo, hi = min(ids), max(ids)
    if hi - lo + 1 != len(ids) or _group_node(tree, lo, hi) is None:
        raise ModelFormatError("the scope is not a group of the core model", key=key)
    return lo, hi


# -- counting ---------------------------------------------------------------------


def _laminar(free: Sequence[_Free], order: Sequence[int]) -> list[list[int]]:
    """The forest of scopes: children lists by free action, the top level last.

    The parent of free action j is the first free action after it in the
    insertion `order` whose scope contains j's (the smallest one, since the
    order is by size); every earlier action with a scope inside j's is then
    a descendant of j.
    """
    parent = {j: -1 for j in order}
    for a, j in enumerate(order):
        fj = free[j]
        for k in order[a + 1 :]:
            fk = free[k]
            if fk.lo is None or (
                fj.lo is not None and fk.lo <= fj.lo and fj.hi <= fk.hi  # type: ignore[operator]
            ):
                parent[j] = k
                break
    kids: list[list[int]] = [[] for _ in range(len(free) + 1)]
    for j in order:
        kids[parent[j]].append(j)
    return kids


def _polys(
    free: Sequence[_Free], order: Sequence[int], base: Sequence[int | None]
) -> tuple[list[list[int]], list[list[int]]]:
    """Placement polynomials over the forest of scopes.

    ``poly[j][t]`` counts the ways to place free action j and the actions
    below it in the forest with exactly t of them present, when j has
    ``base[j] + c`` places given c present actions below it (``base[j]`` is
    None when j cannot be placed at all).  Returns ``(poly, kids)``.
    """
    kids = _laminar(free, order)
    poly: list[list[int]] = [[1] for _ in range(len(free))]
    for j in order:  # inner scopes come first
        f = free[j]
        inner = [1]
        for k in kids[j]:
            inner = _convolve(inner, poly[k])
        out = [0] * (len(inner) + 1)
        b = base[j]
        for t, w in enumerate(inner):
            if not w:
                continue
            if b is not None and b + t > 0:
                out[t + 1] += w * (b + t)
            if not f.required:
                out[t] += w
        poly[j] = out
    return poly, kids


def _convolve(a: list[int], b: list[int]) -> list[int]:
    out = [0] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        if x:
            for j, y in enumerate(b):
                out[i + j] += x * y
    return out


def _full_base(model: RobustTEM) -> list[int | None]:
    n = model.core._require().n
    return [n + 1 if f.lo is None else f.size - 1 for f in model._free]


def placements(free: Sequence[_Free], order: Sequence[int], base: Sequence[int | None]) -> int:
    """Number of ways to place the free actions in `order` (see :func:`_polys`)."""
    poly, kids = _polys(free, order, base)
    top = [1]
    for k in kids[-1]:
        top = _convolve(top, poly[k])
    return sum(top)


def _placements(model: RobustTEM) -> int:
    """Number of ways to place the free actions into one core plan."""
    if not model._free:
        return 1
    return placements(model._free, model._order, _full_base(model))


# -- enumeration and sampling ------------------------------------------------------


def _insert_range(plan: list[str], f: _Free, names: Sequence[str]) -> range:
    """Indices at which `f` may be inserted into `plan` (strictly inside its scope)."""
    if f.lo is None:
        return range(len(plan) + 1)
    members = set(names[f.lo : f.hi + 1])  # type: ignore[operator]
    first = last = -1
    for p, a in enumerate(plan):
        if a in members:
            if first < 0:
                first = p
            last = p
    return range(first + 1, last + 1)


def _plans(model: RobustTEM) -> Iterator[tuple[str, ...]]:
    core = model.core
    tree = core._require()
    order = [model._free[j] for j in model._order]
    names = tree.names
    for base in core.plans():
        # Depth-first over the free actions (explicit stack, no recursion).
        stack: list[tuple[int, list[str], Iterator[int | None]]] = []

        def choices(depth: int, plan: list[str]) -> Iterator[int | None]:
            f = order[depth]
            if not f.required:
                yield None
            yield from _insert_range(plan, f, names)

        if not order:
            yield base
            continue
        stack.append((0, list(base), choices(0, list(base))))
        while stack:
            depth, plan, it = stack[-1]
            choice = next(it, -2)
            if choice == -2:
                stack.pop()
                continue
            new = plan[:]
            if choice is not None:
                new.insert(choice, order[depth].name)
            if depth + 1 == len(order):
                yield tuple(new)
            else:
                stack.append((depth + 1, new, choices(depth + 1, new)))


def _sample(model: RobustTEM, rng: random.Random) -> tuple[str, ...]:
    plan = list(model.core.sample(rng))
    free = model._free
    if not free:
        return tuple(plan)
    present = _sample_present(model, rng)
    names = model.core._require().names
    for j in model._order:
        if present[j]:
            places = _insert_range(plan, free[j], names)
            plan.insert(places[rng.randrange(len(places))], free[j].name)
    return tuple(plan)


def _sample_present(model: RobustTEM, rng: random.Random) -> list[bool]:
    """Which optional actions are present, drawn with the right weights."""
    free = model._free
    present = [f.required for f in free]
    if all(present):
        return present
    base = _full_base(model)
    poly, kids = _polys(free, model._order, base)
    targets: dict[int, int] = {}
    # Top level: the total present, then split it over the top-level scopes.
    top_lists = [[1]]
    for k in kids[-1]:
        top_lists.append(_convolve(top_lists[-1], poly[k]))
    _split(rng, kids[-1], _weighted(rng, top_lists[-1]), poly, top_lists, targets)
    for j in reversed(model._order):  # outermost first
        t = targets[j]
        f = free[j]
        inner_lists = [[1]]
        for k in kids[j]:
            inner_lists.append(_convolve(inner_lists[-1], poly[k]))
        inner = inner_lists[-1]
        # Present: inner[t - 1] ways below times base + (t - 1) places; absent: inner[t].
        w_absent = inner[t] if (not f.required and t < len(inner)) else 0
        b = base[j]
        w_present = inner[t - 1] * (b + t - 1) if (t >= 1 and b is not None) else 0
        if rng.randrange(w_absent + w_present) < w_present:
            present[j] = True
            t -= 1
        _split(rng, kids[j], t, poly, inner_lists, targets)
    return present


def _split(
    rng: random.Random,
    children: list[int],
    total: int,
    poly: list[list[int]],
    prefix: list[list[int]],
    targets: dict[int, int],
) -> None:
    """Split `total` present actions over `children` with the right weights."""
    for i in range(len(children) - 1, -1, -1):
        k = children[i]
        before = prefix[i]
        weights = [
            (before[total - t] if 0 <= total - t < len(before) else 0) * w
            for t, w in enumerate(poly[k])
        ]
        t = _weighted(rng, weights)
        targets[k] = t
        total -= t


def _weighted(rng: random.Random, weights: Sequence[int]) -> int:
    r = rng.randrange(sum(weights))
    for i, w in enumerate(weights):
        if r < w:
            return i
        r -= w
    raise AssertionError("unreachable")  # pragma: no cover


# -- execution -----------------------------------------------------------------------


class RobustExecutor:
    """Step through a :class:`RobustTEM` one action at a time.

    The core actions follow the core model's lazy traversal; a free action is
    valid while its scope is open (started and not finished; always for
    "anywhere"), and a core action that would finish a scope is held back
    while a floating action of that scope is still to come, so every valid
    action can still be completed to a valid plan.

    Examples
    --------
    >>> from templan import parse
    >>> from templan.robust import RobustTEM
    >>> ex = RobustTEM(parse("<a b>"), floating={"x": ["a", "b"]}).executor()
    >>> ex.step("a").valid_next()
    ('x',)
    >>> ex.step("x").step("b").done
    True
    >>> ex.undo(), ex.prefix
    ('b', ('a', 'x'))
    """

    __slots__ = ("_core", "_free_done", "_history", "_inside", "_model", "_prefix")

    def __init__(self, model: RobustTEM, prefix: Iterable[str] = ()):
        from ..execute import Executor

        self._model = model
        self._core: Executor = Executor(model.core)
        self._free_done = [False] * len(model._free)
        self._inside = [0] * len(model._free)
        self._history: list[int] = []  # -1 - j for a free action, else core leaf
        self._prefix: list[str] = []
        for action in prefix:
            self.step(action)

    @property
    def prefix(self) -> tuple[str, ...]:
        """The actions executed so far."""
        return tuple(self._prefix)

    @property
    def done(self) -> bool:
        """True when the actions so far form a complete valid plan."""
        return self._core.done and all(
            d or not f.required for d, f in zip(self._free_done, self._model._free)
        )

    def __len__(self) -> int:
        return len(self._prefix)

    def __repr__(self) -> str:
        shown = " ".join(self._prefix[-8:])
        return f"<RobustExecutor {len(self._prefix)} done: {shown}>"

    def copy(self) -> RobustExecutor:
        """An independent executor in the same state."""
        other = RobustExecutor.__new__(RobustExecutor)
        other._model = self._model
        other._core = self._core.copy()
        other._free_done = self._free_done[:]
        other._inside = self._inside[:]
        other._history = self._history[:]
        other._prefix = self._prefix[:]
        return other

    def _open(self, j: int) -> bool:
        f = self._model._free[j]
        return f.lo is None or 0 < self._inside[j] < f.size

    def _closing(self, leaf: int) -> int | None:
        """A pending floating action whose scope `leaf` would finish, if any."""
        for j, f in enumerate(self._model._free):
            if (
                f.required
                and not self._free_done[j]
                and f.lo is not None
                and f.lo <= leaf <= f.hi  # type: ignore[operator]
                and self._inside[j] == f.size - 1
            ):
                return j
        return None

    def valid_next(self) -> tuple[str, ...]:
        """The actions that can come next: core ones first (canonical order), then free ones.

        Exactly the actions ``a`` such that ``prefix + [a]`` can still be
        completed to a valid plan.
        """
        core = self._core
        names = self._model.core._require().names
        out = [names[i] for i in core._next_leaves() if self._closing(i) is None]
        out.extend(
            f.name
            for j, f in enumerate(self._model._free)
            if not self._free_done[j] and self._open(j)
        )
        return tuple(out)

    def is_valid(self, action: str) -> bool:
        """Would :meth:`step` accept `action` now?

        Raises
        ------
        UnknownActionError
            If `action` is not one of the model's actions.
        """
        self._lookup(action)
        return self._diagnose(action) is None

    def _lookup(self, action: str) -> tuple[int, int]:
        """``(core leaf or -1, free index or -1)``."""
        tree = self._model.core._require()
        if isinstance(action, str):
            i = tree.index.get(action)
            if i is not None:
                return i, -1
            j = self._model._index.get(action)
            if j is not None:
                return -1, j
        raise UnknownActionError(action, self._model.actions)

    def _diagnose(self, action: str) -> tuple[str, str | None, str] | None:
        """None if `action` may come next, else ``(reason, group, detail)``."""
        i, j = self._lookup(action)
        model = self._model
        tree = model.core._require()
        if j >= 0:
            f = model._free[j]
            if self._free_done[j]:
                return "repeated", None, ""
            if not self._open(j):
                text = group_text(tree, f.lo, f.hi)  # type: ignore[arg-type]
                return "outside its scope", text, f"may only come inside {text}"
            return None
        failure = self._core._diagnose(i)
        if failure is not None:
            node, reason = failure
            return reason, short(tree, node), ""
        k = self._closing(i)
        if k is not None:
            f = model._free[k]
            text = group_text(tree, f.lo, f.hi)  # type: ignore[arg-type]
            return "closes a scope early", text, f"ends {text} before floating {f.name!r}"
        return None

    def _advance(self, action: str) -> None:
        i, j = self._lookup(action)
        if j >= 0:
            self._free_done[j] = True
            self._history.append(-1 - j)
        else:
            self._core._advance(i)
            for k, f in enumerate(self._model._free):
                if f.lo is not None and f.lo <= i <= f.hi:  # type: ignore[operator]
                    self._inside[k] += 1
            self._history.append(i)
        self._prefix.append(action)

    def step(self, action: str) -> RobustExecutor:
        """Execute `action`; return the executor (for chaining).

        Raises
        ------
        PlanError
            If `action` is not valid now; the state is then unchanged.
        UnknownActionError
            If `action` is not one of the model's actions.
        """
        failure = self._diagnose(action)
        if failure is not None:
            reason, group, detail = failure
            text = reason if not group else f"{reason} {group}"
            if detail:
                text += f" ({detail})"
            raise PlanError(action, len(self._prefix), text, self.valid_next())
        self._advance(action)
        return self

    def undo(self) -> str:
        """Take back the last action; return it.

        Raises
        ------
        PlanError
            If nothing has been executed.
        """
        if not self._history:
            raise PlanError(None, 0, "nothing to undo")
        h = self._history.pop()
        if h < 0:
            self._free_done[-1 - h] = False
        else:
            self._core.undo()
            for k, f in enumerate(self._model._free):
                if f.lo is not None and f.lo <= h <= f.hi:  # type: ignore[operator]
                    self._inside[k] -= 1
        return self._prefix.pop()

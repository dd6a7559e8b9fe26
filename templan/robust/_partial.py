"""Partial demos: checking prefixes, and learning from unfinished demos.

A *prefix* is the start of a plan: the actions done so far, in order.

* :func:`check_prefix` says whether a prefix can still be completed to a
  valid plan, and where it leaves the model (open groups, valid next
  actions, the number of ways to finish).
* :func:`learn_partial` learns from complete demos plus prefixes of
  unfinished ones.  A prefix ``p`` keeps a group ``H`` possible exactly when
  ``H`` is contiguous in some completion of ``p``: when the actions of ``H``
  in ``p`` are contiguous in ``p``, and, if ``H`` also has actions not in
  ``p``, they end ``p``.  Those groups form a family with a generator (the
  demo generator, with every missing action at one shared position after
  the prefix), so the family of "groups of the complete demos that every
  prefix keeps possible" is computed in O(n) per prefix.  When some
  completions keep that whole family at once, the model of those
  completions is the unique most specific model that accepts every complete
  demo and a completion of every prefix; otherwise the prefixes pull in
  different directions and the answer is not defined (an error names the
  prefix).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from .._intervals import build_tree, combine
from .._tree import R, S, Tree, U
from ..check import Problem, scan_plan
from ..errors import DemoError, PlanError
from ..learn import check_sequence
from ._free import short

if TYPE_CHECKING:  # pragma: no cover
    from ..model import TEM
    from ._free import RobustTEM

__all__ = ["check_prefix", "PrefixCheck", "learn_partial"]


@dataclass(frozen=True)
class PrefixCheck:
    """The verdict on a prefix: can it still become a valid plan, and where is it?

    Truthy when the prefix is valid.

    Attributes
    ----------
    ok : bool
        True when some valid plan starts with the prefix.
    prefix : tuple of str
    problems : tuple of Problem
        Why not: unknown or repeated actions, or the first position where
        the prefix leaves the model (with the valid actions there).
    valid_length : int
        How many leading actions form a valid prefix.
    open_groups : tuple of str
        The groups started and not finished after the valid part, outermost
        first.
    valid_next : tuple of str
        The actions that may come next after the valid part.
    remaining : tuple of str
        The actions still to do after the valid part (optional actions not
        included), in canonical order.
    completions : int
        The number of valid plans that start with the prefix (0 when it is
        not valid).
    complete : bool
        True when the prefix is itself a complete valid plan.
    """

    ok: bool
    prefix: tuple[str, ...]
    problems: tuple[Problem, ...] = ()
    valid_length: int = 0
    open_groups: tuple[str, ...] = ()
    valid_next: tuple[str, ...] = ()
    remaining: tuple[str, ...] = field(default=(), repr=False)
    completions: int = 0
    complete: bool = False

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        if not self.ok:
            return "\n".join(str(p) for p in self.problems)
        if self.complete and not self.valid_next:
            return "complete plan"
        where = f"inside {' > '.join(self.open_groups)}" if self.open_groups else "between groups"
        nxt = ", ".join(repr(a) for a in self.valid_next[:8])
        if len(self.valid_next) > 8:
            nxt += f", ... {len(self.valid_next)} in all"
        ways = "way" if self.completions == 1 else "ways"
        head = "complete plan; may go on" if self.complete else "valid prefix"
        return (
            f"{head} ({len(self.prefix)} done, {len(self.remaining)} to go), {where};"
            f" next: {nxt}; {self.completions} {ways} to finish"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "ok": self.ok,
            "prefix": list(self.prefix),
            "problems": [str(p) for p in self.problems],
            "valid_length": self.valid_length,
            "open_groups": list(self.open_groups),
            "valid_next": list(self.valid_next),
            "remaining": list(self.remaining),
            "completions": self.completions,
            "complete": self.complete,
        }


def check_prefix(model: TEM | RobustTEM, prefix: Sequence[str]) -> PrefixCheck:
    """Is `prefix` the start of a valid plan of `model`, and where does it leave it?

    Parameters
    ----------
    model : TEM or RobustTEM
    prefix : sequence of str
        The actions done so far (possibly none, possibly all).

    Returns
    -------
    PrefixCheck
        Truthy when valid; the open groups, the valid next actions, what is
        left and the exact number of ways to finish.  For an invalid prefix,
        the problems and the state after its longest valid start.

    Raises
    ------
    DemoError
        If `prefix` is a bare string.
    TemplanError
        If the model is empty.

    Notes
    -----
    O(n + depth * len(prefix)) with the lazy executor; the number of ways
    to finish is a product over the groups: an unstarted group contributes
    its usual 1, 2 or k!, a started u-group the factorial of its unstarted
    children, anything else 1 (and free actions their places in what is
    left).  No recursion.

    Examples
    --------
    >>> from templan import parse
    >>> m = parse("<[a b c] {d e}>")
    >>> result = m.check_prefix(["b", "a"])
    >>> bool(result), result.valid_next, result.completions
    (True, ('c',), 2)
    >>> print(result)
    valid prefix (2 done, 3 to go), inside <[a b c] {d e}> > [a b c]; next: 'c'; 2 ways to finish
    >>> print(m.check_prefix(["a", "d"]))
    position 1: 'd' splits apart [a b c] (expected 'b', 'c')
    """
    from ._free import RobustTEM

    seq = tuple(check_sequence(prefix, None, "prefix"))
    if isinstance(model, RobustTEM):
        return _check_robust(model, seq)  # type: ignore[arg-type]
    return _check_tem(model, seq)  # type: ignore[arg-type]


def _prefix_problems(seq: Sequence[object], known: dict[str, object]) -> list[Problem]:
    return scan_plan(seq, known)[0]


def _open_chain(tree: Tree, cur: int) -> tuple[str, ...]:
    out = []
    v = cur
    while v >= 0:
        out.append(short(tree, v))
        v = tree.parent[v]
    return tuple(reversed(out))


def _core_completions(tree: Tree, ex: Any) -> int:
    """Ways to finish the core from the executor's state (product over groups)."""
    total = 1
    flips = 0
    kind, children = tree.kind, tree.children
    dirn, done, ndone, active = ex._dirn, ex._done, ex._ndone, ex._active
    for v in tree.preorder:
        if done[v]:
            continue
        kids = children[v]
        assert kids is not None
        if dirn[v] == 0:
            if kind[v] == R:
                flips += 1
            elif kind[v] == U:
                total *= math.factorial(len(kids))
        elif kind[v] == U:
            total *= math.factorial(len(kids) - ndone[v] - (1 if active[v] >= 0 else 0))
    return total << flips


def _check_tem(model: TEM, seq: tuple[str, ...]) -> PrefixCheck:
    from ..execute import _COMPLETE, Executor

    tree = model._require()
    problems = _prefix_problems(seq, tree.index)  # type: ignore[arg-type]
    ex = Executor(model)
    valid = 0
    if not problems:
        for p, a in enumerate(seq):
            leaf = tree.index[a]
            failure = ex._diagnose(leaf)
            if failure is not None:
                node, reason = failure
                problems.append(Problem(p, a, reason, short(tree, node), ex.valid_next()))
                break
            ex._advance(leaf)
            valid += 1
    else:
        for a in seq:
            if not isinstance(a, str) or a not in tree.index or not ex.is_valid(a):
                break
            ex._advance(tree.index[a])
            valid += 1
    cur = ex._cur
    chain = _open_chain(tree, cur) if cur >= 0 else ()
    done_names = set(ex._prefix)
    remaining = tuple(a for a in tree.names if a not in done_names)
    ok = not problems
    return PrefixCheck(
        ok,
        seq,
        tuple(problems),
        valid,
        chain,
        ex.valid_next(),
        remaining,
        _core_completions(tree, ex) if ok else 0,
        ok and cur == _COMPLETE,
    )


def _check_robust(model: RobustTEM, seq: tuple[str, ...]) -> PrefixCheck:
    from ..execute import _COMPLETE
    from ._free import RobustExecutor, placements

    tree = model.core._require()
    known: dict[str, object] = dict(tree.index)
    known.update(model._index)
    problems = _prefix_problems(seq, known)
    ex = RobustExecutor(model)
    valid = 0
    for p, a in enumerate(seq):
        if not isinstance(a, str) or a not in known:
            break
        failure = ex._diagnose(a)
        if failure is not None:
            if not problems:
                reason, group, detail = failure
                problems.append(Problem(p, a, reason, group, ex.valid_next(), detail))
            break
        ex._advance(a)
        valid += 1
    core = ex._core
    cur = core._cur
    chain = _open_chain(tree, cur) if cur >= 0 else ()
    done_names = set(ex._prefix)
    remaining = tuple(a for a in tree.names if a not in done_names) + tuple(
        f.name for f in model._free if f.required and f.name not in done_names
    )
    ok = not problems
    completions = 0
    if ok:
        n_left = tree.n - len(core._prefix)
        pending = [j for j in model._order if not ex._free_done[j]]
        base: list[int | None] = []
        for j, f in enumerate(model._free):
            if f.lo is None:
                base.append(n_left + 1)
            elif ex._inside[j] == 0:
                base.append(f.size - 1)
            elif ex._inside[j] < f.size:
                base.append(f.size - ex._inside[j])
            else:
                base.append(None)
        completions = _core_completions(tree, core) * placements(model._free, pending, base)
    return PrefixCheck(
        ok,
        seq,
        tuple(problems),
        valid,
        chain,
        ex.valid_next(),
        remaining,
        completions,
        ok and cur == _COMPLETE and ex.done,
    )


# -- learning from unfinished demos ---------------------------------------------------


def prefix_generator(q: Sequence[int], m: int) -> tuple[list[int], list[int]]:
    """A generator of the groups a prefix keeps possible.

    ``q[i]`` is the position in the prefix of reference action ``i``, or
    ``m`` (the prefix's length) when the action is not in it: all missing
    actions share one position after the prefix.  ``[i, j]`` is in the
    family when no *present* action outside it has a position between the
    smallest and largest position inside it.  That is the test of
    :func:`templan._intervals.demo_generator`, and the same two passes
    compute it, with the missing actions kept out of the linked list of
    positions (they never separate anything) but kept as members (their
    position ``m`` lies in the top gap).  O(n).
    """
    n = len(q)
    top = m + 1  # upper sentinel; position m lies strictly inside the top gap

    def fresh() -> tuple[list[int], list[int]]:
        # Linked list over positions -1, 0..m-1, top; slot -1 is the last one.
        prev = list(range(-1, m + 2)) + [0]
        nxt = list(range(1, m + 3)) + [0]
        prev[top] = m - 1
        nxt[m - 1] = top  # when m == 0 this is nxt[-1]: the list is (-1, top)
        return prev, nxt

    lo = [0] * n + [-2]
    hi = [0] * n + [top + 1]
    result = []
    for forward in (False, True):
        prev, nxt = fresh()
        for i in range(n) if forward else range(n - 1, -1, -1):
            v = q[i]
            if v == m:
                lo[i], hi[i] = prev[top], top
                continue
            p, s = prev[v], nxt[v]
            lo[i], hi[i] = p, s
            nxt[p] = s
            prev[s] = p
        out = [0] * n if forward else [n - 1] * n
        stack = [n]
        t, tlo, thi = n, lo[n], hi[n]
        for j in range(n - 1, -1, -1) if forward else range(n):
            a = q[j]
            while not tlo < a < thi:
                out[t] = j + 1 if forward else j - 1
                t = stack.pop()
                tlo, thi = lo[t], hi[t]
            stack.append(t)
            t, tlo, thi = j, lo[j], hi[j]
        result.append(out)
    return result[0], result[1]


def prefix_flips(q: Sequence[int], m: int) -> list[bool]:
    """``flips[b]``: every completion puts action ``b + 1`` before ``b``."""
    return [q[b + 1] < q[b] for b in range(len(q) - 1)]


def _count_family(right: Sequence[int], left: Sequence[int]) -> int:
    """Number of intervals ``[i, j]`` with ``left[j] <= i`` and ``j <= right[i]``."""
    n = len(right)
    by_left: list[list[int]] = [[] for _ in range(n)]
    for j in range(n):
        by_left[max(0, left[j])].append(j)
    tree = [0] * (n + 1)
    total = 0
    for i in range(n):
        for j in by_left[i]:
            k = j + 1
            while k <= n:
                tree[k] += 1
                k += k & -k

        # count of inserted j in [i, right[i]]
        def upto(x: int) -> int:
            s = 0
            while x > 0:
                s += tree[x]
                x -= x & -x
            return s

        total += upto(right[i] + 1) - upto(i)
    return total


def _tree_family_size(tree: Tree) -> int:
    """Number of groups (singletons included) of a tree: nodes, plus the
    unions of two or more consecutive children of each linear node."""
    total = tree.n
    for v in tree.preorder:
        kids = tree.children[v]
        assert kids is not None
        k = len(kids)
        total += 1 if tree.kind[v] == U else k * (k - 1) // 2
    return total


def _forced_orientation(tree: Tree, prefix: Sequence[int], flips: Sequence[bool]) -> int | None:
    """The first position of `prefix` that enters a linear group backwards
    although no demo and no pair of the prefix reverses it, or None.

    In a completion that keeps every group, a linear group whose first
    touched child is its last child runs backwards.  If nothing else forces
    that reversal, another completion avoids it by breaking a group, and the
    two models are incomparable.  O(len(prefix) + depth per new child).
    """
    kind, parent, children, end = tree.kind, tree.parent, tree.children, tree.end
    first_child: dict[int, tuple[int, int]] = {}
    for p, leaf in enumerate(prefix):
        x = leaf
        v = parent[x]
        while v >= 0 and v not in first_child:
            first_child[v] = (x, p)
            x = v
            v = parent[x]
    for v, (x, p) in sorted(first_child.items(), key=lambda item: item[1][1]):
        if kind[v] in (S, R):
            kids = children[v]
            assert kids is not None
            if x == kids[-1] and x != kids[0] and not flips[end[kids[0]]]:
                return p
    return None


def learn_partial(demos: Iterable[Sequence[str]], prefixes: Iterable[Sequence[str]]) -> TEM:
    """Learn from complete demos and the prefixes of unfinished ones.

    The result is the most specific model that accepts every complete demo
    and, for every prefix, at least one plan that starts with it.  It is
    defined when such a model is unique: when some completions of the
    prefixes keep, all at once, every group of the complete demos that each
    prefix leaves possible.  A prefix that the complete demos' model already
    allows changes nothing.

    Parameters
    ----------
    demos : iterable of sequence of str
        One or more complete demonstrations (they fix the actions).
    prefixes : iterable of sequence of str
        Unfinished demos: distinct actions of the model, in the order done.

    Returns
    -------
    TEM
        The model; ``n_demos`` counts the complete demos and the prefixes.

    Raises
    ------
    DemoError
        As for :func:`templan.learn` for the complete demos; for a prefix
        that is a bare string, repeats an action or has an unknown one
        (naming the prefix as ``demo`` and the position); and when the
        prefixes pull in different directions, so that no single model is
        most specific (naming the first such prefix and position).

    Notes
    -----
    O(n) per demo and per prefix (generators), then one check of every
    prefix and one relearning: O((K + P) n) in all.  No recursion.

    Examples
    --------
    >>> from templan.robust import learn_partial
    >>> complete = [list("abcde"), list("bacde")]
    >>> print(learn_partial(complete, [list("cde")]))
    {{a b} <c d e>}
    >>> print(learn_partial(complete, [list("ab")]))       # allowed already
    <{a b} c d e>
    >>> learn_partial(complete, [list("cd")])              # c d, then a b or e?
    Traceback (most recent call last):
    ...
    templan.errors.DemoError: demo 3, position 0: the unfinished demos pull in ...: ...
    """
    from ..learn import learn
    from ..model import TEM

    base = learn(demos)
    tree = base._require()
    names, index = tree.names, tree.index
    n = tree.n
    summary = base._generator()
    pending = []
    for k, p in enumerate(prefixes):
        number = base.n_demos + k
        seq = tuple(check_sequence(p, number, "prefix"))
        q = [len(seq)] * n
        for pos, a in enumerate(seq):
            i = index.get(a) if isinstance(a, str) else None
            if i is None:
                problems = _prefix_problems(seq, index)  # type: ignore[arg-type]
                raise DemoError(
                    problems[0].reason, demo=number, position=problems[0].position, action=a
                )
            if q[i] != len(seq):
                raise DemoError(
                    f"repeated action (first at position {q[i]})",
                    demo=number,
                    position=pos,
                    action=a,
                )
            q[i] = pos
        pending.append((number, seq, q))
        right, left = prefix_generator(q, len(seq))
        summary = combine(summary, (right, left, prefix_flips(q, len(seq))))
    if not pending:
        return base
    flips = list(summary[2])
    draft = build_tree(names, summary[0], summary[1], flips, index)
    for number, seq, _ in pending:
        position = _forced_orientation(draft, [index[a] for a in seq], flips)  # type: ignore[index]
        if position is not None:
            raise DemoError(
                "the unfinished demos pull in different directions: keeping every group"
                " they leave possible would reverse a group that another completion"
                " keeps in order",
                demo=number,
                position=position,
                action=seq[position],
            )
    target = TEM._from_tree(draft)
    completions = []
    for number, seq, _ in pending:
        ex = target.executor()
        for pos, a in enumerate(seq):
            try:
                ex.step(a)  # type: ignore[arg-type]
            except PlanError:
                raise DemoError(
                    "the unfinished demos pull in different directions: no single model"
                    " is most specific (this prefix cannot continue here while keeping"
                    " the groups the others leave possible)",
                    demo=number,
                    position=pos,
                    action=a,
                ) from None
        while not ex.done:
            ex.step(ex.valid_next()[0])
        completions.append(ex.prefix)
    result = base.copy()
    for c in completions:
        result.add(c)
    rtree = result._require()
    if not (result == target and _tree_family_size(rtree) == _count_family(summary[0], summary[1])):
        number, seq, _ = pending[0]
        raise DemoError(
            "the unfinished demos pull in different directions: no single model is most specific",
            demo=number,
        )
    return result

"""Active teaching: the learner asks yes/no questions about whole plans.

A model learned from demos is the *most specific* one: it keeps every group
the demos kept.  The hidden task may allow more.  A :class:`TeachingSession`
finds out what by proposing plans that the current model rejects, one
*minimal generalisation* (a **cover** of the model) at a time:

reverse
    an s-group may also run backwards;
reorder
    some consecutive parts of a group may run in the opposite order
    (reversed as blocks, each part keeping its own order);
split
    a group is not a unit after all: a neighbouring part may come in its
    middle.

A valid answer adds the plan as a demo (the model becomes that cover); an
invalid one rules out that cover and every model above it.  With truthful
answers the session ends exactly at the hidden task; ``docs/active.md``
proves this and the worst-case number of questions,
:func:`question_bound`, which is attained for a single demo whose task
really is that one order.

Every question is a *block reversal* of the first demo: a run of
consecutive actions cut into blocks, the blocks in reverse order.  Covers
are found per group (see ``_candidates``): for an s-group with children
``C1..Ck``, every run of children cut into blocks; for an r-group, every
proper run of children reversed on its own; for a u-group or two-child
r-group inside another such group, dissolving it into its parent.
Questions are asked simplest first: merges, then shorter runs with fewer
or simpler blocks, whole groups before parts of them.
"""

from __future__ import annotations

import heapq
import itertools
import math
import os
import random
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import IO, TYPE_CHECKING, Any

from ._tree import LEAF, R, S, Tree, U
from .errors import DemoError, TemplanError

if TYPE_CHECKING:  # pragma: no cover
    from .domain import Domain
    from .domain.counting import _SharedCounts
    from .model import TEM

__all__ = [
    "TeachingSession",
    "Question",
    "DemoRequest",
    "Conflict",
    "suggest_demos",
    "interactive",
    "question_bound",
    "confirmation_questions",
]

# Question order: see the prior above _P_WHOLE; dissolving a group into its
# parent (a merge) comes first, as the most frequent valid generalisation.
_MERGE_KEY = -1.0


def _f(k: int) -> int:
    """Block reversals of runs of k consecutive children: sum over runs of 2^(L-1) - 1."""
    return (1 << (k + 1)) - k - 2 - k * (k + 1) // 2


def _g(k: int) -> int:
    """The same, over proper runs only (length 2..k-1)."""
    return _f(k) - (1 << (k - 1)) + 1


def _tree_of(model: object, function: str) -> Tree:
    """`model`'s tree, or a TypeError that says what `function` takes."""
    from .model import TEM

    if not isinstance(model, TEM):
        raise TypeError(
            f"{function}() takes a templan.TEM, not {type(model).__name__}"
            " (templan.parse or templan.learn makes one)"
        )
    return model._require()


def question_bound(model: TEM) -> int:
    """Worst-case number of questions a session started from `model` asks.

    Over every hidden task that accepts `model`'s plans, a
    :class:`TeachingSession` asks at most

    ``sum over s-groups of f(k) + sum over r-groups of g(k) + (groups - 1)``

    questions in its search (every question of a session made with
    ``verify=False``; with ``verify=True``, the default, the final checks
    come on top: up to three confirming plans and the rechecks), where a
    group has k children,
    ``f(k) = 2^(k+1) - k - 2 - k(k+1)/2`` counts the ways to cut a run of
    consecutive children into two or more blocks, and
    ``g(k) = f(k) - 2^(k-1) + 1`` counts them over proper runs.  u-groups
    add only their 1.  For a single demo of n actions (one s-group) the
    bound is ``f(n)``, and it is attained: when the task is that one order,
    every one of those plans must be asked, by any learner that asks about
    plans.  The proof is in ``docs/active.md``.

    Parameters
    ----------
    model : TEM
        The model the session starts from.

    Returns
    -------
    int
        The bound, exactly (it grows like ``2^(k+1)`` in the largest s-group).

    Raises
    ------
    TemplanError
        If `model` is empty.
    TypeError
        If `model` is not a :class:`~templan.TEM`.

    Examples
    --------
    >>> from templan import learn, parse
    >>> question_bound(learn([["a", "b", "c", "d"]]))
    16
    >>> question_bound(parse("[{a b} c d]"))
    1
    """
    tree = _tree_of(model, "question_bound")
    total = len(tree.preorder) - 1 if tree.preorder else 0
    for v in tree.preorder:
        k = len(tree.children[v])  # type: ignore[arg-type]
        if tree.kind[v] == S:
            total += _f(k)
        elif tree.kind[v] == R:
            total += _g(k)
    return total


def confirmation_questions(model: TEM) -> int:
    """How many questions confirm `model` when it already is the task.

    That is the number of covers of `model` (its minimal generalisations),
    each of which a session must rule out with one invalid answer; no
    learner that asks about plans can do with fewer, because distinct
    covers share no extra plan.  It is
    ``sum over s-groups of f(k) + sum over r-groups of (k(k-1)/2 - 1)``
    plus the number of u-groups or two-child r-groups directly inside
    another such group.  O(number of groups).

    Raises
    ------
    TemplanError
        If `model` is empty.
    TypeError
        If `model` is not a :class:`~templan.TEM`.

    Examples
    --------
    >>> from templan import parse
    >>> confirmation_questions(parse("<a b c>"))
    5
    >>> confirmation_questions(parse("{a b c d}"))
    5
    >>> confirmation_questions(parse("{{a b} c}"))
    1
    """
    tree = _tree_of(model, "confirmation_questions")
    total = 0
    for v in tree.preorder:
        k = len(tree.children[v])  # type: ignore[arg-type]
        if tree.kind[v] == S:
            total += _f(k)
        elif tree.kind[v] == R:
            total += k * (k - 1) // 2 - 1
        p = tree.parent[v]
        if p >= 0 and _full(tree, v) and _full(tree, p):
            total += 1
    return total


def _full(tree: Tree, v: int) -> bool:
    """A group allowing every order of its children: a u-group or a two-child r-group."""
    k = tree.kind[v]
    return k == U or (k == R and len(tree.children[v]) == 2)  # type: ignore[arg-type]


class Question:
    """One yes/no question: is this plan a valid way to do the task?

    Obtain questions from :meth:`TeachingSession.propose`.

    Attributes
    ----------
    plan : tuple of str
        The full plan to judge.
    kind : str
        ``"reverse"`` (an s-group run backwards), ``"reorder"`` (some
        consecutive parts of a group in the opposite order), ``"split"``
        (a neighbouring part done in the middle of a group); when the
        model is being confirmed, ``"confirm"`` (a plan the model accepts:
        is it really valid?) or ``"recheck"`` (a generalisation ruled out
        before, asked again with another plan).
    group : str
        The group of the current model the question is about, in notation
        (shortened when long).
    parts : tuple of str
        The blocks of actions that trade places, in the order of the plan.
    explanation : str
        What a valid answer would teach, in plain words.
    span : tuple of int
        First and last position of the plan that differ from the model's
        first demo (everything outside is unchanged); the whole plan for
        confirming questions and for plans chosen under a domain.
    number : int
        1 for the first question of a session, and so on.

    Examples
    --------
    >>> from templan.active import TeachingSession
    >>> q = TeachingSession("a b c d".split()).propose()
    >>> q.plan, q.kind, q.span
    (('d', 'c', 'b', 'a'), 'reverse', (0, 3))
    >>> print(q.explanation)
    Can <a b c d> also be done backwards (d c b a)?
    """

    __slots__ = (
        "_key",
        "_region",
        "explanation",
        "group",
        "kind",
        "number",
        "parts",
        "plan",
        "span",
    )

    def __init__(
        self,
        plan: tuple[str, ...],
        kind: str,
        group: str,
        parts: tuple[str, ...],
        explanation: str,
        span: tuple[int, int],
        number: int,
    ):
        self.plan = plan
        self.kind = kind
        self.group = group
        self.parts = parts
        self.explanation = explanation
        self.span = span
        self.number = number
        self._region: tuple[int, int] | None = None
        self._key = 0.0

    def __str__(self) -> str:
        return f"{self.explanation}\n  plan: {' '.join(self.plan)}"

    def __repr__(self) -> str:
        shown = " ".join(self.plan)
        if len(shown) > 60:
            shown = shown[:57] + "..."
        return f"<Question {self.number} {self.kind}: {shown}>"


# A candidate question: (typ, v, a, b, cuts).  "A" (s-group v) and "B"
# (r-group v): the run of v's children a..b, cut into blocks starting at the
# offsets `cuts` (1..L-1).  "C": v is the group to dissolve into its parent.
_Candidate = tuple[str, int, int, int, tuple[int, ...]]


# The prior behind the order of the questions.  A generalisation of an
# s-group is a hidden reversal: a run of its children that is really an
# r-group, of blocks (that r-group's children).  Without other evidence:
#
# * the run is the whole group with chance _P_WHOLE (an r-group seen in one
#   orientation only is a whole s-group of the model unless its parent is an
#   s-group), else any shorter run, every length and place alike;
# * each block is one child of the s-group with chance _P_SINGLE (a leaf,
#   r- or u-group child), else an s-group of s >= 2 children, s geometric;
#
# so a cutting of a run of L children into blocks of sizes s_1..s_m has
# probability prod p(s_i) / Z_L (Z_L: all cuttings into two or more blocks).
# A question's key is minus the log of its probability, plus minus the log of
# the chance that its group hides anything at all (see _node_offsets).
_P_WHOLE = 0.6
_P_SINGLE = 0.6
_C1 = -math.log(_P_SINGLE)  # cost of a one-child block
# cost of an s-block of t children above t one-child blocks: DELTA_A + DELTA_B * t
# since p(t) = 0.4 * 0.5^(t-1): -log p(t) - t * C1 = DELTA_A + DELTA_B * t
_DELTA_A = -math.log(1 - _P_SINGLE) - math.log(2.0)
_DELTA_B = math.log(2.0) - _C1


def _p_block(s: int) -> float:
    return _P_SINGLE if s == 1 else (1 - _P_SINGLE) * 0.5 ** (s - 1)


def _log_z(k: int) -> list[float]:
    """``log Z_L`` for L = 0..k: the mass of the cuttings of a run of L into >= 2 blocks.

    The mass of all cuttings, ``C_L = sum_s p(s) C_{L-s}``, has the rational
    generating function ``(1 - x/2) / (1 - 1.1 x + 0.1 x^2)``, so
    ``C_L = 1.1 C_{L-1} - 0.1 C_{L-2}``: O(k).
    """
    c = [1.0, _P_SINGLE]
    for _ in range(2, k + 1):
        c.append(1.1 * c[-1] - 0.1 * c[-2])
    out = [0.0] * (k + 1)
    for L in range(2, k + 1):
        out[L] = math.log(c[L] - _p_block(L))
    return out


def _run_key(L: int, k: int) -> float:
    """Minus the log of the prior of the run (whole group, or one run of length L)."""
    if k == L:
        return -math.log(_P_WHOLE) if k >= 3 else 0.0
    return -math.log(1 - _P_WHOLE) + math.log(k - 2) + math.log(k - L + 1)


def _partitions(total: int, parts: int) -> Iterator[list[int]]:
    """Every multiset of `parts` sizes >= 2 adding up to `total`, largest first.

    The partitions of ``total - 2 * parts`` into at most `parts` parts (each
    plus 2), made by the classic iteration that lowers the last part above
    one and spreads the rest (no recursion).
    """
    rest = total - 2 * parts
    if parts == 0 or rest < 0:
        if parts == 0 and total == 0:
            yield []
        return
    if rest == 0:
        yield [2] * parts
        return
    a = [rest]
    while True:
        if len(a) <= parts:
            yield [x + 2 for x in a] + [2] * (parts - len(a))
        ones = 0
        while a and a[-1] == 1:
            a.pop()
            ones += 1
        if not a:
            return
        x = a.pop() - 1
        spread = ones + 1
        a.append(x)
        while spread > x:
            a.append(x)
            spread -= x
        if spread:
            a.append(spread)


def _arrangements(sizes: list[int]) -> Iterator[tuple[int, ...]]:
    """Every distinct order of the multiset `sizes` (lexicographic)."""
    a = sorted(sizes)
    while True:
        yield tuple(a)
        i = len(a) - 2
        while i >= 0 and a[i] >= a[i + 1]:
            i -= 1
        if i < 0:
            return
        j = len(a) - 1
        while a[j] <= a[i]:
            j -= 1
        a[i], a[j] = a[j], a[i]
        a[i + 1 :] = reversed(a[i + 1 :])


def _cuttings(L: int, log_z: float) -> Iterator[tuple[float, tuple[int, ...]]]:
    """Every cutting of a run of L children into >= 2 blocks, most probable first.

    Yields ``(key, cuts)``, `cuts` the offsets (1..L-1) where blocks start.
    A cutting with j blocks of more than one child, of t children in all,
    costs ``L * C1 + DELTA_A * j + DELTA_B * t + log Z_L``; classes (j, t) are
    taken cheapest first, lazily.
    """
    base = L * _C1 + log_z
    for extra, j, t in _cutting_classes(L):
        key = base + extra
        for multi in _partitions(t, j):
            for order in _arrangements(multi + [1] * (L - t)):
                yield key, _cuts_of(order)


def _cutting_classes(L: int) -> Iterator[tuple[float, int, int]]:
    """The classes ``(extra, j, t)`` of cuttings of a run of L children, cheapest first.

    A class is j blocks of more than one child, t children in them, at the
    extra cost ``DELTA_A * j + DELTA_B * t``; a single block is no cutting
    and is left out.  Lazy, O(log L) per class.
    """
    heap: list[tuple[float, int, int]] = [(0.0, 0, 0)]
    while heap:
        extra, j, t = heapq.heappop(heap)
        if t == 2 * j and 2 * (j + 1) <= L:
            heapq.heappush(heap, (_DELTA_A * (j + 1) + _DELTA_B * 2 * (j + 1), j + 1, 2 * (j + 1)))
        if j >= 1 and t + 1 <= L:
            heapq.heappush(heap, (_DELTA_A * j + _DELTA_B * (t + 1), j, t + 1))
        if j + L - t >= 2:
            yield extra, j, t


def _cuts_of(order: Sequence[int]) -> tuple[int, ...]:
    """The offsets where the blocks of sizes `order` start, the first left out."""
    cuts = []
    at = 0
    for size in order[:-1]:
        at += size
        cuts.append(at)
    return tuple(cuts)


def _s_group_candidates(v: int, k: int) -> Iterator[tuple[float, _Candidate]]:
    """Every run of v's k children cut into >= 2 blocks, once each, by key.

    The key is minus the log of the prior of the run and of the cutting
    (see the notes above :data:`_P_WHOLE`); runs of the same length share
    their cuttings' order, and every place of a run comes at once.  Lazy:
    O(k) to start (the first cutting of every length is its one-child
    blocks, whose key is known; a length's cuttings are listed only once
    it comes up), then O(L) per candidate.
    """
    log_z = _log_z(k)
    heap: list[
        tuple[float, int, Iterator[tuple[float, tuple[int, ...]]] | None, float, tuple[int, ...]]
    ]
    heap = []
    for L in range(2, k + 1):
        run = _run_key(L, k)
        heap.append((run + (L * _C1 + log_z[L]), L, None, run, ()))
    heapq.heapify(heap)
    while heap:
        key, L, stream, run, cuts = heap[0]
        if stream is None:  # the one-child blocks of a run of L, the first of its cuttings
            cuts = tuple(range(1, L))
            stream = _cuttings(L, log_z[L])
            next(stream)
        for a in range(k - L + 1):
            yield key, ("A", v, a, a + L - 1, cuts)
        nxt = next(stream, None)
        if nxt is None:
            heapq.heappop(heap)
        else:
            heapq.heapreplace(heap, (run + nxt[0], L, stream, run, nxt[1]))


def _r_group_candidates(v: int, k: int) -> Iterator[tuple[float, _Candidate]]:
    """Every proper run of v's children reversed on its own, by key.

    The key is that of the same run of an s-group cut into one-child
    blocks: shorter runs first.
    """
    log_z = _log_z(k)
    for L in range(2, k):
        key = _run_key(L, k) + L * _C1 + log_z[L]
        for a in range(k - L + 1):
            yield key, ("B", v, a, a + L - 1, tuple(range(1, L)))


def _candidates(tree: Tree) -> Iterator[_Candidate]:
    """Every cover of the model of `tree`, as candidates, simplest first.

    The covers (minimal generalisations) of a model are exactly these
    (``docs/active.md`` proves it; ``tests/test_active.py`` checks it
    against brute force on every model of up to 5 actions):

    * for an s-group, a run of two or more consecutive children cut into
      two or more blocks, the blocks in reverse order;
    * for an r-group with k >= 3 children, a run of 2..k-1 children
      reversed on its own;
    * for a u-group or a two-child r-group whose parent is also one,
      dissolving it into the parent (which becomes a u-group).
    """
    kind, children, parent = tree.kind, tree.children, tree.parent
    streams: list[Iterator[tuple[float, _Candidate]]] = []
    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        k = len(kids)
        if kind[v] == S:
            streams.append(_s_group_candidates(v, k))
        elif kind[v] == R and k >= 3:
            streams.append(_r_group_candidates(v, k))
        p = parent[v]
        if p >= 0 and _full(tree, v) and _full(tree, p):
            streams.append(iter([(_MERGE_KEY, ("C", v, 0, 0, ()))]))
    heap: list[tuple[float, int, _Candidate]] = []
    for rank, stream in enumerate(streams):
        for key, cand in stream:
            heap.append((key, rank, cand))
            break
    heapq.heapify(heap)
    while heap:
        key, rank, cand = heap[0]
        yield cand
        for nkey, ncand in streams[rank]:
            heapq.heapreplace(heap, (nkey, rank, ncand))
            break
        else:
            heapq.heappop(heap)


class _Witness:
    """A candidate made concrete: its blocks in reference positions."""

    __slots__ = ("blocks", "cand", "key", "region")

    def __init__(self, cand: _Candidate, blocks: list[tuple[int, int]], region: tuple[int, int]):
        self.cand = cand
        self.blocks = blocks  # (lo, hi) reference intervals, in reference order
        self.region = region  # the group whose structure changes (A/B) or dissolves (C)
        self.key = (blocks[0][0], blocks[-1][1], *(lo for lo, _ in blocks[1:]))

    def order(self, n: int) -> list[int]:
        lo, hi = self.blocks[0][0], self.blocks[-1][1]
        out = list(range(lo))
        for x, y in reversed(self.blocks):
            out.extend(range(x, y + 1))
        out.extend(range(hi + 1, n))
        return out


class DemoRequest:
    """The learner asks the teacher to perform the task once more.

    Any valid way of doing the task will do; answer it with
    :meth:`TeachingSession.add_demo`.  Obtain requests from
    :meth:`TeachingSession.propose` (sessions made with
    ``ask_for_demos=True``).

    Attributes
    ----------
    number : int
        1 for the first demo asked for in a session, and so on.
    cost : int
        What the demo costs the teacher: the number of actions to perform.
    explanation : str
        The request in plain words.
    kind : str
        Always ``"demo"`` (questions have other kinds).
    """

    __slots__ = ("cost", "explanation", "number")

    kind = "demo"
    plan: tuple[str, ...] = ()

    def __init__(self, number: int, cost: int, explanation: str):
        self.number = number
        self.cost = cost
        self.explanation = explanation

    def __str__(self) -> str:
        return self.explanation

    def __repr__(self) -> str:
        return f"<DemoRequest {self.number}: {self.cost} actions>"


class Conflict:
    """Two answers that cannot both be right, and what the session did about it.

    Attributes
    ----------
    revisit : int
        The number of the question whose answer the session doubts.
    against : int
        The number of the later question (or ``0`` for a demo) that
        contradicts it.
    explanation : str
        Why the two cannot both be right, in words.
    resolution : str
        ``"open"`` while the session is still checking, ``"revised"`` when
        the answer to `revisit` was changed (the model was rebuilt), or
        ``"kept"`` when the later answer was found to be the wrong one.
    """

    __slots__ = ("against", "explanation", "resolution", "revisit")

    def __init__(self, revisit: int, against: int, explanation: str):
        self.revisit = revisit
        self.against = against
        self.explanation = explanation
        self.resolution = "open"

    def __str__(self) -> str:
        return f"{self.explanation} ({self.resolution})"

    def __repr__(self) -> str:
        return f"<Conflict: revisit {self.revisit} (against {self.against}), {self.resolution}>"


class _Fact:
    """One thing the teacher said: a demo, or the answer to a question."""

    __slots__ = ("answered", "number", "plan", "question", "valid")

    def __init__(self, plan: tuple[str, ...], valid: bool, number: int, question: Question | None):
        self.plan = plan
        self.valid = valid
        self.answered = valid  # as first given, before any revision
        self.number = number  # question number, 0 for a demo
        self.question = question


class _Index:
    """The plans answered invalid, indexed by what they can rule out.

    A plan ``r`` that the model ``M`` rejects lies in a cover ``Y`` of ``M``
    exactly when ``Y`` is ``learn(M + r)`` (``docs/active.md``).  Write
    ``N(r)`` for the boundaries between neighbours of the reference order
    that ``r`` reverses and ``M`` never does.  For a cover that makes a run
    of an s-group an r-group with block boundaries ``C``, every plan in it
    and not in ``M`` has ``N(r) = C``, and (for plans that change the
    reference order only inside one run, as the questions without a domain
    do) the same first and last moved position as the cover's run when
    the run is inside the s-group; for every other cover, ``N(r)`` is
    empty and the groups of ``M`` that ``r`` breaks are exactly the one
    the cover changes (and, for a dissolved group, its two-child parent).
    So each candidate looks up a bucket instead of scanning every earlier
    answer.  ``N`` only shrinks as the model grows, one boundary at a time
    (O(1) per boundary of each plan over a whole session); the broken
    groups of the plans with empty ``N`` are recomputed only for the plans
    that break a group the model just changed.
    """

    __slots__ = (
        "broken",
        "broken_at",
        "broken_of",
        "broken_wide",
        "by_boundary",
        "by_cuts",
        "by_extent",
        "exact",
        "extent",
        "loose",
        "non_flip",
        "pos",
        "rplans",
        "spans_of",
    )

    def __init__(self) -> None:
        self.rplans: list[tuple[str, ...]] = []
        self.pos: list[list[int]] = []
        self.extent: list[tuple[int, int]] = []
        self.non_flip: list[set[int]] = []
        self.by_cuts: dict[frozenset[int], list[int]] = {}
        self.by_extent: dict[tuple[frozenset[int], int, int], list[int]] = {}
        self.by_boundary: dict[int, list[int]] = {}
        self.broken: dict[frozenset[tuple[int, int]], list[int]] = {}
        self.broken_of: dict[int, frozenset[tuple[int, int]]] = {}
        # The plans of `broken` again: the block reversals by their extent, and
        # the others with those whose extent covers the hull of their broken groups.
        self.broken_at: dict[tuple[frozenset[tuple[int, int]], int, int], list[int]] = {}
        self.broken_wide: dict[frozenset[tuple[int, int]], list[int]] = {}
        self.exact: list[bool] = []
        self.spans_of: dict[tuple[int, int], set[int]] = {}
        self.loose: list[int] = []  # plans that are not block reversals of the reference

    def add(
        self, plan: tuple[str, ...], tree: Tree, flips: Sequence[bool], exact: bool = False
    ) -> None:
        """File `plan`; `exact` when it is a block reversal of the reference order."""
        index = tree.index
        n = tree.n
        pos = [0] * n
        for p, a in enumerate(plan):
            pos[index[a]] = p
        i = len(self.rplans)
        self.rplans.append(plan)
        self.pos.append(pos)
        moved = [x for x in range(n) if pos[x] != x]
        self.extent.append((moved[0], moved[-1]) if moved else (0, -1))
        nf = {b for b in range(1, n) if pos[b] < pos[b - 1] and not flips[b]}
        self.non_flip.append(nf)
        self.exact.append(exact)
        if not exact:
            self.loose.append(i)
        for b in nf:
            self.by_boundary.setdefault(b, []).append(i)
        if nf:
            self._file(i)
        else:
            self._add_empty(i, tree)

    def _file(self, i: int) -> None:
        key = frozenset(self.non_flip[i])
        self.by_cuts.setdefault(key, []).append(i)
        self.by_extent.setdefault((key, *self.extent[i]), []).append(i)

    def _unfile(self, i: int) -> None:
        key = frozenset(self.non_flip[i])
        for bucket in (self.by_cuts.get(key), self.by_extent.get((key, *self.extent[i]))):
            if bucket is not None and i in bucket:
                bucket.remove(i)

    def _add_empty(self, i: int, tree: Tree) -> None:
        from .robust._diagnose import broken_nodes

        key = frozenset((tree.start[v], tree.end[v]) for v in broken_nodes(tree, self.pos[i]))
        self.broken_of[i] = key
        self.broken.setdefault(key, []).append(i)
        self._sub_bucket(i, key).append(i)
        for span in key:
            self.spans_of.setdefault(span, set()).add(i)

    def _sub_bucket(self, i: int, key: frozenset[tuple[int, int]]) -> list[int]:
        """`i`'s list in :attr:`broken_at` (by extent) or :attr:`broken_wide`."""
        lo, hi = self.extent[i]
        if self.exact[i] and key:
            if not (lo <= min(s for s, _ in key) and max(e for _, e in key) <= hi):
                return self.broken_at.setdefault((key, lo, hi), [])
        return self.broken_wide.setdefault(key, [])

    def _drop_empty(self, i: int) -> None:
        key = self.broken_of.pop(i)
        for bucket in (self.broken.get(key), self._sub_bucket(i, key)):
            if bucket is not None and i in bucket:
                bucket.remove(i)
        for span in key:
            self.spans_of.get(span, set()).discard(i)

    def model_changed(
        self, tree: Tree, old: Sequence[bool], new: Sequence[bool], changed: set[tuple[int, int]]
    ) -> None:
        """Update after the model grew from flip table `old` to `new`.

        `changed` holds the spans of the groups of the old model that the
        new one does not have (with the same children and kind).
        """
        emptied = []
        for b in range(1, tree.n):
            if new[b] and not old[b]:
                for i in self.by_boundary.pop(b, ()):
                    self._unfile(i)
                    nf = self.non_flip[i]
                    nf.discard(b)
                    if nf:
                        self._file(i)
                    else:
                        emptied.append(i)
        again: set[int] = set()
        for span in changed:
            again.update(self.spans_of.get(span, ()))
        for i in again:
            self._drop_empty(i)
        for i in sorted(again) + emptied:
            self._add_empty(i, tree)

    def with_cuts(self, cuts: frozenset[int], extent: tuple[int, int] | None = None) -> list[int]:
        if extent is None:
            return self.by_cuts.get(cuts, [])
        loose = [i for i in self.loose if self.non_flip[i] == cuts]
        return self.by_extent.get((cuts, *extent), []) + loose

    def breaking(self, spans: frozenset[tuple[int, int]]) -> list[int]:
        return self.broken.get(spans, [])

    def breaking_run(self, span: tuple[int, int], run: tuple[int, int]) -> list[int]:
        """The plans that break only the group of `span` and could reverse its `run` alone.

        A block reversal of the reference in the cover that reverses the
        run of children `run` of an r-group on its own either moves exactly
        the run (the group kept its way round) or turns the whole group
        round (its extent covers `span`); any other plan may lie there too.
        O(1) plus the size of the answer.
        """
        key = frozenset({span})
        return self.broken_at.get((key, *run), []) + self.broken_wide.get(key, [])


class _Stream:
    """The candidates of one group of the model, simplest first.

    ``taken`` counts the candidates popped, ``asked`` those of them that
    became a question (the others were passed over: hidden by the
    preconditions, or holding a plan answered invalid).
    """

    __slots__ = ("asked", "head", "items", "k", "kind", "taken")

    def __init__(self, kind: int, k: int, items: Iterator[tuple[float, _Candidate]] | None = None):
        self.kind = kind
        self.k = k
        if items is not None:  # an s-group's cuttings the preconditions allow
            self.items = items
        elif kind == S:
            self.items: Iterator[tuple[float, _Candidate]] = _s_group_candidates(0, k)
        elif kind == R and k >= 3:
            self.items = _r_group_candidates(0, k)
        else:
            self.items = iter(())
        self.taken = 0
        self.asked = 0
        self.head: tuple[float, _Candidate] | None = next(self.items, None)

    def pop(self) -> tuple[float, _Candidate] | None:
        head = self.head
        if head is not None:
            self.taken += 1
            self.head = next(self.items, None)
        return head


def _class_extra(j: int, t: int) -> float:
    """The class cost of :func:`_cuttings` (j blocks of several children, t children in
    them), computed as it pushes it, so that equal keys stay equal."""
    if j == 0:
        return 0.0
    if t == 2 * j:
        return _DELTA_A * j + _DELTA_B * 2 * j
    return _DELTA_A * j + _DELTA_B * t


def _free_arrangements(sizes: Sequence[int], bad: int) -> Iterator[tuple[int, ...]]:
    """Every distinct order of the multiset `sizes`, lexicographic, whose block
    boundaries (its sums before the end) avoid the offsets set in `bad`.

    :func:`_arrangements` with the orders that cut at a `bad` offset left
    out: a depth-first search on an explicit stack extends an order only at
    an allowed boundary, so such an order is never completed.
    """
    vals = sorted(set(sizes))
    counts = [list(sizes).count(v) for v in vals]
    total, m = sum(sizes), len(sizes)
    out: list[int] = []
    at = 0
    nxt = [0]  # per depth: the next value to try
    while nxt:
        if len(out) == m:
            yield tuple(vals[i] for i in out)
            nxt.pop()
            i = out.pop()
            counts[i] += 1
            at -= vals[i]
            continue
        i = nxt[-1]
        while i < len(vals) and (
            not counts[i] or (at + vals[i] != total and bad >> (at + vals[i]) & 1)
        ):
            i += 1
        if i == len(vals):
            nxt.pop()
            if out:
                j = out.pop()
                counts[j] += 1
                at -= vals[j]
            continue
        nxt[-1] = i + 1
        out.append(i)
        counts[i] -= 1
        at += vals[i]
        nxt.append(0)


def _allowed_run_cuttings(
    a: int, L: int, bad: int, base: float
) -> Iterator[tuple[tuple[Any, ...], tuple[int, ...]]]:
    """The cuttings of one run that cut at no offset set in `bad`, by key.

    :func:`_cuttings` with those left out: the same classes of cuttings in
    the same order (so the same keys), the same partitions, and only the
    arrangements whose boundaries avoid `bad` (:func:`_free_arrangements`).
    O(L) memory.  Yields ``(order, cuts)``, `order` the tuple the group's
    stream sorts by: key, run length, class, partition, block sizes, start.
    """
    for extra, j, t in _cutting_classes(L):
        key = base + extra
        for multi in _partitions(t, j):
            part = tuple(-x for x in multi)
            for order in _free_arrangements(multi + [1] * (L - t), bad):
                yield (key, L, j, t, part, order, a), _cuts_of(order)


def _allowed_candidates(
    k: int, pairs: _ForcedPairs, inner: Sequence[bool] = (), whole: bool = False
) -> Iterator[tuple[float, _Candidate]]:
    """The cuttings of an s-group's runs that separate no forced pair, by key.

    The same keys and order as :func:`_s_group_candidates` with the others
    left out, without listing those: a run ``a..b`` may be cut only at the
    offsets where no forced pair of it is separated (:meth:`_ForcedPairs._grown`),
    and :func:`_allowed_run_cuttings` lists its cuttings at those, cheapest
    first.  The runs of a length are opened when the cheapest cutting of
    that length comes up.  About O(run) per cutting listed, O(k^2) memory
    once every run is open.

    The two-block cuttings that separate a pair but that a model above may
    dissolve (:func:`_cutting_may_open`, ``later``) are listed too, in
    their place: those of the whole group when `whole` (it has a parent),
    and those whose one-child block is a group (``inner[i]``: child ``i``
    is not an action).
    """
    log_z = _log_z(k)
    heap: list[tuple[tuple[Any, ...], int, Any]] = []
    tick = itertools.count()
    for L in range(2, k + 1):
        base = _run_key(L, k) + (L * _C1 + log_z[L])
        heap.append(((base, L, -1), next(tick), None))
    heapq.heapify(heap)
    while heap:
        order, _, item = heapq.heappop(heap)
        if item is None:  # open the runs of this length
            L = order[1]
            run = _run_key(L, k)
            for a in range(k - L + 1):
                bad = next(itertools.islice(pairs._grown(a), L - 2, None))
                two = [o for o in range(1, L) if bad >> o & 1]
                if not (whole and k == L):
                    lead, tail = inner[a], inner[a + L - 1]
                    two = [o for o in two if (o == 1 and lead) or (o == L - 1 and tail)]
                for o in two:
                    sizes = (o, L - o)
                    multi = sorted((x for x in sizes if x > 1), reverse=True)
                    j, t = len(multi), sum(multi)
                    key = run + (L * _C1 + log_z[L] + _class_extra(j, t))
                    order2 = (key, L, j, t, tuple(-x for x in multi), sizes, a)
                    heapq.heappush(heap, (order2, next(tick), (iter(()), (o,))))
                if bad == ((1 << L) - 2):
                    continue  # every offset separates a pair
                stream = _rebased(_allowed_run_cuttings(a, L, bad, L * _C1 + log_z[L]), run)
                first = next(stream, None)
                if first is not None:
                    heapq.heappush(heap, (first[0], next(tick), (stream, first[1])))
            continue
        stream, cuts = item
        a, L = order[6], order[1]
        yield order[0], ("A", 0, a, a + L - 1, cuts)
        nxt = next(stream, None)
        if nxt is not None:
            heapq.heappush(heap, (nxt[0], next(tick), (stream, nxt[1])))


def _rebased(
    stream: Iterator[tuple[tuple[Any, ...], tuple[int, ...]]], run: float
) -> Iterator[tuple[tuple[Any, ...], tuple[int, ...]]]:
    """`stream` with ``run +`` its keys, added as :func:`_s_group_candidates` adds them."""
    for order, cuts in stream:
        yield (run + order[0], *order[1:]), cuts


def _signature(tree: Tree, v: int) -> tuple[int, ...]:
    kids = tree.children[v]
    assert kids is not None
    return (tree.start[v], tree.end[v], tree.kind[v], *(tree.start[c] for c in kids))


def _flips(tree: Tree) -> list[bool]:
    """``flips[b]``: some plan reverses the neighbours ``b - 1`` and ``b`` of the reference."""
    flips = [False] * (tree.n + 1)
    start, children, kind = tree.start, tree.children, tree.kind
    for v in tree.preorder:
        value = kind[v] != S
        kids = children[v]
        assert kids is not None
        for c in kids[1:]:
            flips[start[c]] = value
    return flips


def _random_teaching_set(tree: Tree, rng: random.Random) -> list[tuple[str, ...]]:
    """A teaching set of `tree`'s model, relabelled by a random symmetry.

    The demos of :func:`templan.teach.teaching_set`, with the children of
    every u-group renamed by one random permutation (the same in every
    demo) and every r-group turned round in every demo or in none: the
    demos still share exactly the model's groups, so they still teach it,
    but they are other plans than the canonical ones.
    """
    from .orders import _emit
    from .teach import _size, simple_permutation

    size = _size(tree)
    kind, children, parent = tree.kind, tree.children, tree.parent
    orders: list[list[Sequence[int] | None]] = [list(children) for _ in range(3)]
    direction = [1] * len(kind)
    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        k = kind[v]
        if k == R:
            orders[1][v] = kids[::-1]
            p = parent[v]
            if p >= 0 and kind[p] == R:
                direction[v] = -direction[p]
            if direction[v] < 0:
                orders[2][v] = kids[::-1]
        elif k == U:
            if len(kids) == 3:
                orders[1][v] = [kids[0], kids[2], kids[1]]
                orders[2][v] = [kids[1], kids[0], kids[2]]
            else:
                orders[1][v] = [kids[i] for i in simple_permutation(len(kids))]
    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        if kind[v] == U:
            shuffled = list(kids)
            rng.shuffle(shuffled)
            rename = dict(zip(kids, shuffled))
            for order in orders:
                order[v] = [rename[c] for c in order[v]]  # type: ignore[union-attr]
        elif kind[v] == R and rng.random() < 0.5:
            for order in orders:
                order[v] = list(order[v])[::-1]  # type: ignore[arg-type]
    return [_emit(tree, orders[i]) for i in range(size)]


# -- the learner's choices ------------------------------------------------------------------
#: The kinds of the questions of the search (block reversals of the first demo
#: without a domain); the others confirm the model.
_SEARCH_KINDS = frozenset({"reverse", "reorder", "split"})
#: An s-group of k children hides reversible structure with prior chance
#: ``k^2 / (k^2 + _HIDDEN_SCALE)`` (even odds at k = 6).
_HIDDEN_SCALE = 36.0
#: With a domain: do the counts of the session's models share their subtrees' transfers
#: (:class:`templan.domain.counting._SharedCounts`), and the draws of the questions'
#: plans too (:func:`_domain_walk`)?  Off only to measure and test the way before:
#: one model at a time.
_SHARE_COUNTS = True
#: With a domain: how many generalisations of a hidden one to try.
_UNSEEN_LOOK = 30
#: With a domain: how many steps above the model a dissolved group is looked for.
_UNSEEN_DEPTH = 2
#: Rechecks at the end: ruled-out generalisations of the final model whose
#: key (minus the log of their prior, less their fit to the model's group
#: sizes, :func:`_size_fit`) is at most this are asked again.
_RECHECK_KEY = 4.0
#: Rechecks at the end: how many generalisations of one group are weighed at most.
_RECHECK_LOOK = 512


#: A demo is asked for when the answers it is expected to save exceed this share of
#: its cost n.  The saving counted is only the search for each long s-group's hidden
#: reversal; a demo that shows one also shows its blocks' own groups and orders (the
#: "yes" answers and the nested searches that follow), which the count leaves out.
#: Measured (``docs/active.md``): 0.3 to 0.5 alike, 1.0 (the whole cost) costs more.
_DEMO_SHARE = 0.5
#: With a domain: how many of an s-group's cuttings (the likeliest, by key) are
#: weighed to find the share of its prior that the preconditions leave a demo
#: to show (:meth:`TeachingSession._open_share`).
_SHARE_LOOK = 1024
#: The prior chance that the person performs demos by lazy traversal (uniform
#: among the valid next actions at every step, the person of the thesis'
#: Chapter 5) rather than uniformly among the valid plans; see
#: :func:`_lazy_penalty`.  0 orders every s-group's cuttings by the prior alone.
_LAZY_SHARE = 0.5
#: The largest penalty (minus the log of a likelihood ratio) that
#: :func:`_lazy_penalty` gives a cutting; it also bounds how many candidates
#: :func:`_reranked` holds back.
_LAZY_CAP = 6.0
#: How many cuttings of an s-group :func:`_search_profile` looks at; the
#: prior mass past them counts as found right after them (an underestimate).
_PROFILE_CAP = 4096


def _search_profile(k: int) -> tuple[list[float], list[float]]:
    """Prefix sums over the cuttings of a k-child s-group, in key order.

    ``mass[t]``: the prior mass of the first t cuttings; ``rank[t]``: the
    sum of ``i * p_i`` over them (i counted from 1), where ``p_i`` is the
    prior of the i-th cutting, ``exp(-key)`` (the keys of
    :func:`_s_group_candidates` are minus the log of a distribution over
    the cuttings).  At most :data:`_PROFILE_CAP` cuttings.

    The cuttings are not listed: only their keys matter, and the keys
    come in classes, one per run length L and numbers (j, t) of blocks of
    two or more children and of children in them (see :func:`_cuttings`),
    each class holding ``C(t-j-1, j-1) * C(L-t+j, j)`` cuttings at each of
    the ``k - L + 1`` places of the run.  Classes are merged in key order
    as :func:`_s_group_candidates` does, so the sums are the same, in
    O(_PROFILE_CAP + classes used * log k) instead of O(_PROFILE_CAP * k).
    """
    log_z = _log_z(k)
    # heap of (key, L, j, t): per L, its classes cheapest first, as _cuttings pops them
    heap: list[tuple[float, int, int, int]] = []
    for L in range(2, k + 1):
        heap.append((_run_key(L, k) + (L * _C1 + log_z[L]), L, 0, 0))
    heapq.heapify(heap)
    mass = [0.0]
    rank = [0.0]
    i = 0
    while heap and i < _PROFILE_CAP:
        key, L, j, t = heapq.heappop(heap)
        base = L * _C1 + log_z[L]
        run = _run_key(L, k)
        if t == 2 * j and 2 * (j + 1) <= L:
            extra = _DELTA_A * (j + 1) + _DELTA_B * 2 * (j + 1)
            heapq.heappush(heap, (run + (base + extra), L, j + 1, 2 * (j + 1)))
        if j >= 1 and t + 1 <= L:
            extra = _DELTA_A * j + _DELTA_B * (t + 1)
            heapq.heappush(heap, (run + (base + extra), L, j, t + 1))
        if j + L - t < 2:
            continue  # a single block is no cutting
        count = math.comb(L - t + j, j) * (math.comb(t - j - 1, j - 1) if j else 1)
        p = math.exp(-key)
        for _ in range(min(count * (k - L + 1), _PROFILE_CAP - i)):
            i += 1
            mass.append(mass[-1] + p)
            rank.append(rank[-1] + i * p)
    return mass, rank


def _search_profile_by_listing(k: int) -> tuple[list[float], list[float]]:
    """:func:`_search_profile` by listing the cuttings (the reference of the tests)."""
    mass = [0.0]
    rank = [0.0]
    for i, (key, _) in enumerate(_s_group_candidates(0, k), start=1):
        p = math.exp(-key)
        mass.append(mass[-1] + p)
        rank.append(rank[-1] + i * p)
        if i >= _PROFILE_CAP:
            break
    return mass, rank


def _remaining(profile: tuple[list[float], list[float]], taken: int) -> tuple[float, float]:
    """(prior mass left after `taken` cuttings, expected questions to the right one given it).

    Past the profile's last cutting nothing is known of the order of the
    rest, so the questions still to ask are taken to be about as many as
    those asked so far (not one: a search that got that far would never
    weigh a demo again, and a reversal of several long blocks can take a
    hundred thousand questions to reach).
    """
    mass, rank = profile
    last = len(mass) - 1
    if taken >= last and last > 0:
        return max(1e-12, 1.0 - mass[last]), float(taken)
    t = min(taken, last)
    rest = max(1e-12, 1.0 - mass[t])
    tail = max(0.0, 1.0 - mass[last])  # past the cap: counted at the cap
    weighted = (rank[last] - rank[t]) - taken * (mass[last] - mass[t])
    weighted += tail * max(1, last + 1 - taken)
    return rest, max(1.0, weighted / rest)


def _hidden(k: int, k_demos: int, share: float = 1.0) -> float:
    """Chance that an s-group of k children, kept by k_demos demos, hides a reversal.

    Prior ``k^2 / (k^2 + _HIDDEN_SCALE)``, times `share` (with a domain:
    the share of the prior of its cuttings that the preconditions leave a
    plan, :meth:`TeachingSession._open_share`; a reversal they hide is no
    demo's to show); a demo shows a hidden reversal with an unknown chance,
    uniform on (0, 1), so all of K demos miss it with chance 1 / K.
    """
    prior = share * k * k / (k * k + _HIDDEN_SCALE)
    return prior / k_demos / (prior / k_demos + 1 - prior)


def _first_counts(tree: Tree) -> list[int]:
    """How many actions each node of `tree` may start with, in the plans the tree accepts.

    A leaf 1; an s-group its first child's; an r-group its first child's and
    its last child's (it may run backwards); a u-group the sum over its
    children.  O(nodes), children before parents (no recursion).

    >>> from templan import parse
    >>> model = parse("<[a b c] {d <e f>} g>")
    >>> counts = _first_counts(model._tree)
    >>> [counts[c] for c in model._tree.children[model._tree.root]]
    [3, 2, 1]
    """
    kind, children = tree.kind, tree.children
    counts = [1] * len(kind)
    for v in reversed(tree.preorder):
        kids = children[v]
        assert kids is not None
        if kind[v] == S:
            counts[v] = counts[kids[0]]
        elif kind[v] == R:
            counts[v] = counts[kids[0]] + counts[kids[-1]]
        else:
            counts[v] = sum(counts[c] for c in kids)
    return counts


def _lazy_penalty(firsts: Sequence[int], k_demos: int) -> Callable[[_Candidate], float] | None:
    """How much less likely K demos make each cutting of an s-group, or None if all alike.

    The s-group's children start with ``firsts[i]`` actions each
    (:func:`_first_counts`).  If a run of them is really an r-group of blocks
    ``B1 .. Bm``, a person who performs demos by lazy traversal starts it
    forwards with chance ``p = f(B1) / (f(B1) + f(Bm))`` (the actions that may
    start ``B1``, against those that may start ``Bm``: a block of several
    children is an s-group, started by its first child), and a person who
    draws plans uniformly with chance 1/2.  Every one of the K demos ran the
    group forwards (it is an s-group of the model), so the cutting's
    likelihood is ``w(p) = (1 - L) 2^-K + L p^K`` with ``L = _LAZY_SHARE``.
    The penalty is ``log w(p_max) - log w(p)`` (at most ``_LAZY_CAP``), 0 for
    the likeliest cuttings: an r-group that lazy demos start at its wide end
    stays hidden most often, and its cuttings come first among equals.
    None when every child starts with as many actions (all cuttings alike).

    >>> pen = _lazy_penalty([3, 1, 1], 3)
    >>> pen(("A", 0, 0, 2, (1, 2))), round(pen(("A", 0, 1, 2, (1,))), 3)   # [abc]|d|e; d|e
    (0.0, 0.783)
    """
    low, high = min(firsts), max(firsts)
    if low == high or _LAZY_SHARE <= 0:
        return None
    lazy, k = _LAZY_SHARE, k_demos

    def log_w(p: float) -> float:
        return math.log((1 - lazy) * 0.5**k + lazy * p**k)

    top = log_w(high / (high + low))

    def penalty(cand: _Candidate) -> float:
        _, _, a, _, cuts = cand
        first, last = firsts[a], firsts[a + cuts[-1]]
        return min(_LAZY_CAP, top - log_w(first / (first + last)))

    return penalty


def _reranked(
    items: Iterator[tuple[float, _Candidate]], penalty: Callable[[_Candidate], float]
) -> Iterator[tuple[float, _Candidate]]:
    """`items` (by key) again, by key plus ``penalty(candidate)`` (>= 0), ties in their order.

    A candidate is held back until the next key of `items` is above its own
    key plus penalty, so at most those within ``_LAZY_CAP`` of the head wait.

    >>> items = iter([(1.0, "x"), (2.0, "y"), (2.5, "z")])
    >>> list(_reranked(items, {"x": 2.0, "y": 0.0, "z": 0.0}.get))
    [(2.0, 'y'), (2.5, 'z'), (3.0, 'x')]
    """
    held: list[tuple[float, int, _Candidate]] = []
    order = 0
    head = next(items, None)
    while head is not None or held:
        while head is not None and (not held or head[0] <= held[0][0]):
            key, cand = head
            heapq.heappush(held, (key + penalty(cand), order, cand))
            order += 1
            head = next(items, None)
        key, _, cand = heapq.heappop(held)
        yield key, cand


class _SizeFit:
    """How well a generalisation fits the sizes of the model's groups (see :func:`_size_fit`)."""

    __slots__ = ("counts", "groups", "smooth")

    def __init__(self, counts: dict[tuple[int, int], int], groups: dict[int, int], smooth: float):
        self.counts = counts  # (kind, number of children) -> groups of the model
        self.groups = groups  # kind -> groups of the model
        self.smooth = smooth

    def log(self, kind: int, k: int) -> float:
        """Log of the share of the groups of `kind` with `k` children (smoothed)."""
        c = self.counts.get((kind, k), 0)
        return math.log(c + self.smooth) - math.log(self.groups.get(kind, 0) + 1)

    def most(self, kind: int, k: int) -> float:
        """An upper bound of :meth:`gain` for a group of `kind` with `k` children."""
        return max(0.0, -self.log(kind, k))

    def gain(self, kind: int, k: int, L: int, cuts: tuple[int, ...]) -> float:
        """Log-odds gain of cutting the run of `L` of the `k` children at `cuts` (0 if none).

        `kind` is the group's: an s-group's run becomes an r-group of its
        blocks (what is left of the group stays an s-group, a block of
        several children becomes one); an r-group's run (cut into single
        children) becomes an r-group inside it.
        """
        edges = (0, *cuts, L)
        sizes = [y - x for x, y in zip(edges, edges[1:])]
        out = self.log(R, len(sizes)) - self.log(kind, k)
        if k > L:
            out += self.log(kind, k - L + 1)
        for size in sizes:
            if size >= 2:
                out += self.log(S, size)
        return max(0.0, out)


def _size_fit(tree: Tree) -> _SizeFit:
    """The shares of the model's groups by kind and number of children, to weigh rechecks.

    A generalisation replaces a group of k children by groups of other
    sizes (an r-group of the blocks, what is left of an s-group, each
    block of several children an s-group); its gain is the log of the
    product of the shares of the new groups' sizes (among the model's
    groups of their kind) over the share of the group's, when positive;
    each share is the count plus ``1 / n`` over the groups of the kind
    plus one.  In a model whose groups all have two children, an s-group
    of three or four cut into two-child groups gains about the log of the
    number of s-groups; where sizes vary, few gain anything.  O(groups).

    Examples
    --------
    >>> from templan import parse
    >>> fit = _size_fit(parse("<a {b <c {d <e f g>}>}>")._require())
    >>> round(fit.gain(S, 3, 3, (1, 2)), 2)  # <e f g> as {e f g}: no r-group has three
    0.0
    >>> round(fit.gain(S, 3, 2, (1,)), 2)  # as <{e f} g>: two-child groups like the rest
    0.29
    """
    counts: dict[tuple[int, int], int] = {}
    groups: dict[int, int] = {}
    for v in tree.preorder:
        kids = tree.children[v]
        assert kids is not None
        kind = tree.kind[v]
        counts[(kind, len(kids))] = counts.get((kind, len(kids)), 0) + 1
        groups[kind] = groups.get(kind, 0) + 1
    return _SizeFit(counts, groups, 1.0 / max(2, tree.n))


class TeachingSession:
    """Teach a task by demos and yes/no questions about whole plans.

    The session starts from one demo (or a model) and proposes, one at a
    time, a plan that the current model rejects but that a slightly more
    general model would accept.  Answer whether the plan is a valid way to
    do the task: a valid plan becomes a demo, an invalid one is remembered
    so that nothing it rules out is asked again.  With
    ``ask_for_demos=True`` the session may instead ask the teacher to
    perform the task once more (a :class:`DemoRequest`, answered with
    :meth:`add_demo`), when that is likely to save more questions than the
    demo costs.  When no generalisation is left, the session confirms its
    model (``verify=True``): it asks about a few plans the model accepts
    and rechecks the simplest generalisations it ruled out, so that one
    wrong answer is caught; a contradiction is resolved by one more
    question and the wrong answer is revised (:attr:`conflicts`).  When
    :attr:`done`, the model is exactly the task (given truthful answers, or
    one wrong answer that the checks caught).

    Parameters
    ----------
    first_demo : sequence of str or TEM
        The first demonstration, every action once; or a model to start
        from (for instance one learned from several demos).  A model is
        copied, not changed.
    domain : Domain, optional
        Action preconditions (:func:`templan.load_domain`).  Every plan the
        session proposes is then valid under them, and a generalisation
        they leave no valid plan for is never asked about: the
        preconditions already decide that order.  The domain's actions must
        be the session's.
    ask_for_demos : bool
        Let the session ask for demonstrations (cost: n actions each) as
        well as questions (cost 1 each).  Default False: questions only.
    verify : bool
        Confirm the model before ending (a few more questions; default
        True).

    Raises
    ------
    DemoError
        If `first_demo` is a bare string, empty, or repeats an action, or
        breaks the domain's preconditions.
    TemplanError
        If `first_demo` is an empty model.
    DomainError
        If the domain's actions are not the session's.
    TypeError
        If `domain` is not a :class:`~templan.Domain` (a name such as
        ``"tea"``: load it with :func:`templan.load_domain`).

    See Also
    --------
    interactive : the same on a terminal, answers typed or piped.

    Notes
    -----
    Correctness and the worst case (:func:`question_bound`) are proved in
    ``docs/active.md``.  Each question costs O(n * depth): its plan and
    words, plus O(1) look-ups of the earlier invalid plans that could rule
    it out; a valid answer costs one O(n) learning step and an update of
    those look-ups.  With a domain each question also costs the domain
    work of finding a valid plan for it.  No recursion: a 100,000-action
    demo is fine.

    Examples
    --------
    >>> from templan import parse
    >>> from templan.active import TeachingSession
    >>> task = parse("<{a b} c>")              # the teacher's hidden task
    >>> session = TeachingSession(["a", "b", "c"])
    >>> while not session.done:
    ...     question = session.propose()
    ...     print(question.kind, " ".join(question.plan), task.accepts(question.plan))
    ...     _ = session.answer(task.accepts(question.plan))
    reverse c b a False
    reorder b a c True
    confirm b a c True
    recheck c a b False
    >>> print(session.model)
    <{a b} c>
    >>> session.model == task, session.questions_asked, session.cost
    (True, 4, 7)
    """

    def __init__(
        self,
        first_demo: Sequence[str] | TEM,
        *,
        domain: Domain | None = None,
        ask_for_demos: bool = False,
        verify: bool = True,
    ):
        from .learn import learn
        from .model import TEM

        if isinstance(first_demo, TEM):
            first_demo._require()
            model = first_demo.copy()
            shown: list[tuple[str, ...]] = []
        else:
            model = learn([first_demo])
            shown = [tuple(first_demo)]
        self._first = shown[0] if shown else None
        tree = model._require()
        if domain is not None:
            _check_domain(domain, tree, shown)
        self._domain = domain
        self._domains: dict[str, Domain] = {}
        self._counts: dict[str, int] = {}
        # Transfers of subtrees, shared by the counts of every model of the session.
        self._shared_counts: _SharedCounts | None = None
        self._model_count: tuple[Tree | None, int] = (None, 0)  # the current model's count
        if domain is not None and _SHARE_COUNTS:
            from .domain.counting import _SharedCounts

            self._shared_counts = _SharedCounts()
        self._needs: list[int] | None = None
        self._orders: _Orders | None = None
        self._hidden_of: dict[tuple[Any, ...], bool] = {}
        # Forced pairs of an s-group's children, per group signature and per node.
        self._pairs: dict[tuple[int, ...], _ForcedPairs] = {}
        self._pairs_by_node: tuple[Tree | None, dict[int, _ForcedPairs]] = (None, {})
        # Relaxed reachability of facts for s-groups' cuttings (per group signature).
        self._fact_masks: _FactMasks | None = None
        self._fact_blocks: dict[tuple[int, ...], _FactBlocks] = {}
        self._hidden_cands: list[tuple[tuple[int, ...], _Candidate]] = []
        self._further: tuple[Tree | None, set[str]] = (None, set())
        self._prefixes: dict[tuple[int, int, int], list[tuple[float, _Candidate]]] = {}
        self.ask_for_demos = bool(ask_for_demos)
        self._verify = bool(verify)
        self._start_model = model.copy()
        self._start: Tree = tree
        self._n = tree.n
        self._shown = shown  # demos performed by the teacher, in order
        self._facts: list[_Fact] = []
        self._history: list[tuple[Question, bool]] = []
        self._conflicts: list[Conflict] = []
        self._demo_requests = 0
        self._rng = random.Random(0x7E4C)
        self._pending: Question | DemoRequest | None = None
        self._pending_witness: _Witness | None = None
        self._pending_check: tuple[Any, ...] | None = None
        self._checks: list[tuple[Any, ...]] | None = None  # verification steps to ask
        self._verified = False
        self._stuck = False
        self._revised: list[_Fact] = []
        self._profiles: dict[int, tuple[list[float], list[float]]] = {}
        self._shares: dict[tuple[int, ...], float] = {}  # per s-group: _open_share
        self._rebuild()

    # -- state ---------------------------------------------------------------
    @property
    def model(self) -> TEM:
        """The model learned so far (a copy; changing it does not change the session)."""
        return self._model.copy()

    @property
    def done(self) -> bool:
        """True when nothing is left to ask: the model is the task.

        Finding out may search for the next question (which :meth:`propose`
        then returns at once).
        """
        return self._next() is None

    @property
    def questions_asked(self) -> int:
        """Number of questions answered so far."""
        return len(self._history)

    @property
    def demos_shown(self) -> int:
        """Number of demos the teacher performed (the first one included)."""
        return len(self._shown)

    @property
    def cost(self) -> int:
        """What the session cost the teacher: n per demo performed, 1 per answer."""
        return self._n * len(self._shown) + len(self._history)

    @property
    def history(self) -> tuple[tuple[Question, bool], ...]:
        """Every answered question with its answer (as revised), in order."""
        return tuple(self._history)

    @property
    def conflicts(self) -> tuple[Conflict, ...]:
        """Every contradiction between answers found so far, and how it was settled."""
        return tuple(self._conflicts)

    @property
    def demos(self) -> tuple[tuple[str, ...], ...]:
        """The plans the model was learned from: the first demo, then valid answers and demos.

        Empty for the first demo when the session started from a model.
        """
        first = [] if self._first is None else [self._first]
        return tuple(first + [f.plan for f in self._facts if f.valid])

    @property
    def rejected(self) -> tuple[tuple[str, ...], ...]:
        """Every plan answered invalid (as revised), in order."""
        return tuple(f.plan for f in self._facts if not f.valid)

    def __repr__(self) -> str:
        valid = sum(1 for _, ok in self._history if ok)
        text = self._model.notation()
        if len(text) > 50:
            text = text[:47] + "..."
        return f"<TeachingSession {len(self._history)} answers ({valid} valid): {text}>"

    # -- questions ---------------------------------------------------------------
    def propose(self) -> Question | DemoRequest | None:
        """The next question (or demo request), or ``None`` when :attr:`done`.

        Asking again before answering returns the same one.  Questions test
        the simplest open generalisation first: dissolving a group into its
        parent, then short runs of children in few or simple blocks, a
        whole group before parts of it; then the model is confirmed.

        Returns
        -------
        Question, DemoRequest or None

        Examples
        --------
        >>> from templan.active import TeachingSession
        >>> session = TeachingSession(["a", "b"])
        >>> print(session.propose())
        Can <a b> also be done backwards (b a)?
          plan: b a
        """
        return self._next()

    def answer(self, valid: bool) -> bool:
        """Answer the last proposed question: is its plan valid?

        Parameters
        ----------
        valid : bool
            True if the plan is a valid way to do the task.

        Returns
        -------
        bool
            True if the model changed.

        Raises
        ------
        TemplanError
            If there is no open question (call :meth:`propose` first, or
            the session is done), or the open request is for a demo (answer
            it with :meth:`add_demo`).
        TypeError
            If `valid` is not a bool.

        Notes
        -----
        O(n) for a valid answer (one learning step); O(n) for an invalid
        one (it is indexed for the questions to come).
        """
        if valid is not True and valid is not False:
            raise TypeError(f"answer(valid) takes True or False, not {type(valid).__name__}")
        if self._pending is None:
            raise TemplanError("no open question: call propose() first")
        if isinstance(self._pending, DemoRequest):
            raise TemplanError("the session asked for a demo: answer it with add_demo(plan)")
        question = self._pending
        check = self._pending_check
        self._pending = None
        self._pending_witness = None
        self._pending_check = None
        self._history.append((question, valid))
        fact = _Fact(question.plan, valid, question.number, question)
        self._facts.append(fact)
        self._asked.add(question.plan)
        if check is not None:
            if not valid:
                self._index.add(question.plan, self._tree, self._flip)
                self._asked.add(question.plan)
            return self._checked(fact, check)
        if valid:
            changed = not self._model.accepts(question.plan)
            if changed:
                self._grow(question.plan)
            return changed
        self._reject(question.plan, question.kind == "split")
        return False

    def add_demo(self, demo: Sequence[str]) -> bool:
        """Learn from a demo the teacher performed (asked for, or not).

        Parameters
        ----------
        demo : sequence of str
            A valid way to do the task, every action once.

        Returns
        -------
        bool
            True if the model changed.

        Raises
        ------
        DemoError
            If `demo` is not a permutation of the actions (the message gives
            the position and the action), breaks the domain's
            preconditions, or, when the session did not ask for it, would
            make valid a plan answered invalid before (the message names
            that answer; :meth:`revise` changes it).  The session is then
            unchanged.  A demo the session asked for is trusted instead:
            the answers it contradicts are revised (see :attr:`conflicts`).
        """
        from .learn import check_sequence

        seq: tuple[str, ...] = tuple(check_sequence(demo, len(self._shown)))  # type: ignore[arg-type]
        trial = self._model.copy()
        changed = trial.add(seq)
        if self._domain is not None:
            verdict = self._under(trial).validate(seq)  # the preconditions (trial accepts seq)
            if not verdict:
                raise DemoError(
                    f"the demo breaks the domain's preconditions: {verdict.problems[0]}",
                    demo=len(self._shown),
                )
        # The model accepts no plan answered invalid, so only a demo that changes it can.
        contradicted = (
            [f for f in self._facts if not f.valid and trial.accepts(f.plan)] if changed else []
        )
        requested = isinstance(self._pending, DemoRequest)
        if contradicted and not requested:
            f = contradicted[0]
            raise DemoError(
                "this demo contradicts an earlier answer: with it, the plan "
                f"{' '.join(f.plan)!r} answered invalid (question {f.number}) would be valid;"
                f" if that answer was wrong, revise it: session.revise({f.number}, True)",
                demo=len(self._shown),
            )
        if requested:
            self._pending = None
        self._shown.append(seq)
        self._facts.append(_Fact(seq, True, 0, None))
        if contradicted:
            for f in contradicted:
                c = Conflict(
                    f.number,
                    0,
                    f"the demo shows that {' '.join(f.plan)!r} (question {f.number}) is valid",
                )
                c.resolution = "revised"
                self._conflicts.append(c)
                f.valid = True
                self._set_history(f)
            self._rebuild()
            return True
        if changed:
            self._grow(seq, learned=trial)
        return changed

    def revise(self, number: int, valid: bool) -> None:
        """Change the answer to question `number`; the model is rebuilt from all answers.

        Parameters
        ----------
        number : int
            The question's number (:attr:`Question.number`).
        valid : bool
            The right answer.

        Raises
        ------
        TemplanError
            If no answered question has that number, or the answers then
            contradict each other (nothing is changed).
        TypeError
            If `valid` is not a bool.
        """
        if valid is not True and valid is not False:
            raise TypeError(f"revise(number, valid) takes True or False, not {valid!r}")
        facts = [f for f in self._facts if f.number == number and number > 0]
        if not facts:
            raise TemplanError(f"no answered question has number {number}")
        fact = facts[0]
        if fact.valid == valid:
            return
        fact.valid = valid
        try:
            self._rebuild()  # raises before it changes anything
        except TemplanError:
            fact.valid = not valid
            raise
        self._set_history(fact)

    # -- machinery -------------------------------------------------------------------
    def _set_history(self, fact: _Fact) -> None:
        for i, (q, _) in enumerate(self._history):
            if q.number == fact.number:
                self._history[i] = (q, fact.valid)

    def _rebuild(self) -> None:
        """State from scratch: the model of every valid fact, the index of the invalid ones."""
        model = self._start_model.copy()
        for f in self._facts:
            if f.valid:
                model.add(f.plan)
        tree = model._require()
        for f in self._facts:  # validate before changing anything
            if not f.valid and model.accepts(f.plan):
                raise TemplanError(
                    f"the answers contradict each other: the plan of question {f.number}"
                    " is answered invalid but follows from the valid ones"
                )
        self._model = model
        self._tree = tree
        self._flip = _flips(tree)
        self._index = _Index()
        for f in self._facts:
            if not f.valid:
                search = f.question is not None and f.question.kind in _SEARCH_KINDS
                self._index.add(f.plan, tree, self._flip, search and self._domain is None)
        self._asked = {f.plan for f in self._facts}
        # A "split" answered invalid shows that its group is a group of the task,
        # but only if the model was inside the task then: not after a "yes"
        # that has since been revised.
        self._confirmed: set[tuple[int, int]] = set()
        for f in self._facts:
            if f.answered and not f.valid:
                break
            if not f.valid and f.question is not None and f.question.kind == "split":
                self._confirmed.add(self._split_group(f))
        self._streams: dict[tuple[int, ...], _Stream] = {}
        self._refresh()
        self._pending = None
        self._pending_witness = None
        self._pending_check = None
        self._checks = None
        self._verified = False

    def _split_group(self, fact: _Fact) -> tuple[int, int]:
        q = fact.question
        assert q is not None
        assert q._region is not None
        return q._region

    def _grow(self, plan: tuple[str, ...], learned: TEM | None = None) -> None:
        old = self._flip
        before = self._tree
        if learned is None:
            self._model.add(plan)
        else:
            self._model = learned
        tree = self._model._require()
        self._tree = tree
        self._flip = _flips(tree)
        kept = {_signature(tree, v) for v in tree.preorder}
        changed = {
            (before.start[v], before.end[v])
            for v in before.preorder
            if _signature(before, v) not in kept
        }
        self._index.model_changed(tree, old, self._flip, changed)
        self._refresh()
        self._pending = None
        self._pending_witness = None
        self._pending_check = None
        self._checks = None
        self._verified = False

    def _reject(self, plan: tuple[str, ...], split: bool) -> None:
        self._index.add(plan, self._tree, self._flip, self._domain is None)
        self._asked.add(plan)
        if split and self._last_region is not None:
            self._confirmed.add(self._last_region)

    def _refresh(self) -> None:
        """Streams for the groups of the current tree: kept where a group is unchanged."""
        tree = self._tree
        streams: dict[tuple[int, ...], _Stream] = {}
        node_of: dict[tuple[int, ...], int] = {}
        heap: list[tuple[float, int, tuple[int, ...]]] = []
        offsets = self._node_offsets()
        for v in tree.preorder:
            sig = _signature(tree, v)
            node_of[sig] = v
            stream = self._streams.get(sig)
            if stream is None:
                stream = self._new_stream(v)
            streams[sig] = stream
            if stream.head is not None:
                heap.append((stream.head[0] + offsets[v], v, sig))
        merges = []
        parent = tree.parent
        for v in tree.preorder:
            p = parent[v]
            if p >= 0 and _full(tree, v) and _full(tree, p):
                merges.append(v)
        self._again = self._carried(streams, node_of)
        self._streams = streams
        self._node_of = node_of
        self._offset = {sig: offsets[v] for sig, v in node_of.items()}
        heapq.heapify(heap)
        self._heap = heap
        self._merges = merges
        self._last_region: tuple[int, int] | None = None
        self._unseen: list[TEM | tuple[str, ...] | _Deeper] = []  # hidden covers (or plans)
        self._from: _Stream | None = None  # the stream of the last candidate popped

    def _new_stream(self, v: int) -> _Stream:
        """The candidates of group `v`, simplest first.

        With a domain whose forced pairs of an s-group's children are all
        forward, only the cuttings that separate none
        (:func:`_allowed_candidates`, the same order): the others are
        surely hidden and need no last step (Theorem 4) unless they are
        two-block cuttings that a model above may dissolve, which it lists
        in their place for :meth:`_hide_cutting`.  Without a domain, an
        s-group's cuttings come by key plus :func:`_lazy_penalty` (how much
        less likely the demos seen make each), with K the demos seen when
        the stream is made.
        """
        tree = self._tree
        k = len(tree.children[v])  # type: ignore[arg-type]
        if self._domain is not None and tree.kind[v] == S:
            pairs = self._pairs_of(v)
            if pairs.forward:
                kids = tree.children[v]
                assert kids is not None
                inner = [tree.kind[c] != LEAF for c in kids]
                whole = tree.parent[v] >= 0
                return _Stream(S, k, _allowed_candidates(k, pairs, inner, whole))
        if tree.kind[v] == S and self._domain is None:
            kids = tree.children[v]
            assert kids is not None
            counts = self._first_counts()
            penalty = _lazy_penalty([counts[c] for c in kids], self._k_demos())
            if penalty is not None:
                return _Stream(S, k, _reranked(_s_group_candidates(0, k), penalty))
        return _Stream(tree.kind[v], k)

    def _first_counts(self) -> list[int]:
        """:func:`_first_counts` of the current tree, made once per tree."""
        tree = self._tree
        counts = tree.cache.get("first_counts")
        if counts is None:
            counts = tree.cache["first_counts"] = _first_counts(tree)
        return counts  # type: ignore[return-value]

    def _k_demos(self) -> int:
        """Demos seen: performed in the session, or those of the model it started from."""
        k_demos = len(self._shown) + (self._start_model.n_demos if self._first is None else 0)
        return max(1, k_demos)

    def _node_offsets(self) -> list[float]:
        """Minus the log of the chance that each group hides a generalisation.

        An s-group of k children: :meth:`_hidden`.  An r-group: a nested
        r-group of some of its children (prior 0.3) that K demos never
        turned round relative to it, with the same uniform reveal chance.
        """
        tree = self._tree
        k_demos = self._k_demos()
        out = [0.0] * len(tree.kind)
        nested = 0.3 / k_demos / (0.3 / k_demos + 0.7)
        for v in tree.preorder:
            kids = tree.children[v]
            assert kids is not None
            if tree.kind[v] == S:
                out[v] = -math.log(_hidden(len(kids), k_demos))
            elif tree.kind[v] == R:
                out[v] = -math.log(nested)
        return out

    def _next_candidate(self) -> tuple[float, _Candidate] | None:
        self._from = None
        if self._again:  # hidden by the preconditions before the model grew: look again
            return self._again.pop(0)
        while self._merges:
            v = self._merges.pop(0)
            return _MERGE_KEY, ("C", v, 0, 0, ())
        heap = self._heap
        while heap:
            key, v, sig = heapq.heappop(heap)
            stream = self._from = self._streams[sig]
            item = stream.pop()
            if stream.head is not None:
                heapq.heappush(heap, (stream.head[0] + self._offset[sig], v, sig))
            if item is None:  # pragma: no cover - heads are pushed only when present
                continue
            _, (typ, _, a, b, cuts) = item
            return key, (typ, v, a, b, cuts)
        return None

    def _next(self) -> Question | DemoRequest | None:
        if self._pending is not None:
            return self._pending
        if self._stuck:
            return None
        if self.ask_for_demos and not self._likely_next() and self._demo_worth_it():
            self._demo_requests += 1
            self._pending = DemoRequest(
                self._demo_requests,
                self._n,
                "Please show the task once more, in any valid order"
                " (a different order from the earlier demos teaches the most).",
            )
            return self._pending
        while True:
            found = self._next_candidate()
            if found is None:
                break
            key, cand = found
            if cand[0] == "A" and self._domain is not None and self._surely_hidden(cand):
                self._hide_cutting(cand)  # before its witness and plan are made
                continue
            witness = _witness(self._tree, self._start, cand)
            if cand[0] == "C" and witness.region in self._confirmed:
                continue
            plan = self._open_plan(witness)
            if plan is None:
                continue
            question = _question(self._tree, witness, len(self._history) + 1)
            if plan != question.plan:
                question = _reworded(question, plan)
            question._region = witness.region
            question._key = key
            if self._from is not None:
                self._from.asked += 1
            self._last_region = witness.region if cand[0] == "C" else None
            self._pending = question
            self._pending_witness = witness
            return question
        while self._unseen:
            unseen = self._next_unseen(self._unseen.pop(0))
            if unseen is not None:
                return unseen
        if not self._verify or self._verified:
            return None
        return self._next_check()

    def _next_unseen(self, cover: TEM | tuple[str, ...] | _Deeper) -> Question | None:
        """A question one step above a generalisation the preconditions hide.

        `cover` adds no plan the domain allows, so asking about it is
        pointless; but a generalisation of it may add some (``<a {b c}>``
        with ``c`` only after ``b`` hides ``{b c}``, yet ``[a b c]`` shows
        ``c a b``).  The first :data:`_UNSEEN_LOOK` generalisations of
        `cover` are tried for a plan that the domain allows, the model
        rejects and no invalid answer rules out.

        Every plan answered invalid in a session with a domain is one the
        domain allows, so none lies in `cover` but not in the model: only
        the covers of `cover` can hold one, and :class:`_CoverView` finds
        them by look-ups.  A generalisation whose every new plan breaks a
        precedence the preconditions force (:func:`_hidden_cover`) adds no
        valid plan and is passed over without counting.  So each one costs
        O(n) and, only when it may have a new valid plan, one learning step
        and a count of its valid plans (kept per model).  The generalisation
        differs from the model in a group or two, and the count shares the
        transfers of every other subtree with the models counted before
        (:meth:`_count`), so it evaluates only the groups on the path from
        the changed ones to the root.

        A generalisation that dissolves a group and adds no valid plan
        either is put aside in turn, and only its own dissolved groups are
        tried, up to :data:`_UNSEEN_DEPTH` steps above the model: in
        robot_kitting, ``{<gear_large...> <base_plate...>}`` beside
        ``[<motor...> <gear_small...> <shaft...>]`` becomes one u-group of
        the five only after the two are made one r-group (hidden: the motor
        needs the base plate) and both are dissolved into it.
        """
        entry = cover
        depth = 1
        if isinstance(cover, _Deeper):
            depth, cover = cover.depth, cover.cover
        elif isinstance(cover, tuple):  # a plan of it: the cover is the model with it
            shown = cover
            cover = self._model.copy()
            cover.add(shown)
        tree = cover._require()
        view: _CoverView | None = None
        need = self._need()
        hidden = self._hidden_of
        pos = self._index.pos
        from .check import accepts_positions

        for cand in _first_candidates(tree, _UNSEEN_LOOK, self._prefixes):
            if cand[0] != "C":
                if depth > 1:
                    continue  # further up, only dissolved groups
                key = (_signature(tree, cand[1]), *cand[:1], *cand[2:])
                surely = hidden.get(key)
                if surely is None:
                    surely = _hidden_cover(tree, cand, need)
                    if not surely and cand[0] == "A":
                        blocks = self._facts_of(cand[1], tree)
                        surely = blocks is not None and blocks.hides(*cand[2:])
                    hidden[key] = surely
                if surely:
                    continue  # no valid plan outside `cover`, so none outside the model
            if view is None:
                view = _CoverView(tree, self._index, self._order_index(), self._flip)
                if view.inside:
                    return None  # an invalid answer lies in it: so in every model above it
            witness = _witness(tree, self._start, cand)
            killers = view.killers(witness)
            if killers:
                continue  # an invalid answer lies in it
            above = cover.copy()
            above.add(tuple(tree.names[i] for i in witness.order(tree.n)))
            if killers is None:
                atree = above._require()
                if any(accepts_positions(atree, pos[i]) for i in view.suspects(witness)):
                    continue
            plan = self._fresh_plan(above, self._model)
            if plan is None:
                if cand[0] == "C" and depth < _UNSEEN_DEPTH:
                    self._look_further(above, depth + 1)
                continue
            base = _question(tree, witness, len(self._history) + 1)
            question = _reworded(base, plan)
            question._region = witness.region
            self._last_region = None
            self._pending = question
            self._pending_witness = witness
            self._unseen.insert(0, entry)  # after a "no", its other generalisations
            return question
        return None

    def _look_further(self, above: TEM, depth: int) -> None:
        """Put `above` aside too, if the domain leaves it no plan of its own (once per model)."""
        try:
            if self._count(above) != self._domain_count():
                return  # it has some: the sampling missed them, or they were asked
        except TemplanError:
            return
        tree, seen = self._further
        if tree is not self._tree:
            seen = set()
            self._further = (self._tree, seen)
        key = above.notation()
        if key not in seen:
            seen.add(key)
            self._unseen.append(_Deeper(above, depth))

    def _open_witnesses(self) -> Iterator[_Witness]:
        """Every open question of the current model, in order (for suggest_demos)."""
        tree = self._tree
        for cand in _candidates(tree):
            witness = _witness(tree, self._start, cand)
            if cand[0] == "C" and witness.region in self._confirmed:
                continue
            if self._open_plan(witness) is not None:
                yield witness

    def _open_plan(self, witness: _Witness) -> tuple[str, ...] | None:
        """The plan to ask for the cover of `witness`, or None if it is ruled out."""
        tree = self._tree
        n = tree.n
        plan = tuple(tree.names[i] for i in witness.order(n))
        if plan in self._asked:
            return None  # answered invalid already (a valid one would be in the model)
        if self._domain is not None and witness.cand[0] != "C":
            return self._open_domain_plan(witness, plan)
        suspects = self._suspects(witness)
        cover: TEM | None = None
        if suspects:
            cover = self._model.copy()
            cover.add(plan)
            rplans = self._index.rplans
            if any(cover.accepts(rplans[i]) for i in suspects):
                return None
        if self._domain is None:
            return plan
        if cover is None:
            cover = self._model.copy()
            cover.add(plan)
        return self._domain_plan(cover, witness)

    def _killers(self, cover: TEM, witness: _Witness | _Candidate) -> list[_Fact]:
        """The invalid answers whose plans lie in `cover` (found through the index)."""
        if not isinstance(witness, _Witness):
            witness = _witness(self._tree, self._start, witness)
        plans = {self._index.rplans[i] for i in self._suspects(witness)}
        return [f for f in self._facts if not f.valid and f.plan in plans and cover.accepts(f.plan)]

    def _suspects(self, witness: _Witness) -> list[int]:
        """The earlier invalid plans that could lie in the cover of `witness` (O(1) look-ups)."""
        tree = self._tree
        typ = witness.cand[0]
        suspects: list[int]
        if typ == "A":
            cuts = frozenset(lo for lo, _ in witness.blocks[1:])
            v = witness.cand[1]
            lo, hi = witness.blocks[0][0], witness.blocks[-1][1]
            inside = tree.start[v] < lo and hi < tree.end[v]
            # Questions without a domain change the reference order inside one
            # run only: a plan in this cover moves exactly the run's ends.
            exact = inside and self._domain is None
            suspects = self._index.with_cuts(cuts, (lo, hi) if exact else None)
        elif typ == "B":
            v = witness.cand[1]
            run = (witness.blocks[0][0], witness.blocks[-1][1])
            suspects = self._index.breaking_run((tree.start[v], tree.end[v]), run)
        else:
            w = witness.cand[1]
            p = tree.parent[w]
            span_w = (tree.start[w], tree.end[w])
            span_p = (tree.start[p], tree.end[p])
            suspects = self._index.breaking(frozenset({span_w})) + self._index.breaking(
                frozenset({span_w, span_p})
            )
        return suspects

    # -- demos ------------------------------------------------------------------------------
    def _likely_next(self) -> bool:
        """Is the next question more likely yes than no (a merge, or a key below log 2)?"""
        if self._merges:
            return True
        heap = self._heap
        return bool(heap) and heap[0][0] < math.log(2.0)

    def _demo_worth_it(self) -> bool:
        """Would a demo save more answers than it costs (n)?

        An s-group of k children may hide a reversal that no demo has shown
        yet (prior and posterior: :func:`_hidden`).  Questions find it by
        trying the group's cuttings in key order: if it hides one, the
        expected number of questions still to ask about the group before
        the right cutting comes up follows from the prior of the cuttings
        (:func:`_search_profile`, given the `taken` cuttings ruled out
        already).  A demo shows a hidden reversal with an unknown chance
        ``rho``, uniform on (0, 1); after K demos that all missed it, the
        next one shows it with chance ``1 / (K + 2)``.  So a demo saves, in
        expectation, the sum over the s-groups of ``P(hidden | taken) *
        1 / (K + 2) * (questions still to ask | hidden)``, and it is asked
        for when that exceeds ``_DEMO_SHARE * n`` (half of n: the sum counts
        only the searches, not the groups and orders inside a reversal that
        the demo also shows).  The questions most likely to be answered
        yes (merges, short runs) come first either way, so a demo is asked
        for only once the likely questions are spent.

        With a domain a demo is a valid plan, so it weighs what one can show
        there: the cuttings still to go count as questions at the rate the
        group's listed cuttings became questions (``asked / taken``: most
        are passed over, hidden or holding a plan answered invalid), and
        the prior is scaled by the share of the group's cutting prior that
        the preconditions do not surely hide (:meth:`_open_share`).
        """
        k_demos = self._k_demos()
        reveal = 1.0 / (k_demos + 2)
        budget = _DEMO_SHARE * self._n
        total = 0.0
        profiles = self._profiles
        domain = self._domain is not None
        for sig, stream in self._streams.items():
            if stream.kind != S or stream.head is None:
                continue
            k = stream.k
            allowed = None
            if domain:
                pairs = self._pairs_of(self._node_of[sig])
                k = pairs.free_span()
                if k < 2:
                    continue  # the preconditions order every pair of neighbours
                allowed = pairs.allowed() if pairs.forward else None
            profile = profiles.get(k)
            if profile is None:
                profile = profiles[k] = _search_profile(k)
            rest, expected = _remaining(profile, stream.taken)
            if domain:
                # cuttings to go -> questions to go: most are passed over unasked
                expected *= (stream.asked + 1) / (stream.taken + 1)
            if allowed is not None:
                expected = min(expected, allowed)  # no more questions are left to save
            prior = _hidden(k, k_demos, self._open_share(self._node_of[sig]) if domain else 1.0)
            posterior = prior * rest / (1.0 - prior + prior * rest)
            total += posterior * reveal * expected
            if total > budget:
                return True
        return False

    def _open_share(self, v: int) -> float:
        """With a domain: the share of s-group `v`'s cutting prior that may have a valid plan.

        The first :data:`_SHARE_LOOK` cuttings by key (the likeliest,
        carrying most of the prior), each weighed by its prior
        ``exp(-key)``; a cutting the preconditions surely hide
        (:meth:`_surely_hidden`: a forced pair, or Theorem 5's facts)
        shows no demo anything, so a reversal there is none a demo can
        teach.  Kept per group signature; O(_SHARE_LOOK * k) once.
        """
        tree = self._tree
        sig = _signature(tree, v)
        share = self._shares.get(sig)
        if share is None:
            k = len(tree.children[v])  # type: ignore[arg-type]
            total = kept = 0.0
            for key, cand in itertools.islice(_s_group_candidates(v, k), _SHARE_LOOK):
                p = math.exp(-key)
                total += p
                if not self._surely_hidden(cand):
                    kept += p
            share = self._shares[sig] = kept / total if total > 0 else 0.0
        return share

    # -- domains ------------------------------------------------------------------------------
    def _carried(
        self, streams: dict[tuple[int, ...], _Stream], node_of: dict[tuple[int, ...], int]
    ) -> list[tuple[float, _Candidate]]:
        """The hidden covers to look at again after the model changed (see :meth:`_refresh`).

        A cover the preconditions left no plan of its own went to
        ``_unseen``, which a new model empties; the stream of its group is
        kept when the group is unchanged, so it would never come again,
        though with the grown model it may now have valid plans (or one
        above it may).  Those candidates are asked about again, first,
        on the group in the new tree.  After a rebuild every stream starts
        over, so nothing is carried.
        """
        hidden, self._hidden_cands = self._hidden_cands, []
        out: list[tuple[float, _Candidate]] = []
        for sig, (typ, _, a, b, cuts) in hidden:
            old = self._streams.get(sig)
            if old is not None and streams.get(sig) is old:
                out.append((0.0, (typ, node_of[sig], a, b, cuts)))
        return out

    def _open_domain_plan(self, witness: _Witness, plan: tuple[str, ...]) -> tuple[str, ...] | None:
        """:meth:`_open_plan` with a domain, for a cover that is not a merge.

        An invalid plan in the cover is found by look-ups, without learning
        the cover (:meth:`_Orders.with_order`: the plans that order the
        group's children as the cover's question does, then those with
        the cover's ``N`` that break no other group).
        """
        tree = self._tree
        cand = witness.cand
        typ, v = cand[0], cand[1]
        # Surely hidden first: then no invalid answer lies in it either (every
        # answer is a valid plan, and every plan of it outside the model breaks
        # a precedence that every valid plan keeps), so the look-ups find none.
        if self._surely_hidden(cand):
            if typ == "A":
                self._hide_cutting(cand, plan)
            else:
                self._hide(plan, witness)  # no valid plan of its own, surely: learnt if needed
            return None
        order = _cand_order(tree, cand)
        index = self._index
        cuts = frozenset(lo for lo, _ in witness.blocks[1:]) if typ == "A" else frozenset()
        from .robust._diagnose import broken_nodes

        non_flip, pos = index.non_flip, index.pos
        for i in self._order_index().with_order(tree, v, order):
            if non_flip[i] == cuts and all(x == v for x in broken_nodes(tree, pos[i])):
                return None  # an invalid answer lies in it
        return self._domain_plan(None, witness, plan)  # the cover is learnt only if need be

    def _surely_hidden(self, cand: _Candidate) -> bool:
        """:func:`_hidden_cover` of `cand` on the current tree, kept per group signature.

        A cutting of an s-group's run is decided from the group's forced
        pairs of children (:class:`_ForcedPairs`, made once per signature):
        O(blocks) per cutting, with nothing kept per cutting (a long
        s-group has millions).  Other candidates are kept per signature.
        """
        tree = self._tree
        typ, v = cand[0], cand[1]
        if typ == "A":
            pairs = self._pairs_of(v)
            if pairs.forward:
                a, b, cuts = cand[2], cand[3], cand[4]
                if pairs.separates(a, b, cuts):
                    return True
                blocks = self._facts_of(v)
                return blocks is not None and blocks.hides(a, b, cuts)
        key = (_signature(tree, v), *cand[:1], *cand[2:])
        surely = self._hidden_of.get(key)
        if surely is None:
            surely = self._hidden_of[key] = _hidden_cover(tree, cand, self._need())
        return surely

    def _pairs_of(self, v: int) -> _ForcedPairs:
        """The :class:`_ForcedPairs` of group `v` of the current tree (kept per signature)."""
        tree = self._tree
        by_node = self._pairs_by_node
        if by_node[0] is not tree:
            by_node = self._pairs_by_node = (tree, {})
        pairs = by_node[1].get(v)
        if pairs is None:
            sig = _signature(tree, v)
            pairs = self._pairs.get(sig)
            if pairs is None:
                pairs = self._pairs[sig] = _ForcedPairs(tree, v, self._need())
            by_node[1][v] = pairs
        return pairs

    def _facts_of(self, v: int, tree: Tree | None = None) -> _FactBlocks | None:
        """The :class:`_FactBlocks` of s-group `v` of `tree` (the current one by default).

        Kept per group signature (reference positions, so shared by every
        model of the session).  None when the domain has no facts.
        """
        masks = self._fact_masks
        if masks is None:
            domain = self._domain
            assert domain is not None
            if not domain.has_state:
                return None
            masks = self._fact_masks = _FactMasks(domain, self._start, self._need())
        if tree is None:
            tree = self._tree
        sig = _signature(tree, v)
        blocks = self._fact_blocks.get(sig)
        if blocks is None:
            blocks = self._fact_blocks[sig] = _FactBlocks(tree, v, masks)
        return blocks

    def _hide_cutting(self, cand: _Candidate, plan: tuple[str, ...] | None = None) -> None:
        """A cutting of an s-group that the preconditions surely hide: put aside if need be.

        Only a cutting into two blocks whose new r-group can be dissolved
        into its parent, or take in a child, in some model above it is
        put aside for the last step (:func:`_cutting_may_open`); no other
        generalisation above a surely hidden cutting has a valid plan that
        no cover of the model has (``docs/active.md``, "Surely hidden
        cuttings"), and those covers are all asked about or ruled out
        before the last step.  A two-block cutting that may become one
        later (its parent or a one-child block may become a u-group while
        the group stays) is remembered for the grown model as before.
        """
        tree = self._tree
        v = cand[1]
        opens = later = True  # a pair against the first demo's order: as before, put aside
        if self._pairs_of(v).forward:
            if len(cand[4]) != 1:
                return
            opens, later = _cutting_may_open(tree, cand)
        if opens:
            if plan is None:
                witness = _witness(tree, self._start, cand)
                plan = tuple(tree.names[i] for i in witness.order(tree.n))
            self._unseen.append(plan)
        if opens or later:
            self._hidden_cands.append((_signature(tree, v), cand))

    def _hide(self, cover: TEM | tuple[str, ...], witness: _Witness) -> None:
        """Put `cover` (or its plan) aside, and remember its candidate for a grown model."""
        self._unseen.append(cover)
        self._hidden_cands.append((_signature(self._tree, witness.cand[1]), witness.cand))

    def _order_index(self) -> _Orders:
        """The session's :class:`_Orders` (made again when the index is rebuilt)."""
        orders = self._orders
        if orders is None or orders.index is not self._index:
            orders = self._orders = _Orders(self._index)
        return orders

    def _domain_plan(
        self, cover: TEM | None, witness: _Witness, shown: tuple[str, ...] | None = None
    ) -> tuple[str, ...] | None:
        """A plan of `cover`, not of the model, valid under the domain; None if none is.

        `shown` is the question's plan of `cover`, if known: a cover put aside
        is then kept as that plan (the model plus it learns `cover` again),
        a tenth or less of the memory of the model when thousands are.  With
        `shown`, `cover` may be None: a cutting or a run of an r-group is
        walked on forced models made from the model's own tree
        (:func:`_forced_of`), and the cover is learnt only if the walk
        draws a plan asked before.
        """
        assert self._domain is not None
        if witness.cand[0] != "C":
            plan = self._forced_walk(witness)
            if plan is not None and plan not in self._asked:
                return plan
            if plan is None:
                if shown is None:
                    assert cover is not None
                    self._hide(cover, witness)
                else:
                    self._hide(shown, witness)
                return None
        if cover is None:
            assert shown is not None
            cover = self._model.copy()
            cover.add(shown)
        mine = self._domain_count()
        try:
            if self._count(cover) == mine:
                # the preconditions leave this generalisation no plan of its own;
                # one above it may have some (see _next_unseen)
                self._unseen.append(cover)
                return None
        except TemplanError:
            pass
        here = self._under(cover)
        try:
            plan = self._draw_outside(here, self._model)
        except TemplanError:
            return None
        if plan is not None:
            return plan
        for plan in here.plans(limit=100_000):
            if not self._model.accepts(plan) and plan not in self._asked:
                return plan
        return None

    def _forced_walk(self, witness: _Witness) -> tuple[str, ...] | None:
        """A valid plan of `witness`'s cover that the model rejects, uniform among them, or None.

        Drawn from the models of :func:`_forced_of` (made from the model's own
        tree, without learning the cover); of two, one
        is chosen with weight its number of valid plans.
        """
        domain = self._domain
        assert domain is not None
        rng = self._rng
        models = _forced_of(self._tree, witness.cand)
        if len(models) > 1:
            try:
                weights = [self._count(m) for m in models]
            except TemplanError:
                weights = [1] * len(models)
            total = sum(weights)
            if total == 0:
                return None
            pick = rng.randrange(total)
            i = 0
            while pick >= weights[i]:
                pick -= weights[i]
                i += 1
            models = [models[i]] + [m for j, m in enumerate(models) if j != i and weights[j]]
        for model in models:
            plan = _domain_walk(domain, model, rng, self._shared_counts)
            if plan is not None:
                return plan
        return None

    def _need(self) -> list[int]:
        """The precedences every valid plan keeps (:func:`_precedences`), made once."""
        need = self._needs
        if need is None:
            assert self._domain is not None
            need = self._needs = _precedences(self._domain, self._start)
        return need

    def _domain_count(self) -> int:
        """The current model's valid plans under the domain."""
        return self._count(self._model)

    def _count(self, model: TEM) -> int:
        """`model`'s valid plans under the domain, kept per model for the whole session.

        With the shared transfers (:data:`_SHARE_COUNTS`), counted from the
        domain's compiled preconditions over `model`'s tree, so only the
        groups no model counted before are evaluated
        (:func:`templan.domain.counting.count_tree`).
        """
        tree = model._require()
        if model is self._model and self._model_count[0] is tree:
            return self._model_count[1]
        key = model.notation()
        counts = self._counts
        count = counts.get(key)
        if count is None:
            shared = self._shared_counts
            if shared is not None:
                from .domain.counting import count_tree

                assert self._domain is not None
                count = count_tree(self._domain._engine(), tree, shared)
            else:
                count = self._under(model, key).count()
            counts[key] = count
        if model is self._model:
            self._model_count = (tree, count)
        return count

    def _under(self, model: TEM, key: str | None = None) -> Domain:
        """The session's preconditions over `model` (kept per model: counts are memoised).

        The last 256 models used are kept (`key` is `model`'s notation).
        """
        assert self._domain is not None
        if key is None:
            key = model.notation()
        cache = self._domains
        here = cache.pop(key, None)
        if here is None:
            if len(cache) >= 256:
                del cache[next(iter(cache))]  # the least recently used
            here = _with_model(self._domain, model)
            here._engine().shared_counts = self._shared_counts
        cache[key] = here  # (re)inserted last: the most recent
        return here

    # -- verification -----------------------------------------------------------------------
    def _next_check(self) -> Question | None:
        """The next verification question, building the list when the search is over."""
        if self._checks is None:
            self._checks = self._plan_checks()
        while self._checks:
            step = self._checks.pop(0)
            self._pending_check = None
            question = self._check_question(step)
            if question is None:
                continue
            self._pending = question
            if self._pending_check is None:
                self._pending_check = step
            return question
        self._verified = True
        return None

    def _plan_checks(self) -> list[tuple[Any, ...]]:
        steps: list[tuple[Any, ...]] = []
        for plan in self._confirm_plans():
            steps.append(("confirm", plan))
        for cand in self._recheck_candidates():
            steps.append(("recheck", cand))
        return steps

    def _confirm_plans(self) -> list[tuple[str, ...]]:
        """Plans of the model that together teach it (fresh ones when possible)."""
        tree = self._tree
        if tree.n < 2:
            return []
        if self._domain is not None:
            here = self._under(self._model)
            out: list[tuple[str, ...]] = []
            for _ in range(8):
                try:
                    plan = here.sample(self._rng)
                except TemplanError:
                    break
                if plan not in self._asked and plan not in out:
                    out.append(plan)
                if len(out) == 2:
                    break
            return out
        best: list[tuple[str, ...]] = []
        score = -1
        known = set(self._shown)
        for _ in range(8):
            plans = [p for p in _random_teaching_set(tree, self._rng) if p not in known]
            fresh = sum(p not in self._asked for p in plans)
            if fresh == len(plans):
                return plans
            if fresh > score:  # else the freshest: a plan answered "valid" is asked again
                best, score = plans, fresh
        return best

    def _recheck_candidates(self) -> list[_Candidate]:
        """The likeliest generalisations of the model (all ruled out by now).

        A wrong "no" leaves the session at a model strictly inside the
        task, so it lies in a generalisation (cover) of the final model,
        the only "no" there.  Asked again: dissolving a group into its
        parent first, then every generalisation whose key, less its fit
        to the sizes of the model's groups (:func:`_size_fit`), is at most
        :data:`_RECHECK_KEY`.  The key alone ranks most of the valid answers
        of a session among them; the fit adds those that make the model
        more like the rest of it, such as a three- or four-child s-group
        cut into two-child groups in a model whose groups all have two
        children (a group the key ranks too low to ask again).
        """
        tree = self._tree
        offsets = self._node_offsets()
        fit = _size_fit(tree)
        out: list[_Candidate] = []
        for v in tree.preorder:
            p = tree.parent[v]
            if p >= 0 and _full(tree, v) and _full(tree, p):
                out.append(("C", v, 0, 0, ()))
        for v in tree.preorder:
            k = len(tree.children[v])  # type: ignore[arg-type]
            stream = _Stream(tree.kind[v], k)
            # past this key, no candidate of v fits the sizes well enough
            reach = _RECHECK_KEY - offsets[v] + fit.most(tree.kind[v], k)
            looked = 0
            while stream.head is not None and stream.head[0] <= reach and looked < _RECHECK_LOOK:
                item = stream.pop()
                assert item is not None
                looked += 1
                key, (typ, _, a, b, cuts) = item
                if key + offsets[v] <= _RECHECK_KEY or (
                    key + offsets[v] - fit.gain(tree.kind[v], k, b - a + 1, cuts) <= _RECHECK_KEY
                ):
                    out.append((typ, v, a, b, cuts))
        return out

    def _draw_outside(self, here: Domain, base: TEM) -> tuple[str, ...] | None:
        """Up to 64 uniform valid plans of `here`: the first that `base` rejects and was not asked.

        Raises what ``here.sample`` raises (a :class:`TemplanError`) when it cannot draw.
        """
        for _ in range(64):
            plan = here.sample(self._rng)
            if not base.accepts(plan) and plan not in self._asked:
                return plan
        return None

    def _fresh_plan(self, cover: TEM, base: TEM) -> tuple[str, ...] | None:
        """A plan of `cover` that `base` rejects and that was not asked yet."""
        rng = self._rng
        if self._domain is not None:
            try:
                if self._count(cover) == self._count(base):
                    return None  # no plan of the domain outside `base`
            except TemplanError:
                pass
            try:
                return self._draw_outside(self._under(cover), base)
            except TemplanError:
                return None
        for _ in range(64):
            plan = cover.sample(rng)
            if not base.accepts(plan) and plan not in self._asked:
                return plan
        return None

    def _check_question(self, step: tuple[Any, ...]) -> Question | None:
        number = len(self._history) + 1
        tree = self._tree
        if step[0] == "confirm":
            plan = step[1]
            if not self._model.accepts(plan):
                return None
            return Question(
                plan,
                "confirm",
                _group_text(tree),
                (),
                "To confirm the model: is this plan a valid way to do the task?",
                (0, len(plan) - 1),
                number,
            )
        if step[0] == "recheck":
            cand = step[1]
            witness = _witness(tree, self._start, cand)
            cover = self._model.copy()
            cover.add(tuple(tree.names[i] for i in witness.order(tree.n)))
            killers = self._killers(cover, witness)
            if len(killers) != 1:
                return None  # two answers rule it out: one wrong answer cannot have
            plan = self._fresh_plan(cover, self._model)
            if plan is None:
                plan = killers[0].plan  # its only plan: ask it again
            base = _question(tree, witness, number)
            q = Question(
                plan,
                "recheck",
                base.group,
                base.parts,
                "To be sure (asked before with another plan): " + base.explanation,
                (0, len(plan) - 1),
                number,
            )
            self._pending_check = ("recheck", cand, cover)
            return q
        if step[0] == "again":
            return step[-1]  # type: ignore[no-any-return]
        return None  # pragma: no cover - no other steps

    def _checked(self, fact: _Fact, step: tuple[Any, ...]) -> bool:
        """Act on the answer to a verification question."""
        kind = step[0]
        if kind == "confirm":
            if fact.valid:
                return False
            culprits = self._culprits(fact.plan)
            conflict = Conflict(
                culprits[0].number if culprits else fact.number,
                fact.number,
                f"question {fact.number} says {' '.join(fact.plan)!r} is not valid, but it"
                " follows from earlier answers"
                + (
                    f" (questions {', '.join(str(c.number) for c in culprits)})" if culprits else ""
                ),
            )
            self._conflicts.append(conflict)
            self._ask_again(culprits, fact, conflict)
            return False
        if kind == "recheck":
            if not fact.valid:
                return False
            cover = step[-1]
            killers = [f for f in self._killers(cover, step[1]) if f is not fact]
            conflict = Conflict(
                killers[0].number if killers else fact.number,
                fact.number,
                f"question {fact.number} says {' '.join(fact.plan)!r} is valid, so"
                + (
                    f" {' '.join(killers[0].plan)!r} (question {killers[0].number}) would be"
                    " valid too"
                    if killers
                    else " the model grows"
                ),
            )
            self._conflicts.append(conflict)
            self._ask_again(killers, fact, conflict)
            return False
        if kind == "again":
            _, earlier, rest, later, conflict, _ = step
            if fact.valid == earlier.valid:  # the earlier answer holds
                if rest:
                    self._ask_again(rest, later, conflict)
                    return False
                conflict.resolution = "kept"  # so the later answer was the wrong one
                conflict.revisit = later.number
                return self._settle(later, not later.valid)
            conflict.resolution = "revised"
            conflict.revisit = earlier.number
            return self._settle(earlier, fact.valid)
        return False  # pragma: no cover - no other steps

    def _settle(self, fact: _Fact, valid: bool) -> bool:
        """Revise `fact` to `valid` and rebuild; True if the model changed.

        Each answer is revised once at most: an answer the checks want to
        revise again means the answers cannot be reconciled, and the
        session stops (see :attr:`conflicts`).
        """
        if fact in self._revised:
            self._stuck = True
            return False
        self._revised.append(fact)
        before = self._model
        checks, verified = self._checks, self._verified
        fact.valid = valid
        for f in self._facts:
            self._set_history(f)
        try:
            self._rebuild()
        except TemplanError:  # still contradictory: stop and let the caller see
            self._stuck = True
            return False
        if before == self._model:  # nothing to search again: go on checking
            self._checks, self._verified = checks, verified
            return False
        return True

    def _culprits(self, plan: tuple[str, ...]) -> list[_Fact]:
        """Valid answers without which `plan` would not follow (latest first)."""
        valid = [f for f in self._facts if f.valid and f.number > 0]
        out = []
        for f in reversed(valid):
            model = self._start_model.copy()
            for g in self._facts:
                if g.valid and g is not f:
                    model.add(g.plan)
            if not model.accepts(plan):
                out.append(f)
        return out

    def _ask_again(self, earlier: list[_Fact], later: _Fact, conflict: Conflict) -> None:
        """Ask `earlier[0]`'s plan once more, to see which of two answers was wrong."""
        if not earlier:
            conflict.resolution = "kept"
            self._settle(later, not later.valid)
            return
        first = earlier[0]
        said = "valid" if first.valid else "not valid"
        q = Question(
            first.plan,
            "recheck",
            "",
            (),
            f"Two answers disagree. Question {first.number} said this plan is {said};"
            " is it a valid way to do the task?",
            (0, len(first.plan) - 1),
            len(self._history) + 1,
        )
        if self._checks is None:
            self._checks = []
        self._checks.insert(0, ("again", first, earlier[1:], later, conflict, q))


def _group_text(tree: Tree) -> str:
    from .check import _abbreviate

    return _abbreviate(tree, tree.root)


def _reworded(question: Question, plan: tuple[str, ...]) -> Question:
    """`question` asked with another plan (one the domain's preconditions allow)."""
    return Question(
        plan,
        question.kind,
        question.group,
        question.parts,
        question.explanation,
        (0, len(plan) - 1),
        question.number,
    )


def _check_domain(domain: Domain, tree: Tree, shown: Sequence[tuple[str, ...]]) -> None:
    from .domain import Domain
    from .errors import DomainError

    if not isinstance(domain, Domain):
        hint = ""
        if isinstance(domain, str):
            hint = f" (load it first: templan.load_domain({domain!r}))"
        raise TypeError(f"domain= takes a templan.Domain, not {type(domain).__name__}{hint}")
    names = set(tree.names)
    mine = set(domain.actions)
    if names != mine:
        missing = sorted(mine - names)
        extra = sorted(names - mine)
        raise DomainError(
            "the domain's actions are not the session's"
            + (f": the session lacks {', '.join(map(repr, missing[:5]))}" if missing else "")
            + (f"; the domain lacks {', '.join(map(repr, extra[:5]))}" if extra else "")
        )
    from .learn import learn

    for plan in shown:
        verdict = _with_model(domain, learn([plan])).validate(plan)
        if not verdict:
            raise DemoError(f"the demo breaks the domain's preconditions: {verdict.problems[0]}")


def _first_candidates(
    tree: Tree, limit: int, prefixes: dict[tuple[int, int, int], list[tuple[float, _Candidate]]]
) -> Iterator[_Candidate]:
    """The first `limit` candidates of :func:`_candidates`, in the same order, faster.

    A group's candidates depend only on its kind and number of children,
    so the first `limit` of each (kind, k) are made once (`prefixes`, kept
    by the caller) and merged by key, ties to the earlier group as there.
    O(groups + limit log groups).
    """
    kind, children, parent = tree.kind, tree.children, tree.parent
    heap: list[tuple[float, int, int, list[tuple[float, _Candidate]], int]] = []
    rank = 0
    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        k = len(kids)
        if kind[v] == S or (kind[v] == R and k >= 3):
            items = prefixes.get((kind[v], k, limit))
            if items is None:
                stream = _s_group_candidates(0, k) if kind[v] == S else _r_group_candidates(0, k)
                items = prefixes[(kind[v], k, limit)] = list(itertools.islice(stream, limit))
            if items:
                heap.append((items[0][0], rank, 0, items, v))
            rank += 1
        p = parent[v]
        if p >= 0 and _full(tree, v) and _full(tree, p):
            heap.append((_MERGE_KEY, rank, 0, [(_MERGE_KEY, ("C", 0, 0, 0, ()))], v))
            rank += 1
    heapq.heapify(heap)
    for _ in range(limit):
        if not heap:
            return
        _, r, at, items, v = heap[0]
        typ, _, a, b, cuts = items[at][1]
        yield (typ, v, a, b, cuts)
        if at + 1 < len(items):
            heapq.heapreplace(heap, (items[at + 1][0], r, at + 1, items, v))
        else:
            heapq.heappop(heap)


class _Deeper:
    """A model more than one step above the current one, put aside (see ``_next_unseen``)."""

    __slots__ = ("cover", "depth")

    def __init__(self, cover: TEM, depth: int):
        self.cover = cover
        self.depth = depth


class _Orders:
    """How the plans answered invalid order the children of each group, worked out once.

    Kept for the whole session (for one :class:`_Index`: a revised answer
    rebuilds it), per group signature (span, kind and children, so the
    same group in different models shares its entry).
    """

    __slots__ = ("by_group", "by_order", "index")

    def __init__(self, index: _Index):
        self.index = index
        self.by_group: dict[tuple[int, ...], dict[int, tuple[int, ...] | None]] = {}
        self.by_order: dict[tuple[int, ...], tuple[list[int], dict[tuple[int, ...], list[int]]]]
        self.by_order = {}

    def with_order(self, tree: Tree, v: int, order: tuple[int, ...]) -> list[int]:
        """Every invalid plan that orders `v`'s children as `order` (its span in one piece).

        The plans are filed by their order when `v`'s signature is first
        looked up, and the new ones at each later look-up: O(size of v)
        per plan and group signature over the session.
        """
        sig = _signature(tree, v)
        entry = self.by_order.get(sig)
        if entry is None:
            entry = self.by_order[sig] = ([0], {})
        done, orders = entry
        known, work = self.of(tree, v)
        for i in range(done[0], len(self.index.pos)):
            mine = known[i] if i in known else work(i)
            if mine is not None:
                orders.setdefault(mine, []).append(i)
        done[0] = len(self.index.pos)
        return orders.get(order, [])

    def of(self, tree: Tree, v: int) -> tuple[dict[int, tuple[int, ...] | None], Any]:
        """The orders known for `v`'s signature, and a function to work one out."""
        sig = _signature(tree, v)
        known = self.by_group.get(sig)
        if known is None:
            known = self.by_group[sig] = {}
        pos = self.index.pos

        def work(i: int) -> tuple[int, ...] | None:
            order = known[i] = _child_order(tree, v, pos[i])
            return order

        return known, work


class _CoverView:
    """The plans answered invalid that lie in the covers of one model.

    `tree` is a model above the session's current one (`flips`: the
    current one's flip table; `index` and `orders`: the session's invalid
    plans).  A plan ``r`` that `tree` rejects lies in a cover ``Y`` of
    `tree` exactly when it breaks no group of `tree` but the one ``Y``
    changes, and orders that group's children as ``Y``'s own question does
    (its span in one piece; an r-group either way round), so that its
    ``N(r)`` (the neighbours of the reference that ``r`` reverses and
    `tree` never does) is ``Y``'s block boundaries when ``Y`` makes a run
    of an s-group an r-group, and empty otherwise (see :class:`_Index`).
    For a merge, the group dissolved and its parent may be broken.  ``N``
    relative to `tree` is the index's ``N`` (relative to the current
    model) less the boundaries `tree` opens: the view starts in O(1) per
    invalid plan, and a look-up costs O(1) per plan of its bucket (the
    orders are worked out once per group, :class:`_Orders`).
    """

    __slots__ = ("broken", "by_cuts", "empty", "index", "inside", "opened", "orders", "tree")

    def __init__(self, tree: Tree, index: _Index, orders: _Orders, flips: Sequence[bool]):
        self.tree = tree
        self.index = index
        self.orders = orders
        mine = _flips(tree)
        self.opened = [b for b in range(1, tree.n) if mine[b] and not flips[b]]
        self.by_cuts: dict[frozenset[int], list[int]] | None = None
        self.empty: list[int] | None = None
        # Plans the current model accepts (a "no" to a confirming question).
        # No other invalid plan lies in `tree`: see _next_unseen.
        self.inside = bool(index.breaking(frozenset()))
        self.broken: dict[frozenset[tuple[int, int]], list[int]] | None = None

    def _with_rest(self, cuts: frozenset[int]) -> list[int]:
        """The invalid plans whose ``N`` relative to `tree` is `cuts`.

        Their ``N`` relative to the current model is `cuts` and some of the
        boundaries `tree` opens: the index's buckets of those, when `tree`
        opens a few (as a cover does), else one pass over every plan.
        """
        index, opened = self.index, self.opened
        if len(opened) <= 6:
            out: list[int] = []
            if not cuts:
                out.extend(index.broken_of)  # the plans with an empty N
            for size in range(len(opened) + 1):
                for extra in itertools.combinations(opened, size):
                    key = cuts.union(extra)
                    if key:
                        out.extend(index.by_cuts.get(key, ()))
            return out
        if self.by_cuts is None:
            self.by_cuts = {}
            mine = set(opened)
            for i, nf in enumerate(index.non_flip):
                self.by_cuts.setdefault(frozenset(nf - mine), []).append(i)
        return self.by_cuts.get(cuts, [])

    def _empty(self) -> list[int]:
        if self.empty is None:
            self.empty = self._with_rest(frozenset())
        return self.empty

    def killers(self, witness: _Witness) -> list[int] | None:
        """An invalid plan in the cover of `witness` (a list of one), or none.

        None for a merge (not worked out here: see :meth:`suspects`).
        Exact for the other covers: O(1) for each plan of the bucket, and
        O(n) for each plan that orders the group's children as the cover's
        question does, until one breaks no other group.
        """
        tree = self.tree
        typ = witness.cand[0]
        v = witness.cand[1]
        if typ == "A":
            bucket = self._with_rest(frozenset(lo for lo, _ in witness.blocks[1:]))
        elif typ == "B":
            bucket = self._empty()
        else:
            return None
        if not bucket:
            return []
        order = _cand_order(tree, witness.cand)
        from .robust._diagnose import broken_nodes

        known, work = self.orders.of(tree, v)
        pos = self.index.pos
        for i in bucket:
            mine = known[i] if i in known else work(i)
            if mine == order and all(x == v for x in broken_nodes(tree, pos[i])):
                return [i]
        return []

    def suspects(self, witness: _Witness) -> list[int]:
        """The invalid plans that could lie in the cover of `witness` (a superset)."""
        found = self.killers(witness)
        if found is not None:
            return found
        tree = self.tree
        if self.broken is None:
            from .robust._diagnose import broken_nodes

            start, end = tree.start, tree.end
            pos = self.index.pos
            self.broken = {}
            for i in self._empty():
                key = frozenset((start[v], end[v]) for v in broken_nodes(tree, pos[i]))
                self.broken.setdefault(key, []).append(i)
        w = witness.cand[1]
        p = tree.parent[w]
        span_w = (tree.start[w], tree.end[w])
        span_p = (tree.start[p], tree.end[p])
        broken = self.broken
        return broken.get(frozenset({span_w}), []) + broken.get(frozenset({span_w, span_p}), [])


def _child_order(tree: Tree, v: int, pos: Sequence[int]) -> tuple[int, ...] | None:
    """The order (0..k-1) of `v`'s children in the plan `pos`, r-groups read one way.

    None when `v`'s actions are not consecutive in the plan.  O(size of v).
    """
    kids = tree.children[v]
    assert kids is not None
    start, end = tree.start, tree.end
    span = pos[start[v] : end[v] + 1]
    if max(span) - min(span) != end[v] - start[v]:
        return None
    first = [min(pos[start[c] : end[c] + 1]) for c in kids]
    seq = tuple(sorted(range(len(kids)), key=first.__getitem__))
    if tree.kind[v] == R and seq[0] > seq[-1]:
        seq = seq[::-1]
    return seq


def _cand_order(tree: Tree, cand: _Candidate) -> tuple[int, ...]:
    """The order (0..k-1) of the group's children in the plan of a candidate (not a merge).

    The same as :func:`_child_order` of its witness's plan, in O(k).
    """
    _, v, a, b, cuts = cand
    kids = tree.children[v]
    assert kids is not None
    k = len(kids)
    edges = (0, *cuts, b - a + 1)
    run: list[int] = []
    for x, y in reversed(list(zip(edges, edges[1:]))):
        run.extend(range(a + x, a + y))
    seq = (*range(a), *run, *range(b + 1, k))
    if tree.kind[v] == R and seq[0] > seq[-1]:
        seq = seq[::-1]
    return seq


def _precedences(domain: Domain, tree: Tree) -> list[int]:
    """``need[y]``: a bit mask of the actions that precede action y in every valid plan.

    Sound, not complete: the ``after:`` lists; an action requiring a fact
    the initial state lacks and only one other action adds comes after
    that action; one requiring an initial fact that nothing adds comes
    before every other action deleting it; then the transitive closure.
    Positions are `tree`'s (the reference order).  O(n^2 / word).
    """
    index = tree.index
    actions = domain.actions
    initial = domain.initial
    adders: dict[str, list[int]] = {}
    deleters: dict[str, list[int]] = {}
    for name, action in actions.items():
        for fact in action.adds:
            adders.setdefault(fact, []).append(index[name])
        for fact in action.deletes:
            deleters.setdefault(fact, []).append(index[name])
    need = [0] * tree.n
    for name, action in actions.items():
        y = index[name]
        for before in action.after:
            need[y] |= 1 << index[before]
        for fact in action.requires:
            others = [x for x in adders.get(fact, ()) if x != y]
            if fact not in initial and len(others) == 1:
                need[y] |= 1 << others[0]
            if fact in initial and not adders.get(fact):
                for x in deleters.get(fact, ()):
                    if x != y:
                        need[x] |= 1 << y
    changed = True
    while changed:  # closure: at most n rounds, usually two or three
        changed = False
        for y in range(tree.n):
            mask = need[y]
            grown = mask
            rest = mask
            while rest:
                low = rest & -rest
                grown |= need[low.bit_length() - 1]
                rest ^= low
            if grown != mask:
                need[y] = grown
                changed = True
    return need


def _breaks_order(tree: Tree, v: int, order: Sequence[int], need: Sequence[int]) -> bool:
    """Do `v`'s children in `order` put an action before one that must precede it?"""
    kids = tree.children[v]
    assert kids is not None
    start, end = tree.start, tree.end
    later = 0
    for j in reversed(order):
        c = kids[j]
        mask = ((1 << (end[c] + 1)) - 1) ^ ((1 << start[c]) - 1)
        want = 0
        for y in range(start[c], end[c] + 1):
            want |= need[y]
        if want & later:
            return True
        later |= mask
    return False


class _ForcedPairs:
    """Which children of one s-group the preconditions order, for its cuttings.

    ``before[i]`` is a bit mask of the children ``j`` such that some action
    of child ``j`` precedes some action of child ``i`` in every valid plan
    (:func:`_precedences`).  When every such pair is forward (``j < i``,
    as in the first demo, which is valid: ``forward``), a cutting of the
    run ``a..b`` puts some action before one that must precede it exactly
    when one of its block boundaries separates a pair ``j < i`` of the run:
    :func:`_breaks_order` of its order, in O(blocks) from the boundaries
    that separate a pair (``bad``, worked out once per run in O(run)).
    """

    __slots__ = ("_allowed", "bad", "before", "forward")

    def __init__(self, tree: Tree, v: int, need: Sequence[int]):
        kids = tree.children[v]
        assert kids is not None
        start, end = tree.start, tree.end
        masks = [((1 << (end[c] + 1)) - 1) ^ ((1 << start[c]) - 1) for c in kids]
        before = []
        forward = True
        for i, c in enumerate(kids):
            want = 0
            for y in range(start[c], end[c] + 1):
                want |= need[y]
            mask = 0
            for j, m in enumerate(masks):
                if j != i and want & m:
                    mask |= 1 << j
                    if j > i:
                        forward = False
            before.append(mask)
        self.before = before
        self.forward = forward
        self.bad: dict[tuple[int, int], int] = {}
        self._allowed: int | None = None

    def free_span(self) -> int:
        """The most consecutive children of which no two neighbours are a forced pair.

        A boundary between neighbours ``i - 1`` and ``i`` that a forced pair
        spans is a boundary of no cutting the preconditions allow, so every
        reversal they allow lies in a run of at most this many children
        (every child when the pairs are not all forward).
        """
        before = self.before
        if not self.forward:
            return len(before)
        best = run = 1
        for i in range(1, len(before)):
            run = 1 if before[i] >> (i - 1) & 1 else run + 1
            best = max(best, run)
        return best

    def allowed(self) -> int:
        """How many cuttings of the group's runs separate no forced pair (kept once made).

        A run ``a..b`` whose boundaries separate no pair at ``f`` of its
        ``b - a`` offsets has ``2^f - 1`` such cuttings; each start ``a``
        extends its run one child at a time (:meth:`_grown`): O(k^2) steps
        on k-bit masks, once, and nothing kept per run.
        """
        if self._allowed is None:
            total = 0
            for a in range(len(self.before)):
                for b, bad in enumerate(self._grown(a), start=a + 1):
                    total += (1 << (b - a - bad.bit_count())) - 1
            self._allowed = total
        return self._allowed

    def separates(self, a: int, b: int, cuts: tuple[int, ...]) -> bool:
        """Does a boundary of the cutting `cuts` of the run ``a..b`` separate a forced pair?

        `cuts` are the offsets (1..b-a) where blocks start, as in a candidate.
        """
        bad = self.bad.get((a, b))
        if bad is None:
            bad = self.bad[(a, b)] = next(itertools.islice(self._grown(a), b - a - 1, None))
        return bool(bad) and any(bad >> o & 1 for o in cuts)

    def _grown(self, a: int) -> Iterator[int]:
        """For b = a+1, a+2, ...: the offsets (bits 1..b-a) of run ``a..b`` separating a pair.

        A pair ``j < b`` of the run with child ``j`` forced before ``b`` is
        separated by the offsets ``j+1-a .. b-a``; those of run ``a..b`` are
        those of ``a..b-1`` and the ones child ``b`` adds (its lowest ``j``).
        """
        before = self.before
        bad = 0
        for b in range(a + 1, len(before)):
            w = before[b] & ((1 << b) - (1 << a))  # the run's children forced before b
            if w:
                lo = (w & -w).bit_length() - 1
                bad |= ((1 << (b - a + 1)) - 1) ^ ((1 << (lo + 1 - a)) - 1)
            yield bad


def _cutting_may_open(tree: Tree, cand: _Candidate) -> tuple[bool, bool]:
    """May a model above a surely hidden two-block cutting have valid plans of its own?

    Its new r-group ``{B1 B2}`` (the run's two blocks, reversed) is a
    two-child r-group, so a model above it may dissolve it into its
    parent (when the run is the whole group, whose parent allows every
    order) or dissolve a one-child block into it (when that child allows
    every order): then the r-group is gone and the forced pair its blocks
    separate need not be reversed.  Returns ``(now, later)``: whether one
    of these merges exists in the current tree, and whether one may exist
    in a grown model with the same group (the parent is a group, or a
    one-child block is a group rather than an action).
    """
    _, v, a, b, cuts = cand
    kids = tree.children[v]
    assert kids is not None
    now = later = False
    p = tree.parent[v]
    if a == 0 and b == len(kids) - 1 and p >= 0:
        later = True
        now = _full(tree, p)
    for single, c in ((cuts[0] == 1, kids[a]), (b - a == cuts[0], kids[b])):
        if single and tree.kind[c] != LEAF:
            later = True
            now = now or _full(tree, c)
    return now, later


class _FactMasks:
    """A domain's facts per action, by reference position, for relaxed reachability.

    ``req``, ``add`` and ``dele`` are bit masks of facts per action
    (``dele`` without the facts the action also adds: STRIPS adds win),
    ``need`` the forced precedences (:func:`_precedences`).  What may be
    true when a run of positions starts, and what actions outside it may
    add after it, are worked out once per run (:meth:`context`).
    """

    __slots__ = ("_contexts", "add", "dele", "goal", "initial", "n", "need", "req")

    def __init__(self, domain: Domain, tree: Tree, need: Sequence[int]):
        eng = domain._engine()
        where = eng.tree.index
        at = [where[name] for name in tree.names]
        self.req = [eng.req[i] for i in at]
        self.add = [eng.add[i] for i in at]
        self.dele = [eng.dele[i] & ~eng.add[i] for i in at]
        self.initial, self.goal = eng.initial, eng.goal
        self.need = need
        self.n = tree.n
        self._contexts: dict[tuple[int, int], tuple[int, int, list[tuple[int, int]]]] = {}

    def context(self, lo: int, hi: int) -> tuple[int, int, list[tuple[int, int]]]:
        """``(entry, post, later)`` for a run of positions lo..hi kept together.

        `entry`: the facts that may be true when the run starts (initial, or
        added by an action outside it that no action of the run must
        precede); `post`: the facts that actions outside it may add after
        it (those no action of the run must follow); `later`: for each
        action outside that must follow one of the run, its required facts
        and the facts the others of `post` may add.  O(n) once per run.
        """
        got = self._contexts.get((lo, hi))
        if got is not None:
            return got
        need, add, req = self.need, self.add, self.req
        run = ((1 << (hi + 1)) - 1) ^ ((1 << lo) - 1)
        before_run = 0
        for y in range(lo, hi + 1):
            before_run |= need[y]
        entry = self.initial
        post = 0
        after: list[int] = []
        adders: list[int] = []
        for x in range(self.n):
            if lo <= x <= hi:
                continue
            if need[x] & run:
                after.append(x)
            else:
                entry |= add[x]
            if not before_run >> x & 1:
                post |= add[x]
                adders.append(x)
        later = []
        for x in after:
            if req[x]:
                others = 0
                for z in adders:
                    if z != x:
                        others |= add[z]
                later.append((req[x], others))
        got = self._contexts[(lo, hi)] = (entry, post, later)
        return got


class _FactBlocks:
    """Relaxed reachability of facts for the cuttings of one s-group (Theorem 5).

    ``hides(a, b, cuts)``: does no valid plan at all keep the run ``a..b``
    of the group's children together with its blocks in reverse order?
    Each block is taken as an unordered set of actions: a fact may be true
    in it if it may be true when the block starts or some action of the
    block adds it; after the block it may be true if some action adds it,
    or it may have been true and no action of the block deletes it.  A
    requirement outside what may be true, when the run starts (see
    :meth:`_FactMasks.context`), in any block, or after the run (actions
    that must follow it, and the goal), proves the cutting hidden.  Sound,
    not complete; O(blocks + run) per cutting once the run's context is
    known, nothing kept per cutting.
    """

    __slots__ = ("add", "dele", "facts", "req", "span")

    def __init__(self, tree: Tree, v: int, facts: _FactMasks):
        kids = tree.children[v]
        assert kids is not None
        start, end = tree.start, tree.end
        self.facts = facts
        self.span = [(start[c], end[c]) for c in kids]
        self.req, self.add, self.dele = [], [], []
        for c in kids:
            r = a = d = 0
            for x in range(start[c], end[c] + 1):
                r |= facts.req[x]
                a |= facts.add[x]
                d |= facts.dele[x]
            self.req.append(r)
            self.add.append(a)
            self.dele.append(d)

    def hides(self, a: int, b: int, cuts: tuple[int, ...]) -> bool:
        """Is every plan with the run ``a..b`` cut at `cuts` and reversed invalid?"""
        req, add, dele = self.req, self.add, self.dele
        entry, post, later = self.facts.context(self.span[a][0], self.span[b][1])
        maybe = entry
        edges = (0, *cuts, b - a + 1)
        for j in range(len(edges) - 1, 0, -1):  # the last block runs first
            r = ad = d = 0
            for c in range(a + edges[j - 1], a + edges[j]):
                r |= req[c]
                ad |= add[c]
                d |= dele[c]
            if r & ~(maybe | ad):
                return True
            maybe = ad | (maybe & ~d)
        goal = self.facts.goal
        if goal & ~(maybe | post):
            return True
        return any(r & ~(maybe | others) for r, others in later)


def _hidden_cover(tree: Tree, cand: _Candidate, need: Sequence[int]) -> bool:
    """Do the preconditions surely leave the cover `cand` of `tree` no plan outside `tree`?

    Its plans outside `tree` order the group's children as its question does
    (an r-group's also the other way round); when every such order puts an
    action before one that must precede it (:func:`_precedences`), none is
    valid.  Merges are not worked out (False).  O(size of the group).
    """
    typ, v = cand[0], cand[1]
    if typ == "C":
        return False
    order = _cand_order(tree, cand)
    if not _breaks_order(tree, v, order, need):
        return False
    return typ == "A" or _breaks_order(tree, v, order[::-1], need)


def _with_model(domain: Domain, model: TEM) -> Domain:
    """The same preconditions over another model (see :mod:`templan.domain.teach`)."""
    from .domain.teach import _with_model as with_model

    return with_model(domain, model)


def _forced_of(tree: Tree, cand: _Candidate) -> list[TEM]:
    """Models whose plans, together, are exactly the plans of `cand`'s cover that
    the model rejects (disjoint), made from the model's own `tree`.

    The cover's plans outside the model are the model's with the group's
    children in one order (or, for a run of an r-group's children, ``"B"``,
    one of two): for a cutting (``"A"``) the run's blocks reversed, each
    block's children in order, the group an s-group as before (the new
    r-group, forced backwards, and its s-group blocks merge into it); for
    ``"B"`` the r-group becomes an s-group of its children with the run
    reversed, or all of them reversed but the run.  So each forced model is
    the model with that one group's children reordered and the group an
    s-group (merged into its parent when that is an s-group too), numbered
    as parsing that model's notation numbers it (``tests/test_active.py``
    compares the trees with a reference that learns the cover, prints the
    model and parses it), without learning the cover.  O(n) per model.

    A run of an r-group's children needs both models: forcing only the run
    backwards, the r-group backwards would read it forwards again, a plan of
    the model.
    """
    from .model import TEM
    from .notation import _build

    typ, v, a, b, cuts = cand
    kids = tree.children[v]
    assert kids is not None
    edges = (0, *cuts, b - a + 1)
    run: list[int] = []
    for x, y in reversed(list(zip(edges, edges[1:]))):
        run.extend(kids[a + x : a + y])
    orders = [[*kids[:a], *run, *kids[b + 1 :]]]
    if typ == "B":
        orders.append([*reversed(kids[b + 1 :]), *kids[a : b + 1], *reversed(kids[:a])])
    names, kind, children = tree.names, tree.kind, tree.children
    out = []
    for seq in orders:
        order: list[str] = []  # the actions in the forced model's reference order
        top: list[Any] = []
        # Each frame: the items of a group being filled and the nodes still to visit
        # (last one first); a leaf becomes its number, a group a [kind, items] list.
        stack: list[tuple[list[Any], list[int]]] = [(top, [tree.root])]
        while stack:
            items, todo = stack[-1]
            if not todo:
                stack.pop()
                continue
            x = todo.pop()
            if kind[x] == LEAF:
                items.append(len(order))
                order.append(names[x])
                continue
            group: list[Any] = [S if x == v else kind[x], []]
            items.append(group)
            inner = seq if x == v else children[x]
            assert inner is not None
            stack.append((group[1], list(reversed(inner))))
        out.append(TEM._from_tree(_build(order, {}, top[0])))
    return out


def _domain_walk(
    domain: Domain, model: TEM, rng: random.Random, shared: _SharedCounts | None = None
) -> tuple[str, ...] | None:
    """A plan of `model` valid under `domain`'s preconditions, or None if there is none.

    Drawn uniformly from the valid plans (from the domain's counts).  With
    `shared` (a session's :class:`~templan.domain.counting._SharedCounts`),
    drawn from the domain's compiled preconditions over `model`'s tree, with
    the transfers of every subtree counted before in the session
    (:func:`~templan.domain.counting.sample_tree`), without a `Domain` per model.
    """
    if shared is not None:
        from .domain.counting import sample_tree

        return sample_tree(domain._engine(), model._require(), rng, shared)
    here = _with_model(domain, model)
    try:
        return tuple(here.sample(rng))
    except TemplanError:
        return None


def _largest_inside(start: Tree, pos: int, lo: int, hi: int) -> int:
    """The largest node of `start` containing `pos` inside [lo, hi] but not equal to it."""
    parent, sstart, send = start.parent, start.start, start.end
    best = pos
    while True:
        p = parent[best]
        if p < 0 or sstart[p] < lo or send[p] > hi or (sstart[p] == lo and send[p] == hi):
            return best
        best = p


def _largest_outside(start: Tree, pos: int, wlo: int, whi: int, plo: int, phi: int) -> int:
    """The largest node of `start` containing `pos`, inside [plo, phi], disjoint from [wlo, whi]."""
    parent, sstart, send = start.parent, start.start, start.end
    best = pos
    while True:
        p = parent[best]
        if p < 0 or sstart[p] < plo or send[p] > phi or not (send[p] < wlo or sstart[p] > whi):
            return best
        best = p


def _witness(tree: Tree, start: Tree, cand: _Candidate) -> _Witness:
    """The plan of a candidate, as blocks of reference positions.

    For a merge of group w into its parent p, the plan swaps a block at one
    end of w with the neighbouring block of p.  The blocks are chosen from
    the *starting* model's groups (the largest one at w's end, and its
    neighbour), which keeps every question a block reversal of children of
    one starting group whenever w is a run of children of one: that is what
    the bound of :func:`question_bound` counts.
    """
    typ, v, a, b, cuts = cand
    tstart, tend, children = tree.start, tree.end, tree.children
    if typ != "C":
        kids = children[v]
        assert kids is not None
        edges = (0, *cuts, b - a + 1)
        blocks = [(tstart[kids[a + x]], tend[kids[a + y - 1]]) for x, y in zip(edges, edges[1:])]
        return _Witness(cand, blocks, (tstart[v], tend[v]))
    w = v
    p = tree.parent[w]
    sib = children[p]
    wk = children[w]
    assert sib is not None and wk is not None
    i = sib.index(w)
    wl, wh, pl, ph = tstart[w], tend[w], tstart[p], tend[p]
    sl, se = start.start, start.end
    if i + 1 < len(sib):  # w's last block and its right neighbour
        c = _largest_inside(start, wh, wl, wh)
        lo1 = min(tstart[x] for x in wk if tend[x] >= sl[c] and tstart[x] <= se[c])
        c2 = _largest_outside(start, wh + 1, wl, wh, pl, ph)
        hi2 = max(tend[x] for x in sib if tend[x] >= sl[c2] and tstart[x] <= se[c2])
        blocks = [(lo1, wh), (wh + 1, hi2)]
    else:  # w's first block and its left neighbour
        c = _largest_inside(start, wl, wl, wh)
        hi1 = max(tend[x] for x in wk if tend[x] >= sl[c] and tstart[x] <= se[c])
        c2 = _largest_outside(start, wl - 1, wl, wh, pl, ph)
        lo2 = min(tstart[x] for x in sib if tend[x] >= sl[c2] and tstart[x] <= se[c2])
        blocks = [(lo2, wl - 1), (wl, hi1)]
    return _Witness(cand, blocks, (wl, wh))


def _text(tree: Tree, lo: int, hi: int, nodes: Sequence[int], limit: int = 12) -> str:
    """Notation of consecutive nodes covering lo..hi, shortened when long."""
    from .notation import format_tree

    if hi - lo + 1 <= limit:
        return " ".join(format_tree(tree, node=x) for x in nodes)
    names = tree.names[lo : hi + 1]
    return f"{' '.join(names[:3])} ... {' '.join(names[-2:])} ({len(names)} actions)"


def _block_nodes(tree: Tree, v: int, lo: int, hi: int) -> list[int]:
    """The children of v (or v's descendants at the top) covering lo..hi."""
    out = []
    stack = [v]
    while stack:
        x = stack.pop()
        if tree.start[x] >= lo and tree.end[x] <= hi:
            out.append(x)
            continue
        kids = tree.children[x]
        if kids is None:
            continue
        stack.extend(c for c in reversed(kids) if tree.end[c] >= lo and tree.start[c] <= hi)
    return out


def _question(tree: Tree, witness: _Witness, number: int) -> Question:
    """Build the :class:`Question` of a witness, with its explanation."""
    from .check import _abbreviate

    n = tree.n
    order = witness.order(n)
    names = tree.names
    plan = tuple(names[i] for i in order)
    typ, v, a, b, cuts = witness.cand
    blocks = witness.blocks
    if typ == "C":
        parts = tuple(
            _text(tree, x, y, _block_nodes(tree, tree.parent[v], x, y)) for x, y in blocks
        )
    else:  # each block is a run of v's children: O(size of the run), not O(k) per block
        kids = tree.children[v]
        assert kids is not None
        edges = (0, *cuts, b - a + 1)
        parts = tuple(
            _text(tree, x, y, kids[a + i : a + j]) for (x, y), i, j in zip(blocks, edges, edges[1:])
        )
    moved = tuple(reversed(parts))
    span = (blocks[0][0], blocks[-1][1])
    kids = tree.children[v]
    assert kids is not None
    if typ == "C":
        group = _abbreviate(tree, v)
        parent = _abbreviate(tree, tree.parent[v])
        if blocks[0][1] == tree.end[v]:  # w's last block, then its right neighbour
            inner, outer = parts[0], parts[1]
        else:  # the left neighbour, then w's first block
            inner, outer = parts[1], parts[0]
        explanation = (
            f"Must {group} be done in one go? The plan does '{outer}' in the middle of it "
            f"(before '{inner}'), mixing it with the rest of {parent}."
        )
        return Question(plan, "split", group, moved, explanation, span, number)
    group = _abbreviate(tree, v)
    whole = a == 0 and b == len(kids) - 1
    if typ == "A" and whole and len(blocks) == len(kids):
        changed = " ".join(plan[span[0] : span[1] + 1])
        if len(changed) > 60:
            changed = "the whole group reversed"
        explanation = f"Can {group} also be done backwards ({changed})?"
        return Question(plan, "reverse", group, moved, explanation, span, number)
    if len(blocks) == 2:
        explanation = f"In {group}, can '{parts[1]}' come before '{parts[0]}'?"
    else:
        listed = ", ".join(f"'{p}'" for p in moved)
        explanation = f"In {group}, can the parts run in the opposite order: {listed}?"
    if typ == "B":
        explanation += " (The rest of the group stays as it is.)"
    return Question(plan, "reorder", group, moved, explanation, span, number)


# -- demos to perform ------------------------------------------------------------------
def suggest_demos(model: TEM | TeachingSession, k: int = 1) -> list[tuple[str, ...]]:
    """Up to `k` plans that, if valid, settle the most open questions (deprecated).

    .. deprecated:: 0.x
        The plans pack several guesses into one and are rarely valid ways
        to do the task (none of 116 for TESTER was), so they are not demos
        a teacher can perform.  Use ``TeachingSession(...,
        ask_for_demos=True)``, which asks for a demo when one is worth
        more than its cost.

    Each suggested demo combines open questions about separate parts of
    the task (their changed runs do not overlap) into one plan: performing
    it, if it is a valid way to do the task, answers all of them with
    *valid* at once (and possibly more questions, which its generalisation
    implies).  Questions about short runs are packed first, the demos filled
    in turn, and the demos are returned by how many of the open questions
    they settle, most first.  From a :class:`TeachingSession` only
    questions still open are used.

    Parameters
    ----------
    model : TEM or TeachingSession
        The current model, or a session (which knows the invalid plans).
    k : int
        How many demos to suggest (at least 1).

    Returns
    -------
    list of tuple of str
        Distinct plans the model rejects; fewer than `k` (possibly none)
        when fewer open questions are left.

    Raises
    ------
    ValueError
        If `k` is less than 1.
    TemplanError
        If `model` is empty.

    Notes
    -----
    Looks at the first ``max(2000, 20 n)`` open questions in the order of
    :meth:`TeachingSession.propose` (O(n) each), and counts the ones each
    demo settles among them (O(n) per demo and question).

    Examples
    --------
    >>> from templan import learn
    >>> from templan.active import suggest_demos
    >>> import warnings
    >>> model = learn([["a", "b", "c", "d"]])
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", DeprecationWarning)
    ...     suggest_demos(model, 2)
    [('b', 'a', 'd', 'c'), ('a', 'c', 'b', 'd')]
    >>> print(learn([["a", "b", "c", "d"], ["b", "a", "d", "c"]]))   # if the first is valid
    <{a b} {c d}>
    """
    import warnings

    from .model import TEM

    warnings.warn(
        "suggest_demos() is deprecated: its plans pack open questions together and are"
        " rarely valid ways to do the task; use TeachingSession(..., ask_for_demos=True),"
        " which asks for a demo (any valid one) when that is worth more than its cost",
        DeprecationWarning,
        stacklevel=2,
    )
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ValueError(f"k must be a positive int, not {k!r}")
    if isinstance(model, TeachingSession):
        session = model
    elif isinstance(model, TEM):
        session = TeachingSession(model)
    else:
        raise TypeError(f"expected a TEM or a TeachingSession, not {type(model).__name__}")
    tree = session._model._tree
    assert tree is not None
    n = tree.n
    packed: list[list[_Witness]] = [[] for _ in range(k)]
    budget = max(2000, 20 * n)
    found = list(itertools.islice(session._open_witnesses(), budget))
    # Short runs first, so that each demo packs as many questions as fit.
    found.sort(key=lambda w: w.key[1] - w.key[0])
    for witness in found:
        lo, hi = witness.key[0], witness.key[1]
        for demo in packed:
            if all(hi < w.key[0] or lo > w.key[1] for w in demo):
                demo.append(witness)
                break
    plans = [tuple(tree.names[i] for i in w.order(n)) for w in found]
    scored = []
    for rank, demo in enumerate(packed):
        if not demo:
            continue
        order = list(range(n))
        for w in demo:
            lo, hi = w.key[0], w.key[1]
            order[lo : hi + 1] = w.order(n)[lo : hi + 1]
        plan = tuple(tree.names[i] for i in order)
        grown = session._model.copy()
        grown.add(plan)
        settled = sum(1 for p in plans if grown.accepts(p))
        scored.append((-settled, rank, plan))
    scored.sort()
    return [plan for _, _, plan in scored]


# -- the terminal dialogue --------------------------------------------------------------
_YES = {"y", "yes"}
_NO = {"n", "no"}
_QUIT = {"q", "quit", "stop"}


def interactive(
    source: str | os.PathLike[str] | Sequence[str] | TEM,
    *,
    input: IO[str] | None = None,
    output: IO[str] | None = None,
    save: str | os.PathLike[str] | None = None,
    limit: int | None = None,
    compact: bool = False,
) -> TEM:
    """Ask the questions of a :class:`TeachingSession` on a text stream.

    Shows each question with its plan, reads ``y`` or ``n`` (also ``yes``,
    ``no``; ``q`` stops), shows the model whenever it grows, and saves it.
    Answers can be piped, one per line, for scripting; the end of the input
    stops the session like ``q``.

    Parameters
    ----------
    source : path, sequence of str or TEM
        A demo file (every demo in it is learned first: one per line,
        names separated by spaces or commas, ``#`` comments), one demo, or
        a model to start from.
    input : text stream, optional
        Where answers come from (default ``sys.stdin``).
    output : text stream, optional
        Where the dialogue goes (default ``sys.stdout``; the command line
        uses stderr, keeping stdout for the final model).
    save : path, optional
        Written after every change and at the end: JSON (:meth:`TEM.to_json`)
        if the name ends in ``.json``, else the notation and a newline.
    limit : int, optional
        Stop after this many questions.
    compact : bool
        Read the file and show plans one character per action (thesis style).

    Returns
    -------
    TEM
        The model when the session ended (done, stopped or out of input).

    Raises
    ------
    DemoError
        If the demo file has no demo or a malformed one.
    OSError
        If the file cannot be read or `save` cannot be written.

    Examples
    --------
    >>> import io
    >>> from templan.active import interactive
    >>> dialogue = io.StringIO()
    >>> model = interactive(["a", "b", "c"], input=io.StringIO("n\\ny\\ny\\nn\\n"), output=dialogue)
    >>> print(dialogue.getvalue())
    Start: <a b c>
    Question 1: Can <a b c> also be done backwards (c b a)?
      plan: [c b a]
      valid? [y/n/q] n
    Question 2: In <a b c>, can 'b' come before 'a'?
      plan: [b a] c
      valid? [y/n/q] y
      model: <{a b} c>
    Question 3: To confirm the model: is this plan a valid way to do the task?
      plan: [b a c]
      valid? [y/n/q] y
    Question 4: To be sure (asked before with another plan): Can <{a b} c> also be done ...
      plan: [c a b]
      valid? [y/n/q] n
    Done after 4 answers: the model is the task. <{a b} c>
    <BLANKLINE>
    """
    from .model import TEM

    if input is None:
        input = sys.stdin
    if output is None:
        output = sys.stdout
    if isinstance(source, TEM):
        session = TeachingSession(source)
    elif isinstance(source, (str, os.PathLike)):
        from .learn import learn
        from .readers import read_demo_file

        demos = read_demo_file(os.fspath(source), compact=compact)
        learn(demos)  # validates them all, with demo and position in errors
        session = TeachingSession(demos[0])
        for demo in demos[1:]:
            session.add_demo(demo)  # demos the teacher performed: not asked about again
    else:
        session = TeachingSession(source)
    sep = "" if compact else " "

    def show(model: TEM) -> str:
        return model.notation(compact=compact)

    def write(text: str) -> None:
        output.write(text + "\n")
        output.flush()

    write(f"Start: {show(session._model)}")
    _save(session._model, save, compact)
    lines = iter(input)
    isatty = getattr(input, "isatty", None)
    echo = not (isatty() if callable(isatty) else False)  # piped answers: show them
    stopped = False
    while True:
        if limit is not None and session.questions_asked >= limit:
            write(f"Stopped after {limit} questions (the limit).")
            stopped = True
            break
        question = session.propose()
        if question is None:
            break
        if isinstance(question, DemoRequest):  # pragma: no cover - sessions here ask no demos
            break
        lo, hi = question.span
        plan = question.plan
        shown = sep.join(plan[:lo]) + (sep if lo else "") + "[" + sep.join(plan[lo : hi + 1])
        shown += "]" + (sep if hi + 1 < len(plan) else "") + sep.join(plan[hi + 1 :])
        write(f"Question {question.number}: {question.explanation}")
        write(f"  plan: {shown}")
        reply = None
        while reply is None:
            output.write("  valid? [y/n/q] ")
            output.flush()
            line = next(lines, None)
            if line is None:
                reply = "q"
                output.write("\n")
                break
            text = line.strip().lower()
            if echo:
                output.write(line.strip() + "\n")
            if text in _YES or text in _NO or text in _QUIT:
                reply = text
            else:
                write("  please answer y (valid), n (not valid) or q (stop)")
        if reply in _QUIT:
            write(f"Stopped after {session.questions_asked} answers.")
            stopped = True
            break
        if session.answer(reply in _YES):
            write(f"  model: {show(session._model)}")
            _save(session._model, save, compact)
    _save(session._model, save, compact)
    if not stopped:
        write(
            f"Done after {session.questions_asked} answers: the model is the task. "
            f"{show(session._model)}"
        )
    return session.model


def _save(model: TEM, path: str | os.PathLike[str] | None, compact: bool) -> None:
    """Write `model` to `path` atomically (JSON for ``*.json``, else notation)."""
    if path is None:
        return
    target = os.fspath(path)
    if target.endswith(".json"):
        text = model.to_json(indent=2) + "\n"
    else:
        text = model.notation(compact=compact) + "\n"
    from ._io import write_text

    write_text(target, text)  # a unique temporary file, synced, renamed; links and mode kept


def _iter_covers(model: TEM) -> Iterable[tuple[str, ...]]:
    """The plan of every cover of `model`, simplest first (exponential: for tests)."""
    tree = model._require()
    for cand in _candidates(tree):
        witness = _witness(tree, tree, cand)
        yield tuple(tree.names[i] for i in witness.order(tree.n))

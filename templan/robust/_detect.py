"""Finding floating actions: which actions, once removed, restore structure.

An action ``f`` that can happen at any time breaks every group it lands in,
so the model learned with it is flatter than the model of the other actions.
But in a model learned from few demos, the leaves of a u-group also look a
little like that: take one out and its siblings may show some structure by
chance.  So a candidate is judged by how much structure its removal restores
*compared with chance*.

Candidates.  Only a leaf child of a u-group of ``P = learn(demos)`` can
restore anything (a child of an s- or r-group always sits between the same
neighbours).  For such a leaf ``f`` of a u-group with ``k`` children, the
restored structure is measured over the u-group and its parent group
``Q`` (the u-group alone when it is the root): read every demo as the
sequence of ``Q``'s other children (single blocks) and the u-group's
actions,

    R(f) = log2 (count(S) / k) - log2 count(S without f)

in bits, ``S`` the model of those sequences (``count(S) / k`` counts its
plans with ``f`` deleted), 0 when nothing is restored.  A floating action breaks the groups
of its neighbours wherever it lands, so its removal can restore groups that
reach out of its u-group into the parent (``{<3 1> 4 [{5 6} F {0 10} 9 2]
{7 8}}``: without ``F`` the children of its u-group line up with the
parent's), which a measure inside the u-group alone misses.

Chance.  If ``f`` were an ordinary member of a u-group whose arrangements
the demos sample uniformly, removing a member could restore structure only
among the u-group's other children, and through them in its parent (when
they happen to line up with it).  So the chance level of ``R`` is simulated
on that system: the parent's other children as single blocks, arranged as
its kind allows (in order; in order or reversed; in any order), the
u-group's ``k`` children in uniform random order, conditioned on what the
data show (``K`` distinct sequences, the u-group prime with ``k`` children,
the parent of the same kind and size), and the statistic of a draw is the
*largest* ``R`` over the u-group's leaf members, since the data are
judged by their most restoring leaf.  Draws use fixed seeds (answers are reproducible)
and are kept per system.  When it is small enough, a bound settles the
answer instead: ``R > 0`` needs a common interval among the other ``m = k -
1`` blocks, and a union bound gives

    P(R > 0) <= sum_{s=2}^{m-1} (m - s + 1) * ((m - s + 1) / C(m, s)) ** (K - 1)

divided by the probability ``>= 1 - (the same bound for k)`` that the whole
group is prime, times the number of leaf members.  ``K`` counts distinct
sequences, so repeated demos add no evidence.

Demos drawn by lazy traversal (uniform among the valid next actions at
every step) do not arrange a u-group's children uniformly: each comes next
with probability proportional to the number of actions that can start it
(:func:`_first_actions`: 1 for a leaf, all of a u-group's children's), so
children that are groups tend to come first, and orders agree more often
by chance.  Where the u-group's children (or, for a u-group parent, the
parent's) differ in that number, the chance level is also simulated with
the children drawn that way (:func:`_weighted_order`, the weights read off
the plain model), and the larger p-value is the answer: the level holds for
either sampler.  (No bound is used for it; when the data's structure is
all but impossible under lazy traversal, the uniform answer stands.)

Likelihood.  The chance level alone lets ordinary members of large u-groups
through, so ``templan.robust._learn`` also weighs the whole model: under the
plain model ``P`` each of the ``K`` demos of ``n`` actions (distinct in the
system, as above) has
probability ``1 / count(P)``, with ``f`` floating ``1 / (count(C) * n)``
(``C`` the model without ``f``, and ``n`` places for ``f``), and
``count(P) / count(C) = k * 2 ** R(f)``, so the log-likelihood ratio is
``K * (R(f) + log2(k / n))`` bits.  ``f`` is floating when it restores at
least ``min_bits``, that ratio reaches ``log2(4 / alpha)``, its p-value is
below ``alpha / 3`` and its placement is not bound to one side of some
action; the most restoring such candidate is taken first, then the search
starts again without it.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .._intervals import build_tree, combine, demo_flips, demo_generator, identity_generator
from .._tree import LEAF, R, S, Tree, U
from ..orders import count_tree

__all__: list[str] = []  # internal module

#: Simulated null values per (k, K): the values so far and the generator state.
_NULL: dict[tuple[int, ...], tuple[list[float], random.Random]] = {}
_NAMES: list[str] = []


@dataclass(frozen=True)
class Candidate:
    """One leaf of a u-group of the current model and what removing it restores."""

    action: str
    bits: float  # R(f), over the u-group's parent
    k: int  # children of its u-group
    k_demos: int  # distinct quotients (of the parent group, the u-group expanded)
    parent: tuple[int, int, int] | None = None  # (kind, children, position class) of the parent
    k_local: int = 0  # distinct quotients of the u-group itself (for the bound)
    leaves: int = 1  # leaf children of its u-group (the candidates it competes with)
    #: Lazy-traversal weights (possible first actions) of the u-group's
    #: children, leaves first, then of the parent's other children.
    weights: tuple[tuple[int, ...], tuple[int, ...]] = ((), ())


# -- learning on small integer sequences (no validation: internal) --------------


def _names(n: int) -> list[str]:
    while len(_NAMES) < n:
        _NAMES.append(str(len(_NAMES)))
    return _NAMES[:n]


def tree_of(seqs: Sequence[Sequence[int]]) -> Tree:
    """The model of permutations of ``0..n-1`` (the first is the reference)."""
    ref = seqs[0]
    n = len(ref)
    index = [0] * n
    for i, a in enumerate(ref):
        index[a] = i
    right, left = identity_generator(n)
    summary = (right, left, [False] * (n - 1))
    pos = [0] * n
    for d in seqs[1:]:
        for p, a in enumerate(d):
            pos[index[a]] = p
        r, l_ = demo_generator(pos)
        summary = combine(summary, (r, l_, demo_flips(pos)))
    return build_tree(_names(n), summary[0], summary[1], summary[2])


def restored_bits(seqs: Sequence[Sequence[int]], f: int) -> float:
    """``R(f)`` for quotients `seqs` of a prime group of ``k`` blocks, `f` one block."""
    k = len(seqs[0])
    # The group without f: (k-1)! arrangements, or 2 when two blocks remain.
    before = math.lgamma(k) / math.log(2) if k >= 4 else 1.0
    core = [[a if a < f else a - 1 for a in s if a != f] for s in seqs]
    after = count_tree(tree_of(core)) if k >= 3 else 1
    return before - math.log2(after)


# -- the null distribution --------------------------------------------------------


def _union_bound(m: int, k_demos: int) -> float:
    """Bound on P(K uniform permutations of m items share a proper common interval)."""
    if m < 3:
        return 1.0
    total = 0.0
    for s in range(2, m):
        c = m - s + 1
        total += c * (c / math.comb(m, s)) ** (k_demos - 1)
        if total >= 1.0:
            return 1.0
    return total


def chance_bound(k: int, k_demos: int) -> float:
    """Upper bound on P(R > 0) under the null, or 1.0 when it is not useful."""
    if k_demos < 2:
        return 1.0
    prime = 1.0 - _union_bound(k, k_demos)
    if prime <= 0.0:
        return 1.0
    return min(1.0, _union_bound(k - 1, k_demos) / prime)


def _system(
    parent: tuple[int, int, int] | None, k: int, leaves: int
) -> tuple[int, int, int, int, int]:
    """(parent kind, parent children, position of the u-group, its children, its leaves)."""
    if parent is None:
        return (S, 1, 0, k, leaves)
    kind, kq, where = parent
    return (kind, kq, where, k, leaves)


def _spliced(outer: Sequence[int], at: int, offset: int, inner: Sequence[int]) -> list[int]:
    """`outer` (an order of a parent's children) with child `at` replaced by `inner`.

    The parent's other children keep their places, renumbered ``0..k-2``
    (those after `at` move down by one); the blocks of `inner` are numbered
    from `offset` on.

    >>> _spliced([2, 0, 1], 0, 2, [1, 0])
    [1, 3, 2, 0]
    """
    out: list[int] = []
    for c in outer:
        if c == at:
            out.extend(offset + x for x in inner)
        else:
            out.append(c if c < at else c - 1)
    return out


def _weighted_order(weights: Sequence[int], rng: random.Random) -> list[int]:
    """An order of ``0..len(weights)-1`` as lazy traversal runs them.

    At every step it picks one of the items not yet run with probability
    proportional to its weight (the number of actions that can start it):
    uniform among the valid next actions.
    """
    left = list(range(len(weights)))
    total = sum(weights)
    out = []
    while left:
        x = rng.random() * total
        j = 0
        while j < len(left) - 1 and x >= weights[left[j]]:
            x -= weights[left[j]]
            j += 1
        item = left.pop(j)
        total -= weights[item]
        out.append(item)
    return out


def _lazy_weights(
    shape: tuple[int, int, int, int, int], weights: tuple[tuple[int, ...], tuple[int, ...]]
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The weights of the u-group's children and of its parent's children (the
    u-group at its place), or ``()`` where every weight is equal (uniform)."""
    kind_q, kq, where, _, _ = shape
    inner, others = weights
    if not inner:
        return (), ()
    outer: tuple[int, ...] = ()
    if kind_q == U and len(others) == kq - 1:
        outer = (*others[:where], sum(inner), *others[where:])
        if len(set(outer)) == 1:
            outer = ()
    if len(set(inner)) == 1:
        inner = ()
    return inner, outer


def _simulate_one(
    shape: tuple[int, int, int, int, int],
    k_demos: int,
    rng: random.Random,
    weights: tuple[tuple[int, ...], tuple[int, ...]] = ((), ()),
) -> float | None:
    """One draw of the largest ``R(f)`` over the members ``f`` of an ordinary u-group.

    The system is the u-group's parent: its other children are single
    blocks, arranged as its kind allows (an s-group in order, an r-group in
    order or reversed, a u-group in any order), and the u-group's ``k``
    children are blocks in a uniform random order.  Draws are conditioned
    on what the data show: `k_demos` distinct sequences, the u-group prime
    with ``k`` children, the parent of the same kind and size; the
    statistic is the largest ``R`` over the u-group's first `leaves`
    members (the leaf children, which are the candidates in the data).
    With `weights` (from :func:`_lazy_weights`: the u-group's children's,
    the parent's children's, ``()`` for uniform), u-groups run their
    children as lazy traversal does (:func:`_weighted_order`).
    """
    kind_q, kq, where, k, n_leaves = shape
    n_q = kq - 1
    n = n_q + k
    possible = math.factorial(min(k, 12)) * (
        math.factorial(min(kq, 12)) if kind_q == U else (2 if kind_q == R else 1)
    )
    if k_demos > possible:
        return None
    inner_w, outer_w = weights  # as _lazy_weights gives them
    for _ in range(1000):
        seqs: list[list[int]] = []
        distinct: set[tuple[int, ...]] = set()
        while len(seqs) < k_demos:
            outer = list(range(kq))
            if kind_q == R and rng.random() < 0.5:
                outer.reverse()
            elif kind_q == U:
                if outer_w:
                    outer = _weighted_order(outer_w, rng)
                else:
                    rng.shuffle(outer)
            if inner_w:
                inner = _weighted_order(inner_w, rng)
            else:
                inner = list(range(k))
                rng.shuffle(inner)
            d = _spliced(outer, where, n_q, inner)
            if tuple(d) not in distinct:
                distinct.add(tuple(d))
                seqs.append(d)
        index = [0] * n
        for i, a in enumerate(seqs[0]):
            index[a] = i
        rel = [[index[a] for a in d] for d in seqs]
        t = tree_of(rel)
        leaves = [index[n_q + x] for x in range(k)]
        lo, hi = min(leaves), max(leaves)
        if hi - lo + 1 != k:
            continue
        v = leaves[0]
        while v >= 0 and not (t.start[v] == lo and t.end[v] == hi):
            v = t.parent[v]
        if v < 0 or t.kind[v] != U or len(t.children[v]) != k:  # type: ignore[arg-type]
            continue
        q = t.parent[v]
        if kq > 1 and (q < 0 or t.kind[q] != kind_q or len(t.children[q]) != kq):  # type: ignore[arg-type]
            continue
        total = math.log2(count_tree(t) / k)
        best = 0.0
        for x in range(n_leaves):  # the most restoring leaf, as the data are judged
            f = index[n_q + x]
            rest = [[i if i < f else i - 1 for i in d if i != f] for d in rel]
            best = max(best, total - math.log2(count_tree(tree_of(rest))))
        return best
    return None  # the conditioning event is (nearly) impossible


def p_value(
    bits: float,
    k: int,
    k_demos: int,
    alpha: float,
    parent: tuple[int, int, int] | None = None,
    k_local: int | None = None,
    leaves: int | None = None,
    draws: int | None = None,
    weights: tuple[tuple[int, ...], tuple[int, ...]] = ((), ()),
) -> float:
    """The chance of restoring `bits` or more by accident (see the module notes).

    `parent` is ``(kind, children, position class)`` of the u-group's
    parent (None for the root) and `k_local` the number of distinct
    quotients of the u-group itself (default `k_demos`); `leaves` the
    number of its leaf children (default `k`), among which the most
    restoring one is judged.  Exact enough to compare with `alpha`: a
    bound when that settles it, else a simulation with a fixed seed that
    stops as soon as the answer is known (``p >= alpha``) or after
    `draws` draws (default ``max(100, 2 / alpha)``).  With `weights` (a
    candidate's ``weights``: how many actions can start each child), the
    chance under lazy traversal is simulated too, and the larger of the
    two is the answer (unless the data's structure is all but impossible
    under lazy traversal).
    """
    if bits <= 1e-9:
        return 1.0
    if leaves is None:
        leaves = k
    shape = _system(parent, k, leaves)
    limit = max(100, math.ceil(2.0 / alpha)) if draws is None else draws
    bound = min(1.0, leaves * chance_bound(k, k_demos if k_local is None else k_local))
    if bound < alpha:  # a union bound over the leaf members
        uniform: float | None = bound
    else:
        uniform = _simulated_p(bits, shape, k_demos, alpha, limit, ((), ()))

    def simulate(w: tuple[tuple[int, ...], tuple[int, ...]]) -> float | None:
        return _simulated_p(bits, shape, k_demos, alpha, limit, w)

    return _with_lazy(uniform, alpha, shape, weights, simulate)


def _with_lazy(
    uniform: float | None,
    level: float,
    shape: tuple[int, int, int, int, int],
    weights: tuple[tuple[int, ...], tuple[int, ...]],
    simulate: Callable[[tuple[tuple[int, ...], tuple[int, ...]]], float | None],
) -> float:
    """The chance under uniform arrangements, or under lazy traversal when larger.

    `uniform` is the chance under uniform arrangements (None: the
    conditioning event is all but impossible, chance 1); below `level`, the
    chance under lazy traversal, ``simulate(lazy weights)``, is found too
    unless lazy traversal arranges the u-group's children uniformly, and
    the larger of the two is the answer (``simulate`` returning None: the
    structure is all but impossible under lazy traversal, and the uniform
    chance stands).
    """
    if uniform is None:
        return 1.0
    lazy = _lazy_weights(shape, weights)
    if uniform >= level or lazy == ((), ()):
        return uniform
    found = simulate(lazy)
    return uniform if found is None else max(uniform, found)


def _simulated_p(
    bits: float,
    shape: tuple[int, int, int, int, int],
    k_demos: int,
    alpha: float,
    limit: int,
    weights: tuple[tuple[int, ...], tuple[int, ...]],
) -> float | None:
    """The share of simulated draws restoring `bits` or more (None: no draw possible)."""
    key = (*shape, k_demos, *weights[0], -1, *weights[1])
    if key not in _NULL:
        kind_q, kq, _, k, leaves = shape
        seed = 7919 * k + 104729 * kq + 31 * kind_q + 13 * leaves + k_demos
        if weights != ((), ()):
            seed = hash(key) & 0xFFFFFFFF  # ints only: the same in every process
        _NULL[key] = ([], random.Random(seed))
    values, rng = _NULL[key]
    exceed = 0
    i = 0
    while i < limit:
        if i == len(values):
            v = _simulate_one(shape, k_demos, rng, weights)
            if v is None:
                return None
            values.append(v)
        if values[i] >= bits - 1e-9:
            exceed += 1
            if (exceed + 1) / (limit + 1) >= alpha:
                return (exceed + 1) / (i + 2)
        i += 1
    return (exceed + 1) / (limit + 1)


# -- candidates ----------------------------------------------------------------------


def _child_orders(tree: Tree, v: int, positions: Sequence[Sequence[int]]) -> list[list[int]]:
    """For each demo, the indices (0..k-1) of v's children in the order it runs them."""
    kids = tree.children[v]
    assert kids is not None
    start, end = tree.start, tree.end
    out = []
    for pos in positions:
        firsts = [min(pos[start[c] : end[c] + 1]) for c in kids]
        out.append(sorted(range(len(kids)), key=firsts.__getitem__))
    return out


def candidates(tree: Tree, orders: Sequence[Sequence[int]]) -> list[Candidate]:
    """Every leaf child of a u-group of `tree`, with its restored structure.

    `orders` are the demos as reference indices of `tree`, in demo order
    (the first is the reference order itself).  The restored structure of
    a leaf ``f`` is measured on the u-group and its parent group, as the
    chance level is (``R(f)`` in the module notes): every demo read as the
    sequence of the parent's other children (as single blocks) and the
    u-group's actions, ``log2`` of the arrangements the demos allow with
    ``f`` deleted, over those the demos without ``f`` allow.
    Removing an ordinary member of a u-group can only restore structure
    among the group's other children, by chance; removing a floating
    action can also restore groups that reach out of its u-group (it broke
    its neighbours' groups in the parent), so that is what tells them
    apart.  (Inside the parent's other children nothing changes: ``f``
    never lands in one.)

    O(K (b + m)) per candidate, b the parent's children and m the size of
    the u-group; the parents' orders are shared by their u-groups.
    """
    n = tree.n
    kind, children = tree.kind, tree.children
    positions = []
    for order in orders:
        pos = [0] * n
        for p, i in enumerate(order):
            pos[i] = p
        positions.append(pos)
    parent_of = tree.parent
    starts = _first_actions(tree)
    out: list[Candidate] = []
    parent_orders: dict[int, list[list[int]]] = {}
    for v in tree.preorder:
        if kind[v] != U:
            continue
        kids = children[v]
        assert kids is not None
        leaves = [j for j, c in enumerate(kids) if kind[c] == LEAF]
        if not leaves or n <= 2:
            continue
        k = len(kids)
        lo, size = tree.start[v], tree.end[v] - tree.start[v] + 1
        # the u-group's own demos: its children (blocks) in the order each demo runs them
        # A child that is an s- or r-group is read as its own children, since
        # without f they may join the runs of their neighbours into one
        # linear group (its orientation then counts once, not once each).
        block = [0] * size
        label = [0] * k  # the block of each leaf child
        owner: list[int] = []  # the child of each block
        blocks = 0
        for j, c in enumerate(kids):
            grand = children[c]
            parts = grand if grand is not None and kind[c] != U else (c,)
            if kind[c] == LEAF:
                label[j] = blocks
            for g in parts:
                for i in range(tree.start[g], tree.end[g] + 1):
                    block[i - lo] = blocks
                owner.append(j)
                blocks += 1
        inner = []
        for order, pos in zip(orders, positions):
            first = min(pos[lo : lo + size])
            seq: list[int] = []
            for i in order[first : first + size]:
                b = block[i - lo]
                if not seq or seq[-1] != b:
                    seq.append(b)
            inner.append(seq)
        local = set()
        for seq in inner:
            quotient: list[int] = []
            for b in seq:
                if not quotient or quotient[-1] != owner[b]:
                    quotient.append(owner[b])
            local.add(tuple(quotient))
        q = parent_of[v]
        parent: tuple[int, int, int] | None = None
        own_w = tuple(1 for _ in leaves) + tuple(sorted(starts[c] for c in kids if kind[c] != LEAF))
        other_w: tuple[int, ...] = ()
        if q >= 0 and kind[q] == U:
            other_w = tuple(sorted(starts[c] for c in children[q] or () if c != v))
        if q < 0:
            systems = inner
            offset = 0
        else:
            sibs = children[q]
            assert sibs is not None
            at = sibs.index(v)
            where = 0 if kind[q] == U or at in (0, len(sibs) - 1) else len(sibs) // 2
            parent = (kind[q], len(sibs), where)
            if q not in parent_orders:
                parent_orders[q] = _child_orders(tree, q, positions)
            offset = len(sibs) - 1  # the parent's other children are single blocks
            systems = []
            for outer, own in zip(parent_orders[q], inner):
                systems.append(_spliced(outer, at, offset, own))
        distinct: list[list[int]] = []
        seen: set[tuple[int, ...]] = set()
        for sequence in systems:
            key = tuple(sequence)
            if key not in seen:
                seen.add(key)
                distinct.append(sequence)
        head = distinct[0]
        ref = [0] * len(head)
        for i, b in enumerate(head):
            ref[b] = i
        relabelled = [[ref[b] for b in seq] for seq in distinct]
        whole = math.log2(count_tree(tree_of(relabelled)))
        for j in leaves:
            rest = _without(relabelled, ref[offset + label[j]])
            bits = whole - math.log2(k) - math.log2(count_tree(tree_of(rest)))
            out.append(
                Candidate(
                    tree.names[kids[j]],
                    max(bits, 0.0),
                    k,
                    len(distinct),
                    parent,
                    len(local),
                    len(leaves),
                    (own_w, other_w),
                )
            )
    return out


def _first_actions(tree: Tree) -> list[int]:
    """For every node, how many of its actions can start it (lazy traversal's weight).

    A leaf 1, an s-group its first child's, an r-group its first and last
    child's, a u-group all its children's.  Iterative, O(n).
    """
    kind, children = tree.kind, tree.children
    out = [1] * len(kind)
    for v in reversed(tree.preorder):
        kids = children[v]
        if kids is None:
            continue
        if kind[v] == S:
            out[v] = out[kids[0]]
        elif kind[v] == R:
            out[v] = out[kids[0]] + out[kids[-1]]
        else:
            out[v] = sum(out[c] for c in kids)
    return out


def _without(orders: Sequence[Sequence[int]], f: int) -> list[list[int]]:
    """The distinct demos with action `f` removed, renumbered ``0..n-2``."""
    seen: set[tuple[int, ...]] = set()
    out = []
    for order in orders:
        seq = tuple(i if i < f else i - 1 for i in order if i != f)
        if seq not in seen:
            seen.add(seq)
            out.append(list(seq))
    return out

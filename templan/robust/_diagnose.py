"""Mistaken demos: which demo stands out from the others, and how to fix it.

For each demo ``k``, learn the model of all the *other* demos (``M_-k``) and
measure how much demo ``k`` widens it: ``b_k = log2 count(M) - log2
count(M_-k)`` bits, ``M`` the model of every demo.  A clean demo may widen
the model (it may be the only one that shows some freedom of the task), but
clean demos are exchangeable: none of them is special.  A mistaken demo (a
random order, two actions swapped) widens the model by many bits while the
others widen it by little, so the test looks at the *gap* between the
largest and the second largest widening, ``Z = b_(1) - b_(2)``; since a
mistake widens the model the others are judged against, the three widest
demos are also compared with the others judged without them (when three or
more remain), and the smaller of the two references is used.

Chance.  If every demo were a clean, uniformly drawn plan of ``M`` (the
most specific model that could have produced all of them), how large would
the gap be?  The plans of ``M`` arrange the children of every node
independently: an s-group never varies, an r-group runs forwards or
backwards with probability 1/2, a u-group of ``m`` children takes a
uniform random arrangement.  The model learned from such demos keeps every
node of ``M`` as a group, so ``b_k`` is a sum over the nodes of ``M`` of
independent per-node terms: for an r-group, 1 bit when demo ``k`` is the
only one with its orientation; for a u-group, the widening of ``m``
uniform arrangements by the ``k``-th (simulated once per ``(m, K)`` with a
fixed seed and kept).  Summing independent draws of these terms gives the
chance distribution of ``Z`` (fixed-seed draws, so answers are
reproducible: a few hundred, more to resolve a small level).  Each u-group
simulation has a few hundred draws, so its tail beyond them is unknown: when
one of its draws shows half the gap or more, the chance is not put below one
in the number of its draws.

A gap is not enough: a set of demos chosen to teach (a teaching set, or
TESTER's three demos) has one demo that carries most of the structure, and
its gap is large too.  So the demo with the largest widening is a
*suspect* only when it also looks like a mistake:

* a random order: its gap has a chance below ``alpha / 4``, it widens the
  others' model by at least ``min_bits``, and by at least half as much as a
  uniformly random permutation does (a demo chosen to teach keeps most of
  the task's groups, a random one almost none);
* a slip: one edit (a swap of two actions, or a move of one) explains it.
  Every demo pays ``log2 count`` bits for its plan, so replacing the demo
  by its best edit saves the ``K - 1`` other demos ``bits - after`` bits
  each (``after`` the widening the edit leaves), against ``log2 E`` bits to
  name one of the ``E`` possible edits: :func:`slip_evidence`.  The demo is
  a slip when that evidence is at least ``log2(K / alpha)`` bits (any of
  the K demos could have been the one) and the demo stands out: its gap has
  a chance below ``alpha / 4``, or (with five demos or more) the evidence
  makes up for a larger chance,
  ``log2(1 / chance) + evidence - log2 K >= 2 log2(1 / alpha)`` (were the
  chance uniform and ``2^evidence / K`` a likelihood ratio, clean demos
  would pass with probability at most ``alpha^2 (1 + ln(1 / alpha))``).
  With a chance below ``alpha / 4`` and five demos or more, an edit that
  removes at least 2 bits and 80% of the widening, or all but the widest of
  the others', also makes a slip.  (The levels were ``alpha`` before: a
  test at the level 1% sets clean demos aside in about 1% of the sets where
  the other conditions do not tell them apart, one u-group of 6 to 12
  children for instance, where clean demos are random orders of its
  children; ``benchmarks/bench_false_alarms.py`` measures this per model
  family and sampler.  With four demos or fewer, the others' model is
  learned from three or fewer and has groups by accident that a clean demo
  breaks and one edit restores, so the evidence does not make up for a gap.)
  The evidence grows with K: two neighbours traded across a group boundary
  in one of four demos is how clean demos of a task vary, in one of eleven
  it is a slip (a trade that widens the model by less than
  ``min_bits``, such as one pair reversed, is never a suspect).
  A demo that one edit fits entirely is judged as a slip, never as a random
  order.

Habits.  The evidence counts each of the other demos as an independent
uniform draw of the model, and recordings of people are not: people repeat
their habits, so the others agree with each other far more than uniform
draws would, and a valid demo that does one step elsewhere looks like a
slip.  So the others are first judged on their own model: in how many
pairs of children of its u-groups do all of them keep one order?  Uniform
draws keep a pair in order with chance ``2^(1 - K)`` (more under lazy
traversal, where a child with more first actions tends to come first; the
larger of the two is used).  When that many pairs have a chance below 1%,
the others show a habit, and the largest number of independent draws
under which the agreement has a chance of 5% or more is what they are
worth (:func:`habit_draws`; uniform and lazy draws nearly always get their
own number).  The slip evidence and the five-demo rules count those
draws; the gap's chance and the random-order test keep every demo.

All ``K`` leave-one-out models cost O(K n) together: the generators of
demos ``0..k-1`` and ``k+1..K-1`` are combined from prefix and suffix
tables.  The best edit (swap two actions, or move one) is searched for
the three widest demos at most, and only for a demo whose gap has a chance
that its largest possible evidence could make up for.
"""

from __future__ import annotations

import math
import random
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from .._intervals import build_tree, combine, demo_flips, demo_generator, identity_generator
from .._tree import LEAF, R, S, Tree, U
from ..learn import positions
from ._detect import _first_actions
from ._free import short

if TYPE_CHECKING:  # pragma: no cover
    from ..model import TEM

__all__ = ["diagnose_demos", "DemoDiagnosis", "DemoVerdict"]

Summary = tuple[list[int], list[int], list[bool]]

#: Up to this many actions, every partner position is tried for an edit
#: (O(n^2)); beyond it only the two failure positions themselves (O(n)).
_FULL_SEARCH = 1000


@dataclass(frozen=True)
class DemoVerdict:
    """What one demo breaks that all the other demos keep.

    Attributes
    ----------
    demo : int
        0-based index of the demo in the input (messages number demos from 1).
    broken : tuple of str
        The groups of the model of the other demos that this demo breaks,
        in notation (abbreviated when long), largest first.
    bits : float
        How much wider the model gets because of this demo:
        ``log2(count with it) - log2(count without it)``.
    suspect : bool
        True when the demo is named as a likely mistake.
    fix : str
        The single edit (swap two actions, or move one) that best makes the
        demo fit the others, in words; empty when none helps.
    bits_after : float
        The widening left after that edit.
    chance : float or None
        For a suspect, the chance that clean demos show a gap as large as
        its own (see :func:`diagnose_demos`); None otherwise.
    """

    demo: int
    broken: tuple[str, ...]
    bits: float
    suspect: bool = False
    fix: str = ""
    bits_after: float = 0.0
    chance: float | None = None

    @property
    def n_broken(self) -> int:
        """Number of groups broken."""
        return len(self.broken)

    def __str__(self) -> str:
        shown = ", ".join(self.broken[:5])
        if len(self.broken) > 5:
            shown += f", ... {len(self.broken)} in all"
        groups = "group" if len(self.broken) == 1 else "groups"
        text = f"demo {self.demo + 1}: breaks {len(self.broken)} {groups} the other demos keep"
        if self.broken:
            text += f": {shown}"
        if self.suspect and self.fix:
            text += f"; fix: {self.fix}"
        return text

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "demo": self.demo,
            "broken": list(self.broken),
            "bits": round(self.bits, 3),
            "suspect": self.suspect,
            "fix": self.fix,
            "bits_after": round(self.bits_after, 3),
            "chance": self.chance,
        }


@dataclass(frozen=True)
class DemoDiagnosis:
    """The verdict on every demo, the suspects, and the model without them.

    Attributes
    ----------
    verdicts : tuple of DemoVerdict
        One per demo, in input order, from the first round (all demos in).
    suspects : tuple of DemoVerdict
        The demos named as likely mistakes, in the order they were set
        aside (each judged against the demos still kept).
    model : TEM
        The model learned from the demos that are not suspects.
    full_model : TEM
        The model learned from every demo.
    """

    verdicts: tuple[DemoVerdict, ...]
    suspects: tuple[DemoVerdict, ...]
    model: TEM
    full_model: TEM = field(repr=False)

    @property
    def kept(self) -> tuple[int, ...]:
        """Indices of the demos the model is learned from."""
        out = {s.demo for s in self.suspects}
        return tuple(i for i in range(len(self.verdicts)) if i not in out)

    def __str__(self) -> str:
        if not self.suspects:
            return f"no suspect demo among {len(self.verdicts)}; model {self.model}"
        lines = [str(s) for s in self.suspects]
        lines.append(f"model without them: {self.model}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "suspects": [s.to_dict() for s in self.suspects],
            "verdicts": [v.to_dict() for v in self.verdicts],
            "model": str(self.model),
            "full_model": str(self.full_model),
        }


def broken_nodes(tree: Tree, pos: Sequence[int]) -> list[int]:
    """Groups of `tree` that the permutation `pos` breaks, largest first. O(n).

    A group is broken when its actions are not contiguous, or it is an
    s-group whose children are not in order, or an r-group whose children
    are neither in order nor exactly reversed.
    """
    n = tree.n
    kind, children, start, end = tree.kind, tree.children, tree.start, tree.end
    size = len(kind)
    first = list(pos) + [0] * (size - n)
    last = list(pos) + [0] * (size - n)
    broken = []
    for v in reversed(tree.preorder):
        kids = children[v]
        assert kids is not None
        c0 = kids[0]
        lo = first[c0]
        hi = last[c0]
        forward = backward = True
        prev = c0
        for c in kids[1:]:
            f = first[c]
            g = last[c]
            if f < lo:
                lo = f
            if g > hi:
                hi = g
            if f <= last[prev]:
                forward = False
            if g >= first[prev]:
                backward = False
            prev = c
        first[v] = lo
        last[v] = hi
        k = kind[v]
        ok = hi - lo == end[v] - start[v]
        if ok and k == S:
            ok = forward
        elif ok and k == R:
            ok = forward or backward
        if not ok:
            broken.append(v)
    broken.sort(key=lambda v: (start[v] - end[v], start[v]))
    return broken


def _summaries(pos_list: Sequence[Sequence[int]], n: int) -> list[Summary]:
    """Per-demo ``(R, L, flips)`` relative to the reference."""
    out = []
    for pos in pos_list:
        right, left = demo_generator(pos)
        out.append((right, left, demo_flips(pos)))
    return out


def _identity(n: int) -> Summary:
    right, left = identity_generator(n)
    return right, left, [False] * (n - 1)


def leave_one_out(demos: Sequence[Sequence[str]]) -> list[tuple[Tree, list[int]]]:
    """For each demo k: the tree of the other demos and demo k's positions in it.

    O(K n) for demos 1..K-1 (prefix and suffix combinations, demo 0 as
    reference) plus O(K n) for demo 0 (demo 1 as reference).
    """
    k_demos = len(demos)
    out: list[tuple[Tree, list[int]]] = []
    for ref in (0, 1):
        if ref >= k_demos:
            break
        names = tuple(demos[ref])
        n = len(names)
        index = {a: i for i, a in enumerate(names)}
        pos_list = [positions(d, index, names, k) for k, d in enumerate(demos)]
        sums = _summaries(pos_list, n)
        sums[ref] = _identity(n)
        if ref == 1:
            others = sums[1]
            for s in sums[2:]:
                others = combine(others, s)
            out.insert(0, (build_tree(names, *others, index), pos_list[0]))
            break
        prefix = [sums[0]]
        for s in sums[1:]:
            prefix.append(combine(prefix[-1], s))
        suffix: list[Summary | None] = [None] * (k_demos + 1)
        for k in range(k_demos - 1, 0, -1):
            nxt = suffix[k + 1]
            suffix[k] = sums[k] if nxt is None else combine(sums[k], nxt)
        for k in range(1, k_demos):
            nxt = suffix[k + 1]
            others = prefix[k - 1] if nxt is None else combine(prefix[k - 1], nxt)
            out.append((build_tree(names, *others, index), pos_list[k]))
    return out


def _mirror(tree: Tree) -> Tree:
    """The same model with every plan reversed (action i becomes n - 1 - i)."""
    n = tree.n
    last = n - 1
    kind = tree.kind[:]
    children: list[tuple[int, ...] | None] = [None] * n
    start = [last - tree.end[v] for v in range(len(kind))]
    end = [last - tree.start[v] for v in range(len(kind))]

    def remap(v: int) -> int:
        return last - v if v < n else v

    for v in range(n, len(kind)):
        kids = tree.children[v]
        assert kids is not None
        children.append(tuple(remap(c) for c in reversed(kids)))
    for i in range(n):
        start[i] = end[i] = i
    root = remap(tree.root)
    return Tree(tree.names[::-1], kind, children, start, end, root)


def _first_failure(tree: Tree, order: Sequence[int]) -> int | None:
    """First position of `order` (reference indices) that leaves `tree`, or None."""
    from ..execute import Executor
    from ..model import TEM

    ex = Executor(TEM._from_tree(tree))
    for p, i in enumerate(order):
        if ex._diagnose(i) is not None:
            return p
        ex._advance(i)
    return None


def _to_pos(order: Sequence[int]) -> list[int]:
    pos = [0] * len(order)
    for p, i in enumerate(order):
        pos[i] = p
    return pos


def _repair(
    tree: Tree, pos: Sequence[int], bits: float
) -> tuple[float, tuple[str, int, int] | None]:
    """The best single edit of one demo against `tree`, and the widening left.

    `bits` is how much adding the demo widens `tree`.  Edits tried: swap or
    move the action at the first position where the demo leaves the model,
    or at the first such position reading backwards, with any other
    position (up to :data:`_ALL_PAIRS` actions, every pair of positions;
    beyond 1000 actions, only those two with each other); ``("swap", i,
    j)`` or ``("move", i, j)`` (the action at position i moves to position
    j).  The few edits that leave the fewest broken groups are kept, and the
    one that leaves the least widening wins (ties: the first tried).
    O(n^2) edits of O(n) each up to :data:`_ALL_PAIRS` actions, O(n^2) up to
    1000, O(n) beyond.
    """
    from .._intervals import tree_generator
    from ..orders import count_tree

    n = len(pos)
    order = [0] * n
    for i, p in enumerate(pos):
        order[p] = i
    p_forward = _first_failure(tree, order)
    if p_forward is None:
        return bits, None
    backward = _first_failure(_mirror(tree), [n - 1 - i for i in reversed(order)])
    p_backward = n - 1 - (backward or 0)
    start_broken = len(broken_nodes(tree, pos))
    kept: list[tuple[int, int, tuple[str, int, int], list[int]]] = []
    tried: set[tuple[str, int, int]] = set()
    ends: Sequence[int] = tuple(dict.fromkeys((p_forward, p_backward)))
    if n <= _ALL_PAIRS:
        ends = (*ends, *(p for p in range(n) if p not in ends))
    partners: Sequence[int] = range(n) if n <= _FULL_SEARCH else ends
    for p in ends:
        for q in partners:
            if q == p:
                continue
            for move in (("swap", min(p, q), max(p, q)), ("move", p, q), ("move", q, p)):
                if move in tried:
                    continue
                tried.add(move)
                o = list(order)
                if move[0] == "swap":
                    o[move[1]], o[move[2]] = o[move[2]], o[move[1]]
                else:
                    o.insert(move[2], o.pop(move[1]))
                broken = len(broken_nodes(tree, _to_pos(o)))
                if broken >= start_broken:
                    continue
                kept.append((broken, len(kept), move, o))  # type: ignore[arg-type]
                if broken == 0:
                    return 0.0, move  # type: ignore[return-value]
        if len(kept) > 4 * _KEEP:
            kept = sorted(kept)[:_KEEP]
    if not kept:
        return bits, None
    summary = tree_generator(tree)
    before = math.log2(count_tree(tree))
    best_after, best_move = bits, None
    for _, _, move, o in sorted(kept)[:_KEEP]:
        ps = _to_pos(o)
        right, left = demo_generator(ps)
        s = combine(summary, (right, left, demo_flips(ps)))
        grown = build_tree(tree.names, s[0], s[1], s[2], tree.index)
        after = math.log2(count_tree(grown)) - before
        if after < best_after - 1e-9:
            best_after, best_move = after, move
    return best_after, best_move


#: Up to this many actions, edits of every pair of positions are tried.
_ALL_PAIRS = 64
#: The edits with the fewest broken groups whose widening is computed.
_KEEP = 8


# -- chance level of the gap ------------------------------------------------------------

#: Per (m, K): leave-one-out widenings of K uniform arrangements of m blocks
#: (one tuple of K values per simulated draw; fixed seeds, so reproducible).
_U_POOL: dict[tuple[int, int], list[tuple[float, ...]]] = {}

#: Simulated draws of the gap per call (the p-value's resolution is 1/(1+_DRAWS)),
#: at least; a smaller level gets more draws (:data:`_RESOLUTION`).
_DRAWS = 400
#: Draws enough that a chance just below the level is this many exceedances.
_RESOLUTION = 10
#: At most this many draws per call.
_MAX_DRAWS = 8000


#: :func:`_u_pool` simulates nothing when its draws would keep, in all, fewer
#: runs of blocks together than this (every widening is then 0).
_NO_RUN = 1e-4


def _u_pool(m: int, k_demos: int) -> list[tuple[float, ...]]:
    """Leave-one-out widenings of `k_demos` uniform arrangements of `m` blocks."""
    from ..orders import count_tree
    from ._detect import tree_of

    key = (m, k_demos)
    pool = _U_POOL.get(key)
    if pool is not None:
        return pool
    size = 256 if m * k_demos * k_demos <= 20_000 else 64
    if (m - 1) * (2 / m) ** (k_demos - 2) * size < _NO_RUN:
        # K - 1 uniform arrangements of m blocks keep two blocks next to each
        # other with chance about (m - 1) (2 / m)^(K - 2), and larger runs are
        # rarer still: when the whole pool would hold under 1e-4 of them, every
        # widening is 0 (checked by simulation for every m <= 60, K <= 11).
        pool = [(0.0,) * k_demos] * size
        _U_POOL[key] = pool
        return pool
    rng = random.Random(7919 * m + 104729 * k_demos)
    base = list(range(m))
    pool = []
    for _ in range(size):
        seqs = []
        for _ in range(k_demos):
            d = base[:]
            rng.shuffle(d)
            seqs.append(d)
        full = math.log2(count_tree(tree_of(seqs)))
        vec = []
        for k in range(k_demos):
            others = seqs[:k] + seqs[k + 1 :]
            index = [0] * m
            for i, a in enumerate(others[0]):
                index[a] = i
            rel = [[index[a] for a in d] for d in others]
            vec.append(full - math.log2(count_tree(tree_of(rel))))
        pool.append(tuple(vec))
    _U_POOL[key] = pool
    return pool


def gap_chance(tree: Tree, k_demos: int, gap: float, alpha: float) -> float:
    """Chance that clean demos drawn from `tree` show a widening gap of `gap` or more.

    The demos are `k_demos` plans drawn uniformly from the model of `tree`
    (see the module notes); the gap is the largest leave-one-out widening
    minus the second largest.  Estimated from fixed-seed draws, at least
    :data:`_DRAWS` and enough to resolve `alpha` (``_RESOLUTION / alpha``,
    at most :data:`_MAX_DRAWS`), stopping early once the answer is known to
    be at least `alpha`.  O(draws * (nodes + K)).
    """
    if k_demos < 3 or gap <= 1e-9:
        return 1.0
    r_nodes = 0
    u_pools = []
    floor = 0.0  # what the u-group simulations cannot resolve
    for v in tree.preorder:
        kids = tree.children[v]
        assert kids is not None
        if tree.kind[v] == R:
            r_nodes += 1
        elif tree.kind[v] == U:
            pool = _u_pool(len(kids), k_demos)
            if any(any(x > 1e-9 for x in vec) for vec in pool):
                u_pools.append(pool)
                if _pool_gap(len(kids), k_demos) >= gap / 2:
                    floor = max(floor, 1 / (len(pool) + 1))
    single = 2.0 * k_demos / 2.0**k_demos  # one demo alone has its orientation
    rng = random.Random(1_000_003 * k_demos + 31 * r_nodes + len(u_pools))
    draws = min(_MAX_DRAWS, max(_DRAWS, math.ceil(_RESOLUTION / alpha)))
    exceed = 0
    for i in range(draws):
        b = [0.0] * k_demos
        for _ in range(r_nodes):
            if rng.random() < single:
                b[rng.randrange(k_demos)] += 1.0
        for pool in u_pools:
            vec = pool[rng.randrange(len(pool))]
            shift = rng.randrange(k_demos)  # demos are exchangeable
            for j in range(k_demos):
                b[j] += vec[(j + shift) % k_demos]
        first = second = 0.0
        for x in b:
            if x > first:
                first, second = x, first
            elif x > second:
                second = x
        if first - second >= gap - 1e-9:
            exceed += 1
            if (exceed + 1) / (draws + 1) >= alpha:
                return max(floor, (exceed + 1) / (i + 2))
    return max(floor, (exceed + 1) / (draws + 1))


#: Per (m, K): the largest gap (widest minus second widest) a draw of `_U_POOL` shows.
_POOL_GAP: dict[tuple[int, int], float] = {}


def _pool_gap(m: int, k_demos: int) -> float:
    """The largest gap among the simulated draws of a u-group of `m` children."""
    key = (m, k_demos)
    top = _POOL_GAP.get(key)
    if top is None:
        top = 0.0
        for vec in _u_pool(m, k_demos):
            ranked = sorted(vec, reverse=True)
            top = max(top, ranked[0] - ranked[1])
        _POOL_GAP[key] = top
    return top


def _fix_text(tree: Tree, pos: Sequence[int], move: tuple[str, int, int]) -> str:
    order = sorted(range(len(pos)), key=pos.__getitem__)
    a, b = tree.names[order[move[1]]], tree.names[order[move[2]]]
    if move[0] == "swap":
        return f"swap {a!r} (position {move[1]}) and {b!r} (position {move[2]})"
    return f"move {a!r} from position {move[1]} to position {move[2]}"


#: A demo far from the others looks like a random order when it widens their
#: model at least this share as much as a random permutation would.
_RANDOM_LIKE = 0.5
#: A demo one edit away from fitting: the edit removes at least this share of
#: its widening, and at least `_EDIT_BITS` bits (or leaves no more than the
#: widest of the others) ...
_EDIT_SHARE = 0.8
_EDIT_BITS = 2.0


def _edits(n: int) -> int:
    """The number of distinct single edits of a plan of `n` actions.

    Swaps of two positions, ``n (n - 1) / 2``, plus moves of one action to
    another place, ``n (n - 1)``, less the ``2 (n - 1)`` moves to a
    neighbouring place, which are swaps of neighbours.
    """
    return n * (n - 1) // 2 + (n - 1) * (n - 2)


def slip_evidence(k_demos: int, n: int, bits: float, after: float) -> float:
    """Bits of evidence that a demo is one edit of a plan rather than a plan.

    ``(K - 1) (bits - after) - log2 E``.  Every demo pays ``log2 count``
    bits for its plan of the model it was drawn from.  If the demo is a
    plan, the model is the one of all `k_demos` demos; if it is a slip (one
    of E possible edits, :func:`_edits`, of a plan), the model is the one
    learned with the demo replaced by its best edit, ``bits - after`` bits
    narrower (`bits` the demo's widening, `after` what its edit leaves).  So
    the other K - 1 demos each save ``bits - after`` bits, and naming the
    edit costs ``log2 E`` (the demo's own saving is not counted: its edit
    was chosen to fit).  The evidence grows with K: with ten other demos in
    one order, a demo that reverses two of them is 1 in 2^10 as a plan and
    1 in E as a slip.  O(1).

    Examples
    --------
    >>> round(slip_evidence(11, 20, 2.0, 0.0), 2)
    10.94
    >>> slip_evidence(5, 20, 2.0, 0.0) < slip_evidence(11, 20, 2.0, 0.0)
    True
    """
    return (k_demos - 1) * (bits - after) - math.log2(_edits(n))


def _random_widening(tree: Tree, draws: int = 4) -> float:
    """The mean widening of `tree`'s model by a uniform random order (fixed seed)."""
    from ..model import TEM

    base = TEM._from_tree(tree)
    bits = math.log2(base.count())
    rng = random.Random(65537 * tree.n + draws)
    total = 0.0
    for _ in range(draws):
        order = list(tree.names)
        rng.shuffle(order)
        grown = base.copy()
        grown.add(order)
        total += math.log2(grown.count()) - bits
    return total / draws


def _widenings(
    demos: Sequence[Sequence[str]], full_bits: float
) -> list[tuple[Tree, list[int], float]]:
    """Per demo: the others' tree, the demo's positions in it, and its widening."""
    from ..orders import count_tree

    return [
        (tree, pos, full_bits - math.log2(count_tree(tree))) for tree, pos in leave_one_out(demos)
    ]


# -- habits: how many independent draws the demos are worth --------------------------

#: The children of a u-group are compared pairwise up to this many: bit sets of
#: m bits per child, O(K m) operations on them (O(K m^2 / 64) word steps), and
#: m of them kept (2 MB at the limit).  Until 2026-12-18 the limit was 64, the
#: pairs compared one by one in Python (O(K m^2) steps).
_HABIT_PAIRS = 4096
#: The demos show a habit when as many draws as there are demos would show their
#: agreement with a chance below this ...
_HABIT_SEEN = 0.01
#: ... and then they are worth the most draws that show it with at least this chance.
_HABIT_LEVEL = 0.05


def _child_orders(
    tree: Tree, pos_list: Sequence[Sequence[int]]
) -> list[tuple[int, list[tuple[int, ...]]]]:
    """Per u-group `v` of `tree`: ``(v, the order of its children in each demo)``. O(K n)."""
    n = tree.n
    kind, children = tree.kind, tree.children
    size = len(kind)
    u_nodes = [v for v in tree.preorder if kind[v] == U]
    out: list[list[tuple[int, ...]]] = [[] for _ in u_nodes]
    if not u_nodes:
        return []
    bottom_up = list(reversed(tree.preorder))
    for pos in pos_list:
        first = list(pos) + [0] * (size - n)
        for v in bottom_up:
            kids = children[v]
            assert kids is not None
            first[v] = min(first[c] for c in kids)
        for slot, v in enumerate(u_nodes):
            kids = children[v]
            assert kids is not None
            starts = [first[c] for c in kids]
            out[slot].append(tuple(sorted(range(len(kids)), key=starts.__getitem__)))
    return list(zip(u_nodes, out))


def _poisson_tail(mean: float, at_least: int) -> float:
    """P(Poisson(mean) >= at_least)."""
    if at_least <= 0:
        return 1.0
    if mean <= 0.0:
        return 0.0
    term = math.exp(-mean)
    below = 0.0
    for x in range(at_least):
        below += term
        term *= mean / (x + 1)
    return max(0.0, 1.0 - below) if below < 0.999999 else _poisson_upper(mean, at_least)


def _poisson_upper(mean: float, at_least: int) -> float:
    """P(Poisson(mean) >= at_least), summed upwards (for a small tail)."""
    log_term = -mean + at_least * math.log(mean) - math.lgamma(at_least + 1)
    total = 0.0
    x = at_least
    while True:
        term = math.exp(log_term)
        total += term
        if term < 1e-18 * total or x > at_least + 10_000:
            return min(1.0, total)
        x += 1
        log_term += math.log(mean / x)


def _pair_draws(
    agree: int,
    shares: Sequence[float],
    k_demos: int,
    level: float,
    seen: float = _HABIT_SEEN,
    times: Sequence[int] | None = None,
) -> int:
    """The most independent draws that `agree` unanimous pairs of children allow.

    `shares` holds, per pair of children of a u-group, the chance that the
    first comes before the second in one draw (1/2 for uniform
    arrangements; ``w_a / (w_a + w_b)`` under lazy traversal, ``w`` the
    number of actions that can start a child); with `times`, ``shares[i]``
    stands for ``times[i]`` pairs.  The pair is in the same
    order in ``k`` independent draws with chance ``p^k + (1 - p)^k`` (at
    least ``2^(1 - k)``, the uniform one, so this covers both ways of
    drawing).  When `k_demos` draws show `agree` or more unanimous pairs
    with a chance of at least `seen`, there is no habit to see and the
    answer is `k_demos`; otherwise it is the largest ``k < k_demos`` under
    which they have a chance of at least `level` (a Poisson tail with the
    sum of those chances as its mean: no smaller than the exact tail above
    the mean, so never fewer draws than the data allow).
    """
    many = [1] * len(shares) if times is None else times

    def mean(k: int) -> float:
        return sum(c * (p**k + (1.0 - p) ** k) for p, c in zip(shares, many))

    if _poisson_tail(mean(k_demos), agree) >= seen:
        return k_demos
    for k in range(k_demos - 1, 1, -1):
        if _poisson_tail(mean(k), agree) >= level:
            return k
    return 1


def _unanimous_pairs(orders: Sequence[Sequence[int]]) -> int:
    """How many pairs of ``0..m-1`` every order of `orders` keeps the same way.

    Each order gives, per item, the set of items after it (a bit set); the
    pairs are the bits left in the intersections over the orders.  O(K m)
    operations on sets of m bits.

    >>> _unanimous_pairs([(0, 1, 2, 3), (1, 0, 2, 3), (0, 1, 3, 2)])
    4
    """
    m = len(orders[0])
    common = [-1] * m
    for order in orders:
        after = 0
        for c in reversed(order):
            common[c] &= after
            after |= 1 << c
    return sum(x.bit_count() for x in common)


def _pair_shares(weight: Sequence[int]) -> tuple[list[float], list[int]]:
    """The chances ``w_a / (w_a + w_b)`` of all pairs of children, as distinct
    values and how many pairs have each: O(m + d^2) for d distinct weights.

    >>> _pair_shares([1, 1, 1, 3])
    ([0.5, 0.25], [3, 3])
    """
    by = Counter(weight)
    values = sorted(by)
    shares: list[float] = []
    times: list[int] = []
    for i, a in enumerate(values):
        if by[a] > 1:
            shares.append(0.5)
            times.append(by[a] * (by[a] - 1) // 2)
        for b in values[i + 1 :]:
            shares.append(a / (a + b))
            times.append(by[a] * by[b])
    return shares, times


def habit_draws(tree: Tree, pos_list: Sequence[Sequence[int]], level: float = _HABIT_LEVEL) -> int:
    """How many independent uniform draws of `tree` the demos `pos_list` are worth.

    Plans drawn uniformly from a model arrange the children of each u-group
    independently and uniformly; people repeat habits, so their demos agree
    more.  The statistic is the number of pairs of children of a u-group
    that every demo keeps in one order.  In ``k`` independent draws a pair
    does so with chance ``p^k + (1 - p)^k``, where ``p`` is the chance that
    one child comes before the other in one draw: 1/2 for uniform
    arrangements, ``w_a / (w_a + w_b)`` for lazy traversal (``w`` the
    number of actions that can start a child), which is the larger, so
    demos drawn either way are covered.  The answer is the largest ``k`` up
    to ``len(pos_list)`` under which as many unanimous pairs or more have a
    chance of at least `level`, once ``len(pos_list)`` draws would show them
    with a chance below :data:`_HABIT_SEEN` (1%; :func:`_pair_draws`):
    uniform and lazy draws get their own number in 98% to 100% of sets,
    habitual demos fewer.  Pairs of u-groups of more than
    :data:`_HABIT_PAIRS` (4,096) children are not counted.  `pos_list` are
    positions by the reference index of `tree`.  O(K n) plus O(K m) steps
    on bit sets of m bits for each u-group of m children
    (:func:`_unanimous_pairs`).

    Examples
    --------
    >>> from templan import learn
    >>> from templan.learn import positions
    >>> demos = [list("abcdefgh")] * 3 + [list("bdacfheg")] * 3   # two orders, three times
    >>> tree = learn(demos)._require()
    >>> print(learn(demos))
    <[a b c d] [e f g h]>
    >>> habit_draws(tree, [positions(d, tree.index, tree.names, None) for d in demos])
    3
    """
    k_demos = len(pos_list)
    if k_demos < 3:
        return k_demos
    groups = _child_orders(tree, pos_list)
    if not groups:
        return k_demos
    agree = 0
    shares: list[float] = []
    times: list[int] = []
    starts = _first_actions(tree)
    for v, orders in groups:
        if len(orders[0]) > _HABIT_PAIRS:
            continue
        kids = tree.children[v]
        assert kids is not None
        agree += _unanimous_pairs(orders)
        more, many = _pair_shares([starts[c] for c in kids])
        shares.extend(more)
        times.extend(many)
    if not shares:
        return k_demos
    return _pair_draws(agree, shares, k_demos, level, times=times)


#: How many of the widest demos are judged against the others without them.
_CANDIDATES = 3
#: A gap stands out on its own when its chance is below this share of `alpha`.
_STRICT = 0.25
#: Evidence of a slip makes up for a larger chance of the gap with this many demos or more.
_MADE_UP_DEMOS = 5


def _verdicts(
    demos: Sequence[Sequence[str]], min_bits: float, alpha: float, full: TEM | None = None
) -> list[DemoVerdict]:
    """One verdict per demo; at most one suspect (the demo that stands out)."""
    from ..learn import learn

    model = full if full is not None else learn(demos)
    full_bits = math.log2(model.count())
    loo = _widenings(demos, full_bits)
    widening = [w for _, _, w in loo]
    k_demos = len(demos)
    # The gap of a demo: its widening minus the largest widening among the
    # others, judged with it (as clean demos are) or without it (a mistake
    # inflates the others' widenings), whichever is smaller.
    ranked = sorted(range(k_demos), key=lambda k: (-widening[k], k))[:_CANDIDATES]
    gaps: list[tuple[float, int, float]] = []
    for k in ranked:
        if widening[k] < min_bits:
            break
        others = max((w for j, w in enumerate(widening) if j != k), default=0.0)
        rest = [d for j, d in enumerate(demos) if j != k]
        if len(rest) >= 3:  # two demos alone widen each other's model equally
            sub_bits = math.log2(_count(loo[k][0]))
            others = min(others, max(w for _, _, w in _widenings(rest, sub_bits)))
        gaps.append((widening[k] - others, k, others))
    gaps.sort(key=lambda g: (-g[0], g[1]))
    found: dict[int, tuple[float, str, float]] = {}
    floor = math.log2(k_demos / alpha)  # slip evidence needed: K demos could be the one
    both = 2 * math.log2(1 / alpha)  # the gap's and the slip's evidence together
    strict = _STRICT * alpha  # the gap's chance alone
    for gap, k, second in gaps:
        if gap <= 1e-9:
            break
        tree, pos, bits = loo[k]
        # what the demos are worth as independent uniform draws: the others,
        # judged on their own model, plus this one (habits make it fewer)
        index, names = tree.index, tree.names
        others_pos = [positions(d, index, names, j) for j, d in enumerate(demos) if j != k]
        draws = habit_draws(tree, others_pos) + 1
        most = slip_evidence(draws, tree.n, bits, 0.0)  # no edit leaves less than 0
        # the largest chance of the gap that the most evidence could make up for
        level = strict
        if draws >= _MADE_UP_DEMOS:
            level = max(strict, 2.0 ** min(0.0, most - both - math.log2(k_demos)))
        chance = gap_chance(model._require(), k_demos, gap, level)
        if chance >= level:
            continue
        after, move = _repair(tree, pos, bits)
        gain = bits - after
        evidence = slip_evidence(draws, tree.n, bits, after) if move is not None else -math.inf
        if chance < strict:
            # a random order keeps almost none of the groups: a demo that one
            # edit fits entirely is judged as a slip
            fitted = move is not None and after <= 1e-9
            random_like = not fitted and bits >= _RANDOM_LIKE * _random_widening(tree)
            # one edit explains it: the evidence for a slip, or the edit removes
            # most of its widening, or all but what the others' widest shows
            one_edit = move is not None and (
                evidence >= floor
                or (
                    draws >= _MADE_UP_DEMOS
                    and gain >= _EDIT_BITS
                    and (gain >= _EDIT_SHARE * bits or after <= second + 1e-9)
                )
            )
        else:  # a gap of some chance, made up for by strong evidence of a slip
            random_like = False
            one_edit = (
                evidence >= floor and math.log2(1 / chance) + evidence - math.log2(k_demos) >= both
            )
        if random_like or one_edit:
            fix = "" if move is None else _fix_text(tree, pos, move)
            found[k] = (after, fix, chance)
            break
    verdicts = []
    for k, (tree, pos, bits) in enumerate(loo):
        broken = broken_nodes(tree, pos) if tree.kind[tree.root] != LEAF else []
        texts = tuple(short(tree, v) for v in broken)
        if k in found:
            after, fix, chance = found[k]
            verdicts.append(DemoVerdict(k, texts, bits, True, fix, after, chance))
        else:
            verdicts.append(DemoVerdict(k, texts, bits, False, "", bits, None))
    return verdicts


def _count(tree: Tree) -> int:
    from ..orders import count_tree

    return count_tree(tree)


def diagnose_demos(
    demos: Iterable[Sequence[str]],
    *,
    max_outliers: int | None = None,
    min_bits: float = 2.0,
    alpha: float = 0.01,
    share: float | None = None,
) -> DemoDiagnosis:
    """Name the demo that stands out from the others, and how to fix it.

    For each demo, the model learned from all the *other* demos is compared
    with the model of every demo: the demo's *widening* is ``log2`` of the
    factor by which it multiplies the number of plans, and its verdict
    lists the groups of the others' model that it breaks (split apart, or
    children out of order).  A clean demo may widen the model too (it can
    be the only one to show some freedom of the task), but clean demos are
    alike: none stands out.  The demo that widens the model most is a
    *suspect* when the gap between its widening and the next widest is
    larger than clean demos drawn from the model would show by chance, and
    it looks like a mistake: either like a random order (it widens the
    others' model by at least `min_bits`, at least half as much as a random
    permutation would, with a chance of the gap below ``alpha / 4``), or
    like a slip (one edit, a swap of two actions or a move of one, explains
    it: :func:`slip_evidence` of at least ``log2(K / alpha)`` bits, with a
    chance of the gap below ``alpha / 4`` or, with five demos or more, made
    up for by the evidence; or, with five demos or more and a chance below
    ``alpha / 4``, the edit removes at least 2 bits and 80% of its widening,
    or all but the others' widest); see ``docs/robust.md``.  The slip
    evidence and the five-demo rules count the other demos as the number of
    independent draws their agreement allows (:func:`habit_draws`: fewer
    when they repeat habits, as people do), and a demo one edit fits
    entirely is never a random order.  It
    is set aside, the others are judged again without it, and so on, up to
    `max_outliers` demos.  For each suspect the verdict gives that edit as
    the suggested fix.

    Parameters
    ----------
    demos : iterable of sequence of str
        Demonstrations over the same actions (with fewer than three demos
        none can stand out, so there is no suspect).
    max_outliers : int, optional
        At most this many suspects (default: no limit).
    min_bits : float
        The least widening a suspect must cause (2 bits: it multiplies the
        number of plans by four or more).
    alpha : float
        Chance level (0.01): a gap stands out alone with a chance below
        ``alpha / 4``, or with one below 1 and slip evidence that makes up
        for it to ``2 log2(1 / alpha)`` bits; a slip needs ``log2(K /
        alpha)`` bits of evidence.
    share : None
        Deprecated, ignored (the test no longer uses it).

    Returns
    -------
    DemoDiagnosis
        ``.verdicts`` for every demo, ``.suspects`` set aside (with the
        suggested fix), ``.model`` learned without them and ``.full_model``
        learned from all.

    Raises
    ------
    DemoError
        As for :func:`templan.learn`: no demo, a bare string, or a demo
        that repeats, lacks or adds an action (with demo and position).
    ValueError
        If `max_outliers` is negative, `min_bits` negative or `alpha` not
        in (0, 1).

    Notes
    -----
    All leave-one-out models cost O(K n) together (prefix and suffix
    combinations of the demos' generators); the chance level costs up to
    4,000 draws of O(groups + K) each (at ``alpha = 0.01``; a gap that is
    not rare stops after a few), plus per-(m, K) simulations of
    u-groups kept for the process; the three widest demos are judged
    against the others without them, O(K n) each, and the others' habits
    cost O(K n + K sum of m^2) for each of them (u-groups of ``m <= 64``
    children); the best edit costs
    O(n^3) for each of them whose gap the evidence could make up for, up to
    64 actions, O(n^2) up to 1000 and O(n) beyond.
    A mistake repeated in two demos
    supports itself and is not found; a mistake that makes the demo look
    like a clean one (two neighbours of a small group swapped, widening the
    model by a bit or two) cannot be told from one.

    Examples
    --------
    >>> from templan.robust import diagnose_demos
    >>> good = [list("abcdefgh"), list("badcfehg"), list("cdabghef"), list("abcdghef"),
    ...         list("dcbahgfe")]
    >>> bad = list("abfdecgh")            # c and f swapped by mistake
    >>> result = diagnose_demos(good + [bad])
    >>> [s.demo for s in result.suspects]
    [5]
    >>> print(result.suspects[0].fix)
    swap 'f' (position 2) and 'c' (position 5)
    >>> result.suspects[0].broken[-2:]
    ('{c d}', '{e f}')
    >>> print(result.model)
    <{{a b} {c d}} {{e f} {g h}}>
    """
    import warnings

    from ..learn import learn

    if max_outliers is not None and max_outliers < 0:
        raise ValueError(f"max_outliers must be >= 0, not {max_outliers}")
    if not min_bits >= 0:
        raise ValueError(f"min_bits must be >= 0, not {min_bits}")
    if not 0 < alpha < 1:
        raise ValueError(f"alpha must be in (0, 1), not {alpha}")
    if share is not None:
        warnings.warn(
            "diagnose_demos(share=...) is deprecated and ignored: suspects are found by how"
            " far they stand out (alpha=)",
            DeprecationWarning,
            stacklevel=2,
        )
    items = materialize(demos)
    full = learn(items)  # validates, with demo and position in errors
    first = (
        _verdicts(items, min_bits, alpha, full) if len(items) >= 2 else [DemoVerdict(0, (), 0.0)]
    )
    kept = list(range(len(items)))
    suspects: list[DemoVerdict] = []
    current = first
    while max_outliers is None or len(suspects) < max_outliers:
        ranked = [v for v in current if v.suspect]
        if not ranked or len(kept) < 3:
            break
        worst = ranked[0]
        i = current.index(worst)
        suspects.append(replace(worst, demo=kept[i]))
        del kept[i]
        sub = [items[j] for j in kept]
        current = (
            [replace(w, demo=kept[j]) for j, w in enumerate(_verdicts(sub, min_bits, alpha))]
            if len(sub) >= 3
            else []
        )
    named = {s.demo for s in suspects}
    verdicts = tuple(replace(v, suspect=v.demo in named) for v in first)
    model = learn([items[j] for j in kept]) if suspects else full
    return DemoDiagnosis(verdicts, tuple(suspects), model, full)


def materialize(demos: Iterable[Sequence[str]]) -> list[tuple[str, ...]]:
    """The demos as a list of tuples (bare strings and non-sequences rejected)."""
    from ..errors import DemoError
    from ..learn import _BARE_STRING_HINT, check_sequence

    if isinstance(demos, (str, bytes)):
        raise DemoError(
            "demos must be an iterable of demos, not a bare string", hint=_BARE_STRING_HINT
        )
    try:
        iterator = iter(demos)
    except TypeError:
        raise DemoError(f"demos must be an iterable of demos, not {type(demos).__name__}") from None
    return [tuple(check_sequence(d, k)) for k, d in enumerate(iterator)]  # type: ignore[misc, arg-type]

"""Teaching under preconditions: the fewest valid demonstrations that teach a domain.

A teaching set of a model (:meth:`templan.TEM.teaching_set`) may contain
demonstrations that break the domain's preconditions: a robot cannot carry
them out and a person cannot show them.  Here every demonstration is a valid
plan of the domain.

Valid demonstrations cannot always teach the domain's model ``M``: a group
whose direction the preconditions fix is never seen reversed, and a u-group
whose children the preconditions order is never seen in another order.  The
most specific model that valid demonstrations can teach is ``M* =
learn(every valid plan)``; it has exactly the valid plans of ``M`` under the
domain (it is learned from them, and it accepts no more than ``M``), and it
equals ``M`` when ``M`` can be taught at all.  So the answer teaches ``M*``,
and lists the groups of ``M`` that it could not show, with the reason.

Two steps:

1. **M\\*, certified.**  Start from one valid plan and learn; while the
   learned model ``M_t`` keeps fewer valid plans than ``M`` (both counted
   exactly), walk to a valid plan that ``M_t`` rejects, choosing each next
   action with weight (valid completions under ``M``) - (valid completions
   under ``M_t``), and add it.  Every step breaks a constraint of ``M_t``,
   and the loop ends when the counts agree, which proves ``M_t = M*``.
2. **The fewest demos for M\\*.**  A set of plans of ``M*`` teaches it
   exactly when every r-group is seen in both directions, every r-group
   inside an r-group is seen once against its parent, and the orders of
   every u-group's children share no block of 2..k-1 children
   (``docs/teaching.md``); without preconditions 1, 2 or 3 plans suffice
   (:func:`templan.teach.teaching_set_size`), a lower bound here.  When the
   domain has few valid plans, an exhaustive search over them, pruned by
   the r-group directions, finds the proven minimum; otherwise demos are
   built one at a time, each asking for what the others have not shown yet
   (r-groups the other way, u-groups in an order that breaks the blocks
   kept so far), granted while an exact count says a valid plan still has
   them, and drawn so as to separate what the others keep together; when
   the fewest possible fall short by a requirement or two, each is redrawn
   in turn for what the others leave unshown; the valid demos of step 1,
   pruned one by one, are the fallback.  ``minimal``
   says whether the size is proven.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, NamedTuple

from .._tree import LEAF, R, S, U
from ..errors import TemplanError
from ..execute import Executor
from .budget import Budget
from .counting import _choose

if TYPE_CHECKING:  # pragma: no cover
    from ..model import TEM
    from .core import Domain
    from .planner import _Engine

__all__ = ["DomainTeachingSet", "Unshown", "teaching_set"]

#: Search every subset of the valid plans when there are at most this many.
EXACT_LIMIT = 400

#: Redraw the demos for what the others leave unshown (:func:`_repair`) when
#: the fewest possible demos fall short by at most this much: a few requirements
#: short, one redrawn demo often shows them; far short, it rarely does, and each
#: redraw costs exact counts.
_REPAIR_SHORTFALL = 2

#: The u-groups whose valid orders :func:`_order_floor` lists (k! exact counts
#: each): those of exactly this many children, the smallest that two orders
#: can teach without preconditions.
_FLOOR_CHILDREN = 4


@dataclass(frozen=True)
class Unshown:
    """A group of the domain's model that no valid demonstration can show.

    Attributes
    ----------
    group : str
        The group, in notation (abbreviated when long).
    reason : str
        Why, in words.
    """

    group: str
    reason: str

    def __str__(self) -> str:
        return f"{self.group}: {self.reason}"


class DomainTeachingSet(tuple):  # type: ignore[type-arg]
    """The demonstrations of :meth:`Domain.teaching_set`: a tuple of plans, with notes.

    Attributes
    ----------
    model : TEM
        The model the demonstrations teach: the domain's model, or, when
        some group cannot be shown by valid demonstrations, the most specific
        model with the same valid plans under the domain.
    unshown : tuple of Unshown
        The groups of the domain's model that could not be shown, and why.
    minimal : bool
        True when no fewer valid demonstrations can teach `model` (proven:
        the size meets the lower bound without preconditions or the one a
        u-group's valid orders give, or every smaller set of valid plans
        was tried).
    """

    model: TEM
    unshown: tuple[Unshown, ...]
    minimal: bool

    def __new__(
        cls,
        demos: Sequence[tuple[str, ...]],
        model: TEM,
        unshown: Sequence[Unshown],
        minimal: bool,
    ) -> DomainTeachingSet:
        self = super().__new__(cls, tuple(tuple(d) for d in demos))
        self.model = model
        self.unshown = tuple(unshown)
        self.minimal = minimal
        return self

    def __repr__(self) -> str:
        return (
            f"DomainTeachingSet({len(self)} demos, minimal={self.minimal}, "
            f"{len(self.unshown)} groups not shown)"
        )


def teaching_set(
    domain: Domain,
    *,
    max_states: int | None = None,
    max_seconds: float | None = None,
    seed: int = 0,
) -> DomainTeachingSet:
    """See :meth:`Domain.teaching_set`."""
    from ..learn import learn

    budget = Budget("teaching", max_states, max_seconds)
    eng = domain._engine()
    total = eng.count(budget)
    if total == 0:
        raise TemplanError("the domain has no valid plan, so nothing can be shown (see diagnose())")
    rng = random.Random(seed)
    model = domain._model
    # 1. M*: learn from valid plans until the learned model keeps every valid plan.
    first = next(iter(eng.plans(None, budget)))
    demos: list[tuple[str, ...]] = [first]
    learned = learn(demos)
    while True:
        sub = _with_model(domain, learned)
        if sub._engine().count(budget) == total:
            break
        demos.append(_witness(eng, sub._engine(), rng, budget))
        learned = learn(demos)
    target = learned
    unshown = _unshown(domain, model, target)
    # 2. The fewest valid demos that teach M*.
    from ..teach import teaching_set_size

    low = teaching_set_size(target)
    best, minimal = _fewest(domain, eng, target, total, low, demos, rng, budget)
    return DomainTeachingSet(best, target, unshown, minimal)


def _with_model(domain: Domain, model: TEM, after: Sequence[tuple[str, str]] = ()) -> Domain:
    """The same domain with another model (no demonstrations) and, optionally,
    more precedences: each ``(before, then)`` pair makes ``then`` run after ``before``."""
    from .core import Domain

    actions = domain._actions
    if after:
        more: dict[str, list[str]] = {}
        for before, then in after:
            more.setdefault(then, []).append(before)
        actions = {
            name: replace(a, after=a.after + tuple(more[name])) if name in more else a
            for name, a in actions.items()
        }
    return Domain(
        name=domain.name,
        model=model,
        actions=actions,
        initial=sorted(domain.initial),
        goal=sorted(domain.goal),
    )


#: Uniform draws of a valid plan tried before :func:`_witness` walks.
_WITNESS_DRAWS = 8


def _witness(eng: _Engine, sub: _Engine, rng: random.Random, budget: Budget) -> tuple[str, ...]:
    """A valid plan of `eng`'s domain that `sub`'s model rejects, drawn uniformly.

    First by rejection: up to :data:`_WITNESS_DRAWS` plans drawn uniformly
    from the domain's valid plans (O(n) each once counted), the first one
    `sub`'s model rejects kept; that is a uniform draw from the plans `sub`
    rejects.  If all are accepted (`sub` keeps most valid plans), a walk
    draws one directly, each next action weighed by its valid completions
    under the domain minus those under `sub` (O(n) completions per step,
    each O(depth)): uniform as well, so the mixture is.
    """
    model = sub.model
    for _ in range(_WITNESS_DRAWS):
        plan = eng.sample(rng, budget)
        if not model.accepts(plan):
            return plan
    names = eng.names
    ex = Executor(eng.model)
    ex2: Executor | None = Executor(sub.model)
    index2 = sub.tree.index
    facts = eng.initial
    for _ in range(eng.n):
        options = []
        cands2 = set(sub.cands(ex2, facts)) if ex2 is not None else set()
        for x in eng.cands(ex, facts):
            c1 = eng.completions_after(ex, facts, x, budget)
            if not c1:
                continue
            y = index2[names[x]]
            c2 = sub.completions_after(ex2, facts, y, budget) if y in cands2 else 0  # type: ignore[arg-type]
            if c1 > c2:
                options.append((c1 - c2, x))
        if not options:  # pragma: no cover - the counts differ, so a witness exists
            raise AssertionError("no plan tells the models apart")
        x = _choose(rng, options)
        y = index2[names[x]]
        if ex2 is not None and y not in cands2:
            ex2 = None
        ex._advance(x)
        if ex2 is not None:
            ex2._advance(y)
        facts = (facts & ~eng.dele[x]) | eng.add[x]
    return tuple(ex._prefix)


# -- requirements -----------------------------------------------------------------------
class _Requirements:
    """What a set of plans of a model must show to teach it (see the module notes)."""

    def __init__(self, model: TEM):
        tree = model._require()
        self.tree = tree
        kind, parent = tree.kind, tree.parent
        self.rnodes = [v for v in tree.preorder if kind[v] == R]
        self.rbit = {v: i for i, v in enumerate(self.rnodes)}
        self.pairs = [
            (self.rbit[v], self.rbit[parent[v]])
            for v in self.rnodes
            if parent[v] >= 0 and kind[parent[v]] == R
        ]
        self.unodes = [v for v in tree.preorder if kind[v] == U]

    def signature(self, plan: Sequence[str]) -> tuple[int, tuple[tuple[int, ...], ...]]:
        """(direction bits of the r-groups, order of every u-group's children) of a plan."""
        tree = self.tree
        index = tree.index
        pos = [0] * tree.n
        for i, a in enumerate(plan):
            pos[index[a]] = i
        first = [0] * len(tree.kind)
        for x in range(tree.n):
            first[x] = pos[x]
        for v in tree.postorder():
            first[v] = min(first[c] for c in tree.children[v])  # type: ignore[union-attr]
        bits = 0
        for v, i in self.rbit.items():
            kids = tree.children[v]
            assert kids is not None
            if first[kids[0]] > first[kids[-1]]:
                bits |= 1 << i
        orders = []
        for v in self.unodes:
            kids = tree.children[v]
            assert kids is not None
            ranked = sorted(range(len(kids)), key=lambda j: first[kids[j]])
            orders.append(tuple(ranked))
        return bits, tuple(orders)

    def r_short(self, sigs: Sequence[int]) -> int:
        """How many r-groups the direction bits `sigs` show one way only, plus how
        many r-groups in an r-group they never run against it (0: all shown)."""
        every = (1 << len(self.rnodes)) - 1
        anded = every
        ored = 0
        for b in sigs:
            anded &= b
            ored |= b
        short = bin(anded).count("1") + bin(every & ~ored).count("1")
        for c, p in self.pairs:
            short += len({(b >> c & 1) ^ (b >> p & 1) for b in sigs}) < 2
        return short

    def r_ok(self, sigs: Sequence[int]) -> bool:
        """Every r-group both ways, every r-group in an r-group once against it."""
        return self.r_short(sigs) == 0


def _prime(orders: Sequence[tuple[int, ...]]) -> bool:
    """No block of 2..k-1 children kept together in every order."""
    return next(_kept_blocks(orders), None) is None


def _teaches(req: _Requirements, sigs: Sequence[tuple[int, tuple[tuple[int, ...], ...]]]) -> bool:
    if not req.r_ok([s[0] for s in sigs]):
        return False
    return all(_prime([s[1][j] for s in sigs]) for j in range(len(req.unodes)))


def _fewest(
    domain: Domain,
    eng: _Engine,
    target: TEM,
    total: int,
    low: int,
    demos: list[tuple[str, ...]],
    rng: random.Random,
    budget: Budget,
) -> tuple[list[tuple[str, ...]], bool]:
    """The fewest valid plans that teach `target`, and whether that is proven."""
    from ..learn import learn

    req = _Requirements(target)
    if total <= EXACT_LIMIT:
        plans = list(eng.plans(None, budget))
        sigs = [req.signature(p) for p in plans]
        for size in range(low, len(demos) + 1):
            found = _exhaustive(req, sigs, plans, target, size, budget)
            if found is not None:
                return [plans[i] for i in found], True
        return demos, True  # pragma: no cover - step 1's demos teach it
    floor: list[int] = []  # the proven bound, worked out once if needed

    def bound(at_least: int) -> int:
        if not floor:
            floor.append(_order_floor(domain, target, req, low, at_least, budget))
        return floor[0]

    built = _construct(domain, target, req, low, rng, budget, bound=bound)
    if built is not None and len(built) < len(demos):
        demos = built
    pruned = list(demos)
    i = 0
    while i < len(pruned):
        rest = pruned[:i] + pruned[i + 1 :]
        if rest and learn(rest) == target:
            pruned = rest
        else:
            i += 1
    return pruned, len(pruned) == low or (bool(floor) and len(pruned) <= floor[0])


def _order_floor(
    domain: Domain, target: TEM, req: _Requirements, low: int, at_least: int, budget: Budget
) -> int:
    """A proven lower bound on the valid demos that teach `target`: at least `low`.

    Every demo orders a u-group's children in one of the orders some valid
    plan gives them (its *valid orders*), and the demos teach the u-group
    only if their orders keep no block of 2..k-1 children together
    (:func:`_prime`); so no teaching set is smaller than the fewest valid
    orders that do.  The valid orders of each u-group of
    :data:`_FLOOR_CHILDREN` children are found by one exact count per
    order (the group fixed in that order, :func:`_fix_orders`); a group
    stops as soon as its valid orders so far hold `low` or fewer that keep
    no block (it can prove no more than `low`), and the search stops once
    the bound reaches `at_least` (what the caller has already).  Without
    preconditions every order is valid and two suffice, so the bound is
    `low`; with them a group may have so few valid orders that it needs
    every one (four, for four orders that each keep a different block).
    """
    tree = req.tree
    best = low
    for v in req.unodes:
        kids = tree.children[v]
        assert kids is not None
        if len(kids) != _FLOOR_CHILDREN:
            continue
        valid: list[tuple[int, ...]] = []
        fewest: int | None = None
        for order in itertools.permutations(range(len(kids))):
            budget.spend()
            sub = _with_model(domain, _fix_orders(tree, {v: [kids[i] for i in order]}))
            if not sub._engine().count(budget):
                continue
            valid.append(order)
            if any(  # a family of at most `best` orders with this one that keeps no block
                _prime((*head, order))
                for size in range(1, best)
                for head in itertools.combinations(valid[:-1], size)
            ):
                break
        else:
            for size in range(best + 1, len(valid) + 1):
                if any(_prime(c) for c in itertools.combinations(valid, size)):
                    fewest = size
                    break
        if fewest is not None and fewest > best:
            best = fewest
            if best >= at_least:
                break
    return best


def _exhaustive(
    req: _Requirements,
    sigs: list[tuple[int, tuple[tuple[int, ...], ...]]],
    plans: list[tuple[str, ...]],
    target: TEM,
    size: int,
    budget: Budget,
) -> tuple[int, ...] | None:
    """Indices of `size` plans that teach, trying every subset; None if there is none."""
    from ..learn import learn

    def teaches(chosen: tuple[int, ...]) -> bool:
        return (
            _teaches(req, [sigs[i] for i in chosen]) and learn([plans[i] for i in chosen]) == target
        )

    if size == 1:
        for i in range(len(sigs)):
            budget.spend()
            if teaches((i,)):
                return (i,)
        return None
    # The last plan must reverse every r-group that the others all run the same way:
    # bucket the plans by their r-group directions to find it without a scan.
    buckets: dict[int, list[int]] = {}
    for i, s in enumerate(sigs):
        buckets.setdefault(s[0], []).append(i)
    nr = len(req.rnodes)
    every = (1 << nr) - 1
    for head in itertools.combinations(range(len(sigs)), size - 1):
        budget.spend()
        anded, ored = every, 0
        for i in head:
            anded &= sigs[i][0]
            ored |= sigs[i][0]
        # Bits the last plan must set (all heads have 0) and clear (all have 1).
        need1 = every & ~ored
        need0 = anded
        for bits, members in buckets.items():
            if bits & need1 != need1 or bits & need0:
                continue
            for j in members:
                if j <= head[-1]:
                    continue
                if teaches((*head, j)):
                    return (*head, j)
    return None


def _apart(
    eng: _Engine, heads: Sequence[tuple[str, ...]], rng: random.Random, budget: Budget
) -> tuple[str, ...]:
    """A valid plan that avoids running next to each other what every head does.

    A block of children stays a group only if it is contiguous in every
    demonstration, so the last plan should separate what the others keep
    together: a walk that, where it can, does not follow an action by its
    neighbour in every head (each choice weighted by its valid completions,
    so no dead end is entered).
    """
    together: set[tuple[str, str]] | None = None
    for plan in heads:
        pairs = set(zip(plan, plan[1:])) | set(zip(plan[1:], plan))
        together = pairs if together is None else together & pairs
    assert together is not None
    names = eng.names
    ex = Executor(eng.model)
    facts = eng.initial
    prev: str | None = None
    for _ in range(eng.n):
        options = []
        apart = []
        for x in eng.cands(ex, facts):
            c = eng.completions_after(ex, facts, x, budget)
            if c:
                options.append((c, x))
                if prev is None or (prev, names[x]) not in together:
                    apart.append((c, x))
        x = _choose(rng, apart or options)
        ex._advance(x)
        facts = (facts & ~eng.dele[x]) | eng.add[x]
        prev = names[x]
    return tuple(ex._prefix)


def _last_directions(
    req: _Requirements, heads: Sequence[int], rng: random.Random
) -> dict[int, int]:
    """Directions (r-node -> 0/1) the last plan needs, given the others' directions."""
    nr = len(req.rnodes)
    every = (1 << nr) - 1
    anded, ored = every, 0
    for b in heads:
        anded &= b
        ored |= b
    pattern: dict[int, int] = {}
    for v, i in req.rbit.items():
        bit = 1 << i
        if not ored & bit:
            pattern[v] = 1
        elif anded & bit:
            pattern[v] = 0
    # An r-group inside an r-group must once run against its parent.
    parent = req.tree.parent
    for v in req.rnodes:
        p = parent[v]
        if p < 0 or p not in req.rbit:
            continue
        c, q = req.rbit[v], req.rbit[p]
        rel = {(b >> c & 1) ^ (b >> q & 1) for b in heads}
        if len(rel) == 1:
            want = 1 - rel.pop()
            pv = pattern.get(p)
            if pv is None:
                pv = rng.randrange(2)
                pattern[p] = pv
            pattern[v] = pv ^ want
    return pattern


def _fix_orders(tree: object, fixed: dict[int, list[int]]) -> TEM:
    """The model with each group in `fixed` turned into an s-group in the given order."""
    from .._tree import Tree
    from ..notation import parse

    assert isinstance(tree, Tree)
    kind, children, names = tree.kind, tree.children, tree.names
    brackets = {S: ("<", ">"), R: ("{", "}"), U: ("[", "]")}
    parts: list[str] = []
    stack: list[tuple[int, str]] = [(tree.root, "")]
    while stack:
        v, closing = stack.pop()
        if v < 0:
            parts.append(closing)
            continue
        if kind[v] == LEAF:
            parts.append(names[v])
            continue
        order = fixed.get(v)
        if order is not None:
            opening, close = "<", ">"
            kids: Sequence[int] = order
        else:
            opening, close = brackets[kind[v]]
            kids = children[v]  # type: ignore[assignment]
        parts.append(opening)
        stack.append((-1, close))
        for c in reversed(kids):
            stack.append((c, ""))
    return parse(" ".join(parts))


def _blocks_kept(orders: Sequence[tuple[int, ...]]) -> list[frozenset[int]]:
    """Blocks of 2..k-1 children contiguous in every order (what still needs breaking)."""
    return list(_kept_blocks(orders))


def _kept_blocks(orders: Sequence[tuple[int, ...]]) -> Iterator[frozenset[int]]:
    """The blocks of :func:`_blocks_kept`, one at a time (smallest first)."""
    k = len(orders[0])
    first = orders[0]
    where = [_places(order) for order in orders[1:]]  # the first keeps its runs together
    for size in range(2, k):
        for start in range(k - size + 1):
            block = first[start : start + size]
            if all(_together(w, block) for w in where):
                yield frozenset(block)


def _together(pos: Sequence[int], block: Sequence[int] | frozenset[int]) -> bool:
    """Are the children `block` next to each other, `pos[c]` the place of child c?"""
    at = [pos[c] for c in block]
    return max(at) - min(at) == len(at) - 1


def _places(order: Sequence[int]) -> list[int]:
    """``pos[c]``: the place of child c in `order` (of the children 0..k-1)."""
    pos = [0] * len(order)
    for i, c in enumerate(order):
        pos[c] = i
    return pos


def _breaks(order: Sequence[int], blocks: Sequence[frozenset[int]]) -> int:
    """How many of `blocks` are not contiguous in `order`."""
    pos = _places(order)
    return sum(1 for b in blocks if not _together(pos, b))


def _order_wishes(
    k: int, orders: Sequence[tuple[int, ...]], rng: random.Random
) -> list[tuple[int, ...]]:
    """Orders of k children that break blocks the `orders` keep, those that break most first.

    Up to 24 of them for 3 or 4 children (every order), 6 for 5 or 6: each
    refused order costs an exact count of the domain, so the list is long
    only where it is cheap to try.
    """
    many = 24 if k <= 4 else 6
    if k > 6:
        # Fixing many children to one order is rarely possible under
        # preconditions; the last draw keeps them apart instead (_apart).
        return []
    blocks = _blocks_kept(orders)
    if not blocks:
        return []
    if k <= 4:
        pool = list(itertools.permutations(range(k)))
    else:
        pool = []
        for _ in range(48):
            p = list(range(k))
            rng.shuffle(p)
            pool.append(tuple(p))
    rng.shuffle(pool)
    pool.sort(key=lambda o: -_breaks(o, blocks))
    return [o for o in pool[:many] if _breaks(o, blocks)]


def _construct(
    domain: Domain,
    target: TEM,
    req: _Requirements,
    low: int,
    rng: random.Random,
    budget: Budget,
    tries: int = 6,
    bound: Callable[[int], int] | None = None,
) -> list[tuple[str, ...]] | None:
    """Build valid demos one at a time, each fixing what the others have not shown.

    Each new demo wishes every r-group the way it has not run yet and every
    u-group's children in an order that breaks the blocks the others kept
    together; the wishes are granted one by one while the domain still has
    a valid plan with them (an exact count), and the demo is drawn uniformly
    from the plans that remain.  Up to `tries` constructions, stopping at
    the first of `low` demos, or once the best is at the proven bound that
    ``bound(size)`` gives (:func:`_order_floor`, asked for only when a
    construction falls short of `low`).
    """
    from ..learn import learn

    teng = _with_model(domain, target)._engine()
    best: list[tuple[str, ...]] | None = None
    for _attempt in range(tries):
        demos = [teng.sample(rng, budget)]
        sigs = [req.signature(demos[0])]
        while not (_teaches(req, sigs) and learn(demos) == target):
            if len(demos) >= (len(best) - 1 if best else low + 3):
                demos = []
                break
            if (
                len(demos) == low
                and _shortfall(req, sigs) <= _REPAIR_SHORTFALL
                and _repair(domain, target, req, demos, sigs, rng, budget)
            ):
                break
            last = len(demos) == low - 1
            demo = _next_demo(domain, target, req, demos, sigs, rng, budget, last=last)
            demos.append(demo)
            sigs.append(req.signature(demo))
        if demos and (best is None or len(demos) < len(best)):
            best = demos
        if best is not None and len(best) == low:
            break
        if best is not None and bound is not None and bound(len(best)) >= len(best):
            break  # proven: no fewer valid demos can teach it
    return best


def _shortfall(req: _Requirements, sigs: Sequence[tuple[int, tuple[tuple[int, ...], ...]]]) -> int:
    """How much `sigs` still fail to show: r-groups seen one way only, r-groups in an
    r-group never run against it, and blocks of u-group children kept together.

    Zero exactly when :func:`_teaches` holds for the signatures.

    >>> from templan import parse
    >>> req = _Requirements(parse("<{a b} [c d e]>"))
    >>> one, two = req.signature("a b c d e".split()), req.signature("a b e c d".split())
    >>> _shortfall(req, [one, two])  # {a b} one way only; c d kept together
    2
    >>> _shortfall(req, [one, two, req.signature("b a d e c".split())])
    0
    """
    short = req.r_short([b for b, _ in sigs])
    for j in range(len(req.unodes)):
        short += len(_blocks_kept([s[1][j] for s in sigs]))
    return short


def _repair(
    domain: Domain,
    target: TEM,
    req: _Requirements,
    demos: list[tuple[str, ...]],
    sigs: list[tuple[int, tuple[tuple[int, ...], ...]]],
    rng: random.Random,
    budget: Budget,
    rounds: int = 2,
) -> bool:
    """Redraw the demos one at a time, each for what the others leave unshown.

    A demo drawn early was drawn without knowing what the later ones would
    show, so with the others fixed it may be the one that leaves a requirement
    open.  Each demo in turn is redrawn by :func:`_next_demo` given the
    others and kept when the set falls short by no more than before (a
    sideways move lets a stuck set change); `demos` and `sigs` are updated in
    place.  True when the set teaches `target`.
    """
    from ..learn import learn

    short = _shortfall(req, sigs)
    for _ in range(rounds):
        for i in range(len(demos)):
            others, osigs = demos[:i] + demos[i + 1 :], sigs[:i] + sigs[i + 1 :]
            demo = _next_demo(domain, target, req, others, osigs, rng, budget, last=True)
            sig = req.signature(demo)
            trial = osigs[:i] + [sig] + osigs[i:]
            now = _shortfall(req, trial)
            if now > short:
                continue
            demos[i], sigs[i], short = demo, sig, now
            if now == 0 and learn(demos) == target:
                return True
    return False


def _next_demo(
    domain: Domain,
    target: TEM,
    req: _Requirements,
    demos: Sequence[tuple[str, ...]],
    sigs: Sequence[tuple[int, tuple[tuple[int, ...], ...]]],
    rng: random.Random,
    budget: Budget,
    last: bool = False,
) -> tuple[str, ...]:
    """A valid demo that shows what `demos` have not, as far as the domain lets it.

    With `last` (the demo that should complete the fewest possible), a refused
    u-group wish tries every order on offer, not only the best two, and
    refused wishes are tried again first: the set falls short without them.
    If it still falls short, the demo is drawn again with each block of
    u-group children the others keep together wished broken on its own
    (:func:`_block_wishes`), and the one that leaves less unshown is kept.
    """
    tree = req.tree
    kids = tree.children
    wishes: list[tuple[object, list[list[Any]]]] = []
    for v, d in _last_directions(req, [s[0] for s in sigs], rng).items():
        order = list(kids[v][::-1] if d else kids[v])  # type: ignore[index, arg-type]
        wishes.append((v, [order]))
    for j, v in enumerate(req.unodes):
        children = kids[v]
        assert children is not None
        options = _order_wishes(len(children), [s[1][j] for s in sigs], rng)
        if not last:
            options = options[:2]
        if options:
            wishes.append((v, [[children[i] for i in o] for o in options]))
    rng.shuffle(wishes)

    seen: dict[tuple[frozenset[object], frozenset[object]], _Engine | None] = {}

    def feasible(fixed: dict[object, list[Any]]) -> _Engine | None:
        orders = {v: o for v, o in fixed.items() if isinstance(v, int)}
        pairs: set[tuple[str, str]] = set()
        for key, option in fixed.items():
            if isinstance(key, int):
                continue
            assert isinstance(key, _Apart)
            order = orders.get(key.group)
            if order is not None:  # its order is wished already: it breaks the block or not
                children = kids[key.group]
                assert children is not None
                if _together(_places([children.index(c) for c in order]), key.block):
                    return None
                continue
            pairs.update(option)
        memo = (frozenset((v, tuple(o)) for v, o in orders.items()), frozenset(pairs))
        if memo not in seen:
            budget.spend()
            sub = _with_model(domain, _fix_orders(tree, orders), sorted(pairs))._engine()
            seen[memo] = sub if sub.count(budget) else None
        return seen[memo]

    fixed, sub = _grant(wishes, feasible)
    for _ in range(2 if last else 0):  # a wish refused after others may go first instead
        failed = [w for w in wishes if w[0] not in fixed]
        if not failed:
            break
        wishes = failed + [w for w in wishes if w[0] in fixed]
        again, sub2 = _grant(wishes, feasible)
        if len(again) > len(fixed):
            fixed, sub = again, sub2
    if sub is None:
        sub = feasible(fixed)
        assert sub is not None  # the empty wish list leaves the target's valid plans
    demo = _apart(sub, demos, rng, budget)
    if not last:
        return demo
    short = _shortfall(req, [*sigs, req.signature(demo)])
    if not short:
        return demo
    # Still short: wish each block the others keep broken on its own, on top of
    # the wishes granted, and keep the demo that leaves less unshown.
    apart = _block_wishes(req, sigs, rng)
    if not apart:
        return demo
    fixed, sub = _grant(apart, feasible, fixed, sub)
    assert sub is not None
    other = _apart(sub, demos, rng, budget)
    return other if _shortfall(req, [*sigs, req.signature(other)]) < short else demo


class _Apart(NamedTuple):
    """The key of a wish of :func:`_block_wishes`: break `block` of `group`'s children."""

    group: int
    block: frozenset[int]


def _block_wishes(
    req: _Requirements,
    sigs: Sequence[tuple[int, tuple[tuple[int, ...], ...]]],
    rng: random.Random,
    per_group: int = 12,
    options: int = 4,
) -> list[tuple[object, list[list[Any]]]]:
    """Wishes that break, one block at a time, what the demos keep together.

    A block of a u-group's children that every demo so far keeps together
    is broken by any order that runs another child between two of its
    members: two precedences (``x`` before ``c`` before ``y``, between an
    action of each: siblings run whole, so one action stands for its
    child).  That asks far less of the preconditions than fixing the order
    of every child: it is wished after the orders, so it counts where no
    wished order is granted (more than six children, or every wished order
    refused with the others granted).  Each wish is one block, smallest
    first, with a few such choices of ``x``, ``c`` and ``y``; only the demo
    that should complete the fewest possible, and only when drawn without
    them it leaves something unshown (each refused wish costs a count).

    >>> from templan import parse
    >>> req = _Requirements(parse("[a b c d]"))
    >>> sigs = [req.signature("a b c d".split()), req.signature("b a d c".split())]
    >>> [sorted(key.block) for key, _ in _block_wishes(req, sigs, random.Random(0))]
    [[0, 1], [2, 3]]
    """
    tree = req.tree
    kind, kids, names = tree.kind, tree.children, tree.names
    out: list[tuple[object, list[list[Any]]]] = []
    for j, v in enumerate(req.unodes):
        children = kids[v]
        assert children is not None
        rep = []
        for c in children:  # an action of each child: its first leaf
            while kind[c] != LEAF:
                c = kids[c][0]  # type: ignore[index]
            rep.append(names[c])
        k = len(children)
        for block in itertools.islice(_kept_blocks([s[1][j] for s in sigs]), per_group):
            inside = sorted(block)
            outside = [c for c in range(k) if c not in block]
            choices: list[list[Any]] = []
            for _ in range(options):
                x, y = rng.sample(inside, 2)
                c = rng.choice(outside)
                choice = [(rep[x], rep[c]), (rep[c], rep[y])]
                if choice not in choices:
                    choices.append(choice)
            out.append((_Apart(v, block), choices))
    return out


def _grant(
    wishes: Sequence[tuple[object, list[list[Any]]]],
    feasible: Callable[[dict[object, list[Any]]], _Engine | None],
    granted: dict[object, list[Any]] | None = None,
    engine: _Engine | None = None,
) -> tuple[dict[object, list[Any]], _Engine | None]:
    """Grant `wishes` in their order while a valid plan keeps every granted one.

    The result is what granting the wishes one at a time gives (each wish
    its first feasible option, in order), found by halves: a run of wishes
    whose first options are feasible together is granted with one count, so
    a few conflicting wishes among many cost O(conflicts * log(wishes))
    counts instead of one per wish.  Wishes are granted on top of `granted`
    (whose engine is `engine`, if known).  Returns the granted wishes and the
    engine of the last feasible check (None when it is not known).
    """
    fixed: dict[object, list[Any]] = dict(granted or {})
    last = engine
    # A stack of runs (lo, hi) of wishes still to grant, leftmost on top.
    stack = [(0, len(wishes))]
    while stack:
        lo, hi = stack.pop()
        if lo >= hi:
            continue
        trial = {**fixed, **{v: options[0] for v, options in wishes[lo:hi]}}
        sub = feasible(trial)
        if sub is not None:
            fixed, last = trial, sub
            continue
        if hi - lo > 1:
            mid = (lo + hi) // 2
            stack.append((mid, hi))
            stack.append((lo, mid))
            continue
        v, options = wishes[lo]
        for chosen in options[1:]:
            trial = {**fixed, v: chosen}
            sub = feasible(trial)
            if sub is not None:
                fixed, last = trial, sub
                break
    return fixed, last  # `last` is always the engine of `fixed` (both change together)


# -- groups that cannot be shown ------------------------------------------------------------
def _unshown(domain: Domain, model: TEM, target: TEM) -> list[Unshown]:
    """The groups of `model` that `target` (learned from valid plans) does not have."""
    from ..check import _abbreviate

    if target == model:
        return []
    tree = model._require()
    ttree = target._require()
    names = tree.names

    # Groups of the target by action set, with their kind.
    def action_set(t: object, v: int) -> frozenset[str]:
        return frozenset(t.names[x] for x in range(t.start[v], t.end[v] + 1))  # type: ignore[attr-defined]

    def child_sets(t: object, v: int) -> frozenset[frozenset[str]]:
        kids = t.children[v]  # type: ignore[attr-defined]
        return frozenset(
            frozenset([t.names[c]]) if c < t.n else action_set(t, c)  # type: ignore[attr-defined]
            for c in kids
        )

    tnode: dict[frozenset[str], int] = {}
    for v in ttree.preorder:
        tnode[action_set(ttree, v)] = v
    out = []
    rules = domain._engine().rules
    for v in tree.preorder:
        acts = action_set(tree, v)
        k = tree.kind[v]
        w = tnode.get(acts)
        got = None if w is None else ttree.kind[w]
        if got == k and child_sets(ttree, w) == child_sets(tree, v):  # type: ignore[arg-type]
            continue
        group = _abbreviate(tree, v)
        if k == R:
            allowed = rules.rdir[v]
            if allowed in (1, 2) and (v, 3 - allowed) in rules.why_dir:
                a, b = rules.why_dir[(v, 3 - allowed)]
                way = "forwards" if allowed == 1 else "backwards"
                reason = f"it only runs {way}: {names[b]} must come after {names[a]}"
            elif w is None:
                reason = "no valid plan runs it against the group around it"
            else:
                reason = "no valid plan runs it both ways (the state preconditions decide)"
        elif w is None:
            reason = "no valid plan keeps it together with the rest of its group"
        elif got == U:
            mine = child_sets(tree, v)
            kept = [c for c in ttree.children[w] if c >= ttree.n]  # type: ignore[union-attr]
            kept = [c for c in kept if action_set(ttree, c) not in mine]
            shown = ", ".join(_abbreviate(ttree, c) for c in kept[:3])
            more = f" and {len(kept) - 3} more" if len(kept) > 3 else ""
            reason = f"valid plans always keep {shown}{more} together"
        else:
            reason = f"valid plans only show it as {_abbreviate(ttree, w)}"  # type: ignore[arg-type]
        out.append(Unshown(group, reason))
    if not out:
        out.append(Unshown(_abbreviate(tree, tree.root), "the preconditions restrict its orders"))
    return out

"""Exact counting of the valid plans of a domain with state, following its structure.

A plan of a domain is an order of the model (every group contiguous) in
which the precedences hold and every action's ``requires`` facts are true
when it runs.  Counting them by a search over (executed actions, true
facts) is exponential in the number of actions.  This module counts them
by the structure instead, with three ideas:

1. **Groups are black boxes with a fact transfer.**  Because a group runs
   without interruption, all that the rest of the plan sees of it is which
   facts it reads on entry and which facts it leaves behind.  So every node
   ``v`` of the model has a *transfer*: for the facts true when it starts
   (restricted to the facts it reads), the number of its valid internal
   orders for each set of facts it leaves (restricted to the facts it
   writes that someone outside reads, or the goal needs).  A leaf's transfer
   is one entry; an s-group composes its children's transfers in order, an
   r-group in both allowed directions, and a u-group orders its children
   (3. below).  Only facts that are both read and written are kept
   (:func:`_Counter.__init__` prunes the rest, or finds the domain has no
   plan).
2. **Independent parts interleave freely.**  The children of a u-group fall
   into *components*: two children are in one component when one reads a
   fact the other writes, when they write a fact that is read later with
   different values, or when a precedence orders them.  Components do not
   see each other, so the u-group's count is the multinomial coefficient
   of the component sizes times the product of the components' counts.
   Actions that no precondition ties to anything are components of one.
3. **A state search, last, inside the smallest part that needs it, and
   with symmetry.**  Within a component the order of the children matters,
   and a memoised search over (children done, facts) counts it.  The
   component is split into *blocks* that share only a few *hub* facts (a
   gripper, a tool) and keep the rest to themselves; blocks that are
   identical up to renaming their own facts (the same pick-and-place task
   for each of fifteen parts) are interchangeable, so the search state is
   the hub facts plus the *multiset* of the blocks' progress.  Fifteen
   pick-and-place pairs sharing one gripper then take 31 states, not
   hundreds of thousands.  A child ordered with many blocks alike (a final
   step after every part) is a *hub child*, outside the blocks, and a fact
   that starts false and that one action makes true for good is read as a
   precedence, so neither hides the symmetry.

A search that grows past a few hundred states (:data:`_PRUNE_AFTER`; a
domain with no model, every order allowed) then also proves states dead
(relaxed reachability, supply and demand), splits a state into parts once
the facts tying them are settled, and searches components of single
actions on their signatures (:meth:`_Counter._gen_flat`).

Every search state is one generator frame on an explicit stack (no
recursion on the depth of the model); values are memoised by state, so
:meth:`_Counter.completions` (the number of valid completions of a
planner's prefix, used to step without dead ends and to sample uniformly)
reuses everything :meth:`_Counter.count` computed.  A :class:`Budget`
counts the states; when it runs out, the search finishes with what it has
(unexplored states count as zero), which gives a proven lower bound; a
state that would finish at zero first looks for valid completions depth
first (:meth:`_Counter._witness`), so that one unexplored part of a product
does not make the whole bound zero.

References
----------
The multinomial split of independent parts is the standard product rule
for shuffles; the symmetry reduction is orbit counting over identical
subproblems (lumping of a Markov chain by an automorphism group).
"""

from __future__ import annotations

import math
import random
import time
from bisect import bisect_left, insort
from collections.abc import Generator, Sequence
from typing import TYPE_CHECKING, Any

from .._tree import R, S, U
from ..errors import BudgetExceededError
from ..execute import _COMPLETE, _NOTHING_STARTED
from .rules import BACKWARD, FORWARD

if TYPE_CHECKING:  # pragma: no cover
    from .._tree import Tree
    from ..execute import Executor
    from .budget import Budget
    from .planner import _Engine

__all__: list[str] = []  # internal module

Value = dict[int, int]  # facts left behind (a bitmask) -> number of orders
Key = tuple[Any, ...]
_Gen = Generator[Key, Value, Value]

#: Subtrees larger than this get a type of their own (no symmetry search).
_MAX_TYPED_LEAVES = 24
#: The shape of such a subtree (sorts before every real shape).
_UNIQUE = -1
#: u-groups with more children than this, under precedences, are counted by the
#: block search rather than as linear extensions (which have no symmetry).
_BIG_U = 12
#: A component's block search runs plain for this many states, then with
#: dead-state pruning, dynamic splitting and the flat search switched on
#: (they cost more per state and only pay in large searches).
_PRUNE_AFTER = 1000
#: Components of at most this many children skip the choice of hub facts
#: (every fact the search follows is a hub fact): their search is small
#: whatever the choice, and trying the choices cost more than it.
_SMALL_COMPONENT = 6
#: A flat state lifts its readers (:meth:`_Counter._lift`) when they have at
#: least this many sub-multisets, and lifts reader kinds while their
#: sub-multisets number at most the second (a lifted state's value has one
#: entry per sub-multiset).
_MIN_LIFTED = 6
_MAX_LIFTED = 256


def _accumulate(acc: Value, value: Value, times: int) -> None:
    for out, c in value.items():
        acc[out] = acc.get(out, 0) + c * times


def _product(a: Value, b: Value) -> Value:
    if len(a) == 1 and len(b) == 1:
        (oa, ca), (ob, cb) = next(iter(a.items())), next(iter(b.items()))
        return {oa | ob: ca * cb}
    out: Value = {}
    for oa, ca in a.items():
        for ob, cb in b.items():
            o = oa | ob
            out[o] = out.get(o, 0) + ca * cb
    return out


def _parts_value(result: Value, keys: Sequence[Key]) -> _Gen:
    """`result` times the values of the independent parts `keys`, asked one by one.

    A part with no valid order makes the whole zero, and the parts after it
    are not asked.
    """
    for key in keys:
        value = yield key
        if not value:
            return {}
        result = _product(result, value)
    return result


def _multinomial(sizes: Sequence[int]) -> int:
    total = 0
    value = 1
    for s in sizes:
        total += s
        value *= math.comb(total, s)
    return value


class _UnionFind:
    __slots__ = ("parent",)

    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, x: int) -> int:
        parent = self.parent
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def union(self, a: int, b: int) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)

    def join_sharing(self, masks: Sequence[int]) -> None:
        """Join every two items whose `masks` (bit sets, one per item) share a bit."""
        first: dict[int, int] = {}
        for i, m in enumerate(masks):
            while m:
                bit = m & -m
                m ^= bit
                j = first.setdefault(bit, i)
                if j != i:
                    self.union(j, i)

    def groups(self, items: Sequence[int]) -> list[list[int]]:
        by_root: dict[int, list[int]] = {}
        for i in items:
            by_root.setdefault(self.find(i), []).append(i)
        return list(by_root.values())


class _BlockType:
    """Blocks identical up to renaming their private facts (internal).

    The search works in the coordinates of the first block of the type,
    its *representative*: child ``i`` is ``children[i]``, private fact
    ``p`` is the representative's fact ``priv[p]``.
    """

    __slots__ = (
        "add_hub",
        "add_priv",
        "children",
        "clear_hub",
        "clear_priv",
        "cons_hub",
        "dels_hub",
        "hub_pre",
        "k",
        "needs",
        "out_priv",
        "preds",
        "priv",
        "reads",
        "rest_reads",
        "rest_touch",
        "supply_hub",
        "writes",
    )

    def __init__(
        self,
        children: list[int],
        priv: list[int],
        preds: list[int],
        counter: _Counter,
        hub: int,
        hub_pre: list[int],
    ):
        self.children = children
        self.hub_pre = hub_pre  # canonical child -> hub children (bits) that must run first
        self.k = len(children)
        self.priv = priv  # canonical index -> fact bit (representative's)
        self.preds = preds  # canonical child index -> bitmask of canonical predecessors
        pbit = {bit: 1 << i for i, bit in enumerate(priv)}
        R, WL = counter.R, counter.WL
        self.reads = [R[c] for c in children]
        self.clear_hub = [WL[c] & hub for c in children]
        # For the dead-state test (_Counter._dead): the facts each child needs
        # when it starts, what it may make true (hub facts, and the
        # representative's private facts as facts), the hub facts it consumes
        # (a leaf that requires and deletes them) and those it supplies.
        need, A = counter.need, counter.A
        self.needs = [need[c] for c in children]
        self.add_hub = [A[c] & hub for c in children]
        self.add_priv = [A[c] & ~hub for c in children]
        self.cons_hub = [counter.consumes[c] & hub for c in children]
        self.supply_hub = [A[c] & ~need[c] & hub for c in children]
        self.writes = [counter.W[c] & hub for c in children]
        self.dels_hub = [counter.D[c] & hub for c in children]
        self.rest_touch: dict[int, tuple[int, int, int]] = {}
        self.clear_priv = []
        self.out_priv = []  # per child: [(fact bit, canonical bit)] it may write
        for c in children:
            pairs = [(bit, cb) for bit, cb in pbit.items() if WL[c] & bit]
            self.out_priv.append(pairs)
            m = 0
            for _, cb in pairs:
                m |= cb
            self.clear_priv.append(m)
        self.rest_reads: dict[int, int] = {}

    def hub_reads(self, done: int, keep: int) -> int:
        """Facts in `keep` that the children not in `done` read."""
        r = self.rest_reads.get(done)
        if r is None:
            r = 0
            for i, reads in enumerate(self.reads):
                if not done >> i & 1:
                    r |= reads
            r &= keep
            self.rest_reads[done] = r
        return r

    def touch(self, done: int, hub: int) -> tuple[int, int, int]:
        """Hub facts read or written, made true, made false by the children not in `done`."""
        got = self.rest_touch.get(done)
        if got is None:
            t = a = d = 0
            for i in range(self.k):
                if not done >> i & 1:
                    t |= self.reads[i] | self.writes[i]
                    a |= self.add_hub[i]
                    d |= self.dels_hub[i]
            got = (t & hub, a, d)
            self.rest_touch[done] = got
        return got

    def to_facts(self, priv: int) -> int:
        facts = 0
        bits = self.priv
        while priv:
            low = priv & -priv
            priv ^= low
            facts |= bits[low.bit_length() - 1]
        return facts


class _Component:
    """Children of a u-group that interact; their blocks and block types (internal)."""

    __slots__ = (
        "blocks",
        "const_out",
        "expanded",
        "flat",
        "hk_add",
        "hk_clear",
        "hk_cons",
        "hk_need",
        "hk_pre_blocks",
        "hk_pre_hub",
        "hk_reads",
        "hk_supply",
        "hub",
        "hubkids",
        "id",
        "kids",
        "of_type",
        "out",
        "out_dep",
        "types",
    )

    def __init__(self, cid: int, kids: list[int]):
        self.id = cid
        self.kids = kids  # child node ids of the u-group
        # Set by _Counter._build_component:
        self.hub = 0  # facts shared by several blocks (and read-only inputs)
        self.out = 0  # facts the component leaves that matter after the u-group
        self.out_dep = 0  # ... whose value depends on the order
        self.const_out = 0  # ... set to true whatever the order
        #: blocks: (type id, children in canonical order, private facts in canonical order)
        self.blocks: list[tuple[int, list[int], list[int]]] = []
        self.types: list[_BlockType] = []
        #: Every child a leaf, no hub children: the state search runs on
        #: action signatures instead (_Counter._gen_flat).
        self.flat = False
        #: States of the component expanded by the plain block search so far
        #: (see _PRUNE_AFTER).
        self.expanded = 0
        self.of_type: dict[int, list[tuple[list[int], list[int]]]] = {}  # type -> blocks
        #: Hub children: ordered by precedences with many blocks alike (a final
        #: step after every part), kept out of the blocks so that those stay
        #: alike.  Their progress is a bitmask in the search state.
        self.hubkids: list[int] = []
        self.hk_pre_hub: list[int] = []  # hub child -> hub children (bits) before it
        self.hk_pre_blocks: list[dict[int, int]] = []  # hub child -> {type: canonical mask}
        self.hk_reads: list[int] = []
        self.hk_clear: list[int] = []
        self.hk_need: list[int] = []  # facts each hub child needs when it starts
        self.hk_add: list[int] = []  # hub facts it may make true
        self.hk_cons: list[int] = []  # ... consumes (a leaf that requires and deletes)
        self.hk_supply: list[int] = []  # ... supplies (makes true, not needing them)


class _UInfo:
    __slots__ = ("comp_of", "comps", "single")

    def __init__(self) -> None:
        self.comps: list[_Component] = []
        self.comp_of: dict[int, int] = {}  # child -> component index
        self.single: list[bool] = []  # component of one child: its transfer is the value


class _SharedCounts:
    """Transfers kept across the counters of one domain's preconditions over many models.

    A node's transfer (what running its subtree from some facts leaves, and
    in how many valid orders) depends only on the subtree: its kinds and
    children in order, the actions at its leaves (so which facts it reads
    and writes, and which facts are read outside it), and the precedences
    between its own actions, which attach to its groups alone
    (:func:`~templan.domain.rules.normalise`: by lowest common ancestor).
    So two models that share a subtree share its transfers, whatever the
    rest of each model: the counters of the models of a teaching session,
    which differ from each other in a group or two, evaluate only the
    groups on the path from the changed ones to the root.

    Subtrees are named by interned keys (kind, directions an r-group may
    run, the precedence edges between a u-group's children by position,
    and the children's keys; a leaf by its action's name), so the same
    subtree gets the same name in every model.  The counters must count
    the same preconditions: the first counter attached fixes them (the
    facts kept and every action's reads and writes), and a counter of
    other preconditions is not attached (:meth:`attach` returns False).
    Only exact values are kept (not the lower bounds of a search that ran
    out of budget).  At most `limit` values are kept; beyond that the
    store starts over.
    """

    __slots__ = ("intern", "key", "limit", "values")

    def __init__(self, limit: int = 1_000_000):
        self.intern: dict[tuple[Any, ...], int] = {}
        self.values: dict[Key, Value] = {}
        self.key: tuple[Any, ...] | None = None
        self.limit = limit

    def attach(self, key: tuple[Any, ...]) -> bool:
        """May a counter whose preconditions are `key` use this store?"""
        if self.key is None:
            self.key = key
        return self.key == key

    def put(self, key: Key, value: Value) -> None:
        values = self.values
        if len(values) >= self.limit:
            values.clear()
        values[key] = value


def _store_key(key: Key, canon: list[int]) -> Key | None:
    """A counter's state `key` in a :class:`_SharedCounts` store's terms.

    The node is renamed by `canon` (the counter's :meth:`_Counter._canonical`
    names); None for a u-group component's inner state, which only its own
    counter keeps.

    >>> _store_key(("S", 2, 0, 1, 5), [7, 8, 9]), _store_key(("C", 2, 0), [7, 8, 9])
    (('S', 9, 0, 1, 5), None)
    """
    tag = key[0]
    if tag == "C" or tag == "P" or tag == "Q":
        return None
    if tag == "S":
        return ("S", canon[key[1]], *key[2:])
    return (tag, canon[key[1]], key[2])


class _Compiled:
    """One engine's preconditions compiled over another model's tree (internal).

    What :class:`_Counter` reads of an engine (per-leaf reads and writes,
    initial and goal facts, precedences and their rules), without building a
    :class:`~templan.domain.Domain` for the model: a teaching session counts
    thousands of models of one domain (:func:`count_tree`).
    """

    __slots__ = (
        "add",
        "dele",
        "goal",
        "initial",
        "prec",
        "req",
        "rules",
        "shared_counts",
        "tree",
    )

    def __init__(self, base: _Engine, tree: Tree, shared: _SharedCounts | None):
        from .rules import normalise

        where = base.tree.index
        at = [where[name] for name in tree.names]
        req, add, dele = base.req, base.add, base.dele
        self.tree = tree
        self.req = [req[i] for i in at]
        self.add = [add[i] for i in at]
        self.dele = [dele[i] for i in at]
        self.goal, self.initial = base.goal, base.initial
        index, names = tree.index, base.names
        self.prec = [(index[names[a]], index[names[b]]) for a, b in base.prec]
        self.rules = normalise(tree, self.prec)
        self.shared_counts = shared


def count_tree(base: _Engine, tree: Tree, shared: _SharedCounts | None = None) -> int:
    """The valid plans of `base`'s preconditions over the model `tree` (same actions).

    The same number as counting a domain made of `base`'s preconditions and
    the model, without making it; with `shared`, the subtrees' transfers
    are shared with every other model counted with it.  Preconditions
    without state are counted by their rules (:func:`~templan.domain.rules.count_orders`).
    """
    from .rules import count_orders

    eng = _Compiled(base, tree, shared)
    if eng.rules.zero:
        return 0
    if not base.has_state:
        counter = _alike_counter(eng, tree)
        return count_orders(tree, eng.rules) if counter is None else counter.count()
    return _Counter(eng).count()  # type: ignore[arg-type]


def _alike_counter(eng: _Compiled, tree: Tree) -> _Counter | None:
    """Without state, the structural counter where a u-group has more than
    ``_BIG_U`` children under precedences in blocks alike (as
    :attr:`_Engine.big_u`), else None: the linear extensions do then."""
    children = tree.children
    big = [v for v in eng.rules.u_preds if len(children[v]) > _BIG_U]  # type: ignore[arg-type]
    if not big:
        return None
    counter = _Counter(eng)  # type: ignore[arg-type]
    return counter if any(counter.symmetric(v) for v in big) else None


def sample_tree(
    base: _Engine, tree: Tree, rng: random.Random, shared: _SharedCounts | None = None
) -> tuple[str, ...] | None:
    """A valid plan of `base`'s preconditions over the model `tree`, drawn uniformly.

    The draw of sampling a domain made of `base`'s preconditions and the
    model (the same choices, so the same plan for the same `rng` state as
    far as the counts' dicts list their entries alike), without making it;
    with `shared`, the subtrees' transfers come from (and go to) the store
    shared with every other model counted or sampled with it, so only the
    groups no model evaluated before are counted.  None if the model has
    no valid plan.
    """
    from .planner import _sample_orders

    eng = _Compiled(base, tree, shared)
    if eng.rules.zero:
        return None
    counter = _Counter(eng) if base.has_state else _alike_counter(eng, tree)  # type: ignore[arg-type]
    if counter is None:  # precedences only, and no big u-group in blocks alike
        return _sample_orders(tree, eng.rules, {}, rng)
    plan = counter.sample(rng)
    if plan is None:
        return None
    names = tree.names
    return tuple(names[x] for x in plan)


class _Counter:
    """The structural counter of one domain (internal); memos live as long as it does."""

    def __init__(self, eng: _Engine):
        tree = eng.tree
        self.tree = tree
        self.eng = eng
        n = tree.n
        self.n = n
        kind, children = tree.kind, tree.children
        self.kind, self.children, self.parent = kind, children, tree.parent
        size = len(kind)
        req, add, dele = eng.req, eng.add, eng.dele
        goal, initial = eng.goal, eng.initial
        read = goal
        written = 0
        for x in range(n):
            read |= req[x]
            written |= add[x] | dele[x]
        dyn = read & written
        # Facts read but never written keep their initial value.
        stuck = 0
        for x in range(n):
            stuck |= req[x] & ~written & ~initial
        stuck |= goal & ~written & ~initial
        self.impossible = bool(stuck)
        rq = [req[x] & dyn for x in range(n)]
        ad = [add[x] & dyn for x in range(n)]
        de = [dele[x] & ~add[x] & dyn for x in range(n)]
        goal &= dyn
        # A fact that starts false, that one action makes true and nothing makes
        # false again is a precedence: requiring it means running after its
        # adder (``motor_in_tray`` for ``place_cover``).  As precedences such
        # facts leave the search state, and the precedences keep the symmetry
        # that shared facts would hide.
        derived: list[tuple[int, int]] = []
        deleted = 0
        for x in range(n):
            deleted |= de[x]
        m = dyn & ~initial & ~deleted
        while m:
            bit = m & -m
            m ^= bit
            adders = [x for x in range(n) if ad[x] & bit]
            if len(adders) != 1:
                continue
            a = adders[0]
            if rq[a] & bit:
                self.impossible = True  # it needs the fact before it makes it
                continue
            for x in range(n):
                if rq[x] & bit:
                    derived.append((a, x))
                    rq[x] &= ~bit
            ad[a] &= ~bit
            goal &= ~bit  # true at the end: its adder runs in every plan
            dyn &= ~bit
        self.dyn = dyn
        self.rules = eng.rules
        if derived:
            from .rules import normalise

            self.rules = normalise(tree, [*eng.prec, *derived])
            if self.rules.zero:
                self.impossible = True
        if not self.impossible and _unreachable(
            rq, ad, de, initial & dyn, goal, [*eng.prec, *derived]
        ):
            self.impossible = True
        self.derived = derived
        self.goal = goal
        self.initial = initial & dyn
        # Per node: facts read (R), written (W), possibly made true (A) / false (D).
        Rn = [0] * size
        A = [0] * size
        D = [0] * size
        for x in range(n):
            Rn[x], A[x], D[x] = rq[x], ad[x], de[x]
        post = tree.postorder()
        for v in post:
            r = a = d = 0
            for c in children[v]:  # type: ignore[union-attr]
                r |= Rn[c]
                a |= A[c]
                d |= D[c]
            Rn[v], A[v], D[v] = r, a, d
        W = [A[v] | D[v] for v in range(size)]
        # Facts read outside a node: leaves of a node are an interval of the
        # reference order, so prefix and suffix ORs of the reads give them.
        pre = [0] * (n + 1)
        for x in range(n):
            pre[x + 1] = pre[x] | rq[x]
        suf = [0] * (n + 2)
        for x in range(n - 1, -1, -1):
            suf[x] = suf[x + 1] | rq[x]
        start, end = tree.start, tree.end
        L = [0] * size  # facts live after the node: read outside it, or in the goal
        for v in range(size):
            s, e = (v, v) if v < n else (start[v], end[v])
            L[v] = pre[s] | suf[e + 1] | self.goal
        self.R, self.A, self.D, self.W, self.L = Rn, A, D, W, L
        # For the dead-state test: the facts a node needs true when it starts
        # (a leaf its requires; a group what it reads and never makes true
        # itself, since it runs without interruption) and the facts a leaf
        # consumes (requires and deletes).
        self.need = [Rn[v] if v < n else Rn[v] & ~A[v] for v in range(size)]
        self.consumes = [rq[x] & de[x] for x in range(n)] + [0] * (size - n)
        self.WL = [W[v] & L[v] for v in range(size)]
        self.leaf_out = [ad[x] & self.WL[x] for x in range(n)]
        # Plain counts of fact-free subtrees (precedences only), on demand.
        self._pc: dict[int, int] = {}
        self.budget: Budget | None = None  # the budget of the current question
        self.memo: dict[Key, Value] = {}
        self.prune_after = _PRUNE_AFTER
        #: Set while :meth:`_witness` runs: the generators' sums stop at the
        #: first successor with a valid completion (a lower bound, not a count).
        self._first = False
        #: Set while :meth:`count` runs: a nested count of a fact-free subtree
        #: (:meth:`_plain_count`) that runs out of budget gives a lower bound
        #: instead of raising, and sets `_inexact` so that nothing computed
        #: from it enters the memo (the search then finishes as out of budget).
        self._bounding = False
        self._inexact = False
        self._flat = _FlatStore()  # the blocks of the flat searches
        self._lifted: dict[tuple, _Readers] = {}  # readers lifted out of flat states
        self._uinfo: dict[int, _UInfo] = {}
        self._seq_masks: dict[tuple[int, int], list[int]] = {}
        self._sig: list[int] | None = None
        self._leaf_sig: dict[int, tuple] = {}
        # Transfers shared with the counters of other models (see _SharedCounts).
        self.shared: _SharedCounts | None = None
        self._canon: list[int] | None = None
        shared = eng.shared_counts
        if shared is not None and not self.impossible:
            names = tree.names
            facts = tuple(sorted((names[x], rq[x], ad[x], de[x]) for x in range(n)))
            if shared.attach((self.dyn, self.goal, self.initial, facts)):
                self.shared = shared

    # -- transfers --------------------------------------------------------------------
    def _transfer(self, c: int, facts: int) -> Value | Key:
        """The value of running node `c` from `facts`, or the key that has it."""
        if c < self.n:
            r = self.R[c]
            if facts & r != r:
                return {}
            return {self.leaf_out[c]: 1}
        if not self.R[c] and not self.W[c]:
            return {0: self._plain_count(c)}
        k = self.kind[c]
        f = facts & self.R[c]
        if k == S:
            return ("S", c, 0, 0, f)
        if k == R:
            return ("R", c, f)
        return ("U", c, f)

    def _plain_count(self, c: int) -> int:
        """Orders of the subtree of `c` that meet its precedences (it has no facts)."""
        from .rules import node_count

        memo = self._pc
        got = memo.get(c)
        if got is not None:
            return got
        children, tree, rules = self.children, self.tree, self.rules
        stack = [(c, False)]
        while stack:
            v, ready = stack.pop()
            if v in memo:
                continue
            kids = children[v]
            if kids is None:
                memo[v] = 1
                continue
            if not ready:
                stack.append((v, True))
                stack.extend((k, False) for k in kids if k not in memo)
                continue
            try:
                if self.kind[v] == U and v in rules.u_preds and self.symmetric(v):
                    # Many children under precedences: the block search (with
                    # symmetry and hub children) instead of linear extensions.
                    value = self.value(("U", v, 0), self.budget).get(0, 0)
                else:
                    value = node_count(tree, rules, v, self.budget)
                    for k in kids:
                        value *= memo[k]
            except (_OutOfBudget, BudgetExceededError) as out:
                if not self._bounding:
                    raise
                # Out of budget inside a count: a lower bound for `c`, kept out
                # of the memo (the nested search's own bound, when it has one).
                self._inexact = True
                low = self._plain_bound(c)
                if isinstance(out, _OutOfBudget) and v == c:
                    low = max(low, out.value.get(0, 0))
                return low
            memo[v] = value
        return memo[c]

    def _plain_bound(self, c: int) -> int:
        """A lower bound on :meth:`_plain_count` of `c` without search.

        The product over the subtree's groups of what each allows at least:
        the exact count where one is known, the directions of an r-group,
        ``k!`` for a u-group without precedences, and one order (none if
        they form a cycle) for a u-group under precedences.  O(subtree).
        """
        from math import factorial

        rules, memo, children = self.rules, self._pc, self.children
        zero = set(rules.zero_nodes)
        total = 1
        stack = [c]
        while stack:
            v = stack.pop()
            got = memo.get(v)
            kids = children[v]
            if got is not None:
                total *= got
                continue
            if kids is None:
                continue
            k = self.kind[v]
            if v in zero:
                return 0
            if k == R:
                total *= bin(rules.rdir[v]).count("1")
            elif k == U and v not in rules.u_preds:
                total *= factorial(len(kids))
            stack.extend(kids)
        return total

    def symmetric(self, v: int) -> bool:
        """Is u-group `v` big, under precedences, and made of blocks alike?

        Then the block search, which merges alike blocks, beats counting the
        linear extensions of its children (which splits independent parts
        well but sees no symmetry).
        """
        kids = self.children[v]
        if kids is None or len(kids) <= _BIG_U or v not in self.rules.u_preds:
            return False
        info = self._u_info(v)
        alike = 0
        for comp in info.comps:
            per_type: dict[int, int] = {}
            for t, _kids, _priv in comp.blocks:
                per_type[t] = per_type.get(t, 0) + 1
            for t, mult in per_type.items():
                if mult > 1:
                    alike += mult * comp.types[t].k
        # Most children in blocks that repeat: symmetry worth more than splitting.
        return 2 * alike >= len(kids)

    def _masks(self, v: int, d: int) -> list[int]:
        """Facts kept after each position of the sequence of `v` in direction `d`."""
        masks = self._seq_masks.get((v, d))
        if masks is None:
            kids = self.children[v]
            assert kids is not None
            seq = kids if d == 0 else kids[::-1]
            R = self.R
            keep = self.WL[v]
            masks = [0] * (len(seq) + 1)
            masks[-1] = keep
            r = 0
            for j in range(len(seq) - 1, -1, -1):
                r |= R[seq[j]]
                masks[j] = r | keep
            self._seq_masks[(v, d)] = masks
        return masks

    # -- generators: one per search state ---------------------------------------------
    def _gen(self, key: Key) -> _Gen:
        tag = key[0]
        if tag == "S":
            return self._gen_seq(key[1], key[2], key[3], key[4])
        if tag == "C":
            return self._gen_comp(key[1], key[2], key[3], key[4], key[5])
        if tag == "P":
            return self._gen_flat(key[1], key[2], key[3], key[4])
        if tag == "Q":
            return self._gen_lifted(key[1], key[2], key[3], key[4], key[5])
        if tag == "R":
            return self._gen_r(key[1], key[2])
        return self._gen_u(key[1], key[2])

    def _gen_seq(self, v: int, d: int, j: int, f: int) -> _Gen:
        kids = self.children[v]
        assert kids is not None
        c = kids[j] if d == 0 else kids[len(kids) - 1 - j]
        t = self._transfer(c, f)
        tc = t if isinstance(t, dict) else (yield t)
        if not tc:
            return {}
        masks = self._masks(v, d)
        keep = masks[j + 1]
        clear = ~self.WL[c]
        last = j + 1 == len(kids)
        acc: Value = {}
        first = self._first
        for o, cnt in tc.items():
            f2 = ((f & clear) | o) & keep
            if last:
                acc[f2] = acc.get(f2, 0) + cnt
            else:
                value = yield ("S", v, d, j + 1, f2)
                _accumulate(acc, value, cnt)
                if first and acc:
                    return acc
        return acc

    def _gen_r(self, v: int, f: int) -> _Gen:
        allowed = self.rules.rdir[v]
        keep = self.R[v]
        acc: Value = {}
        if allowed & FORWARD:
            _accumulate(acc, (yield ("S", v, 0, 0, f & keep)), 1)
            if acc and self._first:
                return acc
        if allowed & BACKWARD:
            _accumulate(acc, (yield ("S", v, 1, 0, f & keep)), 1)
        return acc

    def _gen_u(self, v: int, f: int) -> _Gen:
        """A u-group from its start: multinomial times the components' values."""
        info = self._u_info(v)
        result: Value = {0: _multinomial([len(comp.kids) for comp in info.comps])}
        for ci, comp in enumerate(info.comps):
            if info.single[ci]:
                t = self._transfer(comp.kids[0], f)
                value = t if isinstance(t, dict) else (yield t)
                if comp.out != self.WL[comp.kids[0]]:
                    value = _mask_value(value, comp.out)
            else:
                value = yield self._comp_key(v, comp, frozenset(), f)
            if not value:
                return {}
            result = _product(result, value)
        return result

    def _gen_comp(self, v: int, cid: int, hub: int, hd: int, blocks: tuple) -> _Gen:
        """A component of u-group `v` from the state (hub facts, hub children done, blocks).

        The first ``prune_after`` states of a component (:data:`_PRUNE_AFTER`)
        are expanded by the plain block search.  From then on, a flat
        component goes to the flat search (:meth:`_gen_flat`), and a state is
        first tested dead (:meth:`_dead`) and split into parts
        (:meth:`_split`): that costs more per state and pays only in large
        searches, so a search that ends within the first states (a model's
        groups, robot_kitting's gripper and parts) never pays it, and one
        that does not pays it on all but those few states.  Either way the
        value is the same.
        """
        comp = self._u_info(v).comps[cid]
        hubkids = comp.hubkids
        every = (1 << len(hubkids)) - 1
        if not blocks and hd == every:
            return {(hub & comp.out_dep) | comp.const_out: 1}
        if comp.expanded < self.prune_after:
            comp.expanded += 1
            prune = False
        else:
            prune = True
        if prune and comp.flat:
            return (yield from self._enter_flat(v, comp, hub, blocks))
        if prune and self._dead(comp, hub, hd, blocks):
            return {}
        if prune and hd == every and len(blocks) > 1:
            split = self._split(v, cid, comp, hub, blocks)
            if split is not None:
                result, parts = split
                return (yield from _parts_value(result, parts))
        types = comp.types
        transfer = self._transfer
        comp_hub = comp.hub
        first = self._first
        # See _gen_flat: a witness at the root stops at a successor that meets the goal.
        want = self.goal & comp.out_dep if first and v == self.tree.root else 0
        acc: Value = {}
        nb = len(blocks)
        # Hub facts read by what is left of each block, and ORs of them around
        # each position, so that a successor's kept facts cost O(1).
        reads = []
        for t, bs in blocks:
            typ = types[t]
            reads.append(typ.hub_reads(bs & ((1 << typ.k) - 1), comp_hub))
        before = [0] * (nb + 1)
        for j in range(nb):
            before[j + 1] = before[j] | reads[j]
        after = [0] * (nb + 1)
        for j in range(nb - 1, -1, -1):
            after[j] = after[j + 1] | reads[j]
        pending = comp.out_dep
        for j in range(len(hubkids)):
            if not hd >> j & 1:
                pending |= comp.hk_reads[j]
        # Hub children that may run now: their hub children done, and in every
        # block left, the children they follow done.
        for j, h in enumerate(hubkids):
            if hd >> j & 1 or comp.hk_pre_hub[j] & ~hd:
                continue
            need = comp.hk_pre_blocks[j]
            if need and any(need.get(t, 0) & ~bs & ((1 << types[t].k) - 1) for t, bs in blocks):
                continue
            tr = transfer(h, hub)
            tc = tr if isinstance(tr, dict) else (yield tr)
            hd2 = hd | 1 << j
            keep = before[nb] | comp.out_dep
            for j2 in range(len(hubkids)):
                if not hd2 >> j2 & 1:
                    keep |= comp.hk_reads[j2]
            clear = ~comp.hk_clear[j]
            for o, cnt in tc.items():
                hub2 = ((hub & clear) | (o & comp_hub)) & keep
                value = yield ("C", v, cid, hub2, hd2, blocks)
                if value:
                    _accumulate(acc, value, cnt)
                    if first and (not want or any(o & want == want for o in acc)):
                        return acc
        i = 0
        while i < nb:
            entry = blocks[i]
            m = 1
            while i + m < nb and blocks[i + m] == entry:
                m += 1
            t, bs = entry
            typ = types[t]
            k = typ.k
            full = (1 << k) - 1
            done = bs & full
            priv = bs >> k
            base = hub | typ.to_facts(priv)
            rest = blocks[:i] + blocks[i + 1 :]
            # Kept facts of the other blocks (one copy of this entry removed).
            others = pending | before[i] | after[i + 1] | (reads[i] if m > 1 else 0)
            for ci in range(k):
                if done >> ci & 1 or typ.preds[ci] & ~done or typ.hub_pre[ci] & ~hd:
                    continue
                c = typ.children[ci]
                tr = transfer(c, base)
                tc = tr if isinstance(tr, dict) else (yield tr)
                if not tc:
                    continue
                done2 = done | 1 << ci
                clear_hub = ~typ.clear_hub[ci]
                clear_priv = ~typ.clear_priv[ci]
                pairs = typ.out_priv[ci]
                if done2 == full:
                    keep = others
                else:
                    keep = others | typ.hub_reads(done2, comp_hub)
                for o, cnt in tc.items():
                    hub2 = ((hub & clear_hub) | (o & comp_hub)) & keep
                    if done2 == full:
                        blocks2 = rest
                    else:
                        p2 = priv & clear_priv
                        for bit, cb in pairs:
                            if o & bit:
                                p2 |= cb
                        new = (t, done2 | p2 << k)
                        pos = bisect_left(rest, new)
                        blocks2 = rest[:pos] + (new,) + rest[pos:]
                    value = yield ("C", v, cid, hub2, hd, blocks2)
                    if value:
                        _accumulate(acc, value, cnt * m)
                        if first and (not want or any(o & want == want for o in acc)):
                            return acc
            i += m
        return acc

    # -- flat components: a search over action signatures ---------------------------------
    def _enter_flat(self, v: int, comp: _Component, hub: int, blocks: tuple) -> _Gen:
        """A flat component's state (see :meth:`_gen_flat`) from its block state."""
        R, A, D = self.R, self.A, self.D
        comp_hub = comp.hub
        raw: list[_Sig] = []
        # Blocks alike are interchangeable: the j-th entry of a type stands
        # for the j-th block of that type, with its own private facts.
        seen: dict[int, int] = {}
        facts = hub
        for t, bs in blocks:
            typ = comp.types[t]
            k = typ.k
            j = seen.get(t, 0)
            seen[t] = j + 1
            children, priv = comp.of_type[t][j]
            p = bs >> k
            mine = 0
            for i, bit in enumerate(priv):
                mine |= bit
                if p >> i & 1:
                    facts |= bit
            mask = comp_hub | mine
            done = bs & ((1 << k) - 1)
            left = [ci for ci in range(k) if not done >> ci & 1]
            pos = {ci: i for i, ci in enumerate(left)}
            block = []
            for ci in left:
                c = children[ci]
                pm = 0
                m = typ.preds[ci] & ~done
                while m:
                    low = m & -m
                    m ^= low
                    pm |= 1 << pos[low.bit_length() - 1]
                block.append((R[c] & mask, A[c] & mask, D[c] & mask, pm))
            raw.extend(_pieces(block))
        got = self._flat.key(v, comp.id, comp.out_dep, facts, raw)
        if got is None:
            return {}
        settled, key = got
        value = (yield key) if key[4] else {0: 1}
        out = settled | comp.const_out
        return {o | out: c for o, c in value.items()}

    def _gen_flat(self, v: int, cid: int, f: int, blocks: tuple) -> _Gen:
        """A flat component from state (facts `f`, `blocks` of action signatures left).

        In a component of actions (leaves) with no private facts, an action
        is all its *signature*: the facts it requires, adds and deletes.  The
        state is the facts that may still change and the multiset of blocks
        left, a block being the signatures of actions still tied by
        precedences (a tuple of (requires, adds, deletes, predecessors in the
        tuple), named by its id in the counter's :class:`_FlatStore`, so
        `blocks` is a sorted tuple of ids).  Each state is canonical
        (:meth:`_FlatStore.key`): a fact that
        can no longer change (true with no deleter left, or false with no
        adder left) is dropped from the state and from every signature, so
        actions that differed only in settled facts become alike and merge;
        blocks whose precedences are all met fall apart into single actions.
        Then, before any successor is made: a state proved dead by relaxed
        reachability or supply and demand (:func:`_flat_dead`) counts zero,
        and a state whose blocks fall into parts that share no fact that may
        still change splits into them (multinomial of their sizes times the
        product of their values).  Values are the facts left for later
        (restricted to those that may still change; the caller adds the
        settled ones) -> number of orders, as for every state.
        """
        comp = self._u_info(v).comps[cid]
        out_dep = comp.out_dep
        store = self._flat
        info_of = store.info
        infos = [info_of(i) for i in blocks]
        if _flat_dead(f, infos):
            return {}
        nb = len(blocks)
        if nb > 1:
            groups = _parts([info.t for info in infos])
            if groups is not None:
                sizes = []
                keys = []
                for group in groups:
                    t = 0
                    size = 0
                    for i in group:
                        t |= infos[i].t
                        size += infos[i].k
                    sizes.append(size)
                    keys.append(("P", v, cid, f & t, tuple(blocks[i] for i in group)))
                return (yield from _parts_value({0: _multinomial(sizes)}, keys))
        if not self._first:
            lifted = self._lift(blocks, infos)
            if lifted is not None:
                # The lifted state runs in this frame (memoised as this state).
                writers, rd = lifted
                return rd.extract((yield from self._gen_lifted(v, cid, f, writers, rd.ids)))
        # ORs of the requires, adds and deletes of the blocks before and after
        # each position, so that a successor's live facts cost O(its block).
        before = [(0, 0, 0)] * (nb + 1)
        r0 = a0 = d0 = 0
        for j in range(nb):
            info = infos[j]
            r0 |= info.r
            a0 |= info.a
            d0 |= info.d
            before[j + 1] = (r0, a0, d0)
        after = [(0, 0, 0)] * (nb + 1)
        r0 = a0 = d0 = 0
        for j in range(nb - 1, -1, -1):
            info = infos[j]
            r0 |= info.r
            a0 |= info.a
            d0 |= info.d
            after[j] = (r0, a0, d0)
        # The signatures are restricted to the live facts of this state already.
        r0, a0, d0 = before[nb]
        live = ((a0 & ~f) | (d0 & f)) & (r0 | out_dep)
        memo = self.memo
        first = self._first
        # A witness (first) stops at a successor that may meet the goal: at the
        # root, the goal facts that may still change must be true at the end.
        want = self.goal & out_dep & live if first and v == self.tree.root else 0
        acc: Value = {}
        i = 0
        while i < nb:
            b = blocks[i]
            info = infos[i]
            m = 1
            while i + m < nb and blocks[i + m] == b:
                m += 1
            rest = blocks[:i] + blocks[i + 1 :]
            br, ba, bd = before[i]
            ar, aa, ad = after[i + m]
            if m > 1:  # the other copies of this block stay
                br |= info.r
                ba |= info.a
                bd |= info.d
            rest_r, rest_a, rest_d = br | ar, ba | aa, bd | ad
            for r, a, d, pieces, rr, ra, rd in info.moves:
                if r & ~f:
                    continue
                f2 = (f & ~d) | a
                r2 = rest_r | rr
                a2 = rest_a | ra
                d2 = rest_d | rd
                # Facts that may still change; the others are settled.
                live2 = ((a2 & ~f2) | (d2 & f2)) & (r2 | out_dep)
                if r2 & ~f2 & ~live2:
                    continue  # an action left requires a fact false for good
                if not rest and not pieces:
                    value: Value = {f2 & out_dep: 1}
                else:
                    if live2 == live:
                        if pieces:
                            merged = list(rest)
                            for piece in pieces:
                                insort(merged, piece)
                            blocks2 = tuple(merged)
                        else:
                            blocks2 = rest
                    else:
                        # Only the blocks that touch a fact just settled change.
                        gone = live & ~live2
                        masked = store.masked
                        touch = store.touch
                        changed = [
                            j if not touch[j] & gone else masked(j, live2) for j in (*rest, *pieces)
                        ]
                        changed.sort()
                        blocks2 = tuple(changed)
                    key = ("P", v, cid, f2 & live2, blocks2)
                    got = memo.get(key)
                    value = (yield key) if got is None else got
                    settled = f2 & out_dep & ~live2
                    if settled:
                        value = {o | settled: c for o, c in value.items()}
                for o, c in value.items():
                    acc[o] = acc.get(o, 0) + c * m
                if first and acc and (not want or any(o & want == want for o in acc)):
                    return acc
            i += m
        return acc

    def _lift(self, blocks: tuple, infos: list[_FlatBlock]) -> tuple[tuple, _Readers] | None:
        """The flat state's blocks split into writers and lifted readers, or None.

        A *reader* is an action on its own (no precedence left) that requires
        facts and writes none that matter.  Readers never change the facts,
        so where they go in a plan only depends on the writers' sequence:
        :meth:`_gen_lifted` counts the writers' orders and, for each, the ways
        to place the readers at once, which takes the readers (and their
        ``prod(k + 1)`` sub-multisets) out of the search state.  Reader kinds
        are lifted while the product stays at most :data:`_MAX_LIFTED`; the
        others stay with the writers.  None when fewer than
        :data:`_MIN_LIFTED` sub-multisets would be lifted.
        """
        counts: dict[int, int] = {}
        writers = []
        for b, info in zip(blocks, infos):
            if info.k == 1 and info.r and not info.a and not info.d:
                counts[b] = counts.get(b, 0) + 1
            else:
                writers.append(b)
        if not counts:
            return None
        size = 1
        chosen = []
        for b, k in counts.items():
            if size * (k + 1) > _MAX_LIFTED:
                writers.extend([b] * k)
                continue
            size *= k + 1
            chosen.append((b, k))
        if size < _MIN_LIFTED:
            return None
        writers.sort()
        return tuple(writers), self._readers(tuple(chosen))

    def _gen_lifted(self, v: int, cid: int, f: int, blocks: tuple, ids: tuple) -> _Gen:
        """A flat state with its readers `ids` lifted (:meth:`_lift`): facts `f`, writers `blocks`.

        The value is a polynomial in the readers: key ``out | e << shift``
        (``e`` a sub-multiset of the readers, in :class:`_Readers` code) ->
        the number of (writers' order, readers of `e` placed in its gaps)
        pairs.  A reader may go in a gap where its requires hold, readers in
        one gap in any order, so with ``Z(f)`` the sum of the reader kinds
        enabled by facts `f`, a state's value is ``1 / (1 - Z(f))`` (the gap
        before the next writer) times the sum of its successors' values, and
        with no writer left just ``1 / (1 - Z(f))``; :meth:`_Readers.extract`
        reads off the coefficient of all the readers.  Writers as in
        :meth:`_gen_flat` (signatures, settled facts, dead states), except
        that facts read by readers are followed even once settled, and the
        state is not split into parts (readers see every writer).
        """
        rd = self._lifted[ids]
        comp = self._u_info(v).comps[cid]
        out_dep = comp.out_dep
        nb = len(blocks)
        if not nb:
            return rd.gap(f, {f & out_dep: 1})
        store = self._flat
        info_of = store.info
        infos = [info_of(i) for i in blocks]
        if _flat_dead(f, infos):
            return {}
        rreads = rd.reads
        need = rreads | out_dep
        before = [(0, 0, 0)] * (nb + 1)
        r0 = a0 = d0 = 0
        for j in range(nb):
            info = infos[j]
            r0 |= info.r
            a0 |= info.a
            d0 |= info.d
            before[j + 1] = (r0, a0, d0)
        live = ((a0 & ~f) | (d0 & f)) & (r0 | need)
        # Parts: writers tied by facts that may still change, each reader kind
        # with the writers of the facts it reads; kinds whose facts are all
        # settled are free.
        rmasks = [m & live for m in rd.masks]
        tied = [t for t, m in enumerate(rmasks) if m]
        free = len(tied) < len(rmasks)
        groups = _parts([info.t for info in infos] + [rmasks[t] for t in tied])
        if groups is not None or free:
            return (yield from self._lifted_parts(v, cid, f, blocks, infos, rd, tied, groups))
        after = [(0, 0, 0)] * (nb + 1)
        r0 = a0 = d0 = 0
        for j in range(nb - 1, -1, -1):
            info = infos[j]
            r0 |= info.r
            a0 |= info.a
            d0 |= info.d
            after[j] = (r0, a0, d0)
        memo = self.memo
        acc: Value = {}
        i = 0
        while i < nb:
            b = blocks[i]
            info = infos[i]
            m = 1
            while i + m < nb and blocks[i + m] == b:
                m += 1
            rest = blocks[:i] + blocks[i + 1 :]
            br, ba, bd = before[i]
            ar, aa, ad = after[i + m]
            if m > 1:
                br |= info.r
                ba |= info.a
                bd |= info.d
            rest_r, rest_a, rest_d = br | ar, ba | aa, bd | ad
            for r, a, d, pieces, rr, ra, rd_ in info.moves:
                if r & ~f:
                    continue
                f2 = (f & ~d) | a
                r2 = rest_r | rr
                a2 = rest_a | ra
                d2 = rest_d | rd_
                live2 = ((a2 & ~f2) | (d2 & f2)) & (r2 | need)
                if r2 & ~f2 & ~live2:
                    continue  # a writer left requires a fact false for good
                if not rest and not pieces:
                    value: Value = rd.gap(f2, {f2 & out_dep: 1})
                else:
                    if live2 == live:
                        if pieces:
                            merged = list(rest)
                            for piece in pieces:
                                insort(merged, piece)
                            blocks2 = tuple(merged)
                        else:
                            blocks2 = rest
                    else:
                        gone = live & ~live2
                        masked = store.masked
                        touch = store.touch
                        changed = [
                            j if not touch[j] & gone else masked(j, live2)
                            for j in (*rest, *pieces)
                        ]
                        changed.sort()
                        blocks2 = tuple(changed)
                    # Facts the readers read stay in the state, settled or not.
                    key = ("Q", v, cid, f2 & (live2 | rreads), blocks2, ids)
                    got = memo.get(key)
                    value = (yield key) if got is None else got
                    settled = f2 & out_dep & ~live2
                    if settled:
                        value = {o | settled: c for o, c in value.items()}
                for o, c in value.items():
                    acc[o] = acc.get(o, 0) + c * m
            i += m
        return rd.gap(f, acc) if acc else acc

    def _readers(self, ids: tuple) -> _Readers:
        """The :class:`_Readers` of reader kinds `ids` ((block id, multiplicity) pairs)."""
        rd = self._lifted.get(ids)
        if rd is None:
            info = self._flat.info
            rd = _Readers(ids, [info(b).r for b, _ in ids], self.dyn.bit_length())
            self._lifted[ids] = rd
        return rd

    def _lifted_parts(
        self,
        v: int,
        cid: int,
        f: int,
        blocks: tuple,
        infos: list[_FlatBlock],
        rd: _Readers,
        tied: list[int],
        groups: list[list[int]] | None,
    ) -> _Gen:
        """A lifted state (see :meth:`_gen_lifted`) split into parts that no longer interact.

        `groups` are the writer blocks (indices below ``len(blocks)``) and the
        reader kinds `tied` to them (the indices after), grouped by the
        facts that may still change; the kinds not in `tied` read only
        settled facts, so they are free: one gap wherever they like if their
        facts are true, none if not.  A part with readers is a lifted state,
        one without a plain flat state.  The parts' words (writers, and
        reader kinds as letters) interleave freely, so each sub-multiset
        ``e`` of the readers gets the product of the parts' coefficients of
        their share of ``e``, times the multinomial of the parts' lengths
        (free readers: their words, ``|e0|! / prod e0[t]!``).
        O(product of the parts' value sizes).
        """
        nb = len(blocks)
        if groups is None:
            groups = [list(range(nb + len(tied)))]
        parts = []
        for group in groups:
            t = 0
            size = 0
            writers = []
            kinds = []
            for i in group:
                if i < nb:
                    t |= infos[i].t
                    size += infos[i].k
                    writers.append(blocks[i])
                else:
                    kinds.append(tied[i - nb])
            if kinds:
                sub = self._readers(tuple(rd.ids[k] for k in kinds))
                key: Key = ("Q", v, cid, f & (t | sub.reads), tuple(writers), sub.ids)
                parts.append((key, rd.convert(sub, kinds), size))
            else:
                parts.append((("P", v, cid, f & t, tuple(writers)), None, size))
        shift = rd.shift
        low = (1 << shift) - 1
        memo = self.memo
        comb = math.comb
        # (facts left, code of the readers placed, letters so far) -> words
        acc: dict[tuple[int, int, int], int] = {(0, 0, 0): 1}
        for key, conv, size in parts:
            got = memo.get(key)
            value = (yield key) if got is None else got
            if not value:
                return {}
            if conv is None:
                terms = [(o, 0, size, c) for o, c in value.items()]
            else:
                terms = []
                for kk, c in value.items():
                    pc, nr = conv[kk >> shift]
                    terms.append((kk & low, pc, size + nr, c))
            new: dict[tuple[int, int, int], int] = {}
            for (o, pc, n), c in acc.items():
                for o2, pc2, n2, c2 in terms:
                    k2 = (o | o2, pc + pc2, n + n2)
                    new[k2] = new.get(k2, 0) + c * c2 * comb(n + n2, n2)
            acc = new
        on = [t for t in range(len(rd.masks)) if t not in tied and not rd.masks[t] & ~f]
        if on:
            terms2 = rd.words(on)
            new = {}
            for (o, pc, n), c in acc.items():
                for pc2, n2, w in terms2:
                    k2 = (o, pc + pc2, n + n2)
                    new[k2] = new.get(k2, 0) + c * w * comb(n + n2, n2)
            acc = new
        out: Value = {}
        for (o, pc, _), c in acc.items():
            kk = o | pc << shift
            out[kk] = out.get(kk, 0) + c
        return out

    def _dead(self, comp: _Component, hub: int, hd: int, blocks: tuple) -> bool:
        """Is the component state (hub facts, hub children done, blocks) proved dead?

        The tests of :func:`_unreachable`, on what is left of the component
        from this state: relaxed reachability with precedences (nothing is
        deleted; a child runs once its requires hold, the children of its
        block it follows ran and its hub children ran; a hub child once its
        hub children and the block children it follows ran), then supply and
        demand of each hub fact (its consumers left are at most its adders
        left that do not need it, plus one if it is true now).  Both only fail states with no
        valid completion, so counts stay exact; a dead state is not expanded,
        which saves its whole subtree of states that all count zero.  A
        state's blocks alike are tested once.  O(children left * passes).
        """
        types = comp.types
        hubkids = comp.hubkids
        # Pending children: (entry, canonical child); entry = [type, ran, private facts, id].
        entries = []
        pending = []
        demand: dict[int, int] = {}
        supply: dict[int, int] = {}
        last = None
        m = 0
        for idx in range(len(blocks) + 1):
            entry = blocks[idx] if idx < len(blocks) else None
            if entry == last:
                m += 1
                continue
            if last is not None:
                e = entries[-1]
                typ = e[0]
                for ci in range(typ.k):
                    if not e[1] >> ci & 1:
                        pending.append((e, ci))
                        if typ.cons_hub[ci]:
                            _tally(demand, typ.cons_hub[ci], m)
                        if typ.supply_hub[ci]:
                            _tally(supply, typ.supply_hub[ci], m)
            if entry is None:
                break
            last = entry
            m = 1
            t, bs = entry
            typ = types[t]
            k = typ.k
            entries.append([typ, bs & ((1 << k) - 1), typ.to_facts(bs >> k), t])
        # Supply and demand of the hub facts (hub children included).
        hub_left = [j for j in range(len(hubkids)) if not hd >> j & 1]
        for j in hub_left:
            _tally(demand, comp.hk_cons[j], 1)
            _tally(supply, comp.hk_supply[j], 1)
        for bit, uses in demand.items():
            if uses > supply.get(bit, 0) + (1 if hub & bit else 0):
                return True
        # Relaxed reachability with precedences, over the children left.
        reach = hub
        ran_hub = hd
        while pending or hub_left:
            rest = []
            for item in pending:
                e, ci = item
                typ = e[0]
                if (
                    typ.preds[ci] & ~e[1]
                    or typ.hub_pre[ci] & ~ran_hub
                    or typ.needs[ci] & ~(reach | e[2])
                ):
                    rest.append(item)
                    continue
                e[1] |= 1 << ci
                reach |= typ.add_hub[ci]
                e[2] |= typ.add_priv[ci]
            hub_rest = []
            for j in hub_left:
                need = comp.hk_pre_blocks[j]
                if (
                    comp.hk_pre_hub[j] & ~ran_hub
                    or comp.hk_need[j] & ~reach
                    or (need and any(need.get(e[3], 0) & ~e[1] for e in entries))
                ):
                    hub_rest.append(j)
                    continue
                ran_hub |= 1 << j
                reach |= comp.hk_add[j]
            if len(rest) == len(pending) and len(hub_rest) == len(hub_left):
                return True
            pending, hub_left = rest, hub_rest
        return False

    def _split(
        self, v: int, cid: int, comp: _Component, hub: int, blocks: tuple
    ) -> tuple[Value, list[Key]] | None:
        """Split a component state into parts that no longer interact (dynamic decomposition).

        Once some facts are settled (true with no child left to delete them,
        or false with none left to add them), children that were tied only
        through them are independent: the blocks left fall into parts, two
        blocks in one part when they touch a fact that a child left may
        still change and that is still needed (read by a child left, or left
        for later).  Blocks are tied by nothing else
        (precedences and private facts stay inside a block; this is only
        tried once no hub child is left).  Parts interleave freely, so the
        state's value is the multinomial of the parts' sizes times the
        product of their values, each part a component state of its own
        (with the hub facts it touches), plus the settled facts left for
        later.  None when everything is one part.  O(blocks * facts).
        """
        types = comp.types
        comp_hub = comp.hub
        every = (1 << len(comp.hubkids)) - 1
        keep = comp.out_dep
        adds = dels = 0
        touched = []
        for t, bs in blocks:
            typ = types[t]
            done = bs & ((1 << typ.k) - 1)
            touch, a, d = typ.touch(done, comp_hub)
            touched.append(touch)
            adds |= a
            dels |= d
            keep |= typ.hub_reads(done, comp_hub)
        # Facts that may still change: true and deleted by a child left, or
        # false and added by one.  The rest keep their value to the end.
        live = ((adds & ~hub) | (dels & hub)) & keep
        nb = len(blocks)
        uf = _UnionFind(nb)
        uf.join_sharing([touch & live for touch in touched])
        groups = uf.groups(range(nb))
        if len(groups) == 1:
            return None
        sizes = []
        parts: list[Key] = []
        for group in groups:
            part = tuple(blocks[i] for i in group)
            touch = 0
            size = 0
            for i in group:
                t, bs = blocks[i]
                touch |= touched[i]
                size += types[t].k - bin(bs & ((1 << types[t].k) - 1)).count("1")
            sizes.append(size)
            reads = comp.out_dep
            for t, bs in part:
                typ = types[t]
                reads |= typ.hub_reads(bs & ((1 << typ.k) - 1), comp_hub)
            parts.append(("C", v, cid, hub & touch & reads, every, part))
        settled = hub & comp.out_dep & ~live
        return {settled | comp.const_out: _multinomial(sizes)}, parts

    def _comp_keep(self, comp: _Component, hd: int, blocks: tuple) -> int:
        """Hub facts still needed: read by a child not done, or left for later."""
        keep = comp.out_dep
        hub = comp.hub
        types = comp.types
        for t, bs in blocks:
            typ = types[t]
            keep |= typ.hub_reads(bs & ((1 << typ.k) - 1), hub)
        for j in range(len(comp.hubkids)):
            if not hd >> j & 1:
                keep |= comp.hk_reads[j]
        return keep

    def _comp_key(self, v: int, comp: _Component, done_kids: frozenset[int], f: int) -> Key:
        """The search state of `comp` once the children in `done_kids` ran, `f` true now."""
        blocks = []
        for t, kids, priv in comp.blocks:
            k = len(kids)
            done = 0
            if done_kids:
                for i, c in enumerate(kids):
                    if c in done_kids:
                        done |= 1 << i
            if done == (1 << k) - 1:
                continue
            p = 0
            for i, bit in enumerate(priv):
                if f & bit:
                    p |= 1 << i
            blocks.append((t, done | p << k))
        blocks_t = tuple(sorted(blocks))
        hd = 0
        for j, h in enumerate(comp.hubkids):
            if h in done_kids:
                hd |= 1 << j
        hub = f & comp.hub & self._comp_keep(comp, hd, blocks_t)
        return ("C", v, comp.id, hub, hd, blocks_t)

    # -- u-groups: components, blocks, types -------------------------------------------
    def _u_info(self, v: int) -> _UInfo:
        info = self._uinfo.get(v)
        if info is None:
            info = self._build_u(v)
            self._uinfo[v] = info
        return info

    def _build_u(self, v: int) -> _UInfo:
        kids = self.children[v]
        assert kids is not None
        k = len(kids)
        R, A, D, W = self.R, self.A, self.D, self.W
        later = self.L[v]
        preds = self.rules.u_preds.get(v)
        uf = _UnionFind(k)
        if preds is not None:
            for j, mask in enumerate(preds):
                m = mask
                while m:
                    low = m & -m
                    m ^= low
                    uf.union(j, low.bit_length() - 1)
        # Facts that tie children together.
        facts = 0
        for c in kids:
            facts |= R[c] | W[c]
        m = facts
        while m:
            bit = m & -m
            m ^= bit
            readers = [i for i, c in enumerate(kids) if R[c] & bit]
            writers = [i for i, c in enumerate(kids) if W[c] & bit]
            if not writers:
                continue
            if readers:
                tied = readers + writers
            elif (
                later & bit
                and any(A[kids[i]] & bit for i in writers)
                and any(D[kids[i]] & bit for i in writers)
            ):
                tied = writers
            else:
                continue
            for i in tied[1:]:
                uf.union(tied[0], i)
        info = _UInfo()
        for group in sorted(uf.groups(range(k))):
            comp = _Component(len(info.comps), [kids[i] for i in group])
            for i in group:
                info.comp_of[kids[i]] = comp.id
            info.comps.append(comp)
            self._build_component(v, comp, [i for i in group], preds)
            info.single.append(len(group) == 1)
        return info

    def _build_component(
        self, v: int, comp: _Component, idx: list[int], preds: list[int] | None
    ) -> None:
        R, A, D, W = self.R, self.A, self.D, self.W
        kids = comp.kids
        reads = written = adds = dels = 0
        for c in kids:
            reads |= R[c]
            written |= W[c]
            adds |= A[c]
            dels |= D[c]
        later = self.L[v]
        comp.out = written & later
        comp.out_dep = comp.out & adds & dels
        comp.const_out = comp.out & adds & ~dels
        tracked = (reads & written) | comp.out_dep  # facts the search follows
        inputs = reads & ~written  # read, never changed inside
        if len(kids) == 1:
            comp.hub = tracked | inputs
            return
        kid_preds = []
        for i in idx:
            mask = 0
            if preds is not None:
                pm = preds[i]
                for pos2, i2 in enumerate(idx):
                    if pm >> i2 & 1:
                        mask |= 1 << pos2
            kid_preds.append(mask)
        # Hub children: children tied by precedences to many others (a final step
        # after every part); kept out of blocks, their progress joins the hub.
        links = [bin(mask).count("1") for mask in kid_preds]
        for mask in kid_preds:
            m = mask
            while m:
                low = m & -m
                m ^= low
                links[low.bit_length() - 1] += 1
        busy = sorted((i for i in range(len(kids)) if links[i] >= 3), key=lambda i: (-links[i], i))[
            :3
        ]
        best: tuple[float, int, list, list[int]] | None = None
        for count in range(len(busy) + 1):
            hubkids = busy[:count]
            hubbed = set(hubkids)
            members = [i for i in range(len(kids)) if i not in hubbed]
            forced = comp.out_dep
            for i in hubkids:
                forced |= (R[kids[i]] | W[kids[i]]) & tracked
            # Degree of each tracked fact: how many children touch it.
            degree = []
            m = tracked & ~forced
            while m:
                bit = m & -m
                m ^= bit
                touch = sum(1 for i in members if (R[kids[i]] | W[kids[i]]) & bit)
                degree.append((touch, bit))
            degree.sort(key=lambda tb: (-tb[0], tb[1].bit_length()))
            hub = forced
            candidates = [hub]
            for _, bit in degree:
                hub |= bit
                candidates.append(hub)
            if len(kids) <= _SMALL_COMPONENT:
                candidates = candidates[-1:]
            for hub in candidates:
                private = tracked & ~hub
                blocks = self._blocks(kids, kid_preds, private, members)
                typed = self._type_blocks(kids, blocks, kid_preds, private, hubkids)
                score = _estimate(hub, typed) + count * math.log(2)
                if best is None or score < best[0]:
                    best = (score, hub, typed, hubkids)
        assert best is not None
        _, hub, typed, hubkids = best
        comp.hub = hub | inputs
        comp.hubkids = [kids[i] for i in hubkids]
        hbit = {i: 1 << j for j, i in enumerate(hubkids)}
        comp.hk_pre_hub = []
        for i in hubkids:
            mask = 0
            for i2, b in hbit.items():
                if kid_preds[i] >> i2 & 1:
                    mask |= b
            comp.hk_pre_hub.append(mask)
        comp.hk_reads = [R[kids[i]] & (hub | inputs) for i in hubkids]
        comp.hk_clear = [self.WL[kids[i]] & hub for i in hubkids]
        need = self.need
        comp.hk_need = [need[kids[i]] for i in hubkids]
        comp.hk_add = [A[kids[i]] & hub for i in hubkids]
        comp.hk_cons = [self.consumes[kids[i]] & hub for i in hubkids]
        comp.hk_supply = [A[kids[i]] & ~need[kids[i]] & hub for i in hubkids]
        comp.hk_pre_blocks = [{} for _ in hubkids]
        types: list[_BlockType] = []
        type_of: dict[tuple, int] = {}
        for desc, children, priv, bpreds, hub_pre, hub_post in typed:
            t = type_of.get(desc)
            if t is None:
                t = len(types)
                type_of[desc] = t
                types.append(_BlockType(children, priv, bpreds, self, hub, hub_pre))
                for j in range(len(hubkids)):
                    mask = 0
                    for ci, post in enumerate(hub_post):
                        if post >> j & 1:
                            mask |= 1 << ci
                    if mask:
                        comp.hk_pre_blocks[j][t] = mask
            comp.blocks.append((t, children, priv))
            comp.of_type.setdefault(t, []).append((children, priv))
        comp.types = types
        # Flat search unless blocks alike with private facts carry symmetry
        # that signatures (which name facts) would lose.
        comp.flat = (
            not hubkids
            and all(c < self.n for c in kids)
            and all(not types[t].priv or len(of) == 1 for t, of in comp.of_type.items())
        )

    def _blocks(
        self, kids: list[int], kid_preds: list[int], private: int, members: list[int]
    ) -> list[list[int]]:
        """The `members` joined by precedences or by the private facts they share."""
        R, W = self.R, self.W
        inside = set(members)
        uf = _UnionFind(len(kids))
        for j in members:
            m = kid_preds[j]
            while m:
                low = m & -m
                m ^= low
                i = low.bit_length() - 1
                if i in inside:
                    uf.union(j, i)
        m = private
        while m:
            bit = m & -m
            m ^= bit
            touch = [i for i in members if (R[kids[i]] | W[kids[i]]) & bit]
            for i in touch[1:]:
                uf.union(touch[0], i)
        return sorted(uf.groups(members))

    def _type_blocks(
        self,
        kids: list[int],
        blocks: list[list[int]],
        kid_preds: list[int],
        private: int,
        hubkids: list[int],
    ) -> list[tuple[tuple, list[int], list[int], list[int], list[int], list[int]]]:
        """Describe each block so that equal descriptions mean isomorphic blocks.

        A description lists the block's children (sorted by their shape with
        private facts blanked), their facts (named facts by id, private ones
        renamed in order of first appearance) and the precedences between
        them, and with every hub child (named).  Equal descriptions give an
        explicit isomorphism, so merging them is exact; isomorphic blocks with
        different descriptions are merely not merged.
        """
        out = []
        for block in blocks:
            rows = []
            for i in block:
                c = kids[i]
                rows.append((self._shape(c, private), i))
            rows.sort(key=lambda r: r[0])
            order = [i for _, i in rows]
            rename: dict[int, int] = {}
            priv: list[int] = []
            parts = []
            for shape, i in rows:
                if shape[0] == _UNIQUE:
                    parts.append(shape)
                    # Its private facts still need canonical slots.
                    c = kids[i]
                    fm = (self.R[c] | self.W[c]) & private
                    while fm:
                        bit = fm & -fm
                        fm ^= bit
                        if bit not in rename:
                            rename[bit] = len(priv)
                            priv.append(bit)
                    continue
                facts = []
                for leaf_masks in self._leaf_masks(kids[i]):
                    row = []
                    for mask in leaf_masks:
                        ids = []
                        mm = mask
                        while mm:
                            bit = mm & -mm
                            mm ^= bit
                            if bit & private:
                                slot = rename.get(bit)
                                if slot is None:
                                    slot = len(priv)
                                    rename[bit] = slot
                                    priv.append(bit)
                                ids.append(("p", slot))
                            else:
                                ids.append(("n", bit.bit_length()))
                        row.append(tuple(sorted(ids)))
                    facts.append(tuple(row))
                parts.append((shape[0], tuple(facts)))
            pos = {i: p for p, i in enumerate(order)}
            bpreds = []
            edges = []
            hub_pre = []  # per canonical child: hub children (bits) before it
            hub_post = []  # ... hub children after it
            for i in order:
                mask = 0
                pm = kid_preds[i]
                for j in order:
                    if pm >> j & 1:
                        mask |= 1 << pos[j]
                        edges.append((pos[j], pos[i]))
                bpreds.append(mask)
                pre = post = 0
                for j, h in enumerate(hubkids):
                    if pm >> h & 1:
                        pre |= 1 << j
                    if kid_preds[h] >> i & 1:
                        post |= 1 << j
                hub_pre.append(pre)
                hub_post.append(post)
            desc: tuple = (
                tuple(parts),
                tuple(sorted(edges)),
                len(priv),
                tuple(hub_pre),
                tuple(hub_post),
            )
            if any(p[0] == _UNIQUE for p in parts):
                desc = (_UNIQUE, kids[block[0]])
            out.append((desc, [kids[i] for i in order], priv, bpreds, hub_pre, hub_post))
        return out

    def _shape(self, c: int, private: int) -> tuple:
        """The structure of node `c` with its facts (private ones blanked)."""
        n = self.n
        if c >= n and self.tree.end[c] - self.tree.start[c] + 1 > _MAX_TYPED_LEAVES:
            return (_UNIQUE, c)
        sig = self._signature()[c]
        blank = []
        for leaf_masks in self._leaf_masks(c):
            blank.append(tuple((m & ~private, bin(m & private).count("1")) for m in leaf_masks))
        return (sig, tuple(blank))

    def _leaf_masks(self, c: int) -> list[tuple[int, int, int]]:
        """(requires, adds, deletes) of each leaf of `c`, in reference order."""
        n = self.n
        if c < n:
            leaves: Sequence[int] = (c,)
        else:
            leaves = range(self.tree.start[c], self.tree.end[c] + 1)
        R, A, D = self.R, self.A, self.D
        return [(R[x], A[x], D[x]) for x in leaves]

    def _signature(self) -> list[int]:
        """An id per node: equal ids mean equal structure and precedences (facts aside)."""
        if self._sig is None:
            tree = self.tree
            kind, children, rules = tree.kind, tree.children, self.rules
            sig = [0] * len(kind)
            intern: dict[tuple, int] = {}
            for v in tree.postorder():
                kids = children[v]
                assert kids is not None
                preds = rules.u_preds.get(v)
                key = (
                    kind[v],
                    rules.rdir[v],
                    tuple(preds) if preds is not None else None,
                    tuple(sig[c] for c in kids),
                )
                s = intern.get(key)
                if s is None:
                    s = len(intern) + 1
                    intern[key] = s
                sig[v] = s
            self._sig = sig
        return self._sig

    def _canonical(self) -> list[int]:
        """Every node's name in the shared store (the same subtree, the same name)."""
        if self._canon is None:
            shared = self.shared
            assert shared is not None
            intern = shared.intern
            tree, rules = self.tree, self.rules
            kind, children, names = tree.kind, tree.children, tree.names
            canon = [0] * len(kind)
            for x in range(self.n):
                key: tuple[Any, ...] = ("L", names[x])
                got = intern.get(key)
                if got is None:
                    got = intern[key] = len(intern)
                canon[x] = got
            for v in tree.postorder():
                kids = children[v]
                assert kids is not None
                edges = rules.edges.get(v)
                key = (
                    kind[v],
                    rules.rdir[v],
                    tuple(sorted(edges)) if edges else (),
                    tuple(canon[c] for c in kids),
                )
                got = intern.get(key)
                if got is None:
                    got = intern[key] = len(intern)
                canon[v] = got
            self._canon = canon
        return self._canon

    # -- the driver -----------------------------------------------------------------------
    def value(self, key: Key, budget: Budget | None, bound: bool = False) -> Value:
        """Evaluate the state `key` (memoised), on an explicit stack.

        When `budget` runs out, every frame on the stack finishes with what
        it has, unexplored states counting zero, and :class:`_OutOfBudget`
        carries the lower bound.  With `bound`, a frame that would then
        finish at zero first looks for valid completions with
        :meth:`_witness` (a twentieth more of the budget in all), so that
        one unexplored part of a product does not make the bound zero.
        """
        if self._first:  # a count nested in a witness (_plain_count) is exact
            self._first = False
            try:
                return self._value(key, budget, bound)
            finally:
                self._first = True
        return self._value(key, budget, bound)

    def _value(self, key: Key, budget: Budget | None, bound: bool) -> Value:
        memo = self.memo
        got = memo.get(key)
        if got is not None:
            return got
        shared = self.shared
        canon: list[int] = []
        store: dict[Key, Value] = {}
        if shared is not None:  # look-ups in the store of other models' transfers
            canon = self._canonical()
            store = shared.values
            skey = _store_key(key, canon)
            if skey is not None:
                got = store.get(skey)
                if got is not None:
                    memo[key] = got
                    return got
        self.budget = budget
        stack: list[tuple[Key, _Gen]] = [(key, self._gen(key))]
        send: Value | None = None
        partial: dict[Key, Value] | None = None  # lower-bound values, once out of budget
        extra: _Allowance | None = None  # the witnesses' share, once out of budget
        while True:
            top_key, gen = stack[-1]
            try:
                request = gen.send(send) if send is not None else next(gen)
            except StopIteration as stop:
                result: Value = stop.value
                stack.pop()
                if partial is None and self._inexact:  # a nested count ran out
                    assert budget is not None
                    partial = {}
                    if bound:
                        extra = _Allowance(budget)
                if partial is None:
                    memo[top_key] = result
                    if shared is not None:
                        skey = _store_key(top_key, canon)
                        if skey is not None:
                            shared.put(skey, result)
                else:
                    if not result and extra is not None and extra.left():
                        result = self._witness(top_key, partial, extra)
                        if not result:
                            extra.tried.add(top_key)
                    partial[top_key] = result
                if not stack:
                    if partial is not None:
                        assert budget is not None
                        raise _OutOfBudget(result, budget) from None
                    return result
                send = result
                continue
            got = memo.get(request)
            if got is None and shared is not None:
                skey = _store_key(request, canon)
                if skey is not None:
                    got = store.get(skey)
                    if got is not None:
                        memo[request] = got
            if got is None and partial is not None:
                got = partial.get(request, {})
            if got is not None:
                send = got
                continue
            if partial is None and self._inexact:  # a nested count ran out
                assert budget is not None
                partial = {}
                if bound:
                    extra = _Allowance(budget)
                send = {}
                continue
            if budget is not None:
                try:
                    budget.spend()
                except BudgetExceededError:
                    # Finish every frame on the stack without opening new ones:
                    # states not reached count as zero, so the result is a
                    # lower bound (every counted order is a valid one).
                    partial = {}
                    if bound:
                        extra = _Allowance(budget)
                    send = {}
                    continue
            stack.append((request, self._gen(request)))
            send = None

    def _witness(self, key: Key, partial: dict[Key, Value], extra: _Allowance) -> Value:
        """A lower bound on the value of state `key` from valid completions found depth first.

        The state's generators run as in :meth:`value`, except that a sum
        (over the next action, an r-group's direction, a child's outputs)
        stops at its first successor with a nonzero value: the result counts
        the completions along one path, times the multinomials and the
        multiplicities of alike blocks on the way, and every product's
        factors.  Exact values (the memo) and the nonzero lower bounds
        already found (`partial`, this method's earlier results) are used as
        they are, and so are the zeros of the states a witness was looked for
        before (``extra.tried``); the other states are explored, each new one
        spending one unit of `extra`, and once it is gone the states left
        count zero.  Nothing found here enters the memo.  O(states spent).
        """
        memo = self.memo
        found = partial
        tried = extra.tried
        self._first = True
        stack: list[tuple[Key, _Gen]] = [(key, self._gen(key))]
        send: Value | None = None
        try:
            while True:
                top_key, gen = stack[-1]
                try:
                    request = gen.send(send) if send is not None else next(gen)
                except StopIteration as stop:
                    result: Value = stop.value
                    stack.pop()
                    if not stack:
                        return result
                    if result:
                        found[top_key] = result
                    send = result
                    continue
                got = memo.get(request)
                if got is None:
                    got = found.get(request)
                    if not got:
                        got = {} if request in tried or not extra.spend() else None
                if got is not None:
                    send = got
                    continue
                stack.append((request, self._gen(request)))
                send = None
        except (_OutOfBudget, BudgetExceededError):  # a nested count (_plain_count) ran out
            return {}
        finally:
            self._first = False

    # -- public operations ----------------------------------------------------------------
    def count(self, budget: Budget | None = None) -> int:
        """The number of valid plans (raises BudgetExceededError with a lower bound)."""
        if self.impossible:
            return 0
        self.budget = budget
        root = self.tree.root
        self._bounding, self._inexact = budget is not None, False
        inexact = False
        try:
            t = self._transfer(root, self.initial)
            value = t if isinstance(t, dict) else self.value(t, budget, bound=True)
        except _OutOfBudget as out:
            bound = self._finish(out.value)
            if not bound and self._plan_exists(out.budget):
                bound = 1
            raise out.budget.error(bound) from None
        finally:
            inexact = self._inexact
            self._bounding = self._inexact = False
        if inexact:  # the root itself is fact-free and its count ran out
            assert budget is not None
            bound = self._finish(value)
            if not bound and self._plan_exists(budget):
                bound = 1
            raise budget.error(bound)
        return self._finish(value)

    def _plan_exists(self, budget: Budget) -> bool:
        """Does a depth-first search find a valid plan (goal included) within a share of `budget`?

        The fallback of a lower bound that came out zero: the structural
        witnesses follow one path per group, so a model whose first group
        leaves the next one no valid start, or a goal the path misses, leaves
        them nothing; :meth:`~templan.domain.planner._Engine.viable` searches
        whole plans (memoised, stops at the first), on a twentieth of the
        budget's states (at least 1,000) and seconds, like the witnesses.
        """
        from ..execute import Executor
        from .budget import Budget

        viable = getattr(self.eng, "viable", None)
        if viable is None:  # a compiled model of a teaching session (count_tree)
            return False
        share = Budget(
            "count",
            max_states=None if budget.max_states is None else max(1000, budget.max_states // 20),
            max_seconds=None if budget.max_seconds is None else budget.max_seconds / 20,
        )
        try:
            return bool(viable(Executor(self.eng.model), 0, self.eng.initial, share))
        except BudgetExceededError:
            return False

    def _finish(self, value: Value) -> int:
        goal = self.goal
        base = self.initial & ~self.WL[self.tree.root]
        return sum(c for o, c in value.items() if (base | o) & goal == goal)

    def completions(self, ex: Executor, facts: int, budget: Budget | None = None) -> int:
        """Valid completions of the executor's prefix, with `facts` true now."""
        if self.impossible:
            return 0
        self.budget = budget
        cur = ex._cur
        goal = self.goal
        f = facts & self.dyn
        if cur == _COMPLETE:
            return 1 if f & goal == goal else 0
        if cur == _NOTHING_STARTED:
            return self.count(budget)
        parent = self.parent
        if self.derived and not self._consistent(ex):
            return 0
        dist: Value = {f: 1}
        inner = -1
        v = cur
        try:
            while v >= 0:
                new: Value = {}
                clear = ~self.WL[v]
                live = self.L[v]
                for f0, c0 in dist.items():
                    value = self._rest(v, ex, inner, f0, budget)
                    for o, c in value.items():
                        f1 = ((f0 & clear) | o) & live
                        new[f1] = new.get(f1, 0) + c0 * c
                dist = new
                if not dist:
                    return 0
                inner = v
                v = parent[v]
        except _OutOfBudget as out:
            raise out.budget.error() from None
        return sum(c for f1, c in dist.items() if f1 & goal == goal)

    def _consistent(self, ex: Executor) -> bool:
        """Do the open groups agree with the precedences derived from facts?

        The prefix met every precondition so far, but a group it entered may
        already be doomed by a fact-precedence that no action has tested yet:
        an r-group started the way that puts a reader before its adder, a
        u-group child started before the child holding the adder.
        """
        rules, kind, children, parent = self.rules, self.kind, self.children, self.parent
        done = ex._done
        inner = -1
        v = ex._cur
        while v >= 0:
            if kind[v] == R:
                kids = children[v]
                assert kids is not None
                way = FORWARD if ex._dirn[v] == 1 else BACKWARD
                if not rules.rdir[v] & way:
                    return False
            elif kind[v] == U and inner >= 0:
                for q in rules.upred[inner] or ():
                    if not done[q]:
                        return False
            inner = v
            v = parent[v]
        return True

    def _rest(self, v: int, ex: Executor, inner: int, f: int, budget: Budget | None) -> Value:
        """What is left of node `v` (its child `inner` runs now, or none if -1)."""
        kids = self.children[v]
        assert kids is not None
        k = self.kind[v]
        if k != U:
            d = 0 if ex._dirn[v] == 1 else 1
            j = ex._ndone[v] + (1 if inner >= 0 else 0)
            masks = self._masks(v, d)
            if j == len(kids):
                return {f & masks[j]: 1}
            return self.value(("S", v, d, j, f & masks[j]), budget)
        info = self._u_info(v)
        done_flags = ex._done
        done = frozenset(c for c in kids if done_flags[c] or c == inner)
        result: Value = {0: 1}
        sizes = []
        for ci, comp in enumerate(info.comps):
            left = [c for c in comp.kids if c not in done]
            sizes.append(len(left))
            if not left:
                value: Value = {f & comp.out: 1}
            elif info.single[ci]:
                t = self._transfer(left[0], f)
                value = t if isinstance(t, dict) else self.value(t, budget)
                value = _mask_value(value, comp.out)
            else:
                value = self.value(self._comp_key(v, comp, done, f), budget)
            if not value:
                return {}
            result = _product(result, value)
        mult = _multinomial(sizes)
        return {o: c * mult for o, c in result.items()}

    # -- uniform sampling, top-down ---------------------------------------------------------
    def sample(self, rng: random.Random, budget: Budget | None = None) -> list[int] | None:
        """The leaves of a uniformly drawn valid plan, or None if there is none.

        Top-down: at each node, every choice (an r-group's direction, the
        facts a child leaves, which child of a u-group component runs next,
        how components interleave) is drawn with weight equal to the number
        of valid plans it leaves, read from the memo.  O(n * branching)
        look-ups once the counts are known.
        """
        if self.impossible:
            return None
        self.budget = budget
        n = self.n
        root = self.tree.root
        try:
            value = self._value_of(root, self.initial, budget)
            goal = self.goal
            base = self.initial & ~self.WL[root]
            options = [(c, o) for o, c in value.items() if (base | o) & goal == goal]
            if not options:
                return None
            target = _choose(rng, options)
            plan: list[int] = []
            stack = [(root, self.initial, target)]
            while stack:
                c, f, target = stack.pop()
                if c < n:
                    plan.append(c)
                    continue
                stack.extend(reversed(self._sample_children(c, f, target, rng, budget)))
        except _OutOfBudget as out:
            raise out.budget.error() from None
        return plan

    def _value_of(self, c: int, f: int, budget: Budget | None) -> Value:
        t = self._transfer(c, f)
        return t if isinstance(t, dict) else self.value(t, budget)

    def _sample_children(
        self, v: int, f: int, target: int, rng: random.Random, budget: Budget | None
    ) -> list[tuple[int, int, int]]:
        """(child, facts at its start, facts it leaves) for each child of `v`, in order."""
        k = self.kind[v]
        f &= self.R[v]
        if k == S:
            return self._sample_seq(v, 0, f, target, rng, budget)
        if k == R:
            options = []
            for d, bit in ((0, FORWARD), (1, BACKWARD)):
                if self.rules.rdir[v] & bit:
                    w = self.value(("S", v, d, 0, f), budget).get(target, 0)
                    if w:
                        options.append((w, d))
            return self._sample_seq(v, _choose(rng, options), f, target, rng, budget)
        info = self._u_info(v)
        runs = []
        for ci, comp in enumerate(info.comps):
            want = target & comp.out
            if info.single[ci]:
                runs.append([(comp.kids[0], f, want)])
            else:
                runs.append(self._sample_comp(v, comp, f, want, rng, budget))
        labels = [i for i, run in enumerate(runs) for _ in run]
        rng.shuffle(labels)  # a uniform interleaving of the components
        pos = [0] * len(runs)
        out = []
        for i in labels:
            out.append(runs[i][pos[i]])
            pos[i] += 1
        return out

    def _sample_seq(
        self, v: int, d: int, f: int, target: int, rng: random.Random, budget: Budget | None
    ) -> list[tuple[int, int, int]]:
        kids = self.children[v]
        assert kids is not None
        seq = kids if d == 0 else kids[::-1]
        masks = self._masks(v, d)
        last = len(seq) - 1
        out = []
        for j, c in enumerate(seq):
            keep = masks[j + 1]
            clear = ~self.WL[c]
            options = []
            for o, cnt in self._value_of(c, f, budget).items():
                f2 = ((f & clear) | o) & keep
                if j == last:
                    w = cnt if f2 == target else 0
                else:
                    w = cnt * self.value(("S", v, d, j + 1, f2), budget).get(target, 0)
                if w:
                    options.append((w, (o, f2)))
            o, f2 = _choose(rng, options)
            out.append((c, f, o))
            f = f2
        return out

    def _sample_comp(
        self,
        v: int,
        comp: _Component,
        f: int,
        target: int,
        rng: random.Random,
        budget: Budget | None,
    ) -> list[tuple[int, int, int]]:
        kids = self.children[v]
        assert kids is not None
        preds = self.rules.u_preds.get(v)
        index = {c: i for i, c in enumerate(kids)}
        done: set[int] = set()
        done_bits = 0
        total = len(comp.kids)
        out = []
        WL = self.WL
        while len(done) < total:
            options = []
            for c in comp.kids:
                if c in done:
                    continue
                if preds is not None and preds[index[c]] & ~done_bits:
                    continue
                for o, cnt in self._value_of(c, f, budget).items():
                    f2 = (f & ~WL[c]) | o
                    if len(done) + 1 == total:
                        end = (f2 & comp.out_dep) | comp.const_out
                        w = cnt if end == target else 0
                    else:
                        key = self._comp_key(v, comp, frozenset((*done, c)), f2)
                        w = cnt * self.value(key, budget).get(target, 0)
                    if w:
                        options.append((w, (c, o, f2)))
            c, o, f2 = _choose(rng, options)
            out.append((c, f, o))
            done.add(c)
            done_bits |= 1 << index[c]
            f = f2
        return out


def _choose(rng: random.Random, options: Sequence[tuple[int, Any]]) -> Any:
    """One of the `(weight, item)` options, with probability proportional to weight."""
    r = rng.randrange(sum(w for w, _ in options))
    for w, item in options:
        if r < w:
            return item
        r -= w
    raise AssertionError("weights changed while choosing")  # pragma: no cover


class _OutOfBudget(Exception):
    """Internal: the search ran out of budget; `value` is a lower bound."""

    def __init__(self, value: Value, budget: Budget):
        self.value = value
        self.budget = budget


class _Allowance:
    """What the witnesses of a search out of budget may spend (internal).

    A twentieth of the budget's states (at least 1,000) and of its seconds,
    on top of it: :meth:`_Counter._witness` spends one unit per state.
    """

    __slots__ = ("deadline", "next_clock", "states", "tried")

    def __init__(self, budget: Budget):
        self.states: int | None = (
            None if budget.max_states is None else max(1000, budget.max_states // 20)
        )
        self.deadline = (
            None if budget.max_seconds is None else time.perf_counter() + budget.max_seconds / 20
        )
        self.next_clock = 0
        #: States whose witness search found nothing (not looked for again).
        self.tried: set[Key] = set()

    def left(self) -> bool:
        return self.states is None or self.states > 0

    def spend(self) -> bool:
        """Take one state; False once the allowance is gone."""
        if self.states is not None:
            if self.states <= 0:
                return False
            self.states -= 1
        if self.deadline is not None:
            self.next_clock -= 1
            if self.next_clock <= 0:
                self.next_clock = 256
                if time.perf_counter() > self.deadline:
                    self.states = 0
                    self.deadline = None
                    return False
        return True


def _unreachable(
    req: Sequence[int],
    add: Sequence[int],
    dele: Sequence[int],
    facts: int,
    goal: int,
    prec: Sequence[tuple[int, int]],
) -> bool:
    """Is it proved, without search, that no order of these actions is valid?

    Two necessary conditions of a valid plan, whatever the model:

    * **Relaxed reachability with precedences.**  Run the actions as if no
      fact were ever deleted, each one as soon as its requires hold and
      every action it must follow ran: the facts only grow, so an action
      that never runs this way (or a goal fact never made true) cannot run
      in any real order either.  This finds a required fact that nothing
      adds, one whose every adder must come after its reader, and cycles
      through facts and precedences.
    * **Supply and demand.**  An action that requires a fact and deletes it
      consumes it: between two consumers of a fact, an adder must run.  So
      the consumers of a fact are at most its adders that do not require it
      (one that does cannot run while it is false), plus one if it is true
      now.

    `req`, `add`, `dele` are per action (bitmasks; `dele` without the
    action's own adds), `prec` pairs (first, then) of action indices.
    O(n * (n + facts)) at worst; usually a few passes over the actions.
    """
    n = len(req)
    preds = [0] * n
    for a, b in prec:
        preds[b] |= 1 << a
    ran = 0
    reach = facts
    left = list(range(n))
    while left:
        rest = []
        for x in left:
            if req[x] & ~reach or preds[x] & ~ran:
                rest.append(x)
            else:
                ran |= 1 << x
                reach |= add[x]
        if len(rest) == len(left):
            return True
        left = rest
    if goal & ~reach:
        return True
    consumed: dict[int, int] = {}
    for x in range(n):
        m = req[x] & dele[x]
        while m:
            bit = m & -m
            m ^= bit
            consumed[bit] = consumed.get(bit, 0) + 1
    for bit, uses in consumed.items():
        supply = (1 if facts & bit else 0) + sum(
            1 for x in range(n) if add[x] & bit and not req[x] & bit
        )
        if uses > supply:
            return True
    return False


_Sig = tuple[tuple[int, int, int, int], ...]  # a block of a flat component (_gen_flat)


def _without(block: _Sig, i: int) -> _Sig:
    """The block without its action `i` (predecessor masks renumbered)."""
    low = (1 << i) - 1
    out = []
    for j, (r, a, d, pm) in enumerate(block):
        if j != i:
            out.append((r, a, d, (pm & low) | (pm >> (i + 1) << i)))
    return tuple(out)


def _pieces(block: _Sig) -> list[_Sig]:
    """The block split into the parts its precedences still tie (order kept)."""
    k = len(block)
    if k <= 1:
        return [block] if k else []
    uf = _UnionFind(k)
    for j, (_, _, _, pm) in enumerate(block):
        while pm:
            low = pm & -pm
            pm ^= low
            uf.union(j, low.bit_length() - 1)
    groups = uf.groups(range(k))
    if len(groups) == 1:
        return [block]
    out = []
    for group in groups:
        pos = {j: i for i, j in enumerate(group)}
        piece = []
        for j in group:
            r, a, d, pm = block[j]
            pm2 = 0
            while pm:
                low = pm & -pm
                pm ^= low
                pm2 |= 1 << pos[low.bit_length() - 1]
            piece.append((r, a, d, pm2))
        out.append(tuple(piece))
    return out


class _FlatBlock:
    """What the flat search reads of one block of signatures (internal).

    ORs of its actions' requires (`r`), adds (`a`), deletes (`d`) and all
    three (`t`); its size `k`; the bits of the facts its actions consume
    (`demand`, with repeats) and supply (`supply`); and per action that may
    run first (its predecessors in the block done): its requires, adds,
    deletes, the ids of the pieces the block leaves without it
    (:func:`_pieces`) and those pieces' requires, adds and deletes ORs
    (`moves`).
    """

    __slots__ = ("a", "block", "d", "demand", "k", "moves", "r", "supply", "t")

    def __init__(self, block: _Sig, store: _FlatStore):
        self.block = block
        self.k = len(block)
        r = a = d = 0
        demand: list[int] = []
        supply: list[int] = []
        for r1, a1, d1, _ in block:
            r |= r1
            a |= a1
            d |= d1
            _bits(r1 & d1, demand)
            _bits(a1 & ~r1, supply)
        self.r, self.a, self.d = r, a, d
        self.t = r | a | d
        self.demand, self.supply = demand, supply
        moves = []
        for ci, (r1, a1, d1, pm1) in enumerate(block):
            if pm1:
                continue
            pieces = _pieces(_without(block, ci)) if len(block) > 1 else []
            rr = ra = rd = 0
            for piece in pieces:
                for r2, a2, d2, _ in piece:
                    rr |= r2
                    ra |= a2
                    rd |= d2
            ids = tuple(sorted(store.id(piece) for piece in pieces))
            moves.append((r1, a1, d1, ids, rr, ra, rd))
        self.moves = moves


class _FlatStore:
    """The blocks of signatures of one counter's flat searches, each named by an int (internal).

    A flat state is then the facts and a sorted tuple of block ids: cheap
    to hash and to compare, equal blocks adjacent.
    """

    __slots__ = ("ids", "infos", "masks", "sigs", "touch")

    def __init__(self) -> None:
        self.ids: dict[_Sig, int] = {}
        self.sigs: list[_Sig] = []
        self.touch: list[int] = []  # per id: the facts its actions read or write
        self.infos: list[_FlatBlock | None] = []
        self.masks: dict[tuple[int, int], int] = {}  # (id, live facts) -> id

    def id(self, block: _Sig) -> int:
        got = self.ids.get(block)
        if got is None:
            got = self.ids[block] = len(self.sigs)
            self.sigs.append(block)
            t = 0
            for r, a, d, _ in block:
                t |= r | a | d
            self.touch.append(t)
            self.infos.append(None)
        return got

    def info(self, i: int) -> _FlatBlock:
        got = self.infos[i]
        if got is None:
            got = self.infos[i] = _FlatBlock(self.sigs[i], self)
        return got

    def masked(self, i: int, live: int) -> int:
        """The id of block `i` with every signature restricted to `live`."""
        got = self.masks.get((i, live))
        if got is None:
            block = self.sigs[i]
            got = self.masks[(i, live)] = self.id(
                tuple((r & live, a & live, d & live, pm) for r, a, d, pm in block)
            )
        return got

    def key(
        self, v: int, cid: int, out_dep: int, f: int, blocks: Sequence[_Sig]
    ) -> tuple[int, Key] | None:
        """The canonical flat state (see :meth:`_Counter._gen_flat`) of facts `f` and `blocks`.

        (settled facts left for later, key), or None when an action left
        requires a fact that is false and that no action left adds.
        """
        reads = adds = dels = 0
        for b in blocks:
            for r, a, d, _ in b:
                reads |= r
                adds |= a
                dels |= d
        live = ((adds & ~f) | (dels & f)) & (reads | out_dep)
        if reads & ~f & ~live:
            return None
        ids = sorted(self.masked(self.id(tuple(b)), live) for b in blocks)
        return f & out_dep & ~live, ("P", v, cid, f & live, tuple(ids))


class _Readers:
    """Readers lifted out of a flat search (internal; see :meth:`_Counter._lift`).

    `ids` are (block id, multiplicity k) per reader kind, `masks` the facts
    each kind requires.  A sub-multiset ``e`` of the readers (``e[t] <= k[t]``
    of kind t) is coded ``sum(e[t] * strides[t])``; a lifted state's value
    keys are ``out | code << shift``.
    """

    __slots__ = (
        "_conv",
        "full",
        "ids",
        "labels",
        "masks",
        "ops",
        "reads",
        "shift",
        "size",
        "strides",
    )

    def __init__(self, ids: tuple, masks: list[int], shift: int):
        self.ids = ids
        self.masks = masks
        strides = []
        size = 1
        labels = 1
        reads = 0
        for (_, k), m in zip(ids, masks):
            strides.append(size)
            size *= k + 1
            labels *= math.factorial(k)
            reads |= m
        self.strides, self.size, self.labels, self.reads = strides, size, labels, reads
        self.full = sum(k * st for (_, k), st in zip(ids, strides))  # the code of all readers
        self.shift = shift
        #: facts & reads -> (code, code - stride) for each enabled kind, by code
        self.ops: dict[int, list[tuple[int, int]]] = {}
        self._conv: dict[tuple[int, ...], list[tuple[int, int]]] = {}

    def _ops(self, f: int) -> list[tuple[int, int]]:
        fr = f & self.reads
        got = self.ops.get(fr)
        if got is None:
            on = [
                (st, k + 1)
                for m, st, (_, k) in zip(self.masks, self.strides, self.ids)
                if not m & ~fr
            ]
            got = [
                (code, code - st) for code in range(self.size) for st, k1 in on if code // st % k1
            ]
            self.ops[fr] = got
        return got

    def gap(self, f: int, acc: Value) -> Value:
        """`acc` times ``1 / (1 - Z(f))``: the readers placed in one gap with facts `f`.

        ``Q = acc + Z(f) Q`` solved by increasing code (every ``e - e_t`` comes
        first); truncated at all the readers.  O(outs * size * kinds).
        """
        ops = self._ops(f)
        if not ops:
            return acc
        shift = self.shift
        low = (1 << shift) - 1
        size = self.size
        by_out: dict[int, list[int]] = {}
        for key, c in acc.items():
            o = key & low
            vec = by_out.get(o)
            if vec is None:
                vec = by_out[o] = [0] * size
            vec[key >> shift] += c
        out: Value = {}
        for o, vec in by_out.items():
            for c, p in ops:
                x = vec[p]
                if x:
                    vec[c] += x
            for code, x in enumerate(vec):
                if x:
                    out[o | code << shift] = x
        return out

    def convert(self, sub: _Readers, kinds: list[int]) -> list[tuple[int, int]]:
        """Per code of `sub` (this one's `kinds`, in order): (code here, readers in it)."""
        key = tuple(kinds)
        got = self._conv.get(key)
        if got is None:
            got = []
            for code in range(sub.size):
                pc = n = 0
                for j, t in enumerate(kinds):
                    e = code // sub.strides[j] % (sub.ids[j][1] + 1)
                    pc += e * self.strides[t]
                    n += e
                got.append((pc, n))
            self._conv[key] = got
        return got

    def words(self, kinds: list[int]) -> list[tuple[int, int, int]]:
        """(code, readers, words) of every sub-multiset of `kinds`: its orders as kinds."""
        terms = [(0, 0, 1, 1)]  # code, readers, n!, prod e!
        for t in kinds:
            st, k = self.strides[t], self.ids[t][1]
            terms = [
                (pc + e * st, n + e, 0, den * math.factorial(e))
                for pc, n, _, den in terms
                for e in range(k + 1)
            ]
        return [(pc, n, math.factorial(n) // den) for pc, n, _, den in terms]

    def extract(self, value: Value) -> Value:
        """The plain value: the coefficient of all the readers, times their labellings."""
        shift, full, labels = self.shift, self.full, self.labels
        low = (1 << shift) - 1
        return {key & low: c * labels for key, c in value.items() if key >> shift == full}


def _bits(mask: int, out: list[int]) -> None:
    while mask:
        bit = mask & -mask
        mask ^= bit
        out.append(bit)


def _parts(masks: Sequence[int]) -> list[list[int]] | None:
    """The items grouped by shared bits of their `masks`, or None when they are one group.

    Groups in the order of their first items, items in increasing order (as
    :meth:`_UnionFind.join_sharing` and :meth:`_UnionFind.groups`); an item
    with an empty mask is a group of its own.  Each group grows by passes
    over the items left, so the usual case (one group) takes a pass or two.
    """
    left = list(range(len(masks)))
    groups = []
    while left:
        reach = masks[left[0]]
        group = [left[0]]
        rest = left[1:]
        grew = True
        while grew and rest:
            grew = False
            others = []
            for i in rest:
                m = masks[i]
                if m & reach:
                    reach |= m
                    group.append(i)
                    grew = True
                else:
                    others.append(i)
            rest = others
        if not groups and not rest:
            return None
        group.sort()
        groups.append(group)
        left = rest
    return groups


def _flat_dead(f: int, infos: Sequence[_FlatBlock]) -> bool:
    """Is the flat state (facts `f`, its blocks' `infos`, equal blocks adjacent) proved dead?

    :func:`_unreachable` on its blocks: supply and demand of each consumed
    fact (every copy of a block counts), then relaxed reachability with the
    blocks' precedences (copies alike tested once).
    """
    demand: dict[int, int] = {}
    supply: dict[int, int] = {}
    for info in infos:
        for bit in info.demand:
            demand[bit] = demand.get(bit, 0) + 1
        for bit in info.supply:
            supply[bit] = supply.get(bit, 0) + 1
    for bit, uses in demand.items():
        if uses > supply.get(bit, 0) + (1 if f & bit else 0):
            return True
    reach = f
    pending = []
    ran = []
    last = None
    for info in infos:
        if info is last:
            continue
        last = info
        if not info.r & ~reach:
            reach |= info.a  # every action of it can run now, in its order
            continue
        bi = len(ran)
        ran.append(0)
        pending.extend((bi, j, r, a, pm) for j, (r, a, _, pm) in enumerate(info.block))
    while pending:
        rest = []
        for item in pending:
            bi, j, r, a, pm = item
            if pm & ~ran[bi] or r & ~reach:
                rest.append(item)
                continue
            ran[bi] |= 1 << j
            reach |= a
        if len(rest) == len(pending):
            return True
        pending = rest
    return False


def _tally(counts: dict[int, int], mask: int, times: int) -> None:
    while mask:
        bit = mask & -mask
        mask ^= bit
        counts[bit] = counts.get(bit, 0) + times


def _mask_value(value: Value, mask: int) -> Value:
    out: Value = {}
    for o, c in value.items():
        o &= mask
        out[o] = out.get(o, 0) + c
    return out


def _estimate(hub: int, typed: list[tuple]) -> float:
    """A rough size of the search space for a choice of hub facts (to compare choices)."""
    per_type: dict[tuple, list[int]] = {}
    for desc, children, priv, *_ in typed:
        entry = per_type.setdefault(desc, [0, len(children) + len(priv)])
        entry[0] += 1
    log = bin(hub).count("1") * math.log(2)
    for desc, (mult, bits) in per_type.items():
        states = 2.0**bits
        if desc[0] == _UNIQUE or mult == 1:
            log += bits * math.log(2) * mult
        else:
            # Multisets of `mult` block states out of `states`.
            log += math.lgamma(mult + states) - math.lgamma(mult + 1) - math.lgamma(states)
    return log

"""Precedences against the model: normalisation, consistency, counting orders.

A precedence ``a -> b`` (``b`` has ``after: [a]``) constrains only the
lowest common ancestor group ``N`` of ``a`` and ``b``: because every child of
``N`` is contiguous, ``a`` runs before ``b`` exactly when the child of ``N``
holding ``a`` runs before the child holding ``b`` (the thesis' "arbitrarily
choose a descendant").  So each precedence becomes one of

* an s-group fact: already true (redundant) or impossible (contradiction);
* an r-group fact: the group must run forwards, or backwards;
* a u-group edge between two of its children.

The allowed arrangements of different groups stay independent, so the
number of plans is a product over groups: 1 or 0 for an s-group, the number
of allowed directions (0, 1, 2) for an r-group, and the number of linear
extensions of the induced order on the children of a u-group
(:func:`count_linear_extensions`).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .._tree import LEAF, R, S, Tree, U

if TYPE_CHECKING:  # pragma: no cover
    from .budget import Budget

__all__ = ["NodeRules", "normalise", "count_linear_extensions", "linear_extensions", "lca"]

FORWARD, BACKWARD, BOTH = 1, 2, 3


def lca(tree: Tree, depth: Sequence[int], a: int, b: int) -> tuple[int, int, int]:
    """``(N, ca, cb)``: lowest common ancestor of leaves `a`, `b` and its two children.

    O(depth) by climbing from the deeper side.
    """
    parent = tree.parent
    x, y = a, b
    while depth[x] > depth[y]:
        x = parent[x]
    while depth[y] > depth[x]:
        y = parent[y]
    while parent[x] != parent[y]:
        x = parent[x]
        y = parent[y]
    return parent[x], x, y


@dataclass
class NodeRules:
    """The precedences of a domain, attached to the groups they constrain (internal).

    Attributes
    ----------
    upred : list
        Per node id: ``None``, or the tuple of sibling node ids (children of
        the same u-group) that must be complete before this node starts.
    rdir : list of int
        Per node id: allowed directions of an r-group (bit 1 forwards, bit 2
        backwards; 3 for every other node).
    why_dir : dict
        ``(r-node, direction bit)`` -> the precedence ``(a, b)`` (leaf ids)
        that forbids that direction.
    edges : dict
        u-node -> dict ``(child i, child j)`` -> the first precedence
        ``(a, b)`` that orders child i before child j.
    s_clash : list
        ``(s-node, (a, b))`` for every precedence that contradicts an s-group.
    redundant : list
        ``(node, (a, b))`` for precedences the model already implies.
    zero_nodes : list of int
        Groups with no allowed arrangement.
    """

    upred: list[tuple[int, ...] | None]
    rdir: list[int]
    why_dir: dict[tuple[int, int], tuple[int, int]] = field(default_factory=dict)
    edges: dict[int, dict[tuple[int, int], tuple[int, int]]] = field(default_factory=dict)
    s_clash: list[tuple[int, tuple[int, int]]] = field(default_factory=list)
    redundant: list[tuple[int, tuple[int, int]]] = field(default_factory=list)
    zero_nodes: list[int] = field(default_factory=list)
    u_preds: dict[int, list[int]] = field(default_factory=dict)

    @property
    def zero(self) -> bool:
        """True when some group has no allowed arrangement (no valid plan)."""
        return bool(self.zero_nodes)


def normalise(tree: Tree, precedences: Sequence[tuple[int, int]]) -> NodeRules:
    """Attach every precedence ``(a, b)`` (leaf ids, a before b) to its group.

    O(p * depth + sum of k^2 over constrained u-groups) for p precedences.
    """
    size = len(tree.kind)
    kind, children = tree.kind, tree.children
    rules = NodeRules([None] * size, [BOTH] * size)
    if not precedences or kind[tree.root] == LEAF:
        return rules
    depth = tree.leaf_depths()
    child_pos: dict[int, int] = {}
    for a, b in precedences:
        node, ca, cb = lca(tree, depth, a, b)
        k = kind[node]
        kids = children[node]
        assert kids is not None
        i = child_pos.get(ca)
        if i is None:
            i = kids.index(ca)
            child_pos[ca] = i
        j = child_pos.get(cb)
        if j is None:
            j = kids.index(cb)
            child_pos[cb] = j
        if k == S:
            if i < j:
                rules.redundant.append((node, (a, b)))
            else:
                rules.s_clash.append((node, (a, b)))
        elif k == R:
            forbidden = BACKWARD if i < j else FORWARD
            if rules.rdir[node] & forbidden:
                rules.rdir[node] &= ~forbidden
                rules.why_dir[(node, forbidden)] = (a, b)
        else:
            edges = rules.edges.setdefault(node, {})
            edges.setdefault((i, j), (a, b))
    # Zero-arrangement groups.
    zero = set()
    for node, _ in rules.s_clash:
        zero.add(node)
    for node, allowed in enumerate(rules.rdir):
        if allowed == 0:
            zero.add(node)
    for node, edges in rules.edges.items():
        kids = children[node]
        assert kids is not None
        k = len(kids)
        preds = [0] * k
        for i, j in edges:
            preds[j] |= 1 << i
        rules.u_preds[node] = preds
        for j, mask in enumerate(preds):
            if mask:
                rules.upred[kids[j]] = tuple(kids[i] for i in range(k) if mask >> i & 1)
        if _has_cycle(preds):
            zero.add(node)
    rules.zero_nodes = sorted(zero)
    return rules


def _has_cycle(preds: Sequence[int]) -> bool:
    """Kahn's algorithm on predecessor bitmasks."""
    k = len(preds)
    placed = 0
    progress = True
    while progress:
        progress = False
        for i in range(k):
            if not placed >> i & 1 and preds[i] & ~placed == 0:
                placed |= 1 << i
                progress = True
    return placed != (1 << k) - 1


def node_count(tree: Tree, rules: NodeRules, node: int, budget: Budget | None = None) -> int:
    """Allowed arrangements of one group's children."""
    k = tree.kind[node]
    if k == LEAF or k == S:
        return 0 if node in rules.zero_nodes else 1
    if k == R:
        return bin(rules.rdir[node]).count("1")
    kids = tree.children[node]
    assert kids is not None
    preds = rules.u_preds.get(node)
    if preds is None:
        return math.factorial(len(kids))
    return count_linear_extensions(preds, budget=budget)


def count_orders(tree: Tree, rules: NodeRules, budget: Budget | None = None) -> int:
    """Exact number of plans of the model that satisfy the precedences.

    Raises
    ------
    BudgetExceededError
        If counting the orders of a constrained u-group runs out of `budget`;
        the lower bound counts each group not yet counted as one order (it
        has at least one: the model has no contradiction).
    """
    from ..errors import BudgetExceededError

    if rules.zero:
        return 0
    if tree.kind[tree.root] == LEAF:
        return 1
    total = 1
    flips = 0
    kind = tree.kind
    for v in tree.preorder:
        k = kind[v]
        if k == R:
            if rules.rdir[v] == BOTH:
                flips += 1
        elif k == U:
            try:
                total *= node_count(tree, rules, v, budget)
            except BudgetExceededError:
                assert budget is not None
                raise budget.error(total << flips) from None
    return total << flips


def _comparability(preds: Sequence[int]) -> list[int]:
    """Bitmask neighbours of each element in the graph of the precedences `preds`."""
    adj = [0] * len(preds)
    for i, mask in enumerate(preds):
        m = mask
        while m:
            bit = m & -m
            m ^= bit
            adj[i] |= bit
            adj[bit.bit_length() - 1] |= 1 << i
    return adj


def _components(mask: int, adj: Sequence[int]) -> list[int]:
    """Connected components (bitmasks) of the comparability graph on `mask`."""
    comps = []
    rest = mask
    while rest:
        low = rest & -rest
        comp = low
        frontier = low
        while frontier:
            bit = frontier & -frontier
            frontier ^= bit
            new = adj[bit.bit_length() - 1] & mask & ~comp
            comp |= new
            frontier |= new
        comps.append(comp)
        rest &= ~comp
    return comps


def count_linear_extensions(
    preds: Sequence[int],
    mask: int | None = None,
    memo: dict[int, int] | None = None,
    budget: Budget | None = None,
) -> int:
    """Number of orders of ``0..k-1`` in which every ``i`` follows ``preds[i]``.

    `preds[i]` is a bitmask of the elements that must come before ``i``.
    Returns 0 if the order has a cycle.  With `mask`, count the orders of
    that subset only (constraints to elements outside it are ignored);
    `memo` may carry results between calls with the same `preds`; `budget`
    (internal) is spent once per set of elements visited.

    Notes
    -----
    Memoised over the sets of elements still to place: a set that falls
    apart into independent parts (no precedence between them) counts as the
    multinomial coefficient times the product of its parts; a connected set
    sums over its minimal elements.  That is exact, and fast both for sparse
    orders (many small parts) and dense ones (few down-sets); the worst case
    is exponential in k, as counting linear extensions is #P-complete.
    Iterative (explicit stack), memory O(number of sets visited).

    Examples
    --------
    >>> count_linear_extensions([0, 0, 0])          # no constraint: 3!
    6
    >>> count_linear_extensions([0, 0b01, 0b01])    # 0 first, then 1 and 2
    2
    >>> count_linear_extensions([0b10, 0b01])       # a cycle
    0
    """
    k = len(preds)
    full = (1 << k) - 1 if mask is None else mask
    if not any(preds):
        return math.factorial(bin(full).count("1"))
    if mask is None and _has_cycle(preds):
        return 0
    adj = _comparability(preds)
    fact = math.factorial
    if memo is None:
        memo = {}
    # Frames: (mask, parts, split?) once expanded.
    stack: list[tuple[int, list[int] | None, bool]] = [(full, None, False)]
    while stack:
        mask, parts, split = stack.pop()
        if mask in memo:
            continue
        if parts is None:
            if budget is not None:
                budget.spend()
            if mask & (mask - 1) == 0:  # zero or one element
                memo[mask] = 1
                continue
            comps = _components(mask, adj)
            if len(comps) > 1:
                parts, split = comps, True
            else:
                parts = []
                m = mask
                while m:
                    bit = m & -m
                    m ^= bit
                    if preds[bit.bit_length() - 1] & mask == 0:
                        parts.append(mask ^ bit)
                split = False
            stack.append((mask, parts, split))
            stack.extend((p, None, False) for p in parts if p not in memo)
            continue
        if split:
            value = fact(bin(mask).count("1"))
            for p in parts:
                value //= fact(bin(p).count("1"))
            for p in parts:
                value *= memo[p]
        else:
            value = sum(memo[p] for p in parts)
        memo[mask] = value
    return memo[full]


def linear_extensions(preds: Sequence[int]) -> Iterator[list[int]]:
    """Yield every order of ``0..k-1`` respecting `preds`, lexicographically.

    The same list object is yielded each time (copy it to keep it).  No dead
    ends on an acyclic order, so O(k^2) per order; iterative.

    Examples
    --------
    >>> [list(o) for o in linear_extensions([0, 0b001, 0])]
    [[0, 1, 2], [0, 2, 1], [2, 0, 1]]
    """
    k = len(preds)
    if k == 0:
        yield []
        return
    if _has_cycle(preds):
        return
    order: list[int] = []
    placed = 0
    # nxt[d] is the next candidate to try at depth d.
    nxt = [0] * (k + 1)
    depth = 0
    while depth >= 0:
        if depth == k:
            yield order
            depth -= 1
            placed &= ~(1 << order.pop())
            continue
        i = nxt[depth]
        while i < k and (placed >> i & 1 or preds[i] & ~placed):
            i += 1
        if i == k:
            nxt[depth] = 0
            depth -= 1
            if depth >= 0:
                placed &= ~(1 << order.pop())
            continue
        nxt[depth] = i + 1
        order.append(i)
        placed |= 1 << i
        depth += 1
        nxt[depth] = 0

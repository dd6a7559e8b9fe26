"""Counting, enumerating and sampling the plans of a model.

A plan is fixed by an *arrangement* of every group's children: an s-group
has one, an r-group two (forward, backward) and a u-group with k children
k!.  Arrangements of different groups are independent, so

* :func:`count` is the product of 1, 2 and k! over the groups;
* :func:`plans` runs an odometer over the arrangements (r-groups flip,
  u-groups step through permutations in lexicographic order), yielding
  each plan once;
* :func:`sample` picks every arrangement uniformly and independently, which
  is uniform over plans.
"""

from __future__ import annotations

import heapq
import math
import random
from collections import Counter
from collections.abc import Iterator, Sequence
from itertools import compress
from typing import TYPE_CHECKING

from ._tree import LEAF, R, Tree, U

if TYPE_CHECKING:  # pragma: no cover
    from .model import TEM

__all__ = ["count", "plans", "sample"]


def count(model: TEM) -> int:
    """Exact number of valid plans of `model`, in O(number of groups).

    See :meth:`TEM.count`.
    """
    tree = model._tree
    if tree is None:
        return 0
    from .compare import count_cached

    return count_cached(tree)


def count_tree(tree: Tree) -> int:
    """Count the plans of a :class:`Tree`: 2 per r-group times k! per u-group.

    Linear in the size of the tree (plus the cost of multiplying big
    integers, see :func:`_factorials`).  Multiplying the factors one by one
    into a growing integer would cost groups x digits, quadratic in n.  The
    pass over the nodes runs in C (``bytes``, ``bytes.translate``,
    ``itertools.compress``, ``collections.Counter``), in node-id order.
    """
    kinds = bytes(tree.kind)  # kind codes are 0..3
    is_u = kinds.translate(_U_MASK)  # 1 at the u-groups, 0 elsewhere
    sizes = Counter(map(len, compress(tree.children, is_u)))  # type: ignore[arg-type]
    return _factorials(sizes) << kinds.count(R)


#: ``bytes(kind).translate(_U_MASK)`` marks the u-groups of a kind list.
_U_MASK = bytes(1 if code == U else 0 for code in range(256))

#: u-groups with at most this many children are counted by prime exponents.
_SMALL = 64
_SMALL_PRIMES = [p for p in range(2, _SMALL + 1) if all(p % d for d in range(2, p))]


def _factorials(sizes: Counter[int]) -> int:
    """The product of ``k! ** m`` over the items ``k: m`` of `sizes`.

    For ``k <= 64`` the factorials are added up as prime exponents
    (Legendre's formula), so the result is a product of one power per prime
    below 64 (the power of 2 is a shift); bigger factorials come from
    :func:`math.factorial`.  The factors are multiplied two smallest first
    (:func:`_product`).  For a million actions in groups of up to six
    children this is a handful of big multiplications instead of 10^5.
    """
    exponent = dict.fromkeys(_SMALL_PRIMES, 0)
    factors = []
    for k, m in sizes.items():
        if k > _SMALL:
            factors.append(math.factorial(k) ** m)
            continue
        for p in _SMALL_PRIMES:
            if p > k:
                break
            q, v = p, 0
            while q <= k:
                v += k // q
                q *= p
            exponent[p] += m * v
    twos = exponent.pop(2)
    factors += [p**e for p, e in exponent.items() if e]
    return _product(factors) << twos


def _product(factors: list[int]) -> int:
    """The product of `factors`, always multiplying the two smallest (Huffman order).

    Keeps every multiplication between numbers of similar size, so the cost
    is that of the last few big multiplications rather than one per factor
    times the size of the running product.
    """
    if len(factors) <= 1:
        return factors[0] if factors else 1
    heap = [(x.bit_length(), i, x) for i, x in enumerate(factors)]
    heapq.heapify(heap)
    tag = len(factors)
    pop, push = heapq.heappop, heapq.heappush
    while len(heap) > 1:
        x = pop(heap)[2] * pop(heap)[2]
        push(heap, (x.bit_length(), tag, x))
        tag += 1
    return heap[0][2]


def _emit(tree: Tree, order: Sequence[Sequence[int] | None]) -> tuple[str, ...]:
    """The plan given by one arrangement (children order) per node."""
    names = tree.names
    kind = tree.kind
    out: list[str] = []
    append = out.append
    stack = [tree.root]
    pop, extend = stack.pop, stack.extend
    while stack:
        v = pop()
        if kind[v] == LEAF:
            append(names[v])
        else:
            extend(reversed(order[v] or ()))
    return tuple(out)


def _next_permutation(a: list[int]) -> bool:
    """Advance `a` to its next lexicographic permutation; False if it was last."""
    i = len(a) - 2
    while i >= 0 and a[i] >= a[i + 1]:
        i -= 1
    if i < 0:
        a.reverse()
        return False
    j = len(a) - 1
    while a[j] <= a[i]:
        j -= 1
    a[i], a[j] = a[j], a[i]
    a[i + 1 :] = reversed(a[i + 1 :])
    return True


def plans(model: TEM) -> Iterator[tuple[str, ...]]:
    """Yield every valid plan of `model` once, the canonical order first.

    O(n) per plan and O(n) memory.  See :meth:`TEM.plans`.
    """
    tree = model._tree
    if tree is None:
        return iter(())
    return _plans(tree)


def _plans(tree: Tree) -> Iterator[tuple[str, ...]]:
    kind, children = tree.kind, tree.children
    order: list[Sequence[int] | None] = list(children)
    # The digits of the odometer: groups with more than one arrangement.
    digits = [v for v in tree.preorder if kind[v] in (R, U)]
    # For u-groups, permute positions 0..k-1 and map them to children.
    perm: dict[int, list[int]] = {v: list(range(len(children[v]))) for v in digits if kind[v] == U}  # type: ignore[arg-type]
    while True:
        yield _emit(tree, order)
        i = len(digits) - 1
        while i >= 0:
            v = digits[i]
            kids = children[v]
            assert kids is not None
            if kind[v] == R:
                if order[v][0] == kids[0]:  # type: ignore[index]
                    order[v] = kids[::-1]
                    break
                order[v] = kids
            else:
                p = perm[v]
                more = _next_permutation(p)
                order[v] = [kids[j] for j in p]
                if more:
                    break
            i -= 1
        if i < 0:
            return


def check_rng(rng: object, what: str) -> random.Random:
    """`rng`, or a fresh ``random.Random()`` for None; a `TypeError` for anything else.

    A seed passed for the generator (``model.sample(7)``) used to fail deep
    inside with "'int' object has no attribute 'random'".

    Examples
    --------
    >>> check_rng(7, "sample")
    Traceback (most recent call last):
      ...
    TypeError: sample(rng) takes a random.Random, such as random.Random(7), not int
    """
    if rng is None:
        return random.Random()
    if not callable(getattr(rng, "random", None)):
        hint = f"random.Random({rng})" if isinstance(rng, int) else "random.Random(0)"
        raise TypeError(
            f"{what}(rng) takes a random.Random, such as {hint}, not {type(rng).__name__}"
        )
    return rng  # type: ignore[return-value]


def sample(model: TEM, rng: random.Random | None = None) -> tuple[str, ...]:
    """A plan drawn uniformly from the valid plans of `model`. O(n).

    See :meth:`TEM.sample`.
    """
    tree = model._require()
    rng = check_rng(rng, "sample")
    kind, children = tree.kind, tree.children
    order: list[Sequence[int] | None] = [None] * len(kind)
    rand = rng.random
    shuffle = rng.shuffle
    for v in tree.preorder:
        kids = children[v]
        k = kind[v]
        if k == R:
            order[v] = kids[::-1] if rand() < 0.5 else kids  # type: ignore[index]
        elif k == U:
            shuffled = list(kids)  # type: ignore[arg-type]
            shuffle(shuffled)
            order[v] = shuffled
        else:
            order[v] = kids
    return _emit(tree, order)

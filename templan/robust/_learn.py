"""Robust learning: floating actions and mistaken demos, with a report."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from .._tree import LEAF, R, S, Tree, U
from ..errors import DemoError, UnknownActionError
from ._detect import (
    Candidate,
    _simulated_p,
    _system,
    _with_lazy,
    candidates,
    chance_bound,
)
from ._diagnose import DemoVerdict, diagnose_demos, habit_draws, materialize
from ._free import RobustTEM, _Free, group_text, short

if TYPE_CHECKING:  # pragma: no cover
    pass

__all__ = ["learn_robust", "RobustReport", "FloatingReport", "report_text", "report_dict"]

#: The chance level of the restored structure a floating action needs, as a
#: multiple of ``alpha`` (its likelihood ratio must also reach ``4 / alpha``).
#: Where the u-group is (nearly) the whole model the likelihood test passes
#: whenever the structure test does, so this level alone bounds the false
#: alarms there: a third of ``alpha`` holds them near 1 in 300 sets.
CHANCE_FACTOR = 1 / 3

#: The Monte Carlo test of that level has two stages: a candidate passes when
#: none of ``ceil(FIRST_DRAWS / level)`` simulated draws (600 at ``alpha =
#: 0.01``) restores as much, or else at most ``ALLOWED`` of
#: ``ceil(DRAWS_PER_LEVEL / level)`` draws (8 of 3,000) do.  Under the null
#: (a chance uniform on [0, 1]) it passes with probability 0.97 ``level``
#: (computed by integrating both stages' binomials), so the level holds; a
#: floater whose chance is just below the level passes far more often than
#: with 300 draws and none allowed (0.002: 86% instead of 55%), and only
#: candidates with a few restoring draws among the first 600 run all 3,000.
FIRST_DRAWS = 2
DRAWS_PER_LEVEL = 10
ALLOWED = 8


@dataclass(frozen=True)
class FloatingReport:
    """Why an action was set aside as floating.

    Attributes
    ----------
    action : str
    scope : str
        ``"anywhere"`` or ``"inside <group>"``.
    given : bool
        True when the caller named the action; False when found by "auto".
    bits : float or None
        The structure its removal restores, in bits (``log2`` of the factor
        by which the number of plans of its group shrinks); None if given.
    p_value : float or None
        The chance of restoring that much by accident if the action were an
        ordinary member of its group; None if given.
    group_size : int or None
        Children of the u-group it sat in when it was found.
    breaks : tuple of str
        Groups of the core that the action lands inside in some demos but
        not in others, largest first.
    evidence : float or None
        How much likelier the demos are with the action floating than under
        the plain model, in bits (``log2`` of the likelihood ratio); None if
        given.
    """

    action: str
    scope: str
    given: bool
    bits: float | None = None
    p_value: float | None = None
    group_size: int | None = None
    breaks: tuple[str, ...] = ()
    evidence: float | None = None

    def __str__(self) -> str:
        text = f"{self.action!r} {self.scope}"
        if self.given:
            text += ": named by the caller"
        else:
            text += (
                f": restores {self.bits:.1f} bits in a group of {self.group_size}"
                f" (chance p {_p(self.p_value)})"
            )
            if self.evidence is not None:
                text += f", demos {self.evidence:.1f} bits likelier floating"
        if self.breaks:
            shown = ", ".join(self.breaks[:4])
            if len(self.breaks) > 4:
                shown += f", ... {len(self.breaks)} in all"
            text += f"; lands inside {shown} in some demos only"
        return text

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "action": self.action,
            "scope": self.scope,
            "given": self.given,
            "bits": None if self.bits is None else round(self.bits, 3),
            "p_value": self.p_value,
            "group_size": self.group_size,
            "breaks": list(self.breaks),
            "evidence": None if self.evidence is None else round(self.evidence, 3),
        }


def _p(p: float | None) -> str:
    if p is None:
        return "n/a"
    if p < 1e-6:
        return "< 1e-6"
    return f"<= {p:.2g}"


@dataclass(frozen=True)
class RobustReport:
    """What robust learning set aside, and why.

    Attributes
    ----------
    floating : tuple of FloatingReport
        One per floating action.
    outliers : tuple of DemoVerdict
        The demos set aside as likely mistakes (``outliers=``), with the
        groups they break and the edit that would fix them.
    kept : tuple of int
        Indices of the demos the model is learned from.
    n_demos : int
        How many demos were given.
    alpha : float
        The chance level used to find floating actions.
    """

    floating: tuple[FloatingReport, ...]
    outliers: tuple[DemoVerdict, ...]
    kept: tuple[int, ...]
    n_demos: int
    alpha: float

    def __str__(self) -> str:
        lines = []
        if self.floating:
            lines.append(f"floating actions ({len(self.floating)}):")
            lines.extend(f"  {f}" for f in self.floating)
        else:
            lines.append("floating actions: none")
        if self.outliers:
            lines.append(f"demos set aside ({len(self.outliers)}):")
            lines.extend(f"  {v}" for v in self.outliers)
        lines.append(f"learned from {len(self.kept)} of {self.n_demos} demos")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (used by ``templan learn --json``)."""
        return {
            "floating": [f.to_dict() for f in self.floating],
            "outliers": [v.to_dict() for v in self.outliers],
            "kept": list(self.kept),
            "n_demos": self.n_demos,
            "alpha": self.alpha,
        }


def report_text(model: RobustTEM) -> str:
    """The report section for `model`, as plain text (for the command line).

    Examples
    --------
    >>> from templan import learn
    >>> from templan.robust import report_text
    >>> print(report_text(learn(["a b c".split(), "b a c".split()], floating="auto")))
    floating actions: none
    learned from 2 of 2 demos
    """
    if model.report is None:
        return "floating actions: " + (", ".join(model.floating) or "none")
    return str(model.report)


def report_dict(model: RobustTEM) -> dict[str, Any]:
    """The report section for `model`, JSON-ready (for ``--json``)."""
    if model.report is None:
        return {"floating": [{"action": a, "given": True} for a in model.floating]}
    return model.report.to_dict()


# -- finding floating actions -------------------------------------------------------


@dataclass(frozen=True)
class _Evidence:
    action: str
    bits: float
    p_value: float
    group_size: int
    evidence: float


def _orders(tree: Tree, demos: Sequence[Sequence[str]]) -> list[list[int]]:
    index = tree.index
    seen: set[tuple[str, ...]] = set()
    out = []
    for d in demos:
        key = tuple(d)
        if key in seen:
            continue
        seen.add(key)
        out.append([index[a] for a in d])
    return out


def _evidence(bits: float, k: int, k_demos: int, n: int) -> float:
    """How much likelier the demos are with the action floating, in bits.

    The action is a leaf of a u-group of ``k`` children whose removal
    restores `bits`, in ``k_demos`` distinct demos of ``n`` actions.  Under
    the plain model ``P`` every demo has probability ``1 / count(P)`` (the
    size principle); with the action floating, ``1 / (count(C) * n)``: a
    plan of the core ``C`` (the model of the demos without it) times one of
    its ``n`` places, anywhere.  Since ``count(P) / count(C) = k * 2 **
    bits``, the log-likelihood ratio is ``k_demos * (bits + log2(k / n))``.
    O(1).
    """
    return k_demos * (bits + math.log2(k) - math.log2(n))


def _is_floating(c: Candidate, n: int, alpha: float, min_bits: float) -> tuple[bool, float, float]:
    """Does candidate `c` pass the tests of structure?  ``(passes, p, evidence)``.

    It must restore `min_bits`, make the demos at least ``4 / alpha`` times
    likelier (:func:`_evidence`), and restore more than an ordinary member
    of its u-group does by chance, at level ``CHANCE_FACTOR * alpha``
    (under uniform and under lazy-traversal arrangements, the larger).
    Demos count once per distinct sequence of its u-group's parent (the
    candidate's ``k_demos``): demos that read the same there say nothing
    more about it (two of a teaching set's three demos often do).
    """
    if c.bits < min_bits or c.bits <= 1e-9:
        return False, 1.0, 0.0
    evidence = _evidence(c.bits, c.k, c.k_demos, n)
    if evidence < math.log2(4.0 / alpha):
        return False, 1.0, evidence
    level = CHANCE_FACTOR * alpha
    p = _chance(c, level)
    return p < level, p, evidence


def _chance(c: Candidate, level: float) -> float:
    """The two-stage Monte Carlo chance of `c` (see ``FIRST_DRAWS``): below
    `level` when it passes under uniform and, where they differ, under
    lazy-traversal arrangements; the larger of the two."""
    shape = _system(c.parent, c.k, c.leaves)
    bound = min(1.0, c.leaves * chance_bound(c.k, c.k_local))
    uniform = bound if bound < level else _two_stage(c.bits, shape, c.k_demos, level, ((), ()))
    return _with_lazy(
        uniform, level, shape, c.weights, lambda w: _two_stage(c.bits, shape, c.k_demos, level, w)
    )


def _two_stage(
    bits: float,
    shape: tuple[int, int, int, int, int],
    k_demos: int,
    level: float,
    weights: tuple[tuple[int, ...], tuple[int, ...]],
) -> float | None:
    """One sampler's stage test; a value below `level` means it passes."""
    first = max(100, math.ceil(FIRST_DRAWS / level))
    p = _simulated_p(bits, shape, k_demos, 1.0 / (first + 1) + 1e-12, first, weights)
    if p is None or p <= 1.0 / (first + 1) + 1e-12:
        return p  # none of the first draws restored as much
    total = max(first, math.ceil(DRAWS_PER_LEVEL / level))
    passing = (ALLOWED + 1) / (total + 1)
    p = _simulated_p(bits, shape, k_demos, passing + 0.5 / (total + 1), total, weights)
    if p is None or p <= passing + 1e-12:
        return p
    return max(p, level)


def _significant(
    demos: Sequence[Sequence[str]], alpha: float, min_bits: float, only: str | None = None
) -> list[tuple[float, str, int, float]]:
    """Significant candidates ``(bits, action, k, p)``, most restoring first.

    Stops at the first significant one unless `only` names the action to
    judge.
    """
    from ..learn import learn

    tree = learn(demos)._require()
    if tree.n <= 2:
        return []
    cands = candidates(tree, _orders(tree, demos))
    index = tree.index
    out = []
    for c in sorted(cands, key=lambda c: (-c.bits, index[c.action])):
        if only is not None and c.action != only:
            continue
        if c.bits < min_bits or c.bits <= 1e-9:
            break
        ok, p, _ = _is_floating(c, tree.n, alpha, min_bits)
        if ok:
            out.append((c.bits, c.action, c.k, p))
            break
    return out


def _survives(demos: Sequence[Sequence[str]], action: str, alpha: float, min_bits: float) -> bool:
    """Is `action` still significant with any one distinct demo left out?"""
    distinct = list(dict.fromkeys(tuple(d) for d in demos))
    if len(distinct) < 3:
        return False
    for j in range(len(distinct)):
        rest = distinct[:j] + distinct[j + 1 :]
        if not _significant(rest, alpha, min_bits, only=action):
            return False
    return True


def find_floating(
    demos: Sequence[Sequence[str]],
    alpha: float,
    max_floating: int | None = None,
    jackknife: bool = False,
    min_bits: float = 2.0,
) -> list[_Evidence]:
    """Greedy search for floating actions (see :mod:`templan.robust._detect`)."""
    from ..learn import learn

    found: list[_Evidence] = []
    current = [tuple(d) for d in demos]
    while max_floating is None or len(found) < max_floating:
        if len(set(current)) < 3:
            break  # two demos cannot tell a floating action from an ordinary one
        tree = learn(current)._require()
        if tree.n <= 2:
            break
        cands = candidates(tree, _orders(tree, current))
        index = tree.index
        best = None
        for c in sorted(cands, key=lambda c: (-c.bits, index[c.action])):
            if c.bits < min_bits or c.bits <= 1e-9:
                break
            ok, p, evidence = _is_floating(c, tree.n, alpha, min_bits)
            if not ok:
                continue
            draws = core_draws(current, c.action)
            if draws is not None and draws < c.k_demos:  # habits: worth fewer draws
                if draws < 3:
                    continue
                c = replace(c, k_demos=draws, k_local=min(c.k_local, draws))
                ok, p, evidence = _is_floating(c, tree.n, alpha, min_bits)
                if not ok:
                    continue
            if jackknife and not _survives(current, c.action, alpha, min_bits):
                continue
            if placement_chance(current, c.action) < alpha:
                continue  # always in the same part of its scope: bound to it, not floating
            best = _Evidence(c.action, c.bits, p, c.k, evidence)
            break
        if best is None:
            break
        found.append(best)
        current = [tuple(a for a in d if a != best.action) for d in current]
    return found


def core_draws(demos: Sequence[Sequence[str]], action: str) -> int | None:
    """How many independent draws the demos without `action` are worth, or None
    when they show no habit.

    The tests of a floating action count the demos (distinct in its
    u-group's parent) as independent draws of the model: arrangements of
    its u-group's children for the chance level, plans for the likelihood.
    People repeat their habits, so recordings agree more than independent
    draws would, and a step the task leaves free, moved about by people who
    otherwise do the task their own way every time, looks like a floating
    action whose removal restores structure, which is only their habits.
    So the demos without `action` (its core demos, the distinct ones) are
    judged by the habit test of the slip evidence
    (:func:`templan.robust._diagnose.habit_draws`: how many pairs of
    children of the core's u-groups do all of them keep in one order?).
    When they are worth fewer draws than there are distinct core demos, that
    number is the answer; otherwise None (no habit shows, and demos whose
    core repeats while the action moves count in full: that is how a
    floating action shows itself).  Demos drawn uniformly or by lazy
    traversal show no habit in 98% to 100% of the sets.  O(K n + K m) steps
    on bit sets for u-groups of m children.

    Examples
    --------
    >>> demos = [list(d) for d in ["gdxafbce", "cgdfxeab", "gdxfacbe", "gxcfdeab", "gxdfabec"]]
    >>> core_draws(demos, "x")   # two persons' orders of the others, with a swap each time
    2
    >>> core_draws([list("xabc"), list("axbc"), list("abxc")], "x") is None
    True
    """
    from ..learn import learn, positions

    distinct = list(dict.fromkeys(tuple(a for a in d if a != action) for d in demos))
    if len(distinct) < 3:
        return None
    tree = learn(distinct)._require()
    draws = habit_draws(tree, [positions(d, tree.index, tree.names, None) for d in distinct])
    return draws if draws < len(distinct) else None


def placement_chance(demos: Sequence[Sequence[str]], action: str) -> float:
    """How likely a floating `action` keeps to one side of some action as it does in `demos`.

    A floating action lands at a uniformly random place of its scope in
    every demo, independently (``n + 1`` places among the ``n`` core actions
    for *anywhere*, the ``|G| - 1`` places strictly inside a group ``G``).
    So it comes before a core action ``c`` of its scope with probability
    ``(places before c) / (places)``, in each demo.  A step of the task that
    is merely free (it may come early, but is always done before some later
    step) keeps to one side of that step in every demo, which a floating
    action does with the product of those probabilities over the demos.
    The answer is the smallest such product over the actions of the scope
    and both sides, times the number of those (2 per action: a union
    bound).  Distinct demos only.  O(K n).
    """
    from ..learn import learn

    distinct = list(dict.fromkeys(tuple(d) for d in demos))
    core = learn([tuple(a for a in d if a != action) for d in distinct])._require()
    interval, _ = scope_and_breaks(core, distinct, action)
    index = core.index
    lo, hi = (0, core.n - 1) if interval is None else interval
    size = hi - lo + 1
    places = size + 1 if interval is None else size - 1
    first = 0 if interval is None else 1  # the first place: before the first action, or after it
    before = [1.0] * size  # chance of `action` before each core action in every demo so far
    after = [1.0] * size
    for d in distinct:
        rank = 0
        slot = None
        ranks = [0] * size
        for a in d:
            if a == action:
                slot = rank
            elif lo <= index[a] <= hi:
                ranks[index[a] - lo] = rank
                rank += 1
        assert slot is not None
        for j, r in enumerate(ranks):
            ahead = max(0, r - first + 1)  # places before action j: first..r
            if slot <= r:
                before[j] *= ahead / places
                after[j] = 0.0
            else:
                after[j] *= 1 - ahead / places
                before[j] = 0.0
    tests = 2 * size
    smallest = min(x for x in before + after if x > 0.0) if any(before + after) else 1.0
    return min(1.0, tests * smallest)


# -- scopes --------------------------------------------------------------------------


def _lca(tree: Tree, depth: Sequence[int], a: int, b: int) -> int:
    parent = tree.parent
    while depth[a] > depth[b]:
        a = parent[a]
    while depth[b] > depth[a]:
        b = parent[b]
    while a != b:
        a = parent[a]
        b = parent[b]
    return a


def _child_index(tree: Tree, v: int, x: int) -> int:
    """Index among `v`'s children of the child containing descendant `x`."""
    parent = tree.parent
    while parent[x] != v:
        x = parent[x]
    kids = tree.children[v]
    assert kids is not None
    return kids.index(x)


def scope_and_breaks(
    tree: Tree, demos: Sequence[Sequence[str]], action: str
) -> tuple[tuple[int, int] | None, list[int]]:
    """The smallest core group strictly containing `action` in every demo that
    has it (``None``: anywhere), and the nodes it lands inside in some of
    those demos but not all.

    The nodes strictly containing the action's place in a demo are the
    common ancestors of its two core neighbours there, so the scope node is
    the lowest common ancestor over the demos; for an s- or r-group it is
    narrowed to the run of children that the neighbours fall in.
    """
    n = tree.n
    index = tree.index
    depth = tree.leaf_depths()
    count = [0] * len(tree.kind)
    lcas: list[tuple[int, int, int]] = []
    anywhere = n < 2
    total = 0
    for d in demos:
        if action not in d:
            continue
        total += 1
        order = [index[a] for a in d if a in index]
        slot = sum(1 for a in d[: list(d).index(action)] if a in index)
        if slot == 0 or slot == n:
            anywhere = True
            continue
        a, b = order[slot - 1], order[slot]
        v = _lca(tree, depth, a, b)
        lcas.append((v, a, b))
        x = v
        while x >= 0:
            count[x] += 1
            x = tree.parent[x]
    breaks = [v for v in tree.preorder if 0 < count[v] < total and v != tree.root]
    breaks.sort(key=lambda v: (tree.start[v] - tree.end[v], tree.start[v]))
    if anywhere or total == 0:
        return None, breaks
    node = lcas[0][0]
    for v, _, _ in lcas[1:]:
        node = _lca(tree, depth, node, v)
    kind = tree.kind[node]
    kids = tree.children[node]
    assert kids is not None
    if kind == U or kind == LEAF:
        return (tree.start[node], tree.end[node]), breaks
    lo, hi = len(kids), -1
    for v, a, b in lcas:
        if v == node:
            idx = (_child_index(tree, node, a), _child_index(tree, node, b))
        else:
            idx = (_child_index(tree, node, v),) * 2
        lo = min(lo, *idx)
        hi = max(hi, *idx)
    return (tree.start[kids[lo]], tree.end[kids[hi]]), breaks


def plain_places(
    plain: Tree, demos: Sequence[Sequence[str]], action: str, core: Tree | None = None
) -> list[Sequence[str]]:
    """`demos` and plans that put `action` at the places the plain model
    gives it, for the scope to be read off.

    `plain` is the plain model of `demos` (floating actions and all), `core`
    the model of the demos without the floating actions.  When `action` is a
    child of a u-group there, every plan of the plain model may have it
    anywhere among the u-group's actions, first and last included; a scope
    read off the demos alone may leave those places out (they never show
    them), so robust learning would reject plans the plain model accepts,
    and not because of any structure the floating action's removal
    restores.  So each demo also counts with `action` moved to that group's
    first and to its last place.  Between the two, the action's neighbours
    lie inside the span of the u-group's other actions, which a group
    containing both ends contains.

    At the first or last place of its parent (any place of a u-group's
    parent, the ends of an r-group's, the end it is at of an s-group's), the
    action's other neighbour lies outside the parent, and which actions can
    be there depends on how the groups above are arranged, not on how the
    demos arranged them: with `core`, two or three core plans are added in
    which the parent's other actions come as early (as late) as the core
    allows, with `action` just before (after) them (:func:`_extreme_plans`).
    So the scope keeps every place the plain model gives the action in every
    plan of the plain model whose other actions form a plan of the core.
    O(K n).

    Examples
    --------
    >>> from templan import learn
    >>> demos = [list("abxcd"), list("cxabd"), list("bcaxd")]
    >>> print(learn(demos))
    <[a b x c] d>
    >>> [''.join(d) for d in plain_places(learn(demos)._require(), demos, "x")]
    ['abxcd', 'cxabd', 'bcaxd', 'xabcd', 'abcxd', 'xcabd', 'cabxd', 'xbcad', 'bcaxd']
    """
    out = list(demos)
    x = plain.index.get(action)
    if x is None:
        return out
    v = plain.parent[x]
    if v < 0:
        return out
    names = plain.names
    inside = {names[i] for i in range(plain.start[v], plain.end[v] + 1)} - {action}
    if plain.kind[v] == U:
        for d in demos:
            rest = [a for a in d if a != action]
            where = [i for i, a in enumerate(rest) if a in inside]
            if not where:
                continue
            lo, hi = where[0], where[-1] + 1
            out.append(rest[:lo] + [action] + rest[lo:])
            out.append(rest[:hi] + [action] + rest[hi:])
    if core is None:
        return out
    kids = plain.children[v]
    assert kids is not None
    i = kids.index(x)
    kind, k = plain.kind[v], len(kids)
    if kind == U or (kind == R and i in (0, k - 1)):
        ends = (True, False)  # just before the parent's other actions, or just after them
    else:
        ends = tuple(first for first, end in ((True, 0), (False, k - 1)) if i == end)
    group = sorted(core.index[a] for a in inside if a in core.index)
    if not group or group[-1] - group[0] + 1 != len(group):
        return out
    for first in ends:
        for order in _extreme_plans(core, group[0], group[-1], first):
            plan = [core.names[j] for j in order]
            where = [j for j, a in enumerate(plan) if a in inside]
            at = where[0] if first else where[-1] + 1
            out.append(plan[:at] + [action] + plan[at:])
    return out


def _extreme_plans(tree: Tree, lo: int, hi: int, first: bool) -> list[list[int]]:
    """Plans of `tree` (reference indices) in which the group `lo..hi` (a node
    or a run of a linear node's children) starts (`first`) or ends the
    largest groups above it that it can start or end: at each level up, a
    u-group puts the child holding it first (last), an r-group is turned so
    that it is, an s-group keeps its order; the first level where it cannot
    stops the climb, and if that level is an r-group both of its orientations
    are returned (the neighbour outside then lies on either side).  O(n)
    each, no recursion.
    """
    # The lowest node covering lo..hi.
    v = lo
    while not (tree.start[v] <= lo and tree.end[v] >= hi):
        v = tree.parent[v]
    arrange: dict[int, tuple[int, ...]] = {}
    blocked: int | None = None
    if tree.start[v] == lo and tree.end[v] == hi:
        node, a, b = tree.parent[v], -1, -1
        if node >= 0:
            kids = tree.children[node]
            assert kids is not None
            a = b = kids.index(v)
    else:
        node = v
        kids = tree.children[v]
        assert kids is not None
        a = next(j for j, c in enumerate(kids) if tree.start[c] == lo)
        b = next(j for j, c in enumerate(kids) if tree.end[c] == hi)
    while node >= 0:
        kids = tree.children[node]
        assert kids is not None
        k = len(kids)
        kind = tree.kind[node]
        if kind == U:
            rest = tuple(c for j, c in enumerate(kids) if j != a)
            arrange[node] = (kids[a], *rest) if first else (*rest, kids[a])
        elif kind == R and (a == 0 or b == k - 1):
            forward = (a == 0) if first else (b == k - 1)
            arrange[node] = kids if forward else kids[::-1]
        elif kind == S and (a == 0 if first else b == k - 1):
            arrange[node] = kids
        else:
            blocked = node
            break
        parent = tree.parent[node]
        if parent >= 0:
            pk = tree.children[parent]
            assert pk is not None
            a = b = pk.index(node)
        node = parent
    variants = [arrange]
    if blocked is not None and tree.kind[blocked] == R:
        kids = tree.children[blocked]
        assert kids is not None
        variants = [{**arrange, blocked: kids}, {**arrange, blocked: kids[::-1]}]
    plans = []
    for choice in variants:
        plan: list[int] = []
        stack = [tree.root]
        while stack:
            u = stack.pop()
            ch = tree.children[u]
            if ch is None:
                plan.append(u)
                continue
            stack.extend(reversed(choice.get(u, ch)))
        plans.append(plan)
    return plans


def _merge_overlaps(free: list[_Free]) -> None:
    """Widen overlapping scopes (runs of one linear node) to their union."""
    changed = True
    while changed:
        changed = False
        for a in free:
            for b in free:
                if a.lo is not None and b.lo is not None and a.lo < b.lo <= a.hi < b.hi:  # type: ignore[operator]
                    lo, hi = a.lo, b.hi
                    for f in (a, b):
                        f.lo, f.hi, f.size = lo, hi, hi - lo + 1  # type: ignore[operator]
                    changed = True


# -- the learner ---------------------------------------------------------------------


def names_option(keyword: str, value: object) -> str | list[str] | None:
    """`value` of a keyword that takes ``"auto"``, None or action names, checked.

    >>> names_option("floating", ("x", "y")), names_option("floating", "auto")
    (['x', 'y'], 'auto')
    >>> names_option("optional", 1)
    Traceback (most recent call last):
    ...
    ValueError: optional must be 'auto', None or a list of action names, not 1
    """
    what = f"{keyword} must be 'auto', None or a list of action names, not {value!r}"
    if value is None or value == "auto":
        return value  # type: ignore[return-value]
    if isinstance(value, str):
        raise ValueError(f"{what} (did you mean [{value!r}]?)")
    try:
        return list(value)  # type: ignore[call-overload, no-any-return]
    except TypeError:
        raise ValueError(what) from None


def learn_robust(
    demos: Iterable[Sequence[str]],
    *,
    floating: str | Iterable[str] | None = "auto",
    outliers: int = 0,
    alpha: float = 0.01,
    min_bits: float = 2.0,
    scope: str = "group",
    max_floating: int | None = None,
) -> RobustTEM:
    """Learn a model that survives floating actions and mistaken demos.

    First the floating actions are found (``"auto"``) or taken as given;
    they are taken out of every demo.  Then, with `outliers`, up to that many
    demos that a single edit would make fit the others are set aside (see
    :func:`diagnose_demos`).  The core model is learned from the rest, each
    floating action gets its scope, and the report says what was set aside
    and why.

    Parameters
    ----------
    demos : iterable of sequence of str
        Demonstrations over the same actions.
    floating : "auto", list of str, or None
        ``"auto"`` finds floating actions: an action is floating when taking
        it out restores at least `min_bits` of structure, more than chance
        would at level ``alpha / 3`` if it were an ordinary member of its
        group (its children arranged uniformly, or as lazy traversal
        arranges them, whichever is likelier to restore as much), the
        demos are at least ``4 / alpha`` times likelier with it floating
        than under the plain model (the size principle, over the whole
        model), and it does not keep to one side of another action of
        its scope in every demo more than a randomly placed action would at
        level `alpha` (see ``docs/robust.md``).
        A list names them; None means none.
    outliers : int
        Set aside at most this many demos as likely mistakes.  With
        ``outliers > 0``, an "auto" floating action must also stay
        significant when any one demo is left out, so that one mistaken demo
        cannot make its actions look floating.
    alpha : float
        Chance level for "auto" (default 0.01).
    min_bits : float
        For "auto", the least structure a floating action's removal must
        restore, in bits (2: its group's arrangements divided by 4 at
        least), whatever the chance level and the likelihood.
    scope : "group" or "anywhere"
        Where a floating action may go: strictly inside the smallest group
        of the core that contains it in every demo, and at every place the
        plain model gives it in a plan whose other actions form a plan of
        the core (the default: the most specific choice
        the demos allow that takes no place away from the plain model; see
        :func:`plain_places`), or anywhere.
    max_floating : int, optional
        Find at most this many floating actions.

    Returns
    -------
    RobustTEM
        The core model, the floating actions with their scopes, and
        ``.report`` (a :class:`RobustReport`).  Without floating actions or
        set-aside demos it equals ``learn(demos)``.

    Raises
    ------
    DemoError
        As for :func:`templan.learn` (with demo and position), or if every
        action but one is named floating.
    UnknownActionError
        If a named floating action is not in the demos.
    ValueError
        For a bad `floating`, `outliers`, `alpha`, `min_bits`, `scope` or
        `max_floating`.

    Notes
    -----
    "auto" is greedy: the significant candidate that restores most is taken,
    then the search starts again without it.  Each round costs O(K n) plus
    small models of the u-groups' children; the likelihood ratio is O(1)
    per candidate (it follows from the restored structure); the chance
    level of a candidate whose likelihood ratio passes comes from a bound
    or a fixed-seed simulation of ``6 / alpha`` draws (``30 / alpha`` near the level) at most
    (twice: uniform and lazy-traversal arrangements), cached per system and
    process.  Results are deterministic.

    Examples
    --------
    >>> from templan.robust import learn_robust
    >>> demos = [
    ...     "a b c phone d e f g h".split(),
    ...     "b a c d e phone f h g".split(),
    ...     "phone c a b d f e g h".split(),
    ...     "c b a d e f g phone h".split(),
    ... ]
    >>> model = learn_robust(demos)
    >>> print(model)
    <{{a b} c} d {e f} {g h}> + floating phone anywhere
    >>> model.accepts("a b c d e f phone g h".split())
    True
    """
    from ..learn import learn

    floating = names_option("floating", floating)
    if isinstance(outliers, bool) or not isinstance(outliers, int) or outliers < 0:
        raise ValueError(f"outliers must be an int >= 0, not {outliers!r}")
    if not isinstance(alpha, (int, float)) or isinstance(alpha, bool) or not 0 < alpha < 1:
        raise ValueError(f"alpha must be in (0, 1), not {alpha!r}")
    if not min_bits >= 0:
        raise ValueError(f"min_bits must be >= 0, not {min_bits!r}")
    if scope not in ("group", "anywhere"):
        raise ValueError(f"scope must be 'group' or 'anywhere', not {scope!r}")
    if max_floating is not None and max_floating < 0:
        raise ValueError(f"max_floating must be >= 0, not {max_floating!r}")
    items = materialize(demos)
    full = learn(items)  # validates everything, errors name demo and position
    names = full.actions
    evidence: dict[str, _Evidence] = {}
    if floating == "auto":
        for e in find_floating(items, alpha, max_floating, outliers > 0, min_bits):
            evidence[e.action] = e
        chosen = list(evidence)
    elif floating is None:
        chosen = []
    else:
        chosen = []
        for a in floating:
            if not isinstance(a, str) or a not in full._require().index:
                raise UnknownActionError(a, names)
            if a not in chosen:
                chosen.append(a)
        if len(chosen) >= len(names) - 1 and chosen:
            raise DemoError(
                f"{len(chosen)} of {len(names)} actions named floating:"
                " at least two core actions must remain"
            )
    drop = set(chosen)
    core_demos = [tuple(a for a in d if a not in drop) for d in items]
    kept = list(range(len(items)))
    set_aside: tuple[DemoVerdict, ...] = ()
    if outliers:
        diagnosis = diagnose_demos(core_demos, max_outliers=outliers)
        set_aside = diagnosis.suspects
        kept = list(diagnosis.kept)
        core = diagnosis.model
    else:
        core = learn(core_demos) if drop else full
    tree = core._require()
    kept_demos = [items[k] for k in kept]
    plain = (learn(kept_demos) if len(kept) < len(items) else full)._require() if chosen else None
    free: list[_Free] = []
    reports: list[FloatingReport] = []
    for a in chosen:
        _, breaks = scope_and_breaks(tree, kept_demos, a)
        assert plain is not None
        interval, _ = scope_and_breaks(tree, plain_places(plain, kept_demos, a, tree), a)
        if scope == "anywhere":
            interval = None
        lo, hi = interval if interval is not None else (None, None)
        free.append(_Free(a, lo, hi, True))
        reports.append(
            FloatingReport(
                a,
                "",
                a not in evidence,
                evidence[a].bits if a in evidence else None,
                evidence[a].p_value if a in evidence else None,
                evidence[a].group_size if a in evidence else None,
                tuple(short(tree, v) for v in breaks),
                evidence[a].evidence if a in evidence else None,
            )
        )
    _merge_overlaps(free)
    final = []
    for f, r in zip(free, reports):
        text = "anywhere" if f.lo is None else "inside " + group_text(tree, f.lo, f.hi)  # type: ignore[arg-type]
        final.append(
            FloatingReport(
                r.action, text, r.given, r.bits, r.p_value, r.group_size, r.breaks, r.evidence
            )
        )
    report = RobustReport(tuple(final), set_aside, tuple(kept), len(items), alpha)
    return RobustTEM._from_free(core, free, report)

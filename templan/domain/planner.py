"""Planning in a domain: validate, count, enumerate, sample, step without dead ends.

Two regimes, chosen per domain:

* **Precedences only** (no action ``requires`` a fact, no goal).  Every
  precedence constrains one group (:mod:`templan.domain.rules`), the groups'
  arrangements stay independent, and a prefix can be completed exactly when
  every group entered so far was entered in an allowed way: a u-group child
  only once the children it must follow are complete, an r-group only from
  an allowed end.  So :meth:`Planner.valid_next` is the executor's valid next
  actions filtered by that local test (O(depth) each), ``count()`` is a
  product of per-group counts, and ``plans()`` runs the core odometer over
  the allowed arrangements only.
* **State** (STRIPS facts).  Whether a prefix can be completed depends on
  the facts, so the planner searches, memoised on (model progress, true
  facts).  Model progress is the set of executed actions, a bitmask: for a
  prefix that the model accepts, that set fixes the executor state (which
  groups are open, each r-group's direction).  Facts are a bitmask too, and
  the memo key is one int.  Searches are iterative (explicit stacks).
"""

from __future__ import annotations

import itertools
import math
import random
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING

from .._tree import LEAF, R, S, U
from ..check import PlanCheck, Problem, _abbreviate, _plan_positions, accepts_positions
from ..errors import BudgetExceededError, TemplanError
from ..execute import _COMPLETE, _NOTHING_STARTED, Executor, _prefix_of
from ..learn import check_sequence
from ..orders import _emit
from .budget import Budget
from .core import Diagnostic, _DomainProblem
from .rules import (
    BACKWARD,
    BOTH,
    FORWARD,
    _comparability,
    _components,
    count_linear_extensions,
    linear_extensions,
    normalise,
)

if TYPE_CHECKING:  # pragma: no cover
    from .._tree import Tree
    from .best import _Best
    from .core import Domain
    from .counting import _Counter, _SharedCounts
    from .rules import NodeRules

__all__ = ["Planner"]

_base_next = Executor._next_leaves
_base_advance = Executor._advance
_base_undo = Executor.undo
_base_diagnose = Executor._diagnose


def _facts_text(facts: Sequence[str], where: str = "here") -> str:
    if len(facts) == 1:
        return f"requires {facts[0]}, which is false {where}"
    shown = ", ".join(facts[:-1]) + " and " + facts[-1]
    return f"requires {shown}, which are false {where}"


def _extensions_factory(kids: Sequence[int], preds: Sequence[int]) -> Callable[[], Iterator]:
    """A function giving a fresh iterator over the allowed orders of `kids`."""

    def factory() -> Iterator[list[int]]:
        return ([kids[i] for i in o] for o in linear_extensions(preds))

    return factory


def _permutations_factory(kids: Sequence[int]) -> Callable[[], Iterator[list[int]]]:
    """A function giving a fresh iterator over every order of `kids`, lexicographically."""

    def factory() -> Iterator[list[int]]:
        return map(list, itertools.permutations(kids))

    return factory


def _weights(
    preds: Sequence[int],
    adj: Sequence[int],
    remaining: int,
    options: Sequence[int],
    memo: dict[int, int],
    budget: Budget | None,
) -> list[int]:
    """``count_linear_extensions(preds, remaining ^ b)`` for each option `b`, exactly.

    `remaining` splits into independent parts C_1..C_m (sizes s_j, e_j orders
    each), and its orders number N! / prod s_j! * prod e_j.  Placing `b` of
    part C changes only C, so its weight is that with s_C - 1 and e(C - b):
    (N-1)! * P * e(C - b) * s_C / (e_C * Q), with P = prod e_j, Q = prod s_j!.
    A part of one element (an action no precedence ties) has e(C - b) = 1,
    so a wide u-group with few precedences costs O(k) a step instead of
    O(k) counts of O(k) each; the weights are the same integers.
    """
    fact = math.factorial
    comps = _components(remaining, adj)
    part_of: dict[int, int] = {}
    sizes, counts = [], []
    big_p, big_q = 1, 1
    for j, comp in enumerate(comps):
        size = comp.bit_count()
        e = 1 if size == 1 else count_linear_extensions(preds, comp, memo, budget)
        sizes.append(size)
        counts.append(e)
        big_p *= e
        big_q *= fact(size)
        m = comp
        while m:
            bit = m & -m
            m ^= bit
            part_of[bit] = j
    n = sum(sizes)
    head = fact(n - 1) * big_p
    out = []
    for b in options:
        j = part_of[b]
        size = sizes[j]
        rest = 1 if size == 1 else count_linear_extensions(preds, comps[j] ^ b, memo, budget)
        out.append(head * rest * size // (counts[j] * big_q))
    return out


def _sample_orders(
    tree: Tree,
    rules: NodeRules,
    le_memo: dict[int, dict[int, int]],
    rng: random.Random,
    budget: Budget | None = None,
) -> tuple[str, ...]:
    """A plan of `tree` drawn uniformly from the orders its precedences `rules` allow.

    Precedences only (no facts): an r-group's direction, a u-group's order
    (a uniform linear extension of its children's precedences, weighted by
    :func:`~templan.domain.rules.count_linear_extensions`, memoised per group
    in `le_memo`).  The draw of :meth:`_Engine.sample` for such a domain.
    """
    if tree.kind[tree.root] == LEAF:
        return (tree.names[0],)
    kind, children = tree.kind, tree.children
    order: list[list[int] | None] = [None] * len(kind)
    for v in tree.preorder:
        kids = children[v]
        assert kids is not None
        k = kind[v]
        if k == R:
            ways = [w for w in (FORWARD, BACKWARD) if rules.rdir[v] & w]
            way = ways[0] if len(ways) == 1 else rng.choice(ways)
            order[v] = list(kids) if way == FORWARD else list(kids[::-1])
        elif k == U:
            preds = rules.u_preds.get(v)
            if preds is None:
                shuffled = list(kids)
                rng.shuffle(shuffled)
                order[v] = shuffled
            else:
                memo = le_memo.setdefault(v, {})
                remaining = (1 << len(kids)) - 1
                seq = []
                adj = _comparability(preds)
                while remaining:
                    options = []
                    m = remaining
                    while m:
                        bit = m & -m
                        m ^= bit
                        if preds[bit.bit_length() - 1] & remaining == 0:
                            options.append(bit)
                    weights = _weights(preds, adj, remaining, options, memo, budget)
                    r = rng.randrange(sum(weights))
                    chosen = options[-1]
                    for b, w in zip(options, weights):
                        if r < w:
                            chosen = b
                            break
                        r -= w
                    seq.append(kids[chosen.bit_length() - 1])
                    remaining ^= chosen
                order[v] = seq
        else:
            order[v] = list(kids)
    return _emit(tree, order)


class _Engine:
    """A domain compiled to int arrays, with the memos of its searches (internal)."""

    def __init__(self, domain: Domain):
        model = domain._model
        tree = model._require()
        self.domain = domain
        self.model = model
        self.tree = tree
        self.n = n = tree.n
        self.names = tree.names
        index = tree.index
        self.parent = tree.parent
        self.kind = tree.kind
        self.children = tree.children
        self.full = (1 << n) - 1
        prec = [(index[b], index[a]) for b, a in domain.precedences]
        self.prec = prec
        self.has_prec = bool(prec)
        self.rules = normalise(tree, prec)
        self.zero = self.rules.zero
        self.upred = self.rules.upred
        self.rdir = self.rules.rdir
        self.fact_names = sorted(domain.facts)
        fbit = {f: 1 << i for i, f in enumerate(self.fact_names)}
        self.fbit = fbit

        def mask(facts: Sequence[str]) -> int:
            m = 0
            for f in facts:
                m |= fbit[f]
            return m

        actions = domain._actions
        self.req = [mask(actions[a].requires) for a in tree.names]
        self.add = [mask(actions[a].adds) for a in tree.names]
        self.dele = [mask(actions[a].deletes) for a in tree.names]
        self.after = [tuple(index[b] for b in actions[a].after) for a in tree.names]
        self.initial = mask(sorted(domain.initial))
        self.goal = mask(sorted(domain.goal))
        self.has_state = domain.has_state
        self.live: dict[int, bool] = {}
        self.counts: dict[int, int] = {}
        self._counter: _Counter | None = None
        # Transfers shared with the engines of other models (counting._SharedCounts).
        self.shared_counts: _SharedCounts | None = None
        self._big_u: bool | None = None
        self._best: _Best | None = None
        self._le_memo: dict[int, dict[int, int]] = {}

    # -- facts ------------------------------------------------------------------
    def fact_list(self, m: int) -> list[str]:
        names = self.fact_names
        out = []
        while m:
            bit = m & -m
            m ^= bit
            out.append(names[bit.bit_length() - 1])
        return out

    # -- local (group) test -------------------------------------------------------
    def local_ok(self, ex: Executor, leaf: int) -> bool:
        """May `leaf` start now as far as the precedences go? (It is model-valid.)"""
        parent, kind, children = self.parent, self.kind, self.children
        upred, rdir = self.upred, self.rdir
        done, dirn = ex._done, ex._dirn
        y = leaf
        p = parent[y]
        while p >= 0:
            pr = upred[y]
            if pr is not None:
                for q in pr:
                    if not done[q]:
                        return False
            if dirn[p] != 0:
                return True
            if kind[p] == R:
                allowed = rdir[p]
                if allowed != BOTH:
                    bit = FORWARD if y == children[p][0] else BACKWARD  # type: ignore[index]
                    if not allowed & bit:
                        return False
            y = p
            p = parent[y]
        return True

    def local_why(self, ex: Executor, leaf: int) -> tuple[int, str] | None:
        """Like :meth:`local_ok`, with the broken group and a reason."""
        parent, kind, children = self.parent, self.kind, self.children
        upred, rdir, names = self.upred, self.rdir, self.names
        done, dirn = ex._done, ex._dirn
        rules = self.rules
        y = leaf
        p = parent[y]
        while p >= 0:
            pr = upred[y]
            if pr is not None:
                for q in pr:
                    if not done[q]:
                        kids = children[p]
                        assert kids is not None
                        edge = rules.edges[p][(kids.index(q), kids.index(y))]
                        a, b = edge
                        reason = f"must come after {names[a]}"
                        if b != leaf:
                            reason += (
                                f" ({names[b]} must, and it belongs to the same group "
                                f"{_abbreviate(self.tree, y)})"
                            )
                        return p, reason
            if dirn[p] != 0:
                return None
            if kind[p] == R:
                allowed = rdir[p]
                if allowed != BOTH:
                    bit = FORWARD if y == children[p][0] else BACKWARD  # type: ignore[index]
                    if not allowed & bit:
                        a, b = rules.why_dir[(p, bit)]
                        way = "forwards" if bit == FORWARD else "backwards"
                        return p, (
                            f"would run {_abbreviate(self.tree, p)} {way}, but {names[b]} "
                            f"must come after {names[a]}"
                        )
            y = p
            p = parent[y]
        return None

    def next_leaves(self, ex: Executor) -> list[int]:
        """The executor's valid next leaves that pass the local test, top-down.

        The same descent as :meth:`Executor._next_leaves`, entering a
        u-group child only when its predecessors are complete and an r-group
        only from an allowed end: O(nodes visited), not O(leaves * depth).
        """
        if not self.has_prec:
            return _base_next(ex)
        cur = ex._cur
        if cur == _COMPLETE:
            return []
        kind, children, upred, rdir = self.kind, self.children, self.upred, self.rdir
        if cur == _NOTHING_STARTED:
            stack = [self.tree.root]
        else:
            kids = children[cur]
            assert kids is not None
            if kind[cur] == U:
                done = ex._done
                stack = [c for c in kids if not done[c] and all(done[q] for q in upred[c] or ())]
            else:
                nd = ex._ndone[cur]
                stack = [kids[nd] if ex._dirn[cur] == 1 else kids[len(kids) - 1 - nd]]
        result: list[int] = []
        pop, push, append = stack.pop, stack.append, result.append
        while stack:
            v = pop()
            k = kind[v]
            if k == LEAF:
                append(v)
            elif k == S:
                push(children[v][0])  # type: ignore[index]
            elif k == R:
                kids = children[v]
                allowed = rdir[v]
                if allowed & FORWARD:
                    push(kids[0])  # type: ignore[index]
                if allowed & BACKWARD:
                    push(kids[-1])  # type: ignore[index]
            else:
                for c in children[v]:  # type: ignore[union-attr]
                    if upred[c] is None:
                        push(c)
        result.sort()
        return result

    def cands(self, ex: Executor, facts: int) -> list[int]:
        """Model-valid next leaves that pass the local and the requires tests."""
        leaves = self.next_leaves(ex)
        if self.has_state:
            req = self.req
            leaves = [x for x in leaves if facts & req[x] == req[x]]
        return leaves

    # -- searches ----------------------------------------------------------------------
    def viable(self, ex: Executor, done: int, facts: int, budget: Budget | None = None) -> bool:
        """Can the state (ex, done, facts) be completed to a valid plan?

        `ex` is at that state and is left there.  Memoised depth-first search
        that stops at the first completion.
        """
        n, full, goal = self.n, self.full, self.goal
        live = self.live
        key = done | facts << n
        r = live.get(key)
        if r is not None:
            return r
        if done == full:
            r = facts & goal == goal
            live[key] = r
            return r
        add, dele, cands = self.add, self.dele, self.cands
        stack: list[list] = [[key, done, facts, cands(ex, facts), 0]]
        while stack:
            frame = stack[-1]
            _, d, f, options, i = frame
            pushed = False
            while i < len(options):
                x = options[i]
                i += 1
                d2 = d | 1 << x
                f2 = (f & ~dele[x]) | add[x]
                key2 = d2 | f2 << n
                r = live.get(key2)
                if r is None:
                    if d2 == full:
                        r = f2 & goal == goal
                        live[key2] = r
                    else:
                        if budget is not None:
                            budget.spend()
                        frame[4] = i
                        _base_advance(ex, x)
                        stack.append([key2, d2, f2, cands(ex, f2), 0])
                        pushed = True
                        break
                if r:
                    for fr in stack:
                        live[fr[0]] = True
                    for _ in range(len(stack) - 1):
                        _base_undo(ex)
                    return True
            if pushed:
                continue
            live[frame[0]] = False
            stack.pop()
            if stack:
                _base_undo(ex)
        return False

    def count_from(self, ex: Executor, done: int, facts: int, budget: Budget | None = None) -> int:
        """Number of valid completions of the state (ex, done, facts); `ex` is restored."""
        n, full, goal = self.n, self.full, self.goal
        if done == full:
            return 1 if facts & goal == goal else 0
        counts, live = self.counts, self.live
        key = done | facts << n
        c = counts.get(key)
        if c is not None:
            return c
        add, dele, cands = self.add, self.dele, self.cands
        stack: list[list] = [[key, done, facts, cands(ex, facts), 0, 0]]
        value = 0
        while stack:
            frame = stack[-1]
            _, d, f, options, i, acc = frame
            pushed = False
            while i < len(options):
                x = options[i]
                i += 1
                d2 = d | 1 << x
                f2 = (f & ~dele[x]) | add[x]
                if d2 == full:
                    if f2 & goal == goal:
                        acc += 1
                    continue
                key2 = d2 | f2 << n
                c = counts.get(key2)
                if c is None:
                    if live.get(key2) is False:
                        continue
                    if budget is not None:
                        try:
                            budget.spend()
                        except BudgetExceededError:
                            # Every frame's partial sum counts valid completions of the one
                            # prefix that leads to it: together a proven lower bound.
                            raise budget.error(acc + sum(fr[5] for fr in stack[:-1])) from None
                    frame[4] = i
                    frame[5] = acc
                    _base_advance(ex, x)
                    stack.append([key2, d2, f2, cands(ex, f2), 0, 0])
                    pushed = True
                    break
                acc += c
            if pushed:
                continue
            counts[frame[0]] = acc
            live[frame[0]] = acc > 0
            stack.pop()
            value = acc
            if stack:
                _base_undo(ex)
                stack[-1][5] += acc
        return value

    # -- public operations ----------------------------------------------------------------
    @property
    def counter(self) -> _Counter:
        """The structural counter (built on first use; its memos live with the engine)."""
        if self._counter is None:
            from .counting import _Counter

            self._counter = _Counter(self)
        return self._counter

    @property
    def big_u(self) -> bool:
        """Does some u-group have many children under precedences, in blocks alike?

        Then precedence-only domains are counted and sampled by the structural
        counter (which merges alike blocks) instead of by linear extensions.
        """
        if self._big_u is None:
            from .counting import _BIG_U

            big = [v for v in self.rules.u_preds if len(self.children[v]) > _BIG_U]  # type: ignore[arg-type]
            self._big_u = bool(big) and any(self.counter.symmetric(v) for v in big)
        return self._big_u

    @property
    def best(self) -> _Best:
        """Cost tables and best-first search (built on first use)."""
        if self._best is None:
            from .best import _Best

            self._best = _Best(self)
        return self._best

    def count(self, budget: Budget | None = None) -> int:
        from .rules import count_orders

        if self.zero:
            return 0
        if not self.has_state and not self.big_u:
            return count_orders(self.tree, self.rules, budget)
        return self.counter.count(budget)

    def search_count(self, budget: Budget | None = None) -> int:
        """The count by the plain memoised search over (actions done, facts).

        Exponential in the number of actions; kept as the reference that
        the structural counter is tested and benchmarked against.
        """
        if self.zero:
            return 0
        return self.count_from(Executor(self.model), 0, self.initial, budget)

    def completions_after(
        self, ex: Executor, facts: int, x: int, budget: Budget | None = None
    ) -> int:
        """Valid completions of the executor's prefix followed by leaf `x` (a candidate)."""
        f2 = (facts & ~self.dele[x]) | self.add[x]
        _base_advance(ex, x)
        try:
            return self.counter.completions(ex, f2, budget)
        finally:
            _base_undo(ex)

    def plans(self, limit: int | None, budget: Budget | None = None) -> Iterator[tuple[str, ...]]:
        if self.zero:
            return iter(())
        it = self._state_plans(budget) if self.has_state else self._order_plans()
        if limit is not None and limit < sys.maxsize:  # larger is no limit (islice refuses it)
            return itertools.islice(it, limit)
        return it

    def _order_plans(self) -> Iterator[tuple[str, ...]]:
        tree = self.tree
        kind, children = tree.kind, tree.children
        if kind[tree.root] == LEAF:
            yield (tree.names[0],)
            return
        rules = self.rules
        order: list[list[int] | None] = [None if c is None else list(c) for c in children]
        digits: list[tuple[int, Callable[[], Iterator[list[int]]]]] = []
        for v in tree.preorder:
            kids = children[v]
            assert kids is not None
            k = kind[v]
            if k == R:
                arrangements = []
                if rules.rdir[v] & FORWARD:
                    arrangements.append(list(kids))
                if rules.rdir[v] & BACKWARD:
                    arrangements.append(list(kids[::-1]))
                if len(arrangements) == 1:
                    order[v] = arrangements[0]
                else:
                    digits.append((v, arrangements.__iter__))
            elif k == U:
                preds = rules.u_preds.get(v)
                if preds is None:
                    digits.append((v, _permutations_factory(kids)))
                else:
                    digits.append((v, _extensions_factory(kids, preds)))
        iters = []
        for v, factory in digits:
            it = factory()
            order[v] = next(it)
            iters.append(it)
        while True:
            yield _emit(tree, order)
            i = len(digits) - 1
            while i >= 0:
                v, factory = digits[i]
                nxt = next(iters[i], None)
                if nxt is not None:
                    order[v] = nxt
                    break
                iters[i] = factory()
                order[v] = next(iters[i])
                i -= 1
            if i < 0:
                return

    def _state_plans(self, budget: Budget | None = None) -> Iterator[tuple[str, ...]]:
        """Depth first in canonical order, entering only actions with a valid completion.

        A candidate's completions are counted when the walk comes to it, not
        for every candidate of a step at once: in a deep model a count costs
        O(depth), and the first candidate usually has a completion, so the
        first plan costs O(n * depth) instead of O(n * candidates * depth).
        """
        names, full = self.names, self.full
        ex = Executor(self.model)
        if self.counter.count(budget) == 0:
            return
        completions_after, cands = self.completions_after, self.cands
        stack: list[list] = [[0, self.initial, cands(ex, self.initial), 0]]
        add, dele = self.add, self.dele
        while stack:
            frame = stack[-1]
            d, f, opts, i = frame
            while i < len(opts) and not completions_after(ex, f, opts[i], budget):
                i += 1
            if i == len(opts):
                stack.pop()
                if stack:
                    _base_undo(ex)
                continue
            x = opts[i]
            frame[3] = i + 1
            d2 = d | 1 << x
            if d2 == full:
                yield (*ex._prefix, names[x])
                continue
            f2 = (f & ~dele[x]) | add[x]
            _base_advance(ex, x)
            stack.append([d2, f2, cands(ex, f2), 0])

    def sample(self, rng: random.Random, budget: Budget | None = None) -> tuple[str, ...]:
        if self.zero:
            raise TemplanError("the domain has no valid plan to sample (see diagnose())")
        if self.has_state or self.big_u:
            return self._sample_state(rng, budget)
        return _sample_orders(self.tree, self.rules, self._le_memo, rng, budget)

    def _sample_state(self, rng: random.Random, budget: Budget | None = None) -> tuple[str, ...]:
        plan = self.counter.sample(rng, budget)
        if plan is None:
            raise TemplanError("the domain has no valid plan to sample (see diagnose())")
        names = self.names
        return tuple(names[x] for x in plan)

    def validate(self, plan: Sequence[str]) -> PlanCheck:
        seq = tuple(check_sequence(plan, None, "plan"))
        tree = self.tree
        pos = _plan_positions(tree, seq)
        ok = pos is not None and (tree.kind[tree.root] == LEAF or accepts_positions(tree, pos))
        problems: list[Problem] = [] if ok else list(self.model.check(seq).problems)  # type: ignore[arg-type]
        if pos is None:
            # Unknown, repeated or missing actions: those first, alone (one typo, one
            # message); the preconditions of such a plan would only repeat them.
            return PlanCheck(False, tuple(problems), seq)  # type: ignore[arg-type]
        nproblems = len(problems)
        index, names = tree.index, self.names
        n = self.n
        after, req, add, dele = self.after, self.req, self.add, self.dele
        ids: list[int | None] = [index.get(a) if isinstance(a, str) else None for a in seq]
        first = [-1] * n
        for p in range(len(seq) - 1, -1, -1):
            x = ids[p]
            if x is not None:
                first[x] = p
        facts = self.initial
        for p, x in enumerate(ids):
            if x is None:
                continue
            for y in after[x]:
                py = first[y]
                if py < 0 or py > p:
                    detail = (
                        f"{names[y]} is not in the plan"
                        if py < 0
                        else f"{names[y]} comes later, at position {py}"
                    )
                    problems.append(
                        _DomainProblem(p, names[x], f"must come after {names[y]}", detail=detail)
                    )
            r = req[x]
            if facts & r != r:
                problems.append(
                    _DomainProblem(p, names[x], _facts_text(self.fact_list(r & ~facts)))
                )
            facts = (facts & ~dele[x]) | add[x]
        for fact in self.fact_list(self.goal & ~facts):
            problems.append(_DomainProblem(None, None, f"{fact} is false at the end"))
        if len(problems) == nproblems and ok:
            return PlanCheck(True, (), seq)  # type: ignore[arg-type]
        problems.sort(key=lambda q: (q.position is None, q.position or 0))
        return PlanCheck(False, tuple(problems), seq)  # type: ignore[arg-type]


class Planner(Executor):
    """Step through a domain one action at a time, never into a dead end.

    Obtain one with :meth:`Domain.planner`.  The interface is that of
    :class:`templan.Executor`; :meth:`valid_next` lists exactly the actions
    after which some valid completion exists (model, precedences, facts and
    goal), and :meth:`step` refuses any other with a
    :class:`~templan.errors.PlanError` that says why.

    Notes
    -----
    Precedences only: O(depth) per candidate action, no search.  With state:
    each candidate is checked by a memoised search (kept by the domain, so
    later planners and :meth:`Domain.count` reuse it).

    Examples
    --------
    >>> from templan.domain import load_domain
    >>> domain = load_domain('''
    ... initial: [hand_empty]
    ... actions:
    ...   grasp_cup: {requires: [hand_empty], adds: [holding_cup], deletes: [hand_empty]}
    ...   place_cup:
    ...     {requires: [holding_cup], adds: [hand_empty, cup_placed], deletes: [holding_cup]}
    ...   grasp_jug: {requires: [hand_empty], adds: [holding_jug], deletes: [hand_empty]}
    ...   pour:      {requires: [holding_jug, cup_placed]}
    ... model: "[<grasp_cup place_cup> <grasp_jug pour>]"
    ... ''')
    >>> p = domain.planner()
    >>> p.valid_next()               # grasping the jug first would be a dead end
    ('grasp_cup',)
    >>> p.step("grasp_cup").step("place_cup").valid_next()
    ('grasp_jug',)
    >>> sorted(p.facts)
    ['cup_placed', 'hand_empty']
    """

    __slots__ = ("_budget_args", "_engine", "_facts", "_fstack", "_mask")

    def __init__(
        self,
        domain: Domain,
        prefix: Sequence[str] = (),
        *,
        max_states: int | None = None,
        max_seconds: float | None = None,
    ):
        Budget("planning", max_states, max_seconds)  # checks the arguments
        self._budget_args = (max_states, max_seconds)
        Executor.__init__(self, domain._model)
        self._engine = domain._engine()
        self._facts = self._engine.initial
        self._fstack: list[int] = []
        self._mask = 0
        for action in _prefix_of(prefix):
            self.step(action)

    @property
    def facts(self) -> frozenset[str]:
        """The facts true now."""
        return frozenset(self._engine.fact_list(self._facts))

    def __repr__(self) -> str:
        shown = " ".join(self._prefix[-8:])
        if len(self._prefix) > 8:
            shown = "... " + shown
        return (
            f"<Planner {self._engine.domain.name!r} {len(self._prefix)}/{self._tree.n} done: "
            f"{shown}>"
        )

    def copy(self) -> Planner:
        """An independent planner in the same state. O(number of nodes)."""
        other = Planner.__new__(Planner)
        other._tree = self._tree
        other._done = bytearray(self._done)
        other._ndone = self._ndone[:]
        other._active = self._active[:]
        other._dirn = self._dirn[:]
        other._cur = self._cur
        other._history = self._history[:]
        other._prefix = self._prefix[:]
        other._engine = self._engine
        other._facts = self._facts
        other._fstack = self._fstack[:]
        other._mask = self._mask
        other._budget_args = self._budget_args
        return other

    def _new_budget(self) -> Budget | None:
        max_states, max_seconds = self._budget_args
        if max_states is None and max_seconds is None:
            return None
        return Budget("planning", max_states, max_seconds)

    def _next_leaves(self) -> list[int]:
        eng = self._engine
        if eng.zero:
            return []
        leaves = eng.cands(self, self._facts)
        if not eng.has_state or not leaves:
            return leaves
        f = self._facts
        budget = self._new_budget()
        scratch = Executor.copy(self)
        return [x for x in leaves if eng.completions_after(scratch, f, x, budget)]

    def _completes(self, leaf: int) -> bool:
        """Is `leaf` one of :meth:`_next_leaves`?  Counts the completions of `leaf` only."""
        eng = self._engine
        f = self._facts
        if leaf not in eng.cands(self, f):
            return False
        return bool(eng.completions_after(Executor.copy(self), f, leaf, self._new_budget()))

    def ranked_next(self) -> tuple[tuple[str, int | float], ...]:
        """The valid next actions with the cost of the cheapest plan through each.

        Cheapest first (ties in canonical order).  The cost is that of the
        whole plan (the prefix so far, the action, and the cheapest valid
        completion after it); see :meth:`Domain.best_plans` for what a plan
        costs.

        Raises
        ------
        BudgetExceededError
            If the planner's budget runs out.

        Examples
        --------
        >>> from templan.domain import load_domain
        >>> d = load_domain('''
        ... actions:
        ...   far: {location: b}
        ...   near: {location: a}
        ... distances: {a: {b: 5}}
        ... start: a
        ... ''')
        >>> d.planner().ranked_next()
        (('near', 5), ('far', 10))
        """
        from .costs import as_number

        eng = self._engine
        if eng.zero:
            return ()
        names = eng.names
        ranked = eng.best.ranked_next(self, self._facts, self._prefix, self._new_budget())
        return tuple((names[x], as_number(c)) for x, c in ranked)

    def _diagnose(self, leaf: int) -> tuple[int, str] | None:
        failure = _base_diagnose(self, leaf)
        if failure is not None:
            return failure
        eng = self._engine
        if eng.zero:
            return self._tree.root, "the domain has no valid plan (see diagnose())"
        if eng.has_prec:
            why = eng.local_why(self, leaf)
            if why is not None:
                return why
        if eng.has_state:
            r = eng.req[leaf]
            if self._facts & r != r:
                return leaf, _facts_text(eng.fact_list(r & ~self._facts))
            if not self._completes(leaf):
                return leaf, "it leads to a dead end: no valid plan completes from there"
        return None

    def _advance(self, leaf: int) -> None:
        _base_advance(self, leaf)
        eng = self._engine
        self._fstack.append(self._facts)
        self._facts = (self._facts & ~eng.dele[leaf]) | eng.add[leaf]
        self._mask |= 1 << leaf

    def undo(self) -> str:
        """Take back the last action; return it.

        Raises
        ------
        PlanError
            If nothing has been executed.
        """
        action = _base_undo(self)
        self._facts = self._fstack.pop()
        self._mask &= ~(1 << self._tree.index[action])
        return action


# -- diagnose --------------------------------------------------------------------
def _q(name: str) -> str:
    return repr(name)


def diagnose(domain: Domain) -> list[Diagnostic]:
    """See :meth:`Domain.diagnose`."""
    eng = domain._engine()
    tree, names, rules = eng.tree, eng.names, eng.rules
    path = domain.path
    marks = domain._marks
    errors: list[Diagnostic] = []
    warnings: list[Diagnostic] = []
    notes: list[Diagnostic] = []

    def where(key: object) -> dict[str, object]:
        mark = marks.get(key)
        if mark is None:
            return {"path": path}
        return {"path": path, "line": mark[0], "column": mark[1]}

    def edge_text(a: str, b: str) -> str:
        return f"{b!r} after {a!r}"

    # Precedence cycles between actions.
    in_cycle: dict[str, int] = {}
    if domain.precedences:
        import networkx as nx

        graph = nx.DiGraph()
        graph.add_edges_from(domain.precedences)
        order = tree.index
        comps = [c for c in nx.strongly_connected_components(graph) if len(c) > 1]
        comps.sort(key=lambda c: min(order[a] for a in c))
        for number, comp in enumerate(comps):
            for a in comp:
                in_cycle[a] = number
            start = min(comp, key=order.__getitem__)
            cycle = nx.find_cycle(graph.subgraph(comp), source=start)
            walk = [cycle[0][0]] + [v for _, v in cycle]
            text = " -> ".join(walk)
            errors.append(
                Diagnostic(
                    "cycle",
                    "error",
                    f"precedence cycle: {text} (each action must come after the one before it)",
                    tuple(walk[:-1]),
                    **where((cycle[0][0], cycle[0][1])),  # type: ignore[arg-type]
                )
            )
    # Group-level contradictions.
    for node, (a, b) in rules.s_clash:
        an, bn = names[a], names[b]
        errors.append(
            Diagnostic(
                "contradicts-s-group",
                "error",
                f"{edge_text(an, bn)} contradicts the s-group {_abbreviate(tree, node)}, which "
                f"puts {bn!r} first",
                (an, bn),
                _abbreviate(tree, node),
                **where((an, bn)),  # type: ignore[arg-type]
            )
        )
    for node in rules.zero_nodes:
        if tree.kind[node] == R:
            a1, b1 = rules.why_dir[(node, FORWARD)]
            a2, b2 = rules.why_dir[(node, BACKWARD)]
            group = _abbreviate(tree, node)
            errors.append(
                Diagnostic(
                    "contradicts-r-group",
                    "error",
                    f"{edge_text(names[a2], names[b2])} needs the r-group {group} forwards and "
                    f"{edge_text(names[a1], names[b1])} needs it backwards",
                    (names[a2], names[b2], names[a1], names[b1]),
                    group,
                    **where((names[a2], names[b2])),  # type: ignore[arg-type]
                )
            )
        elif tree.kind[node] == U:
            import networkx as nx

            kids = tree.children[node]
            assert kids is not None
            edges = rules.edges[node]
            graph = nx.DiGraph(list(edges))
            cycle = nx.find_cycle(graph)
            low = min(range(len(cycle)), key=lambda i: cycle[i][0])
            cycle = cycle[low:] + cycle[:low]
            reps = [edges[e] for e in cycle]
            if all(
                names[a] in in_cycle and in_cycle.get(names[a]) == in_cycle.get(names[b])
                for a, b in reps
            ):
                continue  # already reported as an action cycle
            said = ", ".join(edge_text(names[a], names[b]) for a, b in reps)
            groups = ", ".join(_abbreviate(tree, kids[i]) for i, _ in cycle)
            errors.append(
                Diagnostic(
                    "group-cycle",
                    "error",
                    f"{said} order the groups {groups} of {_abbreviate(tree, node)} in a "
                    "circle (each group is contiguous, so one of two must come entirely "
                    "before the other)",
                    tuple(dict.fromkeys(names[x] for e in reps for x in e)),
                    _abbreviate(tree, node),
                    **where((names[reps[0][0]], names[reps[0][1]])),  # type: ignore[arg-type]
                )
            )
    # Facts.
    actions = domain._actions
    produced = set(domain.initial)
    for a in actions.values():
        produced.update(a.adds)
    known_facts = sorted(produced)
    needed: dict[str, list[str]] = {}
    for a in actions.values():
        for f in a.requires:
            if f not in produced:
                needed.setdefault(f, []).append(a.name)
    from ..errors import close_matches

    for f, users in needed.items():
        hint = close_matches(f, known_facts)
        text = f" (did you mean {hint[0]!r}?)" if hint else ""
        who = ", ".join(repr(u) for u in users)
        errors.append(
            Diagnostic(
                "never-produced",
                "error",
                f"fact {f!r} is required by {who} but is neither initial nor added by any "
                f"action{text}",
                tuple(users),
                **where(users[0]),  # type: ignore[arg-type]
            )
        )
    for f in sorted(domain.goal - produced):
        errors.append(
            Diagnostic(
                "never-produced",
                "error",
                f"goal fact {f!r} is neither initial nor added by any action",
                path=path,
            )
        )
    # Relaxed reachability (ignoring deletes and order).
    reach = set(domain.initial)
    pending = list(actions.values())
    progress = True
    while progress:
        progress = False
        rest = []
        for a in pending:
            if reach.issuperset(a.requires):
                reach.update(a.adds)
                progress = True
            else:
                rest.append(a)
        pending = rest
    for a in pending:
        missing = [f for f in a.requires if f not in reach]
        errors.append(
            Diagnostic(
                "never-runs",
                "error",
                f"{a.name!r} can never run: it requires {', '.join(missing)}, which no action "
                "that can run makes true",
                (a.name,),
                **where(a.name),  # type: ignore[arg-type]
            )
        )
    # No valid plan at all.
    if eng.zero:
        errors.append(
            Diagnostic(
                "no-plans",
                "error",
                "the domain has no valid plan: its precedences contradict the model",
                path=path,
            )
        )
    elif eng.has_state and not _has_plans(eng):
        errors.append(
            Diagnostic(
                "no-plans", "error", "the domain has no valid plan: " + _explain(eng), path=path
            )
        )
    # Demonstrations that break a precondition.
    for number, demo in enumerate(domain.demonstrations, 1):
        verdict = eng.validate(demo)
        if not verdict:
            first = verdict.problems[0]
            at = where(("demonstration", number, first.position))
            if "line" not in at:  # a goal fact: the demonstration as a whole
                at = where(("demonstration", number))
            warnings.append(
                Diagnostic(
                    "demo-invalid",
                    "warning",
                    f"demonstration {number} breaks the domain: {first}",
                    tuple(p.action for p in verdict.problems if p.action),
                    **at,  # type: ignore[arg-type]
                )
            )
    for node, (a, b) in rules.redundant:
        an, bn = names[a], names[b]
        notes.append(
            Diagnostic(
                "redundant",
                "info",
                f"{edge_text(an, bn)} is already implied by the model: the s-group "
                f"{_abbreviate(tree, node)} puts {an!r} first",
                (an, bn),
                _abbreviate(tree, node),
                **where((an, bn)),  # type: ignore[arg-type]
            )
        )
    return errors + warnings + notes


def _has_plans(eng: _Engine) -> bool:
    """Does the state domain have a valid plan? (Counted; a plain search if that is slow.)"""
    try:
        return eng.count(Budget("count", max_states=200_000)) > 0
    except BudgetExceededError as err:
        if err.lower_bound:
            return True
    return eng.viable(Executor(eng.model), 0, eng.initial)


def _explain(eng: _Engine, budget: int = 100_000) -> str:
    """Why a state domain has no valid plan: the longest valid start and its dead end."""
    n, full, names = eng.n, eng.full, eng.names
    ex = Executor(eng.model)
    seen: set[int] = set()
    best = -1
    best_text = ""
    stopped = False
    stack: list[list] = [[0, eng.initial, eng.cands(ex, eng.initial), 0]]
    seen.add(eng.initial << n)

    def describe(d: int, f: int) -> str:
        prefix = ex._prefix
        if d == full:
            missing = eng.fact_list(eng.goal & ~f)
            return (
                f"the orders that meet every precondition end with the goal "
                f"{', '.join(missing)} false (for example {' '.join(prefix)})"
            )
        shown = " ".join(prefix[-6:])
        if len(prefix) > 6:
            shown = "... " + shown
        reasons = []
        for x in _base_next(ex):
            why = eng.local_why(ex, x) if eng.has_prec else None
            if why is not None:
                reasons.append(f"{names[x]!r} {why[1]}")
                continue
            r = eng.req[x]
            if f & r != r:
                reasons.append(f"{names[x]!r} {_facts_text(eng.fact_list(r & ~f), 'there')}")
        text = "; ".join(reasons[:4])
        if len(reasons) > 4:
            text += f"; ... ({len(reasons)} in all)"
        start = f"after {shown}" if prefix else "at the start"
        return f"no order gets past {len(prefix)} of {n} actions: {start}, {text}"

    while stack:
        frame = stack[-1]
        d, f, options, i = frame
        depth = len(ex._prefix)
        if i == 0 and depth > best:
            best = depth
            best_text = describe(d, f)
        if i == len(options):
            stack.pop()
            if stack:
                _base_undo(ex)
            continue
        x = options[i]
        frame[3] = i + 1
        d2 = d | 1 << x
        f2 = (f & ~eng.dele[x]) | eng.add[x]
        key = d2 | f2 << n
        if key in seen:
            continue
        seen.add(key)
        if len(seen) > budget:
            stopped = True
            break
        _base_advance(ex, x)
        stack.append([d2, f2, eng.cands(ex, f2) if d2 != full else [], 0])
    if stopped:
        best_text += f" (search stopped after {budget} states)"
    return best_text

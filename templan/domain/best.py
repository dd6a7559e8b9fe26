"""Cost-optimal plans: the k cheapest valid plans of a domain, exactly.

The cost of a plan (:mod:`templan.domain.costs`) is a sum over its actions
of their costs, the travel to their locations and the transition costs of
directly consecutive actions.  Because every group runs without
interruption, only its first and last actions meet the outside: all that the
rest of the plan sees of a group is the facts and the robot's location when
it starts, and the facts, the location and the last action when it ends.
So every group gets a *cost table*: for each starting (facts, location, last
action), the cheapest internal order for each ending (facts, location, last
action), computed once and memoised, an s-group composing its children in
order, an r-group in each allowed direction, a u-group over the subsets of
its children already run (the order of a u-group's children changes the
travel, so they do not interleave freely as they do when counting).

The cheapest completion of any prefix then follows from the tables of the
groups the prefix has opened, innermost first.  That is an exact A*
heuristic: a best-first search over prefixes, ordered by (cost of the prefix
plus its cheapest completion, the prefix in canonical order), pops the valid
plans in order of cost, ties in the canonical order of :meth:`Domain.plans`.
Each plan costs O(n * branching) table look-ups once the tables are built.

A u-group of k children costs up to 2^k table entries per starting state:
real models have small u-groups; a domain without a model (one u-group of
every action) is a travelling-salesman problem with precedences, and the
work budget stops it.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Generator, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from .._tree import R, S
from ..execute import _COMPLETE, _NOTHING_STARTED, Executor
from .costs import Costs, exact
from .rules import BACKWARD, FORWARD

if TYPE_CHECKING:  # pragma: no cover
    from .budget import Budget
    from .planner import _Engine

__all__: list[str] = []  # internal module

#: The location of a group with no located action: the robot stays where it was.
_STAY = -2
#: The robot's location before any located action, when the domain has no start.
_NOWHERE = -1

State = tuple[int, int, int]  # (facts, location, last action with transitions out)
Table = dict[State, Fraction]
Key = tuple[Any, ...]
_Gen = Generator[Key, Table, Table]


def _relax(acc: Table, state: State, cost: Fraction) -> None:
    old = acc.get(state)
    if old is None or cost < old:
        acc[state] = cost


class _Best:
    """Cost tables and best-first search of one domain (internal)."""

    def __init__(self, eng: _Engine):
        self.eng = eng
        counter = eng.counter
        self.counter = counter
        tree = eng.tree
        self.tree = tree
        self.n = n = tree.n
        self.kind, self.children, self.parent = tree.kind, tree.children, tree.parent
        # The counter's rules: the domain's precedences and those it derived from
        # facts that one action makes true for good (their requires are dropped).
        self.rules = counter.rules
        costs = eng.domain._costs or Costs()
        self.costs = costs
        actions = eng.domain._actions
        names = tree.names
        places: dict[str, int] = {}
        if costs.start is not None:
            places[costs.start] = 0
        self.cost = [exact(actions[a].cost) for a in names]
        self.loc = []
        for a in names:
            where = actions[a].location
            if where is None:
                self.loc.append(_STAY)
            else:
                self.loc.append(places.setdefault(where, len(places)))
        place_names = sorted(places, key=places.__getitem__)
        self.dist = [[costs.distance(a, b) for b in place_names] for a in place_names]
        self.start = _NOWHERE if costs.start is None else places[costs.start]
        index = tree.index
        self.trans: dict[tuple[int, int], Fraction] = {
            (index[a], index[b]): exact(c) for (a, b), c in costs.transitions.items()
        }
        outgoing = {a for a, _ in self.trans}
        incoming = {b for _, b in self.trans}
        self.keeps_last = [x in outgoing for x in range(n)]
        size = len(self.kind)
        has_loc = [False] * size
        has_in = [False] * size
        for x in range(n):
            has_loc[x] = self.loc[x] != _STAY
            has_in[x] = x in incoming
        for v in tree.postorder():
            kids = self.children[v]
            assert kids is not None
            has_loc[v] = any(has_loc[c] for c in kids)
            has_in[v] = any(has_in[c] for c in kids)
        self.has_loc, self.has_in = has_loc, has_in
        self.memo: dict[Key, Table] = {}

    # -- one node ---------------------------------------------------------------------------
    def _start(self, c: int, facts: int, loc: int, last: int) -> Table | Key:
        """The table of running node `c` from (facts, loc, last), or the key that has it."""
        counter = self.counter
        f = facts & counter.R[c]
        if c < self.n:
            r = counter.R[c]
            if facts & r != r:
                return {}
            cost = self.cost[c]
            here = self.loc[c]
            if here != _STAY:
                if loc >= 0:
                    cost += self.dist[loc][here]
                out_loc = here
            else:
                out_loc = _STAY
            if last >= 0:
                extra = self.trans.get((last, c))
                if extra is not None:
                    cost += extra
            return {(counter.leaf_out[c], out_loc, c if self.keeps_last[c] else -1): cost}
        loc_key = loc if self.has_loc[c] else 0
        last_key = last if self.has_in[c] else -1
        k = self.kind[c]
        if k == S:
            return ("S", c, 0, 0, f, loc_key, last_key)
        if k == R:
            return ("R", c, f, loc_key, last_key)
        return ("U", c, 0, f, loc_key, last_key)

    def _gen(self, key: Key) -> _Gen:
        tag = key[0]
        if tag == "S":
            return self._gen_seq(*key[1:])
        if tag == "R":
            return self._gen_r(*key[1:])
        return self._gen_u(*key[1:])

    def _gen_seq(self, v: int, d: int, j: int, f: int, loc: int, last: int) -> _Gen:
        kids = self.children[v]
        assert kids is not None
        c = kids[j] if d == 0 else kids[len(kids) - 1 - j]
        t = self._start(c, f, loc, last)
        sub = t if isinstance(t, dict) else (yield t)
        masks = self.counter._masks(v, d)
        keep = masks[j + 1]
        clear = ~self.counter.WL[c]
        final = j + 1 == len(kids)
        acc: Table = {}
        for (fo, lo, la), cost in sub.items():
            f2 = ((f & clear) | fo) & keep
            loc2 = loc if lo == _STAY else lo
            if final:
                _relax(acc, (f2, loc2 if self.has_loc[v] else _STAY, la), cost)
                continue
            rest = yield ("S", v, d, j + 1, f2, loc2, la)
            for state, more in rest.items():
                _relax(acc, state, cost + more)
        return acc

    def _gen_r(self, v: int, f: int, loc: int, last: int) -> _Gen:
        allowed = self.rules.rdir[v]
        keep = self.counter.R[v]
        acc: Table = {}
        for d, bit in ((0, FORWARD), (1, BACKWARD)):
            if allowed & bit:
                table = yield ("S", v, d, 0, f & keep, loc, last)
                for state, cost in table.items():
                    _relax(acc, state, cost)
        return acc

    def _gen_u(self, v: int, done: int, f: int, loc: int, last: int) -> _Gen:
        kids = self.children[v]
        assert kids is not None
        k = len(kids)
        full = (1 << k) - 1
        counter = self.counter
        WL = counter.WL
        if done == full:
            return {(f & WL[v], loc if self.has_loc[v] else _STAY, last): Fraction(0)}
        preds = self.rules.u_preds.get(v)
        acc: Table = {}
        for i, c in enumerate(kids):
            if done >> i & 1 or (preds is not None and preds[i] & ~done):
                continue
            t = self._start(c, f, loc, last)
            sub = t if isinstance(t, dict) else (yield t)
            done2 = done | 1 << i
            keep = WL[v]
            for j, other in enumerate(kids):
                if not done2 >> j & 1:
                    keep |= counter.R[other]
            clear = ~WL[c]
            for (fo, lo, la), cost in sub.items():
                f2 = ((f & clear) | fo) & keep
                loc2 = loc if lo == _STAY else lo
                rest = yield ("U", v, done2, f2, loc2, la)
                for state, more in rest.items():
                    _relax(acc, state, cost + more)
        return acc

    # -- the driver (as in counting: one generator per state, explicit stack) ----------------
    def value(self, key: Key, budget: Budget | None) -> Table:
        memo = self.memo
        got = memo.get(key)
        if got is not None:
            return got
        stack: list[tuple[Key, _Gen]] = [(key, self._gen(key))]
        send: Table | None = None
        while True:
            top, gen = stack[-1]
            try:
                request = gen.send(send) if send is not None else next(gen)
            except StopIteration as stop:
                memo[top] = stop.value
                stack.pop()
                if not stack:
                    return stop.value
                send = stop.value
                continue
            got = memo.get(request)
            if got is not None:
                send = got
                continue
            if budget is not None:
                budget.spend()
            stack.append((request, self._gen(request)))
            send = None

    def _table(self, c: int, f: int, loc: int, last: int, budget: Budget | None) -> Table:
        t = self._start(c, f, loc, last)
        return t if isinstance(t, dict) else self.value(t, budget)

    # -- completions of a prefix ---------------------------------------------------------------
    def cheapest_rest(
        self, ex: Executor, facts: int, loc: int, last: int, budget: Budget | None
    ) -> Fraction | None:
        """The cheapest valid completion of the executor's prefix (None: there is none)."""
        counter = self.counter
        goal = counter.goal
        f = facts & counter.dyn
        cur = ex._cur
        if cur == _COMPLETE:
            return Fraction(0) if f & goal == goal else None
        if cur == _NOTHING_STARTED:
            table = self._table(self.tree.root, counter.initial, self.start, -1, budget)
            base = counter.initial & ~counter.WL[self.tree.root]
            costs = [c for (fo, _, _), c in table.items() if (base | fo) & goal == goal]
            return min(costs) if costs else None
        if counter.derived and not counter._consistent(ex):
            return None
        states: Table = {(f, loc, last): Fraction(0)}
        inner = -1
        v = cur
        while v >= 0:
            new: Table = {}
            clear = ~counter.WL[v]
            live = counter.L[v]
            for (f0, l0, la0), c0 in states.items():
                for (fo, lo, la), c in self._rest(v, ex, inner, f0, l0, la0, budget).items():
                    f1 = ((f0 & clear) | fo) & live
                    _relax(new, (f1, l0 if lo == _STAY else lo, la), c0 + c)
            if not new:
                return None
            states = new
            inner = v
            v = self.parent[v]
        costs = [c for (f1, _, _), c in states.items() if f1 & goal == goal]
        return min(costs) if costs else None

    def _rest(
        self, v: int, ex: Executor, inner: int, f: int, loc: int, last: int, budget: Budget | None
    ) -> Table:
        kids = self.children[v]
        assert kids is not None
        if self.kind[v] in (S, R):
            d = 0 if ex._dirn[v] == 1 else 1
            j = ex._ndone[v] + (1 if inner >= 0 else 0)
            masks = self.counter._masks(v, d)
            if j == len(kids):
                return {(f & masks[j], _STAY, last): Fraction(0)}
            return self.value(("S", v, d, j, f & masks[j], loc, last), budget)
        done_flags = ex._done
        done = 0
        for i, c in enumerate(kids):
            if done_flags[c] or c == inner:
                done |= 1 << i
        keep = self.counter.WL[v]
        for i, c in enumerate(kids):
            if not done >> i & 1:
                keep |= self.counter.R[c]
        return self.value(("U", v, done, f & keep, loc, last), budget)

    def step(self, x: int, loc: int, last: int) -> tuple[Fraction, int, int]:
        """Cost of running leaf `x` now, and the location and last action after it."""
        cost = self.cost[x]
        here = self.loc[x]
        if here != _STAY:
            if loc >= 0:
                cost += self.dist[loc][here]
            loc = here
        if last >= 0:
            extra = self.trans.get((last, x))
            if extra is not None:
                cost += extra
        return cost, loc, x if self.keeps_last[x] else -1

    # -- the k cheapest plans ---------------------------------------------------------------------
    def best(self, k: int, budget: Budget | None) -> list[tuple[Fraction, tuple[str, ...]]]:
        """The `k` cheapest valid plans with their costs, cheapest first."""
        eng = self.eng
        names = eng.names
        out: list[tuple[Fraction, tuple[str, ...]]] = []
        if k == 0 or eng.zero or self.counter.impossible:
            return out
        first = self.cheapest_rest(Executor(eng.model), eng.initial, self.start, -1, budget)
        if first is None:
            return out
        tie = itertools.count()
        start = (Executor(eng.model), eng.initial, self.start, -1, Fraction(0))
        heap: list[tuple[Fraction, tuple[int, ...], int, Any]] = [(first, (), next(tie), start)]
        while heap and len(out) < k:
            _, seq, _, (ex, facts, loc, last, g) = heapq.heappop(heap)
            if budget is not None:
                budget.spend()
            if len(seq) == self.n:
                out.append((g, tuple(names[x] for x in seq)))
                continue
            for x in eng.cands(ex, facts):
                cost, loc2, last2 = self.step(x, loc, last)
                facts2 = (facts & ~eng.dele[x]) | eng.add[x]
                ex2 = ex.copy()
                ex2._advance(x)
                rest = self.cheapest_rest(ex2, facts2, loc2, last2, budget)
                if rest is None:
                    continue
                state = (ex2, facts2, loc2, last2, g + cost)
                heapq.heappush(heap, (g + cost + rest, (*seq, x), next(tie), state))
        return out

    def ranked_next(
        self, ex: Executor, facts: int, prefix: Sequence[str], budget: Budget | None
    ) -> list[tuple[int, Fraction]]:
        """Valid next leaves with the cost of the cheapest plan through each, cheapest first."""
        eng = self.eng
        index = self.tree.index
        loc, last = self.start, -1
        g = Fraction(0)
        for a in prefix:
            c, loc, last = self.step(index[a], loc, last)
            g += c
        ranked = []
        for x in eng.cands(ex, facts):
            cost, loc2, last2 = self.step(x, loc, last)
            facts2 = (facts & ~eng.dele[x]) | eng.add[x]
            ex2 = ex.copy()
            ex2._advance(x)
            rest = self.cheapest_rest(ex2, facts2, loc2, last2, budget)
            if rest is not None:
                ranked.append((x, g + cost + rest))
        ranked.sort(key=lambda item: (item[1], item[0]))
        return ranked

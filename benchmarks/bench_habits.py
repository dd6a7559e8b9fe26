"""Robust learning on real-like recordings: task graphs, people with habits, a few mistakes.

The CaptainCook4D recordings (``bench_robust.py --captaincook``) are one real
dataset; independent checks use others.  This benchmark draws recordings the
way people make them, with a generator written apart from every other one in
``benchmarks/`` (it draws task graphs, not TEMs):

* **task graph**: a partial order of 8 to 30 steps, a chain of *stages*, each
  one step or 2 to 4 parallel branches (chains of 1 to 3 steps) that all
  follow the previous stage and precede the next; plus 2 to ``n // 4``
  *free* steps, each with no predecessor (or, one in five, one random
  predecessor) and one random successor (one in five: none), the steps a
  recipe leaves free (placing the tortilla, chopping the strawberry);
* **people with habits**: 2 to 4 persons per task; each draws a preferred
  order once (uniform among the graph's valid orders) and repeats it with
  small variations (with chance 1/2 one free step moved to another valid
  place, then 0 to 2 swaps of valid neighbours); 3 to 10 recordings, each
  by a person drawn at random, so some persons record several times;
* **mistakes**: in every other task one recording (at random) has a
  genuine mistake: one step moved to a random place that breaks the
  graph's order (redrawn until it does).

Every recording but the mistake is *valid* (its order respects the task
graph).  Measured per task, on the same recordings, for plain learning
(``learn``), ``outliers=1``, ``floating="auto"`` and both (the combination
the docs recommend for messy data):

* valid recordings set aside as mistakes, and mistakes found (set aside
  exactly);
* floating actions named, and how many of them are free steps of the graph;
* the share of the task graph's valid orders the model accepts (400 orders
  drawn uniformly among them, the same for every model), against the plain
  model of the valid recordings; a task is *narrowed* when a robust model
  accepts fewer of them than the plain model does.

Usage: ``python benchmarks/bench_habits.py [--trials N] [--seed S]``; prints
its table (no CSV).
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from templan import learn

#: How many valid orders each share is measured on.
ORDERS = 400


class TaskGraph:
    """A partial order of steps ``s0 .. s{n-1}``: ``preds[i]`` must come before step i."""

    def __init__(self, preds: list[int], free: list[int]) -> None:
        self.n = len(preds)
        self.preds = preds  # bitmasks
        self.free = free
        self._counts: dict[int, int] = {}

    def valid(self, order: list[int]) -> bool:
        done = 0
        for x in order:
            if self.preds[x] & ~done:
                return False
            done |= 1 << x
        return True

    def _count(self, done: int) -> int:
        """Valid completions after the steps in `done` (memoised, iterative)."""
        counts = self._counts
        full = (1 << self.n) - 1
        stack = [done]
        while stack:
            mask = stack[-1]
            if mask in counts:
                stack.pop()
                continue
            if mask == full:
                counts[mask] = 1
                stack.pop()
                continue
            nxt = [mask | (1 << x) for x in self._ready(mask)]
            todo = [m for m in nxt if m not in counts]
            if todo:
                stack.extend(todo)
                continue
            counts[mask] = sum(counts[m] for m in nxt)
            stack.pop()
        return counts[done]

    def _ready(self, done: int) -> list[int]:
        return [x for x in range(self.n) if not done >> x & 1 and not self.preds[x] & ~done]

    def uniform_order(self, rng: random.Random) -> list[int]:
        """A valid order drawn uniformly among all of them (counting completions)."""
        done = 0
        out = []
        for _ in range(self.n):
            ready = self._ready(done)
            weights = [self._count(done | 1 << x) for x in ready]
            x = rng.choices(ready, weights)[0]
            out.append(x)
            done |= 1 << x
        return out


def task_graph(rng: random.Random) -> TaskGraph:
    """A random task graph as the module notes say."""
    n = rng.randint(8, 30)
    n_free = rng.randint(2, max(2, n // 4))
    preds = [0] * n
    ids = list(range(n))
    rng.shuffle(ids)
    core, free = ids[: n - n_free], ids[n - n_free :]
    before = 0  # the last steps of the previous stage
    i = 0
    while i < len(core):
        if rng.random() < 0.5 or len(core) - i < 2:
            branches = [[core[i]]]
            i += 1
        else:
            branches = []
            for _ in range(rng.randint(2, 4)):
                if i >= len(core):
                    break
                size = min(rng.randint(1, 3), len(core) - i)
                branches.append(core[i : i + size])
                i += size
        ends = 0
        for chain in branches:
            preds[chain[0]] |= before
            for a, b in zip(chain, chain[1:]):
                preds[b] |= 1 << a
            ends |= 1 << chain[-1]
        before = ends
    for f in free:
        if rng.random() < 0.8:
            succ = rng.choice(core)
            preds[succ] |= 1 << f
            if rng.random() < 0.2:  # one predecessor too, when it keeps the graph acyclic
                p = rng.choice(core)
                if p != succ and not _reaches(preds, succ, p):
                    preds[f] |= 1 << p
        elif rng.random() < 0.5:
            preds[f] |= 1 << rng.choice(core)
    return TaskGraph(preds, free)


def _reaches(preds: list[int], a: int, b: int) -> bool:
    """Does `a` come (transitively) before `b`?"""
    seen = 0
    stack = [b]
    while stack:
        x = stack.pop()
        m = preds[x]
        if m >> a & 1:
            return True
        for y in range(len(preds)):
            if m >> y & 1 and not seen >> y & 1:
                seen |= 1 << y
                stack.append(y)
    return False


def vary(graph: TaskGraph, order: list[int], rng: random.Random) -> list[int]:
    """A person's recording: their preferred `order` with small valid variations."""
    out = list(order)
    if rng.random() < 0.5:  # a free step somewhere else
        f = rng.choice(graph.free)
        rest = [x for x in out if x != f]
        places = [p for p in range(len(rest) + 1) if graph.valid(rest[:p] + [f] + rest[p:])]
        p = rng.choice(places)
        out = rest[:p] + [f] + rest[p:]
    for _ in range(rng.randint(0, 2)):  # neighbours swapped, where the graph allows it
        i = rng.randrange(len(out) - 1)
        swapped = out[:i] + [out[i + 1], out[i]] + out[i + 2 :]
        if graph.valid(swapped):
            out = swapped
    return out


def mistake(graph: TaskGraph, order: list[int], rng: random.Random) -> list[int]:
    """`order` with one step moved to a random place that breaks the graph."""
    while True:
        x = rng.choice(order)
        rest = [y for y in order if y != x]
        p = rng.randint(0, len(rest))
        out = rest[:p] + [x] + rest[p:]
        if not graph.valid(out):
            return out


def recordings(
    graph: TaskGraph, rng: random.Random, with_mistake: bool
) -> tuple[list[list[str]], int | None]:
    """3 to 10 recordings by 2 to 4 persons with habits; the mistake's index or None."""
    habits = [graph.uniform_order(rng) for _ in range(rng.randint(2, 4))]
    k = rng.randint(3, 10)
    orders = [vary(graph, rng.choice(habits), rng) for _ in range(k)]
    bad = None
    if with_mistake:
        bad = rng.randrange(k)
        orders[bad] = mistake(graph, orders[bad], rng)
    return [[f"s{x}" for x in o] for o in orders], bad


MODES = {
    "outliers=1": {"outliers": 1},
    "floating=auto": {"floating": "auto"},
    "both": {"floating": "auto", "outliers": 1},
}


def run(trials: int, seed: int) -> dict[str, dict[str, float]]:
    """The tallies per mode (see the module notes)."""
    tally: dict[str, dict[str, float]] = {
        m: dict.fromkeys(
            ("valid_aside", "mistakes_found", "floating", "free_named", "narrowed", "share"), 0.0
        )
        for m in ("plain", *MODES)
    }
    totals = {"tasks": 0, "valid": 0, "mistakes": 0, "clean_tasks": 0}
    for t in range(trials):
        rng = random.Random(seed * 1_000_003 + t)
        graph = task_graph(rng)
        demos, bad = recordings(graph, rng, with_mistake=t % 2 == 1)
        valid = [d for i, d in enumerate(demos) if i != bad]
        if len({tuple(d) for d in valid}) < 2:
            continue
        totals["tasks"] += 1
        totals["valid"] += len(valid)
        totals["mistakes"] += bad is not None
        orders = [[f"s{x}" for x in graph.uniform_order(rng)] for _ in range(ORDERS)]
        free_names = {f"s{f}" for f in graph.free}
        plain_share = sum(learn(valid).accepts(o) for o in orders) / ORDERS
        if bad is None:
            totals["clean_tasks"] += 1
            tally["plain"]["share"] += plain_share
        for mode, options in MODES.items():
            model = learn(demos, **options)  # type: ignore[call-overload]
            row = tally[mode]
            aside = {v.demo for v in model.report.outliers}
            row["valid_aside"] += len(aside - {bad})
            row["mistakes_found"] += bad is not None and aside == {bad}
            row["floating"] += len(model.floating)
            row["free_named"] += len(set(model.floating) & free_names)
            if bad is None:
                share = sum(model.accepts(o) for o in orders) / ORDERS
                row["share"] += share
                row["narrowed"] += share < plain_share
    for row in tally.values():
        row.update(totals)
    return tally


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200, help="tasks to draw (default 200)")
    parser.add_argument("--seed", type=int, default=0, help="0: the published figures")
    args = parser.parse_args()
    t0 = time.process_time()
    tally = run(args.trials, args.seed)
    first = tally["plain"]
    print(
        f"{first['tasks']:.0f} tasks, {first['valid']:.0f} valid recordings,"
        f" {first['mistakes']:.0f} with a mistake; {first['clean_tasks']:.0f} without"
    )
    print(
        f"{'':<15} {'valid set aside':>15} {'mistakes found':>15} {'floating':>9}"
        f" {'free steps':>11} {'narrowed':>9} {'mean share':>11}"
    )
    clean = first["clean_tasks"] or 1
    for mode, row in tally.items():
        if mode == "plain":
            print(
                f"{mode:<15} {'':>15} {'':>15} {'':>9} {'':>11} {'':>9}"
                f" {row['share'] / clean:>11.3f}"
            )
            continue
        print(
            f"{mode:<15} {row['valid_aside']:>15.0f} {row['mistakes_found']:>11.0f} of"
            f" {row['mistakes']:.0f} {row['floating']:>9.0f} {row['free_named']:>11.0f}"
            f" {row['narrowed']:>9.0f} {row['share'] / clean:>11.3f}"
        )
    print(
        "(narrowed: tasks without a mistake where the model accepts fewer valid orders than"
        " the plain model;\n mean share over those tasks)"
    )
    print(f"{time.process_time() - t0:.0f} CPU s")


if __name__ == "__main__":
    main()

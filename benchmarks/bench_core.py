"""Scaling of the core operations on random models, n = 10^2 .. 10^5.

    python benchmarks/bench_core.py [--quick]
    python benchmarks/bench_core.py --count    # only count() from 10^4 to 10^6

For each n: a random target model (fan-out 2..6, random kinds), three demos
sampled from it, and a fourth demo that the learned model rejects.  Times
are the minimum of 5 runs after a warm-up (median and max in the CSV).
Prints a table, the fitted exponent of each operation between 10^3 and
10^5, and writes benchmarks/results/core.csv.

Then ``count()`` alone from 10^4 to 10^6 actions (``count_tree`` on random
targets, so nothing is cached), beside the one-by-one product it replaced
(``total *= k!`` into one growing integer); prints the CPU time per action
(``time.process_time``: on a shared machine, wall time at 10^6 also counts
the time the process waits for a core) and the fitted exponent between
10^4 and 10^6, and writes benchmarks/results/count.csv.
"""

from __future__ import annotations

import datetime
import math
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import templan
from templan._tree import R, Tree, U
from templan.orders import count_tree

from harness import fit_exponent, machine, time_call, write_csv
from random_models import random_tem

COUNT_SIZES = (10_000, 30_000, 100_000, 300_000, 1_000_000)


def bench(n: int) -> dict[str, tuple[float, float, float]]:
    rng = random.Random(n)
    target = random_tem(n, rng=rng)
    demos = [target.sample(rng) for _ in range(3)]
    model = templan.learn(demos)
    new = target.sample(rng)
    while model.accepts(new):
        new = target.sample(rng)
    plan = model.sample(rng)
    bad = list(plan)
    bad[0], bad[-1] = bad[-1], bad[0]
    repeat = 5
    out: dict[str, tuple[float, float, float]] = {}
    out["add"] = time_call(lambda m: m.add(new), setup=model.copy, repeat=repeat)
    out["learn (3 demos)"] = time_call(lambda: templan.learn(demos), repeat=repeat)
    out["accepts"] = time_call(lambda: model.accepts(plan), repeat=repeat)
    out["check (invalid)"] = time_call(lambda: model.check(bad), repeat=repeat)

    def uncounted() -> templan.TEM:
        model._tree.cache.clear()  # count() is computed once per model, then cached
        return model

    out["count"] = time_call(lambda m: m.count(), setup=uncounted, repeat=repeat)
    out["count (cached)"] = time_call(model.count, repeat=repeat)
    out["sample"] = time_call(lambda: model.sample(rng), repeat=repeat)
    twin = templan.learn(model.teaching_set()[::-1])  # equal, other canonical order
    assert twin == model and twin.actions != model.actions
    out["== (equal models)"] = time_call(lambda: model == twin, repeat=repeat)

    def walk() -> None:
        ex = model.executor()
        for a in plan:
            ex.valid_next()
            ex.step(a)

    t = time_call(walk, repeat=3)
    out["valid_next+step (per step)"] = tuple(x / n for x in t)  # type: ignore[assignment]
    return out


def count_one_by_one(tree: Tree) -> int:
    """count() as it was before the product tree: one growing product, cost groups x digits."""
    kind, children = tree.kind, tree.children
    flips = 0
    total = 1
    for v in tree.preorder:
        k = kind[v]
        if k == R:
            flips += 1
        elif k == U:
            total *= math.factorial(len(children[v]))  # type: ignore[arg-type]
    return total << flips


def bench_count() -> None:
    """count() from 10^4 to 10^6 actions, beside the one-by-one product."""
    print()
    print("count() on random targets, CPU time (time.process_time), fastest of 7 (3 old)")
    head = ["n", "count()", "per action", "one by one", "per action", "ratio"]
    print("".join(f"{h:>{w}}" for h, w in zip(head, (10, 14, 12, 14, 12, 8))))
    rows = []
    new, old = [], []
    for n in COUNT_SIZES:
        tree = random_tem(n, rng=random.Random(n))._tree
        assert count_tree(tree) == count_one_by_one(tree)
        cpu = time.process_time
        t_new = time_call(lambda: count_tree(tree), repeat=7, clock=cpu)
        t_old = time_call(
            lambda: count_one_by_one(tree), repeat=3 if n < 10**6 else 1, warmup=0, clock=cpu
        )
        new.append(t_new[0])
        old.append(t_old[0])
        print(
            f"{n:>10}{t_new[0] * 1e3:>12.2f}ms{t_new[0] / n * 1e9:>10.0f}ns"
            f"{t_old[0] * 1e3:>12.1f}ms{t_old[0] / n * 1e9:>10.0f}ns{t_old[0] / t_new[0]:>7.1f}x"
        )
        for name, t in (("count", t_new), ("count (one by one)", t_old)):
            rows.append([name, n, f"{t[0]:.6g}", f"{t[1]:.6g}", f"{t[2]:.6g}"])
    sizes = list(COUNT_SIZES)
    print(
        f"exponent 10^4..10^6: count() {fit_exponent(sizes, new):.3f}, "
        f"one by one {fit_exponent(sizes, old):.3f}"
    )
    path = write_csv("count", ["operation", "n", "min_s", "median_s", "max_s"], rows)
    print(f"wrote {path}")


def main() -> None:
    if "--count" in sys.argv:
        print(f"# {machine()}; {datetime.date.today().isoformat()}")
        bench_count()
        return
    quick = "--quick" in sys.argv
    sizes = [100, 1000, 3000, 10000, 30000] if quick else [100, 1000, 3000, 10000, 30000, 100000]
    results = {n: bench(n) for n in sizes}
    ops = list(results[sizes[0]])
    print(f"# {machine()}")
    print(f"{'operation':28}" + "".join(f"{n:>12}" for n in sizes) + f"{'exponent':>10}")
    rows = []
    for op in ops:
        mins = [results[n][op][0] for n in sizes]
        big = [n for n in sizes if n >= 1000]
        exp = fit_exponent(big, [results[n][op][0] for n in big])
        print(f"{op:28}" + "".join(f"{t * 1e3:>10.3f}ms" for t in mins) + f"{exp:>10.2f}")
        for n in sizes:
            lo, med, hi = results[n][op]
            rows.append([op, n, f"{lo:.6g}", f"{med:.6g}", f"{hi:.6g}"])
    path = write_csv("core", ["operation", "n", "min_s", "median_s", "max_s"], rows)
    print(f"wrote {path}")
    bench_count()


if __name__ == "__main__":
    main()

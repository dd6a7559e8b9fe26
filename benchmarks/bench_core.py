"""Scaling of the core operations on random models, n = 10^2 .. 10^5.

    python benchmarks/bench_core.py [--quick]

For each n: a random target model (fan-out 2..6, random kinds), three demos
sampled from it, and a fourth demo that the learned model rejects.  Times
are the minimum of 5 runs after a warm-up (median and max in the CSV).
Prints a table, the fitted exponent of each operation between 10^3 and
10^5, and writes benchmarks/results/core.csv.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import templan

from harness import fit_exponent, machine, time_call, write_csv
from random_models import random_tem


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


def main() -> None:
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


if __name__ == "__main__":
    main()
